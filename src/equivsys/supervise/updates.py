"""The model updates the supervisor can decide (thesis section V-E).

Each function takes the current design model and what the identifier has found, and returns
the new design model, the compensator designed on it and the facts worth recording in the
decision's event. None of them changes its arguments, so a rejected update (a
``ValueError``) leaves the controller as it was.

* :func:`update_gamma` (VI-A): Phi and H known, Gamma re-estimated from the identified
  numerator (eq 4.42).
* :func:`update_realize` (the LMS columns of Table 6.1): the whole identified ARMA model
  realized (chapter IV) and put in real modal coordinates.
* :func:`add_mode` (VI-B, VI-C): one IMLMS mode split off by partial fractions with the known
  part's numerator held, realized alone and appended as a modal block, possibly classified
  as sensor noise (uncontrollable).
* :func:`remove_mode`: the last block dropped.
* :func:`redesign_regulator`: the regulator only, on the same model (figs V-3, V-4).

:func:`design_checked` is the design all of them end in: the compensator of chapter V
on the new model, refused unless its regulator and estimator are stable on that model.

:func:`screen_update` is what a decided update must pass before it is installed, beyond the
thesis's pole/zero and convergence tests (section V-E.3): a stability margin on the design
model, the PBH tests of a new mode inside the whole design model, an output-error validation
of the new model on the recorded measurements (white measurement noise biases the
equation-error identifiers of eqs 2.38/2.69, not a simulation error), enough identifier data
since its last restart, and the new loop closed around the identified model itself.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import ArrayLike

from equivsys.design import Compensator, design_compensator
from equivsys.identify import estimate_increment
from equivsys.models import ArmaModel, combine_denominators
from equivsys.realize.modal import modal_coordinates
from equivsys.supervise.assembly import (
    Block,
    ModalModel,
    continuous_input_matrix,
    gamma_from_numerator,
    known_numerator,
    realize_block,
    split_with_known,
)
from equivsys.supervise.checks import block_issues, pole_zero_issues, simulation_error

if TYPE_CHECKING:
    from equivsys.identify import IMLMS, NumeratorWindow
    from equivsys.supervise.config import SupervisorConfig

__all__ = ["design_checked", "check_issues", "redesign_regulator", "update_gamma",
           "update_realize", "add_mode", "remove_mode", "poles_json", "continuous_b11",
           "incremental_model", "design_radius", "screen_update", "gain_margin_radius"]

#: What every model update returns: the compensator, the new design model, and the facts worth
#: recording in the decision's event.
_Update = tuple[Compensator, ModalModel, dict[str, Any]]


def poles_json(p: ArrayLike) -> list[list[float]]:
    """Poles as ``[[re, im], ...]`` for the event record (JSON has no complex numbers).

    Parameters
    ----------
    p : array_like of complex
        Poles.

    Returns
    -------
    list of list of float

    Examples
    --------
    >>> poles_json([0.5 + 0.1j, 0.2])
    [[0.5, 0.1], [0.2, 0.0]]
    """
    return [[float(np.real(z)), float(np.imag(z))] for z in np.asarray(p).ravel()]


def design_checked(Phi: ArrayLike, Gamma: ArrayLike, H: ArrayLike, design: dict, rho: float, *,
                   Q: ArrayLike | None = None, noise: Sequence[int] | None = None,
                   disturbance: Sequence[int] | None = None) -> Compensator:
    """Design the compensator on a model and refuse it unless it is stable on that model.

    Parameters
    ----------
    Phi : array_like, shape (n, n)
        Design model dynamics.
    Gamma : array_like, shape (n, m)
        Input matrix.
    H : array_like, shape (r, n)
        Output matrix.
    design : dict
        The ``[design]`` settings: ``rho_filter`` and optionally ``Qu`` and ``setpoint``.
    rho : float
        Regulator output weight (the current one; fig V-3 may have raised it).
    Q : array_like, shape (n, n), optional
        State weight.
    noise, disturbance : list of int, optional
        States classified as sensor noise (estimated only) or as an uncontrollable plant
        mode (disturbance feedforward), section VI-C.

    Returns
    -------
    Compensator

    Raises
    ------
    ValueError
        The regulated part of ``Phi - Gamma C`` or the estimator is not stable: noise and
        disturbance states keep their own eigenvalues and are not judged.

    Examples
    --------
    >>> comp = design_checked([[0.9]], [[0.1]], [[1.0]], {"rho_filter": 10.0}, 1.0)
    >>> comp.n
    1
    """
    comp = design_compensator(Phi, Gamma, H, design["rho_filter"], rho, Q=Q,
                              Qu=design.get("Qu"), noise_states=noise or None,
                              disturbance_states=disturbance or None,
                              setpoint=design.get("setpoint", "pinv"))
    _check_stable(comp)
    return comp


def design_radius(comp: Compensator) -> float:
    """Largest pole modulus of a compensator's loop on its own model (separation).

    The regulator is judged on the states it regulates: noise and disturbance modes are
    uncontrollable and keep their own (possibly undamped) eigenvalues in ``Phi - Gamma C``.

    Parameters
    ----------
    comp : Compensator
        The compensator (its model is ``comp.Phi, comp.Gamma, comp.H``).

    Returns
    -------
    float
        ``max(|eig(Phi - Gamma C)| on the regulated states, |eig(Phi - K H)|)``.

    Examples
    --------
    >>> comp = design_checked([[0.9]], [[0.1]], [[1.0]], {"rho_filter": 10.0}, 1.0)
    >>> bool(design_radius(comp) < 0.9)
    True
    """
    p = list(comp.regulated_states)
    reg = np.linalg.eigvals(comp.Phi[np.ix_(p, p)] - comp.Gamma[p] @ comp.C[:, p])
    return float(max(np.max(np.abs(reg)), np.max(np.abs(comp.estimator_poles()))))


def _check_stable(comp: Compensator) -> None:
    if design_radius(comp) >= 1.0:
        raise ValueError("designed loop is not stable on its model")


def redesign_regulator(comp: Compensator, rho: float, design: dict, *,
                       Q: ArrayLike | None = None) -> Compensator:
    """"Redesign the regulator only" (figs V-3, V-4): new C and F on the same model and K.

    Parameters
    ----------
    comp : Compensator
        The installed compensator (not changed).
    rho : float
        The new regulator output weight (fig V-3 raises it by ``g_rho`` each time).
    design : dict
        ``[design]`` settings (``Qu``).
    Q : array_like, shape (n, n), optional
        State weight, scaled like ``rho`` by the caller.

    Returns
    -------
    Compensator
        Its estimate starts from ``comp``'s.

    Raises
    ------
    ValueError
        The Riccati equation has no stabilizing solution, or the regulator is not stable on
        the model.

    Examples
    --------
    >>> comp = design_checked([[0.9]], [[0.1]], [[1.0]], {"rho_filter": 10.0}, 1.0)
    >>> new = redesign_regulator(comp, 10.0, {})
    >>> bool(new.C[0, 0] > comp.C[0, 0])
    True
    """
    new = comp.with_regulator(rho, Q=Q, Qu=design.get("Qu"))
    _check_stable(new)
    return new


def check_issues(issues: list[str], mode: str, info: dict) -> None:
    """Apply the pole/zero rule of a scenario to the issues found in a model.

    Parameters
    ----------
    issues : list of str
        From :func:`~equivsys.supervise.checks.pole_zero_issues` and the like.
    mode : {"reject", "record", "off"}
        ``[supervisor] pole_zero``: refuse the model, record the issues in the event, or
        ignore them.
    info : dict
        The event's extra facts; ``"pole_zero_issues"`` is set there in ``"record"`` mode.

    Raises
    ------
    ValueError
        ``mode == "reject"`` and there are issues; the message lists them.

    Examples
    --------
    >>> info = {}
    >>> check_issues(["negative real pole z = -0.5"], "record", info)
    >>> info
    {'pole_zero_issues': ['negative real pole z = -0.5']}
    """
    if not issues:
        return
    if mode == "reject":
        raise ValueError("pole/zero check: " + "; ".join(issues))
    if mode == "record":
        info["pole_zero_issues"] = issues


def continuous_b11(design: dict, Gamma: ArrayLike, dt: float) -> float:
    """b_11 of the continuous input matrix equivalent to a discrete ``Gamma`` (VI-A, fig VI-2).

    Parameters
    ----------
    design : dict
        ``[design]`` settings; ``A_continuous`` (shape (n, n)) is the known continuous
        dynamics. Without it the result is NaN.
    Gamma : array_like, shape (n, m)
        Discrete input matrix (ZOH).
    dt : float
        Sample period, s.

    Returns
    -------
    float

    Examples
    --------
    >>> round(continuous_b11({"A_continuous": [[-0.5]]}, [[0.380650]], 0.2), 4)
    2.0
    >>> continuous_b11({}, [[1.0]], 0.1)
    nan
    """
    A_c = design.get("A_continuous")
    return float("nan") if A_c is None else float(continuous_input_matrix(A_c, Gamma, dt)[0, 0])


def update_gamma(model: ModalModel, beta: ArrayLike, design: dict, rho: float,
                 cfg: SupervisorConfig, *, Q: ArrayLike | None = None,
                 alpha: ArrayLike | None = None) -> _Update:
    """Gamma from the identified numerator with Phi and H of ``model`` known (VI-A, eq 4.42).

    Parameters
    ----------
    model : ModalModel
        Current design model (its denominator is the known one).
    beta : ndarray, shape (n_beta, r, m)
        Identified numerator over that denominator.
    design : dict
        ``[design]`` settings (``A_continuous`` gives the equivalent continuous b11).
    rho : float
        Regulator output weight.
    cfg : SupervisorConfig
        ``pole_zero`` and ``zero_max`` are used.
    Q : array_like, optional
        State weight.
    alpha : array_like, optional
        The denominator ``beta`` was identified over. Eq 4.42 holds only over the known
        denominator of ``model``: a numerator identified with another (free) denominator is
        refused.

    Returns
    -------
    comp : Compensator
    new_model : ModalModel
        One known block with the identified Gamma.
    info : dict
        ``b11`` (and ``pole_zero_issues`` in record mode).

    Raises
    ------
    ValueError
        ``alpha`` is not the model's denominator, the pole/zero check rejects the model, or
        the design fails.

    Examples
    --------
    >>> from equivsys.supervise.config import SupervisorConfig
    >>> m = ModalModel([Block(np.array([[0.9]]), np.array([[0.1]]), np.array([[1.0]]),
    ...                       "known", known=True)], 0.1)
    >>> comp, new, info = update_gamma(m, np.array([[[0.2]]]), {"rho_filter": 10.0}, 1.0,
    ...                                SupervisorConfig())
    >>> round(float(new.assemble()[1][0, 0]), 6)
    0.2
    """
    info: dict = {}
    known = model.alpha()
    if alpha is not None:
        a = np.asarray(alpha, dtype=float).ravel()
        if a.shape != known.shape or not np.allclose(a, known, rtol=1e-9, atol=1e-12):
            raise ValueError(f"alpha: the numerator was identified over the denominator "
                             f"{np.round(a, 6).tolist()}, not the model's known "
                             f"{np.round(known, 6).tolist()} (eq 4.42 needs it held)")
    check_issues(pole_zero_issues(ArmaModel(known, beta), zero_max=cfg.zero_max),
                 cfg.pole_zero, info)
    Phi, _, H = model.assemble()
    G = gamma_from_numerator(Phi, H, beta)
    new = ModalModel([Block(Phi, G, H, "identified Gamma", known=True)], model.dt)
    info["b11"] = continuous_b11(design, G, model.dt)
    return design_checked(Phi, G, H, design, rho, Q=Q), new, info


def update_realize(alpha: ArrayLike, beta: ArrayLike, design: dict, rho: float,
                   cfg: SupervisorConfig, dt: float) -> _Update:
    """Realize the whole identified model and design on it (the LMS columns of Table 6.1).

    Parameters
    ----------
    alpha : ndarray, shape (n,)
        Identified denominator.
    beta : ndarray, shape (n_beta, r, m)
        Identified numerator.
    design : dict
        ``[design]`` settings.
    rho : float
        Regulator output weight.
    cfg : SupervisorConfig
        ``pole_zero`` and ``zero_max`` are used.
    dt : float
        Sample period.

    Returns
    -------
    comp : Compensator
    new_model : ModalModel
        One block in real modal coordinates (the observer canonical form is too badly
        conditioned for the Riccati solvers beyond order ~4; same transfer function).
    info : dict
        ``identified_poles`` (and ``pole_zero_issues`` in record mode).

    Examples
    --------
    >>> from equivsys.supervise.config import SupervisorConfig
    >>> comp, new, info = update_realize(np.array([0.9]), np.array([[[0.1]]]),
    ...                                  {"rho_filter": 10.0}, 1.0, SupervisorConfig(), 0.1)
    >>> info["identified_poles"]
    [[0.9, 0.0]]
    """
    from equivsys.realize import realize

    info: dict = {}
    mdl = ArmaModel(alpha, beta, dt=dt)
    check_issues(pole_zero_issues(mdl, zero_max=cfg.zero_max), cfg.pole_zero, info)
    res = realize(mdl)
    A_m, B_m, H_m, _ = modal_coordinates(res.A, res.B, res.H)
    new = ModalModel([Block(A_m, B_m, H_m, "LMS whole model")], dt)
    info["identified_poles"] = poles_json(mdl.poles())
    return design_checked(A_m, B_m, H_m, design, rho), new, info


def add_mode(model: ModalModel, identifier: IMLMS, window: NumeratorWindow | None, design: dict,
             rho: float, cfg: SupervisorConfig, *,
             incremental: tuple[np.ndarray, ArmaModel] | None = None) -> _Update:
    """Append the mode the IMLMS found as a new modal block (ADMODE, Table I-1).

    Parameters
    ----------
    model : ModalModel
        Current design model (the IMLMS's known part).
    identifier : IMLMS
        Its ``alpha`` is the incremental denominator; ``known_alpha`` the known one.
    window : NumeratorWindow or None
        When ready (``[adaptive] numerator = "batch-ls"``), the incremental model is solved
        by least squares over the window (the equation-error IMLMS's asymptote), with the
        coefficients whose step size is zero held at their preset (eq 6.25).
    design : dict
        ``[design]`` settings.
    rho : float
        Regulator output weight.
    cfg : SupervisorConfig
        ``pole_zero``, ``controllability_tol`` and ``classify_noise`` are used.
    incremental : tuple, optional
        :func:`incremental_model` of ``identifier`` and ``window``, when already computed.

    Returns
    -------
    comp : Compensator
    new_model : ModalModel
        ``model`` plus the new block (marked ``noise`` or ``disturbance`` when its control
        influence is below ``controllability_tol``).
    info : dict
        ``identified_poles``, ``control_influence``, ``noise``, ``uncontrollable``.

    Raises
    ------
    ValueError
        The incremental poles fail the check: negative real, or ``|z| > 1.01`` (a blown-up
        alpha_1 gives a real pair ``z, 1/z`` that the negative-real test does not see), or
        the design fails.

    Examples
    --------
    >>> from equivsys.identify import IMLMS
    >>> from equivsys.supervise.config import SupervisorConfig
    >>> known = ModalModel([Block(np.array([[0.5]]), np.array([[1.0]]), np.array([[1.0]]),
    ...                           "known", known=True)], 0.1)
    >>> f = IMLMS([0.5], 1, 1, 1, 0.0, 0.0, n_beta=2, alpha0=[0.8], beta0=[[[1.0]], [[-0.3]]])
    >>> comp, new, info = add_mode(known, f, None, {"rho_filter": 10.0}, 1.0,
    ...                            SupervisorConfig())
    >>> new.n_blocks, info["identified_poles"]
    (2, [[0.8, 0.0]])
    """
    a_known = identifier.known_alpha
    a_inc, full = incremental_model(identifier, window) if incremental is None else incremental
    info: dict = {}
    issues = pole_zero_issues(ArmaModel(a_inc, np.ones((1, 1, 1))), check_zeros=False)
    issues += [f"unstable incremental pole |z| = {abs(z):.4g}"
               for z in np.roots(np.r_[1.0, -a_inc]) if abs(z) > 1.01]
    check_issues(issues, cfg.pole_zero, info)
    M_mode = split_with_known(full, a_known, known_numerator(model), a_inc)
    block = realize_block(a_inc, M_mode, model.dt)
    influence = float(np.max(np.abs(M_mode)))
    block.label = f"mode {model.n_blocks + 1} (IMLMS)"
    block.info["control_influence"] = influence
    uncontrollable = influence < cfg.controllability_tol
    # VI-C: an uncontrollable mode is sensor noise (case c) or a plant mode the regulator
    # counteracts by feedforward (case b)
    block.noise = cfg.classify_noise and uncontrollable
    block.disturbance = uncontrollable and not cfg.classify_noise
    new = model.copy()
    new.add(block)
    Phi, G, H = new.assemble()
    info.update(identified_poles=poles_json(np.roots(np.r_[1.0, -a_inc])),
                control_influence=influence, noise=bool(block.noise),
                uncontrollable=bool(uncontrollable))
    comp = design_checked(Phi, G, H, design, rho, noise=new.noise_states(),
                          disturbance=new.disturbance_states())
    return comp, new, info


def incremental_model(identifier: IMLMS,
                      window: NumeratorWindow | None) -> tuple[np.ndarray, ArmaModel]:
    """The IMLMS's identified mode and combined model (what :func:`add_mode` splits).

    Parameters
    ----------
    identifier : IMLMS
        Its ``alpha`` is the incremental denominator, ``known_alpha`` the known one.
    window : NumeratorWindow or None
        When ready, the incremental model is solved by least squares over the window (the
        equation-error IMLMS's asymptote), with the coefficients whose step size is zero held
        at their preset (eq 6.25); otherwise the filter's own coefficients are used.

    Returns
    -------
    alpha_mode : ndarray, shape (p,)
        The new mode's denominator.
    model : ArmaModel
        The combined model over ``d_known(z) d_mode(z)``.

    Examples
    --------
    >>> from equivsys.identify import IMLMS
    >>> f = IMLMS([0.5], 1, 1, 1, 0.0, 0.0, n_beta=2, alpha0=[0.8], beta0=[[[1.0]], [[-0.3]]])
    >>> a, full = incremental_model(f, None)
    >>> a.tolist(), full.n
    ([0.8], 2)
    """
    f = identifier
    a_known, a_inc = f.known_alpha, f.alpha
    if window is not None and window.ready:
        held = np.where(f.mu_alpha == 0.0, a_inc, np.nan)
        Yw, Uw = window.records()
        a_inc, beta = estimate_increment(Yw, Uw, a_known, f.p, f.n_beta, alpha_fixed=held)
        return a_inc, ArmaModel(combine_denominators(a_known, a_inc), beta)
    return a_inc, ArmaModel(f.combined_alpha, f.beta)


def screen_update(comp: Compensator, model: ModalModel, cfg: SupervisorConfig, *,
                  current: ModalModel | None = None,
                  data: tuple[np.ndarray, np.ndarray] | None = None,
                  identified: ArmaModel | None = None, updates: int | None = None,
                  parameters: int | None = None, keep_current: bool = False,
                  gain_margin: bool = False) -> dict[str, Any]:
    """The tests a decided update must pass before it is installed (module docstring).

    Every test that applies is run and recorded; the update is refused when any fails.

    * margin: the loop on its design model has its regulated and estimator poles within
      ``|z| <= 1 - cfg.stability_margin`` (:func:`design_radius`), and (``gain_margin``)
      stays stable with the model's input gain scaled from ``1 / cfg.gain_margin`` to
      ``cfg.gain_margin`` (:func:`gain_margin_radius`);
    * new modes (``model`` has more blocks than ``current``): each new block is observable
      and, unless classified as sensor noise or disturbance (VI-C), controllable in the
      whole design model (:func:`~equivsys.supervise.checks.block_issues`);
    * data (``updates`` given): the identifier made at least
      ``cfg.min_updates_per_parameter * parameters`` updates since its last (re)start;
    * validation (``data`` and ``current`` given, ``cfg.validate_ratio`` finite): the new
      model's simulation error on the records is at most ``cfg.validate_ratio`` times the
      current model's (:func:`~equivsys.supervise.checks.simulation_error`, segments of
      ``cfg.validate_segment_s``);
    * identified (``identified`` given, ``cfg.identified_check`` not ``"off"``): the spectral
      radius of the new compensator in closed loop with the identified model (realized by
      chapter IV), below 1 when ``"reject"``;
    * current (``keep_current`` and ``current`` given): the new compensator in closed loop
      with the current design model has spectral radius at most ``1 + cfg.current_tol``. An
      added mode or a whole realized model must not lose control of the part of the plant
      the loop already holds (the known rigid body of VI-B); not asked of a Gamma update,
      whose current model a failure has just made wrong (VI-A).

    Parameters
    ----------
    comp : Compensator
        The compensator about to be installed.
    model : ModalModel
        Its design model.
    cfg : SupervisorConfig
        Thresholds (``stability_margin``, ``validate_ratio``, ``validate_segment_s``,
        ``min_updates_per_parameter``, ``identified_check``).
    current : ModalModel, optional
        The design model installed now.
    data : tuple of ndarray, optional
        ``(Y, U)``: recorded measurements (N, r) and inputs (N, m), oldest first.
    identified : ArmaModel, optional
        The model the identifier found (before the split into modal blocks).
    updates : int, optional
        Identifier updates since its last (re)start.
    parameters : int, optional
        Its number of identified parameters (those with a nonzero step size).
    keep_current : bool
        Run the current-model test.
    gain_margin : bool
        Run the gain-margin test.

    Returns
    -------
    dict
        What was measured: ``design_radius``, and as they apply ``output_error`` (current,
        new), ``identified_radius``, ``current_radius``, ``identifier_updates``.

    Raises
    ------
    ValueError
        One or more tests failed; the message names each.

    Examples
    --------
    >>> from equivsys.supervise.config import SupervisorConfig
    >>> m = ModalModel([Block(np.array([[0.9]]), np.array([[0.1]]), np.array([[1.0]]), "a")],
    ...                0.1)
    >>> comp = design_checked(*m.assemble(), {"rho_filter": 10.0}, 1.0)
    >>> info = screen_update(comp, m, SupervisorConfig())
    >>> sorted(info)
    ['design_radius']
    >>> screen_update(comp, m, SupervisorConfig(), updates=3, parameters=2)
    Traceback (most recent call last):
    ...
    ValueError: data: 3 identifier updates since its restart, fewer than 10 per parameter (20)
    """
    from equivsys.design.stability import closed_loop_matrix, spectral_radius

    info: dict[str, Any] = {}
    failed: list[str] = []
    rad = design_radius(comp)
    info["design_radius"] = rad
    if rad > 1.0 - cfg.stability_margin:
        failed.append(f"margin: design-model loop radius {rad:.6g} > 1 - "
                      f"{cfg.stability_margin:g}")
    if gain_margin and cfg.gain_margin > 1:
        worst = gain_margin_radius(comp, model, cfg.gain_margin)
        info["gain_margin_radius"] = worst
        if not worst < 1.0:
            failed.append(f"gain margin: with the input gain scaled by 1/{cfg.gain_margin:g} "
                          f"to {cfg.gain_margin:g} the design-model loop reaches radius "
                          f"{worst:.6g}")
    if current is not None and model.n_blocks > current.n_blocks:
        states = model.block_states()
        new = list(range(current.n_blocks, model.n_blocks))
        exempt = [i for i, b in enumerate(new) if model.blocks[b].noise
                  or model.blocks[b].disturbance]
        failed += ["new mode: " + t for t in block_issues(*model.assemble(),
                                                           [states[b] for b in new], exempt)]
    if updates is not None and parameters:
        need = cfg.min_updates_per_parameter * parameters
        info["identifier_updates"] = int(updates)
        if updates < need:
            failed.append(f"data: {updates} identifier updates since its restart, fewer than "
                          f"{cfg.min_updates_per_parameter:g} per parameter ({need:g})")
    if data is not None and current is not None and np.isfinite(cfg.validate_ratio):
        Y, U = data
        seg = max(1, int(round(cfg.validate_segment_s / model.dt)))
        if np.asarray(Y).shape[0] >= seg:
            try:
                old = simulation_error(*current.assemble(), Y, U, seg).rms
                now = simulation_error(*model.assemble(), Y, U, seg).rms
            except (ValueError, np.linalg.LinAlgError) as exc:
                failed.append(f"validation: {exc}")
            else:
                info["output_error"] = [old, now]
                if not now <= cfg.validate_ratio * old:
                    failed.append(f"validation: simulation error {now:.4g} on the last "
                                  f"{np.asarray(Y).shape[0] * model.dt:g} s, not below "
                                  f"{cfg.validate_ratio:g} x the current model's {old:.4g}")
    if keep_current and current is not None and np.isfinite(cfg.current_tol):
        Pc, Gc, Hc = current.assemble()
        rc = spectral_radius(closed_loop_matrix(comp.Phi, comp.Gamma, comp.H, comp.K, comp.C,
                                                Phi_plant=Pc, Gamma_plant=Gc, H_plant=Hc))
        info["current_radius"] = rc
        if not rc <= 1.0 + cfg.current_tol:
            failed.append(f"current: loop with the current design model has radius {rc:.6g} "
                          f"> 1 + {cfg.current_tol:g}")
    if identified is not None and cfg.identified_check != "off":
        from equivsys.realize import realize

        try:
            res = realize(identified)
            M = closed_loop_matrix(comp.Phi, comp.Gamma, comp.H, comp.K, comp.C,
                                   Phi_plant=res.A, Gamma_plant=res.B, H_plant=res.H)
            rid = spectral_radius(M)
        except (ValueError, np.linalg.LinAlgError, ArithmeticError) as exc:
            rid = float("nan")
            info["identified_error"] = str(exc)
        info["identified_radius"] = rid
        if cfg.identified_check == "reject" and not rid < 1.0:
            failed.append(f"identified: loop with the identified model has radius {rid:.6g}")
    if failed:
        raise ValueError("; ".join(failed))
    return info


def gain_margin_radius(comp: Compensator, model: ModalModel, g: float) -> float:
    """Largest loop pole modulus with the design model's input gain scaled within [1/g, g].

    The loop of :func:`~equivsys.design.stability.closed_loop_matrix` with ``Gamma`` of the
    plant replaced by ``s Gamma`` for ``s`` in ``1/g, 1/sqrt(g), sqrt(g), g`` (the classical
    gain margin, on every input at once). The eigenvalues of blocks classified as sensor noise
    or disturbance (VI-C) are uncontrollable and unchanged by any gain; they are left out.

    Parameters
    ----------
    comp : Compensator
        The compensator.
    model : ModalModel
        Its design model.
    g : float
        Gain factor, > 1.

    Returns
    -------
    float
        The largest modulus over the scalings.

    Examples
    --------
    >>> m = ModalModel([Block(np.array([[0.9]]), np.array([[0.1]]), np.array([[1.0]]), "a")],
    ...                0.1)
    >>> comp = design_checked(*m.assemble(), {"rho_filter": 10.0}, 1.0)
    >>> bool(gain_margin_radius(comp, m, 2.0) < 1.0)
    True
    """
    from equivsys.design.stability import closed_loop_matrix

    Phi, G, H = model.assemble()
    fixed = [complex(z) for b in model.blocks if b.noise or b.disturbance
             for z in np.linalg.eigvals(b.Phi)]
    worst = 0.0
    for sc in (1.0 / g, g ** -0.5, g ** 0.5, g):
        ev = list(np.linalg.eigvals(closed_loop_matrix(comp.Phi, comp.Gamma, comp.H, comp.K,
                                                        comp.C, Phi_plant=Phi,
                                                        Gamma_plant=sc * G, H_plant=H)))
        for z in fixed:  # one copy of each uncontrollable eigenvalue
            i = int(np.argmin([abs(e - z) for e in ev]))
            if abs(ev[i] - z) < 1e-6:
                ev.pop(i)
        worst = max(worst, float(np.max(np.abs(ev))) if ev else 0.0)
    return worst


def remove_mode(model: ModalModel, design: dict, rho: float) -> _Update:
    """Drop the last block of the design model and design on the rest (fig V-4).

    Parameters
    ----------
    model : ModalModel
        Current design model (at least two blocks).
    design : dict
        ``[design]`` settings.
    rho : float
        Regulator output weight.

    Returns
    -------
    comp : Compensator
    new_model : ModalModel
    info : dict
        Empty.

    Examples
    --------
    >>> b = [Block(np.array([[a]]), np.array([[1.0]]), np.array([[1.0]]), "b") for a in (.5, .8)]
    >>> comp, new, info = remove_mode(ModalModel(b, 0.1), {"rho_filter": 10.0}, 1.0)
    >>> new.n_blocks
    1
    """
    new = model.copy()
    new.remove_last()
    Phi, G, H = new.assemble()
    return design_checked(Phi, G, H, design, rho, noise=new.noise_states(),
                          disturbance=new.disturbance_states()), new, {}
