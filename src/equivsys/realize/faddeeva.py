"""Observer canonical form, Leverrier-Souriau-Faddeeva-Frame matrices and the normalized cost.

Implements the pieces shared by thesis sections IV-B to IV-E:

* :func:`observer_canonical` -- ``A`` with first column ``-a`` and ones on the super-diagonal
  (section IV-B; eq 4.55 for the IV-F example).
* :func:`faddeeva_matrices` -- the numerator matrices of the resolvent,
  ``adj(xI - A) = C_1 x^(n-1) + ... + C_n`` (eq 4.41, refs 51/52), with the recomputed
  coefficients ``a_k = -trace(A C_k)/k`` and the Cayley-Hamilton residual ``A C_n + a_n I``.
* :func:`numerator_matrices` -- ``H C_k B``, k = 1..n, the numerator of ``H (xI - A)^-1 B``
  (eq 4.42).
* :func:`normalized_residuals` and :func:`cost` -- ``R_k = (M_k - H C_k B) / M~_k`` with the
  1e-6 guard and ``J = sum R_k[i, j]^2`` (eqs 4.22-4.25, 4.33).

Index convention: ``C[k-1]`` is ``C_k`` and ``M[k-1]`` multiplies ``x^(n-k)`` (as in eqs
4.41-4.53).
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike

__all__ = [
    "GUARD",
    "observer_canonical",
    "faddeeva_matrices",
    "resolvent_numerators",
    "numerator_matrices",
    "normalized_residuals",
    "residual_weights",
    "cost",
]

#: Coefficients with ``|M_k[i, j]|`` below this value are not used as divisors (eq 4.25 guard).
GUARD = 1e-6


def _vector(a, name: str) -> np.ndarray:
    try:
        arr = np.asarray(a, dtype=float)
    except (TypeError, ValueError) as exc:
        raise TypeError(f"{name}: expected a real numeric array") from exc
    if arr.ndim != 1 or arr.size < 1:
        raise ValueError(f"{name}: expected a 1-d array with at least one entry, got {arr.shape}")
    if not np.all(np.isfinite(arr)):
        raise ValueError(f"{name}: entries must be finite")
    return arr


def observer_canonical(a: ArrayLike) -> np.ndarray:
    """Observer canonical dynamics matrix of the monic denominator ``d(x)`` (section IV-B).

    Parameters
    ----------
    a : array_like, shape (n,)
        Denominator coefficients a_1..a_n of ``d(x) = x^n + a_1 x^(n-1) + ... + a_n``
        (for an ARMA model ``a = -alpha``).

    Returns
    -------
    ndarray, shape (n, n)
        ``A`` with first column ``-a`` and ones on the super-diagonal; its characteristic
        polynomial is ``d(x)``.

    Examples
    --------
    >>> observer_canonical([5.0, 6.0]).tolist()      # eq 4.55
    [[-5.0, 1.0], [-6.0, 0.0]]
    """
    a = _vector(a, "a")
    n = a.size
    A = np.eye(n, k=1)
    A[:, 0] = -a
    return A


def faddeeva_matrices(A: ArrayLike) -> tuple[np.ndarray, np.ndarray, float]:
    """Leverrier-Souriau-Faddeeva-Frame recursion for an arbitrary square matrix (eq 4.41).

    ``C_1 = I``, ``a_k = -trace(A C_k)/k``, ``C_(k+1) = A C_k + a_k I``.

    Parameters
    ----------
    A : array_like, shape (n, n)
        Square matrix.

    Returns
    -------
    C : ndarray, shape (n, n, n)
        ``C[k-1] = C_k``, so that ``adj(xI - A) = sum_k C_k x^(n-k)``.
    a : ndarray, shape (n,)
        Characteristic polynomial coefficients a_1..a_n.
    cayley_hamilton : float
        ``max|A C_n + a_n I|``, zero in exact arithmetic.

    Examples
    --------
    >>> C, a, ch = faddeeva_matrices([[-5.0, 1.0], [-6.0, 0.0]])
    >>> a.tolist(), C[1].tolist(), ch
    ([5.0, 6.0], [[0.0, 1.0], [-6.0, 5.0]], 0.0)
    """
    A = np.asarray(A, dtype=float)
    if A.ndim != 2 or A.shape[0] != A.shape[1] or A.shape[0] < 1:
        raise ValueError(f"A: expected a square (n, n) matrix, got shape {A.shape}")
    n = A.shape[0]
    eye = np.eye(n)
    C = np.empty((n, n, n))
    a = np.empty(n)
    C[0] = eye
    for k in range(1, n + 1):
        AC = A @ C[k - 1]
        a[k - 1] = -np.trace(AC) / k
        if k < n:
            C[k] = AC + a[k - 1] * eye
    ch = float(np.max(np.abs(A @ C[n - 1] + a[n - 1] * eye)))
    return C, a, ch


def resolvent_numerators(a: ArrayLike, *, check: bool = True) -> np.ndarray:
    """``C_1..C_n`` for the observer canonical form of ``a`` (eq 4.41).

    The recursion ``C_(k+1) = A C_k + a_k I`` is run with the given ``a_k`` (the exact identity
    ``C_k = sum_(j<k) a_j A^(k-1-j)``); with ``check`` the Leverrier values
    ``-trace(A C_k)/k`` are recomputed and compared with ``a`` (a consistency check).

    Parameters
    ----------
    a : array_like, shape (n,)
        Denominator coefficients a_1..a_n.
    check : bool
        Verify the recomputed coefficients and Cayley-Hamilton; raise ``ArithmeticError`` when
        they disagree by more than ``1e-8`` relative to the size of the terms.

    Returns
    -------
    ndarray, shape (n, n, n)
        ``C[k-1] = C_k``.

    Examples
    --------
    >>> resolvent_numerators([5.0, 6.0])[1].tolist()
    [[0.0, 1.0], [-6.0, 5.0]]
    """
    a = _vector(a, "a")
    n = a.size
    A = observer_canonical(a)
    eye = np.eye(n)
    C = np.empty((n, n, n))
    C[0] = eye
    for k in range(1, n):
        C[k] = A @ C[k - 1] + a[k - 1] * eye
    if check:
        scale = 1.0 + float(np.max(np.abs(C))) * (1.0 + float(np.max(np.abs(a))))
        for k in range(1, n + 1):
            ak = -np.trace(A @ C[k - 1]) / k
            if abs(ak - a[k - 1]) > 1e-8 * scale:
                raise ArithmeticError(f"Leverrier check failed at k={k}: {ak} != {a[k - 1]}")
        ch = np.max(np.abs(A @ C[n - 1] + a[n - 1] * eye))
        if ch > 1e-8 * scale:
            raise ArithmeticError(f"Cayley-Hamilton check failed: residual {ch}")
    return C


def numerator_matrices(H: ArrayLike, C: ArrayLike, B: ArrayLike) -> np.ndarray:
    """Numerator of ``H (xI - A)^-1 B``: ``H C_k B`` for k = 1..n (eq 4.42).

    Parameters
    ----------
    H : array_like, shape (r, n)
        Output matrix.
    C : array_like, shape (n, n, n)
        Resolvent numerators from :func:`resolvent_numerators`.
    B : array_like, shape (n, m)
        Input matrix.

    Returns
    -------
    ndarray, shape (n, r, m)
        ``out[k-1] = H C_k B``, the coefficient of ``x^(n-k)``.

    Examples
    --------
    >>> C = resolvent_numerators([5.0, 6.0])
    >>> numerator_matrices([[1.0, 1.0], [4.0, 0.0]], C, [[0.0, 0.25], [1.0, 0.75]]).tolist()
    [[[1.0, 1.0], [0.0, 1.0]], [[6.0, 3.0], [4.0, 3.0]]]
    """
    return np.einsum("rn,knp,pm->krm", np.asarray(H, float), np.asarray(C, float),
                     np.asarray(B, float))


def residual_weights(M: ArrayLike, guard: float = GUARD) -> np.ndarray:
    """Divisors ``M~_k`` of the normalized residuals (eq 4.25).

    Parameters
    ----------
    M : array_like, shape (n, r, m)
        Numerator matrices of the model.
    guard : float
        Coefficients with ``|M| < guard`` are replaced by 1 (the guard of eqs 4.22-4.25).

    Returns
    -------
    ndarray, shape (n, r, m)
        ``M`` with its small entries replaced by 1.

    Examples
    --------
    >>> residual_weights([[[2.0, 1e-9]]]).tolist()
    [[[2.0, 1.0]]]
    """
    M = np.asarray(M, dtype=float)
    return np.where(np.abs(M) >= guard, M, 1.0)


def normalized_residuals(M: ArrayLike, M_fit: ArrayLike, guard: float = GUARD) -> np.ndarray:
    """Normalized residual matrices ``R_k = (M_k - H C_k B) / M~_k`` (eqs 4.22-4.25).

    Parameters
    ----------
    M : array_like, shape (n, r, m)
        Numerator matrices to be fitted.
    M_fit : array_like, shape (n, r, m)
        Numerator matrices of the realization, ``H C_k B``.
    guard : float
        Divisor guard of :func:`residual_weights`.

    Returns
    -------
    ndarray, shape (n, r, m)
        Dimensionless residuals.

    Examples
    --------
    >>> normalized_residuals([[[2.0]]], [[[1.0]]]).tolist()
    [[[0.5]]]
    """
    M = np.asarray(M, dtype=float)
    return (M - np.asarray(M_fit, dtype=float)) / residual_weights(M, guard)


def cost(M: ArrayLike, M_fit: ArrayLike, guard: float = GUARD) -> float:
    """The residual ``J = sum_k sum_i sum_j R_k[i, j]^2`` of Tables 4.1/4.2 (eqs 4.25, 4.33).

    Parameters
    ----------
    M : array_like, shape (n, r, m)
        Numerator matrices to be fitted.
    M_fit : array_like, shape (n, r, m)
        Numerator matrices of the realization.
    guard : float
        Divisor guard of :func:`residual_weights`.

    Returns
    -------
    float
        J (dimensionless, n r m terms).

    Examples
    --------
    >>> cost([[[2.0, 1.0]]], [[[1.0, 1.0]]])
    0.25
    """
    R = normalized_residuals(M, M_fit, guard)
    return float(np.sum(R * R))
