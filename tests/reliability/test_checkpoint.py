"""Checkpoint/resume of a running controller (issue 9 item 4): save at any sample, load,
continue -- the outputs are bit-identical to an uninterrupted run. Damaged files and files
from a newer format are refused."""

import json

import numpy as np
import pytest

from equivsys import AdaptiveController
from equivsys.scenarios import load_scenario
from equivsys.scenarios.closed_loop import build_command, continuous_plant
from equivsys.sim.plants import Fault, Plant
from equivsys.sim.signals import sample_times
from equivsys.state import FORMAT_VERSION, StateFileError


def drive(name, stop=None, tmp=None, horizon=2000):
    """Plant + controller loop; optionally checkpoint at `stop`, reload and continue."""
    sc = load_scenario(name)
    d = sc.data
    dt = 1.0 / d["sampling"]["rate_hz"]
    t = sample_times(d["sampling"]["rate_hz"], d["sampling"]["duration_s"])[:horizon]
    plant = Plant(continuous_plant(sc), dt, faults=[Fault(t=f["t"], B_scale=f.get("B_scale"))
                                                    for f in d.get("faults", [])])
    cmd = build_command(sc, t, plant.r)
    ctl = AdaptiveController.from_config(sc)
    us = []
    for k in range(t.size):
        if k == stop:
            ctl.save_state(tmp / "ctl")
            ctl = AdaptiveController.load_state(tmp / "ctl")
        y = plant.output()
        u = ctl.step(y, cmd[k])
        us.append(u.copy())
        plant.step(u)
    return np.array(us), ctl


@pytest.mark.parametrize("name, horizon", [("helicopter-failure", 1800),
                                           ("spacecraft-model-building", 1200),
                                           ("dutch-roll-oscillation-classified", 2200)])
def test_resume_is_bit_identical_at_random_stop_points(tmp_path, name, horizon):
    ref, ref_ctl = drive(name, horizon=horizon)
    rng = np.random.default_rng(7)
    stops = sorted(rng.choice(np.arange(1, horizon), size=4, replace=False))
    for stop in stops:
        got, ctl = drive(name, stop=int(stop), tmp=tmp_path, horizon=horizon)
        assert np.array_equal(got, ref), (name, stop)
        assert [e["kind"] for e in ctl.events] == [e["kind"] for e in ref_ctl.events]


def test_damaged_and_newer_files_are_refused(tmp_path):
    ctl = AdaptiveController.from_config(load_scenario("helicopter-failure"))
    ctl.save_state(tmp_path / "c")
    doc = json.loads((tmp_path / "c.json").read_text())
    doc["version"] = FORMAT_VERSION + 1
    (tmp_path / "new.json").write_text(json.dumps(doc))
    (tmp_path / "new.npz").write_bytes((tmp_path / "c.npz").read_bytes())
    with pytest.raises(StateFileError, match="newer"):
        AdaptiveController.load_state(tmp_path / "new")
    (tmp_path / "bad.json").write_text("{not json")
    with pytest.raises(StateFileError, match="damaged"):
        AdaptiveController.load_state(tmp_path / "bad")
    (tmp_path / "c.npz").write_bytes(b"garbage")
    with pytest.raises(StateFileError, match="damaged or missing arrays"):
        AdaptiveController.load_state(tmp_path / "c")


def test_state_file_cannot_name_arbitrary_classes(tmp_path):
    ctl = AdaptiveController.from_config(load_scenario("helicopter-failure"))
    ctl.save_state(tmp_path / "c")
    doc = json.loads((tmp_path / "c.json").read_text())
    doc["body"]["__object__"] = "os.system"
    (tmp_path / "c.json").write_text(json.dumps(doc))
    with pytest.raises(StateFileError, match="not allowed"):
        AdaptiveController.load_state(tmp_path / "c")
