"""Scalar line search for the DFP iteration (section IV-B: DFP needs a near-exact search).

:func:`line_minimize` brackets a minimum along a descent direction, then refines it with
Brent's parabolic interpolation / golden-section method.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

__all__ = ["line_minimize"]

_GOLD = 0.3819660112501051  # (3 - sqrt 5) / 2


def line_minimize(phi: Callable[[float], float], f0: float, t0: float = 1.0, *,
                  rtol: float = 1e-6, max_evals: int = 60,
                  t_max: float = np.inf) -> tuple[float, float]:
    """Minimize ``phi(t)`` for ``t > 0`` by bracketing and Brent's method.

    Parameters
    ----------
    phi : callable
        ``phi(t) = f(z + t d)`` along a descent direction ``d``.
    f0 : float
        ``phi(0)``.
    t0 : float
        First trial step (1 is the quasi-Newton step).
    rtol : float
        Relative tolerance on ``t``.
    max_evals : int
        Budget of evaluations of ``phi``.
    t_max : float
        Largest step the bracketing may try.

    Returns
    -------
    t : float
        Step with the lowest value found (0 if no decrease was found).
    ft : float
        ``phi(t)``.

    Examples
    --------
    >>> t, ft = line_minimize(lambda t: (t - 0.3) ** 2, 0.09)
    >>> round(t, 6), ft < 1e-12
    (0.3, True)
    """
    evals = 0

    def ev(t):
        nonlocal evals
        evals += 1
        return phi(t)

    # bracket: a < b < c with phi(b) <= phi(a), phi(b) <= phi(c)
    a, fa = 0.0, f0
    t0 = min(t0, t_max)
    b, fb = t0, ev(t0)
    while fb > fa and evals < max_evals // 2:
        b *= 0.2
        fb = ev(b)
        if b < 1e-16:
            break
    if fb > fa:
        return 0.0, f0
    c = min(b * 2.618, max(t_max, b * 1.001))
    fc = ev(c)
    while fc < fb and evals < max_evals // 2 and c < t_max:
        a, fa, b, fb = b, fb, c, fc
        c = min(b + 1.618 * (b - a), t_max)
        fc = ev(c)
    if fc < fb:  # stopped at the step limit while still decreasing
        return c, fc
    # Brent's minimization on [a, c] starting from the best point b
    x = w = v = b
    fx = fw = fv = fb
    lo, hi = a, c
    d = e = 0.0
    while evals < max_evals:
        mid = 0.5 * (lo + hi)
        tol1 = rtol * abs(x) + 1e-20
        if abs(x - mid) <= 2 * tol1 - 0.5 * (hi - lo):
            break
        use_golden = True
        if abs(e) > tol1:
            r = (x - w) * (fx - fv)
            q = (x - v) * (fx - fw)
            p = (x - v) * q - (x - w) * r
            q = 2.0 * (q - r)
            if q > 0:
                p = -p
            q = abs(q)
            if abs(p) < abs(0.5 * q * e) and q * (lo - x) < p < q * (hi - x):
                e, d = d, p / q
                use_golden = False
                u = x + d
                if u - lo < 2 * tol1 or hi - u < 2 * tol1:
                    d = tol1 if mid >= x else -tol1
        if use_golden:
            e = (hi - x) if x < mid else (lo - x)
            d = _GOLD * e
        u = x + (d if abs(d) >= tol1 else (tol1 if d > 0 else -tol1))
        fu = ev(u)
        if fu <= fx:
            if u < x:
                hi = x
            else:
                lo = x
            v, fv, w, fw, x, fx = w, fw, x, fx, u, fu
        else:
            if u < x:
                lo = u
            else:
                hi = u
            if fu <= fw or w == x:
                v, fv, w, fw = w, fw, u, fu
            elif fu <= fv or v in (x, w):
                v, fv = u, fu
    return x, fx
