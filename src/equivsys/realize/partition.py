"""Linear parts of the partitioned costs (thesis section IV-C, eqs 4.28-4.31).

* :func:`b_from_h` -- ``B(H) = (H C_n)^+ M_n`` (eq 4.30), generalized to r < n.
* :func:`constrained_system` -- the KKT system of that generalization.
* :func:`h_from_b` -- ``H(B) = M_n (C_n B)^+`` (eq 4.31, dual partition).
"""

from __future__ import annotations

import numpy as np

from equivsys.realize.faddeeva import residual_weights, resolvent_numerators  # noqa: F401

__all__ = ["b_from_h", "constrained_system", "h_from_b"]


def b_from_h(H: np.ndarray, C: np.ndarray, M: np.ndarray) -> np.ndarray:
    """``B(H)``, the linear part of the partitioned cost (eq 4.30 and its generalization).

    ``r >= n``: ``B = (H C_n)^+ M_n`` (eq 4.30; for r = n the constant term is fitted exactly,
    the thesis's 2x2x2 case). ``r < n``: eq 4.30 leaves ``n - r`` directions of each column of B
    free; they are chosen to minimize the normalized residuals of the other terms k < n, i.e.
    ``min sum_(k<n) |(M_k - H C_k B) / M~_k|^2`` subject to ``H C_n B = M_n`` (implementation
    choice, see docs/realization.md), which reduces to eq 4.30 when r = n.

    Parameters
    ----------
    H : array_like, shape (r, n)
        Output matrix.
    C : array_like, shape (n, n, n)
        Resolvent numerators.
    M : array_like, shape (n, r, m)
        Numerator matrices.

    Returns
    -------
    ndarray, shape (n, m)
        Input matrix.

    Examples
    --------
    >>> C = resolvent_numerators([5.0, 6.0])
    >>> b_from_h([[1, 1], [4, 0]], C, [[[1, 1], [0, 1]], [[6, 3], [4, 3]]]).round(12).tolist()
    [[0.0, 0.25], [1.0, 0.75]]
    """
    H = np.asarray(H, float)
    C = np.asarray(C, float)
    M = np.asarray(M, float)
    n, r, m = M.shape
    G = H @ C[-1]
    if r >= n:
        return np.linalg.lstsq(G, M[-1], rcond=None)[0]
    B = np.empty((n, m))
    for j in range(m):
        kkt, rhs = constrained_system(H, C, M, j)
        B[:, j] = np.linalg.lstsq(kkt, rhs, rcond=None)[0][:n]
    return B


def constrained_system(H: np.ndarray, C: np.ndarray, M: np.ndarray,
                       j: int) -> tuple[np.ndarray, np.ndarray]:
    """KKT system of the r < n generalization of eq 4.30 for column ``j`` of B.

    Parameters
    ----------
    H : ndarray, shape (r, n)
        Output matrix.
    C : ndarray, shape (n, n, n)
        Resolvent numerators.
    M : ndarray, shape (n, r, m)
        Numerator matrices.
    j : int
        Input column.

    Returns
    -------
    kkt : ndarray, shape (n + r, n + r)
        ``[[K' K, G'], [G, 0]]`` with ``K = D_j [H C_1; ...; H C_(n-1)]``, ``G = H C_n``.
    rhs : ndarray, shape (n + r,)
        ``[K' v_j, M_n[:, j]]`` with ``v_j = D_j [M_1[:, j]; ...]``.

    Examples
    --------
    >>> C = resolvent_numerators([0.1, 0.2, 0.3])
    >>> kkt, rhs = constrained_system(np.ones((1, 3)), C, np.ones((3, 1, 1)), 0)
    >>> kkt.shape, rhs.shape
    ((4, 4), (4,))
    """
    n, r, _ = M.shape
    D = 1.0 / residual_weights(M)[:-1, :, j].reshape(-1)  # ((n-1) r,)
    K = D[:, None] * np.concatenate([H @ C[k] for k in range(n - 1)], axis=0)
    v = D * M[:-1, :, j].reshape(-1)
    G = H @ C[-1]
    kkt = np.zeros((n + r, n + r))
    kkt[:n, :n] = K.T @ K
    kkt[:n, n:] = G.T
    kkt[n:, :n] = G
    return kkt, np.concatenate([K.T @ v, M[-1, :, j]])


def h_from_b(B: np.ndarray, C: np.ndarray, M: np.ndarray) -> np.ndarray:
    """``H = M_n (C_n B)^+``, the linear part of the dual partition (eq 4.31).

    Parameters
    ----------
    B : array_like, shape (n, m)
        Input matrix.
    C : array_like, shape (n, n, n)
        Resolvent numerators.
    M : array_like, shape (n, r, m)
        Numerator matrices.

    Returns
    -------
    ndarray, shape (r, n)
        Minimum-norm least-squares solution.

    Examples
    --------
    >>> C = resolvent_numerators([5.0, 6.0])
    >>> h_from_b([[0, .25], [1, .75]], C, [[[1, 1], [0, 1]], [[6, 3], [4, 3]]]).round(9).tolist()
    [[1.0, 1.0], [4.0, 0.0]]
    """
    G = np.asarray(C, float)[-1] @ np.asarray(B, float)  # (n, m)
    return np.linalg.lstsq(G.T, np.asarray(M, float)[-1].T, rcond=None)[0].T
