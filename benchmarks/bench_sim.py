"""Closed-loop simulation speed: samples per second of the sampled-data loop per scenario.

Baseline, measured in the same run: the same closed loop written as one augmented linear
recursion ``[x; xh](k+1) = A_cl [x; xh](k) + B_cl y_com(k)`` in a numpy loop (the least work a
Python-level loop can do per sample).

Second table: the compiled loop of :mod:`equivsys.sim.compiled` on long runs
(10^6 samples), against the per-sample Python path of the same objects (bit-identical results)
and the numpy augmented recursion, for a fixed compensator (n = 2 and 6) and the adaptive
spacecraft model-building configuration (decision interval 1 s). Written to
``benchmarks/results.json`` under ``"closed_loop"``.
"""

from __future__ import annotations

import time

import numpy as np
from results_store import store  # benchmarks/ is on sys.path (run.py is the script)

from equivsys.models import discretize
from equivsys.scenarios import load_scenario
from equivsys.scenarios.build import build_command, build_compensator, continuous_plant
from equivsys.scenarios.runner import run_scenario
from equivsys.sim.signals import sample_times


def _closed_loop_scenarios() -> list[str]:
    from equivsys.scenarios.loader import builtin_scenarios

    return [n for n in builtin_scenarios() if load_scenario(n).data.get("kind") == "closed-loop"]


SCENARIOS = _closed_loop_scenarios()  # every closed-loop scenario's run time


def _baseline(sc) -> float:
    d = sc.data
    dt = 1.0 / d["sampling"]["rate_hz"]
    t = sample_times(d["sampling"]["rate_hz"], d["sampling"]["duration_s"])
    ss = continuous_plant(sc)
    p = discretize(ss, dt)
    c = build_compensator(sc)
    A = np.block([[p.A, -p.B @ c.C], [c.K @ p.H, c.Phi - c.Gamma @ c.C - c.K @ c.H]])
    B = np.vstack([p.B @ c.F, c.Gamma @ c.F])
    cmd = build_command(sc, t, ss.r)
    x = np.zeros(A.shape[0])
    t0 = time.perf_counter()
    for k in range(t.size):
        x = A @ x + B @ cmd[k]
    return t.size / (time.perf_counter() - t0)


def _fixed_setup(n_states: int, N: int):
    from equivsys import StateSpace
    from equivsys.design import design_compensator

    nm = n_states // 2
    A = np.zeros((n_states, n_states))
    for i in range(nm):
        w = 1.0 + 0.8 * i
        A[2 * i, 2 * i + 1] = 1.0
        A[2 * i + 1, 2 * i] = -w * w
        A[2 * i + 1, 2 * i + 1] = -0.1 * w
    B = np.zeros((n_states, 1))
    B[1::2, 0] = 1.0
    H = np.zeros((1, n_states))
    H[0, ::2] = 1.0
    ss = StateSpace(A, B, H)
    d = discretize(ss, 0.05)
    comp = design_compensator(d.A, d.B, d.H, 1e3, 10.0)
    cmd = np.where((np.arange(N) // 400) % 2, 0.5, -0.5)[:, None]
    return ss, comp, cmd


def _fixed_ns(n_states: int, N: int, compiled: bool) -> float:
    from copy import deepcopy

    from equivsys.sim.loop import Simulation
    from equivsys.sim.plants import Plant

    ss, comp, cmd = _fixed_setup(n_states, N)
    best = np.inf
    for _ in range(5 if compiled else 1):
        sim = Simulation(Plant(ss, 0.05), deepcopy(comp), cmd, compiled=compiled)
        t0 = time.perf_counter()
        sim.run()
        best = min(best, time.perf_counter() - t0)
    return best / N * 1e9


def _augmented_ns(n_states: int, N: int) -> float:
    ss, c, cmd = _fixed_setup(n_states, N)
    p = discretize(ss, 0.05)
    A = np.block([[p.A, -p.B @ c.C], [c.K @ p.H, c.Phi - c.Gamma @ c.C - c.K @ c.H]])
    B = np.vstack([p.B @ c.F, c.Gamma @ c.F])
    x = np.zeros(A.shape[0])
    t0 = time.perf_counter()
    for k in range(N):
        x = A @ x + B @ cmd[k]
    return (time.perf_counter() - t0) / N * 1e9


def _adaptive_rate(N: int, compiled: bool) -> float:
    import copy

    from equivsys.scenarios.build import build_simulation
    from equivsys.scenarios.loader import validate

    data = copy.deepcopy(load_scenario("spacecraft-model-building").data)
    rate = data["sampling"]["rate_hz"]
    data["sampling"]["duration_s"] = N / rate
    data.pop("merit", None)
    sc = validate(data, "bench:spacecraft-model-building-long")
    best = np.inf
    for _ in range(3 if compiled else 1):
        sim = build_simulation(sc, 1)
        sim.compiled = compiled
        t0 = time.perf_counter()
        sim.run()
        best = min(best, time.perf_counter() - t0)
    return sim.N / best


def compiled_loop() -> tuple[dict, list[str]]:
    """Compiled closed loop on long runs: ns/sample and samples/s with same-run baselines.

    Returns
    -------
    dict, list of str
        The figures (for results.json) and the printed lines.
    """
    from equivsys.sim import compiled as _c

    _fixed_ns(2, 2000, True)  # compile (or load from the disk cache) first
    out = {"fixed": [], "adaptive": {}}
    lines = ["compiled closed loop, 10^6 samples, best of 5 (adaptive: 3); "
             "python = the per-sample path of the same objects (bit-identical), numpy = "
             "augmented recursion",
             f"{'fixed compensator':18s} {'compiled':>10} {'python':>10} {'numpy':>10} "
             f"{'py/comp':>8}"]
    for n in (2, 6):
        tc = _fixed_ns(n, 1_000_000, True)
        tp = _fixed_ns(n, 20_000, False)
        ta = _augmented_ns(n, 50_000)
        out["fixed"].append(dict(n=n, compiled_ns=tc, python_ns=tp, numpy_ns=ta))
        lines.append(f"{'n = ' + str(n):18s} {tc:8.0f}ns {tp:8.0f}ns {ta:8.0f}ns {tp / tc:8.0f}")
    import os

    rc = _adaptive_rate(1_000_000, True)
    rp = _adaptive_rate(20_000, False)
    load = os.getloadavg()[0]
    out["adaptive"] = dict(scenario="spacecraft-model-building", decision_interval_s=1.0,
                           samples=1_000_000, compiled_per_s=rc, python_per_s=rp,
                           load_average=load)
    lines.append(f"adaptive spacecraft (decisions every 1 s, quiet ones gated in the kernel): "
                 f"compiled {rc:.3g} samples/s, python {rp:.3g} samples/s ({rc / rp:.0f}x); "
                 f"chunk {_c.CHUNK}; load average {load:.2f}")
    return out, lines


def run() -> str:
    """Time each closed-loop scenario and return the printed table.

    Returns
    -------
    str
        Samples/s of ``run_scenario`` and of the augmented-recursion baseline, and the ratio.
    """
    lines = ["closed loop, samples/s (best of 3); ratio = equivsys / numpy augmented recursion",
             f"{'scenario':28s} {'samples':>8} {'equivsys':>10} {'baseline':>10} {'ratio':>7}"]
    scen = []
    for name in SCENARIOS:
        try:
            sc = load_scenario(name)
            run_scenario(sc)  # warm up
        except Exception as exc:  # noqa: BLE001 - a scenario not runnable in this version
            lines.append(f"{name:28s} not runnable here: {exc}")
            continue
        best = np.inf
        for _ in range(3):
            t0 = time.perf_counter()
            res = run_scenario(sc)
            best = min(best, time.perf_counter() - t0)
        rate = res.t.size / best
        try:
            base = max(_baseline(sc) for _ in range(3))
        except Exception:  # noqa: BLE001 - no fixed initial compensator to compare with
            base = float("nan")
        lines.append(f"{name:28s} {res.t.size:8d} {rate:10.0f} {base:10.0f} {rate / base:7.3f}")
        scen.append(dict(scenario=name, samples=int(res.t.size), samples_per_s=rate,
                         run_s=best, baseline_per_s=base))
    cl, more = compiled_loop()
    cl["scenarios"] = scen
    store("closed_loop", cl)
    return "\n".join(lines + more)


if __name__ == "__main__":
    print(run())
