"""Realization times per method for n = 2, 4, 8, 16 with r = m = 2 (sections IV-B to IV-E).

``run()`` returns a printed table: median wall time over repeats (``time.perf_counter``),
function calls, residual J, and the ratio to the partitioned-linear time of the same run.
The sine-transform bounds are +-(10 max|entry of the linear solution| + 10). Models: random
stable discrete systems (pole radius <= 0.9, seed 0) whose numerator
coefficients carry 1e-4 relative noise, so that the iterative methods have work to do; the
iterative methods start from the partitioned-linear solution (the default).
"""

from __future__ import annotations

import statistics
import time

import numpy as np

from equivsys import ArmaModel, StateSpace, theoretical_arma
from equivsys.realize import METHODS, realize

SIZES = (2, 4, 8, 16)


def _model(n: int, rng: np.random.Generator) -> ArmaModel:
    blocks = []
    for _ in range(n // 2):
        p = rng.uniform(0.3, 0.9) * np.exp(1j * rng.uniform(0.1, 3.0))
        blocks.append([[p.real, -p.imag], [p.imag, p.real]])
    A = np.zeros((n, n))
    for i, blk in enumerate(blocks):
        A[2 * i:2 * i + 2, 2 * i:2 * i + 2] = blk
    T = rng.normal(size=(n, n)) + 2 * np.eye(n)
    ss = StateSpace(T @ A @ np.linalg.inv(T), rng.normal(size=(n, 2)), rng.normal(size=(2, n)),
                    dt=1.0)
    exact = theoretical_arma(ss)
    M = exact.M * (1 + 1e-4 * rng.normal(size=exact.M.shape))
    return ArmaModel.from_polynomial(exact.a, M)


def _time(model, method, repeats):
    opts = {}
    if method != "partitioned-linear":  # sine-transform bounds wide enough for the start
        lin = realize(model)
        big = 10.0 * max(np.abs(lin.B).max(), np.abs(lin.H).max()) + 10.0
        opts["bounds"] = (-big, big)
    times, res = [], None
    for _ in range(repeats):
        t0 = time.perf_counter()
        res = realize(model, method, **opts)
        times.append(time.perf_counter() - t0)
    return statistics.median(times), res


def run(repeats: int = 5) -> str:
    """Time every method on n = 2, 4, 8, 16 (r = m = 2) and return the table as text.

    Parameters
    ----------
    repeats : int
        Repeats per (method, n); the median is reported (iterative methods at n = 16 use
        ``max(1, repeats // 5)``).

    Returns
    -------
    str
        A fixed-width table: n, method, median time [ms], ratio to partitioned linear,
        function calls, residual J.

    Examples
    --------
    >>> "partitioned-linear" in run(repeats=1)   # doctest: +SKIP
    True
    """
    rng = np.random.default_rng(0)
    lines = [f"{'n':>3} {'method':<20} {'time [ms]':>10} {'x linear':>10} {'calls':>7} "
             f"{'J':>10}"]
    for n in SIZES:
        model = _model(n, rng)
        base, base_res = _time(model, "partitioned-linear", max(repeats, 5))
        for method in METHODS:
            reps = repeats if n < 16 else max(1, repeats // 5)
            t, res = (base, base_res) if method == "partitioned-linear" else \
                _time(model, method, reps)
            lines.append(f"{n:>3} {method:<20} {t * 1e3:>10.3f} {t / base:>10.1f} "
                         f"{res.function_calls:>7} {res.residual:>10.3e}")
    return "\n".join(lines)


if __name__ == "__main__":
    print(run())
