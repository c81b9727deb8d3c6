"""Fused compiled redesign maths: partitioned-linear realization and K, C, F (issue 8 item 4).

The lean path of :func:`equivsys.design.fast.redesign` (``solver="doubling"``) in two numba
kernels, so that a redesign costs a few dozen microseconds of arithmetic instead of hundreds of
microseconds of Python and numpy call overhead:

* :func:`lean_realize` -- chapter IV's partitioned-linear realization (eqs 4.41-4.53, the
  ``"auto"``, ``"ones"`` and ``"first-state"`` normalizations of
  :func:`equivsys.realize.linear.partitioned_linear`), with the same Leverrier /
  Cayley-Hamilton checks, the refit ``H C_k B`` (eq 4.42) and the residual J (eq 4.25). The
  products with the observer canonical ``A`` use its structure (first column ``-a``, ones on
  the super-diagonal), so they are exact row shifts plus one axpy.
* :func:`lean_design` -- K (eq 5.7), C (eq 5.13) and F (eqs 5.22-5.30, ``setpoint="pinv"``)
  with both Riccati equations by doubling and Newton refinement
  (:func:`equivsys.design.doubling.dare`), in the coordinates given (the observer canonical
  form, so the results are those of :func:`~equivsys.design.design_compensator` to rounding;
  tests/design/test_fast.py). The stabilizability/detectability diagnostics are not run:
  instead every result is verified (relative Riccati residuals <= :data:`RESIDUAL_TOL`, Schur
  stable ``Phi - K H`` and ``Phi - Gamma C``, a non-singular set-point matrix) and ``None`` is
  returned when anything fails, so that the caller falls back to the scipy path (which raises
  the documented errors).

Design maths only: pure functions of their arguments.
"""

from __future__ import annotations

from typing import NamedTuple

import numba as nb
import numpy as np

__all__ = ["LeanRealization", "LeanDesign", "lean_realize", "lean_design", "RESIDUAL_TOL"]

#: Largest accepted relative residual ``|Res(X)|_F / max(1, |X|_F)`` of either Riccati solution.
RESIDUAL_TOL = 1e-9
_EPS = float(np.finfo(float).eps)
_GUARD = 1e-6  # equivsys.realize.faddeeva.GUARD
_NORMALIZATIONS = {"auto": 0, "ones": 1, "first-state": 2}
_FIXED = {1: "ones", 2: "first-state"}


# --------------------------------------------------------------------------- Riccati (doubling)
@nb.njit(cache=True, error_model="numpy")
def _solve(A, B):
    """``A^-1 B`` by Gaussian elimination with partial pivoting (explicit loops: for the small
    matrices of a redesign far cheaper than a LAPACK call from compiled code)."""
    n = A.shape[0]
    k = B.shape[1]
    LU = A.copy()
    X = B.copy()
    for c in range(n):
        p = c
        big = abs(LU[c, c])
        for i in range(c + 1, n):
            if abs(LU[i, c]) > big:
                big = abs(LU[i, c])
                p = i
        if p != c:
            for j in range(n):
                LU[c, j], LU[p, j] = LU[p, j], LU[c, j]
            for j in range(k):
                X[c, j], X[p, j] = X[p, j], X[c, j]
        piv = LU[c, c]
        for i in range(c + 1, n):
            f = LU[i, c] / piv
            if f != 0.0:
                for j in range(c + 1, n):
                    LU[i, j] -= f * LU[c, j]
                for j in range(k):
                    X[i, j] -= f * X[c, j]
    for c in range(n - 1, -1, -1):
        piv = LU[c, c]
        for j in range(k):
            X[c, j] /= piv
        for i in range(c):
            f = LU[i, c]
            if f != 0.0:
                for j in range(k):
                    X[i, j] -= f * X[c, j]
    return X


@nb.njit(cache=True, error_model="numpy")
def _sda(A, G, H, tol, maxit):
    n = A.shape[0]
    eye = np.eye(n)
    Ak, Gk, Hk = A.copy(), G.copy(), H.copy()
    for it in range(maxit):
        W = eye + Gk @ Hk
        WAG = _solve(W, np.hstack((Ak, Gk)))  # one factorization: W^-1 [A_k, G_k]
        WA = np.ascontiguousarray(WAG[:, :n])
        WG = np.ascontiguousarray(WAG[:, n:])
        Hn = Hk + Ak.T @ Hk @ WA
        Gn = Gk + Ak @ WG @ Ak.T
        An = Ak @ WA
        diff = np.max(np.abs(Hn - Hk))
        scale = max(1.0, np.max(np.abs(Hn)))
        Ak, Gk, Hk = An, 0.5 * (Gn + Gn.T), 0.5 * (Hn + Hn.T)
        if not np.isfinite(diff):
            return Hk, -1
        if diff <= tol * scale:
            return Hk, it + 1
    return Hk, -1


@nb.njit(cache=True, error_model="numpy")
def _residual_gain(A, B, Q, R, X):
    """DARE residual matrix, its relative Frobenius norm and the gain ``(R + B'XB)^-1 B'XA``."""
    BX = np.ascontiguousarray(B.T) @ X
    BXA = BX @ A
    Gn = _solve(R + BX @ B, BXA)
    res = np.ascontiguousarray(A.T) @ X @ A - X - np.ascontiguousarray(BXA.T) @ Gn + Q
    res = 0.5 * (res + res.T)
    return res, np.sqrt(np.sum(res * res)) / max(1.0, np.sqrt(np.sum(X * X))), Gn


@nb.njit(cache=True, error_model="numpy")
def _stein(Ac, Rm, maxit):
    """``D = Ac' D Ac + Rm`` by Smith's squaring iteration (``Ac`` Schur stable)."""
    D = Rm.copy()
    Ak = Ac.copy()
    for _ in range(maxit):
        inc = np.ascontiguousarray(Ak.T) @ D @ Ak
        D = D + inc
        Ak = Ak @ Ak
        dmax = np.max(np.abs(D))
        imax = np.max(np.abs(inc))
        if not (np.isfinite(dmax) and np.isfinite(imax)):
            return D, False
        if imax <= 1e-14 * dmax or np.max(np.abs(Ak)) <= 1e-30:  # D is a correction
            return D, True
    return D, False


@nb.njit(cache=True, error_model="numpy")
def schur_stable(A, max_squarings=64):
    """Certificate that ``A`` is Schur stable: some ``A^(2^k)`` has infinity norm below 1/2.

    ``rho(A)^(2^k) = rho(A^(2^k)) <= |A^(2^k)|``, so the certificate implies ``rho(A) < 1``;
    when ``rho(A) >= 1`` no power qualifies (the powers overflow or stay large). Cheaper than
    the eigenvalues for the small matrices of a redesign (one product per squaring).

    Parameters
    ----------
    A : ndarray, shape (n, n)
        Square float64 matrix (C-contiguous).
    max_squarings : int
        Squarings tried before giving up (64 reach a spectral radius of ``1 - 1e-18``).

    Returns
    -------
    bool
        True when certified stable.

    Examples
    --------
    >>> bool(schur_stable(np.array([[0.9, 100.0], [0.0, 0.5]]))), bool(schur_stable(np.eye(2)))
    (True, False)
    """
    Ak = A.copy()
    for _ in range(max_squarings):
        nrm = np.max(np.sum(np.abs(Ak), axis=1))
        if nrm < 0.5:
            return True
        if not np.isfinite(nrm):
            return False
        Ak = Ak @ Ak
    return False


@nb.njit(cache=True, error_model="numpy")
def _dare(A, B, Q, R, tol, maxit, res_target, max_newton):
    """Doubling, then up to ``max_newton`` Newton steps while the residual exceeds the target.

    Returns ``(X, G, doubling iterations (-1: failed), Newton steps, relative residual)``.
    """
    Gm = B @ _solve(R, np.ascontiguousarray(B.T))
    Gm = 0.5 * (Gm + Gm.T)
    X, it = _sda(A, Gm, Q, tol, maxit)
    res_m, res, Gn = _residual_gain(A, B, Q, R, X)
    if it < 0 or not np.isfinite(res):
        return X, Gn, -1, 0, np.inf
    steps = 0
    while steps < max_newton and res > res_target:
        D, ok = _stein(A - B @ Gn, res_m, 64)
        if not ok:
            break
        Xn = X + D
        Xn = 0.5 * (Xn + Xn.T)
        rm2, r2, G2 = _residual_gain(A, B, Q, R, Xn)
        steps += 1
        if not r2 < res:
            break
        gain = r2 / res
        X, res_m, res, Gn = Xn, rm2, r2, G2
        if gain > 0.1:  # at the rounding floor: a further step does not pay
            break
    return X, Gn, it, steps, res


# --------------------------------------------------------------------------- realization
@nb.njit(cache=True, error_model="numpy")
def _shift_mul(a, X):
    """``A X`` for the observer canonical ``A`` of ``a`` (first column ``-a``, super-diagonal)."""
    n = a.size
    out = np.empty_like(X)
    for i in range(n):
        for j in range(X.shape[1]):
            v = -a[i] * X[0, j]
            if i + 1 < n:
                v += X[i + 1, j]
            out[i, j] = v
    return out


@nb.njit(cache=True, error_model="numpy")
def _cond(X):
    s = np.linalg.svd(X)[1]
    if s[-1] > 0.0:
        return s[0] / s[-1]
    return np.inf


@nb.njit(cache=True, error_model="numpy")
def _realize_kernel(a, M, mode, cond_limit):
    """Returns (A, B, H, M_fit, J, cond, fixed code, status); status 0 ok, 1 singular, 2 check."""
    n, r, m = M.shape
    A = np.zeros((n, n))
    for i in range(n):
        A[i, 0] = -a[i]
        if i + 1 < n:
            A[i, i + 1] = 1.0
    C = np.empty((n, n, n))
    C[0] = np.eye(n)
    for k in range(1, n):
        C[k] = _shift_mul(a, C[k - 1])
        for i in range(n):
            C[k, i, i] += a[k - 1]
    # Leverrier and Cayley-Hamilton checks of resolvent_numerators (relative 1e-8)
    amax = np.max(np.abs(a))
    scale = 1.0 + np.max(np.abs(C)) * (1.0 + amax)
    status = 0
    for k in range(1, n + 1):
        AC = _shift_mul(a, C[k - 1])
        ak = -np.trace(AC) / k
        if abs(ak - a[k - 1]) > 1e-8 * scale:
            status = 2
        if k == n:
            for i in range(n):
                AC[i, i] += a[n - 1]
            if np.max(np.abs(AC)) > 1e-8 * scale:
                status = 2
    hu = np.ones(n)
    TH = np.empty((n, n))
    fixed = mode
    cond = np.inf
    if mode != 2:
        for k in range(n):
            TH[k] = hu @ C[k]
        cond = _cond(TH)
        if mode == 0:
            fixed = 1 if cond <= cond_limit else 2
    if fixed == 2:
        hu[:] = 0.0
        hu[0] = 1.0
        for k in range(n):
            TH[k] = C[k, 0]
        cond = _cond(TH)
    B = np.zeros((n, m))
    H = np.zeros((r, n))
    Mfit = np.zeros((n, r, m))
    if not cond < 1.0 / _EPS:
        return A, B, H, Mfit, np.inf, cond, fixed, 1
    B = _solve(TH, np.ascontiguousarray(M[:, 0, :]))
    H[0] = hu
    if r > 1:
        TBt = np.empty((n * m, n))  # T_B' (eq 4.50), block k = (C_k B)'
        VHt = np.empty((n * m, r - 1))  # V_H' (eq 4.51)
        for k in range(n):
            CB = C[k] @ B
            for j in range(m):
                TBt[k * m + j] = CB[:, j]
                for i in range(r - 1):
                    VHt[k * m + j, i] = M[k, i + 1, j]
        HL = np.linalg.lstsq(TBt, VHt, _EPS * max(n * m, n))[0]  # eq 4.53, numpy's rcond
        for i in range(r - 1):
            H[i + 1] = HL[:, i]
    J = 0.0
    for k in range(n):
        Mfit[k] = H @ (C[k] @ B)
        for i in range(r):
            for j in range(m):
                w = M[k, i, j] if abs(M[k, i, j]) >= _GUARD else 1.0
                d = (M[k, i, j] - Mfit[k, i, j]) / w
                J += d * d
    return A, B, H, Mfit, J, cond, fixed, status


class LeanRealization(NamedTuple):
    """Partitioned-linear realization computed by :func:`lean_realize`.

    Parameters
    ----------
    A : ndarray, shape (n, n)
        Observer canonical dynamics.
    B : ndarray, shape (n, m)
        Input matrix.
    H : ndarray, shape (r, n)
        Output matrix.
    M_fit : ndarray, shape (n, r, m)
        Refit numerator matrices ``H C_k B``.
    residual : float
        Normalized cost J of eq 4.25.
    fixed : str
        Normalization used, ``"ones"`` or ``"first-state"``.
    cond : float
        Condition number of ``T_H``.

    Examples
    --------
    >>> rz = lean_realize([5.0, 6.0], [[[1, 1], [0, 1]], [[6, 3], [4, 3]]])
    >>> rz.fixed, (rz.H.round(12) + 0.0).tolist()
    ('ones', [[1.0, 1.0], [4.0, 0.0]])
    """

    A: np.ndarray
    B: np.ndarray
    H: np.ndarray
    M_fit: np.ndarray
    residual: float
    fixed: str
    cond: float


def lean_realize(a, M, *, normalization: str = "auto",
                 cond_limit: float = 1e6) -> LeanRealization | None:
    """Compiled partitioned-linear realization of ``M(x)/d(x)`` (eqs 4.41-4.53).

    The same algorithm and checks as :func:`equivsys.realize.linear.partitioned_linear`; the
    results agree with it to rounding (LAPACK called from compiled code).

    Parameters
    ----------
    a : array_like, shape (n,)
        Monic denominator coefficients a_1..a_n (``a = -alpha`` for an ARMA model).
    M : array_like, shape (n, r, m)
        Numerator matrices, ``M[k-1]`` multiplies ``x^(n-k)``.
    normalization : {"auto", "ones", "first-state"}
        As in :func:`~equivsys.realize.linear.partitioned_linear`.
    cond_limit : float
        ``"auto"``: largest accepted ``cond(T_H)`` with ``H_U = ones``.

    Returns
    -------
    LeanRealization or None
        None when the reference would raise (non-finite data, singular ``T_H``, failed
        Leverrier check) or for an unsupported option: call the reference for its error.

    Examples
    --------
    >>> rz = lean_realize([-1.2, 0.35], [[[1.0]], [[0.5]]], normalization="first-state")
    >>> rz.A.tolist(), rz.B.round(12).ravel().tolist(), rz.H.tolist()
    ([[1.2, 1.0], [-0.35, 0.0]], [1.0, 0.5], [[1.0, 0.0]])
    """
    mode = _NORMALIZATIONS.get(normalization) if isinstance(normalization, str) else None
    if mode is None or not (np.isscalar(cond_limit) and cond_limit >= 1):
        return None
    try:
        a = np.ascontiguousarray(a, dtype=float)
        M = np.ascontiguousarray(M, dtype=float)
    except (TypeError, ValueError):
        return None
    if (a.ndim != 1 or a.size < 1 or M.ndim != 3 or M.shape[0] != a.size or M.shape[1] < 1
            or M.shape[2] < 1 or not (np.isfinite(a).all() and np.isfinite(M).all())):
        return None
    A, B, H, Mfit, J, cond, fixed, status = _realize_kernel(a, M, mode, float(cond_limit))
    if status != 0:
        return None
    return LeanRealization(A, B, H, Mfit, float(J), _FIXED[fixed], float(cond))


# --------------------------------------------------------------------------- design
@nb.njit(cache=True, error_model="numpy")
def _design_kernel(Phi, Gamma, H, Qw, Rv, Qx, Qu, res_tol):
    """K, C, F, P, S, (iterations, Newton steps) x 2, residuals x 2, status (0 ok)."""
    n, m, r = Phi.shape[0], Gamma.shape[1], H.shape[0]
    F = np.zeros((m, r))
    P, Gp, itp, nwp, resp = _dare(np.ascontiguousarray(Phi.T), np.ascontiguousarray(H.T), Qw,
                                  Rv, 1e-14, 60, 1e-13, 3)
    S, C, its, nws, ress = _dare(Phi, Gamma, Qx, Qu, 1e-14, 60, 1e-13, 3)
    K = np.ascontiguousarray(Gp.T)
    stats = np.array([itp, nwp, its, nws])
    res = np.array([resp, ress])
    if itp < 0 or its < 0 or not (resp <= res_tol and ress <= res_tol):
        return K, C, F, P, S, stats, res, 1
    if not (np.all(np.isfinite(K)) and np.all(np.isfinite(C))):
        return K, C, F, P, S, stats, res, 1
    if not (schur_stable(Phi - K @ H, 64) and schur_stable(Phi - Gamma @ C, 64)):
        return K, C, F, P, S, stats, res, 2
    # set point, eqs 5.22-5.30: [[Phi - I, Gamma], [H, 0]] (n + r, n + m)
    Mb = np.zeros((n + r, n + m))
    Mb[:n, :n] = Phi - np.eye(n)
    Mb[:n, n:] = Gamma
    Mb[n:, :n] = H
    U, sv, Vh = np.linalg.svd(Mb, False)
    if r <= m and sv[-1] <= 1e-12 * sv[0]:
        return K, C, F, P, S, stats, res, 3
    if r == m:
        rhs = np.zeros((n + m, r))
        for i in range(r):
            rhs[n + i, i] = 1.0
        Z = _solve(Mb, rhs)
    else:  # numpy.linalg.pinv with its default cut-off, last r columns
        cut = max(n + r, n + m) * _EPS * sv[0]
        Z = np.zeros((n + m, r))
        for k in range(sv.size):
            if sv[k] > cut:
                for i in range(n + m):
                    for j in range(r):
                        Z[i, j] += Vh[k, i] * U[n + j, k] / sv[k]
    F = C @ np.ascontiguousarray(Z[:n]) + Z[n:]
    if not np.all(np.isfinite(F)):
        return K, C, F, P, S, stats, res, 3
    return K, C, F, P, S, stats, res, 0


class LeanDesign(NamedTuple):
    """Gains and Riccati solutions computed by :func:`lean_design`.

    Parameters
    ----------
    K : ndarray, shape (n, r)
        Predictor gain (eq 5.7).
    C : ndarray, shape (m, n)
        Regulator gain (eq 5.13).
    F : ndarray, shape (m, r)
        Set-point feedforward gain (eq 5.30).
    P : ndarray, shape (n, n)
        Filter Riccati solution.
    S : ndarray, shape (n, n)
        Regulator Riccati solution.
    iterations : tuple of int
        Doubling iterations and Newton steps: ``(filter, filter Newton, regulator,
        regulator Newton)``.
    residuals : tuple of float
        Relative residuals of ``P`` and ``S``.

    Examples
    --------
    >>> d = lean_design([[0.5]], [[1.0]], [[1.0]], 1.0, 1.0)
    >>> round(float(d.C[0, 0]), 6)
    0.265564
    """

    K: np.ndarray
    C: np.ndarray
    F: np.ndarray
    P: np.ndarray
    S: np.ndarray
    iterations: tuple
    residuals: tuple


def lean_design(Phi, Gamma, H, rho_filter: float, rho_regulator: float, Q=None,
                Qu=None) -> LeanDesign | None:
    """K, C and F of :func:`~equivsys.design.design_compensator`, compiled, verified.

    Process noise ``rho_filter I``, measurement noise ``I``, state weight
    ``rho_regulator H'H`` (or ``Q``), input weight ``Qu`` (default ``I``), ``setpoint="pinv"``.

    Parameters
    ----------
    Phi : array_like, shape (n, n)
        Discrete model dynamics.
    Gamma : array_like, shape (n, m)
        Discrete model input matrix.
    H : array_like, shape (r, n)
        Output matrix.
    rho_filter : float
        Kalman process-noise intensity ``rho_K`` (> 0).
    rho_regulator : float
        Regulator output weight ``rho_C`` (> 0).
    Q : array_like, shape (n, n), optional
        State weight replacing ``rho_C H'H``.
    Qu : array_like or float, optional
        Input weight.

    Returns
    -------
    LeanDesign or None
        None when any verification fails (see the module docstring); the scipy path then
        gives the result or the documented error.

    Examples
    --------
    >>> from equivsys.design import design_compensator
    >>> Phi, Gamma, H = [[1.2, 1.0], [-0.35, 0.0]], [[1.0], [0.5]], [[1.0, 0.0]]
    >>> d = lean_design(Phi, Gamma, H, 1e3, 10.0)
    >>> ref = design_compensator(Phi, Gamma, H, 1e3, 10.0)
    >>> bool(np.allclose(d.K, ref.K, rtol=1e-10) and np.allclose(d.F, ref.F, rtol=1e-10))
    True
    """
    from equivsys.design._validate import as_weight

    try:
        Phi, Gamma, H = (np.ascontiguousarray(x, dtype=float) for x in (Phi, Gamma, H))
        rho_f, rho_c = float(rho_filter), float(rho_regulator)
    except (TypeError, ValueError):
        return None
    if (Phi.ndim != 2 or Gamma.ndim != 2 or H.ndim != 2 or Phi.shape[0] != Phi.shape[1]
            or Gamma.shape[0] != Phi.shape[0] or H.shape[1] != Phi.shape[0] or Phi.size == 0
            or Gamma.shape[1] == 0 or H.shape[0] == 0 or not rho_f > 0 or not rho_c > 0
            or not np.isfinite(rho_f) or not np.isfinite(rho_c)
            or not (np.isfinite(Phi).all() and np.isfinite(Gamma).all()
                    and np.isfinite(H).all())):
        return None
    n, m, r = Phi.shape[0], Gamma.shape[1], H.shape[0]
    try:
        Qx = rho_c * (H.T @ H) if Q is None else as_weight(Q, "Q", n, definite=False)
        Qu_m = np.eye(m) if Qu is None else as_weight(Qu, "Qu", m, definite=True)
    except (TypeError, ValueError):
        return None
    K, C, F, P, S, stats, res, status = _design_kernel(
        Phi, Gamma, H, rho_f * np.eye(n), np.eye(r), np.ascontiguousarray(Qx),
        np.ascontiguousarray(Qu_m), RESIDUAL_TOL)
    if status != 0:
        return None
    return LeanDesign(K, C, F, P, S, tuple(int(v) for v in stats), (float(res[0]), float(res[1])))
