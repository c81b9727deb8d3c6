"""Supervisor configuration and state shared by the logic of figures V-3 and V-4.

The decision functions live in :mod:`~equivsys.supervise.restructure` (fig V-3) and
:mod:`~equivsys.supervise.model_building` (fig V-4).

Both are pure functions of a :class:`SupervisorState` snapshot (figures of merit, timers,
convergence and divergence flags) and a :class:`SupervisorConfig`; they return the name of the
action and the rule that fired. The controller carries the action out. All gates are plain
numbers, so a compiled loop can evaluate them between decisions.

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

from dataclasses import dataclass, fields

__all__ = ["SupervisorConfig", "SupervisorState", "ACTIONS", "common_gates"]

ACTIONS = ("none", "wait", "reinit-identifier", "redesign-regulator", "update-model",
           "add-mode", "remove-mode")


@dataclass
class SupervisorConfig:
    """Thresholds and timers of the supervisor (spec 02 section 8.1 defaults).

    Parameters
    ----------
    logic : {"restructure", "model-building", "none"}
        Figure V-3, figure V-4, or no adaptation.
    decision_interval_s : float
        Time between decisions (0: every sample).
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
        Switch on the protective rules of section V-E.3 (spec 02 section 8.4 items 1-2; off in
        the thesis reproductions).
    u_limit : float
        Control magnitude that counts as saturation (protective rule 1).
    y_limit : float
        Output magnitude beyond which the compensator is switched off (rule 1).
    loss_limit : float
        Output magnitude at which control is lost: the run is ended cleanly with an event.
    loss_duration_s : float
        How long the output must stay beyond ``loss_limit`` (a single outlier is not a loss).
    renormalize : bool
        With ``protect``: when the identifier's parameters blow up, set its scales to the
        largest |y| and |u| seen since its last restart, then restart it (section V-E.3).
    trace_limit : int
        Decision ticks kept in the controller's trace (older ones are dropped).
    protect_action : {"last-good", "open-loop"}
        What replaces the compensator: the last known-good one (the only choice for an
        open-loop unstable plant) or no control at all.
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
    protect: bool = False
    u_limit: float = float("inf")
    y_limit: float = float("inf")
    loss_limit: float = float("inf")
    loss_duration_s: float = 1.0
    protect_action: str = "last-good"
    trace_limit: int = 100_000
    renormalize: bool = False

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
        return cfg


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




def common_gates(s: SupervisorState, c: SupervisorConfig, idle: str) -> tuple[str, str] | None:
    """The checks figures V-3 and V-4 share, in their order; None when none applies.

    Parameters
    ----------
    s : SupervisorState
        Current snapshot.
    c : SupervisorConfig
        Thresholds.
    idle : str
        Rule text when adaptation is not armed.

    Returns
    -------
    tuple of str or None
        ``(action, rule)`` of the first gate that fires.

    Examples
    --------
    >>> st = SupervisorState(10, 0, .3, .5, 1e9, .01, True, False, 0, 0, True)
    >>> common_gates(st, SupervisorConfig(), "idle")
    ('wait', 'time since last modification too short')
    """
    if not s.armed:
        return "none", idle
    if s.diverging:
        return "reinit-identifier", "identifier diverging"
    wait = c.wait_s if (s.changes == 0 or c.rewait_s < 0) else c.rewait_s
    if s.t - s.t_mod < wait:
        return "wait", "time since last modification too short"
    if s.sigma_c <= c.sigma_c_goal:
        return "none", "sigma_c goal met"
    if s.changes >= c.max_changes:
        return "none", "maximum number of changes reached"
    return None
