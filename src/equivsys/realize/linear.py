"""Partitioned linear realization algorithm (thesis section IV-E, eqs 4.41-4.53).

No iteration: with ``A`` in observer canonical form and one row of ``H`` fixed,

* ``T_H B = V_B`` (eqs 4.46-4.49) fits the first output row exactly, and
* ``H_L T_B = V_H`` (eqs 4.50-4.53) fits the remaining rows in an unweighted least-squares
  sense, ``H_L = V_H T_B^+``.

The thesis fixes ``H_U = [1 ... 1]``; then ``det(T_H) = d(1)^(n-1)`` (not stated in the
thesis; docs/errata.md), singular for any pole at ``x = 1`` (a rigid-body mode sampled in the z
domain). Normalizations offered (an implementation choice, not in the thesis):

``"ones"``
    The thesis's ``H_U = [1, ..., 1]`` (eqs 4.44-4.53).
``"first-state"``
    ``H_U = [1, 0, ..., 0]``: ``T_H = I`` for every denominator, so ``B = V_B``; the fitted
    transfer function is the same as with ``"ones"`` whenever ``T_H`` is non-singular.
``"dual"``
    The dual partition (eq 4.31 transposed to the linear setting): the first column of ``B``
    is fixed to ones, ``H`` solves the first input column exactly and the other columns of
    ``B`` follow by least squares.
``"auto"`` (default)
    ``"ones"`` when ``cond(T_H) <= cond_limit``, otherwise ``"first-state"``.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike

from equivsys.realize.faddeeva import (
    cost,
    numerator_matrices,
    observer_canonical,
    resolvent_numerators,
)

__all__ = ["LinearSolution", "partitioned_linear", "validate_polynomial", "NORMALIZATIONS"]

NORMALIZATIONS = ("auto", "ones", "first-state", "dual")
_SINGULAR = 1.0 / np.finfo(float).eps  # condition numbers at or above this count as singular


@dataclass(frozen=True)
class LinearSolution:
    """Result of :func:`partitioned_linear`.

    Parameters
    ----------
    A : ndarray, shape (n, n)
        Observer canonical dynamics matrix.
    B : ndarray, shape (n, m)
        Input matrix.
    H : ndarray, shape (r, n)
        Output matrix.
    M_fit : ndarray, shape (n, r, m)
        Refit numerator matrices ``H C_k B``.
    residual : float
        Normalized cost J of eq 4.25.
    fixed : str
        Normalization used: ``"ones"``, ``"first-state"`` or ``"dual"``.
    cond : float
        2-norm condition number of the square matrix inverted (``T_H``, or its dual).
    cond_tb : float
        Condition number (ratio of extreme singular values) of the least-squares matrix
        (``T_B``, or its dual); ``nan`` when the least-squares step is empty.

    Examples
    --------
    >>> sol = partitioned_linear([5.0, 6.0], [[[1, 1], [0, 1]], [[6, 3], [4, 3]]])
    >>> sol.fixed, round(sol.cond, 3)
    ('ones', 6.0)
    """

    A: np.ndarray
    B: np.ndarray
    H: np.ndarray
    M_fit: np.ndarray
    residual: float
    fixed: str
    cond: float
    cond_tb: float


def validate_polynomial(a: ArrayLike, M: ArrayLike) -> tuple[np.ndarray, np.ndarray]:
    """Check and convert the polynomial-matrix form ``M(x)/d(x)`` (section IV-A).

    Parameters
    ----------
    a : array_like, shape (n,)
        Monic denominator coefficients a_1..a_n.
    M : array_like, shape (n, r, m)
        Numerator matrices, ``M[k-1]`` multiplies ``x^(n-k)``.

    Returns
    -------
    a : ndarray, shape (n,)
        Float copy.
    M : ndarray, shape (n, r, m)
        Float copy.

    Examples
    --------
    >>> a, M = validate_polynomial([1.0], [[[2.0]]])
    >>> M.shape
    (1, 1, 1)
    """
    try:
        a = np.array(a, dtype=float)
        M = np.array(M, dtype=float)
    except (TypeError, ValueError) as exc:
        raise TypeError("a, M: expected real numeric arrays") from exc
    if a.ndim != 1 or a.size < 1:
        raise ValueError(f"a: expected shape (n,) with n >= 1, got {a.shape}")
    if M.ndim != 3 or M.shape[0] != a.size or M.shape[1] < 1 or M.shape[2] < 1:
        raise ValueError(f"M: expected shape ({a.size}, r, m), got {M.shape}")
    if not np.all(np.isfinite(a)):
        raise ValueError("a: entries must be finite")
    if not np.all(np.isfinite(M)):
        raise ValueError("M: entries must be finite")
    return a, M


def _cond(X: np.ndarray) -> float:
    if X.size == 0:
        return float("nan")
    s = np.linalg.svd(X, compute_uv=False)
    return float(s[0] / s[-1]) if s[-1] > 0 else float("inf")


def _solve_row_fixed(a, M, C, hu):
    """Eqs 4.46-4.53 with the given fixed first row ``hu`` of H."""
    n, r, m = M.shape
    T_H = np.stack([hu @ C[k] for k in range(n)])  # (n, n), eq 4.46
    V_B = M[:, 0, :]  # (n, m), eq 4.47
    cond = _cond(T_H)
    if not cond < _SINGULAR:
        raise ValueError(f"normalization: T_H is singular for this denominator (cond {cond:.3g};"
                         " d(1) = 0?); use 'first-state' or 'auto'")
    B = np.linalg.solve(T_H, V_B)  # eq 4.49 (V_B; the print's V_H is a typo)
    T_B = np.concatenate([C[k] @ B for k in range(n)], axis=1)  # (n, n m), eq 4.50
    H = np.empty((r, n))
    H[0] = hu
    cond_tb = float("nan")
    if r > 1:
        V_H = np.concatenate([M[k, 1:, :] for k in range(n)], axis=1)  # (r-1, n m), eq 4.51
        H[1:] = np.linalg.lstsq(T_B.T, V_H.T, rcond=None)[0].T  # eq 4.53, H_L = V_H T_B^+
        cond_tb = _cond(T_B)
    return B, H, cond, cond_tb


def _solve_dual(a, M, C):
    """Dual partition: first column of B fixed to ones, H exact on column 1, rest of B by LS."""
    n, r, m = M.shape
    b0 = np.ones(n)
    T = np.stack([C[k] @ b0 for k in range(n)], axis=1)  # (n, n)
    V = np.stack([M[k, :, 0] for k in range(n)], axis=1)  # (r, n)
    cond = _cond(T)
    if not cond < _SINGULAR:
        raise ValueError(f"normalization: the dual matrix [C_k 1] is singular (cond {cond:.3g};"
                         " d(1) = 0?); use 'first-state' or 'auto'")
    H = np.linalg.solve(T.T, V.T).T
    B = np.empty((n, m))
    B[:, 0] = b0
    cond_tb = float("nan")
    if m > 1:
        G = np.concatenate([H @ C[k] for k in range(n)], axis=0)  # (n r, n)
        W = np.concatenate([M[k, :, 1:] for k in range(n)], axis=0)  # (n r, m-1)
        B[:, 1:] = np.linalg.lstsq(G, W, rcond=None)[0]
        cond_tb = _cond(G)
    return B, H, cond, cond_tb


def partitioned_linear(a: ArrayLike, M: ArrayLike, *, normalization: str = "auto",
                       cond_limit: float = 1e6) -> LinearSolution:
    """Partitioned linear least-squares realization of ``M(x)/d(x)`` (eqs 4.41-4.53).

    Parameters
    ----------
    a : array_like, shape (n,)
        Monic denominator coefficients a_1..a_n (``a = -alpha`` for an ARMA model).
    M : array_like, shape (n, r, m)
        Numerator matrices, ``M[k-1]`` multiplies ``x^(n-k)`` (``M_k = B_k`` of the ARMA model).
    normalization : {"auto", "ones", "first-state", "dual"}
        Which elements are fixed to make the realization unique (module docstring).
    cond_limit : float
        For ``"auto"``: the largest ``cond(T_H)`` with ``H_U = ones`` that is accepted before
        falling back to ``"first-state"``.

    Returns
    -------
    LinearSolution
        ``A`` (n, n), ``B`` (n, m), ``H`` (r, n), refit, residual J, normalization and
        condition numbers.

    Examples
    --------
    >>> sol = partitioned_linear([5.0, 6.0], [[[1, 1], [0, 1]], [[6, 3], [4, 3]]])
    >>> (sol.B.round(12) + 0.0).tolist(), (sol.H.round(12) + 0.0).tolist()  # eqs 4.59, 4.60
    ([[0.0, 0.25], [1.0, 0.75]], [[1.0, 1.0], [4.0, 0.0]])
    """
    a, M = validate_polynomial(a, M)
    if normalization not in NORMALIZATIONS:
        raise ValueError(f"normalization: expected one of {NORMALIZATIONS}, got {normalization!r}")
    if not (bool(np.isscalar(cond_limit)) and cond_limit >= 1):
        raise ValueError(f"cond_limit: expected a number >= 1, got {cond_limit!r}")
    n = a.size
    A = observer_canonical(a)
    C = resolvent_numerators(a)
    ones = np.ones(n)
    first = np.zeros(n)
    first[0] = 1.0
    fixed = normalization
    if normalization == "auto":
        T_H = np.stack([ones @ C[k] for k in range(n)])
        fixed = "ones" if _cond(T_H) <= cond_limit else "first-state"
    if fixed == "dual":
        B, H, cond, cond_tb = _solve_dual(a, M, C)
    else:
        B, H, cond, cond_tb = _solve_row_fixed(a, M, C, ones if fixed == "ones" else first)
    M_fit = numerator_matrices(H, C, B)
    return LinearSolution(A=A, B=B, H=H, M_fit=M_fit, residual=cost(M, M_fit), fixed=fixed,
                          cond=cond, cond_tb=cond_tb)
