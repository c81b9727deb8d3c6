"""Partitioned Newton realization with analytical derivatives (thesis section IV-D).

The thesis had ``J_p`` and ``J_pp`` of the partitioned cost only for n = r = m = 2 (from
MACSYMA, eqs 4.33-4.37). Here they are derived for any (n, r, m). Free parameters are the
elements ``p_a = H[1 + i, j]`` of ``H_L`` (``H_U = ones``); ``G = H C_n`` (r x n) and
``B = G^+ M_n`` (eq 4.30, 4.34). With ``E_a`` the unit matrix at ``(1 + i, j)``, ``dG_a = E_a C_n``
and ``d2G = 0``:

* ``r = n`` (the thesis's 2x2x2 case): ``G B = M_n``, ``dB_a = -G^-1 dG_a B``,
  ``d2B_ab = -G^-1 (dG_a dB_b + dG_b dB_a)``.
* ``r > n`` (full column rank): ``S = G' G``, ``S B = G' M_n``;
  ``dB_a = S^-1 (dG_a' M_n - dS_a B)``, ``d2B_ab = -S^-1 (d2S_ab B + dS_a dB_b + dS_b dB_a)``
  with ``dS_a = dG_a' G + G' dG_a``, ``d2S_ab = dG_a' dG_b + dG_b' dG_a``.
* ``r < n``: eq 4.30 does not determine B; the generalization of
  :func:`equivsys.realize.nonlinear.b_from_h` (constant term exact, the rest of B by weighted
  least squares on the other terms) is a KKT system ``KKT(H) X = rhs(H)`` per column, linear in
  H through ``K`` and ``G``; its derivatives follow by implicit differentiation
  (:func:`_constrained_b`).

Residuals ``rho_k = (M_k - H C_k B) / M~_k`` (eq 4.25), ``J = sum rho^2`` (eq 4.33):
``J_p = 2 sum rho drho``, ``J_pp = 2 sum (drho_a drho_b + rho d2rho_ab)`` with
``drho_a = -(E_a C_k B + H C_k dB_a) / M~`` and
``d2rho_ab = -(E_a C_k dB_b + E_b C_k dB_a + H C_k d2B_ab) / M~``.

Transformed to the sine variables (eqs 4.38-4.40): ``J_z = J_p p'``,
``J_zz = J_pp p' p'^T (+ diag(J_p p''))`` -- eq 4.39 omits the bracketed term, which vanishes at
a stationary point; both forms are offered. The Newton step (eq 4.32, with the minimizing minus
sign) is safeguarded by a Levenberg shift when ``J_zz`` is not positive definite and by step
halving when J increases (an implementation choice, not in the thesis).
"""

from __future__ import annotations

from typing import Any

import numpy as np
from numpy.typing import ArrayLike

from equivsys.realize.faddeeva import residual_weights, resolvent_numerators
from equivsys.realize.linear import validate_polynomial
from equivsys.realize.nonlinear import NonlinearSolution, make_transform, start_point
from equivsys.realize.partition import b_from_h, constrained_system

__all__ = ["partitioned_derivatives", "partitioned_newton"]


def partitioned_derivatives(h_lower: ArrayLike, C: ArrayLike, M: ArrayLike, *,
                            order: int = 2) -> float | tuple[Any, ...]:
    """Partitioned cost J and its exact derivatives with respect to the elements of ``H_L``.

    Parameters
    ----------
    h_lower : array_like, shape ((r-1) n,) or (r-1, n)
        Free elements of H (rows 2..r), row-major.
    C : array_like, shape (n, n, n)
        Resolvent numerators (:func:`equivsys.realize.faddeeva.resolvent_numerators`).
    M : array_like, shape (n, r, m)
        Numerator matrices.
    order : {0, 1, 2}
        Highest derivative returned.

    Returns
    -------
    J : float
        Cost of eq 4.33 (all k; the k = n term vanishes when r <= n).
    J_p : ndarray, shape (P,)
        Gradient, ``P = (r-1) n`` (only for ``order >= 1``).
    J_pp : ndarray, shape (P, P)
        Hessian (only for ``order == 2``).

    Examples
    --------
    >>> C = resolvent_numerators([5.0, 6.0])
    >>> M = np.array([[[1, 1], [0, 1]], [[6, 3], [4, 3]]], float)
    >>> J, g, Hs = partitioned_derivatives([4.0, 0.0], C, M)
    >>> bool(J < 1e-25), bool(np.abs(g).max() < 1e-12)
    (True, True)
    """
    C = np.asarray(C, float)
    M = np.asarray(M, float)
    n, r, m = M.shape
    P = (r - 1) * n
    H = np.ones((r, n))
    H[1:] = np.asarray(h_lower, float).reshape(r - 1, n)
    W = residual_weights(M)
    Cn = C[-1]
    G = H @ Cn
    dH = np.zeros((P, r, n))
    for a in range(P):
        dH[a, 1 + a // n, a % n] = 1.0
    dG = dH @ Cn  # (P, r, n)
    if r < n:
        B, dB, d2B = _constrained_b(H, C, M, dH, order)
    elif r == n:
        B = np.linalg.solve(G, M[-1])
    else:
        S = G.T @ G
        B = np.linalg.solve(S, G.T @ M[-1])
    HC = np.einsum("rn,knp->krp", H, C)  # (n, r, n): H C_k
    rho = (M - HC @ B) / W
    J = float(np.sum(rho * rho))
    if order == 0:
        return J
    dGt = dG.transpose(0, 2, 1)  # (P, n, r)
    if r == n:
        dB = -np.linalg.solve(G, dG @ B)
    elif r > n:
        dS = dGt @ G
        dS = dS + dS.transpose(0, 2, 1)
        dB = np.linalg.solve(S, dGt @ M[-1] - dS @ B)
    dHC = np.einsum("arn,knp->akrp", dH, C)  # E_a C_k
    dfit = dHC @ B + np.einsum("krp,apm->akrm", HC, dB)
    drho = -dfit / W
    J_p = 2.0 * np.einsum("krm,akrm->a", rho, drho)
    if order == 1:
        return J, J_p
    if r == n:
        cross = np.einsum("arp,bpm->abrm", dG, dB)
        d2B = -np.linalg.solve(G, (cross + cross.transpose(1, 0, 2, 3)).reshape(P * P, r, m))
        d2B = d2B.reshape(P, P, n, m)
    elif r > n:
        d2S = np.einsum("anr,brp->abnp", dGt, dG)
        d2S = d2S + d2S.transpose(1, 0, 2, 3)
        cross = np.einsum("anp,bpm->abnm", dS, dB)
        rhs = d2S @ B + cross + cross.transpose(1, 0, 2, 3)
        d2B = -np.linalg.solve(S, rhs.reshape(P * P, n, m)).reshape(P, P, n, m)
    t = np.einsum("akrp,bpm->abkrm", dHC, dB)
    d2fit = t + t.transpose(1, 0, 2, 3, 4) + np.einsum("krp,abpm->abkrm", HC, d2B)
    J_pp = 2.0 * (np.einsum("akrm,bkrm->ab", drho, drho)
                  - np.einsum("krm,abkrm->ab", rho, d2fit / W))
    return J, J_p, J_pp


def _constrained_b(H, C, M, dH, order):
    """B(H) of the r < n generalization of eq 4.30 and its first/second derivatives.

    Per column j, ``X = [b_j; lambda]`` solves ``KKT X = rhs`` (see
    :func:`equivsys.realize.nonlinear.constrained_system`); ``KKT`` and ``rhs`` depend on H
    through ``K`` (linear) and ``G`` (linear), so ``dX_a = KKT^-1 (drhs_a - dKKT_a X)`` and
    ``d2X_ab = -KKT^-1 (d2KKT_ab X + dKKT_a dX_b + dKKT_b dX_a)`` with
    ``d2KKT_ab = [[dK_a' dK_b + dK_b' dK_a, 0], [0, 0]]``.
    """
    n, r, m = M.shape
    P = dH.shape[0]
    B = np.empty((n, m))
    dB = np.empty((P, n, m))
    d2B = np.empty((P, P, n, m))
    W = residual_weights(M)
    dKraw = np.concatenate([dH @ C[k] for k in range(n - 1)], axis=1)  # (P, (n-1) r, n)
    dG = dH @ C[-1]
    for j in range(m):
        kkt, rhs = constrained_system(H, C, M, j)
        D = 1.0 / W[:-1, :, j].reshape(-1)
        K = D[:, None] * np.concatenate([H @ C[k] for k in range(n - 1)], axis=0)
        v = D * M[:-1, :, j].reshape(-1)
        X = np.linalg.solve(kkt, rhs)
        B[:, j] = X[:n]
        if order == 0:
            continue
        dK = D[None, :, None] * dKraw  # (P, (n-1) r, n)
        dKK = np.einsum("aqn,qp->anp", dK, K)
        dkkt = np.zeros((P, n + r, n + r))
        dkkt[:, :n, :n] = dKK + dKK.transpose(0, 2, 1)
        dkkt[:, :n, n:] = dG.transpose(0, 2, 1)
        dkkt[:, n:, :n] = dG
        drhs = np.zeros((P, n + r))
        drhs[:, :n] = np.einsum("aqn,q->an", dK, v)
        dX = np.linalg.solve(kkt, (drhs - dkkt @ X).T).T  # (P, n + r)
        dB[:, :, j] = dX[:, :n]
        if order < 2:
            continue
        d2k = np.einsum("aqn,bqp->abnp", dK, dK)
        d2k = d2k + d2k.transpose(0, 1, 3, 2)
        t = np.einsum("aij,bj->abi", dkkt, dX)
        rhs2 = t + t.transpose(1, 0, 2)
        rhs2[:, :, :n] += d2k @ X[:n]
        d2X = -np.linalg.solve(kkt, rhs2.reshape(P * P, n + r).T).T
        d2B[:, :, :, j] = d2X.reshape(P, P, n + r)[:, :, :n]
    return B, dB, d2B


def _newton_step(g, Hs):
    """Solve ``(Hs + mu I) dz = -g`` with the smallest Levenberg shift mu >= 0 that works."""
    scale = max(1e-300, float(np.max(np.abs(np.diag(Hs)))))
    mu = 0.0
    eye = np.eye(g.size)
    for _ in range(60):
        try:
            L = np.linalg.cholesky(Hs + mu * eye)
            return -np.linalg.solve(L.T, np.linalg.solve(L, g)), mu
        except np.linalg.LinAlgError:
            mu = max(mu * 10.0, 1e-10 * scale)
    return -g / scale, mu


def partitioned_newton(a: ArrayLike, M: ArrayLike, *,
                       bounds: tuple[ArrayLike, ArrayLike] = (-10.0, 10.0),
                       start: str = "linear", h0: ArrayLike | None = None,
                       seed: int | np.random.Generator | None = 0, hessian: str = "full",
                       max_calls: int = 200,
                       ftol: float = 1e-12, xtol: float = 1e-12,
                       gtol: float = 0.0) -> NonlinearSolution:
    """Newton's method on the partitioned cost with exact derivatives (eqs 4.32-4.40).

    Parameters
    ----------
    a : array_like, shape (n,)
        Monic denominator coefficients a_1..a_n.
    M : array_like, shape (n, r, m)
        Numerator matrices.
    bounds : (float or array_like, float or array_like)
        ``(L, U)`` of the sine transformation (eq 4.26) of each element of ``H_L``.
    start : {"linear", "random"}
        Start from the partitioned-linear ``H_L`` (one extra function call) or uniformly in the
        bounds (drawn with ``seed``).
    h0 : array_like, shape (r-1, n), optional
        Explicit start (IV-F: ``[[1, 0.25]]``).
    seed : int or numpy.random.Generator
        Seed for ``start="random"``.
    hessian : {"full", "seed"}
        ``"full"`` includes ``diag(J_p d2p/dz2)``; ``"seed"`` is eq 4.39 as printed.
    max_calls : int
        Budget of evaluations (one evaluation = cost + analytic gradient + Hessian).
    ftol : float
        Stop when an accepted step lowers J by less than ``ftol * J``.
    xtol : float
        Stop when an accepted step is shorter than ``xtol * (1 + |z|)``.
    gtol : float
        Stop when ``max|J_z| <= gtol``.

    Returns
    -------
    NonlinearSolution
        ``B``, ``H`` (first row ones), J, evaluations and iterations.

    Examples
    --------
    >>> M = [[[1.11, 1.02], [0.10, 0.90]], [[6.19, 3.25], [4.11, 3.12]]]
    >>> sol = partitioned_newton([5.03, 6.62], M, h0=[[1.0, 0.25]])
    >>> f"{sol.residual:.3e}"
    '4.442e-06'
    """
    a, M = validate_polynomial(a, M)
    if hessian not in ("full", "seed"):
        raise ValueError(f"hessian: expected 'full' or 'seed', got {hessian!r}")
    if not (isinstance(max_calls, int | np.integer) and max_calls >= 1):
        raise ValueError(f"max_calls: expected an integer >= 1, got {max_calls!r}")
    n, r, m = M.shape
    C = resolvent_numerators(a)
    P = (r - 1) * n
    rng = np.random.default_rng(seed)
    extra = 0

    def finish(hl, J, calls, iters, converged, message):
        H = np.ones((r, n))
        H[1:] = np.asarray(hl).reshape(r - 1, n)
        return NonlinearSolution(B=b_from_h(H, C, M), H=H, residual=float(J),
                                 function_calls=calls + extra, iterations=iters, restarts=0,
                                 converged=converged, message=message, fixed="ones")

    if P == 0:
        return finish(np.zeros(0), partitioned_derivatives(np.zeros(0), C, M, order=0), 1, 0,
                      True, "no free parameters")
    _, HL0, extra = start_point(a, M, kind="H", start=start, h0=h0, b0=None, rng=rng)
    T = make_transform(bounds, P)
    if HL0 is None:
        HL0 = rng.uniform(T.mid - T.half, T.mid + T.half).reshape(r - 1, n)
    z = T.to_z(HL0.ravel())

    def evaluate(zv):
        J, Jp, Jpp = partitioned_derivatives(T.to_p(zv), C, M)
        dp = T.dp_dz(zv)
        Jz = Jp * dp
        Jzz = Jpp * np.outer(dp, dp)
        if hessian == "full":
            Jzz = Jzz + np.diag(Jp * T.d2p_dz2(zv))
        return J, Jz, Jzz

    J, g, Hs = evaluate(z)
    calls, iters = 1, 0
    message, converged = "budget exhausted", False
    while calls < max_calls:
        if np.max(np.abs(g)) <= gtol or J == 0.0:
            message, converged = "gradient below gtol", True
            break
        dz, _ = _newton_step(g, Hs)
        if np.linalg.norm(dz) > 1.0:  # the sine transform has period 4: keep steps local
            dz = dz / np.linalg.norm(dz)
        lam, accepted = 1.0, False
        while calls < max_calls and lam > 1e-12:
            zt = z + lam * dz
            Jt, gt, Ht = evaluate(zt)
            calls += 1
            if Jt <= J:
                accepted = True
                break
            lam *= 0.5
        if not accepted:
            message, converged = "no decrease along the Newton direction", True
            break
        iters += 1
        step = np.linalg.norm(zt - z)
        dec = J - Jt
        z, J, g, Hs = zt, Jt, gt, Ht
        if dec <= ftol * J or step <= xtol * (1.0 + np.linalg.norm(z)):
            message, converged = "decrease below ftol or step below xtol", True
            break
    return finish(T.to_p(z), J, calls, iters, converged, message)
