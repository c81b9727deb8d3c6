"""RLS against its baselines, measured in the same run: per-call update() against LMS.update(),
and a whole-record run() against numpy's least squares on the same regression.

* ``RLS.update()`` / ``LMS.update()`` at (n, m, r) = (6, 1, 1), both streaming the same record
  (an order-6 lightly damped system driven by white noise, float64 arrays), the RLS past its
  exact start; target <= 1.5.
* ``RLS.update()`` given Python lists / given float64 arrays; target <= 3.
* ``RLS.run()`` on 10^5 samples / ``numpy.linalg.lstsq`` on the same (10^5 - 6) x 12 regression
  matrix (built beforehand, not timed); target <= 1. Also shown: lstsq including the building
  of the regression matrix from the record.

Best of several repeats of thread CPU time (``time.thread_time``), the two sides of each ratio
interleaved; the load average is printed.
"""

from __future__ import annotations

import os
import time

import numpy as np
import scipy.signal
from results_store import store  # benchmarks/ is on sys.path (run.py is the script)

N_RUN = 100_000
N_CALLS = 20_000
N, M, R = 6, 1, 1


def _record(N_samples: int, seed: int = 0):
    rng = np.random.default_rng(seed)
    u = rng.standard_normal(N_samples)
    den = np.real(np.poly([0.97 * np.exp(1j * w) for w in (0.05, 0.126, 0.2)] +
                          [0.97 * np.exp(-1j * w) for w in (0.05, 0.126, 0.2)]))
    y = scipy.signal.lfilter([0, 0.05, 0.04, 0.03], den, u) + 1e-3 * rng.standard_normal(
        N_samples)
    return y, u


def _regression(y, u, n):
    Nn = y.size
    cols = [y[n - i:Nn - i] for i in range(1, n + 1)] + [u[n - i:Nn - i] for i in range(1, n + 1)]
    return np.column_stack(cols), y[n:]


def _best(fn, repeats: int) -> float:
    """Min over ``repeats`` calls, in seconds of the calling thread's CPU time (the machine is
    shared: time the core spends on other jobs is not counted; numpy's BLAS on one thread, as
    benchmarks/run.py sets it, does all its work on this thread)."""
    best = np.inf
    for _ in range(repeats):
        t0 = time.thread_time()
        fn()
        best = min(best, time.thread_time() - t0)
    return best


def update_ratio(rounds: int = 5) -> tuple[float, float, float]:
    """(RLS ns per update, LMS ns per update, LMS without its divergence check), interleaved,
    best of rounds."""
    from equivsys.identify import LMS, RLS

    y, u = _record(N_CALLS + 200, seed=1)
    ys = [np.array([v]) for v in y]
    us = [np.array([v]) for v in u]
    rls, lms = RLS(N, M, R), LMS(N, M, R, mu=1e-3)
    bare = LMS(N, M, R, mu=1e-3, divergence_bound=None)
    for k in range(200):  # past the exact start
        rls.update(ys[k], us[k])
        lms.update(ys[k], us[k])
        bare.update(ys[k], us[k])
    assert rls.initialized
    pairs = list(zip(ys[200:], us[200:], strict=True))

    def stream(f):
        up = f.update

        def go():
            for a, b in pairs:
                up(a, b)
        return go

    t_rls = t_lms = t_bare = np.inf
    for _ in range(rounds):
        t_rls = min(t_rls, _best(stream(rls), 1))
        t_lms = min(t_lms, _best(stream(lms), 1))
        t_bare = min(t_bare, _best(stream(bare), 1))
    return tuple(t / len(pairs) * 1e9 for t in (t_rls, t_lms, t_bare))


def list_ratio(rounds: int = 5) -> tuple[float, float]:
    """(RLS ns per update given Python lists, given float64 arrays), interleaved."""
    from equivsys.identify import RLS

    y, u = _record(N_CALLS + 200, seed=2)
    arrays = [(np.array([a]), np.array([b])) for a, b in zip(y, u, strict=True)]
    lists = [([float(a)], [float(b)]) for a, b in zip(y, u, strict=True)]
    t_arr = t_list = np.inf
    for _ in range(rounds):
        for data, which in ((arrays, "a"), (lists, "l")):
            f = RLS(N, M, R)
            f.run(y[:200], u[:200])
            up = f.update

            def go(data=data, up=up):
                for a, b in data[200:]:
                    up(a, b)
            t = _best(go, 1)
            if which == "a":
                t_arr = min(t_arr, t)
            else:
                t_list = min(t_list, t)
    return t_list / N_CALLS * 1e9, t_arr / N_CALLS * 1e9


def run_ratio(rounds: int = 5) -> tuple[float, float, float, float]:
    """(RLS.run, lstsq on the built matrix, build + lstsq: thread CPU time; lstsq wall clock),
    in s. The CPU times are complete when numpy's BLAS runs on this one thread (benchmarks/run.py
    sets ``OPENBLAS_NUM_THREADS=1`` unless it is set); the wall-clock lstsq is shown beside."""
    from equivsys.identify import RLS

    y, u = _record(N_RUN)
    RLS(N, M, R).run(y[:100], u[:100])  # compile outside the timing
    X, t = _regression(y, u, N)
    t_run = t_ls = t_all = t_wall = np.inf
    for _ in range(rounds):
        f = RLS(N, M, R)
        t_run = min(t_run, _best(lambda f=f: f.run(y, u), 1))
        t_ls = min(t_ls, _best(lambda: np.linalg.lstsq(X, t, rcond=None), 1))
        t_all = min(t_all, _best(lambda: np.linalg.lstsq(*_regression(y, u, N), rcond=None),
                                 1))
        t0 = time.perf_counter()
        np.linalg.lstsq(X, t, rcond=None)
        t_wall = min(t_wall, time.perf_counter() - t0)
    # the two answers agree (the RLS exact start: lambda = 1 gives least squares)
    f = RLS(N, M, R)
    f.run(y, u)
    theta = np.linalg.lstsq(X, t, rcond=None)[0]
    rel = np.linalg.norm(f.model.parameters() - theta) / np.linalg.norm(theta)
    assert rel < 1e-6, rel
    return t_run, t_ls, t_all, t_wall


def run() -> str:
    """Measure and return the printed table.

    Returns
    -------
    str
        The ratios and the timings they come from.
    """
    rls_ns, lms_ns, bare_ns = update_ratio()
    list_ns, arr_ns = list_ratio()
    t_run, t_ls, t_all, t_wall = run_ratio()
    load = os.getloadavg()[0]
    blas = os.environ.get("OPENBLAS_NUM_THREADS", "unset")
    lines = [f"load average {load:.2f}; (n, m, r) = ({N}, {M}, {R}); thread CPU time, best of "
             f"rounds; OPENBLAS_NUM_THREADS={blas}",
             f"RLS.update() / LMS.update():            {rls_ns / lms_ns:.2f}  "
             f"({rls_ns:.0f} ns / {lms_ns:.0f} ns per call; target <= 1.5)",
             f"RLS.update() / LMS.update(), LMS check off: {rls_ns / bare_ns:.2f}  "
             f"({rls_ns:.0f} ns / {bare_ns:.0f} ns per call)",
             f"RLS.update() lists / float64 arrays:      {list_ns / arr_ns:.2f}  "
             f"({list_ns:.0f} ns / {arr_ns:.0f} ns per call; target <= 3)",
             f"RLS.run() / numpy.linalg.lstsq, N = {N_RUN}: {t_run / t_ls:.2f}  "
             f"({1e3 * t_run:.1f} ms / {1e3 * t_ls:.1f} ms; target <= 1)",
             f"RLS.run() / (regression matrix + lstsq):  {t_run / t_all:.2f}  "
             f"({1e3 * t_run:.1f} ms / {1e3 * t_all:.1f} ms)",
             f"lstsq wall clock (perf_counter):          {1e3 * t_wall:.1f} ms"]
    store("identify", {"size": [N, M, R], "rls_update_ns": rls_ns, "lms_update_ns": lms_ns,
            "list_ns": list_ns, "array_ns": arr_ns, "run_s": t_run, "lstsq_s": t_ls,
            "n_run": N_RUN, "loadavg": load})
    return "\n".join(lines)


if __name__ == "__main__":
    print(run())
