"""An install on probation, and the fallback that undoes it.

After the supervisor installs a compensator (figures V-3/V-4), the loop is on probation for
``[supervisor] probation_s``. Two measured tests can undo the install (the fig V-4 "remove the
last mode", without waiting for sigma_I):

* at every sample, ``|y|`` above ``fallback_y_ratio`` times the largest ``|y|`` before the
  install, or ``|u|`` above ``fallback_u_ratio`` times the largest ``|u|`` (the protective-rule
  check of section V-E.3, its limits set from the record, in force only during the probation);
* at every decision instant, RMS(y_com - y) over the last decision interval above
  ``fallback_loss_ratio`` times its value before the install.

Both run inside the compiled step (:func:`~equivsys.controller.step.adaptive_step`): the first
as the protective-rule check on the tightened limits, the second as its probation test, which
also ends the probation and restores the limits in force before. Python acts only when a test
fails. :class:`Probation` holds what the compiled step does not (the install's action, time and
references), writes the compiled step's probation slots, and writes the rules' text.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass

import numpy as np

from equivsys.controller import step as _k
from equivsys.supervise.assembly import ModalModel
from equivsys.supervise.checks import simulation_error
from equivsys.supervise.config import SupervisorConfig

__all__ = ["Probation", "ProbationRecord", "probation_span", "fallback_estimate"]

_CF, _CI = _k.CF, _k.CI


@dataclass(frozen=True)
class ProbationRecord:
    """What an install on probation started from.

    Parameters
    ----------
    action : str
        The install: ``"redesign-regulator"``, ``"update-model"``, ``"add-mode"`` or
        ``"remove-mode"``.
    t0 : float
        Its time (s).
    y_ref, u_ref : float
        The largest ``|y|`` and ``|u|`` before it (the fallback limits' references).
    rho : float
        The regulator weight before it (restored by a fallback).
    sigma_i_prev : float
        The supervisor's previous sigma_I before it (restored by a fallback).

    Examples
    --------
    >>> ProbationRecord("add-mode", 50.0, 1.2, 3.0, 1.0, np.inf).action
    'add-mode'
    """

    action: str
    t0: float
    y_ref: float
    u_ref: float
    rho: float
    sigma_i_prev: float

    def undone(self) -> str:
        """The ``action`` text of the ``fallback`` event that undoes this install.

        Returns
        -------
        str
            E.g. ``"add-mode of t = 50 undone: the compensator before it is back"``.
        """
        return f"{self.action} of t = {self.t0:g} undone: the compensator before it is back"


def probation_span(cfg: SupervisorConfig) -> float:
    """How long an install stays on probation (s): ``probation_s``, or, when negative, the wait
    before the next change of the decision logic (``rewait_s``, else ``wait_s``).

    Parameters
    ----------
    cfg : SupervisorConfig
        The supervisor's settings.

    Returns
    -------
    float
        The span (s; 0 or less: no probation).

    Examples
    --------
    >>> probation_span(SupervisorConfig(probation_s=-1.0, wait_s=10.0, rewait_s=-1.0))
    10.0
    """
    span = float(cfg.probation_s)
    if span < 0:
        span = cfg.rewait_s if cfg.rewait_s >= 0 else cfg.wait_s
    return float(span)


def fallback_estimate(xh_bad: np.ndarray, model: ModalModel, records: tuple | None, seg: int,
                      *, new_space: bool) -> np.ndarray:
    """The state estimate the compensator put back by a fallback starts from.

    The estimates the undone compensator retained (its first ``model.n`` entries, zeros for
    blocks it did not have); or, when the undone install was a whole model realized in another
    state space (``new_space``; a realization of chapter IV is defined only up to a change of
    coordinates), the state ``model`` fits to the recorded window, zeros when it cannot.

    Parameters
    ----------
    xh_bad : ndarray, shape (n_bad,)
        The undone compensator's estimate.
    model : ModalModel
        The design model coming back.
    records : tuple of ndarray or None
        The window's ``(Y, U)`` (oldest first).
    seg : int
        Samples of the simulation-error segment (``validate_segment_s / dt``).
    new_space : bool
        Whether the undone install changed the state space (a whole-model realization).

    Returns
    -------
    ndarray, shape (model.n,)
        The estimate.

    Examples
    --------
    >>> from equivsys.supervise.assembly import Block
    >>> mm = ModalModel([Block(np.eye(1), np.ones((1, 1)), np.ones((1, 1)))], 0.1)
    >>> fallback_estimate(np.array([0.5, 2.0]), mm, None, 10, new_space=False).tolist()
    [0.5]
    """
    n = model.n
    if new_space:
        xh = np.zeros(n)
        if records is not None and records[0].shape[0] >= seg:
            try:
                xh = simulation_error(*model.assemble(), records[0], records[1], seg).state
            except (ValueError, np.linalg.LinAlgError):
                pass
        return xh
    if n <= xh_bad.size:  # the retained estimates (blocks appended, or same model)
        return xh_bad[:n]
    return np.concatenate([xh_bad, np.zeros(n - xh_bad.size)])


class Probation:
    """The probation of the last install, over a controller's compiled arrays.

    Parameters
    ----------
    cf : ndarray, shape (len(CF),)
        The controller's float slots (:data:`equivsys.controller.step.CF`), shared.
    ci : ndarray of int64, shape (len(CI),)
        Its integer slots (:data:`equivsys.controller.step.CI`), shared.

    Examples
    --------
    >>> from equivsys.controller.step import CF, CI
    >>> cf, ci = np.zeros(len(CF)), np.zeros(len(CI), dtype=np.int64)
    >>> cf[CF["u_limit"]] = cf[CF["y_limit"]] = np.inf
    >>> p = Probation(cf, ci)
    >>> cfg = SupervisorConfig(logic="model-building", probation_s=5.0)
    >>> p.start(cfg, "add-mode", 50.0, 0.05, 0.1, np.inf, 1.0, 2.0, 4.0)
    True
    >>> p.active.action, p.limits(), float(cf[CF["y_limit"]])
    ('add-mode', (inf, inf), 5.0)
    >>> p.end().t0, p.active, float(cf[CF["y_limit"]])
    (50.0, None, inf)
    """

    def __init__(self, cf: np.ndarray, ci: np.ndarray) -> None:
        self._cf, self._ci = cf, ci
        self._rec: ProbationRecord | None = None

    @property
    def active(self) -> ProbationRecord | None:
        """The install on probation, or None (ended here, or by the compiled step at its end).
        """
        if self._rec is not None and not self._ci[_CI["prob_on"]]:
            self._rec = None  # the compiled step ended it (and restored the limits)
        return self._rec

    def limits(self) -> tuple[float, float]:
        """``(u_limit, y_limit)`` in force outside the probation (given or derived).

        Returns
        -------
        tuple of float
            While a probation runs, the limits it will restore; else those in force.
        """
        if self.active is None:
            return float(self._cf[_CF["u_limit"]]), float(self._cf[_CF["y_limit"]])
        return float(self._cf[_CF["prob_ulim"]]), float(self._cf[_CF["prob_ylim"]])

    def start(self, cfg: SupervisorConfig, action: str, t: float, dt: float, loss_ref: float,
              sigma_i_prev: float, rho: float, y_ref: float, u_ref: float) -> bool:
        """Put the install just made on probation (nothing when the span is 0 or no logic).

        Parameters
        ----------
        cfg : SupervisorConfig
            The supervisor's settings (span and ratios).
        action : str
            The install's action.
        t : float
            Its time (s).
        dt : float
            Sample period (s).
        loss_ref : float
            RMS(y_com - y) since the previous change, before the install.
        sigma_i_prev, rho : float
            The supervisor's previous sigma_I and regulator weight before the install.
        y_ref, u_ref : float
            The largest ``|y|`` and ``|u|`` before the install.

        Returns
        -------
        bool
            True when a probation started.
        """
        span = probation_span(cfg)
        if span <= 0 or cfg.logic == "none":
            return False
        cf, ci = self._cf, self._ci
        y_lim = cfg.fallback_y_ratio * y_ref if y_ref > 0 else float("inf")
        u_lim = cfg.fallback_u_ratio * u_ref if u_ref > 0 else float("inf")
        self._rec = ProbationRecord(action, float(t), float(y_ref), float(u_ref), float(rho),
                                    float(sigma_i_prev))
        ci[_CI["prob_on"]] = 1
        ci[_CI["prob_k_end"]] = int(round(t / dt)) + max(1, int(round(span / dt)))
        ci[_CI["prob_c"]] = 0
        ci[_CI["prob_protect"]] = int(bool(cfg.protect))
        cf[_CF["prob_s"]] = 0.0
        cf[_CF["prob_loss"]] = 0.0
        cf[_CF["prob_ratio"]] = cfg.fallback_loss_ratio
        cf[_CF["prob_ref"]] = float(max(loss_ref, 1e-300))
        # the limits in force before (given or derived), restored after
        cf[_CF["prob_ulim"]] = cf[_CF["u_limit"]]
        cf[_CF["prob_ylim"]] = cf[_CF["y_limit"]]
        cf[_CF["y_limit"]] = min(cf[_CF["prob_ylim"]], y_lim)
        cf[_CF["u_limit"]] = min(cf[_CF["prob_ulim"]], u_lim)
        ci[_CI["protect"]] = int(cfg.protect or np.isfinite(y_lim) or np.isfinite(u_lim))
        return True

    def end(self) -> ProbationRecord | None:
        """End the probation: back to the limits in force before it.

        Returns
        -------
        ProbationRecord or None
            The probation just ended (None when none ran).
        """
        rec = self.active
        if rec is None:
            return None
        cf, ci = self._cf, self._ci
        self._rec = None
        ci[_CI["prob_on"]] = 0
        cf[_CF["y_limit"]] = cf[_CF["prob_ylim"]]
        cf[_CF["u_limit"]] = cf[_CF["prob_ulim"]]
        ci[_CI["protect"]] = ci[_CI["prob_protect"]]
        return rec

    def breach_rule(self, cfg: SupervisorConfig, umax: float, ymax: float) -> str | None:
        """The fallback rule when a protective-rule check fired on the probation's limits only.

        Parameters
        ----------
        cfg : SupervisorConfig
            The supervisor's settings (``protect`` and the fallback ratios).
        umax, ymax : float
            ``max |u|`` and ``max |y|`` of the sample.

        Returns
        -------
        str or None
            The rule's text; None when there is no probation or a configured limit fired (the
            protective rule acts, and the probation ends).
        """
        rec = self.active
        if rec is None:
            return None
        u_lim, y_lim = self.limits()
        if cfg.protect and (umax >= u_lim or ymax > y_lim):
            return None
        if umax >= self._cf[_CF["u_limit"]]:
            what, ratio, ref, val = "|u|", cfg.fallback_u_ratio, rec.u_ref, umax
        else:
            what, ratio, ref, val = "|y|", cfg.fallback_y_ratio, rec.y_ref, ymax
        return (f"{what} = {val:.3g} above {ratio:g} x the largest {what} before the install "
                f"({ref:.3g})")

    def loss_rule(self) -> str:
        """The text of a failed loss test (the compiled step's :data:`~equivsys.controller.
        step.FALLBACK`).

        Returns
        -------
        str
            The rule.
        """
        cf = self._cf
        return (f"RMS(y_com - y) = {cf[_CF['prob_loss']]:.3g} over the last decision interval, "
                f"above {cf[_CF['prob_ratio']]:g} x {cf[_CF['prob_ref']]:.3g} before the "
                f"install")

    def saved(self) -> dict | None:
        """The probation's plain form (its slots are saved with the compiled arrays).

        Returns
        -------
        dict or None
            The record's fields; None when no probation runs.
        """
        rec = self.active
        return None if rec is None else asdict(rec)

    def restore(self, rec: ProbationRecord | None) -> None:
        """Take back a saved probation (the compiled arrays already restored).

        Parameters
        ----------
        rec : ProbationRecord or None
            The record, or None when none ran.

        Raises
        ------
        ValueError
            When the record and the arrays' probation flag disagree.
        """
        if (rec is None) != (not self._ci[_CI["prob_on"]]):
            raise ValueError("probation: the saved record and the ci prob_on flag disagree")
        self._rec = rec
