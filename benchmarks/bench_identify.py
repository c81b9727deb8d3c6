"""Identifier benchmarks: ns/sample of the numba LMS kernel vs a numpy per-step loop and padasip.

Ratios are against the numba whole-record kernel measured in the same run.
"""

from __future__ import annotations

import time

import numpy as np

from equivsys.identify import IMLMS, LMS, RLS

SIZES = [(1, 1, 1), (2, 1, 1), (2, 2, 2), (6, 2, 2)]


def numpy_lms_loop(Y, U, n, mu):
    """Straightforward numpy per-step MIMO LMS (eqs 2.38/2.40): the pure-Python baseline."""
    N, r = Y.shape
    m = U.shape[1]
    alpha = np.zeros(n)
    beta = np.zeros((n, r, m))
    XS = np.zeros((n, r))
    US = np.zeros((n, m))
    for k in range(N):
        yp = alpha @ XS + np.einsum("ilj,ij->l", beta, US)
        e = Y[k] - yp
        alpha += 2 * mu * XS @ e
        beta += 2 * mu * e[None, :, None] * US[:, None, :]
        XS = np.roll(XS, 1, axis=0)
        XS[0] = Y[k]
        US = np.roll(US, 1, axis=0)
        US[0] = U[k]
    return alpha, beta


def _best(fn, repeats=5):
    best = np.inf
    for _ in range(repeats):
        t0 = time.perf_counter()
        fn()
        best = min(best, time.perf_counter() - t0)
    return best


def run() -> str:
    """Time the identifiers and return the printed table.

    Returns
    -------
    str
        One row per (n, m, r): ns/sample and ratios to the numba kernel.
    """
    rng = np.random.default_rng(0)
    lines = ["identifier ns/sample (best of 5); ratio = time / numba LMS run() time",
             f"{'(n,m,r)':>10} {'numba run':>10} {'update()':>10} {'numpy loop':>11} "
             f"{'padasip':>10} {'IMLMS run':>10} {'RLS run':>10}"]
    for n, m, r in SIZES:
        N = 200_000
        Y = rng.standard_normal((N, r))
        U = rng.standard_normal((N, m))
        LMS(n, m, r, mu=1e-4).run(Y[:10], U[:10])  # compile outside the timing
        t_nb = _best(lambda: LMS(n, m, r, mu=1e-4).run(Y, U)) / N * 1e9  # noqa: B023
        Ns = 20_000
        f = LMS(n, m, r, mu=1e-4)
        t_up = _best(lambda: [f.update(Y[k], U[k]) for k in range(Ns)], 3) / Ns * 1e9  # noqa: B023
        Nn = 5_000
        t_np = _best(lambda: numpy_lms_loop(Y[:Nn], U[:Nn], n, 1e-4), 3) / Nn * 1e9  # noqa: B023
        t_pa = float("nan")
        if m == 1 and r == 1:
            try:
                import padasip as pa

                X = np.zeros((Nn, 2 * n))
                for i in range(1, n + 1):
                    X[i:, i - 1] = Y[:Nn - i, 0]
                    X[i:, n + i - 1] = U[:Nn - i, 0]

                def pad(n=n, Y=Y, X=X, Nn=Nn):
                    flt = pa.filters.FilterLMS(n=2 * n, mu=2e-4, w=np.zeros(2 * n))
                    for k in range(Nn):
                        flt.adapt(Y[k, 0], X[k])

                t_pa = _best(pad, 3) / Nn * 1e9
            except ImportError:
                pass
        IMLMS(np.zeros(1), n, m, r).run(Y[:10], U[:10])
        t_im = _best(lambda: IMLMS([0.5], n, m, r, 1e-4, 1e-4).run(Y, U)) / N * 1e9  # noqa: B023
        RLS(n, m, r).run(Y[:10], U[:10])
        t_rl = _best(lambda: RLS(n, m, r).run(Y[:50_000], U[:50_000]), 3) / 50_000 * 1e9  # noqa: B023
        lines.append(
            f"{str((n, m, r)):>10} {t_nb:9.1f}  {t_up:9.0f}  {t_np:10.0f}  {t_pa:9.0f}  "
            f"{t_im:9.1f}  {t_rl:9.1f}"
        )
        lines.append(
            f"{'ratio':>10} {1.0:9.1f}x {t_up / t_nb:9.0f}x {t_np / t_nb:10.0f}x "
            f"{t_pa / t_nb:9.0f}x {t_im / t_nb:9.2f}x {t_rl / t_nb:9.1f}x"
        )
    return "\n".join(lines)


if __name__ == "__main__":
    print(run())
