"""Davidon-Fletcher-Powell search with difference gradients, and the sine transformation.

Implements thesis section IV-B (refs 56-58):

* :class:`SineTransform` -- ``p = (U-L)/2 sin(pi z/2) + (U+L)/2`` (eq 4.26), its inverse
  (eq 4.27) and the derivatives ``dp/dz`` (eq 4.40) and ``d2p/dz2``.
* :class:`CountedFunction` -- counts cost evaluations: the thesis's "function calls" (each
  finite-difference point and each line-search point counts as one).
* :func:`difference_gradient` -- forward or central differences.
* :func:`line_minimize` -- bracketing plus Brent's parabolic/golden-section search (DFP needs a
  near-exact line search; a loose Wolfe search stalls on this problem).
* :func:`dfp_minimize` -- the variable-metric iteration with the DFP inverse-Hessian update,
  written out here because it is the algorithm under study (a stand-in for Stewart's adaptation
  of DFP, refs 56/57, which the thesis ran from a Langley library).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike

from equivsys.realize.linesearch import line_minimize

__all__ = [
    "SineTransform",
    "CountedFunction",
    "difference_gradient",
    "line_minimize",
    "DfpResult",
    "dfp_minimize",
]



class SineTransform:
    """Bounded parameters ``p`` from unconstrained variables ``z`` (eqs 4.26, 4.27, 4.40).

    Parameters
    ----------
    lower, upper : array_like or float
        Bounds ``L_i < U_i`` of each parameter (broadcast against the parameter vector).

    Examples
    --------
    >>> t = SineTransform(-10.0, 10.0)
    >>> float(t.to_p(1.0)), float(t.to_z(5.0).round(6)), float(t.dp_dz(0.0).round(6))
    (10.0, 0.333333, 15.707963)
    """

    def __init__(self, lower: ArrayLike, upper: ArrayLike) -> None:
        lo = np.asarray(lower, dtype=float)
        hi = np.asarray(upper, dtype=float)
        if not (np.all(np.isfinite(lo)) and np.all(np.isfinite(hi))):
            raise ValueError("bounds: lower and upper must be finite")
        if np.any(hi <= lo):
            raise ValueError("bounds: every upper bound must exceed its lower bound")
        self.half = (hi - lo) / 2.0
        self.mid = (hi + lo) / 2.0

    def to_p(self, z: ArrayLike) -> np.ndarray:
        """Parameters from variables, eq 4.26.

        Parameters
        ----------
        z : array_like
            Optimization variables (any real values).

        Returns
        -------
        ndarray
            Parameters ``p`` within ``[L, U]``, same shape as ``z``.

        Examples
        --------
        >>> float(SineTransform(-1.0, 1.0).to_p(1.0))
        1.0
        """
        return self.half * np.sin(np.pi / 2.0 * np.asarray(z, float)) + self.mid

    def to_z(self, p: ArrayLike) -> np.ndarray:
        """Variables in [-1, 1] from parameters (clipped into the bounds), eq 4.27.

        Parameters
        ----------
        p : array_like
            Parameters; values outside ``[L, U]`` are clipped into it.

        Returns
        -------
        ndarray
            Variables ``z`` in ``[-1, 1]``.

        Examples
        --------
        >>> float(SineTransform(-1.0, 1.0).to_z(0.0))
        0.0
        """
        u = (np.asarray(p, float) - self.mid) / self.half
        return 2.0 / np.pi * np.arcsin(np.clip(u, -1.0, 1.0))

    def dp_dz(self, z: ArrayLike) -> np.ndarray:
        """First derivative ``dp/dz``, eq 4.40.

        Parameters
        ----------
        z : array_like
            Optimization variables.

        Returns
        -------
        ndarray
            ``(U-L)/2 * pi/2 * cos(pi z/2)``.

        Examples
        --------
        >>> float(SineTransform(-1.0, 1.0).dp_dz(1.0).round(12))
        0.0
        """
        return self.half * (np.pi / 2.0) * np.cos(np.pi / 2.0 * np.asarray(z, float))

    def d2p_dz2(self, z: ArrayLike) -> np.ndarray:
        """Second derivative ``d2p/dz2`` (the term eq 4.39 omits).

        Parameters
        ----------
        z : array_like
            Optimization variables.

        Returns
        -------
        ndarray
            ``-(U-L)/2 * (pi/2)^2 * sin(pi z/2)``.

        Examples
        --------
        >>> float(SineTransform(-1.0, 1.0).d2p_dz2(0.0))
        -0.0
        """
        return -self.half * (np.pi / 2.0) ** 2 * np.sin(np.pi / 2.0 * np.asarray(z, float))


class CountedFunction:
    """Wrap a scalar cost and count its evaluations (the thesis's "function calls").

    Parameters
    ----------
    fun : callable
        ``fun(z) -> float`` for ``z`` of shape (p,).

    Examples
    --------
    >>> f = CountedFunction(lambda z: float(z @ z))
    >>> f(np.ones(2)), f.calls
    (2.0, 1)
    """

    def __init__(self, fun: Callable[[np.ndarray], float]):
        self.fun = fun
        self.calls = 0

    def __call__(self, z) -> float:
        self.calls += 1
        val = float(self.fun(np.asarray(z, float)))
        return val if np.isfinite(val) else np.inf


def difference_gradient(f: Callable, z: ArrayLike, f0: float | None = None, *,
                        scheme: str = "central", step: ArrayLike | None = None,
                        curvature: bool = False) -> np.ndarray | tuple[np.ndarray, np.ndarray]:
    """Finite-difference gradient of ``f`` at ``z``.

    Parameters
    ----------
    f : callable
        Scalar cost ``f(z)``.
    z : array_like, shape (p,)
        Point.
    f0 : float, optional
        ``f(z)``, reused by the forward scheme and the curvature estimate.
    scheme : {"central", "forward"}
        Difference scheme: 2p evaluations (error O(h^2)) or p evaluations (O(h)).
    step : float or array_like of shape (p,), optional
        A float is a relative step (default ``eps^(1/3)`` central, ``sqrt(eps)`` forward,
        times ``max(1, |z_i|)``); an array gives the absolute steps ``h_i``.
    curvature : bool
        Also return the diagonal second differences ``(f(z+h) + f(z-h) - 2 f(z)) / h^2``
        (central scheme, needs ``f0``); they come free with the central points.

    Returns
    -------
    g : ndarray, shape (p,)
        Gradient estimate.
    curv : ndarray, shape (p,)
        Only with ``curvature=True``.

    Examples
    --------
    >>> difference_gradient(lambda z: float(z @ z), np.array([1.0, -2.0])).round(6).tolist()
    [2.0, -4.0]
    """
    z = np.asarray(z, float)
    eps = np.finfo(float).eps
    if scheme not in ("central", "forward"):
        raise ValueError(f"scheme: expected 'central' or 'forward', got {scheme!r}")
    if step is None or np.ndim(step) == 0:
        rel = step if step is not None else (eps ** (1 / 3) if scheme == "central"
                                             else np.sqrt(eps))
        h = rel * np.maximum(1.0, np.abs(z))
    else:
        h = np.broadcast_to(np.asarray(step, float), z.shape)
    if (scheme == "forward" or curvature) and f0 is None:
        f0 = f(z)
    f_z = float("nan") if f0 is None else f0  # used only where it was evaluated above
    g = np.empty_like(z)
    curv = np.full_like(z, np.nan)
    for i in range(z.size):
        zp = z.copy()
        zp[i] += h[i]
        fp = f(zp)
        if scheme == "central":
            zm = z.copy()
            zm[i] -= h[i]
            fm = f(zm)
            g[i] = (fp - fm) / (2 * h[i])
            if curvature:
                curv[i] = (fp + fm - 2 * f_z) / h[i] ** 2
        else:
            g[i] = (fp - f_z) / h[i]
    return (g, curv) if curvature else g


def _adapt_steps(h, z, f0, curv):
    """Stewart-style difference intervals: balance truncation and round-off for each variable.

    ``h_i ~ (eps |f| / |f_ii|)^(1/3)`` (central scheme), bounded to
    ``[1e-12, 1e-3] * (1 + |z_i|)``; a variable without a usable curvature keeps its step.
    """
    eps = np.finfo(float).eps
    good = np.isfinite(curv) & (np.abs(curv) > 0)
    cand = np.where(good, 4.0 * np.cbrt(eps * max(abs(f0), 1e-300) / np.where(good, np.abs(curv),
                                                                               1.0)), h)
    scale = 1.0 + np.abs(z)
    return np.clip(cand, 1e-12 * scale, 1e-3 * scale)


@dataclass(frozen=True)
class DfpResult:
    """Outcome of :func:`dfp_minimize`.

    Parameters
    ----------
    z : ndarray, shape (p,)
        Best point found.
    fun : float
        Cost at ``z``.
    calls : int
        Cost evaluations, including difference-gradient and line-search points.
    iterations : int
        Quasi-Newton iterations.
    converged : bool
        True when a convergence test (not the budget) stopped the search.
    message : str
        Which test stopped it.

    Examples
    --------
    >>> dfp_minimize(lambda z: float(z @ z), np.ones(3)).fun < 1e-16
    True
    """

    z: np.ndarray
    fun: float
    calls: int
    iterations: int
    converged: bool
    message: str


def dfp_minimize(fun: Callable, z0: ArrayLike, *, ftol: float = 1e-11, gtol: float = 1e-12,
                 xtol: float = 1e-10, f_target: float = 0.0, max_calls: int = 2000,
                 scheme: str = "central", line_rtol: float = 1e-6,
                 max_step: float = 0.5) -> DfpResult:
    """Davidon-Fletcher-Powell variable-metric minimization with difference gradients.

    Iteration: ``d = -S g``, exact line search ``t* = argmin f(z + t d)``, ``s = t* d``,
    ``y = g_new - g`` and the DFP update ``S += s s'/(s'y) - S y y' S/(y' S y)``; ``S`` is
    reset to the identity when ``s'y <= 0`` or ``d`` is not a descent direction.

    Parameters
    ----------
    fun : callable
        Scalar cost ``fun(z)``, ``z`` of shape (p,).
    z0 : array_like, shape (p,)
        Start.
    ftol : float
        Stop when an iteration lowers the cost by less than ``ftol * (f + 1e-300)``
        (twice in a row).
    gtol : float
        Stop when ``max|g| <= gtol``.
    xtol : float
        Stop when a step is shorter than ``xtol * (1 + |z|)`` (twice in a row).
    f_target : float
        Stop as soon as the cost is at or below this value.
    max_calls : int
        Budget of cost evaluations.
    scheme : {"central", "forward"}
        Difference-gradient scheme (:func:`difference_gradient`).
    line_rtol : float
        Relative tolerance of the line search.
    max_step : float
        Longest step (Euclidean, in ``z`` units) a line search may take; the sine transform
        is periodic with period 4, so the useful range of each variable is -1..1.

    Returns
    -------
    DfpResult
        Best point, cost, evaluation count, iterations, convergence flag and message.

    Examples
    --------
    >>> rosen = lambda z: float(100 * (z[1] - z[0] ** 2) ** 2 + (1 - z[0]) ** 2)
    >>> res = dfp_minimize(rosen, [-1.2, 1.0])
    >>> np.allclose(res.z, [1.0, 1.0], atol=1e-5), res.converged
    (True, True)
    """
    f = CountedFunction(fun)
    z = np.array(z0, dtype=float)
    if z.ndim != 1 or z.size < 1:
        raise ValueError(f"z0: expected shape (p,), got {z.shape}")
    p = z.size
    fz = f(z)
    steps = (np.finfo(float).eps ** (1 / 3) if scheme == "central" else
             np.sqrt(np.finfo(float).eps)) * np.maximum(1.0, np.abs(z))

    def grad(x, fx):
        nonlocal steps
        if scheme == "forward":
            return difference_gradient(f, x, fx, scheme="forward", step=steps)
        gx, curv = difference_gradient(f, x, fx, scheme="central", step=steps, curvature=True)
        steps = _adapt_steps(steps, x, fx, curv)
        return gx

    g = grad(z, fz)
    S = np.eye(p)
    fresh = True  # S is the identity: scale it at the next update
    it, small = 0, 0
    message, converged = "budget exhausted", False
    while f.calls < max_calls:
        if fz <= f_target:
            message, converged = "cost at target", True
            break
        if np.max(np.abs(g)) <= gtol:
            message, converged = "gradient below gtol", True
            break
        d = -S @ g
        if g @ d >= 0:
            S, fresh = np.eye(p), True
            d = -g
        budget = max(5, min(60, max_calls - f.calls))
        t_max = max_step / max(float(np.linalg.norm(d)), 1e-300)

        def along(t: float, d: np.ndarray = d, z: np.ndarray = z) -> float:
            return f(z + t * d)

        t, ft = line_minimize(along, fz, 1.0, rtol=line_rtol, max_evals=budget, t_max=t_max)
        if t == 0.0:
            if fresh:
                message, converged = "no descent along the gradient", True
                break
            S, fresh = np.eye(p), True
            continue
        s = t * d
        z_new = z + s
        g_new = grad(z_new, ft)
        y = g_new - g
        sy = s @ y
        Sy = S @ y
        ySy = y @ Sy
        if sy > 1e-300 and ySy > 1e-300:
            if fresh:  # scale the first metric to the observed curvature (Shanno-Phua)
                S = S * (sy / (y @ y))
                Sy = S @ y
                ySy = y @ Sy
                fresh = False
            S = S + np.outer(s, s) / sy - np.outer(Sy, Sy) / ySy
        else:
            S, fresh = np.eye(p), True
        it += 1
        tiny = np.linalg.norm(s) <= xtol * (1.0 + np.linalg.norm(z))
        small = small + 1 if (fz - ft <= ftol * (abs(fz) + 1e-300) or tiny) else 0
        z, fz, g = z_new, ft, g_new
        if small >= 2:
            message, converged = "decrease below ftol or step below xtol", True
            break
    return DfpResult(z=z, fun=fz, calls=f.calls, iterations=it, converged=converged,
                     message=message)
