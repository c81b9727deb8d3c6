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
from equivsys.supervise.checks import pole_zero_issues

if TYPE_CHECKING:
    from equivsys.identify import IMLMS, NumeratorWindow
    from equivsys.supervise.config import SupervisorConfig

__all__ = ["design_checked", "check_issues", "redesign_regulator", "update_gamma",
           "update_realize", "add_mode", "remove_mode", "poles_json", "continuous_b11"]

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


def _check_stable(comp: Compensator) -> None:
    # the regulator is judged on the states it regulates: noise and disturbance modes are
    # uncontrollable and keep their own (possibly undamped) eigenvalues in Phi - Gamma C
    p = list(comp.regulated_states)
    reg = np.linalg.eigvals(comp.Phi[np.ix_(p, p)] - comp.Gamma[p] @ comp.C[:, p])
    if np.max(np.abs(reg)) >= 1.0 or np.max(np.abs(comp.estimator_poles())) >= 1.0:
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
                 cfg: SupervisorConfig, *, Q: ArrayLike | None = None) -> _Update:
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

    Returns
    -------
    comp : Compensator
    new_model : ModalModel
        One known block with the identified Gamma.
    info : dict
        ``b11`` (and ``pole_zero_issues`` in record mode).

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
    alpha = model.alpha()
    check_issues(pole_zero_issues(ArmaModel(alpha, beta), zero_max=cfg.zero_max),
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
             rho: float, cfg: SupervisorConfig) -> _Update:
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
    f = identifier
    a_known, a_inc = f.known_alpha, f.alpha
    if window is not None and window.ready:
        held = np.where(f.mu_alpha == 0.0, a_inc, np.nan)
        Yw, Uw = window.records()
        a_inc, beta = estimate_increment(Yw, Uw, a_known, f.p, f.n_beta, alpha_fixed=held)
        full = ArmaModel(combine_denominators(a_known, a_inc), beta)
    else:
        full = ArmaModel(f.combined_alpha, f.beta)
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
