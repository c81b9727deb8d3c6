"""Discrete algebraic Riccati equation with a verified solution and a documented fallback.

Solves, for the stabilizing symmetric ``X >= 0``, the DARE that both chapter V designs need
(thesis sections V-B and V-C, eqs 5.8 and 5.14)::

    X = A' X A - A' X B (R + B' X B)^-1 B' X A + Q
    G = (R + B' X B)^-1 B' X A            (gain; A - B G is Schur stable)

The regulator uses ``(A, B) = (Phi, Gamma)`` and ``G = C``; the Kalman predictor uses the dual
``(A, B) = (Phi', H')`` and ``G = K'``.

Primary solver: :func:`scipy.linalg.solve_discrete_are`. Its result is accepted only when it is
finite, its relative residual is at most :data:`RESIDUAL_TOL` and ``A - B G`` is stable.
**Fallback (only when that fails)**: the structure-preserving doubling algorithm (SDA; Chu, Fan
and Lin, 2005), with ``A_0 = A``, ``G_0 = B R^-1 B'``, ``H_0 = Q``::

    W_k     = I + G_k H_k
    A_{k+1} = A_k W_k^-1 A_k
    G_{k+1} = G_k + A_k W_k^-1 G_k A_k'
    H_{k+1} = H_k + A_k' H_k W_k^-1 A_k           (H_k -> X quadratically)

It is the Riccati difference equation evaluated at doubling horizons (2^k steps per iteration),
needs no stabilizing initial gain, and is stopped when ``||H_{k+1} - H_k|| <= 1e-14 ||H_{k+1}||``
or after :data:`SDA_MAX_ITER` iterations. A fallback is reported with a ``RuntimeWarning`` and
in :attr:`DareSolution.method`; when the fallback also fails the result is a
:class:`~equivsys.design.checks.RiccatiError`, never an unverified gain.
"""

from __future__ import annotations

import warnings
from typing import NamedTuple

import numpy as np
import scipy.linalg
from numpy.typing import ArrayLike

from equivsys.design.checks import RiccatiError

__all__ = ["DareSolution", "solve_dare", "dare_residual", "RESIDUAL_TOL", "SDA_MAX_ITER"]

#: Largest accepted relative residual ``||res||_F / max(1, ||X||_F, ||Q||_F)``.
RESIDUAL_TOL = 1e-7
#: Iteration limit of the doubling fallback (quadratic convergence needs far fewer).
SDA_MAX_ITER = 200


class DareSolution(NamedTuple):
    """Result of :func:`solve_dare`.

    Parameters
    ----------
    X : ndarray, shape (n, n)
        Stabilizing symmetric solution.
    G : ndarray, shape (m, n)
        Gain ``(R + B' X B)^-1 B' X A``.
    method : str
        ``"scipy"`` or ``"doubling"`` (the fallback).
    residual : float
        Relative residual of the returned ``X``.

    Examples
    --------
    >>> sol = solve_dare(np.array([[0.5]]), np.array([[1.0]]), np.eye(1), np.eye(1))
    >>> sol.method, round(float(sol.G[0, 0]), 6)
    ('scipy', 0.265564)
    """

    X: np.ndarray
    G: np.ndarray
    method: str
    residual: float


def _gain(A, B, R, X) -> np.ndarray:
    return np.linalg.solve(R + B.T @ X @ B, B.T @ X @ A)


def dare_residual(A: np.ndarray, B: np.ndarray, Q: np.ndarray, R: np.ndarray,
                  X: np.ndarray) -> float:
    """Relative residual of ``X`` in the DARE ``A'XA - X - A'XB (R + B'XB)^-1 B'XA + Q = 0``.

    Parameters
    ----------
    A : ndarray, shape (n, n)
        State matrix.
    B : ndarray, shape (n, m)
        Input matrix.
    Q : ndarray, shape (n, n)
        State weight.
    R : ndarray, shape (m, m)
        Input weight (positive definite).
    X : ndarray, shape (n, n)
        Candidate solution.

    Returns
    -------
    float
        ``||residual||_F / max(1, ||X||_F, ||Q||_F)``.

    Examples
    --------
    >>> dare_residual(np.eye(1) * 0.5, np.eye(1), np.eye(1), np.eye(1), np.eye(1))
    0.125
    """
    BX = B.T @ X
    res = A.T @ X @ A - X - (BX @ A).T @ np.linalg.solve(R + BX @ B, BX @ A) + Q
    scale = max(1.0, float(np.linalg.norm(X)), float(np.linalg.norm(Q)))
    return float(np.linalg.norm(res) / scale)


def _verify(A, B, Q, R, X) -> tuple[bool, str, float, np.ndarray | None]:
    if not np.all(np.isfinite(X)):
        return False, "non-finite solution", np.inf, None
    X = 0.5 * (X + X.T)
    res = dare_residual(A, B, Q, R, X)
    if not res <= RESIDUAL_TOL:
        return False, f"relative residual {res:.3g} > {RESIDUAL_TOL:g}", res, None
    G = _gain(A, B, R, X)
    rho = float(np.max(np.abs(np.linalg.eigvals(A - B @ G))))
    if not rho < 1.0:
        return False, f"solution is not stabilizing (spectral radius {rho:.6g})", res, None
    return True, "", res, G


def _doubling(A, B, Q, R) -> np.ndarray:
    """Structure-preserving doubling iteration (module docstring); returns H_k."""
    n = A.shape[0]
    Ak = A.copy()
    Gk = B @ np.linalg.solve(R, B.T)
    Gk = 0.5 * (Gk + Gk.T)
    Hk = Q.copy()
    eye = np.eye(n)
    for _ in range(SDA_MAX_ITER):
        W = eye + Gk @ Hk
        WA = np.linalg.solve(W, Ak)
        WG = np.linalg.solve(W, Gk)
        A_next = Ak @ WA
        G_next = Gk + Ak @ WG @ Ak.T
        H_next = Hk + Ak.T @ Hk @ WA
        G_next = 0.5 * (G_next + G_next.T)
        H_next = 0.5 * (H_next + H_next.T)
        if not (np.all(np.isfinite(H_next)) and np.all(np.isfinite(A_next))):
            break
        done = np.linalg.norm(H_next - Hk) <= 1e-14 * max(1.0, float(np.linalg.norm(H_next)))
        Ak, Gk, Hk = A_next, G_next, H_next
        if done:
            return Hk
    return Hk


def solve_dare(A: ArrayLike, B: ArrayLike, Q: ArrayLike, R: ArrayLike, *, what: str = "DARE",
               method: str = "auto") -> DareSolution:
    """Stabilizing solution of the discrete algebraic Riccati equation (module docstring).

    Parameters
    ----------
    A : ndarray, shape (n, n)
        State matrix (``Phi`` for the regulator, ``Phi'`` for the filter).
    B : ndarray, shape (n, m)
        Input matrix (``Gamma``, or ``H'`` for the filter).
    Q : ndarray, shape (n, n)
        Symmetric positive semi-definite state weight (or process-noise covariance).
    R : ndarray, shape (m, m)
        Symmetric positive definite input weight (or measurement-noise covariance).
    what : str
        Name used in warnings and errors (e.g. ``"regulator"``).
    method : {"auto", "scipy", "doubling"}
        ``"auto"`` (default): scipy, then the doubling fallback when scipy fails. The other two
        force one solver (for tests); a forced solver that fails raises.

    Returns
    -------
    DareSolution
        ``X``, gain ``G``, the solver used and the residual.

    Raises
    ------
    RiccatiError
        When no verified stabilizing solution was found.

    Examples
    --------
    >>> sol = solve_dare(np.array([[1.1]]), np.array([[1.0]]), np.eye(1), np.eye(1))
    >>> sol.method, round(float(sol.X[0, 0]), 6)
    ('scipy', 1.773771)
    """
    if method not in ("auto", "scipy", "doubling"):
        raise ValueError(f"method: expected 'auto', 'scipy' or 'doubling', got {method!r}")
    reason = ""
    if method in ("auto", "scipy"):
        try:
            X = scipy.linalg.solve_discrete_are(A, B, Q, R)
        except (np.linalg.LinAlgError, ValueError) as exc:
            ok, reason = False, f"solve_discrete_are raised {type(exc).__name__}: {exc}"
        else:
            ok, reason, res, G = _verify(A, B, Q, R, X)
            if ok and G is not None:
                return DareSolution(0.5 * (X + X.T), G, "scipy", res)
        if method == "scipy":
            raise RiccatiError(f"{what}: {reason}")
        warnings.warn(
            f"{what}: scipy.linalg.solve_discrete_are failed ({reason}); "
            "falling back to the structure-preserving doubling iteration",
            RuntimeWarning,
            stacklevel=3,
        )
    X = _doubling(A, B, Q, R)
    ok, reason2, res, G = _verify(A, B, Q, R, X)
    if ok and G is not None:
        return DareSolution(0.5 * (X + X.T), G, "doubling", res)
    first = f"scipy: {reason}; " if reason else ""
    raise RiccatiError(
        f"{what}: no stabilizing Riccati solution found ({first}doubling: {reason2})"
    )
