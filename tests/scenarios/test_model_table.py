"""Scenario files: a [model] table names the nominal model apart from the true [plant], and
sampling.duration_s is needed only to simulate."""

import copy

import numpy as np
import pytest

from equivsys import AdaptiveController
from equivsys.scenarios import ScenarioError, build_controller, load_scenario, validate
from equivsys.scenarios.build import build_simulation, continuous_plant, nominal_model
from equivsys.scenarios.runner import run_scenario
from equivsys.systems import modal_plant

OSC = load_scenario("oscillator-gain-loss").data


def variant(**changes):
    d = copy.deepcopy(OSC)
    for key, value in changes.items():
        if value is None:
            d.pop(key, None)
        else:
            d[key] = value
    return d


def test_the_model_table_builds_the_for_model_controller():
    ctl = build_controller(load_scenario("oscillator-gain-loss"))
    # the sigma_c goal is calibrated on the scenario's own command (eq 6.13 pulse, 400 s)
    t = np.arange(8000) * 0.05
    cmd = np.where(np.sin(0.25 * t) > 0.707, 1.0, np.where(np.sin(0.25 * t) < -0.707, -1.0, 0.0))
    ref = AdaptiveController.for_model(modal_plant(OSC["model"]["modes"]), 0.05, y_amp=1.0,
                                       command=cmd)
    for name in ("Phi", "Gamma", "H", "K", "C", "F"):
        np.testing.assert_array_equal(getattr(ctl.compensator, name),
                                      getattr(ref.compensator, name), err_msg=name)
    assert ctl.cfg == ref.cfg and ctl.update_kind == "gamma"
    assert ctl.cfg.protect  # not a thesis scenario: the protective rules stay on


def test_the_model_and_the_plant_are_separate():
    d = variant(plant={"modes": [{"omega": 2.5, "zeta": 0.1, "b": 3.0, "h": 1.0}]})
    sc = validate(d, "sep.toml")
    assert nominal_model(sc).poles().round(4).tolist() == [-0.04 + 1.9996j, -0.04 - 1.9996j]
    np.testing.assert_allclose(np.abs(continuous_plant(sc).poles()), [2.5, 2.5])
    sim = build_simulation(sc, 1)
    # the controller is the one built for the model, whatever the plant
    np.testing.assert_array_equal(sim.controller.compensator.K,
                                  build_controller(load_scenario("oscillator-gain-loss"))
                                  .compensator.K)


def test_model_options_and_overrides_reach_the_controller():
    d = variant(model=OSC["model"] | {"identifier": "imlms", "mu": 0.01},
                supervisor={"wait_s": 12.0},
                design={"rho_filter": 10.0, "rho_regulator": 2.0})
    ctl = build_controller(validate(d, "opt.toml"))
    assert ctl.update_kind == "increment" and ctl.cfg.logic == "model-building"
    assert ctl.cfg.wait_s == 12.0 and ctl.rho == 2.0
    np.testing.assert_allclose(ctl.identifier.mu_beta, 0.01)


def test_a_controller_needs_no_duration_and_no_plant():
    d = variant(plant=None, faults=None, sensor=None)
    d["sampling"] = {"rate_hz": 20.0}
    sc = validate(d, "rig.toml")
    assert build_controller(sc).compensator.n == 2
    with pytest.raises(ScenarioError, match=r"^rig.toml: sampling.duration_s: required to "
                                            r"simulate"):
        run_scenario(sc)
    d["sampling"]["duration_s"] = 10.0
    with pytest.raises(ScenarioError, match=r"^rig.toml: plant: required to simulate"):
        run_scenario(validate(d, "rig.toml"))


def test_a_thesis_scenario_builds_its_controller_without_a_duration():
    d = copy.deepcopy(load_scenario("helicopter-failure").data)
    del d["sampling"]["duration_s"]
    d.pop("faults")
    ctl = build_controller(validate(d, "heli.toml"))
    assert ctl.compensator.n == 2
    with pytest.raises(ScenarioError, match="sampling.duration_s: required to simulate"):
        build_simulation(validate(d, "heli.toml"), 1)
    d = copy.deepcopy(load_scenario("first-order-demo").data)
    del d["sampling"]["duration_s"]
    with pytest.raises(ScenarioError, match="sampling.duration_s: required to simulate"):
        run_scenario(validate(d, "demo.toml"))


@pytest.mark.parametrize("changes, msg", [
    ({"plant": None, "model": None}, r"plant: required table is missing"),
    ({"model": None, "supervisor": {"wait_s": 5.0}}, r"supervisor.logic: required key is "
                                                     r"missing \(without a \[model\]\)"),
    ({"adaptive": {"update": "gamma"}}, r"adaptive: not used with \[model\]"),
    ({"compensator": {"source": "design"}}, r"compensator: not used with \[model\]"),
    ({"identifier": {"type": "lms"}}, r"identifier: not used with \[model\]"),
    ({"kind": "identification"}, r"model: the nominal model of an adaptive controller; only "
                                 r"in a closed-loop scenario"),
    ({"model": {"A": [[0.0]], "B": [[1.0, 1.0]], "H": [[1.0]]}},
     r"model: has 2 inputs and 1 outputs, the plant 1 and 1"),
    ({"model": {"A": [[0.0, 1.0]], "B": [[1.0]], "H": [[1.0]]}},
     r"model.A: expected a square matrix"),
    ({"model": {"modes": OSC["model"]["modes"], "A": [[0.0]]}},
     r"model: give either A, B, H or modes"),
    ({"model": {"known": [1]}}, r"model.known: unknown key"),
    ({"model": OSC["model"] | {"identifier": "rls"}}, r"model.identifier: expected one of"),
])
def test_bad_model_tables_are_refused_by_name(changes, msg):
    with pytest.raises(ScenarioError, match="^bad.toml: " + msg):
        validate(variant(**changes), "bad.toml")


@pytest.mark.parametrize("model, msg", [
    (OSC["model"] | {"known_modes": [2]}, r"^bad.toml: model.known_modes: mode 2 does not "
                                          r"exist"),
    ({"A": [[-1.0]], "B": [[0.0]], "H": [[1.0]]}, r"^bad.toml: model: its gain is 0"),
])
def test_a_model_that_cannot_be_built_names_the_key(model, msg):
    with pytest.raises(ScenarioError, match=msg):
        build_controller(validate(variant(model=model), "bad.toml"))


def test_the_oscillator_scenario_runs_and_its_verdict_is_stable():
    res = run_scenario(load_scenario("oscillator-gain-loss"))
    m = res.metrics
    assert m["closed_loop_stable"] and m["changes"] >= 1
    assert m["rms_sensor_error_300_400s"] <= 1.5 * m["rms_sensor_error_100_200s"]
    assert [e["kind"] for e in res.events][:2] == ["fault", "update-model"]
