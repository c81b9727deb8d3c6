"""What a decision of the adaptive controller changes, computed from explicit arguments.

The supervisor's logic (figures V-3/V-4, :func:`~equivsys.supervise.config.decision_code`) runs
in the compiled step; when it decides to act, these functions work out the change, and the
controller makes it:

* :func:`propose` -- the compensator and design model of a redesign or a model update, screened
  before it may be installed (:func:`~equivsys.supervise.updates.screen_update`);
* :func:`install_estimate` -- the state estimate the installed compensator starts from;
* :func:`renormalization` -- the identifier's new scales when its parameters blew up;
* :func:`protect_rule` -- the text of the protective rule of section V-E.3 that fired.

Model updates (the controller's ``update``):

* ``"gamma"`` (VI-A): the denominator is known and held; Gamma is re-estimated from the
  identified numerator with Phi and H known (:func:`~equivsys.supervise.assembly.
  gamma_from_numerator`), so the design weights stay in the original coordinates.
* ``"increment"`` (VI-B, VI-C): IMLMS identifies one new mode over the current model's
  denominator; the mode is split off by partial fractions, realized alone and appended as a
  modal block (possibly classified as sensor noise).
* ``"realize"`` (the LMS comparison of VI-B): the whole identified model is realized.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from equivsys.design import Compensator
from equivsys.identify import IMLMS, LMS, NumeratorWindow
from equivsys.models import ArmaModel
from equivsys.supervise import updates
from equivsys.supervise.assembly import ModalModel
from equivsys.supervise.config import SupervisorConfig

__all__ = ["Proposal", "propose", "batch_window", "window_records", "install_estimate",
           "renormalization", "protect_rule"]


class Proposal(NamedTuple):
    """A screened change of the compensator, not yet installed.

    Parameters
    ----------
    compensator : Compensator
        The new compensator.
    model : ModalModel or None
        Its design model (None: the model stays, only the regulator was redesigned).
    rho : float
        The regulator weight after the change.
    info : dict
        What the update and its screen found (added to the decision's event).

    Examples
    --------
    >>> Proposal(None, None, 1.0, {}).rho
    1.0
    """

    compensator: Compensator
    model: ModalModel | None
    rho: float
    info: dict


def batch_window(numerator: str, window: NumeratorWindow | None) -> NumeratorWindow | None:
    """The window when the numerator comes from batch least squares over it.

    Parameters
    ----------
    numerator : {"adaptive", "batch-ls"}
        Where the numerator comes from.
    window : NumeratorWindow or None
        The controller's data window.

    Returns
    -------
    NumeratorWindow or None
        ``window`` for a batch-LS numerator once the window is ready, else None.

    Examples
    --------
    >>> win = NumeratorWindow(1, 1, history=3, min_samples=5, max_samples=10)
    >>> batch_window("batch-ls", win) is None, batch_window("adaptive", win) is None
    (True, True)
    """
    if numerator == "batch-ls" and window is not None and window.ready:
        return window
    return None


def window_records(window: NumeratorWindow | None) -> tuple | None:
    """The recorded ``(Y, U)`` of the data window, oldest first (None without one).

    Parameters
    ----------
    window : NumeratorWindow or None
        The controller's data window.

    Returns
    -------
    tuple of ndarray or None
        ``Y`` (N, r) and ``U`` (N, m); None when there is no window or it is empty.

    Examples
    --------
    >>> win = NumeratorWindow(1, 1, history=3, min_samples=5, max_samples=10)
    >>> window_records(win) is None
    True
    """
    if window is None or window.length == 0:
        return None
    return window.records()


def propose(action: str, *, cfg: SupervisorConfig, design: dict, dt: float, update_kind: str,
            compensator: Compensator, model: ModalModel, identifier: LMS | IMLMS, rho: float,
            Q: np.ndarray | None, changes: int, window: NumeratorWindow | None,
            numerator: str, restart_updates: int) -> Proposal | None:
    """The compensator and design model of a decided update, screened before installing.

    Parameters
    ----------
    action : str
        ``"redesign-regulator"``, ``"update-model"``, ``"add-mode"`` or ``"remove-mode"``.
    cfg : SupervisorConfig
        The supervisor's settings (``g_rho`` and the screen's).
    design : dict
        Design weights.
    dt : float
        Sample period, s.
    update_kind : {"gamma", "increment", "realize"}
        How a model update is formed (module docstring).
    compensator : Compensator
        The compensator in the loop.
    model : ModalModel
        Its design model.
    identifier : LMS or IMLMS
        The recursive identifier.
    rho : float
        The regulator weight in force.
    Q : ndarray, shape (n, n), or None
        The state weight of the design, if given.
    changes : int
        Changes made so far (the redesign's Q is scaled by ``g_rho ** (changes + 1)``).
    window : NumeratorWindow or None
        The data window (the batch-LS numerator's, and the screen's records).
    numerator : {"adaptive", "batch-ls"}
        Where the numerator comes from.
    restart_updates : int
        The identifier's update count at its last restart.

    Returns
    -------
    Proposal or None
        None for an action that changes no compensator.

    Raises
    ------
    ValueError, numpy.linalg.LinAlgError, ArithmeticError
        When the design or the screen fails (the update is rejected).

    Examples
    --------
    >>> from equivsys.scenarios import build_controller, load_scenario
    >>> ctl = build_controller(load_scenario("helicopter-failure"))
    >>> p = propose("redesign-regulator", cfg=ctl.cfg, design=ctl.design, dt=ctl.dt,
    ...             update_kind=ctl.update_kind, compensator=ctl.compensator, model=ctl.model,
    ...             identifier=ctl.identifier, rho=ctl.rho, Q=ctl.Q, changes=0, window=None,
    ...             numerator="adaptive", restart_updates=0)
    >>> p.model is None, p.rho == ctl.rho * ctl.cfg.g_rho
    (True, True)
    """
    f = identifier
    if action == "redesign-regulator":
        rho_new = rho * cfg.g_rho
        Q_new = None if Q is None else Q * cfg.g_rho ** (changes + 1)
        comp = updates.redesign_regulator(compensator, rho_new, design, Q=Q_new)
        return Proposal(comp, None, rho_new, updates.screen_update(comp, model, cfg))
    batch = batch_window(numerator, window)
    data = identified = None
    if action == "update-model" and update_kind == "gamma":
        known = model.alpha()
        beta = batch.estimate(known, f.n_beta) if batch is not None else f.beta
        comp, new_model, info = updates.update_gamma(
            model, beta, design, rho, cfg, Q=Q, alpha=None if batch is not None else f.alpha)
        data, identified = window_records(window), ArmaModel(known, beta)
    elif action == "update-model":  # whole-model realization
        beta = batch.estimate(f.alpha, f.n_beta) if batch is not None else f.beta
        comp, new_model, info = updates.update_realize(f.alpha, beta, design, rho, cfg, dt)
        identified = ArmaModel(f.alpha, beta)
    elif action == "add-mode":
        if not isinstance(f, IMLMS):
            raise TypeError(f"add-mode: needs an IMLMS identifier, not {type(f).__name__}")
        inc = updates.incremental_model(f, batch)
        comp, new_model, info = updates.add_mode(model, f, batch, design, rho, cfg,
                                                 incremental=inc)
        data, identified = window_records(window), inc[1]
    elif action == "remove-mode":
        comp, new_model, info = updates.remove_mode(model, design, rho)
    else:
        return None
    if action == "remove-mode":
        info.update(updates.screen_update(comp, new_model, cfg))
    else:
        # a numerator from the filter needs the filter's data; a batch-LS one its window's
        n_par = int(np.count_nonzero(f.mu_alpha)) + \
            int(np.count_nonzero(f.mu_beta)) * f.r * f.m
        info.update(updates.screen_update(
            comp, new_model, cfg, current=model, data=data, identified=identified,
            updates=None if batch is not None else f.updates - restart_updates,
            parameters=n_par, keep_current=update_kind != "gamma",
            gain_margin=update_kind != "realize"))
    return Proposal(comp, new_model, rho, info)


def install_estimate(xh: np.ndarray, model_n: int | None, action: str,
                     update_kind: str) -> np.ndarray | None:
    """The state estimate a compensator installed over one with estimate ``xh`` starts from.

    The same model (a redesigned regulator, or the Gamma update of VI-A): the estimate goes
    on. Modal blocks appended: the retained estimates, zeros for the new blocks; blocks
    removed: the retained ones. A new model of the same order otherwise (a realization, defined
    only up to a change of coordinates): the new compensator's own estimate (None).

    Parameters
    ----------
    xh : ndarray, shape (n_old,)
        The estimate of the compensator in the loop.
    model_n : int or None
        The order of the new design model (None: the model stays).
    action : str
        The decided action.
    update_kind : {"gamma", "increment", "realize"}
        How a model update is formed.

    Returns
    -------
    ndarray, shape (model_n,), or None
        The estimate, or None to keep the new compensator's own.

    Examples
    --------
    >>> install_estimate(np.array([1.0, 2.0]), 3, "add-mode", "increment").tolist()
    [1.0, 2.0, 0.0]
    >>> install_estimate(np.array([1.0, 2.0]), 2, "update-model", "realize") is None
    True
    """
    n_old = xh.shape[0]
    if model_n is None:
        return xh
    if model_n == n_old and action == "update-model" and update_kind == "gamma":
        return xh
    if model_n > n_old:  # blocks appended: keep the retained estimates
        return np.concatenate([xh, np.zeros(model_n - n_old)])
    if model_n < n_old:
        return xh[:model_n]
    return None


def renormalization(alpha: np.ndarray, beta: np.ndarray, theta_max: float, ymax: float,
                    umax: float, cfg: SupervisorConfig) -> tuple[float, float] | None:
    """The identifier's new ``(y_scale, u_scale)`` when its parameters blew up, else None.

    With the protective rules and ``renormalize`` on, parameters that are not finite or
    beyond ``theta_max`` restart the identifier scaled by the largest ``|y|`` and ``|u|`` seen.

    Parameters
    ----------
    alpha : ndarray
        The identifier's denominator.
    beta : ndarray
        Its numerator.
    theta_max : float
        The divergence monitor's parameter bound.
    ymax, umax : float
        The largest ``|y|`` and ``|u|`` so far.
    cfg : SupervisorConfig
        The supervisor's settings (``protect``, ``renormalize``).

    Returns
    -------
    tuple of float or None
        The scales (at least 1e-12), or None.

    Examples
    --------
    >>> cfg = SupervisorConfig(protect=True, renormalize=True)
    >>> renormalization(np.array([np.nan]), np.zeros(1), 1e6, 2.0, 0.5, cfg)
    (2.0, 0.5)
    >>> renormalization(np.array([0.5]), np.zeros(1), 1e6, 2.0, 0.5, cfg) is None
    True
    """
    theta = np.concatenate([np.ravel(alpha), np.ravel(beta)])
    blown = not np.all(np.isfinite(theta)) or np.max(np.abs(theta)) > theta_max
    if cfg.protect and cfg.renormalize and blown:
        return max(ymax, 1e-12), max(umax, 1e-12)
    return None


def protect_rule(umax: float, ymax: float, u_limit: float) -> str:
    """The text of the protective rule (section V-E.3) that fired.

    Parameters
    ----------
    umax, ymax : float
        ``max |u|`` and ``max |y|`` of the sample.
    u_limit : float
        The control limit in force.

    Returns
    -------
    str
        The rule.

    Examples
    --------
    >>> protect_rule(3.0, 0.1, 2.0)
    'control saturation |u| = 3'
    """
    return (f"control saturation |u| = {umax:.3g}" if umax >= u_limit
            else f"output |y| = {ymax:.3g} beyond y_limit")
