"""Supervisor configuration and state shared by the logic of figures V-3 and V-4.

The decision functions live in :mod:`~equivsys.supervise.restructure` (fig V-3) and
:mod:`~equivsys.supervise.model_building` (fig V-4).

Both are pure functions of a :class:`SupervisorState` snapshot (figures of merit, timers,
convergence and divergence flags) and a :class:`SupervisorConfig`; they return the name of the
action and the rule that fired. The controller carries the action out. All gates are plain
numbers: the logic of both figures is written once, as :func:`decision_code`, which the Python
decision functions and the adaptive controller's compiled step evaluate alike.

Figure V-3 (restructurable control, fixed model order)::

    if diverging:                       reinitialize the identifier
    if t - t_mod < T_wait:              wait
    if sigma_c <= goal:                 nothing
    if sigma_I <= sigma_I_max:          redesign the regulator only
    if not converged:                   wait
    else:                               update the model -> realize -> design -> install

Figure V-4 (model building, one mode at a time)::

    if t - t_mod < T_wait:              wait
    if sigma_c <= goal:                 nothing
    if sigma_I > g_I * sigma_I_prev:    remove the last mode
    elif sigma_I <= sigma_I_max:        redesign the regulator only
    elif modes < n_max and converged:   add the IMLMS mode -> realize -> design -> install
    else:                               wait
"""

from __future__ import annotations

import math
from dataclasses import dataclass, fields

import numba as nb

from equivsys._codegen import formula
from equivsys.state import Reader, register

__all__ = ["SupervisorConfig", "SupervisorState", "ACTIONS", "RULES", "QUIET", "decision_code",
           "code_of", "INSTALL_CHECKS_OFF"]

ACTIONS = ("none", "wait", "reinit-identifier", "redesign-regulator", "update-model",
           "add-mode", "remove-mode")


#: ``[supervisor]`` settings that switch off every install check and the probation added to
#: the thesis's own tests (the pole/zero and convergence checks of section V-E.3 stay as
#: configured): the supervisor as chapter V specifies it. Finite values, so that they also
#: fit a scenario file.
INSTALL_CHECKS_OFF = {"validate_ratio": 1e9, "min_updates_per_parameter": 0.0,
                      "stability_margin": 0.0, "identified_check": "off", "gain_margin": 1.0,
                      "current_tol": 1e9, "probation_s": 0.0}


#: Most samples between two decision instants (a run of 10^9 samples decides at least once;
#: the controller's counters are 64-bit integers).
MAX_DECISION_TICKS = 1_000_000_000


@register("supervisor-config")
@dataclass
class SupervisorConfig:
    """Thresholds and timers of the supervisor (section V-E defaults).

    Parameters
    ----------
    logic : {"restructure", "model-building", "none"}
        Figure V-3, figure V-4, or no adaptation.
    decision_interval_s : float
        Time between decisions, s, rounded to whole samples of the controller's period
        (:meth:`decision_ticks`): at least one sample period, or 0 (every sample).
    wait_s : float
        ``T_wait`` after a failure flag, or from ``start_s`` (VI-A: 50 s).
    rewait_s : float
        Wait after each later modification (negative: the same as ``wait_s``). VI-A keeps
        updating "as the identification improves" after the first install.
    sigma_c_goal : float
        Command-following goal (10 %).
    sigma_i_max : float
        sigma_I below which the model counts as adequate ("sigma_I small").
    sigma_lms_conv : float
        sigma_LMS above which the identifier has not converged (1e-1 normalized).
    sigma_lms_div : float
        sigma_LMS above which (for ``t_div_s``) the identifier is diverging.
    t_div_s : float
        ``T_div``.
    g_rho : float
        Factor on rho_C for "redesign the regulator only".
    g_i : float
        Growth of sigma_I that counts as "much larger" (remove the last mode).
    n_max : int
        Maximum number of identified modes to add.
    n_min : int
        Minimum number of blocks before the regulator is closed.
    max_changes : int
        Maximum number of model updates / redesigns (VI-A: 5).
    convergence_window_s : float
        ``T_c`` of the parameter rate-of-change test.
    convergence_tol : float
        Relative change that counts as converged.
    use_convergence : bool
        Require the rate-of-change test (else sigma_LMS alone).
    pole_zero : {"reject", "record", "off"}
        What a failed pole/zero check does.
    zero_max : float
        Zeros beyond this radius fail the check.
    controllability_tol : float
        Control influence below which an added mode is classified as uncontrollable.
    classify_noise : bool
        Treat uncontrollable added modes as sensor noise (VI-C case c).
    failure_at_s : float
        Time a failure is flagged (VI-A: 25 s; the thesis assumes it is sensed); negative:
        none.
    start_s : float
        No decision before this time (the first ``T_wait`` runs from here when no failure is
        flagged).
    protect : bool
        The protective rules of section V-E.3 (on by default; the thesis's reproductions
        switch them off, each scenario file saying why).
    u_limit : float or None
        The control's magnitude limit: honoured on every sample, and reaching it counts as
        saturation (protective rule 1). None: derived (:mod:`equivsys.controller.limits`;
        infinite with the rules off).
    y_limit : float or None
        Output magnitude beyond which, with the rules on, the compensator is replaced (rule
        1). None: derived (infinite with the rules off).
    loss_limit : float or None
        Output magnitude at which control is lost (always on): the run is ended cleanly with
        an event; a reading beyond ten times it is extreme (skipped like a non-finite one).
        None: derived (:mod:`equivsys.controller.limits`).
    loss_duration_s : float
        How long the output must stay beyond ``loss_limit`` (a single outlier is not a loss).
    growth_windows : int
        Control is also lost when the tracking error RMS(y_com - y) over a decision interval
        exceeds both twice that of the interval before and the command's RMS, this many
        intervals in a row (always on; 0: never).
    renormalize : bool
        With ``protect``: when the identifier's parameters blow up, set its scales to the
        largest ``|y|`` and ``|u|`` seen since its last restart, then restart it (section V-E.3).
    trace_limit : int
        Decision ticks kept in the controller's trace (older ones are dropped).
    protect_action : {"last-good", "open-loop"}
        What replaces the compensator: the last known-good one (the only choice for an
        open-loop unstable plant) or no control at all.
    validate_ratio : float
        Output-error validation of a model update before it is installed (``update =
        "gamma"`` and ``"increment"``): the new design model, driven by the recorded inputs of
        the last ``window_max`` samples with its initial state fitted per segment, must leave
        at most this fraction of the current model's simulation error (0.8: at least 20 %
        less). ``inf`` (or any huge number): off. See
        :func:`~equivsys.supervise.updates.screen_update`.
    validate_segment_s : float
        Segment length of that validation, s (one initial state fitted per segment).
    min_updates_per_parameter : float
        An identified update needs at least this many identifier updates since the filter's
        last (re)start per identified parameter (a mode whose numerator is still the restart
        value has Gamma exactly 0). 0: off.
    stability_margin : float
        The designed loop must have its regulator and estimator poles within
        ``|z| <= 1 - stability_margin`` on its model (section V-E.3 asks only ``< 1``).
    gain_margin : float
        A Gamma update or an added mode must keep the loop on its design model stable with
        the input gain scaled from ``1 / gain_margin`` to ``gain_margin``. 1 (the default):
        off -- the reproductions' own designs tolerate less than 2.5 (the helicopter's down
        to 0.47, the dutch roll's case b up to about 2.3) and 2 does not refuse the
        noise-biased spacecraft modes (docs/faults.md).
    identified_check : {"record", "reject", "off"}
        The new compensator in closed loop with the identified model itself (the combined
        IMLMS or LMS ARMA model, realized by chapter IV): record its spectral radius in the
        event, refuse the install when it is not below 1, or skip it.
    current_tol : float
        A mode added or a whole model realized must keep the current design model under
        control: the new compensator's loop with it has spectral radius at most
        ``1 + current_tol`` (the noise-free reproductions reach 1.0001). ``inf``: off. On a
        lightly damped structure it can refuse a correct added mode: the current model lacks
        that mode, and a design that uses it need not hold the model without it (section
        VI-B: the exact 3-mode design on the exact 2-mode model has radius 1.0088 at rho_C
        100), so ``spacecraft-model-building`` sets it to 1e9 (docs/chapter6.md).
    probation_s : float
        After each install the loop is on probation for this long (negative: the wait before
        the next change, ``rewait_s`` or ``wait_s``; 0: no probation). A failed probation
        restores the compensator and model installed before it (event ``fallback``).
    fallback_loss_ratio : float
        Probation fails when RMS(y_com - y) over one decision interval exceeds this multiple
        of its value since the previous change, measured at the install. ``inf``: off.
    fallback_y_ratio : float
        Probation fails at the first sample with ``|y|`` above this multiple of the largest
        ``|y|`` before the install (the protective rule of section V-E.3 on a limit set from
        the record). ``inf``: off.
    fallback_u_ratio : float
        The same on ``|u|``: above this multiple of the largest ``|u|`` before the install
        (an unstable loop shows in the control first). ``inf``: off.
    """

    logic: str = "none"
    decision_interval_s: float = 1.0
    wait_s: float = 50.0
    rewait_s: float = -1.0
    sigma_c_goal: float = 0.10
    sigma_i_max: float = 0.0
    sigma_lms_conv: float = 0.1
    sigma_lms_div: float = 10.0
    t_div_s: float = 5.0
    g_rho: float = 2.0
    g_i: float = 1.2
    n_max: int = 2
    n_min: int = 1
    max_changes: int = 5
    convergence_window_s: float = 10.0
    convergence_tol: float = 0.02
    use_convergence: bool = True
    pole_zero: str = "reject"
    zero_max: float = 3.0
    controllability_tol: float = 1e-4
    classify_noise: bool = False
    failure_at_s: float = -1.0
    start_s: float = 0.0
    protect: bool = True
    u_limit: float | None = None
    y_limit: float | None = None
    loss_limit: float | None = None
    loss_duration_s: float = 1.0
    growth_windows: int = 5
    protect_action: str = "last-good"
    trace_limit: int = 100_000
    renormalize: bool = False
    validate_ratio: float = 0.8
    validate_segment_s: float = 5.0
    min_updates_per_parameter: float = 10.0
    stability_margin: float = 1e-3
    gain_margin: float = 1.0
    identified_check: str = "record"
    current_tol: float = 2e-4
    probation_s: float = -1.0
    fallback_loss_ratio: float = 5.0
    fallback_y_ratio: float = 2.5
    fallback_u_ratio: float = 3.0

    def __post_init__(self) -> None:
        _check_robust_fields(self)

    def decision_ticks(self, dt: float) -> int:
        """Samples between decisions: ``decision_interval_s`` rounded to whole samples.

        Parameters
        ----------
        dt : float
            The controller's sample period, s (> 0).

        Returns
        -------
        int
            Samples between decision instants, >= 1 (``decision_interval_s = 0``: 1, every
            sample).

        Raises
        ------
        ValueError
            An interval that rounds to no sample (half a sample period or less: halves
            round to even), or of more than :data:`MAX_DECISION_TICKS` samples, naming
            ``supervisor.decision_interval_s``; a bad ``dt``.

        Examples
        --------
        >>> SupervisorConfig(decision_interval_s=1.0).decision_ticks(0.05)
        20
        >>> SupervisorConfig(decision_interval_s=1e-9).decision_ticks(0.05)
        Traceback (most recent call last):
        ...
        ValueError: supervisor.decision_interval_s: expected at least one sample period (0.05 s; \
the interval is rounded to whole samples) or 0 (every sample), got 1e-09
        """
        if isinstance(dt, bool) or not isinstance(dt, int | float) or not (
                math.isfinite(dt) and dt > 0):
            raise ValueError(f"dt: expected a positive sample period in seconds, got {dt!r}")
        interval = float(self.decision_interval_s)
        if interval / dt > MAX_DECISION_TICKS:
            raise ValueError(f"supervisor.decision_interval_s: expected at most "
                             f"{MAX_DECISION_TICKS:g} sample periods ({MAX_DECISION_TICKS * dt:g} "
                             f"s), got {self.decision_interval_s!r}")
        ticks = int(round(interval / dt))
        if interval > 0 and ticks < 1:
            raise ValueError(f"supervisor.decision_interval_s: expected at least one sample "
                             f"period ({dt:g} s; the interval is rounded to whole samples) or "
                             f"0 (every sample), got {self.decision_interval_s!r}")
        return max(1, ticks)

    @classmethod
    def from_dict(cls, d: dict) -> SupervisorConfig:
        """Build from a scenario's ``[supervisor]`` table (unknown keys are errors).

        Parameters
        ----------
        d : dict
            Key-value pairs named like the fields.

        Returns
        -------
        SupervisorConfig
            The configuration.
        """
        names = {f.name for f in fields(cls)}
        bad = set(d) - names
        if bad:
            raise ValueError(f"supervisor: unknown keys {sorted(bad)}")
        cfg = cls(**d)
        if cfg.logic not in ("restructure", "model-building", "none"):
            raise ValueError(f"supervisor.logic: expected restructure, model-building or none, "
                             f"got {cfg.logic!r}")
        if cfg.protect_action not in ("last-good", "open-loop"):
            raise ValueError(f"supervisor.protect_action: expected last-good or open-loop, "
                             f"got {cfg.protect_action!r}")
        if cfg.pole_zero not in ("reject", "record", "off"):
            raise ValueError(f"supervisor.pole_zero: expected reject, record or off, "
                             f"got {cfg.pole_zero!r}")
        for name in ("u_limit", "y_limit", "loss_limit"):
            v = getattr(cfg, name)
            if v is not None and (isinstance(v, bool) or not isinstance(v, int | float)
                                  or not v > 0):
                raise ValueError(f"supervisor.{name}: expected a positive number (inf: no "
                                 f"limit) or None (derived), got {v!r}")
        if isinstance(cfg.growth_windows, bool) or not isinstance(cfg.growth_windows, int) \
                or cfg.growth_windows < 0:
            raise ValueError(f"supervisor.growth_windows: expected an integer >= 0, got "
                             f"{cfg.growth_windows!r}")
        return cfg


    def state_dict(self) -> dict:
        """Every field (see :mod:`equivsys.state`).

        Returns
        -------
        dict
            Field name to value.

        Examples
        --------
        >>> SupervisorConfig.from_state_dict(SupervisorConfig(n_max=3).state_dict()).n_max
        3
        """
        return {f.name: getattr(self, f.name) for f in fields(self)}

    @classmethod
    def from_state_dict(cls, d) -> SupervisorConfig:
        """Rebuild from :meth:`state_dict`; each field must have its default's type.

        Parameters
        ----------
        d : dict
            The state dict.

        Returns
        -------
        SupervisorConfig
            The configuration.

        Examples
        --------
        >>> SupervisorConfig.from_state_dict({"logic": "restructure"}).logic
        'restructure'
        """
        r = Reader(d, "supervisor")
        vals: dict = {}
        for f in fields(cls):
            if f.name not in r.data:
                continue
            default = f.default
            if default is None:  # a limit: a number, or None for "derived"
                vals[f.name] = None if r.data[f.name] is None else \
                    r.float(f.name, finite=False)
            elif isinstance(default, bool):
                vals[f.name] = r.bool(f.name)
            elif isinstance(default, int):
                vals[f.name] = r.int(f.name)
            elif isinstance(default, float):
                vals[f.name] = r.float(f.name, finite=False)  # inf: a limit that is off
                if vals[f.name] != vals[f.name]:
                    raise r._fail(f.name, "a number, not NaN", vals[f.name])
            else:
                vals[f.name] = r.str(f.name)
        return cls.from_dict(vals)


def _check_robust_fields(c: SupervisorConfig) -> None:
    """The thresholds of the noise-robust model building (named errors)."""
    def number(name: str) -> float:
        v = getattr(c, name)
        if isinstance(v, bool) or not isinstance(v, int | float):
            raise TypeError(f"supervisor.{name}: expected a number, got {type(v).__name__}")
        v = float(v)
        if v != v:
            raise ValueError(f"supervisor.{name}: expected a number, got nan")
        return v

    if not 0 <= number("decision_interval_s") < float("inf"):
        raise ValueError(f"supervisor.decision_interval_s: expected a finite time >= 0 (0: "
                         f"every sample), got {c.decision_interval_s!r}")
    for name in ("validate_ratio", "fallback_loss_ratio", "fallback_y_ratio",
                 "fallback_u_ratio"):
        if not number(name) > 0:
            raise ValueError(f"supervisor.{name}: expected a ratio > 0 (inf: off), "
                             f"got {getattr(c, name)!r}")
    seg = number("validate_segment_s")
    if not (0 < seg < float("inf")):
        raise ValueError(f"supervisor.validate_segment_s: expected a finite length > 0, "
                         f"got {c.validate_segment_s!r}")
    mu = number("min_updates_per_parameter")
    if not (0 <= mu < float("inf")):
        raise ValueError(f"supervisor.min_updates_per_parameter: expected a finite number "
                         f">= 0, got {c.min_updates_per_parameter!r}")
    sm = number("stability_margin")
    if not 0 <= sm < 1:
        raise ValueError(f"supervisor.stability_margin: expected 0 <= margin < 1, "
                         f"got {c.stability_margin!r}")
    if not 1 <= number("gain_margin") < float("inf"):
        raise ValueError(f"supervisor.gain_margin: expected a finite factor >= 1 (1: off), "
                         f"got {c.gain_margin!r}")
    if not number("current_tol") >= 0:
        raise ValueError(f"supervisor.current_tol: expected a number >= 0 (inf: off), "
                         f"got {c.current_tol!r}")
    if number("probation_s") == float("inf"):
        raise ValueError("supervisor.probation_s: expected a finite time, got inf")
    if c.identified_check not in ("record", "reject", "off"):
        raise ValueError(f"supervisor.identified_check: expected record, reject or off, "
                         f"got {c.identified_check!r}")


@dataclass
class SupervisorState:
    """What the logic looks at, at one decision instant.

    Parameters
    ----------
    t : float
        Time, s.
    t_mod : float
        Time of the last modification (or of the failure flag).
    sigma_c : float
        Normalized command-following error since the last change.
    sigma_i : float
        Compensator-model prediction error.
    sigma_i_prev : float
        sigma_I just before the last model change (inf at start).
    sigma_lms : float
        Identifier prediction error (normalized units).
    converged : bool
        Parameter rate-of-change test passed.
    diverging : bool
        Divergence declared.
    modes_added : int
        Identified modes in the model.
    changes : int
        Model updates and redesigns so far.
    armed : bool
        Adaptation enabled (after a failure flag, or from the start).
    """

    t: float
    t_mod: float
    sigma_c: float
    sigma_i: float
    sigma_i_prev: float
    sigma_lms: float
    converged: bool
    diverging: bool
    modes_added: int
    changes: int
    armed: bool




#: ``(action, rule)`` of every decision code of :func:`decision_code`.
RULES = (
    ("none", "no failure flagged"),                                   # 0  V-3, not armed
    ("none", "not started"),                                          # 1  V-4, not armed
    ("reinit-identifier", "identifier diverging"),                    # 2
    ("wait", "time since last modification too short"),               # 3
    ("none", "sigma_c goal met"),                                     # 4
    ("none", "maximum number of changes reached"),                    # 5
    ("redesign-regulator", "sigma_c above goal, sigma_I small"),      # 6  V-3
    ("wait", "identifier not converged"),                             # 7  V-3
    ("update-model", "sigma_c above goal, model poor, identifier converged"),  # 8  V-3
    ("remove-mode", "sigma_I grew since the last mode was added"),    # 9  V-4
    ("redesign-regulator", "sigma_c large, sigma_I small"),           # 10 V-4
    ("none", "maximum model order reached"),                          # 11 V-4
    ("wait", "IMLMS not converged"),                                  # 12 V-4
    ("add-mode", "sigma_I large, IMLMS converged"),                   # 13 V-4
)

#: Decision codes whose action is "none" or "wait" (the controller has nothing to carry out).
QUIET = tuple(i for i, (a, _) in enumerate(RULES) if a in ("none", "wait"))


@formula
@nb.njit(cache=True, nogil=True, inline="always")
def decision_code(logic, t, t_mod, sigma_c, sigma_i, sigma_i_prev, sigma_lms, converged,
                  diverging, modes_added, changes, armed, wait_s, rewait_s, goal, max_changes,
                  sigma_i_max, sigma_lms_conv, use_convergence, g_i, n_max):
    """Figures V-3 (``logic`` 0) and V-4 (``logic`` 1) on plain numbers: the index of the
    action and rule in :data:`RULES` (the one source of both decision functions, also
    evaluated in the adaptive controller's compiled step)."""
    code = -1
    if not armed:
        code = 0 if logic == 0 else 1
    elif diverging:
        code = 2
    else:
        wait = wait_s if (changes == 0 or rewait_s < 0) else rewait_s
        if t - t_mod < wait:
            code = 3
        elif sigma_c <= goal:
            code = 4
        elif changes >= max_changes:
            code = 5
    if code < 0:
        not_conv = sigma_lms > sigma_lms_conv or (use_convergence and not converged)
        if logic == 0:
            if sigma_i <= sigma_i_max:
                code = 6
            elif not_conv:
                code = 7
            else:
                code = 8
        else:
            if modes_added > 0 and sigma_i > g_i * sigma_i_prev:
                code = 9
            elif sigma_i <= sigma_i_max:
                code = 10
            elif modes_added >= n_max:
                code = 11
            elif not_conv:
                code = 12
            else:
                code = 13
    return code


def code_of(s: SupervisorState, c: SupervisorConfig, logic: int) -> int:
    """:func:`decision_code` of a snapshot and a configuration (``logic``: 0 = V-3, 1 = V-4).

    Parameters
    ----------
    s : SupervisorState
        Current snapshot.
    c : SupervisorConfig
        Thresholds.
    logic : int
        0 for figure V-3, 1 for figure V-4.

    Returns
    -------
    int
        Index into :data:`RULES`.

    Examples
    --------
    >>> st = SupervisorState(10, 0, .3, .5, 1e9, .01, True, False, 0, 0, True)
    >>> RULES[code_of(st, SupervisorConfig(), 0)]
    ('wait', 'time since last modification too short')
    """
    return int(decision_code(int(logic), float(s.t), float(s.t_mod), float(s.sigma_c),
                             float(s.sigma_i), float(s.sigma_i_prev), float(s.sigma_lms),
                             bool(s.converged), bool(s.diverging), int(s.modes_added),
                             int(s.changes), bool(s.armed), float(c.wait_s), float(c.rewait_s),
                             float(c.sigma_c_goal), float(c.max_changes), float(c.sigma_i_max),
                             float(c.sigma_lms_conv), bool(c.use_convergence), float(c.g_i),
                             float(c.n_max)))
