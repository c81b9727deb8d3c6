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

:func:`dare` adds Newton refinement in correction form: with the gain ``G`` of the current ``X``
and ``A_c = A - B G``, the DARE residual ``Res(X)`` gives the Newton step ``D`` from the Stein
equation ``D = A_c' D A_c + Res(X)`` (solved by Smith's squaring iteration, ``log2`` steps),
``X <- X + D``. Doubling alone loses accuracy when its iterates grow large (the observer
canonical form of order > ~10: relative residual 1e-7..1e-5 at n = 20); one or two refinement
steps bring the residual back to the level of ``solve_discrete_are``.
"""

from __future__ import annotations

import numpy as np
import scipy.linalg

# the compiled kernels live in one module so that numba's on-disk cache is invalidated together
from equivsys.design._fastdesign import _dare, _sda, schur_stable

__all__ = ["sda", "dare", "residual", "schur_stable", "solve_dare_fast"]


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


def dare(A, B, Q, R, *, tol: float = 1e-14, maxit: int = 60, res_target: float = 1e-13,
         max_newton: int = 3):
    """Stabilizing DARE solution by doubling with Newton refinement (module docstring).

    Parameters
    ----------
    A : array_like, shape (n, n)
        Dynamics (``Phi`` for the regulator, ``Phi'`` for the filter).
    B : array_like, shape (n, m)
        Input matrix.
    Q : array_like, shape (n, n)
        State weight (symmetric, positive semi-definite).
    R : array_like, shape (m, m)
        Input weight (symmetric positive definite).
    tol : float
        Stopping tolerance of the doubling iteration (see :func:`sda`).
    maxit : int
        Doubling iteration limit.
    res_target : float
        Relative residual (:func:`residual`) below which no Newton step is taken.
    max_newton : int
        Largest number of Newton refinement steps (0: doubling only).

    Returns
    -------
    X : ndarray, shape (n, n)
        The solution.
    iterations : int
        Doubling iterations (-1: the doubling did not converge).
    newton_steps : int
        Refinement steps taken.
    rel_residual : float
        Relative residual of ``X``.

    Examples
    --------
    >>> X, it, steps, res = dare([[0.9]], [[1.0]], [[1.0]], [[1.0]])
    >>> bool(abs(X[0, 0] - scipy.linalg.solve_discrete_are([[0.9]], [[1.0]], [[1.0]],
    ...                                                    [[1.0]])[0, 0]) < 1e-12), res < 1e-13
    (True, True)
    """
    A, B, Q, R = (np.ascontiguousarray(a, dtype=float) for a in (A, B, Q, R))
    X, _, it, steps, res = _dare(A, B, Q, R, float(tol), int(maxit), float(res_target),
                                 int(max_newton))
    return X, it, steps, float(res)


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

    Examples
    --------
    >>> residual([[0.5]], [[1.0]], [[1.0]], [[1.0]], [[1.0]])
    0.125
    """
    A, B, Q, R, X = (np.asarray(a, dtype=float) for a in (A, B, Q, R, X))
    BX = B.T @ X
    res = A.T @ X @ A - A.T @ X @ B @ np.linalg.solve(R + BX @ B, BX @ A) + Q - X
    return float(np.linalg.norm(res) / max(1.0, np.linalg.norm(X)))


def solve_dare_fast(A, B, Q, R, rtol: float = 1e-9):
    """DARE by refined doubling (:func:`dare`), checked, with ``solve_discrete_are`` as fallback.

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
    X, it, _, res = dare(A, B, Q, R)
    if it > 0 and np.all(np.isfinite(X)) and res <= rtol:
        return X, "doubling"
    return scipy.linalg.solve_discrete_are(A, B, Q, R), "scipy"
