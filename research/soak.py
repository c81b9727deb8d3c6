"""Soak: the spacecraft model-building scenario for 10^6 samples with sensor
noise and periodic faults; reports memory growth, supervisor actions and non-finite values.

Not part of the test suite. Run: `.venv/bin/python research/soak.py [SAMPLES]`.
Acceptance: memory growth < 5 MB after the warm-up, zero non-finite values.
"""

from __future__ import annotations

import copy
import resource
import sys
import time
import tracemalloc

import numpy as np

from equivsys.scenarios import load_scenario, validate
from equivsys.scenarios.build import build_simulation


def main(samples: int = 1_000_000) -> dict:
    d = copy.deepcopy(load_scenario("spacecraft-model-building").data)
    rate = d["sampling"]["rate_hz"]
    d["sampling"]["duration_s"] = samples / rate
    d["merit"] = {"normalization": "2y_amp"}
    d["sensor"] = {"noise_std": 0.002}
    period = 2000.0  # a fault every 2000 time units, cycling through four kinds
    faults, kinds = [], ["spike", "dropout", "stuck", "spike"]
    for i, t0 in enumerate(np.arange(500.0, samples / rate - 10, period)):
        kind = kinds[i % 4]
        f = {"kind": kind, "t0": float(t0), "t1": float(t0) + (0.05 if kind == "spike" else 2.0)}
        if kind == "spike":
            f["value"] = 10.0
        faults.append(f)
    d["sensor_faults"] = faults
    d["supervisor"].update(protect=True, y_limit=2.0, loss_limit=50.0,
                           protect_action="last-good", trace_limit=1000)
    sim = build_simulation(validate(d, "soak"), seed=3)
    ctl = sim.controller
    bad = 0
    tracemalloc.start()
    t0 = time.perf_counter()
    chunk = 50_000
    mem = []
    while not sim.done:
        sim.run(until=sim.k + chunk)
        f = ctl.identifier
        for s in (np.ravel(f.alpha), np.ravel(f.beta), ctl.compensator.xh):
            bad += int(np.sum(~np.isfinite(s)))
        mem.append(tracemalloc.get_traced_memory()[0])
    elapsed = time.perf_counter() - t0
    rec = sim.record
    bad += int(np.sum(~np.isfinite(rec.u))) + int(np.sum(~np.isfinite(rec.y_plant)))
    warm = mem[min(2, len(mem) - 1)]
    kinds_seen: dict[str, int] = {}
    for e in ctl.events:
        kinds_seen[e["kind"]] = kinds_seen.get(e["kind"], 0) + 1
    out = {"samples": int(sim.k), "seconds": round(elapsed, 1),
           "samples_per_s": round(sim.k / elapsed),
           "traced_memory_growth_MB_after_warmup": round((mem[-1] - warm) / 2**20, 3),
           "max_rss_MB": round(resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024, 1),
           "non_finite_values": bad, "supervisor_actions": kinds_seen,
           "sensor_faults_injected": len(faults), "ended_early": bool(sim.ended_early)}
    return out


if __name__ == "__main__":
    res = main(int(sys.argv[1]) if len(sys.argv) > 1 else 1_000_000)
    for k, v in res.items():
        print(f"{k:40s} {v}")
