"""The events of an adaptive controller's run record, and the episodes that coalesce them.

The compiled step (:func:`~equivsys.controller.step.adaptive_step`) reports what happened in a
sample as status bits; :class:`Episodes` writes the events they stand for, in the order of the
sample. Two kinds are coalesced into episodes, one event each:

* ``skip-sample``: the extreme (non-finite, or beyond ``y_extreme``) readings of one episode,
  which ends after a decision interval without one (its ``count`` and ``k_last`` are written
  then);
* ``protect``: the protective rule of section V-E.3 firing again with the same rule and action
  within a decision interval;
* ``reinit-identifier`` decisions (figs V-3/V-4) at consecutive decision instants, with
  nothing recorded between them: the first one's event, with a ``count`` and ``k_last``.
"""

from __future__ import annotations

import numpy as np

from equivsys.controller import step as _k
from equivsys.design import Compensator
from equivsys.supervise.updates import poles_json

__all__ = ["Episodes", "decision_event", "installed"]

_CF, _CI = _k.CF, _k.CI


def _index(events: list, ev) -> int | None:
    """The position of the event ``ev`` (the object itself) in ``events``, or None."""
    if ev is None:
        return None
    for i in range(len(events) - 1, -1, -1):
        if events[i] is ev:
            return i
    return None


def decision_event(t: float, kk: int, action: str, rule: str, values: dict,
                   y_scale: float) -> dict:
    """The event of a decision that acts, with the figures of merit it was taken on.

    Parameters
    ----------
    t : float
        The sample's time, s.
    kk : int
        Its index.
    action, rule : str
        The decision and the rule of figs V-3/V-4 that made it
        (:data:`~equivsys.supervise.config.RULES`).
    values : dict
        ``sigma_c``, ``sigma_i``, ``sigma_lms`` (eqs 5.31-5.34,
        :meth:`~equivsys.supervise.merit.MeritTracker.values`).
    y_scale : float
        The identifier's largest output scale (sigma_LMS is reported in output units).

    Returns
    -------
    dict
        The event.

    Examples
    --------
    >>> ev = decision_event(2.0, 40, "add-mode", "sigma_I high", {"sigma_c": 0.3,
    ...                     "sigma_i": 0.2, "sigma_lms": 0.5}, 10.0)
    >>> ev["kind"], ev["sigma_lms"]
    ('add-mode', 0.05)
    """
    return {"t": t, "k": kk, "kind": action, "rule": rule, "sigma_c": values["sigma_c"],
            "sigma_i": values["sigma_i"], "sigma_lms": values["sigma_lms"] / y_scale}


def installed(comp: Compensator) -> dict:
    """What an install's event records of the compensator installed.

    Parameters
    ----------
    comp : Compensator
        The compensator now in the loop.

    Returns
    -------
    dict
        ``order``, the compensator's ``poles`` (eigenvalues of its Phi) and its
        ``regulator_poles``, as ``[re, im]`` pairs.

    Examples
    --------
    >>> from equivsys.scenarios import build_controller, load_scenario
    >>> installed(build_controller(load_scenario("helicopter-failure")).compensator)["order"]
    2
    """
    return {"order": int(comp.n), "poles": poles_json(np.linalg.eigvals(comp.Phi)),
            "regulator_poles": poles_json(comp.regulator_poles())}


class Episodes:
    """The open skip-sample episode and the last protect event, over a controller's slots.

    Parameters
    ----------
    cf : ndarray, shape (len(CF),)
        The controller's float slots (:data:`equivsys.controller.step.CF`; ``y_extreme`` and
        ``loss_limit`` are read), shared.
    ci : ndarray of int64, shape (len(CI),)
        Its integer slots (``skipped`` and ``every`` are read), shared.

    Examples
    --------
    >>> from equivsys.controller import step
    >>> cf, ci = np.zeros(len(step.CF)), np.zeros(len(step.CI), dtype=np.int64)
    >>> cf[step.CF["y_extreme"]], ci[step.CI["every"]] = 100.0, 10
    >>> ep, events = Episodes(cf, ci), []
    >>> ci[step.CI["skipped"]] = 1
    >>> ep.record(events, step.SKIP_EVENT, 0.5, 5, np.array([np.nan]), growth_windows=3)
    >>> ci[step.CI["skipped"]] = 4
    >>> ep.record(events, step.SKIP_END, 2.0, 20, np.array([0.0]), growth_windows=3)
    >>> [(e["kind"], e["count"], e["k_last"]) for e in events]
    [('skip-sample', 4, 10)]
    """

    def __init__(self, cf: np.ndarray, ci: np.ndarray) -> None:
        self._cf, self._ci = cf, ci
        self._skip: dict | None = None  # the open skip-sample event
        self._skip_start = 0  # samples skipped before it
        self._protect: dict | None = None  # the last protect event

    def record(self, events: list, status: int, t: float, kk: int, y: np.ndarray, *,
               growth_windows: int) -> None:
        """Append the events of a sample's status bits that come before a protective action.

        In this order: ``reinit-identifier``, ``loss-of-control`` (divergence), the end of a
        skip-sample episode, the start of one, ``loss-of-control`` by the growth rule and by
        the loss rule.

        Parameters
        ----------
        events : list of dict
            The run record's events (appended to).
        status : int
            The bits the compiled step returned (:mod:`equivsys.controller.step`).
        t : float
            The sample's time, s.
        kk : int
            Its index.
        y : ndarray, shape (r,)
            Its measurement.
        growth_windows : int
            Decision intervals of the growth rule (``[supervisor] growth_windows``).
        """
        if status & _k.REINIT:
            events.append({"t": t, "k": kk, "kind": "reinit-identifier",
                           "rule": "non-finite identifier parameters"})
        if status & _k.LOSS:
            what = ("non-finite control with a finite measurement" if status & _k.BAD_U
                    else "non-finite measurement and non-finite estimator state")
            events.append({"t": t, "k": kk, "kind": "loss-of-control",
                           "rule": f"{what}: the loop has diverged"})
        skipped = int(self._ci[_CI["skipped"]])
        if status & _k.SKIP_END and self._skip is not None:
            ev = self._skip  # the episode's event, completed
            ev["count"] = skipped - self._skip_start
            ev["k_last"] = kk - int(self._ci[_CI["every"]])
            self._skip = None
        if status & _k.SKIP_EVENT:
            lim = float(self._cf[_CF["y_extreme"]])
            what = ("non-finite measurement" if not np.all(np.isfinite(y)) else
                    f"extreme measurement |y| = {float(np.max(np.abs(y))):.3g} > {lim:.3g}")
            self._skip = {"t": t, "k": kk, "kind": "skip-sample", "rule": what,
                          "count": 1, "k_last": kk}
            self._skip_start = skipped - 1
            events.append(self._skip)
        if status & _k.LOSS_GROWTH:
            events.append({"t": t, "k": kk, "kind": "loss-of-control",
                           "rule": f"the tracking error grew past twice its previous RMS "
                                   f"and the command's RMS for {growth_windows} "
                                   f"decision intervals in a row: the loop has diverged"})
        if status & _k.LOSS_PROTECT:
            ymax = float(np.max(np.abs(y)))
            events.append({"t": t, "k": kk, "kind": "loss-of-control",
                           "rule": f"|y| = {ymax:.3g} >= loss_limit "
                                   f"{float(self._cf[_CF['loss_limit']]):.3g}"})

    def protect(self, events: list, t: float, kk: int, rule: str, action: str) -> None:
        """Record a protective action: one ``protect`` event per episode (the same action and
        kind of rule within a decision interval add to its ``count``).

        Parameters
        ----------
        events : list of dict
            The run record's events (appended to when a new episode starts).
        t : float
            The sample's time, s.
        kk : int
            Its index.
        rule : str
            The rule that fired (its first word is its kind).
        action : str
            What was done.
        """
        last = self._protect
        if last is not None and last["action"] == action and \
                last["rule"].split(" ")[0] == rule.split(" ")[0] and \
                kk - last["k_last"] <= int(self._ci[_CI["every"]]):
            last["count"] += 1  # the same episode (within a decision interval): one event
            last["k_last"] = kk
        else:
            self._protect = {"t": t, "k": kk, "kind": "protect", "rule": rule,
                             "action": action, "count": 1, "k_last": kk}
            events.append(self._protect)

    def reinit(self, events: list, ev: dict, kk: int) -> None:
        """Record a ``reinit-identifier`` decision: when the last event is the same decision
        (same rule) at the previous decision instant, it grows (``count``, ``k_last``);
        otherwise ``ev`` is appended with ``count`` 1. No state of its own: the episode is
        the last event, so a checkpoint needs nothing more.

        Parameters
        ----------
        events : list of dict
            The run record's events.
        ev : dict
            The decision's event (:func:`decision_event`).
        kk : int
            The sample's index.
        """
        last = events[-1] if events else None
        every = int(self._ci[_CI["every"]])
        if last is not None and last.get("kind") == "reinit-identifier" == ev["kind"] and \
                last.get("rule") == ev["rule"] and 0 < kk - int(last.get("k_last", -1)) <= every:
            last["count"] = int(last.get("count", 1)) + 1
            last["k_last"] = kk
            return
        events.append(dict(ev, count=1, k_last=kk))

    def saved(self, events: list) -> list:
        """The episodes' plain form: ``[skip event index or None, samples skipped before it,
        protect event index or None]``.

        Parameters
        ----------
        events : list of dict
            The run record's events.

        Returns
        -------
        list
            Three entries (indices into ``events``).
        """
        return [_index(events, self._skip), int(self._skip_start),
                _index(events, self._protect)]

    def restore(self, events: list, saved: list) -> None:
        """Take back :meth:`saved` episodes, checked against ``events``.

        Parameters
        ----------
        events : list of dict
            The restored events.
        saved : list
            As :meth:`saved` returns it.

        Raises
        ------
        ValueError
            When an entry is not an index into ``events`` (or the count is missing).
        """
        skipped = int(self._ci[_CI["skipped"]])
        if len(saved) != 3 or not all(v is None or (isinstance(v, int) and not isinstance(
                v, bool) and 0 <= v <= max(len(events), skipped)) for v in saved) or \
                saved[1] is None:
            raise ValueError("episodes: expected [event index or null, count, event index or "
                             "null]")
        for i in (saved[0], saved[2]):
            if i is not None and i >= len(events):
                raise ValueError("episodes: an event index beyond the events")
        self._skip = None if saved[0] is None else events[saved[0]]
        self._skip_start = saved[1]
        self._protect = None if saved[2] is None else events[saved[2]]
