"""The adaptive controller's per-sample cost, and the closed loop against a baseline commit.

1. ``AdaptiveController.step()`` between decisions (quiet samples, the quiet decision instants
   among them) per call, against one ``LMS.update()`` of the controller's identifier size
   (the same denominator order, inputs and outputs), measured in the same process,
   interleaved. Target: at most 5 x.
2. The compiled closed loop -- a fixed compensator (n = 2 and 6) and the adaptive spacecraft
   model-building configuration -- here and at :data:`BASELINE` (the commit before the
   controller's per-sample state moved into its compiled arrays), both built and timed in this
   run: the baseline is checked out into a temporary git worktree under ``benchmarks/build/``
   and timed by the same script in a subprocess, alternating with this tree, best of
   :data:`ROUNDS`, in CPU time of the timing thread (``time.thread_time``: the time the loop
   itself runs, not the time other processes on the machine take from it). Target: the ratio
   (this tree / baseline) at most 1.1.

Results go to ``benchmarks/results.json`` under ``"controller"``.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np
from results_store import store  # benchmarks/ is on sys.path (run.py is the script)

HERE = Path(__file__).parent
ROOT = HERE.parent
#: The commit the loop timings are compared with.
BASELINE = "7b9b3a2"
#: Alternating rounds of the loop timings (best of).
ROUNDS = 5

# The timing script run in both trees (only public API that both have).
_LOOP_SCRIPT = r'''
import copy, json, sys, time
import numpy as np
from equivsys import StateSpace
from equivsys.design import design_compensator
from equivsys.models import discretize
from equivsys.scenarios import load_scenario
from equivsys.scenarios.loader import validate
from equivsys.sim.loop import Simulation
from equivsys.sim.plants import Plant
try:
    from equivsys.scenarios.build import build_simulation as _prep
except ImportError:
    from equivsys.scenarios.closed_loop import prepare_closed_loop as _prep


def fixed(n_states, N):
    nm = n_states // 2
    A = np.zeros((n_states, n_states))
    for i in range(nm):
        w = 1.0 + 0.8 * i
        A[2 * i, 2 * i + 1] = 1.0
        A[2 * i + 1, 2 * i] = -w * w
        A[2 * i + 1, 2 * i + 1] = -0.1 * w
    B = np.zeros((n_states, 1)); B[1::2, 0] = 1.0
    H = np.zeros((1, n_states)); H[0, ::2] = 1.0
    ss = StateSpace(A, B, H)
    d = discretize(ss, 0.05)
    comp = design_compensator(d.A, d.B, d.H, 1e3, 10.0)
    cmd = np.where((np.arange(N) // 400) % 2, 0.5, -0.5)[:, None]
    best = np.inf
    for _ in range(3):
        sim = Simulation(Plant(ss, 0.05), copy.deepcopy(comp), cmd)
        t0 = time.thread_time(); sim.run(); best = min(best, time.thread_time() - t0)
    return best / N * 1e9


def adaptive(N):
    data = copy.deepcopy(load_scenario("spacecraft-model-building").data)
    data["sampling"]["duration_s"] = N / data["sampling"]["rate_hz"]
    data.pop("merit", None)
    sc = validate(data, "bench:spacecraft-model-building-long")
    best = np.inf
    for _ in range(2):
        sim = _prep(sc, 1)
        t0 = time.thread_time(); sim.run(); best = min(best, time.thread_time() - t0)
    return best / sim.N * 1e9


fixed(2, 2000); fixed(6, 2000); adaptive(2000)  # compile (or load) first
print(json.dumps({"fixed_2": fixed(2, 1_000_000), "fixed_6": fixed(6, 1_000_000),
                  "adaptive": adaptive(500_000)}))
'''


# Cold compilation in both trees: a fresh process with empty kernel and numba caches. CPU
# seconds of the process (compilation is single-threaded), so a loaded machine moves it less.
_COLD_SCRIPT = r'''
import json, time
t0 = time.process_time()
from equivsys.scenarios import load_scenario
try:
    from equivsys.scenarios import build_controller
except ImportError:
    from equivsys.scenarios.adaptive import controller_from_scenario as build_controller
try:
    from equivsys.scenarios.build import build_simulation as _prep
except ImportError:
    from equivsys.scenarios.closed_loop import prepare_closed_loop as _prep
t1 = time.process_time()
ctl = build_controller(load_scenario("helicopter-failure"))
ctl.step([0.0], [0.25])
t2 = time.process_time()
sim = _prep(load_scenario("helicopter-failure"), 1)
sim.run(until=400)
t3 = time.process_time()
print(json.dumps({"import": t1 - t0, "first_step": t2 - t1, "first_loop": t3 - t2}))
'''


def _worktree(commit: str) -> Path:
    """A checkout of ``commit`` under benchmarks/build/ (made once, reused)."""
    path = HERE / "build" / f"baseline-{commit}"
    if not (path / "src" / "equivsys").is_dir():
        path.parent.mkdir(parents=True, exist_ok=True)
        subprocess.run(["git", "-C", str(ROOT), "worktree", "add", "--force", "--detach",
                        str(path), commit], check=True, capture_output=True)
    return path


def _loop_times(src: Path, cache: Path, script: str = _LOOP_SCRIPT) -> dict:
    env = dict(os.environ, PYTHONPATH=str(src), EQUIVSYS_KERNEL_DIR=str(cache / "kernels"),
               NUMBA_CACHE_DIR=str(cache), MPLBACKEND="Agg", OPENBLAS_NUM_THREADS="1")
    with tempfile.TemporaryDirectory() as tmp:  # not the tree's own cwd: imports come from src
        out = subprocess.run([sys.executable, "-c", script], env=env, cwd=tmp,
                             check=True, capture_output=True, text=True)
    return json.loads(out.stdout.strip().splitlines()[-1])


def cold_against_baseline() -> tuple[dict, list[str]]:
    """Cold compilation here and at :data:`BASELINE`: import, the first ``step()`` of the
    helicopter scenario's controller, and its first compiled loop, each in a fresh process
    with empty caches (CPU seconds).

    Returns
    -------
    dict, list of str
        CPU seconds per phase for each tree and the printed lines.
    """
    trees = {"this": ROOT / "src", "baseline": _worktree(BASELINE) / "src"}
    res = {}
    for name, src in trees.items():
        with tempfile.TemporaryDirectory() as cache:
            res[name] = _loop_times(src, Path(cache), _COLD_SCRIPT)
    lines = [f"cold compilation, CPU s in a fresh process with empty caches (baseline {BASELINE})",
             f"{'phase':26s} {'this':>9} {'baseline':>9} {'ratio':>7}"]
    for key, label in (("import", "import"), ("first_step", "first step()"),
                       ("first_loop", "first compiled loop")):
        a, b = res["this"][key], res["baseline"][key]
        lines.append(f"{label:26s} {a:9.2f} {b:9.2f} {a / b:7.3f}")
    return {"baseline_commit": BASELINE, **res}, lines


def loop_against_baseline() -> tuple[dict, list[str]]:
    """The compiled loop here and at :data:`BASELINE`, alternating (module docstring).

    Returns
    -------
    dict, list of str
        Best ns per sample for each tree and the printed lines.
    """
    base = _worktree(BASELINE)
    trees = {"this": ROOT / "src", "baseline": base / "src"}
    caches = {k: HERE / "build" / f"cache-{k}" for k in trees}
    best: dict = {k: {} for k in trees}
    for _ in range(ROUNDS):
        for name, src in trees.items():
            for key, v in _loop_times(src, caches[name]).items():
                best[name][key] = min(v, best[name].get(key, np.inf))
    lines = [f"compiled closed loop, ns per sample, best of {ROUNDS} alternating rounds "
             f"(baseline {BASELINE}, built and timed in this run)",
             f"{'case':26s} {'this':>9} {'baseline':>9} {'ratio':>7}"]
    out = {"baseline_commit": BASELINE, "this": best["this"], "baseline": best["baseline"],
           "ratio": {}}
    for key, label in (("fixed_2", "fixed compensator n = 2"),
                       ("fixed_6", "fixed compensator n = 6"),
                       ("adaptive", "adaptive spacecraft")):
        a, b = best["this"][key], best["baseline"][key]
        out["ratio"][key] = a / b
        lines.append(f"{label:26s} {a:9.1f} {b:9.1f} {a / b:7.3f}")
    return out, lines


def step_against_update(reps: int = 20_000) -> tuple[dict, list[str]]:
    """``AdaptiveController.step()`` between decisions against ``LMS.update()`` (same size).

    Parameters
    ----------
    reps : int
        Calls per timing (best of 5, interleaved).

    Returns
    -------
    dict, list of str
        Microseconds per call, ratios, printed lines.
    """
    from equivsys.identify import LMS
    from equivsys.scenarios import build_controller, load_scenario

    out, lines = {}, ["AdaptiveController.step() between decisions vs LMS.update(), us per call"]
    for name in ("spacecraft-model-building", "helicopter-failure"):
        ctl = build_controller(load_scenario(name))
        f = ctl.identifier
        n = f.p + f.known_alpha.size if hasattr(f, "known_alpha") else f.n
        ref = LMS(n, f.m, f.r, mu=1e-4)
        y, yc, u = np.zeros(f.r), np.zeros(f.r), np.zeros(f.m)
        for _ in range(100):
            ctl.step(y, yc)
            ref.update(y, u)
        changes = ctl.changes

        def steps(ctl=ctl, y=y, yc=yc):  # quiet samples (and the quiet decision instants)
            for _ in range(reps):
                ctl.step(y, yc)

        def updates(ref=ref, y=y, u=u):
            for _ in range(reps):
                ref.update(y, u)

        ts = tu = np.inf
        for _ in range(5):
            t0 = time.perf_counter()
            steps()
            ts = min(ts, (time.perf_counter() - t0) / reps)
            t0 = time.perf_counter()
            updates()
            tu = min(tu, (time.perf_counter() - t0) / reps)
        assert ctl.changes == changes, "a decision acted during the timing"
        out[name] = dict(step_us=ts * 1e6, update_us=tu * 1e6, ratio=ts / tu,
                         size=[int(n), f.m, f.r])
        lines.append(f"  {name:28s} step {ts * 1e6:6.2f}  LMS({n}, {f.m}, {f.r}).update "
                     f"{tu * 1e6:5.2f}  ratio {ts / tu:5.2f}")
    return out, lines


def run() -> str:
    """Both measurements; returns the printed text (and stores them in results.json).

    Returns
    -------
    str
        The tables.
    """
    s, lines_s = step_against_update()
    loop, lines_l = loop_against_baseline()
    cold, lines_c = cold_against_baseline()
    store("controller", {"step": s, "loop": loop, "cold": cold,
                          "loadavg": list(os.getloadavg())})
    return "\n".join(lines_s + lines_l + lines_c)


if __name__ == "__main__":
    print(run())
