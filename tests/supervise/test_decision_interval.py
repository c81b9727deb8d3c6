"""The supervisor's decision interval is a whole number of samples (section V-E: the logic of
figures V-3 and V-4 runs at decision instants of the sampled loop).

A found defect: ``decision_interval_s = 1e-9`` (far below the sample period) was accepted and
silently became one decision per sample. The interval is rounded to whole samples of the
controller's period; one that rounds to no sample is now refused where the period is known --
the scenario builder and ``AdaptiveController.for_model`` -- naming
``supervisor.decision_interval_s``; 0 keeps its documented meaning (every sample). A negative,
non-finite or non-numeric interval is refused by :class:`SupervisorConfig` itself.
"""

import math

import pytest

from equivsys import AdaptiveController
from equivsys.scenarios import ScenarioError, build, load_scenario, validate
from equivsys.supervise.config import SupervisorConfig
from equivsys.systems import modal_plant

OSC = modal_plant([{"omega": 2.0, "zeta": 0.02, "b": 4.0, "h": 1.0}])


def scenario_with(interval):
    d = dict(load_scenario("helicopter-failure").data)
    d["supervisor"] = dict(d["supervisor"], decision_interval_s=interval)
    return validate(d, "heli.toml")


def rate(sc):
    return sc.data["sampling"]["rate_hz"]


@pytest.mark.parametrize("fraction", [1e-9 / 0.05, 0.4, 0.5])
def test_builder_refuses_an_interval_that_rounds_to_no_sample(fraction):
    sc = scenario_with(fraction / rate(scenario_with(1.0)))
    with pytest.raises(ScenarioError, match=r"^heli\.toml: supervisor\.decision_interval_s: "
                                            r"expected at least one sample period"):
        build.build_controller(sc)


@pytest.mark.parametrize("fraction, ticks", [(0.0, 1), (0.6, 1), (1.0, 1), (2.4, 2), (20.0, 20)])
def test_builder_rounds_the_interval_to_whole_samples(fraction, ticks):
    dt = 1.0 / rate(scenario_with(1.0))
    sup = build.build_supervisor(scenario_with(fraction * dt))
    assert sup.decision_ticks(dt) == ticks


def test_for_model_refuses_an_interval_below_one_sample():
    dt = 0.05
    with pytest.raises(ValueError, match=r"^supervisor\.decision_interval_s: expected at least "
                                         r"one sample period \(0\.05 s"):
        AdaptiveController.for_model(OSC, dt, y_amp=1.0, supervisor={"decision_interval_s": 1e-9})
    ctl = AdaptiveController.for_model(OSC, dt, y_amp=1.0,
                                       supervisor={"decision_interval_s": dt})
    assert ctl.cfg.decision_ticks(dt) == 1


def test_a_model_scenario_names_the_file():
    d = dict(load_scenario("oscillator-gain-loss").data)
    d["supervisor"] = dict(d.get("supervisor", {}), decision_interval_s=1e-9)
    with pytest.raises(ScenarioError, match=r"^osc\.toml: supervisor\.decision_interval_s: "):
        build.build_controller(validate(d, "osc.toml"))


@pytest.mark.parametrize("value, match", [
    (-1.0, "expected a finite time >= 0"), (math.nan, "expected a number, got nan"),
    (math.inf, "expected a finite time >= 0"), (True, "expected a number"),
    ("1", "expected a number")])
def test_config_refuses_a_bad_interval(value, match):
    with pytest.raises((TypeError, ValueError),
                       match=rf"^supervisor\.decision_interval_s: {match}"):
        SupervisorConfig(decision_interval_s=value)


def test_decision_ticks_refuses_a_bad_period():
    with pytest.raises(ValueError, match=r"^dt: expected a positive sample period"):
        SupervisorConfig().decision_ticks(0.0)


def test_a_directly_built_controller_refuses_a_decision_interval_below_a_sample():
    """Found by an attacker: AdaptiveController(...) built directly (not from a scenario or
    for_model) clamped a decision interval of 1e-9 s to every sample, and one of 1e18 s raised
    an OverflowError naming nothing; both are refused by name, like the other paths."""
    import dataclasses

    from equivsys.controller import AdaptiveController
    from equivsys.scenarios import build_controller, load_scenario

    b = build_controller(load_scenario("spacecraft-model-building"))
    for bad, match in ((1e-9, "at least one sample period"), (1e18, "at most")):
        cfg = dataclasses.replace(b.cfg, decision_interval_s=bad)
        with pytest.raises(ValueError, match=rf"supervisor\.decision_interval_s: expected {match}"):
            AdaptiveController(b.model, b.compensator, b.identifier, cfg, b.design, b.dt, 0.5,
                               update=b.update_kind, numerator=b.numerator,
                               imlms_options=b.imlms_options)
