"""Study benchmarks: cases per second of the step-size study (Fig III-5), local backend.

A denser mu axis than the built-in grid (same base setup, both variants) so that the pool's
start-up is amortised as in a real sweep. Rows: 1 worker (in-process), 2 workers (process
pool), and 2 workers storing every case (the resumable path); ratios against 1 worker measured in
the same run.
"""

from __future__ import annotations

import dataclasses
import tempfile
import time

import numpy as np

from equivsys.studies import Sweep, get_study, run_study
from equivsys.studies.builtin import EQ_UNIT, OUT_UNIT


def _study(n_mu: int):
    base = get_study("step-size")
    mus = [float(f"{x:.6g}") for x in np.geomspace(1e-4, 1.5, n_mu)]
    return dataclasses.replace(base, sweep=Sweep(base.sweep.base,
                                                 {"variant": [EQ_UNIT, OUT_UNIT], "mu": mus}))


def _rate(study, workers, store):
    t0 = time.perf_counter()
    with tempfile.TemporaryDirectory() as d:
        res = run_study(study, workers=workers, out=d if store else None)
    dt = time.perf_counter() - t0
    return len(res.rows) / dt, dt


def run() -> str:
    """Cases per second of the step-size sweep, local backend, 1 and 2 workers.

    Returns
    -------
    str
        A table with cases/s and the ratio against 1 worker.
    """
    study = _study(3000)
    run_study(dataclasses.replace(study, sweep=study.quick), workers=1)  # warm the JIT cache
    rows = [("1 worker (in-process)", 1, False), ("2 workers (process pool)", 2, False),
            ("2 workers + per-case store", 2, True)]
    out = [f"step-size sweep, {study.sweep.size} cases (250 samples each)",
           f"{'backend':30s} {'cases/s':>10s} {'time s':>8s} {'ratio':>7s}"]
    base = None
    for label, w, store in rows:
        rate, dt = _rate(study, w, store)
        base = base or rate
        out.append(f"{label:30s} {rate:10.0f} {dt:8.2f} {rate / base:7.2f}")
    return "\n".join(out)


if __name__ == "__main__":
    print(run())
