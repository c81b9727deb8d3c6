"""Steady-state discrete Kalman predictor (thesis section V-B, eqs 5.1-5.9).

Model (unit covariances because identification scales the variables, rho the only knob)::

    x(k+1) = Phi x(k) + Gamma_w w(k),   w ~ N(0, rho I),  Gamma_w = I_n by default
    y(k)   = H x(k) + v(k),             v ~ N(0, R),      R = I_r by default

Steady-state one-step predictor, in the form the compensator of eq 6.6 uses (with ``+K``)::

    K = Phi P H' (R + H P H')^-1                                  (5.7)
    P = Phi P Phi' - Phi P H' (R + H P H')^-1 H P Phi' + rho Gamma_w Gamma_w'   (5.8, the DARE)
    xh(k+1) = Phi xh(k) + Gamma u(k) + K [y(k) - H xh(k)]         (5.5 / 6.6)

``P`` is the steady-state covariance of the prediction error ``x - xh``. It is the dual DARE
``solve_discrete_are(Phi', H', rho Gamma_w Gamma_w', R)`` (see :mod:`equivsys.design.riccati`
for the fallback). Existence: ``(Phi, H)`` detectable and ``(Phi, Gamma_w)`` stabilizable
(always true with ``Gamma_w = I``); both are checked first and reported as
:class:`~equivsys.design.checks.UndetectableModeError` /
:class:`~equivsys.design.checks.UncontrollableModeError`.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np
from numpy.typing import ArrayLike

from equivsys.design._validate import as_matrix, as_output, as_positive, as_square, as_weight
from equivsys.design.checks import (
    UncontrollableModeError,
    UndetectableModeError,
    _fmt,
    uncontrollable_modes,
    unobservable_modes,
)
from equivsys.design.riccati import solve_dare

__all__ = ["KalmanGain", "kalman_gain"]


class KalmanGain(NamedTuple):
    """Steady-state predictor gain and error covariance (unpacks as ``K, P``).

    Parameters
    ----------
    K : ndarray, shape (n, r)
        Predictor gain of eq 5.7.
    P : ndarray, shape (n, n)
        Steady-state covariance of the one-step prediction error (eq 5.8).

    Examples
    --------
    >>> K, P = kalman_gain([[0.5]], [[1.0]], 1.0)
    >>> round(float(K[0, 0]), 6), round(float(P[0, 0]), 6)
    (0.265564, 1.132782)
    """

    K: np.ndarray
    P: np.ndarray


def _kalman(Phi, H, rho, Gamma_w, R, method="auto"):
    """Shared implementation; returns (K, P, solver name)."""
    Phi = as_square(Phi, "Phi")
    n = Phi.shape[0]
    H = as_output(H, n)
    r = H.shape[0]
    rho = as_positive(rho, "rho")
    Gw = np.eye(n) if Gamma_w is None else as_matrix(Gamma_w, "Gamma_w", (n, None))
    Rm = np.eye(r) if R is None else as_weight(R, "R", r, definite=True)
    bad = unobservable_modes(Phi, H)
    if bad.size:
        raise UndetectableModeError(
            f"(Phi, H) is not detectable: mode(s) z = {_fmt(bad)} are unobservable and not "
            "stable, so no steady-state Kalman filter exists",
            bad,
        )
    bad = uncontrollable_modes(Phi, Gw)
    if bad.size:
        raise UncontrollableModeError(
            f"(Phi, Gamma_w) is not stabilizable: process noise does not reach mode(s) "
            f"z = {_fmt(bad)}",
            bad,
        )
    W = rho * (Gw @ Gw.T)
    sol = solve_dare(Phi.T, H.T, W, Rm, what="Kalman filter", method=method)
    return sol.G.T.copy(), sol.X, sol.method


def kalman_gain(
    Phi: ArrayLike,
    H: ArrayLike,
    rho: float,
    *,
    Gamma_w: ArrayLike | None = None,
    R: ArrayLike | float | None = None,
) -> KalmanGain:
    """Steady-state discrete Kalman predictor gain (eqs 5.7-5.8).

    Parameters
    ----------
    Phi : array_like, shape (n, n)
        Discrete dynamics matrix of the design model.
    H : array_like, shape (r, n)
        Output matrix (a length-n vector is read as one output).
    rho : float
        Process-noise intensity ``rho_K`` (> 0); the noise covariance is ``rho I``.
    Gamma_w : array_like, shape (n, q), optional
        Process-noise input matrix; default the identity (the thesis's choice).
    R : array_like or float, optional
        Measurement-noise covariance, (r, r) positive definite or a scalar times ``I``;
        default ``I_r``.

    Returns
    -------
    KalmanGain
        ``K`` (n, r), the predictor gain ``Phi P H' (R + H P H')^-1``, and ``P`` (n, n), the
        prediction-error covariance; unpack as ``K, P = kalman_gain(...)``.

    Raises
    ------
    UndetectableModeError
        ``(Phi, H)`` is not detectable.
    UncontrollableModeError
        ``(Phi, Gamma_w)`` is not stabilizable.
    ValueError, TypeError
        Bad shapes, non-finite entries, ``rho <= 0``; the message names the argument.

    Examples
    --------
    Helicopter hover model of section VI-A (printed K: eq 6.10), ``rho_K = 1e3``:

    >>> from equivsys.models import StateSpace, discretize
    >>> d = discretize(StateSpace([[2.0, -2.0], [1.0, 0.0]], [[2.0], [0.0]], [[0.0, 1.0]]), 0.05)
    >>> K, P = kalman_gain(d.A, d.H, 1e3)
    >>> np.round(K.ravel(), 4).tolist()
    [4.2208, 1.2028]
    """
    K, P, _ = _kalman(Phi, H, rho, Gamma_w, R)
    return KalmanGain(K, P)
