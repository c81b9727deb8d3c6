"""Structure-preserving doubling for the discrete algebraic Riccati equation (issue 8 item 4).

Solves ``X = A' X A - A' X B (R + B' X B)^-1 B' X A + Q`` by the doubling iteration of Chu, Fan,
Lin and Wang (2004)::

    A_0 = A,  G_0 = B R^-1 B',  H_0 = Q
    W_k = I + G_k H_k
    A_(k+1) = A_k W_k^-1 A_k
    G_(k+1) = G_k + A_k W_k^-1 G_k A_k'
    H_(k+1) = H_k + A_k' H_k W_k^-1 A_k        ->  X  (quadratically)

compiled with numba, so that a redesign does not pay scipy's Python overhead. It is an
alternative, not the default: :func:`solve_dare_fast` checks the relative residual and falls
back to ``scipy.linalg.solve_discrete_are`` (the reference it is tested against to 1e-10).
"""

from __future__ import annotations

import numba as nb
import numpy as np
import scipy.linalg

__all__ = ["sda", "solve_dare_fast"]


@nb.njit(cache=True)
def _sda(A, G, H, tol, maxit):
    n = A.shape[0]
    eye = np.eye(n)
    Ak, Gk, Hk = A.copy(), G.copy(), H.copy()
    for it in range(maxit):
        W = eye + Gk @ Hk
        WA = np.linalg.solve(W, Ak)          # W^-1 A_k
        WG = np.linalg.solve(W, Gk)          # W^-1 G_k
        Hn = Hk + Ak.T @ Hk @ WA
        Gn = Gk + Ak @ WG @ Ak.T
        An = Ak @ WA
        diff = np.max(np.abs(Hn - Hk))
        scale = max(1.0, np.max(np.abs(Hn)))
        Ak, Gk, Hk = An, 0.5 * (Gn + Gn.T), 0.5 * (Hn + Hn.T)
        if diff <= tol * scale:
            return Hk, it + 1
    return Hk, -1


def sda(A, B, Q, R, tol: float = 1e-14, maxit: int = 60):
    """Stabilizing solution of the DARE by structure-preserving doubling.

    Parameters
    ----------
    A : array_like, shape (n, n)
        Dynamics (``Phi`` for the regulator, ``Phi'`` for the filter).
    B : array_like, shape (n, m)
        Input matrix (``Gamma``; ``H'`` for the filter).
    Q : array_like, shape (n, n)
        State weight (symmetric, positive semi-definite).
    R : array_like, shape (m, m)
        Input weight (symmetric positive definite).
    tol : float
        Relative change of the iterate at which the iteration stops.
    maxit : int
        Iteration limit.

    Returns
    -------
    X : ndarray, shape (n, n)
        The solution.
    iterations : int
        Iterations used (-1: not converged).

    Examples
    --------
    >>> X, it = sda([[0.9]], [[1.0]], [[1.0]], [[1.0]])
    >>> round(float(X[0, 0]), 10) == round(float(scipy.linalg.solve_discrete_are(
    ...     [[0.9]], [[1.0]], [[1.0]], [[1.0]])[0, 0]), 10)
    True
    """
    A = np.ascontiguousarray(A, dtype=float)
    B = np.ascontiguousarray(B, dtype=float)
    Q = np.ascontiguousarray(Q, dtype=float)
    R = np.ascontiguousarray(R, dtype=float)
    G = B @ np.linalg.solve(R, B.T)
    return _sda(A, np.ascontiguousarray(G), Q, float(tol), int(maxit))


def residual(A, B, Q, R, X) -> float:
    """Relative residual of a DARE solution (Frobenius norms).

    Parameters
    ----------
    A, B, Q, R : array_like
        The equation's matrices (see :func:`sda`).
    X : array_like
        Candidate solution.

    Returns
    -------
    float
        ``|A'XA - A'XB (R + B'XB)^-1 B'XA + Q - X| / max(1, |X|)``.
    """
    A, B, Q, R, X = (np.asarray(a, dtype=float) for a in (A, B, Q, R, X))
    BX = B.T @ X
    res = A.T @ X @ A - A.T @ X @ B @ np.linalg.solve(R + BX @ B, BX @ A) + Q - X
    return float(np.linalg.norm(res) / max(1.0, np.linalg.norm(X)))


def solve_dare_fast(A, B, Q, R, rtol: float = 1e-9):
    """DARE by doubling, checked, with ``scipy.linalg.solve_discrete_are`` as the fallback.

    Parameters
    ----------
    A, B, Q, R : array_like
        The equation's matrices (see :func:`sda`).
    rtol : float
        Largest acceptable relative residual of the doubling solution.

    Returns
    -------
    X : ndarray, shape (n, n)
        The stabilizing solution.
    solver : str
        ``"doubling"`` or ``"scipy"``.

    Examples
    --------
    >>> X, solver = solve_dare_fast([[0.9]], [[1.0]], [[1.0]], [[1.0]])
    >>> solver
    'doubling'
    """
    X, it = sda(A, B, Q, R)
    if it > 0 and np.all(np.isfinite(X)) and residual(A, B, Q, R, X) <= rtol:
        return X, "doubling"
    return scipy.linalg.solve_discrete_are(A, B, Q, R), "scipy"
