"""Builders of the plant side of a scenario (part of :mod:`equivsys.scenarios.build`).

The continuous plant (matrices, modes or the spacecraft chain of section VI-B), its modes, the
simulated plant with its faults and integration method, the sensor with its errors of section
VI-C, the open-loop input of chapter III, the command of eq 6.13, the compensator's design
model, the known part of the adaptive controller's model, and the fixed compensator (published
gains, or designed with the ``[design]`` weights). Import them from
:mod:`equivsys.scenarios.build`; every key is read through
:func:`~equivsys.scenarios.loader.option`, so its default is the schema's.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from equivsys.design import Compensator, design_compensator
from equivsys.models import StateSpace, discretize
from equivsys.scenarios.loader import Scenario, ScenarioError, option
from equivsys.sim.plants import Fault, Plant
from equivsys.sim.sensors import Sensor
from equivsys.sim.signals import command_pulse, pulsed_wave, square_wave, step, table_3_1
from equivsys.supervise.assembly import Block, ModalModel
from equivsys.systems import chain_modes, mass_spring_chain, modal_plant

__all__ = ["sample_period", "run_length", "continuous_plant", "nominal_model", "plant_modes",
           "design_model", "initial_model", "build_compensator", "build_command", "build_input",
           "build_plant_and_sensor"]


def sample_period(scenario: Scenario) -> float:
    """The sample period ``1 / rate_hz``.

    Parameters
    ----------
    scenario : Scenario
        Validated scenario.

    Returns
    -------
    float
        Sample period, s (or time units).

    Examples
    --------
    >>> from equivsys.scenarios import load_scenario
    >>> sample_period(load_scenario("helicopter-failure"))
    0.05
    """
    return 1.0 / option(scenario, "sampling", "rate_hz")


def run_length(scenario: Scenario) -> float:
    """``sampling.duration_s``, which only a simulation needs.

    Parameters
    ----------
    scenario : Scenario
        Validated scenario.

    Returns
    -------
    float
        Run length, s.

    Raises
    ------
    ScenarioError
        The file gives no ``duration_s`` (it can build a controller, not run).

    Examples
    --------
    >>> from equivsys.scenarios import load_scenario
    >>> run_length(load_scenario("helicopter-failure"))
    200.0
    """
    v = option(scenario, "sampling", "duration_s")
    if v is None:
        raise ScenarioError(f"{scenario.source}: sampling.duration_s: required to simulate "
                            f"(building a controller does not need it)")
    return float(v)


def _system(p: dict) -> StateSpace:
    """The continuous system of a ``[plant]`` or ``[model]`` table."""
    if "chain" in p:
        c = p["chain"]
        return mass_spring_chain(c["masses"], c["springs"], c["zeta"], c["actuators"],
                                 c["sensors"])
    if "modes" in p:
        return modal_plant(p["modes"])
    return StateSpace(p["A"], p["B"], p["H"])


def nominal_model(scenario: Scenario) -> StateSpace:
    """The nominal model of ``[model]`` (the one an adaptive controller is built for).

    Parameters
    ----------
    scenario : Scenario
        Validated scenario with a ``[model]`` table.

    Returns
    -------
    StateSpace
        Continuous model.

    Examples
    --------
    >>> from equivsys.scenarios import load_scenario
    >>> nominal_model(load_scenario("oscillator-gain-loss")).poles().round(4).tolist()
    [(-0.04+1.9996j), (-0.04-1.9996j)]
    """
    if "model" not in scenario.data:
        raise ScenarioError(f"{scenario.source}: model: required (the nominal model)")
    try:
        return _system(scenario.data["model"])
    except (TypeError, ValueError) as exc:
        raise ScenarioError(f"{scenario.source}: model: {exc}") from exc


def _plant_table(scenario: Scenario) -> dict:
    if "plant" not in scenario.data:
        raise ScenarioError(f"{scenario.source}: plant: required to simulate (the true plant; "
                            f"[model] is only the controller's nominal model)")
    return scenario.data["plant"]


def continuous_plant(scenario: Scenario, modes: Sequence[int] | None = None) -> StateSpace:
    """The scenario's continuous plant (before any fault): matrices, modes or chain.

    Parameters
    ----------
    scenario : Scenario
        Validated scenario.
    modes : sequence of int, optional
        1-based subset of a modal plant's modes (default all).

    Returns
    -------
    StateSpace
        Continuous plant.

    Examples
    --------
    >>> from equivsys.scenarios import load_scenario
    >>> ss = continuous_plant(load_scenario("spacecraft-lms-3"))
    >>> ss.n, ss.m, ss.r
    (6, 1, 1)
    """
    p = _plant_table(scenario)
    if modes is not None:
        if "modes" not in p:
            raise ScenarioError(f"{scenario.source}: plant: mode subsets need the modal form")
        return modal_plant([p["modes"][i - 1] for i in modes])
    return _system(p)


def plant_modes(scenario: Scenario) -> list[dict]:
    """Modal data of the plant (``[plant] modes`` or the chain's modes).

    Parameters
    ----------
    scenario : Scenario
        Validated scenario with a modal or chain plant.

    Returns
    -------
    list of dict
        ``{"omega", "zeta", "b", "h"}`` per mode.

    Examples
    --------
    >>> from equivsys.scenarios import load_scenario
    >>> [round(m["omega"], 3) for m in plant_modes(load_scenario("spacecraft-lms-3"))]
    [0.0, 1.0, 2.52]
    """
    p = _plant_table(scenario)
    if "chain" in p:
        c = p["chain"]
        return chain_modes(c["masses"], c["springs"], c["zeta"], c["actuators"], c["sensors"])
    if "modes" in p:
        return list(p["modes"])
    raise ScenarioError(f"{scenario.source}: plant: modes are defined only for modal or chain "
                        "plants")


def _model_modes(scenario: Scenario) -> tuple[list[int] | None, list[dict]]:
    """``[compensator] model_modes`` (checked against the plant) and the plant's modes."""
    modes = option(scenario, "compensator", "model_modes")
    if not modes:
        return None, []
    md = plant_modes(scenario)
    if max(modes) > len(md):
        raise ScenarioError(f"{scenario.source}: compensator.model_modes: the plant has "
                            f"{len(md)} modes")
    return modes, md


def design_model(scenario: Scenario) -> StateSpace:
    """The compensator's discrete model: the exact plant or the truncated modal model.

    Parameters
    ----------
    scenario : Scenario
        Validated scenario.

    Returns
    -------
    StateSpace
        Discrete (Phi_m, Gamma_m, H_m) at the scenario's sample period.

    Examples
    --------
    >>> from equivsys.scenarios import load_scenario
    >>> design_model(load_scenario("spacecraft-exact-1")).n  # the rigid body alone
    2
    """
    dt = sample_period(scenario)
    modes, md = _model_modes(scenario)
    if modes:
        return discretize(modal_plant([md[i - 1] for i in modes]), dt)
    return discretize(continuous_plant(scenario), dt)


def initial_model(scenario: Scenario) -> ModalModel:
    """The known part of the design model, one block per known mode (or the whole plant).

    Parameters
    ----------
    scenario : Scenario
        Validated scenario.

    Returns
    -------
    ModalModel
        Discrete blocks at the scenario's sample period.

    Examples
    --------
    >>> from equivsys.scenarios import load_scenario
    >>> [b.label for b in initial_model(load_scenario("spacecraft-mimo-exact")).blocks]
    ['rigid body', 'mode 2 (exact)', 'mode 3 (exact)']
    """
    dt = sample_period(scenario)
    modes, md = _model_modes(scenario)
    if modes:
        blocks = []
        for i in modes:
            d = discretize(modal_plant([md[i - 1]]), dt)
            label = "rigid body" if md[i - 1]["omega"] == 0 else f"mode {i} (exact)"
            blocks.append(Block(np.array(d.A), np.array(d.B), np.array(d.H), label, known=True))
        return ModalModel(blocks, dt)
    d = discretize(continuous_plant(scenario), dt)
    return ModalModel([Block(np.array(d.A), np.array(d.B), np.array(d.H), "nominal model",
                             known=True)], dt)


def build_compensator(scenario: Scenario) -> Compensator:
    """The scenario's fixed compensator (published gains or a design from ``[design]``).

    Parameters
    ----------
    scenario : Scenario
        Validated scenario with a ``[compensator]`` table.

    Returns
    -------
    Compensator
        With its estimate at zero.

    Examples
    --------
    >>> from equivsys.scenarios import load_scenario
    >>> comp = build_compensator(load_scenario("helicopter-failure-fixed"))
    >>> comp.n, comp.m, comp.r
    (2, 1, 1)
    """
    src = scenario.source
    comp = scenario.data.get("compensator")
    if comp is None:
        raise ScenarioError(f"{src}: compensator: required for a closed-loop run")
    model = design_model(scenario)
    try:
        if comp["source"] == "published":
            for key in ("rho_filter", "rho_regulator"):
                if key in comp:
                    raise ScenarioError(f"{src}: compensator.{key}: only with source = "
                                        "'design' (published gains have no weights)")
            for key in ("K", "C", "F"):
                if key not in comp:
                    raise ScenarioError(f"{src}: compensator.{key}: required for published "
                                        "gains")
            return Compensator(model.A, model.B, model.H, comp["K"], comp["C"], comp["F"])
        if "design" not in scenario.data:
            raise ScenarioError(f"{src}: design: required for source = 'design'")
        # the initial design may take its own weights ([compensator] rho_filter,
        # rho_regulator); the controller's later designs use [design]'s
        rho_f, rho_r = (comp[key] if key in comp else option(scenario, "design", key)
                        for key in ("rho_filter", "rho_regulator"))
        return design_compensator(model.A, model.B, model.H, rho_f, rho_r,
                                  Q=option(scenario, "design", "Q"),
                                  Qu=option(scenario, "design", "Qu"),
                                  setpoint=option(scenario, "design", "setpoint"))
    except ScenarioError:
        raise
    except (ValueError, TypeError) as exc:
        raise ScenarioError(f"{src}: compensator: {exc}") from exc


def build_command(scenario: Scenario, t: np.ndarray, r: int) -> np.ndarray:
    """Command record of shape (N, r) (the same command on every output).

    The three-level pulse of eq 6.13, a step at ``t0``, or zero (``type = "none"``, or no
    ``[command]`` table).

    Parameters
    ----------
    scenario : Scenario
        Validated scenario.
    t : ndarray, shape (N,)
        Sample times.
    r : int
        Number of outputs.

    Returns
    -------
    ndarray, shape (N, r)
        Commands.

    Examples
    --------
    >>> from equivsys.scenarios import load_scenario
    >>> from equivsys.sim.signals import sample_times
    >>> build_command(load_scenario("helicopter-failure"), sample_times(20.0, 150.0), 1).shape
    (3000, 1)
    """
    kind = option(scenario, "command", "type")
    if kind == "pulse":
        c = command_pulse(t, option(scenario, "command", "y_amp"),
                          option(scenario, "command", "omega"))
    elif kind == "step":
        c = step(t, option(scenario, "command", "t0"), option(scenario, "command", "y_amp"))
    else:
        c = np.zeros_like(t)
    return np.repeat(c[:, None], r, axis=1)


def build_input(scenario: Scenario, t: np.ndarray,
                rng: np.random.Generator) -> tuple[np.ndarray, np.ndarray | None]:
    """The open-loop input of an identification scenario (``[input]``).

    The schedule of Table 3.1, the pulsed wave of eq 3.11 or a square wave.

    Parameters
    ----------
    scenario : Scenario
        Validated identification scenario.
    t : ndarray, shape (N,)
        Sample times.
    rng : numpy.random.Generator
        Random stream (the Table 3.1 schedule's noise).

    Returns
    -------
    u : ndarray, shape (N,)
        Input.
    w : ndarray or None
        The noise the Table 3.1 schedule adds to the plant, else None.

    Examples
    --------
    >>> from equivsys.scenarios import load_scenario
    >>> from equivsys.sim.signals import sample_times
    >>> u, w = build_input(load_scenario("first-order-demo"), sample_times(5.0, 50.0),
    ...                    np.random.default_rng(1))
    >>> u.shape, w.shape  # the Table 3.1 schedule adds a plant noise
    ((250,), (250,))
    """
    kind = option(scenario, "input", "type")
    u_con, u_amp, omega = (option(scenario, "input", k) for k in ("u_con", "u_amp", "omega"))
    if kind == "table-3.1":
        return table_3_1(t, u_con, u_amp, omega, rng)
    if kind == "pulsed":
        return u_con + pulsed_wave(t, u_amp, omega), None
    return square_wave(t, u_amp, omega, u_con), None


def _faults(scenario: Scenario) -> list[Fault]:
    return [Fault(t=f["t"], A=f.get("A"), B=f.get("B"), B_scale=f.get("B_scale"),
                  u_min=f.get("u_min"), u_max=f.get("u_max"))
            for f in option(scenario, "faults") or ()]


def build_plant_and_sensor(scenario: Scenario, seed: int) -> tuple[Plant, Sensor]:
    """The scenario's simulated plant (with faults, integration, process noise) and sensor.

    Parameters
    ----------
    scenario : Scenario
        Validated closed-loop scenario.
    seed : int
        Seed; the plant noise and the sensor noise get independent child streams.

    Returns
    -------
    plant : Plant
        At rest (or at ``[plant] x0``).
    sensor : Sensor
        With its own random stream.

    Examples
    --------
    >>> from equivsys.scenarios import load_scenario
    >>> plant, sensor = build_plant_and_sensor(load_scenario("dutch-roll-bias"), 1)
    >>> plant.n, sensor.bias.tolist()
    (2, [0.05])
    """
    def get(table, key):
        return option(scenario, table, key)

    ss = continuous_plant(scenario)
    for table, key, size in (("sensor", "bias", ss.r), ("sensor", "amplitude", ss.r),
                             ("sensor", "noise_std", ss.r), ("plant", "process_noise_std", ss.m)):
        v = get(table, key)
        if isinstance(v, list) and len(v) not in (1, size):
            each = "output" if table == "sensor" else "input"
            raise ScenarioError(f"{scenario.source}: {table}.{key}: expected a number or "
                                f"{size} entries (one per {each}), got {len(v)}")
    plant_rng, sensor_rng = (np.random.default_rng(s)
                             for s in np.random.SeedSequence(seed).spawn(2))
    try:
        plant = Plant(ss, sample_period(scenario), x0=get("plant", "x0"),
                      method=get("integration", "method"),
                      substeps=get("integration", "substeps"), faults=_faults(scenario),
                      process_noise_std=get("plant", "process_noise_std"), rng=plant_rng)
        sensor = Sensor(ss.r, get("sensor", "bias"), get("sensor", "amplitude"),
                        get("sensor", "omega"), get("sensor", "noise_std"), rng=sensor_rng,
                        faults=option(scenario, "sensor_faults") or ())
    except (ValueError, TypeError) as exc:
        raise ScenarioError(f"{scenario.source}: plant: {exc}") from exc
    return plant, sensor
