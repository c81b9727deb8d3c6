"""Identifier benchmarks: kernels vs numpy, padasip and a C reference; batch; redesign; JIT.

Everything is measured in the same run (best of N, load average reported): the C reference is built
here with ``gcc -O3 -march=native`` at fixed sizes into benchmarks/build/, with the parameter
history (the work of the kernel and of ``LMS.run()``) and without it (``-DHIST=0``, the work of
``LMS.run(history="none")``); the latter also with ``-ffp-contract=off`` (no fused multiply-adds:
the kernel's own IEEE operations, whose numbers are pinned bit for bit), shown beside.
Printed ratios:

* ``run(history="none")`` of a fresh default LMS (divergence check on) / C without history,
  target <= 1.3;
* ``LMS.update()`` given Python lists (and floats) / given float64 arrays, target <= 3;
* the break-even record length of the size-specialized kernels (compile seconds / seconds saved
  per sample), behind the thresholds of ``equivsys.identify._kernel_choice``.

The kernel tables time the size-specialized kernels: the benchmark compiles them first, so the
filters' rule (docs/performance.md, "Which kernel") takes them.

Results go to benchmarks/results.json (atomically) with the machine's description;
readme_section.py turns that file into the README's performance section.
"""

from __future__ import annotations

import json
import os
import platform
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

HERE = Path(__file__).parent
BUILD = HERE / "build"
SIZES = [(1, 1, 1), (2, 1, 1), (2, 2, 2), (6, 1, 1), (6, 2, 2), (10, 2, 2)]
N_REC = 20_000  # record length of the kernel timings (history fits in L2, as in C)


def _best(fn, repeats=7, clock=time.thread_time):
    """Min over ``repeats`` calls of ``fn``, in seconds of ``clock``: by default the calling
    thread's CPU time (single-threaded work on a machine shared with other jobs: the time the
    other jobs take the core away is not counted); ``time.perf_counter`` for multi-threaded
    work."""
    best = np.inf
    for _ in range(repeats):
        t0 = clock()
        fn()
        best = min(best, clock() - t0)
    return best


def machine() -> dict:
    cpu = platform.processor()
    try:
        for ln in open("/proc/cpuinfo"):
            if ln.startswith("model name"):
                cpu = ln.split(":", 1)[1].strip()
                break
    except OSError:
        pass
    import numba

    return dict(cpu=cpu, cores=os.cpu_count(), machine=platform.machine(),
                python=platform.python_version(), numpy=np.__version__, numba=numba.__version__,
                loadavg=list(os.getloadavg()), time=time.strftime("%Y-%m-%dT%H:%M:%S"))


_BUILT: set = set()


def c_reference(n, m, r, N=N_REC, hist=True, fma=True) -> float:
    """ns/sample of the C reference; ``hist=False``: the build that records predictions and
    errors only (the work of ``LMS.run(history="none")``). ``fma=True`` (the reference): gcc's
    default, which may contract ``a * b + c`` into fused multiply-adds (other roundings);
    ``fma=False``: ``-ffp-contract=off``, the same IEEE operations as the kernel."""
    BUILD.mkdir(exist_ok=True)
    tag = f"{'' if hist else '_nohist'}{'' if fma else '_nofma'}"
    exe = BUILD / f"lms_ref_{n}_{m}_{r}{tag}"
    if (n, m, r, hist, fma) not in _BUILT:  # built once per benchmark run, in the same run
        flags = [] if fma else ["-ffp-contract=off"]
        subprocess.run(["gcc", "-O3", "-march=native", *flags, f"-DNN={n}",
                        f"-DMM={m}", f"-DRR={r}", f"-DHIST={int(hist)}",
                        str(HERE / "c_reference" / "lms_ref.c"), "-o", str(exe)], check=True)
        _BUILT.add((n, m, r, hist, fma))
    out = subprocess.run([str(exe), str(N), "50"], check=True, capture_output=True, text=True)
    return float(out.stdout.split()[0])


def kernel_and_c(n, m, r, rounds=3) -> dict:
    """Kernel, ``run()`` (history "all" and "none") and C reference (with and without the
    parameter history; without it also with ``-ffp-contract=off``) ns/sample, measured in
    interleaved rounds (best of each), so that the ratios compare the two under the same
    machine state."""
    best: dict = {}
    for _ in range(rounds):
        got = kernel_ns(n, m, r)
        got["c_ns"] = c_reference(n, m, r)
        got["c_nohist_ns"] = c_reference(n, m, r, hist=False)
        got["c_nohist_nofma_ns"] = c_reference(n, m, r, hist=False, fma=False)
        for key, v in got.items():
            best[key] = min(best.get(key, float("inf")), v)
    return best


def kernel_ns(n, m, r, N=N_REC) -> dict:
    """ns/sample of the generated kernel alone (every parameter recorded, no check: the work
    of the C reference) and of ``LMS.run()`` on fresh default filters (divergence check on),
    with ``history="all"`` and ``history="none"``."""
    from equivsys.identify import LMS, _kernels, _lms_generated

    rng = np.random.default_rng(0)
    Y, U = rng.standard_normal((N, r)) - 0.0, rng.standard_normal((N, m))
    run_k, _ = _lms_generated.lms_kernels(0, n, n, m, r)
    H = (np.zeros((N, n)), np.zeros((N, n, r, m)), np.zeros((N, r)), np.zeros((N, r)))
    z = lambda *s: np.zeros(s)  # noqa: E731
    opt = np.zeros(_kernels.N_OPT, dtype=np.int64)
    args = lambda: (Y, U, z(0), z(n), z(n, r, m), z(n, r), z(n, m), np.full(n, 1e-4),  # noqa: E731
                    np.full(n, 1e-4), np.ones(r), np.ones(r), np.ones(m), np.ones(1 + r * m),
                    opt, z(_kernels.N_PAR), np.array([0, 0, -1]), 1, *H)
    run_k(*args())
    out = {"kernel_ns": _best(lambda: run_k(*args()), 30) / N * 1e9}
    LMS(n, m, r, mu=1e-4).run(Y, U)
    for hist in ("all", "none"):
        filters = [LMS(n, m, r, mu=1e-4) for _ in range(15)]  # built outside the timing
        out[f"run_{hist}_ns"] = _best(lambda fs=filters, h=hist: fs.pop().run(Y, U, history=h),
                                      15) / N * 1e9
    return out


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


def numpy_ns(n, m, r, N=3000) -> float:
    rng = np.random.default_rng(0)
    Y, U = rng.standard_normal((N, r)), rng.standard_normal((N, m))
    return _best(lambda: numpy_lms_loop(Y, U, n, 1e-4), 3) / N * 1e9


def padasip_ns(n, N=5000) -> float:
    try:
        import padasip as pa
    except ImportError:
        return float("nan")
    rng = np.random.default_rng(0)
    Y, U = rng.standard_normal(N), rng.standard_normal(N)
    X = np.zeros((N, 2 * n))
    for i in range(1, n + 1):
        X[i:, i - 1] = Y[:N - i]
        X[i:, n + i - 1] = U[:N - i]

    def go():
        flt = pa.filters.FilterLMS(n=2 * n, mu=2e-4, w=np.zeros(2 * n))
        for k in range(N):
            flt.adapt(Y[k], X[k])

    return _best(go, 3) / N * 1e9


def update_ns(n, m, r, calls=50_000, kind="arrays") -> float:
    """ns per ``LMS.update()`` call with the same sample given as float64 arrays, Python lists
    or (m = r = 1) Python floats."""
    from equivsys.identify import LMS

    f = LMS(n, m, r, mu=1e-4)
    y, u = np.ones(r) * 0.1, np.ones(m)
    if kind == "lists":
        y, u = y.tolist(), u.tolist()
    elif kind == "scalars":
        y, u = float(y[0]), float(u[0])
    up = f.update
    up(y, u)

    def go():
        for _ in range(calls):
            up(y, u)

    return _best(go, 7) / calls * 1e9


def batch_and_ceiling(B=10_000, N=2_000) -> dict:
    import numba as nb

    from equivsys.identify import run_batch

    rng = np.random.default_rng(0)
    Y, U = rng.standard_normal((B, N)), rng.standard_normal((B, N))
    run_batch(Y[:16, :100], U[:16, :100], 2, mu=1e-3)
    t = _best(lambda: run_batch(Y, U, 2, mu=1e-3), 7, clock=time.perf_counter)

    @nb.njit(parallel=True, cache=False)
    def stream(a, b):  # read both inputs once: the bandwidth the batch engine needs
        s = np.zeros(a.shape[0])
        for i in nb.prange(a.shape[0]):
            acc = 0.0
            for k in range(a.shape[1]):
                acc += a[i, k] + b[i, k]
            s[i] = acc
        return s

    stream(Y[:4], U[:4])
    tc = _best(lambda: stream(Y, U), 7, clock=time.perf_counter)
    fs = B * N / t
    ceil = B * N / tc
    return dict(filters=B, samples=N, threads=nb.get_num_threads(), filter_samples_per_s=fs,
                read_bandwidth_GBps=2 * 8 * B * N / tc / 1e9, ceiling_filter_samples_per_s=ceil,
                fraction_of_ceiling=fs / ceil)


def redesign_ms(reps=200) -> dict:
    """Redesign latency (realize + K + C + F), ms: p50, p99 and max over ``reps`` calls."""
    from equivsys import ArmaModel
    from equivsys.design import design_compensator
    from equivsys.realize import realize

    out = {}
    rng = np.random.default_rng(0)
    for n in (2, 6, 12, 20):
        poles = rng.uniform(0.3, 0.9, n) * rng.choice([-1, 1], n)
        mdl = ArmaModel(-np.poly(poles)[1:], 0.1 * rng.standard_normal((n, 2, 2)))

        def plain(mdl=mdl):
            rz = realize(mdl)
            design_compensator(rz.A, rz.B, rz.H, 1e3, 10.0)

        plain()
        ts = []
        for _ in range(reps):
            t0 = time.perf_counter()
            plain()
            ts.append((time.perf_counter() - t0) * 1e3)
        out[str(n)] = dict(p50=float(np.percentile(ts, 50)), p99=float(np.percentile(ts, 99)),
                           max=float(np.max(ts)))
    return out


def jit_first_call() -> dict:
    code = ("import time,numpy as np;t=time.perf_counter();from equivsys.identify import LMS;"
            "f=LMS(6,2,2);f.run(np.zeros((10,2)),np.zeros((10,2)));f.update(np.zeros(2),"
            "np.zeros(2));print(time.perf_counter()-t)")
    res = {}
    with tempfile.TemporaryDirectory() as d:
        env = dict(os.environ, EQUIVSYS_KERNEL_DIR=d)
        for name in ("cold_s", "cached_s"):
            out = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True,
                                 text=True, check=True)
            res[name] = float(out.stdout.split()[-1])
    return res


_COMPILE = """
import sys, time
import numpy as np
from equivsys.identify import _kernels, _lms_generated
kind, spec, n, m, r = sys.argv[1], sys.argv[2] == "1", *map(int, sys.argv[3:6])
if kind == "lms":
    _kernels.lms_run  # the generic kernels load (compiled once for all sizes) before timing
    t = time.process_time()
    run, step = _lms_generated.lms_kernels(0, n, n, m, r, specialize=spec)
    if spec:
        from equivsys.identify import LMS
        f = LMS(n, m, r)
        f._use_kernels("specialized")
        f.run(np.zeros((3, r)), np.zeros((3, m)))
else:
    from equivsys.identify import RLS
    t = time.process_time()
    f = RLS(n, m, r)
    f._use_kernels("specialized" if spec else "generic")
    f.run(np.zeros((3, r)), np.zeros((3, m)))
print(time.process_time() - t)
"""


def compile_s(kind: str, spec: bool, n: int, m: int, r: int) -> float:
    """CPU seconds to compile (run and step) in a fresh process with empty caches: for
    ``kind="lms"`` the size-specialized kernel of LMS(n, m, r) (``spec``) or nothing new (the
    generic kernel is compiled once for all sizes); for ``"rls"`` the straight-line (``spec``)
    or the loop form of RLS(n, m, r)."""
    with tempfile.TemporaryDirectory() as d:
        env = dict(os.environ, EQUIVSYS_KERNEL_DIR=os.path.join(d, "k"),
                   NUMBA_CACHE_DIR=os.path.join(d, "nc"))
        out = subprocess.run([sys.executable, "-c", _COMPILE, kind, str(int(spec)), str(n),
                              str(m), str(r)], env=env, capture_output=True, text=True,
                             check=True)
    return float(out.stdout.split()[-1])


_CALLS = 20_000  # update() calls per timing


def _forced(make, kind):
    f = make()
    f._use_kernels(kind)
    return f


def saved_ns(kind: str, n: int, m: int, r: int, N: int = 100_000) -> dict:
    """ns per sample of ``run()`` (history "none" for LMS) and of ``update()`` with the
    specialized and the generic form forced, on a record of N samples."""
    from equivsys.identify import LMS, RLS

    rng = np.random.default_rng(1)
    Y, U = 0.1 * rng.standard_normal((N, r)), rng.standard_normal((N, m))
    make = (lambda: LMS(n, m, r, mu=1e-4)) if kind == "lms" else (lambda: RLS(n, m, r))
    kw = {"history": "none"} if kind == "lms" else {}
    out = {}
    for form in ("specialized", "generic"):
        _forced(make, form).run(Y[:10], U[:10], **kw)  # compiled before timing
        fs = [_forced(make, form) for _ in range(5)]
        out[f"run_{form}_ns"] = _best(lambda fs=fs: fs.pop().run(Y, U, **kw), 5) / N * 1e9
        f = _forced(make, form)
        up, y, u = f.update, Y[0], U[0]

        def go(up=up, y=y, u=u):
            for _ in range(_CALLS):
                up(y, u)

        out[f"update_{form}_ns"] = _best(go, 5) / _CALLS * 1e9
    return out


def specialization_rule(sizes=(("lms", 4, 2, 2), ("rls", 2, 2, 2))) -> dict:
    """The measurement behind the thresholds of :mod:`equivsys.identify._kernel_choice`: the
    compile CPU seconds of the specialized form (beyond the generic one), the ns it saves per
    sample, and their ratio, the record length from which compiling pays."""
    res = {}
    for kind, n, m, r in sizes:
        extra = compile_s(kind, True, n, m, r) - compile_s(kind, False, n, m, r)
        t = saved_ns(kind, n, m, r)
        run_saved = t["run_generic_ns"] - t["run_specialized_ns"]
        step_saved = t["update_generic_ns"] - t["update_specialized_ns"]
        res[f"{kind} {(n, m, r)}"] = dict(
            compile_extra_s=extra, **t, run_saved_ns=run_saved, update_saved_ns=step_saved,
            run_break_even=extra / (run_saved * 1e-9) if run_saved > 0 else float("inf"),
            update_break_even=extra / (step_saved * 1e-9) if step_saved > 0 else float("inf"))
    return res


def _write_json(data: dict) -> None:
    """Write ``data`` into results.json, keeping sections other benchmarks put there."""
    path = HERE / "results.json"
    try:
        merged = json.loads(path.read_text())
    except (OSError, ValueError):
        merged = {}
    merged.update(data)
    fd, tmp = tempfile.mkstemp(dir=HERE, suffix=".tmp")
    with os.fdopen(fd, "w") as fh:
        json.dump(merged, fh, indent=2)
    os.replace(tmp, path)


def run() -> str:
    """Run the kernel suite, write benchmarks/results.json and return the printed tables.

    Returns
    -------
    str
        The tables.
    """
    data = dict(machine=machine(), kernels=[], update=[])
    lines = [f"machine: {data['machine']['cpu']}, {data['machine']['cores']} cores, "
             f"load {data['machine']['loadavg']}",
             f"LMS ns/sample, record {N_REC} (best of N, kernel and C interleaved in 3 rounds); "
             "kernel: every parameter recorded, as C; run(): a fresh default LMS (divergence "
             "check on) with history 'all' / 'none'; C -O3 -march=native with / without the "
             "parameter history; C nofma: without history and -ffp-contract=off (the kernel's "
             "own IEEE operations)",
             f"{'(n,m,r)':>10} {'kernel':>8} {'run all':>8} {'run none':>9} {'C':>7} "
             f"{'C nohist':>9} {'C nofma':>8} {'k/C':>5} {'all/C':>6} {'none/C-nohist':>14} "
             f"{'none/nofma':>10} {'numpy':>8} "
             f"{'padasip':>8} {'pad/k':>6}"]
    for n, m, r in SIZES:
        t = kernel_and_c(n, m, r)
        tk, tc = t["kernel_ns"], t["c_ns"]
        tnp = numpy_ns(n, m, r)
        tpa = padasip_ns(n) if m == r == 1 else float("nan")
        data["kernels"].append(dict(size=[n, m, r], kernel_ns=tk, run_ns=t["run_all_ns"],
                                    run_none_ns=t["run_none_ns"], c_ns=tc,
                                    c_nohist_ns=t["c_nohist_ns"],
                                    c_nohist_nofma_ns=t["c_nohist_nofma_ns"], numpy_ns=tnp,
                                    padasip_ns=tpa,
                                    ratio_c=tk / tc, run_all_over_c=t["run_all_ns"] / tc,
                                    run_none_over_c_nohist=t["run_none_ns"] / t["c_nohist_ns"],
                                    padasip_over_kernel=tpa / tk))
        lines.append(f"{str((n, m, r)):>10} {tk:8.1f} {t['run_all_ns']:8.1f} "
                     f"{t['run_none_ns']:9.1f} {tc:7.1f} {t['c_nohist_ns']:9.1f} "
                     f"{t['c_nohist_nofma_ns']:8.1f} {tk / tc:5.2f} {t['run_all_ns'] / tc:6.2f} "
                     f"{t['run_none_ns'] / t['c_nohist_ns']:14.2f} "
                     f"{t['run_none_ns'] / t['c_nohist_nofma_ns']:10.2f} {tnp:8.0f} {tpa:8.0f} "
                     f"{tpa / tk:6.0f}")
    worst = max(k["run_none_over_c_nohist"] for k in data["kernels"])
    worst_nofma = max(t["run_none_ns"] / t["c_nohist_nofma_ns"] for t in data["kernels"])
    lines.append(f"run(history='none') / C without history: worst {worst:.2f} over the sizes "
                 f"(target <= 1.3); against the -ffp-contract=off build: worst {worst_nofma:.2f}")
    lines.append("LMS.update() per call, ns (the same sample as float64 arrays / Python lists "
                 "/ floats); ratio to arrays (target <= 3)")
    for n, m, r in [(1, 1, 1), (6, 1, 1), (6, 2, 2)]:
        ta, tl = update_ns(n, m, r), update_ns(n, m, r, kind="lists")
        ts = update_ns(n, m, r, kind="scalars") if m == r == 1 else float("nan")
        data["update"].append(dict(size=[n, m, r], ns=ta, lists_ns=tl, scalars_ns=ts))
        lines.append(f"{str((n, m, r)):>10} {ta:8.0f} {tl:8.0f} {ts:8.0f}   lists {tl / ta:.2f}"
                     + (f", floats {ts / ta:.2f}" if m == r == 1 else ""))
    b = batch_and_ceiling()
    data["batch"] = b
    lines.append(f"batch (2,1,1) {b['filters']} filters x {b['samples']} samples, "
                 f"{b['threads']} threads: {b['filter_samples_per_s']:.3g} filter-samples/s; "
                 f"read ceiling {b['ceiling_filter_samples_per_s']:.3g} "
                 f"({b['read_bandwidth_GBps']:.1f} GB/s) -> {b['fraction_of_ceiling']:.0%}")
    rd = redesign_ms()
    data["redesign_ms"] = rd
    lines.append("redesign (realize + K + C + F) ms: p50 / p99 / max")
    for n, v in rd.items():
        lines.append(f"  n={n:>2}: {v['p50']:.3f} / {v['p99']:.3f} / {v['max']:.3f}")
    rule = specialization_rule()
    data["specialization_rule"] = rule
    lines.append("specialized kernel or generic (equivsys.identify._kernel_choice): compile CPU s "
                 "beyond the generic form, ns/sample of run() and update() specialized / "
                 "generic, and the break-even (compile s / s saved per sample)")
    for key, v in rule.items():
        lines.append(f"  {key}: compile +{v['compile_extra_s']:.2f} s; run "
                     f"{v['run_specialized_ns']:.0f} / {v['run_generic_ns']:.0f} ns -> pays after "
                     f"{v['run_break_even']:.2g} samples; update {v['update_specialized_ns']:.0f} "
                     f"/ {v['update_generic_ns']:.0f} ns -> pays after "
                     f"{v['update_break_even']:.2g} calls")
    j = jit_first_call()
    data["jit"] = j
    lines.append(f"JIT first call LMS(6,2,2) run+update in a fresh process: cold {j['cold_s']:.2f}"
                 f" s, disk-cached {j['cached_s']:.2f} s")
    data["machine"]["loadavg_end"] = list(os.getloadavg())
    _write_json(data)
    return "\n".join(lines)


if __name__ == "__main__":
    print(run())
