"""Fault matrix and noise sweep: see tests/faults/matrix.py and docs/faults.md."""

import copy
from pathlib import Path

import numpy as np
import pytest

from equivsys.scenarios import load_scenario, validate
from equivsys.scenarios.build import build_simulation
from equivsys.scenarios.closed_loop import finish_closed_loop
from equivsys.scenarios.verdict import divergence

from .matrix import (
    FAULTS,
    HORIZON_S,
    NOISE_DIVERGED,
    NOISE_DIVERGED_WHY,
    NOISE_FRACTIONS,
    NOISE_SIGMA_C,
    OUTCOMES,
    SCENARIOS,
    markdown,
    noise_data,
    noise_run,
    protection,
    verdict_kind,
)


class Inspect:
    """Wraps the controller; after every sample checks that no NaN/inf entered its state."""

    def __init__(self, ctl):
        self.ctl = ctl

    merit = property(lambda self: self.ctl.merit)
    y_pred = property(lambda self: self.ctl.y_pred)
    last_prediction = property(lambda self: self.ctl.last_prediction)
    stopped = property(lambda self: self.ctl.stopped)

    def step(self, y, y_com):
        u = self.ctl.step(y, y_com)
        f = self.ctl.identifier
        state = [np.ravel(f.alpha), np.ravel(f.beta), self.ctl.compensator.xh, u]
        assert all(np.all(np.isfinite(s)) for s in state), f"non-finite state at k={self.ctl.k}"
        return u


@pytest.mark.parametrize("fault", list(FAULTS))
@pytest.mark.parametrize("name", SCENARIOS)
def test_fault_matrix(name, fault):
    over, required, _ = FAULTS[fault]
    d = copy.deepcopy(load_scenario(name).data)
    d["sampling"]["duration_s"] = HORIZON_S
    d["merit"] = {k: v for k, v in d.get("merit", {}).items() if k != "windows"}
    d.setdefault("supervisor", {}).update(protection(d))
    if fault == "actuator saturation":
        d["supervisor"]["u_limit"] = 0.2
    for key, value in over.items():
        d[key] = d.get(key, []) + copy.deepcopy(value)
    sc = validate(d, f"{name}+{fault}")
    sim = build_simulation(sc, 1)
    sim.controller = Inspect(sim.controller)
    sim.run()
    sim.controller = sim.controller.ctl
    rec, ctl, metrics = finish_closed_loop(sc, sim)
    kinds = {e["kind"] for e in ctl.events}
    assert sim.done
    if "loss-of-control" in kinds:
        assert metrics["ended_early_at_s"] is not None  # ended cleanly, with an event
    else:
        assert rec.t.size == int(HORIZON_S * 20)
    outcome = "loss of control" if metrics["ended_early_at_s"] is not None else "finished"
    assert outcome == OUTCOMES[(name, fault)]
    if required:
        assert kinds & required, (kinds, required)
    if fault == "sensor dropout":
        assert ctl.skipped == int(round(5.0 * 20))
    assert np.all(np.isfinite(rec.u))


def test_docs_faults_md_is_current():
    path = Path(__file__).resolve().parents[2] / "docs" / "faults.md"
    assert path.read_text() == markdown(), "regenerate: python -m tests.faults.matrix"


# -- the noise sweep (docs/faults.md, "Noise sweep") -------------------------------------------
#: The seeds run here (the full sweep, seeds 1 to 5, is research/noise_sweep.py, which pins
#: NOISE_SIGMA_C): seed 3 is that of finding 1.
TEST_SEEDS = (1, 3)


@pytest.mark.parametrize("fraction", NOISE_FRACTIONS)
@pytest.mark.parametrize("name", SCENARIOS)
def test_noise_sweep(name, fraction):
    """White sensor noise at 0.04 %, 0.4 % and 4 % of y_amp over the whole scenario: the
    record does not diverge (a loss-of-control event, max |y| above y_limit, or RMS(y_com - y)
    of each of the last two decision intervals above twice the one before and above the
    command's: the one
    verdict, equivsys.scenarios.verdict.divergence, with the controller's y_limit or, where
    that is infinite, 10 y_amp), except the cells pinned in NOISE_DIVERGED; the summary's
    closed_loop_stable and divergence are that verdict recomputed from the record (so a
    diverged record is never reported stable); and sigma_c is the pinned one. The pinned
    cells carry the kind of the verdict's reason, and their scenario the explanation."""
    for seed in TEST_SEEDS:
        r = noise_run(name, fraction, seed)
        assert r["diverged"] == r["recomputed"], (name, fraction, seed)
        assert r["closed_loop_stable"] == (r["recomputed"] is None), (name, fraction, seed)
        pinned = NOISE_DIVERGED.get((name, fraction, seed))
        assert verdict_kind(r["diverged"]) == pinned, (name, fraction, seed, r["diverged"])
        if pinned is not None:
            assert name in NOISE_DIVERGED_WHY, name
        assert r["sigma_c"] == pytest.approx(NOISE_SIGMA_C[(name, fraction, seed)],
                                             rel=1e-9, abs=1e-12)


def test_finding_1_noisy_model_building_stays_bounded():
    """Finding 1: spacecraft-model-building with [sensor] noise_std = 0.002 (0.4 % of y_amp),
    seed 3, reached max |y| = 1.1e17 (the add-mode at t = 50 s installed a compensator whose
    loop with the true plant has spectral radius 1.043; later add-modes installed blocks with
    Gamma exactly 0) and still reported closed_loop_stable = true. Now every model update that
    would make things worse is refused or undone: the output stays within twice the command's
    peak-to-peak range, the tracking error does not grow, and no installed block has Gamma 0."""
    d = noise_data("spacecraft-model-building", 0.0)
    d["sensor"] = {**d.get("sensor", {}), "noise_std": 0.002}
    sc = validate(d, "finding-1")
    sim = build_simulation(sc, 3)
    sim.run()
    rec, ctl, metrics = finish_closed_loop(sc, sim)
    y_amp = d["command"]["y_amp"]
    window = int(round(d["supervisor"]["decision_interval_s"] * d["sampling"]["rate_hz"]))
    # the one verdict, with a y_limit of 4 y_amp (tighter than the default 10 y_amp)
    assert divergence(rec.y, rec.y_com, rec.events, 4 * y_amp, window) is None
    assert float(np.max(np.abs(rec.y))) < 4 * y_amp
    assert metrics["closed_loop_stable"]
    for block in ctl.model.blocks:
        assert np.max(np.abs(block.Gamma)) > 0.0
