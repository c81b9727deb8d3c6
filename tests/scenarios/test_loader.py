"""Scenario files: validation errors name the file, the key and what was expected."""

import tomllib
from pathlib import Path

import pytest

from equivsys.scenarios import ScenarioError, builtin_scenarios, load_scenario, validate


def base():
    return tomllib.loads((__import__("importlib.resources").resources.files("equivsys.scenarios")
                          / "first-order-demo.toml").read_text())


@pytest.mark.parametrize("name", builtin_scenarios())
def test_builtin_scenarios_validate(name):
    assert load_scenario(name).name == name


@pytest.mark.parametrize(
    "mutate, match",
    [
        (lambda d: d.pop("sampling"), r"sampling: required table"),
        (lambda d: d["sampling"].update(rate_hz=-5.0), r"sampling.rate_hz: expected a number > 0"),
        (lambda d: d["sampling"].update(rate_hz="fast"), r"sampling.rate_hz: expected a finite"),
        (lambda d: d["plant"].update(B=[[1.0], [2.0]]), r"plant.B: expected 1 rows"),
        (lambda d: d["plant"].update(A=[[1.0, 2.0], [3.0]]), r"plant.A: row 1"),
        (lambda d: d["identifier"].update(typo=1), r"identifier.typo: unknown key"),
        (lambda d: d.update(extra=1), r"extra: unknown key"),
        (lambda d: d["identifier"].update(regressor="measured"),
         r"identifier.regressor: expected one of"),
        (lambda d: d.update(evaluation={"at_s": [99.0]}), r"evaluation.at_s: time 99.0 is beyond"),
        (lambda d: d["sampling"].update(duration_s=1e9), r"exceeds the limit"),
    ],
)
def test_bad_scenarios(mutate, match):
    d = base()
    mutate(d)
    with pytest.raises(ScenarioError, match=match):
        validate(d, "bad.toml")


def test_file_errors_name_the_file(tmp_path):
    p = tmp_path / "broken.toml"
    p.write_text("name = 'x'\n[plant\n")
    with pytest.raises(ScenarioError, match="broken.toml: not valid TOML"):
        load_scenario(p)
    with pytest.raises(ScenarioError, match="unknown scenario"):
        load_scenario("no-such-scenario")


def test_diverging_run_is_reported_not_raised():
    """A filter that blows up yields a run with diverged_at_s and no e_p afterwards."""
    from equivsys.scenarios import run_scenario

    d = base()
    d["identifier"]["mu"] = 50.0
    res = run_scenario(validate(d, "diverging.toml"))
    assert res.metrics["diverged_at_s"] is not None
    assert res.metrics["ep_alpha_final"] is None


def test_fault_time_beyond_the_run_names_the_key():
    d = tomllib.loads((__import__("importlib.resources").resources.files("equivsys.scenarios")
                       / "dutch-roll-bias.toml").read_text())
    d["faults"] = [{"t": 1e4, "B_scale": 0.5}]
    with pytest.raises(ScenarioError, match=r"faults\[0\].t: time 10000.0 is beyond the run"):
        validate(d, "bad.toml")


@pytest.mark.parametrize(
    "mutate, match",
    [
        (lambda d: d["command"].pop("y_amp"), r"command: a pulse command needs y_amp"),
        (lambda d: d["plant"].update(H=[[2.0, 0.0, 1.0]]), r"plant.H: expected 2 columns"),
        (lambda d: d["sensor"].update(bias="high"), r"sensor.bias: expected a finite number"),
        (lambda d: d.update(faults=[{"B_scale": 0.5}]), r"faults\[0\].t: required key"),
    ],
)
def test_bad_closed_loop_scenarios(mutate, match):
    d = tomllib.loads((__import__("importlib.resources").resources.files("equivsys.scenarios")
                       / "dutch-roll-bias.toml").read_text())
    mutate(d)
    with pytest.raises(ScenarioError, match=match):
        validate(d, "bad.toml")


def test_an_integer_beyond_the_float_range_names_the_key(tmp_path):
    """Found by an attacker: an integer literal of 400 digits for a numeric key raised a raw
    OverflowError (math.isfinite), and one of 5000 digits Python's digit-limit ValueError,
    neither naming the file or the key."""
    import copy

    from equivsys.scenarios import validate

    d = copy.deepcopy(load_scenario("spacecraft-mimo").data)
    d["compensator"]["rho_regulator"] = 10 ** 400
    with pytest.raises(ScenarioError, match=r"big: compensator\.rho_regulator: expected a "
                                            r"finite number, got an integer of 401 digits"):
        validate(d, "big")
    text = (Path(__file__).parents[2] / "src" / "equivsys" / "scenarios"
            / "first-order-demo.toml").read_text()
    p = tmp_path / "digits.toml"
    p.write_text(text.replace("seed = ", "seed = " + "9" * 5000 + " # ", 1))
    with pytest.raises(ScenarioError, match=r"digits\.toml: not a scenario"):
        load_scenario(p)
