"""Known probe input of the AdaptiveController (section VI-B MIMO: the thesis's "pulsing of both
controls for both outputs"; the compensator alone drives both actuators along the rank-1 rigid-body
input matrix). The probe is a deterministic doublet/pulse train on one input at a time, added to the
compensator's u; the estimator and the identifier see the applied u; its start and stop are events;
it is part of the saved state; the compiled loop leaves it to the per-sample path."""

import copy

import numpy as np
import pytest

from equivsys import AdaptiveController
from equivsys.probe import probe_schedule, probe_value
from equivsys.scenarios import (
    ScenarioError,
    build_controller,
    load_scenario,
    run_scenario,
    validate,
)
from equivsys.scenarios.build import build_command, build_simulation, continuous_plant
from equivsys.sim import compiled
from equivsys.sim.plants import Plant
from equivsys.sim.signals import sample_times

DT = 0.05


def scenario(probe=None, drop=False, **sampling):
    d = copy.deepcopy(load_scenario("spacecraft-mimo").data)
    if drop:
        d.pop("probe")
    if probe is not None:
        d["probe"] = probe
    d["sampling"].update(sampling)
    return validate(d, "spacecraft-mimo (test)")


# -- schedule -------------------------------------------------------------------------------

def test_spec_03_3_5_doublets_alternate_between_inputs():
    """Section VI-B (both inputs pulsed): pulse i goes to input i mod m alone, +a then
    -a for pulse_s each, one every period_s, from start_s until until_s (excluded)."""
    s = probe_schedule({"amplitude": [0.1, 0.2], "pulse_s": 0.1, "period_s": 0.5,
                        "start_s": 0.2, "until_s": 1.5}, 2, 0.1)
    got = [probe_value(s, k) for k in range(17)]
    assert got[0] is None and got[1] is None  # before start_s
    on = np.array([g for g in got[2:15]])
    expect = np.zeros((13, 2))
    expect[0, 0], expect[1, 0] = 0.1, -0.1  # pulse 0: input 1
    expect[5, 1], expect[6, 1] = 0.2, -0.2  # pulse 1: input 2
    expect[10, 0], expect[11, 0] = 0.1, -0.1  # pulse 2: input 1 again
    assert np.array_equal(on, expect)
    assert got[15] is None and got[16] is None  # from until_s on


def test_spec_03_3_5_single_pulse_shape_and_never_ending_schedule():
    """The "pulse" shape is +a for pulse_s; without until_s the probe
    never stops; a zero amplitude means no probe."""
    s = probe_schedule({"amplitude": 0.3, "shape": "pulse", "pulse_s": 0.2, "period_s": 0.3},
                       1, 0.1)
    assert [float(probe_value(s, k)[0]) for k in range(6)] == [0.3, 0.3, 0.0, 0.3, 0.3, 0.0]
    assert probe_value(s, 10**6) is not None and s["until_k"] == -1
    assert probe_schedule({"amplitude": 0.0, "pulse_s": 0.2}, 2, 0.1) is None
    assert probe_schedule(None, 2, 0.1) is None


@pytest.mark.parametrize("probe, match", [
    ({"amplitude": -0.1}, r"probe\.amplitude: expected a number >= 0 or 2 numbers"),
    ({"amplitude": [0.1, 0.2, 0.3]}, r"probe\.amplitude: expected .* \(one per input\)"),
    ({"amplitude": "big"}, r"probe\.amplitude"),
    ({"amplitude": 0.1, "shape": "sine"}, r"probe\.shape: expected one of doublet, pulse"),
    ({"amplitude": 0.1, "pulse_s": 0.0}, r"probe\.pulse_s: expected a number > 0"),
    ({"amplitude": 0.1, "pulse_s": 0.01}, r"probe\.pulse_s: expected at least one sample"),
    ({"amplitude": 0.1, "pulse_s": 1.0, "period_s": 1.5},
     r"probe\.period_s: expected >= 2 s \(two pulse_s: a doublet\)"),
    ({"amplitude": 0.1, "shape": "pulse", "pulse_s": 1.0, "period_s": 0.5},
     r"probe\.period_s: expected >= 1 s \(pulse_s\)"),
    ({"amplitude": 0.1, "start_s": -1.0}, r"probe\.start_s: expected a number >= 0"),
    ({"amplitude": 0.1, "start_s": 5.0, "until_s": 5.0},
     r"probe\.until_s: expected a number > start_s = 5"),
    ({"amplitude": 0.1, "until_s": True}, r"probe\.until_s"),
    ({"amplitude": 0.1, "every": 2.0}, r"probe\.every: unknown key"),
    ([0.1], r"probe: expected a table"),
])
def test_spec_03_3_5_bad_probe_settings_name_the_key(probe, match):
    """Project standard: a bad probe setting is a ValueError naming ``probe.<key>`` and what
    was expected; set_probe leaves the controller untouched."""
    with pytest.raises(ValueError, match=match):
        probe_schedule(probe, 2, DT)
    ctl = build_controller(load_scenario("spacecraft-mimo"))
    before = copy.deepcopy(ctl.probe)
    with pytest.raises(ValueError, match=match):
        ctl.set_probe(probe)
    assert ctl.probe.keys() == before.keys()
    assert all(np.array_equal(ctl.probe[k], before[k]) for k in before)


def test_spec_03_3_5_scenario_errors_name_file_and_key():
    """Scenario files: the schema checks types and signs, the controller the rest; both errors
    name the file and the key. A probe needs an adaptive controller."""
    with pytest.raises(ScenarioError, match=r"probe\.amplitude"):
        scenario({"amplitude": -1.0})
    with pytest.raises(ScenarioError, match=r"probe\.shape"):
        scenario({"amplitude": 0.1, "shape": "square"})
    sc = scenario({"amplitude": 0.1, "pulse_s": 2.0, "period_s": 3.0})
    with pytest.raises(ScenarioError, match=r"spacecraft-mimo \(test\): probe\.period_s"):
        build_controller(sc)
    d = copy.deepcopy(load_scenario("spacecraft-mimo-exact").data)
    d["probe"] = {"amplitude": 0.1}
    with pytest.raises(ScenarioError, match=r"probe: only an adaptive controller"):
        run_scenario(validate(d, "fixed"))


# -- the controller --------------------------------------------------------------------------

def test_spec_03_3_5_identifier_and_estimator_see_the_applied_u():
    """The identifier and the Kalman estimator are given u = u_comp + probe (the probe is
    known to the controller), and step returns that u: a copy of the initial compensator and
    identifier, replayed on the same measurements with the returned u, matches the compensator
    control plus the probe at every sample and ends in the controller's own states."""
    sc = load_scenario("spacecraft-mimo")
    ctl = build_controller(sc)
    shadow_comp = copy.deepcopy(ctl.compensator)
    shadow_ident = copy.deepcopy(ctl.identifier)
    plant = Plant(continuous_plant(sc), DT)
    cmd = build_command(sc, sample_times(20.0, 150.0), 2)
    out, ys = [], []
    for k in range(500):
        y = plant.output()
        u = ctl.step(y, cmd[k])
        out.append(u.copy())
        ys.append(y)
        plant.step(u)
    assert ctl.compensator is not None and ctl.changes == 0  # no install within 25 s
    out = np.array(out)
    probe = np.array([probe_value(ctl.probe, k) for k in range(500)])
    assert np.abs(probe).max() == 0.07
    comp_u = []
    for k in range(500):
        comp_u.append(shadow_comp.control(cmd[k]))
        shadow_comp.update(ys[k], out[k])
        shadow_ident.update(ys[k], out[k])
    assert np.array_equal(out, np.array(comp_u) + probe)
    assert np.array_equal(shadow_comp.xh, ctl.compensator.xh)
    for a, b in zip(shadow_ident.snapshot(), ctl.identifier.snapshot(), strict=True):
        assert np.array_equal(a, b)


def test_spec_03_3_5_probe_start_and_stop_are_events_and_inputs_not_collinear():
    """Section VI-B MIMO: the shipped probe runs 0-95 s (events probe-start at 0, probe-stop
    at 95), the applied inputs are no longer collinear while it runs, and from 95 s on the
    control is the compensator's alone."""
    res = run_scenario(load_scenario("spacecraft-mimo"))
    ev = [(e["t"], e["kind"]) for e in res.events if e["kind"].startswith("probe")]
    assert ev == [(0.0, "probe-start"), (95.0, "probe-stop")]
    U = np.asarray(res.u)
    s = np.linalg.svd(U[:1000], compute_uv=False)
    assert s[1] > 1e-3 * s[0]
    base = run_scenario(scenario(drop=True))
    assert not np.array_equal(U[:1900], np.asarray(base.u)[:1900])


def test_set_probe_switches_on_and_off_with_events():
    """set_probe(None) on a running probe stops it at the next sample (probe-stop event)."""
    ctl = build_controller(scenario(drop=True))
    assert ctl.probe is None and ctl.probe_finished
    ctl.set_probe({"amplitude": 0.05, "pulse_s": 0.5, "period_s": 2.0})
    assert not ctl.probe_finished
    for _ in range(3):
        ctl.step([0.0, 0.0], [0.0, 0.0])
    ctl.set_probe(None)
    for _ in range(2):
        ctl.step([0.0, 0.0], [0.0, 0.0])
    assert [(e["kind"], e["k"]) for e in ctl.events] == [("probe-start", 0), ("probe-stop", 3)]
    assert ctl.probe_finished


def test_spec_03_3_5_probe_is_saved_and_resumed_bit_identically(tmp_path):
    """The probe schedule and its on/off flag are part of the controller's saved state: a run
    saved and reloaded while the probe acts, and one saved after it stopped, continue bit for
    bit (the checkpoint standard of tests/reliability)."""
    sc = load_scenario("spacecraft-mimo")
    cmd = build_command(sc, sample_times(20.0, 150.0), 2)

    def drive(stop=None, n=2100):
        plant = Plant(continuous_plant(sc), DT)
        ctl = build_controller(sc)
        us = []
        for k in range(n):
            if k == stop:
                ctl.save_state(tmp_path / "c")
                ctl = AdaptiveController.load_state(tmp_path / "c")
            u = ctl.step(plant.output(), cmd[k])
            us.append(u.copy())
            plant.step(u)
        return np.array(us), ctl

    ref, ref_ctl = drive()
    for stop in (7, 1234, 2000):
        got, ctl = drive(stop)
        assert np.array_equal(got, ref), stop
        assert ctl.events == ref_ctl.events
    saved = AdaptiveController.load_state(tmp_path / "c").state_dict()
    assert saved["probe"] is not None and saved["probe_done"] is True


def test_without_probe_state_and_record_are_unchanged(tmp_path):
    """Scenarios without a probe: no probe attributes in the saved state, and a zero amplitude
    gives the record of no [probe] table bit for bit (compiled path)."""
    ctl = build_controller(scenario(drop=True))
    ctl.save_state(tmp_path / "c")
    state = AdaptiveController.load_state(tmp_path / "c").state_dict()
    assert state["probe"] is None and not state["probe_on"]
    a = run_scenario(scenario(drop=True))
    b = run_scenario(scenario({"amplitude": 0.0}))
    for f in ("y", "u", "y_model"):
        assert np.array_equal(getattr(a.record, f), getattr(b.record, f), equal_nan=True)
    assert a.metrics == b.metrics


def test_compiled_loop_falls_back_while_the_probe_acts_and_resumes_after(monkeypatch):
    """sim.compiled.supported is False while a probe is still to come (the samples run through
    step()); within the same run() the loop switches to the compiled kernel at the sample
    after the probe's stop, and the result is bit-identical to the per-sample run."""
    sim = build_simulation(load_scenario("spacecraft-mimo"), 1)
    assert not compiled.supported(sim)
    starts = []
    real = compiled.advance

    def counting(s, k_stop):
        starts.append(s.k)
        return real(s, k_stop)

    monkeypatch.setattr(compiled, "advance", counting)
    sim.run()  # one call: the loop switches to the kernel itself once the probe stops
    monkeypatch.undo()
    assert starts and min(starts) == 1901  # probe-stop recorded at k = 1900
    ref = build_simulation(load_scenario("spacecraft-mimo"), 1)
    ref.compiled = False
    ref.run()
    for f in ("y", "u", "y_model", "y_lms"):
        assert np.array_equal(getattr(sim.record, f), getattr(ref.record, f), equal_nan=True)
    assert sim.controller.events == ref.controller.events
    assert compiled.supported(build_simulation(scenario(drop=True), 1))


def test_replacing_a_running_probe_with_a_later_one():
    """set_probe while a probe acts: the running one stops before the current sample (event),
    the new one starts at its own start_s; a schedule already over is finished at once."""
    ctl = build_controller(load_scenario("spacecraft-model-building"))
    ctl.set_probe({"amplitude": 0.1, "pulse_s": 0.05, "period_s": 0.1})
    for _ in range(3):
        ctl.step([0.0], [0.0])
    ctl.set_probe({"amplitude": 0.2, "pulse_s": 0.05, "period_s": 0.1, "start_s": 0.5})
    u = [ctl.step([0.0], [0.0]) for _ in range(10)]
    assert [(e["kind"], e["k"]) for e in ctl.events] == [
        ("probe-start", 0), ("probe-stop", 3), ("probe-start", 10)]
    assert ctl.events[1]["rule"] == "probe replaced"
    assert not ctl.probe_finished
    assert np.any(np.abs(u[-3:]) > 0.1)  # the new amplitude acts from k = 10
    ctl.set_probe({"amplitude": 0.1, "pulse_s": 0.05, "period_s": 0.1, "until_s": 0.2})
    assert ctl.probe_finished  # ended before the current sample: never acts
    assert ctl.events[-1]["kind"] == "probe-stop"
