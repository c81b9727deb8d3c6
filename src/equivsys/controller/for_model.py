"""A ready adaptive controller for a nominal model of one's own plant (no scenario file).

:meth:`AdaptiveController.for_model <equivsys.controller.AdaptiveController.for_model>`
delegates here. :func:`plan_for_model` turns a nominal model -- an equivsys ``StateSpace`` or
``ArmaModel`` (realized by the method of eqs 4.41-4.53), a python-control or ``scipy.signal``
system; continuous (discretized with a zero-order hold at ``dt``, the PHIGEN of Table I-2,
every mode below the Nyquist frequency ``pi / dt``) or discrete at ``dt`` -- into every part
of the controller of figures I-9 and V-2, each derived by a rule stated here:

The modes and their coordinates are those of :mod:`equivsys.controller.nominal`.

**Design weights** (chapter V: the Kalman predictor eqs 5.7/5.8, the output regulator
eqs 5.10-5.14 with the cost ``sum rho_C |y|^2 + |u|^2``). Changing the units of ``u`` by a
factor ``b_u`` and those of ``y`` by ``a_y`` multiplies the model's gain ``g`` by
``a_y / b_u``; the cost ``(RHO_C / g^2) |y|^2 + |u|^2`` is then only multiplied by ``b_u^2``,
so the optimal regulator is the same. Hence

* ``rho_regulator = RHO_C / g^2`` and ``rho_filter = RHO_K`` (in the output-unit coordinates),
  ``Qu = I``;
* ``g`` is :func:`~equivsys.controller.limits.model_gain`: the largest singular value of the
  model's DC gain ``H (I - Phi)^-1 Gamma``, or, when the model has a pole at z = 1 (a rigid
  body, an integrator), of its frequency response at half its slowest non-zero natural
  frequency.

**Signal scales and step sizes** (the YNORM/UNORM of Appendix II, eqs 2.38/2.40). There is no
normalized LMS in equivsys: the identifier's scales make its signals of order one instead,
``y_scale = y_amp`` (the command amplitude) and ``u_scale = u_ref`` (the control a command of
that amplitude asks for, :func:`~equivsys.controller.limits.reference_control`), and the step
size in those units is ``mu = MU / n_w``, ``n_w`` the number of adapted weights per output
(an LMS converges for ``0 < mu < 1 / trace E[x x']``; with regressors of order one the trace is
about ``n_w``). ``MU = 0.0125``, a quarter of the stability bound's 0.05: the Gamma of eq 4.42
depends on the numerator through sums like the DC gain ``sum(beta) / (1 - sum(alpha))``, where
at 20 samples per second the ``beta_i`` nearly cancel (on a 2 and 7 rad/s plant
``|sum(beta)| / sum|beta_i| = 0.013``), so the filter's misadjustment under sensor noise is
amplified into Gamma and the setpoint gain F; a smaller step trades speed for that noise.

**Supervisor** (figures V-3, V-4; section V-E). The time scale ``T_ref`` is the natural period
``2 pi / |s|`` of the model's slowest mode not at s = 0 (with every pole at s = 0: ``100 dt``).
Decisions every ``T_ref / 4`` (at least one sample); ``T_wait = 10 T_ref`` before the first
model change and ``5 T_ref`` before each later one; the parameter-rate test over ``T_c = 2
T_ref``; ``T_div = 2 T_ref``; loss of control after ``T_ref / 4`` beyond ``loss_limit``.
sigma_c (eq 5.34) is divided by ``2 y_amp`` (:data:`MERIT`, the chapter VI calibration); its
goal is ``GOAL_FACTOR`` (1.25) times what the nominal compensator achieves on the nominal model
under the command (:mod:`equivsys.controller.calibrate`): the supervisor acts when tracking
since the last change is clearly worse than the nominal design on an exact model, and leaves a
loop that is as good alone. The goal, not a count, limits the changes (``max_changes = 1000``).
Because sigma_c is measured since the last change (eq 5.34), a fault after a long good stretch
raises it slowly: a loss that makes tracking worse is seen only when the stretch since the
fault outweighs the good one before it, and one that makes it less than ``GOAL_FACTOR`` times
worse than the nominal design never is (the loop is then left alone by design);
``merit_window_s`` (opt-in) measures the figures of merit over a sliding window instead, so
that a fault shows within that span. The trace (:attr:`AdaptiveController.trace`) shows sigma_c
at every decision instant against ``cfg.sigma_c_goal``. With an ``"lms"`` identifier (the whole
denominator known and held, VI-A) the logic is figure V-3 with the Gamma update; with
``"imlms"`` it is figure V-4, adding up to one mode per mode not in ``known_modes`` (at least
one), each stage starting at the omitted nominal mode's denominator when it is second order. A
compensator designed on some of the modes must hold the whole nominal model (else the omitted
modes matter: refused, naming ``known_modes``). The protective rules of section V-E.3 are on;
``u_limit``, ``y_limit`` and ``loss_limit`` default to the rules of
:mod:`equivsys.controller.limits`: ``U_FACTOR u_ref``, ``Y_FACTOR y_amp`` and ``LOSS_FACTOR
y_amp`` (10, 10 and 100 times: ten times the control a command asks for, ten times the command
range, and a hundred times it).

:func:`adaptive_identifier` is the one place where the adaptive controller's filter is formed
from its model; the scenario builders (:func:`equivsys.scenarios.build.
build_adaptive_identifier`) call it too.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numpy.typing import ArrayLike

from equivsys.controller.calibrate import (
    GOAL_FACTOR,
    GOAL_FLOOR,
    as_command,
    default_command,
    nominal_sigma_c,
)
from equivsys.controller.consistency import merit_window_samples
from equivsys.controller.limits import U_FACTOR, model_gain, reference_control
from equivsys.controller.nominal import (
    NominalMode,
    discrete_model,
    modal_form,
    named_error,
    nominal_modes,
    positive_number,
)
from equivsys.design import Compensator, design_compensator
from equivsys.identify import IMLMS, LMS
from equivsys.models import StateSpace, theoretical_arma
from equivsys.supervise.assembly import ModalModel, known_numerator, prior_numerator
from equivsys.supervise.config import SupervisorConfig

__all__ = ["NominalMode", "ForModelPlan", "nominal_modes", "plan_for_model",
           "adaptive_identifier", "RHO_C", "RHO_K", "MU", "P_INCREMENT"]

#: Regulator output weight per unit squared gain (``rho_C = RHO_C / g^2``).
RHO_C = 100.0
#: Kalman process-noise weight, states in output units (``rho_K``).
RHO_K = 100.0
#: LMS step size times the number of adapted weights, in YNORM/UNORM units.
MU = 0.0125
#: Order of each IMLMS increment (one second-order mode per stage, section II-F).
P_INCREMENT = 2
#: sigma_c divisor (eq 5.34): twice the command amplitude, the calibration of chapter VI.
MERIT = "2y_amp"

_IDENTIFIERS = ("imlms", "lms")


#: The keys of ``design`` :func:`plan_for_model` accepts (the weights it derives, and the
#: set-point rule of :func:`~equivsys.design.design_compensator`).
DESIGN_KEYS = ("rho_filter", "rho_regulator", "Q", "Qu", "setpoint")


@dataclass
class ForModelPlan:
    """Every part of the controller :func:`plan_for_model` derived, and the numbers behind it.

    Parameters
    ----------
    model : ModalModel
        The initial design model (the known modes, in output-unit coordinates).
    compensator : Compensator
        Designed on ``model`` with ``design``.
    identifier : LMS or IMLMS
        The recursive identifier.
    supervisor : SupervisorConfig
        Decision logic, timers and limits.
    design : dict
        ``rho_filter``, ``rho_regulator`` (and any override).
    dt : float
        Sample period, s.
    y_amp : float
        Command amplitude, output units.
    update : {"gamma", "increment"}
        The model update.
    imlms_options : dict
        The options of the later IMLMS stages.
    probe : dict or None
        The known probe input.
    modes : list of NominalMode
        The nominal model's modes.
    known_modes : list of int
        The modes held fixed (1-based).
    gain : float
        ``g`` of the design weights (output units per input unit).
    time_scale : float
        ``T_ref``, s.
    mu : float
        The LMS step size in YNORM/UNORM units.
    u_ref : float
        ``u_scale``, input units.
    merit_normalization : str
        The sigma_c divisor (:data:`MERIT`).
    nominal_sigma_c : float
        sigma_c of the nominal compensator on the nominal model under the calibration command
        (:mod:`equivsys.controller.calibrate`); the goal is ``GOAL_FACTOR`` times it.
    merit_window_s : float or None
        The figures of merit's sliding window, s (None: since the last change).
    """

    model: ModalModel
    compensator: Compensator
    identifier: LMS | IMLMS
    supervisor: SupervisorConfig
    design: dict
    dt: float
    y_amp: float
    update: str
    imlms_options: dict
    probe: dict | None
    modes: list[NominalMode] = field(default_factory=list)
    known_modes: list[int] = field(default_factory=list)
    gain: float = 1.0
    time_scale: float = 1.0
    mu: float = MU
    u_ref: float = 1.0
    merit_normalization: str = MERIT
    nominal_sigma_c: float = float("nan")
    merit_window_s: float | None = None

    def arguments(self) -> dict[str, Any]:
        """The keyword arguments of :class:`~equivsys.controller.AdaptiveController`.

        Returns
        -------
        dict
            ``model``, ``compensator``, ``identifier``, ``supervisor``, ``design``, ``dt``,
            ``y_amp``, ``update``, ``imlms_options``, ``probe``, ``merit_normalization``,
            ``merit_window_s``.
        """
        return dict(model=self.model, compensator=self.compensator,
                    identifier=self.identifier, supervisor=self.supervisor,
                    design=dict(self.design), dt=self.dt, y_amp=self.y_amp,
                    update=self.update, imlms_options=dict(self.imlms_options),
                    probe=self.probe, merit_normalization=self.merit_normalization,
                    merit_window_s=self.merit_window_s)


# -- the identifier -----------------------------------------------------------------------------

def adaptive_identifier(model: ModalModel, update: str, *, mu: float = 0.005,
                        mu_alpha: ArrayLike | None = None, mu_beta: ArrayLike | None = None,
                        hold_denominator: bool = True, p: int = P_INCREMENT,
                        alpha0: ArrayLike | None = None, beta0: ArrayLike | None = None,
                        **common: Any) -> LMS | IMLMS:
    """The adaptive controller's recursive identifier over its design model.

    ``"gamma"`` (section VI-A): an LMS started at the model's ARMA coefficients (exact ZOH
    values, :func:`~equivsys.models.theoretical_arma`), its denominator held when
    ``hold_denominator``. ``"increment"`` (sections VI-B, VI-C): the first IMLMS stage over the
    model's denominator (eq 2.65), started at ``alpha0`` (zeros by default) and at the model's
    own numerator (:func:`~equivsys.supervise.assembly.prior_numerator`) unless ``beta0`` is
    given.

    Parameters
    ----------
    model : ModalModel
        The design model.
    update : {"gamma", "increment"}
        The controller's model update.
    mu : float
        LMS step size (``"gamma"``: the scalar of :class:`~equivsys.identify.LMS`).
    mu_alpha, mu_beta : float or array_like, optional
        Denominator and numerator step sizes (``"increment"``: required).
    hold_denominator : bool
        ``"gamma"``: freeze the denominator (``mu_alpha = 0``).
    p : int
        ``"increment"``: order of the increment.
    alpha0 : array_like, shape (p,), optional
        ``"increment"``: initial incremental denominator.
    beta0 : array_like, optional
        ``"increment"``: initial numerator (default: the model's).
    **common
        ``regressor``, ``normalization``, ``y_scale``, ``u_scale`` and ``dt`` of the filter
        (``dt`` required).

    Returns
    -------
    LMS or IMLMS
        A fresh filter.

    Examples
    --------
    >>> from equivsys.supervise.assembly import Block
    >>> m = ModalModel([Block(np.array([[0.9]]), np.array([[0.1]]), np.array([[1.0]]),
    ...                       known=True)], 0.1)
    >>> f = adaptive_identifier(m, "gamma", mu=0.01, dt=0.1)
    >>> f.alpha.tolist(), f.beta.ravel().round(6).tolist(), f.mu_alpha.tolist()
    ([0.9], [0.1], [0.0])
    """
    Phi, G, H = model.assemble()
    r, m = H.shape[0], G.shape[1]
    if update == "gamma":
        nominal = theoretical_arma(StateSpace(Phi, G, H, dt=common["dt"]))
        mu_a = 0.0 if hold_denominator else mu_alpha
        return LMS(nominal.n, m, r, mu, mu_alpha=mu_a, mu_beta=mu_beta, alpha0=nominal.alpha,
                   beta0=nominal.beta, **common)
    if update == "increment":
        known = model.alpha()
        a0 = np.zeros(p) if alpha0 is None else np.asarray(alpha0, dtype=float).reshape(p)
        b0 = prior_numerator(known_numerator(model), a0) if beta0 is None else beta0
        return IMLMS(known, p, m, r, mu_alpha, mu_beta, n_beta=known.size + p, alpha0=a0,
                     beta0=b0, **common)
    raise ValueError(f"update: expected gamma or increment, got {update!r}")


# -- the plan -----------------------------------------------------------------------------------

def _known(known_modes: Any, n_modes: int) -> list[int]:
    if known_modes is None:
        return list(range(1, n_modes + 1))
    if isinstance(known_modes, str | bytes) or not isinstance(known_modes, Sequence | np.ndarray):
        raise TypeError(f"known_modes: expected a sequence of mode numbers (1 to {n_modes}), "
                        f"got {type(known_modes).__name__}")
    out = []
    for v in known_modes:
        if isinstance(v, bool) or not isinstance(v, int | np.integer):
            raise TypeError(f"known_modes: expected integer mode numbers, got {v!r}")
        if not 1 <= int(v) <= n_modes:
            raise ValueError(f"known_modes: mode {v} does not exist; the model has {n_modes} "
                             f"mode{'s' if n_modes != 1 else ''} (numbers 1 to {n_modes}, "
                             f"see nominal_modes)")
        if int(v) in out:
            raise ValueError(f"known_modes: mode {v} is given twice")
        out.append(int(v))
    if not out:
        raise ValueError("known_modes: expected at least one known mode (the IMLMS adds modes "
                         "over a known part, section II-F)")
    return sorted(out)


def _time_scale(modes: list[NominalMode], dt: float) -> float:
    """``T_ref``: the natural period of the slowest mode not at s = 0 (else 100 dt)."""
    w = [m.omega for m in modes if m.omega * dt >= 1e-6]
    return 2.0 * math.pi / min(w) if w else 100.0 * dt


def plan_for_model(model: Any, dt: float, *, y_amp: float,
                   known_modes: Sequence[int] | None = None, identifier: str | None = None,
                   u_limit: float | None = None, y_limit: float | None = None,
                   mu: float | None = None, supervisor: dict[str, Any] | None = None,
                   design: dict[str, Any] | None = None,
                   probe: dict[str, Any] | None = None,
                   command: ArrayLike | None = None,
                   merit_window_s: float | None = None) -> ForModelPlan:
    """Derive every part of an adaptive controller from a nominal model (module docstring).

    Parameters
    ----------
    model : StateSpace, ArmaModel, or a python-control or scipy.signal system
        The nominal model, ``m`` inputs and ``r`` outputs, strictly proper: continuous
        (discretized with a zero-order hold at ``dt``) or discrete with sample period ``dt``.
    dt : float
        Sample period, s.
    y_amp : float
        Command amplitude, output units (> 0): sets the identifier's output scale, the
        limits and the normalization of sigma_c (eq 5.34).
    known_modes : sequence of int, optional
        1-based numbers of the modes (:func:`nominal_modes`) the design model starts with and
        the IMLMS holds fixed (default: all).
    identifier : {"lms", "imlms"}, optional
        ``"lms"``: the whole denominator known and held, Gamma re-estimated (VI-A, figure
        V-3); ``"imlms"``: modes added over the known ones (VI-B, figure V-4). Default:
        ``"lms"`` when every mode is known, else ``"imlms"``.
    u_limit, y_limit : float, optional
        Control and output magnitude limits (default: :mod:`equivsys.controller.limits`).
    mu : float, optional
        LMS step size in YNORM/UNORM units (default ``MU / n_w``).
    supervisor : dict, optional
        :class:`~equivsys.supervise.config.SupervisorConfig` fields that replace the derived
        ones.
    design : dict, optional
        ``rho_filter``, ``rho_regulator``, ``Q``, ``Qu``, ``setpoint`` replacing the derived
        weights.
    probe : dict, optional
        Known probe input (:func:`~equivsys.probe.probe_schedule`).
    command : array_like, shape (N,) or (N, r), optional
        Samples at ``dt`` of the command the controller is meant to follow; the sigma_c goal
        is calibrated on it (:mod:`equivsys.controller.calibrate`). Default: a +-``y_amp``
        square wave of period ``8 T_ref``.
    merit_window_s : float, optional
        Sliding window of the figures of merit, s (:class:`~equivsys.controller.
        AdaptiveController`); the nominal sigma_c is then the largest over the windows of the
        calibration command, so that the goal is met by the nominal loop at every phase.

    Returns
    -------
    ForModelPlan
        The parts and the numbers behind them.

    Raises
    ------
    TypeError, ValueError
        A bad argument, named.

    Examples
    --------
    >>> from equivsys.systems import modal_plant
    >>> sys = modal_plant([{"omega": 2.0, "zeta": 0.02, "b": 4.0, "h": 1.0}])
    >>> plan = plan_for_model(sys, 0.05, y_amp=1.0)
    >>> plan.update, plan.supervisor.logic, round(plan.time_scale, 3)
    ('gamma', 'restructure', 3.142)
    """
    dt = positive_number(dt, "dt")
    y_amp = positive_number(y_amp, "y_amp")
    if identifier is not None and identifier not in _IDENTIFIERS:
        raise ValueError(f"identifier: expected 'imlms' or 'lms', got {identifier!r}")
    for name, v in (("u_limit", u_limit), ("y_limit", y_limit)):
        if v is not None:
            positive_number(v, name)
    if mu is not None:
        mu = positive_number(mu, "mu")
    for name, table in (("supervisor", supervisor), ("design", design)):
        if table is not None and not isinstance(table, dict):
            raise TypeError(f"{name}: expected a dict of settings, got {type(table).__name__}")
    bad = sorted(set(design or {}) - set(DESIGN_KEYS), key=str)
    if bad:
        raise ValueError(f"design: unknown keys {bad}; expected some of {list(DESIGN_KEYS)}")
    d = discrete_model(model, dt)
    cmd = None if command is None else as_command(command, d.H.shape[0])
    blocks, modes = modal_form(d)
    known = _known(known_modes, len(modes))
    if identifier is None:
        identifier = "lms" if len(known) == len(modes) else "imlms"
    if identifier == "lms" and len(known) != len(modes):
        raise ValueError("known_modes: an 'lms' identifier holds the whole nominal denominator "
                         "(the Gamma update of section VI-A); leave known_modes out, or use "
                         "identifier='imlms' to add the other modes")
    unknown = [i for i in range(1, len(modes) + 1) if i not in known]
    design_model = ModalModel([blocks[i - 1] for i in known], dt)
    for b, i in zip(design_model.blocks, known, strict=True):
        b.label = f"mode {i} (nominal)" if modes[i - 1].label != "rigid body" else "rigid body"
    Phi, G, H = design_model.assemble()
    gain = model_gain(d.A, d.B, d.H)
    weights: dict[str, Any] = {"rho_filter": RHO_K, "rho_regulator": RHO_C / gain ** 2}
    weights.update(design or {})
    try:
        comp = design_compensator(Phi, G, H, weights["rho_filter"], weights["rho_regulator"],
                                  Q=weights.get("Q"), Qu=weights.get("Qu"),
                                  setpoint=weights.get("setpoint", "pinv"))
    except (TypeError, ValueError, ArithmeticError, np.linalg.LinAlgError) as exc:
        raise named_error(exc, "design") from exc
    if not comp.is_stable():
        raise ValueError("design: the compensator designed on the nominal model is not stable "
                         "on it; give other weights in design")
    if len(known) < len(modes):
        radius = float(np.max(np.abs(comp.closed_loop_poles((d.A, d.B, d.H)))))
        if not radius < 1.0:
            raise ValueError(f"known_modes: the compensator designed on modes {known} does not "
                             f"hold the whole nominal model (closed-loop |z| = {radius:.4g}): "
                             f"the omitted modes matter; include them, or give a softer "
                             f"design (a smaller design['rho_regulator'])")
    u_ref = reference_control(Phi, G, H, comp.F, y_amp)
    if not u_ref > 0:
        u_ref = y_amp / gain
    update = "gamma" if identifier == "lms" else "increment"
    p = P_INCREMENT
    m = G.shape[1]
    n_w = comp.n * m if update == "gamma" else p + (design_model.n + p) * m
    mu_n = MU / n_w if mu is None else mu
    common: dict[str, Any] = {"y_scale": y_amp, "u_scale": u_ref, "dt": dt}
    # the prior of each later stage: the next omitted nominal mode (second-order ones)
    priors: list[float] = []
    for i in unknown:
        b = blocks[i - 1]
        priors.extend(b.alpha.tolist() if b.Phi.shape[0] == p else [0.0] * p)
    imlms: dict[str, Any] = {"p": p, "mu_alpha": mu_n, "mu_beta": mu_n, "y_scale": y_amp,
                             "u_scale": u_ref}
    if priors:
        imlms["alpha0"] = priors
    try:
        if update == "gamma":
            ident = adaptive_identifier(design_model, "gamma", mu=mu_n, mu_beta=mu_n, **common)
        else:
            a0 = priors[:p] if priors else None
            ident = adaptive_identifier(design_model, "increment", mu_alpha=mu_n, mu_beta=mu_n,
                                        p=p, alpha0=a0, **common)
    except (TypeError, ValueError) as exc:
        raise named_error(exc, "identifier") from exc
    T = _time_scale(modes, dt)
    if cmd is None:
        cmd = default_command(dt, T, y_amp, H.shape[0])
    window = merit_window_samples(merit_window_s, dt)
    s_nom = nominal_sigma_c(comp, d.A, d.B, d.H, cmd, y_amp, MERIT, window=window)
    every = max(dt, round(T / 4.0 / dt) * dt)
    cfg: dict[str, Any] = {
        "logic": "restructure" if update == "gamma" else "model-building",
        "decision_interval_s": every, "wait_s": 10.0 * T, "rewait_s": 5.0 * T,
        "convergence_window_s": 2.0 * T, "t_div_s": 2.0 * T, "loss_duration_s": every,
        "n_max": max(1, len(unknown)), "max_changes": 1000, "protect": True,
        "sigma_c_goal": max(GOAL_FLOOR, GOAL_FACTOR * s_nom),
        "u_limit": U_FACTOR * u_ref if u_limit is None else float(u_limit), "y_limit": y_limit,
    }
    cfg.update(supervisor or {})
    try:
        sup = SupervisorConfig.from_dict(cfg)
        sup.decision_ticks(dt)  # a whole number of samples (>= 1)
    except (TypeError, ValueError) as exc:
        raise named_error(exc, "supervisor") from exc
    return ForModelPlan(design_model, comp, ident, sup, weights, dt, y_amp, update, imlms,
                        probe, modes, known, gain, T, mu_n, u_ref, MERIT, s_nom,
                        None if merit_window_s is None else float(merit_window_s))
