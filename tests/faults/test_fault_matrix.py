"""Fault matrix: see tests/faults/matrix.py and docs/faults.md."""

import copy
from pathlib import Path

import numpy as np
import pytest

from equivsys.scenarios import load_scenario, validate
from equivsys.scenarios.build import build_simulation
from equivsys.scenarios.closed_loop import finish_closed_loop

from .matrix import FAULTS, HORIZON_S, OUTCOMES, SCENARIOS, markdown, protection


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
