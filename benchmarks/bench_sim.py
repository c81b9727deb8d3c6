"""Closed-loop simulation speed: samples per second of the sampled-data loop per scenario.

Baseline, measured in the same run: the same closed loop written as one augmented linear
recursion ``[x; xh](k+1) = A_cl [x; xh](k) + B_cl y_com(k)`` in a numpy loop (the least work a
Python-level loop can do per sample).
"""

from __future__ import annotations

import time

import numpy as np

from equivsys.models import discretize
from equivsys.scenarios import load_scenario
from equivsys.scenarios.closed_loop import build_command, build_compensator, continuous_plant
from equivsys.scenarios.runner import run_scenario
from equivsys.sim.signals import sample_times

SCENARIOS = ["helicopter-failure-fixed", "helicopter-failure", "spacecraft-exact-3",
             "spacecraft-model-building", "dutch-roll-bias"]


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


def run() -> str:
    """Time each closed-loop scenario and return the printed table.

    Returns
    -------
    str
        Samples/s of ``run_scenario`` and of the augmented-recursion baseline, and the ratio.
    """
    lines = ["closed loop, samples/s (best of 3); ratio = equivsys / numpy augmented recursion",
             f"{'scenario':28s} {'samples':>8} {'equivsys':>10} {'baseline':>10} {'ratio':>7}"]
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
        base = max(_baseline(sc) for _ in range(3))
        lines.append(f"{name:28s} {res.t.size:8d} {rate:10.0f} {base:10.0f} {rate / base:7.3f}")
    return "\n".join(lines)


if __name__ == "__main__":
    print(run())
