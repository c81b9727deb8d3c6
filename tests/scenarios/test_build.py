"""The builders of equivsys.scenarios.build and the defaults they read from the schema."""

import dataclasses
import tomllib
from importlib import resources

import numpy as np
import pytest

from equivsys.identify import IMLMS, LMS
from equivsys.scenarios import ScenarioError, build, load_scenario, validate
from equivsys.scenarios.loader import _validate_key, option
from equivsys.scenarios.schema import SCHEMA, Key, Table
from equivsys.supervise.config import SupervisorConfig


def _keys():
    for name, spec in SCHEMA.items():
        if isinstance(spec, Table):
            for k, v in spec.keys.items():
                yield f"{name}.{k}", spec, v
        else:
            yield name, None, spec


@pytest.mark.parametrize("path, table, key", list(_keys()), ids=[p for p, *_ in _keys()])
def test_every_default_is_a_valid_value(path, table, key):
    if key.default is None:
        return
    assert not key.required, f"{path}: a required key needs no default"
    _validate_key(key.default, key, path, "schema")  # raises if the default breaks its own rule


@pytest.mark.parametrize("table", ["supervisor", "probe"])
def test_supervisor_and_probe_defaults_live_with_their_owner(table):
    """Not repeated in the schema: SupervisorConfig and probe_schedule hold them."""
    spec = SCHEMA[table]
    assert spec.defaults_in
    assert all(k.default is None for k in spec.keys.values())


def test_supervisor_keys_are_the_config_fields():
    assert set(SCHEMA["supervisor"].keys) <= {f.name for f in dataclasses.fields(SupervisorConfig)}


def _demo(**tables):
    d = tomllib.loads((resources.files("equivsys.scenarios") / "first-order-demo.toml")
                      .read_text())
    for t, kv in tables.items():
        d.setdefault(t, {}).update(kv)
    return validate(d, "demo.toml")


def test_option_returns_the_file_value_else_the_schema_default():
    sc = _demo()
    assert option(sc, "identifier", "n") == 1                 # in the file
    assert option(sc, "identifier", "y_scale") == 1.0         # schema default
    assert option(sc, "integration", "substeps") == 1         # table absent: default
    assert option(sc, "sensor", "omega") == SCHEMA["sensor"].keys["omega"].default
    assert option(sc, "compensator", "model_modes") is None   # no default
    with pytest.raises(KeyError, match="identifier.typo"):
        option(sc, "identifier", "typo")
    with pytest.raises(KeyError, match="a table"):
        option(sc, "identifier")


def test_a_schema_default_changes_what_the_builders_build(monkeypatch):
    """The builders have no defaults of their own: they read the schema's."""
    key = SCHEMA["identifier"].keys["mu"]
    monkeypatch.setitem(SCHEMA["identifier"].keys, "mu", dataclasses.replace(key, default=0.25))
    d = tomllib.loads((resources.files("equivsys.scenarios") / "first-order-demo.toml")
                      .read_text())
    del d["identifier"]["mu"]
    f = build.build_identifier(validate(d, "demo.toml"))
    assert float(np.ravel(f.mu_alpha)[0]) == 0.25


def test_one_options_function_serves_both_identifiers():
    sc = load_scenario("spacecraft-model-building")
    common = build.identifier_options(sc)
    f = build.build_adaptive_identifier(sc)
    assert isinstance(f, IMLMS)
    assert (f.regressor, f.normalization) == (common["regressor"], common["normalization"])
    g = build.build_identifier(_demo(identifier={"regressor": "output-error"}))
    assert isinstance(g, LMS) and g.regressor == "output-error"


def test_imlms_identification_defaults_p():
    sc = load_scenario("imlms-demo")
    d = dict(sc.data)
    d["identifier"] = {k: v for k, v in d["identifier"].items() if k not in ("p", "n_beta")}
    f = build.build_identifier(validate(d, "imlms.toml"))
    assert f.p == SCHEMA["identifier"].keys["p"].default


@pytest.mark.parametrize("mutate, match", [
    (lambda d: d["identifier"].update(type="imlms"), r"bad.toml: identifier.known_modes"),
    (lambda d: d["identifier"].update(n=3, alpha0=[0.5]), r"bad.toml: identifier: "),
    (lambda d: d.pop("identifier"), r"bad.toml: identifier: required"),
])
def test_identifier_errors_name_the_file_and_key(mutate, match):
    d = tomllib.loads((resources.files("equivsys.scenarios") / "first-order-demo.toml")
                      .read_text())
    mutate(d)
    d["kind"] = "closed-loop"  # keeps validate from requiring the identifier table
    with pytest.raises(ScenarioError, match=match):
        build.build_identifier(validate(d, "bad.toml"))


def test_controller_errors_name_the_file_and_key():
    d = dict(load_scenario("helicopter-failure").data)
    d["supervisor"] = dict(d["supervisor"], logic="restructure", pole_zero="sometimes")
    with pytest.raises(ScenarioError, match=r"heli.toml: supervisor.pole_zero"):
        build.build_supervisor(validate(d, "heli.toml"))
    d = dict(load_scenario("spacecraft-lms-3").data)
    d["compensator"] = dict(d["compensator"], model_modes=[1, 7])
    with pytest.raises(ScenarioError, match=r"lms.toml: compensator.model_modes"):
        build.initial_model(validate(d, "lms.toml"))


def test_controller_from_a_dict_and_the_simulation_it_drives():
    sc = load_scenario("helicopter-failure")
    ctl = build.build_controller(dict(sc.data))
    sim = build.build_simulation(sc, 1)
    assert type(sim.controller) is type(ctl)
    assert ctl.numerator == option(sc, "adaptive", "numerator")
    assert ctl.design["setpoint"] == SCHEMA["design"].keys["setpoint"].default
    assert build.build_command(sc, np.arange(4) * build.sample_period(sc), 1).shape == (4, 1)


def test_builders_are_one_per_object():
    for name in ("continuous_plant", "plant_modes", "design_model", "build_compensator",
                 "build_command", "build_plant_and_sensor", "build_identifier",
                 "build_adaptive_identifier", "identifier_options", "initial_model",
                 "build_supervisor", "build_controller", "build_simulation", "build_input"):
        assert name in build.__all__ and callable(getattr(build, name))
    assert isinstance(SCHEMA["identifier"].keys["mu"], Key)


def test_the_initial_compensator_may_take_its_own_weights():
    """[compensator] rho_regulator designs the initial compensator only (spacecraft-mimo's
    low-authority start, docs/faults.md); the controller's later designs keep [design]'s
    weight, and without the key the initial design uses [design]'s too."""
    from equivsys.design.synthesis import design_compensator
    from equivsys.scenarios._build_plant import build_compensator, design_model

    sc = load_scenario("spacecraft-mimo")
    assert sc.data["compensator"]["rho_regulator"] != sc.data["design"]["rho_regulator"]
    model = design_model(sc)
    d = sc.data["design"]
    low = design_compensator(model.A, model.B, model.H, d["rho_filter"],
                             sc.data["compensator"]["rho_regulator"], setpoint=d["setpoint"])
    comp = build_compensator(sc)
    np.testing.assert_array_equal(comp.C, low.C)
    assert build.build_controller(sc).rho == d["rho_regulator"]
    data = dict(sc.data, compensator={k: v for k, v in sc.data["compensator"].items()
                                      if k != "rho_regulator"})
    full = build_compensator(validate(data, "no override"))
    ref = design_compensator(model.A, model.B, model.H, d["rho_filter"], d["rho_regulator"],
                             setpoint=d["setpoint"])
    np.testing.assert_array_equal(full.C, ref.C)
    assert not np.allclose(full.C, comp.C)


def test_the_spacecraft_mimo_start_is_slower_to_drift_than_the_rho_c_100_design():
    """The reason for the low-authority start (docs/faults.md): the rigid-body design at
    rho_C = 100 destabilizes the true plant's flexible mode faster (spectral radius of the
    loop with the true discretized plant, eqs 6.6/6.7) than the shipped start does."""
    from equivsys.models import discretize
    from equivsys.scenarios._build_plant import (
        build_compensator,
        continuous_plant,
        sample_period,
    )
    from equivsys.scenarios.closed_loop import closed_loop_poles

    sc = load_scenario("spacecraft-mimo")
    plant = discretize(continuous_plant(sc), sample_period(sc))

    def radius(scenario):
        poles = closed_loop_poles(plant.A, plant.B, plant.H, build_compensator(scenario))
        return float(np.max(np.abs(poles)))

    data = dict(sc.data, compensator={k: v for k, v in sc.data["compensator"].items()
                                      if k != "rho_regulator"})
    shipped, full = radius(sc), radius(validate(data, "rho_C = 100 start"))
    # growth over the 150 s run: radius ** (150 s x 20 Hz)
    assert full ** 3000 > 100.0 and shipped ** 3000 < 3.0, (shipped, full)


def test_initial_weights_with_published_gains_are_refused():
    """[compensator] rho_filter / rho_regulator weigh a design; with source = 'published' the
    error names the file and the key instead of ignoring them."""
    from equivsys.scenarios._build_plant import build_compensator

    sc = load_scenario("helicopter-failure-fixed")
    assert sc.data["compensator"]["source"] == "published"
    for key in ("rho_filter", "rho_regulator"):
        data = dict(sc.data, compensator=dict(sc.data["compensator"], **{key: 1.0}))
        with pytest.raises(ScenarioError, match=rf"compensator\.{key}: only with source"):
            build_compensator(validate(data, "published + weight"))


@pytest.mark.parametrize("table, key", [("sensor", "noise_std"), ("sensor", "bias"),
                                        ("sensor", "amplitude"), ("plant", "process_noise_std")])
def test_a_noise_or_bias_vector_of_the_wrong_length_names_the_key(table, key):
    """Found by an attacker: [sensor] noise_std = [1, 2, 3] on a 2-output plant failed as
    "plant: operands could not be broadcast"; the error names the key and the length
    expected (a single number, or a one-entry list, still applies to every channel)."""
    import copy

    from equivsys.scenarios.build import build_simulation

    d = copy.deepcopy(load_scenario("spacecraft-mimo").data)
    d.setdefault(table, {})[key] = [0.0, 0.0, 0.0]
    with pytest.raises(ScenarioError, match=rf"{table}\.{key}: expected a number or 2 entries"):
        build_simulation(validate(d, "t"), 1)
    d[table][key] = [0.0]
    build_simulation(validate(d, "t"), 1)


@pytest.mark.parametrize("table, key", [("design", "rho_filter"), ("design", "rho_regulator"),
                                        ("compensator", "rho_regulator")])
def test_a_design_weight_beyond_the_riccati_range_names_the_key(table, key):
    """Found by an attacker: rho = 1e308 passed the schema and failed inside the Riccati
    solver ("compensator: ... no stabilizing solution", with overflow warnings); the schema
    bounds the weights (MAX_WEIGHT) and names the key."""
    import copy

    d = copy.deepcopy(load_scenario("spacecraft-mimo").data)
    d[table][key] = 1e308
    with pytest.raises(ScenarioError, match=rf"{table}\.{key}: expected a magnitude <= 1e\+09"):
        validate(d, "t")
