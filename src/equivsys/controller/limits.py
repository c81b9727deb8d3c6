"""The default safety limits of a controller: ``u_limit``, ``y_limit`` and ``loss_limit``.

When a :class:`~equivsys.supervise.config.SupervisorConfig` leaves a limit unset (None), the
controller derives it from what it is given -- the command amplitude ``y_amp`` and the initial
compensator -- so that every controller a user builds has finite limits:

* ``y_limit = Y_FACTOR * y_amp``: with the protective rules on, an output beyond it fires
  protective rule 1 of section V-E.3 (the compensator is replaced);
* ``loss_limit = LOSS_FACTOR * y_amp``: an output at least this large for
  ``loss_duration_s`` ends control (always on). A reading beyond ``EXTREME_FACTOR *
  loss_limit`` (or 1e150) is extreme -- no plant still in control produces it, a sensor fault
  does -- and is not fed to the estimator or the identifier (like a non-finite one). The skip
  threshold lies well above the limits so that a real excursion, which the loop may still
  recover from, reaches the estimator: skipping it would leave the estimator blind exactly
  when it is needed (measured: the fault matrix's helicopter and spacecraft runs are lost when
  readings beyond ``y_limit`` or ``loss_limit`` are skipped);
* ``u_limit = U_FACTOR * u_ref``: the control is never larger than this (every sample), and
  reaching it fires protective rule 1. ``u_ref`` is the larger of the control a command step
  of amplitude ``y_amp`` asks for at once (``|F| y_amp``, eq 6.7 with a zero estimate) and the
  steady-state control of the design model (its inverse DC gain times ``y_amp``, when the model
  has no pole at ``z = 1``).

With the protective rules off, an unset ``u_limit`` and ``y_limit`` are infinite (the thesis's
reproductions) and only ``loss_limit`` is derived.

:func:`model_gain` is the model's gain ``g`` (output units per input unit) that a controller
built for a nominal model (:mod:`equivsys.controller.for_model`) scales its design weights by:
the largest singular value of the DC gain ``H (I - Phi)^-1 Gamma`` (:func:`dc_gain`), or, when
the model has a pole at z = 1 (a rigid body, an integrator: no DC gain), of the frequency
response at half the slowest non-zero natural frequency of its poles (``|ln z|`` radians per
sample; ``pi / 100`` per sample when every pole is at z = 1).
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

__all__ = ["Limits", "default_limits", "reference_control", "dc_gain", "model_gain", "Y_FACTOR",
           "LOSS_FACTOR", "U_FACTOR", "EXTREME_FACTOR"]

#: ``y_limit`` per unit command amplitude.
Y_FACTOR = 10.0
#: ``loss_limit`` per unit command amplitude.
LOSS_FACTOR = 100.0
#: ``u_limit`` per unit reference control.
U_FACTOR = 10.0
#: Readings beyond this many ``loss_limit`` are extreme (skipped).
EXTREME_FACTOR = 10.0


class Limits(NamedTuple):
    """The three limits (same units as the control and the measurements)."""

    u_limit: float
    y_limit: float
    loss_limit: float


def reference_control(Phi, Gamma, H, F, y_amp: float) -> float:
    """``u_ref`` of the module docstring: the control magnitude a command of amplitude
    ``y_amp`` needs, at once or in steady state.

    Parameters
    ----------
    Phi, Gamma, H : array_like, shapes (n, n), (n, m), (r, n)
        The design model.
    F : array_like, shape (m, r)
        The set-point gain (eq 6.7).
    y_amp : float
        Command amplitude.

    Returns
    -------
    float
        ``u_ref`` (0 when neither is defined).

    Examples
    --------
    >>> reference_control([[0.5]], [[1.0]], [[1.0]], [[0.5]], 2.0)
    1.0
    """
    Phi, Gamma, H, F = (np.atleast_2d(np.asarray(a, float)) for a in (Phi, Gamma, H, F))
    step = float(np.max(np.sum(np.abs(F), axis=1))) * y_amp
    steady = 0.0
    G1 = dc_gain(Phi, Gamma, H)
    if G1 is not None:
        Ginv = np.linalg.pinv(G1)
        steady = float(np.max(np.sum(np.abs(Ginv), axis=1))) * y_amp
    ref = max(step, steady)
    return ref if np.isfinite(ref) else 0.0


def dc_gain(Phi, Gamma, H) -> np.ndarray | None:
    """The DC gain ``H (I - Phi)^-1 Gamma`` of a discrete model, or None when it has a pole at
    z = 1 (``I - Phi`` condition number 1e10 or more).

    Parameters
    ----------
    Phi, Gamma, H : array_like, shapes (n, n), (n, m), (r, n)
        The discrete model.

    Returns
    -------
    ndarray, shape (r, m), or None

    Examples
    --------
    >>> dc_gain([[0.5]], [[1.0]], [[1.0]]).tolist()
    [[2.0]]
    >>> dc_gain([[1.0]], [[1.0]], [[1.0]]) is None
    True
    """
    Phi, Gamma, H = (np.atleast_2d(np.asarray(a, float)) for a in (Phi, Gamma, H))
    M = np.eye(Phi.shape[0]) - Phi
    if not np.linalg.cond(M) < 1e10:  # a pole at z = 1: no DC gain
        return None
    return H @ np.linalg.solve(M, Gamma)


def model_gain(Phi, Gamma, H) -> float:
    """The gain ``g`` of a discrete model (module docstring), output units per input unit.

    Parameters
    ----------
    Phi, Gamma, H : array_like, shapes (n, n), (n, m), (r, n)
        The discrete model.

    Returns
    -------
    float
        ``g > 0``.

    Raises
    ------
    ValueError
        The gain is zero or not finite (no input reaches an output).

    Examples
    --------
    >>> model_gain([[0.5]], [[1.0]], [[2.0]])  # DC gain 2 / (1 - 0.5)
    4.0
    >>> round(model_gain([[1.0]], [[0.1]], [[1.0]]), 4)  # an integrator, at pi/100 per sample
    3.1832
    """
    Phi, Gamma, H = (np.atleast_2d(np.asarray(a, float)) for a in (Phi, Gamma, H))
    G = dc_gain(Phi, Gamma, H)
    if G is None:
        theta = np.abs(np.log(np.linalg.eigvals(Phi).astype(complex)))
        theta = theta[theta >= 1e-6]
        w = 0.5 * float(np.min(theta)) if theta.size else np.pi / 100.0
        z = np.exp(1j * w)
        G = H @ np.linalg.solve(z * np.eye(Phi.shape[0]) - Phi, Gamma)
    g = float(np.linalg.norm(G, 2)) if G.size else 0.0
    if not (np.isfinite(g) and g > 0):
        raise ValueError(f"model: its gain is {g:g} (no input reaches an output); expected a "
                         f"model whose inputs move its outputs")
    return g


def default_limits(u_limit, y_limit, loss_limit, protect: bool, y_amp: float,
                   Phi, Gamma, H, F) -> Limits:
    """The limits of a controller: those given, the others derived (module docstring).

    Parameters
    ----------
    u_limit, y_limit, loss_limit : float or None
        As given (None: derive).
    protect : bool
        Whether the protective rules are on.
    y_amp : float
        Command amplitude (> 0).
    Phi, Gamma, H, F : array_like
        The initial design model and set-point gain (for ``u_ref``).

    Returns
    -------
    Limits
        All three, each positive (``inf`` where the module docstring says so).

    Raises
    ------
    ValueError
        ``u_limit`` must be derived but the model and gain give no reference control.

    Examples
    --------
    >>> default_limits(None, None, None, True, 1.0, [[0.5]], [[1.0]], [[1.0]], [[0.5]])
    Limits(u_limit=5.0, y_limit=10.0, loss_limit=100.0)
    >>> default_limits(None, None, None, False, 1.0, [[0.5]], [[1.0]], [[1.0]], [[0.5]])
    Limits(u_limit=inf, y_limit=inf, loss_limit=100.0)
    """
    y_amp = float(y_amp)
    if y_limit is None:
        y_limit = Y_FACTOR * y_amp if protect else np.inf
    if loss_limit is None:
        loss_limit = LOSS_FACTOR * y_amp
    if u_limit is None:
        if protect:
            ref = reference_control(Phi, Gamma, H, F, y_amp)
            if not ref > 0:
                raise ValueError("supervisor.u_limit: cannot be derived (the compensator's "
                                 "set-point gain and the model's DC gain are both zero); "
                                 "give it explicitly")
            u_limit = U_FACTOR * ref
        else:
            u_limit = np.inf
    return Limits(float(u_limit), float(y_limit), float(loss_limit))
