"""Checkpoint/resume of a running controller: save at any sample, load,
continue -- the outputs are bit-identical to an uninterrupted run. Damaged files and files
from a newer format are refused."""


import numpy as np
import pytest

from equivsys import AdaptiveController
from equivsys.scenarios import build_controller, load_scenario
from equivsys.scenarios.build import build_command, continuous_plant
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
    ctl = build_controller(sc)
    us = []
    for k in range(t.size):
        if k == stop:
            ctl.save_state(tmp / "ctl.state")
            ctl = AdaptiveController.load_state(tmp / "ctl.state")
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


def _rewrite_header(src, dst, edit, fix_digest=False):
    """Copy the state file ``src`` to ``dst`` with its JSON header edited by ``edit``."""
    from ._statefile import rewrite

    rewrite(src, dst, edit_header=edit, fix_digest=fix_digest)


def test_damaged_and_newer_files_are_refused(tmp_path):
    ctl = build_controller(load_scenario("helicopter-failure"))
    ctl.save_state(tmp_path / "c")
    _rewrite_header(tmp_path / "c", tmp_path / "new", lambda h: h.update(
        version=FORMAT_VERSION + 1))
    with pytest.raises(StateFileError, match="newer"):
        AdaptiveController.load_state(tmp_path / "new")
    (tmp_path / "bad").write_bytes(b"{not a state file")
    with pytest.raises(StateFileError, match="damaged"):
        AdaptiveController.load_state(tmp_path / "bad")
    data = (tmp_path / "c").read_bytes()
    (tmp_path / "cut").write_bytes(data[: len(data) // 2])
    with pytest.raises(StateFileError, match="damaged"):
        AdaptiveController.load_state(tmp_path / "cut")


def test_state_file_cannot_name_arbitrary_classes(tmp_path):
    ctl = build_controller(load_scenario("helicopter-failure"))
    ctl.save_state(tmp_path / "c")

    def edit(h):
        h["body"]["kind"] = "os.system"

    _rewrite_header(tmp_path / "c", tmp_path / "evil", edit, fix_digest=True)
    with pytest.raises(StateFileError, match="os.system"):
        AdaptiveController.load_state(tmp_path / "evil")


RESUME_SCENARIOS = [n for n in __import__("equivsys.scenarios", fromlist=["x"]).builtin_scenarios()
                    if load_scenario(n).data["kind"] == "closed-loop"]


@pytest.mark.parametrize("name", RESUME_SCENARIOS)
def test_run_checkpoint_resume_bit_identical(tmp_path, name):
    """A run stopped at 20 random samples and resumed gives the uninterrupted record
    exactly (the checkpoint holds plant, sensor, generators, controller and the partial
    record), for every closed-loop built-in scenario. Short horizons (40 s); the supervisors'
    waits are shortened so that a change happens within them."""
    from equivsys.scenarios import RunInterrupted, resume_run, run_scenario

    d = load_scenario(name).data
    d = {**d, "sampling": {**d["sampling"], "duration_s": 40.0}}
    faults = [f for f in d.get("faults", []) if f["t"] < 40.0]
    d = {k: v for k, v in d.items() if k != "faults"} | ({"faults": faults} if faults else {})
    d["merit"] = {k: v for k, v in d.get("merit", {}).items() if k != "windows"}
    if "supervisor" in d:
        d["supervisor"] = {**d["supervisor"], "wait_s": min(d["supervisor"].get("wait_s", 50),
                                                              20.0),
                           "failure_at_s": min(d["supervisor"].get("failure_at_s", -1), 10.0)}
    from equivsys.scenarios import validate

    sc = validate(d, name)
    ref = run_scenario(sc)
    rng = np.random.default_rng(11)
    for stop in rng.choice(np.arange(1, ref.t.size), size=20, replace=False):
        folder = tmp_path / f"{name}-{stop}"
        with pytest.raises(RunInterrupted):
            run_scenario(sc, checkpoint_dir=folder, stop_at=int(stop))
        res = resume_run(folder)
        for field in ("y", "y_plant", "u", "y_model"):
            assert np.array_equal(getattr(res.record, field), getattr(ref.record, field),
                                  equal_nan=True), (stop, field)
        assert res.metrics == ref.metrics
        assert [e["kind"] for e in res.events] == [e["kind"] for e in ref.events]


def test_cli_resume(tmp_path, capsys):
    from equivsys.cli import main
    from equivsys.scenarios import RunInterrupted, run_scenario

    folder = tmp_path / "run"
    with pytest.raises(RunInterrupted):
        run_scenario(load_scenario("dutch-roll-bias"), checkpoint_dir=folder, stop_at=777)
    assert main(["run", "--resume", str(folder)]) == 0
    assert (folder / "timeseries.csv").is_file() and not (folder / "checkpoint.state").exists()
    ref = tmp_path / "ref"
    assert main(["run", "dutch-roll-bias", "--out", str(ref)]) == 0
    assert (ref / "timeseries.csv").read_bytes() == (folder / "timeseries.csv").read_bytes()
    assert main(["run", "--resume", str(tmp_path / "nothing")]) == 2


def test_ctrl_c_leaves_a_checkpoint(tmp_path):
    """Ctrl-C during a run with a checkpoint folder saves the state; resuming completes it."""
    from equivsys.scenarios import RunInterrupted, resume_run, run_scenario

    sc = load_scenario("dutch-roll-bias")

    def interrupt(k, n):
        if k > 900:
            raise KeyboardInterrupt

    with pytest.raises(RunInterrupted) as info:
        run_scenario(sc, progress=interrupt, checkpoint_dir=tmp_path, checkpoint_every=3600.0)
    assert 900 < info.value.k < 1000
    res = resume_run(tmp_path)
    assert np.array_equal(res.record.u, run_scenario(sc).record.u)


def test_resume_during_a_probation_is_bit_identical(tmp_path):
    """The probation after an install (equivsys.controller.probation) lives partly in the
    compiled step's arrays (its loss test, its end, its tightened limits): a checkpoint taken
    while it runs resumes it exactly. spacecraft-model-building adds a mode at 50 s (sample
    1000); samples 1010 and 1190 lie inside its probation."""
    from equivsys.controller.probation import probation_span

    horizon = 1400
    ref, ref_ctl = drive("spacecraft-model-building", horizon=horizon)
    adds = [e for e in ref_ctl.events if e["kind"] == "add-mode"]
    assert adds and adds[0]["t"] == pytest.approx(50.0)
    span = probation_span(ref_ctl.cfg)
    for stop in (1010, 1190):
        assert 0 < stop * ref_ctl.dt - adds[0]["t"] < span
        got, ctl = drive("spacecraft-model-building", stop=stop, tmp=tmp_path, horizon=horizon)
        assert np.array_equal(got, ref), stop
        assert [e["kind"] for e in ctl.events] == [e["kind"] for e in ref_ctl.events]
        assert ctl.limits == ref_ctl.limits
