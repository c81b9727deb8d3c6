"""Steady-state discrete LQ output regulator (thesis section V-C, eqs 5.10-5.14).

Plant model and cost::

    x(k+1) = Phi x(k) + Gamma u(k),   y(k) = H x(k)
    J = sum_k [ y(k+1)' (rho Q_y) y(k+1) + u(k)' Q_u u(k) ],   Q_y = I_r,  Q_u = I_m (default)

Weighting y(k+1) rather than y(k) changes the infinite sum by a constant only, so the gain is
the standard discrete LQR with state weight ``Q_x = rho H' H``::

    C = (Q_u + Gamma' S Gamma)^-1 Gamma' S Phi                    (5.13)
    S = (Phi - Gamma C)' S (Phi - Gamma C) + C' Q_u C + Q_x        (5.14)
    u(k) = -C xh(k)                                               (5.14, second use)

``S = solve_discrete_are(Phi, Gamma, Q_x, Q_u)`` (fallback: :mod:`equivsys.design.riccati`).
A given state weight ``Q`` replaces ``rho H'H`` entirely (section VI-A: the helicopter's
published C of eq 6.11 needs ``Q = diag(5, 500)``). Existence: ``(Phi, Gamma)`` stabilizable and
``(Phi, Q_x^(1/2))`` detectable; both are checked before the solver runs and reported as
:class:`~equivsys.design.checks.UncontrollableModeError` /
:class:`~equivsys.design.checks.UndetectableModeError`.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np
from numpy.typing import ArrayLike

from equivsys.design._validate import as_output, as_positive, as_weight, system_matrices
from equivsys.design.checks import (
    UncontrollableModeError,
    UndetectableModeError,
    _fmt,
    uncontrollable_modes,
    unobservable_modes,
)
from equivsys.design.riccati import solve_dare

__all__ = ["RegulatorGain", "regulator_gain", "state_weight"]


class RegulatorGain(NamedTuple):
    """Steady-state regulator gain and Riccati solution (unpacks as ``C, S``).

    Parameters
    ----------
    C : ndarray, shape (m, n)
        Feedback gain of eq 5.13 (``u = -C x``).
    S : ndarray, shape (n, n)
        Stabilizing solution of eq 5.14 (the value function ``x' S x``).

    Examples
    --------
    >>> C, S = regulator_gain([[0.5]], [[1.0]], [[1.0]], 1.0)
    >>> round(float(C[0, 0]), 6), round(float(S[0, 0]), 6)
    (0.265564, 1.132782)
    """

    C: np.ndarray
    S: np.ndarray


def state_weight(H: ArrayLike, rho: float, Q: ArrayLike | None = None) -> np.ndarray:
    """The regulator's state weight: ``rho H'H`` by default, or ``Q`` when given.

    Parameters
    ----------
    H : array_like, shape (r, n)
        Output matrix.
    rho : float
        Output weight ``rho_C`` (> 0); unused when ``Q`` is given.
    Q : array_like, shape (n, n), optional
        Symmetric positive semi-definite state weight that replaces ``rho H'H``.

    Returns
    -------
    ndarray, shape (n, n)
        ``Q_x``.

    Examples
    --------
    >>> state_weight([[0.0, 1.0]], 500.0).tolist()
    [[0.0, 0.0], [0.0, 500.0]]
    """
    H = as_output(H)
    rho = as_positive(rho, "rho")
    n = H.shape[1]
    if Q is None:
        return rho * (H.T @ H)
    return as_weight(Q, "Q", n, definite=False)


def _regulator(Phi, Gamma, H, rho, Q, Qu, method="auto"):
    """Shared implementation; returns (C, S, solver name)."""
    Phi, Gamma, H = system_matrices(Phi, Gamma, H)
    m = Gamma.shape[1]
    Qx = state_weight(H, rho, Q)
    R = np.eye(m) if Qu is None else as_weight(Qu, "Qu", m, definite=True)
    bad = uncontrollable_modes(Phi, Gamma)
    if bad.size:
        raise UncontrollableModeError(
            f"(Phi, Gamma) is not stabilizable: mode(s) z = {_fmt(bad)} are uncontrollable and "
            "not stable, so no stabilizing LQ regulator exists (classify them as sensor noise "
            "or a disturbance: noise_states / disturbance_states)",
            bad,
        )
    w, V = np.linalg.eigh(Qx)
    Qhalf = (V * np.sqrt(np.clip(w, 0.0, None))) @ V.T
    # detectability does not depend on the weight's magnitude, but the PBH tolerance is
    # relative to ||[Phi; Q^(1/2)]||: test the unit-norm square root
    scale = float(np.linalg.norm(Qhalf, 2))
    bad = unobservable_modes(Phi, Qhalf / scale if scale > 0.0 else Qhalf)
    if bad.size:
        which = "Q" if Q is not None else "rho H'H (i.e. (Phi, H))"
        raise UndetectableModeError(
            f"the state weight {which} does not detect mode(s) z = {_fmt(bad)}: "
            "the regulator Riccati equation has no stabilizing solution",
            bad,
        )
    sol = solve_dare(Phi, Gamma, Qx, R, what="LQ regulator", method=method)
    return sol.G, sol.X, sol.method


def regulator_gain(
    Phi: ArrayLike,
    Gamma: ArrayLike,
    H: ArrayLike,
    rho: float,
    *,
    Q: ArrayLike | None = None,
    Qu: ArrayLike | float | None = None,
) -> RegulatorGain:
    """Steady-state LQ output regulator gain (eqs 5.13-5.14).

    Parameters
    ----------
    Phi : array_like, shape (n, n)
        Discrete dynamics matrix.
    Gamma : array_like, shape (n, m)
        Discrete input matrix (a length-n vector is one input).
    H : array_like, shape (r, n)
        Output matrix (a length-n vector is one output).
    rho : float
        Output weight ``rho_C`` (> 0); the state weight is ``rho H'H`` unless ``Q`` is given.
    Q : array_like, shape (n, n), optional
        State weight that replaces ``rho H'H`` entirely (symmetric positive semi-definite).
    Qu : array_like or float, optional
        Input weight, (m, m) positive definite or a scalar times ``I_m``; default ``I_m``.

    Returns
    -------
    RegulatorGain
        ``C`` (m, n), the gain of ``u = -C x``, and ``S`` (n, n); unpack as ``C, S``.

    Raises
    ------
    UncontrollableModeError
        ``(Phi, Gamma)`` is not stabilizable.
    UndetectableModeError
        The state weight does not detect a mode on or outside the unit circle.
    ValueError, TypeError
        Bad shapes, non-finite entries, ``rho <= 0``, a weight that is not symmetric
        (semi-)definite; the message names the argument.

    Examples
    --------
    Helicopter hover model of section VI-A with ``Q = diag(5, 500)`` (fitted to eq 6.11):

    >>> from equivsys.models import StateSpace, discretize
    >>> d = discretize(StateSpace([[2.0, -2.0], [1.0, 0.0]], [[2.0], [0.0]], [[0.0, 1.0]]), 0.05)
    >>> C, S = regulator_gain(d.A, d.B, d.H, 500.0, Q=np.diag([5.0, 500.0]))
    >>> np.round(C.ravel(), 3).tolist()
    [5.26, 15.403]
    """
    C, S, _ = _regulator(Phi, Gamma, H, rho, Q, Qu)
    return RegulatorGain(C, S)
