"""The known probe input of an adaptive controller: its schedule, its start and stop events.

A deterministic excitation added to the compensator's control, pulses or doublets on one input
at a time, alternating between the inputs, during a time window
(:func:`~equivsys.probe.probe_schedule`). The applied control ``u = u_comp + probe`` is what
the Kalman estimator and the identifier see (section VI-B MIMO). :class:`ProbeInput` holds the
schedule, writes the compiled step's probe slots (``ci[probe_on]`` and the sample's value) and
records the probe's start and stop as events of the run record.
"""

from __future__ import annotations

import numpy as np

from equivsys.controller import step as _k
from equivsys.probe import probe_value

__all__ = ["ProbeInput"]

_PROBE_ON = _k.CI["probe_on"]


class ProbeInput:
    """A probe schedule (or none) over a controller's compiled slots.

    Parameters
    ----------
    schedule : dict or None
        From :func:`~equivsys.probe.probe_schedule` (None: no probe).
    ci : ndarray of int64, shape (len(CI),)
        The controller's integer slots (:data:`equivsys.controller.step.CI`), shared.
    probe_u : ndarray, shape (m,)
        The compiled state's probe value of the sample, shared.

    Attributes
    ----------
    pending : bool
        A schedule is set and has not ended: :meth:`sample` must run before each sample.

    Examples
    --------
    >>> from equivsys.controller.step import CI
    >>> from equivsys.probe import probe_schedule
    >>> ci, pu = np.zeros(len(CI), dtype=np.int64), np.zeros(1)
    >>> pr = ProbeInput(probe_schedule({"amplitude": 0.1, "pulse_s": 1.0, "period_s": 2.0,
    ...                                 "until_s": 0.1}, 1, 0.05), ci, pu)
    >>> events = []
    >>> for k in range(3):
    ...     pr.sample(events, k, 0.05)
    >>> [(e["kind"], e["k"]) for e in events], pr.finished
    ([('probe-start', 0), ('probe-stop', 2)], True)
    """

    def __init__(self, schedule: dict | None, ci: np.ndarray, probe_u: np.ndarray) -> None:
        self._ci, self._u = ci, probe_u
        self._on = False  # the probe acted at the last sample
        self._done = False  # its schedule has ended (stop recorded)
        self.pending = False
        self.schedule = schedule

    @property
    def schedule(self) -> dict | None:
        """The schedule (None: no probe)."""
        return self._schedule

    @schedule.setter
    def schedule(self, value: dict | None) -> None:
        self._schedule = value
        self.pending = value is not None and not self._done

    @property
    def finished(self) -> bool:
        """True when no probe is set, or its schedule has ended (stop recorded)."""
        return self._schedule is None or self._done

    def _set_done(self, done: bool) -> None:
        self._done = done
        self.pending = self._schedule is not None and not done

    def sample(self, events: list, k: int, dt: float) -> None:
        """The probe of sample ``k``: its value in the slots, and its start or stop event.

        Parameters
        ----------
        events : list of dict
            The run record's events (appended to).
        k : int
            The sample's index.
        dt : float
            Sample period, s.
        """
        pr = self._schedule
        if pr is None:
            return
        p = probe_value(pr, k)
        on = p is not None
        if on != self._on:
            if on:
                rule = (f"probe schedule: {pr['shape']}s of {pr['pulse_s']:g} s every "
                        f"{pr['period_s']:g} s, inputs in turn, amplitude "
                        f"{np.round(pr['amplitude'], 6).tolist()}")
            else:
                rule = f"probe schedule: until_s = {pr['until_s']:g}"
            events.append({"t": k * dt, "k": k, "kind": "probe-start" if on
                           else "probe-stop", "rule": rule})
            self._on = on
            self._set_done(not on)
        self._ci[_PROBE_ON] = int(on)
        if on:
            self._u[:] = p

    def replace(self, events: list, new: dict | None, k: int, dt: float) -> None:
        """Replace the schedule by ``new`` (None: off) from sample ``k`` on.

        A running probe's ``probe-stop`` is recorded at ``k``; a schedule that has already
        ended at ``k`` is finished at once (it never acts).

        Parameters
        ----------
        events : list of dict
            The run record's events (appended to).
        new : dict or None
            From :func:`~equivsys.probe.probe_schedule`.
        k : int
            The next sample's index.
        dt : float
            Sample period, s.
        """
        if self._schedule is not None and self._on:  # a running probe ends before k
            events.append({"t": k * dt, "k": k, "kind": "probe-stop",
                           "rule": "probe replaced" if new is not None
                           else "probe switched off"})
        self._on = False
        self._ci[_PROBE_ON] = 0
        self._schedule = new
        self._set_done(new is not None and 0 <= new["until_k"] <= k)

    def saved(self) -> tuple[dict | None, bool, bool]:
        """The schedule and its flags: ``(schedule, on, done)``.

        Returns
        -------
        tuple
            The schedule (or None), whether the probe acted at the last sample, whether its
            schedule has ended.
        """
        return self._schedule, self._on, self._done

    def restore(self, schedule: dict | None, on: bool, done: bool) -> None:
        """Take back :meth:`saved` (the compiled slots already restored).

        Parameters
        ----------
        schedule : dict or None
            The schedule.
        on, done : bool
            Its flags.
        """
        self._schedule = schedule
        self._on = bool(on)
        self._set_done(bool(done))
