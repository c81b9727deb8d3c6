"""Nonlinear-programming realizations: SDFP and partitioned SDFP (thesis sections IV-B, IV-C).

* :func:`sdfp` -- the original method of thesis IV-B (eqs 4.21-4.27): ``A`` in observer canonical
  form, ``H_U = ones``, all of ``B`` (n m) and ``H_L`` ((r-1) n) searched, i.e. (m + r - 1) n
  variables, by DFP with difference gradients on the sine-transformed variables, with random
  restarts.
* :func:`partitioned_sdfp` -- thesis IV-C (eqs 4.28-4.31): the constant term is fitted exactly
  inside the cost, ``B(H) = (H C_n)^+ M_n`` (eq 4.30) with (r - 1) n variables, or the dual
  ``H(B) = M_n (C_n B)^+`` (eq 4.31) with the first column of ``B`` fixed to ones and (m - 1) n
  variables.

The cost is J of eq 4.25 (:func:`equivsys.realize.faddeeva.cost`) over all k = 1..n.
Function calls are cost evaluations (:class:`equivsys.realize.dfp.CountedFunction`).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike

from equivsys.realize.dfp import SineTransform, dfp_minimize
from equivsys.realize.faddeeva import (
    cost,
    numerator_matrices,
    resolvent_numerators,
)
from equivsys.realize.linear import partitioned_linear, validate_polynomial
from equivsys.realize.partition import b_from_h, constrained_system, h_from_b

__all__ = [
    "NonlinearSolution",
    "b_from_h",
    "constrained_system",
    "h_from_b",
    "sdfp",
    "partitioned_sdfp",
    "make_transform",
    "start_point",
]


@dataclass(frozen=True)
class NonlinearSolution:
    """Result of an iterative realization.

    Parameters
    ----------
    B : ndarray, shape (n, m)
        Input matrix.
    H : ndarray, shape (r, n)
        Output matrix.
    residual : float
        Cost J of eq 4.25 at the solution.
    function_calls : int
        Cost evaluations (difference-gradient and line-search points included; for Newton one
        evaluation of cost plus analytic derivatives counts as one), plus one for a
        partitioned-linear start.
    iterations : int
        Quasi-Newton or Newton iterations, summed over restarts.
    restarts : int
        Random restarts used.
    converged : bool
        True when the best run stopped on a convergence test.
    message : str
        Stopping reason of the best run.
    fixed : str
        Which elements were fixed: ``"ones"`` (first row of H) or ``"dual"`` (first column
        of B).

    Examples
    --------
    >>> sol = partitioned_sdfp([5.0, 6.0], [[[1, 1], [0, 1]], [[6, 3], [4, 3]]])
    >>> sol.residual < 1e-12
    True
    """

    B: np.ndarray
    H: np.ndarray
    residual: float
    function_calls: int
    iterations: int
    restarts: int
    converged: bool
    message: str
    fixed: str


def make_transform(bounds: tuple[ArrayLike, ArrayLike], size: int) -> SineTransform:
    """Sine transformation (eq 4.26) for ``size`` parameters with common or per-element bounds.

    Parameters
    ----------
    bounds : tuple of (float or array_like, float or array_like)
        ``(L, U)``, broadcast to shape (size,).
    size : int
        Number of searched parameters.

    Returns
    -------
    SineTransform
        The transformation.

    Examples
    --------
    >>> make_transform((-10, 10), 3).half.tolist()
    [10.0, 10.0, 10.0]
    """
    try:
        lo, hi = bounds
    except (TypeError, ValueError) as exc:
        raise ValueError("bounds: expected a pair (lower, upper)") from exc
    return SineTransform(np.broadcast_to(np.asarray(lo, float), (size,)),
                         np.broadcast_to(np.asarray(hi, float), (size,)))


def _matrix_option(value, shape, name):
    arr = np.asarray(value, dtype=float)
    if arr.shape != shape:
        raise ValueError(f"{name}: expected shape {shape}, got {arr.shape}")
    if not np.all(np.isfinite(arr)):
        raise ValueError(f"{name}: entries must be finite")
    return arr


def start_point(a: np.ndarray, M: np.ndarray, *, kind: str, start: str, h0: ArrayLike | None,
                b0: ArrayLike | None, rng: np.random.Generator
                ) -> tuple[np.ndarray | None, np.ndarray | None, int]:
    """Initial parameters of a search: ``(B0, H_L0, extra_calls)`` (sections IV-B to IV-D).

    Parameters
    ----------
    a : ndarray, shape (n,)
        Denominator coefficients.
    M : ndarray, shape (n, r, m)
        Numerator matrices.
    kind : {"full", "H", "B"}
        Which parameters are searched (SDFP, partition 4.30, dual partition 4.31).
    start : {"linear", "random"}
        Partitioned-linear solution (counts one function call) or uniform in the bounds (the
        caller draws those, this returns ``None`` placeholders).
    h0 : array_like or None, shape (r-1, n)
        Explicit start of ``H_L`` (overrides ``start`` for H).
    b0 : array_like or None, shape (n, m)
        Explicit start of ``B`` (overrides ``start`` for B).
    rng : numpy.random.Generator
        Unused here; kept so every start is drawn by the caller from one generator.

    Returns
    -------
    tuple
        ``(B0 or None, H_L0 or None, extra_calls)``.

    Examples
    --------
    >>> B0, HL0, k = start_point(np.array([5., 6.]), np.ones((2, 2, 2)), kind="H",
    ...                          start="random", h0=[[1, .25]], b0=None, rng=None)
    >>> HL0.tolist(), k
    ([[1.0, 0.25]], 0)
    """
    n, r, m = M.shape
    if start not in ("linear", "random"):
        raise ValueError(f"start: expected 'linear' or 'random', got {start!r}")
    B0 = None if b0 is None else _matrix_option(b0, (n, m), "b0")
    HL0 = None if h0 is None else _matrix_option(h0, (r - 1, n), "h0")
    extra = 0
    need_b = kind in ("full", "B") and B0 is None
    need_h = kind in ("full", "H") and HL0 is None
    if start == "linear" and (need_b or need_h):
        lin = partitioned_linear(a, M, normalization="dual" if kind == "B" else "ones")
        extra = 1
        B0 = lin.B if need_b else B0
        HL0 = lin.H[1:] if need_h else HL0
    return B0, HL0, extra


def _search(cost_p, transform, p_start, rng, *, max_restarts, max_calls, accept, dfp_options):
    """DFP runs on ``cost_p(to_p(z))`` with random restarts; return best run and totals."""
    f_z = lambda z: cost_p(transform.to_p(z))  # noqa: E731
    size = transform.half.size
    z0 = None if p_start is None else transform.to_z(p_start)
    best, calls, iters, restarts = None, 0, 0, 0
    while True:
        if z0 is None:
            z0 = transform.to_z(rng.uniform(transform.mid - transform.half,
                                            transform.mid + transform.half, size))
        res = dfp_minimize(f_z, z0, max_calls=max_calls, **dfp_options)
        calls += res.calls
        iters += res.iterations
        if best is None or res.fun < best.fun:
            best = res
        if best.fun <= accept or restarts >= max_restarts:
            break
        restarts += 1
        z0 = None
    return transform.to_p(best.z), best, calls, iters, restarts


def _check_search_options(max_restarts, max_calls, accept):
    if not (isinstance(max_restarts, int | np.integer) and max_restarts >= 0):
        raise ValueError(f"max_restarts: expected an integer >= 0, got {max_restarts!r}")
    if not (isinstance(max_calls, int | np.integer) and max_calls >= 10):
        raise ValueError(f"max_calls: expected an integer >= 10, got {max_calls!r}")
    if not (np.isscalar(accept) and accept >= 0):
        raise ValueError(f"accept: expected a number >= 0, got {accept!r}")


def sdfp(a: ArrayLike, M: ArrayLike, *, bounds: tuple[ArrayLike, ArrayLike] = (-10.0, 10.0),
         start: str = "linear", h0: ArrayLike | None = None, b0: ArrayLike | None = None,
         seed: int | np.random.Generator | None = 0,
         max_restarts: int = 20, max_calls: int = 3000, accept: float = 1e-4,
         ftol: float = 1e-11, xtol: float = 1e-10, scheme: str = "central") -> NonlinearSolution:
    """Original nonlinear-programming realization, all of B and H_L searched (eqs 4.21-4.27).

    Parameters
    ----------
    a : array_like, shape (n,)
        Monic denominator coefficients a_1..a_n.
    M : array_like, shape (n, r, m)
        Numerator matrices (``M[k-1]`` multiplies ``x^(n-k)``).
    bounds : (float or array_like, float or array_like)
        ``(L, U)`` of the sine transformation (eq 4.26), common or per parameter in the order
        ``[B.ravel(), H_L.ravel()]``; default -10..10. Starts outside are clipped into them.
    start : {"linear", "random"}
        First start: the partitioned-linear solution (one extra function call) or uniform in
        the bounds.
    h0 : array_like, shape (r-1, n), optional
        Explicit start of ``H_L``.
    b0 : array_like, shape (n, m), optional
        Explicit start of ``B``.
    seed : int or numpy.random.Generator
        Seed of the random starts.
    max_restarts : int
        Random restarts allowed after the first run when its J exceeds ``accept``.
    max_calls : int
        Function-call budget of each run.
    accept : float
        Acceptable J; a run that ends above it triggers a restart. The best run is kept.
    ftol : float
        Relative-decrease stopping test of the DFP run.
    xtol : float
        Step-length stopping test of the DFP run.
    scheme : {"central", "forward"}
        Difference-gradient scheme.

    Returns
    -------
    NonlinearSolution
        ``B`` (n, m), ``H`` (r, n) with first row ones, J and counts.

    Examples
    --------
    >>> sol = sdfp([5.0, 6.0], [[[1, 1], [0, 1]], [[6, 3], [4, 3]]])
    >>> sol.residual < 1e-12
    True
    """
    a, M = validate_polynomial(a, M)
    _check_search_options(max_restarts, max_calls, accept)
    n, r, m = M.shape
    C = resolvent_numerators(a)
    nb = n * m
    transform = make_transform(bounds, nb + (r - 1) * n)
    rng = np.random.default_rng(seed)
    B0, HL0, extra = start_point(a, M, kind="full", start=start, h0=h0, b0=b0, rng=rng)
    if B0 is None or HL0 is None:
        draw = rng.uniform(transform.mid - transform.half, transform.mid + transform.half)
        B0 = draw[:nb].reshape(n, m) if B0 is None else B0
        HL0 = draw[nb:].reshape(r - 1, n) if HL0 is None else HL0
    p_start = np.concatenate([B0.ravel(), HL0.ravel()])

    def unpack(p):
        H = np.ones((r, n))
        H[1:] = p[nb:].reshape(r - 1, n)
        return p[:nb].reshape(n, m), H

    def cost_p(p):
        B, H = unpack(p)
        return cost(M, numerator_matrices(H, C, B))

    p, best, calls, iters, restarts = _search(
        cost_p, transform, p_start, rng, max_restarts=max_restarts, max_calls=max_calls,
        accept=accept, dfp_options=dict(ftol=ftol, xtol=xtol, scheme=scheme))
    B, H = unpack(p)
    return NonlinearSolution(B=B, H=H, residual=float(best.fun), function_calls=calls + extra,
                             iterations=iters, restarts=restarts, converged=best.converged,
                             message=best.message, fixed="ones")


def partitioned_sdfp(a: ArrayLike, M: ArrayLike, *, partition: str = "auto",
                     bounds: tuple[ArrayLike, ArrayLike] = (-10.0, 10.0), start: str = "linear",
                     h0: ArrayLike | None = None, b0: ArrayLike | None = None,
                     seed: int | np.random.Generator | None = 0, max_restarts: int = 20,
                     max_calls: int = 2000, accept: float = 1e-4, ftol: float = 1e-11,
                     xtol: float = 1e-10, scheme: str = "central") -> NonlinearSolution:
    """Partitioned SDFP: linear part solved inside the cost, DFP on the rest (eqs 4.28-4.31).

    Parameters
    ----------
    a : array_like, shape (n,)
        Monic denominator coefficients a_1..a_n.
    M : array_like, shape (n, r, m)
        Numerator matrices.
    partition : {"auto", "H", "B"}
        ``"H"``: search ``H_L`` ((r-1) n variables), ``B`` from eq 4.30 (the thesis's choice);
        ``"B"``: search ``B[:, 1:]`` ((m-1) n variables, first column of B fixed to ones),
        ``H`` from eq 4.31; ``"auto"``: ``"H"`` unless ``m < r``.
    bounds : (float or array_like, float or array_like)
        ``(L, U)`` of the sine transformation for the searched parameters.
    start : {"linear", "random"}
        First start: partitioned-linear solution (one extra call) or uniform in the bounds.
    h0 : array_like, shape (r-1, n), optional
        Explicit start of ``H_L`` (partition ``"H"``; IV-F uses ``[[1, 0.25]]``).
    b0 : array_like, shape (n, m), optional
        Explicit start of ``B`` (partition ``"B"``; its first column is ignored).
    seed : int or numpy.random.Generator
        Seed of the random starts.
    max_restarts : int
        Random restarts allowed when a run ends above ``accept``.
    max_calls : int
        Function-call budget of each run.
    accept : float
        Acceptable J.
    ftol : float
        Relative-decrease stopping test.
    xtol : float
        Step-length stopping test.
    scheme : {"central", "forward"}
        Difference-gradient scheme.

    Returns
    -------
    NonlinearSolution
        ``B``, ``H``, J and counts; ``fixed`` is ``"ones"`` (partition H) or ``"dual"``.

    Examples
    --------
    >>> sol = partitioned_sdfp([5.0, 6.0], [[[1, 1], [0, 1]], [[6, 3], [4, 3]]], h0=[[1, .25]])
    >>> np.allclose(sol.H, [[1, 1], [4, 0]], atol=1e-6)
    True
    """
    a, M = validate_polynomial(a, M)
    _check_search_options(max_restarts, max_calls, accept)
    if partition not in ("auto", "H", "B"):
        raise ValueError(f"partition: expected 'auto', 'H' or 'B', got {partition!r}")
    n, r, m = M.shape
    kind = ("B" if m < r else "H") if partition == "auto" else partition
    C = resolvent_numerators(a)
    rng = np.random.default_rng(seed)
    B0, HL0, extra = start_point(a, M, kind=kind, start=start, h0=h0, b0=b0, rng=rng)
    if kind == "H":
        size = (r - 1) * n
        p_start = None if HL0 is None else HL0.ravel()

        def unpack(p):
            H = np.ones((r, n))
            H[1:] = p.reshape(r - 1, n)
            return b_from_h(H, C, M), H
    else:
        size = (m - 1) * n
        p_start = None if B0 is None else B0[:, 1:].ravel()

        def unpack(p):
            B = np.ones((n, m))
            B[:, 1:] = p.reshape(n, m - 1)
            return B, h_from_b(B, C, M)

    if size == 0:  # r = 1 (or m = 1 for the dual): nothing to search, the linear part is all
        B, H = unpack(np.zeros(0))
        return NonlinearSolution(B=B, H=H, residual=cost(M, numerator_matrices(H, C, B)),
                                 function_calls=1, iterations=0, restarts=0, converged=True,
                                 message="no free parameters", fixed="ones" if kind == "H"
                                 else "dual")
    transform = make_transform(bounds, size)

    def cost_p(p):
        B, H = unpack(p)
        return cost(M, numerator_matrices(H, C, B))

    p, best, calls, iters, restarts = _search(
        cost_p, transform, p_start, rng, max_restarts=max_restarts, max_calls=max_calls,
        accept=accept, dfp_options=dict(ftol=ftol, xtol=xtol, scheme=scheme))
    B, H = unpack(p)
    return NonlinearSolution(B=B, H=H, residual=float(best.fun), function_calls=calls + extra,
                             iterations=iters, restarts=restarts, converged=best.converged,
                             message=best.message, fixed="ones" if kind == "H" else "dual")
