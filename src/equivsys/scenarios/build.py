"""Builders: the objects of a scenario, one function per object.

Each builder takes a validated :class:`~equivsys.scenarios.loader.Scenario` and returns one
object of the library; nothing here runs a simulation. Every key is read through
:func:`~equivsys.scenarios.loader.option`, so its default is the one declared in
:mod:`equivsys.scenarios.schema` (the ``[supervisor]`` defaults are those of
:class:`~equivsys.supervise.config.SupervisorConfig`, the ``[probe]`` defaults those of
:func:`~equivsys.probe.probe_schedule`).

* :func:`continuous_plant`, :func:`plant_modes`: the continuous plant (matrices, modes or the
  chain of section VI-B) and its modal data;
* :func:`design_model`, :func:`initial_model`: the compensator's discrete model (exact or
  truncated) and the known part of the adaptive controller's model;
* :func:`build_compensator`: the fixed compensator (published gains or a design);
* :func:`build_command`, :func:`build_input`: the command (eq 6.13 pulse, step or none) and the
  open-loop input of an identification scenario;
* :func:`build_plant_and_sensor`: the simulated plant and sensor;
* :func:`identifier_options`, :func:`build_identifier`, :func:`build_adaptive_identifier`: the
  options every identifier shares, an identification scenario's filter and the adaptive
  controller's;
* :func:`build_supervisor`, :func:`build_controller`: the supervisor's configuration and the
  adaptive controller;
* :func:`build_simulation`: the sampled-data loop, ready to run.

The plant-side builders are implemented in ``equivsys.scenarios._build_plant`` (so that this
module stays one page) and are imported from here.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from equivsys.controller import AdaptiveController
from equivsys.controller.for_model import adaptive_identifier
from equivsys.identify import IMLMS, LMS, RLS
from equivsys.models import discretize, theoretical_arma
from equivsys.probe import probe_schedule
from equivsys.scenarios._build_plant import (
    build_command,
    build_compensator,
    build_input,
    build_plant_and_sensor,
    continuous_plant,
    design_model,
    initial_model,
    nominal_model,
    plant_modes,
    run_length,
    sample_period,
)
from equivsys.scenarios.loader import Scenario, ScenarioError, option, validate
from equivsys.sim.loop import Simulation
from equivsys.sim.signals import sample_times
from equivsys.supervise.assembly import ModalModel
from equivsys.supervise.config import SupervisorConfig
from equivsys.supervise.merit import MeritTracker
from equivsys.supervise.stages import stage_option

__all__ = ["sample_period", "run_length", "continuous_plant", "nominal_model", "plant_modes",
           "design_model", "initial_model",
           "build_compensator", "build_command", "build_input", "build_plant_and_sensor",
           "identifier_options", "build_identifier", "build_adaptive_identifier",
           "build_supervisor", "build_controller", "build_simulation"]


def identifier_options(scenario: Scenario) -> dict[str, Any]:
    """The options every identifier of a scenario shares, from ``[identifier]``.

    The regressor, the YNORM/UNORM normalization and scales, and the sample period: the same
    for an identification scenario's filter and for the adaptive controller's.

    Parameters
    ----------
    scenario : Scenario
        Validated scenario (the ``[identifier]`` table may be absent: all defaults).

    Returns
    -------
    dict
        Keyword arguments ``regressor``, ``normalization``, ``y_scale``, ``u_scale`` and
        ``dt`` of :class:`~equivsys.identify.LMS`, :class:`~equivsys.identify.IMLMS` and
        :class:`~equivsys.identify.RLS`.

    Examples
    --------
    >>> from equivsys.scenarios import load_scenario
    >>> identifier_options(load_scenario("helicopter-failure"))["regressor"]
    'equation-error'
    """
    out: dict[str, Any] = {k: option(scenario, "identifier", k)
                           for k in ("regressor", "normalization", "y_scale", "u_scale")}
    out["dt"] = sample_period(scenario)
    return out


def _step(scenario: Scenario, key: str) -> Any:
    """``mu_alpha`` or ``mu_beta``, by default the scalar ``mu``."""
    v = option(scenario, "identifier", key)
    return option(scenario, "identifier", "mu") if v is None else v


def build_identifier(scenario: Scenario) -> LMS | IMLMS | RLS:
    """An identification scenario's filter, configured from its ``[identifier]`` table.

    Parameters
    ----------
    scenario : Scenario
        Validated scenario with an ``[identifier]`` table.

    Returns
    -------
    LMS, IMLMS or RLS
        A fresh filter.

    Examples
    --------
    >>> from equivsys.scenarios import load_scenario
    >>> f = build_identifier(load_scenario("imlms-demo"))
    >>> type(f).__name__, f.p, f.n_beta
    ('IMLMS', 2, 4)
    """
    src = scenario.source
    kind = option(scenario, "identifier", "type")
    if kind is None:
        raise ScenarioError(f"{src}: identifier: required for an identification run")
    plant = continuous_plant(scenario)
    m, r = plant.m, plant.r
    common = identifier_options(scenario)
    common.update({k: option(scenario, "identifier", k) for k in ("alpha0", "beta0", "n_beta")})
    n = option(scenario, "identifier", "n")
    n = plant.n if n is None else n
    try:
        if kind == "lms":
            return LMS(n, m, r, option(scenario, "identifier", "mu"),
                       mu_alpha=option(scenario, "identifier", "mu_alpha"),
                       mu_beta=option(scenario, "identifier", "mu_beta"), **common)
        if kind == "rls":
            return RLS(n, m, r, option(scenario, "identifier", "forgetting"),
                       option(scenario, "identifier", "p0"), **common)
        known = option(scenario, "identifier", "known_modes")
        if not known:
            raise ScenarioError(f"{src}: identifier.known_modes: required for an imlms filter")
        known_alpha = theoretical_arma(discretize(continuous_plant(scenario, known),
                                                  common["dt"])).alpha
        return IMLMS(known_alpha, option(scenario, "identifier", "p"), m, r,
                     _step(scenario, "mu_alpha"), _step(scenario, "mu_beta"),
                     guard=option(scenario, "identifier", "guard"), **common)
    except ScenarioError:
        raise
    except (ValueError, TypeError) as exc:
        raise ScenarioError(f"{src}: identifier: {exc}") from exc


def _imlms_options(scenario: Scenario) -> dict[str, Any]:
    """The options of every IMLMS stage of model building (:mod:`equivsys.supervise.stages`).

    Step sizes default to ``mu`` and are per stage (``mu_alpha``: ``p`` entries per stage,
    ``mu_beta`` one); ``guard`` is passed only when given, so the later stages restart with
    their own default (``"count"``).
    """
    idf = scenario.data.get("identifier", {})
    out: dict[str, Any] = {k: option(scenario, "identifier", k)
                           for k in ("p", "normalization", "y_scale", "u_scale")}
    out.update({k: idf[k] for k in ("alpha0", "guard") if k in idf})
    out["mu_alpha"], out["mu_beta"] = _step(scenario, "mu_alpha"), _step(scenario, "mu_beta")
    return out


def build_adaptive_identifier(scenario: Scenario,
                              model: ModalModel | None = None) -> LMS | IMLMS:
    """The adaptive controller's filter, by ``[adaptive] update``.

    ``"gamma"`` (section VI-A): an LMS started at the nominal model's ARMA coefficients, its
    denominator held (``hold_denominator``); ``"increment"`` (sections VI-B, VI-C): the first
    IMLMS stage over the known model, started at its numerator; ``"realize"``: an LMS of the
    whole plant, realized at each update.

    Parameters
    ----------
    scenario : Scenario
        Validated closed-loop scenario with an ``[adaptive]`` table.
    model : ModalModel, optional
        The known model (default :func:`initial_model`).

    Returns
    -------
    LMS or IMLMS
        A fresh filter.

    Examples
    --------
    >>> from equivsys.scenarios import load_scenario
    >>> f = build_adaptive_identifier(load_scenario("spacecraft-model-building"))
    >>> type(f).__name__, f.p
    ('IMLMS', 2)
    """
    src = scenario.source
    update = option(scenario, "adaptive", "update")
    model = initial_model(scenario) if model is None else model
    _, G, H = model.assemble()
    r, m = H.shape[0], G.shape[1]
    common = identifier_options(scenario)
    mu = option(scenario, "identifier", "mu")
    if option(scenario, "identifier", "n_beta") is not None and update != "realize":
        raise ScenarioError(f"{src}: identifier.n_beta: only used with [adaptive] update = "
                            f"'realize' (with {update!r} the model fixes the numerator order)")
    try:
        if update == "gamma":
            return adaptive_identifier(
                model, "gamma", mu=mu, mu_alpha=_step(scenario, "mu_alpha"),
                mu_beta=_step(scenario, "mu_beta"),
                hold_denominator=option(scenario, "adaptive", "hold_denominator"), **common)
        if update == "increment":
            opts = _imlms_options(scenario)
            p = opts["p"]
            # starts at the current model unless a numerator is given (prior_numerator);
            # stage 0 keeps the IMLMS's own guard; the later stages restart with guard
            # "count" (supervise.stages.next_stage), with the step sizes of the same options
            return adaptive_identifier(
                model, "increment", mu_alpha=stage_option(opts, "mu_alpha", 0, p),
                mu_beta=stage_option(opts, "mu_beta", 0, p), p=p,
                alpha0=stage_option(opts, "alpha0", 0, p),
                beta0=option(scenario, "identifier", "beta0"), **common)
        n = option(scenario, "identifier", "n")
        return LMS(continuous_plant(scenario).n if n is None else n, m, r, mu,
                   n_beta=option(scenario, "identifier", "n_beta"),
                   mu_alpha=option(scenario, "identifier", "mu_alpha"),
                   mu_beta=option(scenario, "identifier", "mu_beta"),
                   alpha0=option(scenario, "identifier", "alpha0"),
                   beta0=option(scenario, "identifier", "beta0"), **common)
    except ScenarioError:
        raise
    except (TypeError, ValueError) as exc:
        raise ScenarioError(f"{src}: identifier: {exc}") from exc


def build_supervisor(scenario: Scenario) -> SupervisorConfig:
    """The supervisor's thresholds and timers, from ``[supervisor]``.

    Absent keys take the defaults of :class:`~equivsys.supervise.config.SupervisorConfig`.

    Parameters
    ----------
    scenario : Scenario
        Validated scenario with a ``[supervisor]`` table.

    Returns
    -------
    SupervisorConfig
        The configuration.

    Examples
    --------
    >>> from equivsys.scenarios import load_scenario
    >>> build_supervisor(load_scenario("helicopter-failure")).logic
    'restructure'
    """
    if "supervisor" not in scenario.data:
        raise ScenarioError(f"{scenario.source}: supervisor: required for an adaptive "
                            "controller")
    try:
        cfg = SupervisorConfig.from_dict(scenario.data["supervisor"])
        cfg.decision_ticks(sample_period(scenario))  # a whole number of samples (>= 1)
    except (TypeError, ValueError) as exc:
        raise ScenarioError(f"{scenario.source}: {exc}") from exc
    return cfg


def build_controller(scenario: Scenario | dict) -> AdaptiveController:
    """Build the scenario's adaptive controller (the same object the simulator drives).

    Parameters
    ----------
    scenario : Scenario or dict
        Closed-loop scenario with ``[adaptive]`` and ``[supervisor]`` tables (a dict is
        validated first).

    Returns
    -------
    AdaptiveController
        With its initial compensator installed.

    Examples
    --------
    >>> from equivsys.scenarios import load_scenario
    >>> ctl = build_controller(load_scenario("spacecraft-model-building"))
    >>> ctl.update_kind, ctl.compensator.n
    ('increment', 2)
    """
    if isinstance(scenario, dict):
        scenario = validate(scenario)
    d, src = scenario.data, scenario.source
    if "model" in d:
        return _controller_for_model(scenario)
    if "adaptive" not in d or "supervisor" not in d:
        raise ScenarioError(f"{src}: adaptive, supervisor: required for an adaptive controller")
    sup = build_supervisor(scenario)
    model = initial_model(scenario)
    comp = build_compensator(scenario)
    ident = build_adaptive_identifier(scenario, model)
    dt = sample_period(scenario)
    try:
        probe_schedule(d.get("probe"), comp.m, dt)  # checked here so the error names the file
    except ValueError as exc:
        raise ScenarioError(f"{src}: {exc}") from exc
    update = option(scenario, "adaptive", "update")
    design = dict(d.get("design", {}))
    if "design" in d:
        design["setpoint"] = option(scenario, "design", "setpoint")
    if update == "gamma" and "modes" not in d["plant"] and "chain" not in d["plant"]:
        design["A_continuous"] = np.asarray(continuous_plant(scenario).A)
    return AdaptiveController(model, comp, ident, sup, design, dt,
                              option(scenario, "command", "y_amp"), update=update,
                              merit_normalization=option(scenario, "merit", "normalization"),
                              numerator=option(scenario, "adaptive", "numerator"),
                              window=(option(scenario, "adaptive", "window_min"),
                                      option(scenario, "adaptive", "window_max")),
                              imlms_options=_imlms_options(scenario), probe=d.get("probe"))


def _calibration_command(scenario: Scenario) -> np.ndarray | None:
    """The scenario's own command record (the sigma_c goal is calibrated on it), or None
    without a duration or a moving command."""
    duration = option(scenario, "sampling", "duration_s")
    if duration is None or option(scenario, "command", "type") == "none":
        return None
    t = sample_times(option(scenario, "sampling", "rate_hz"), duration)
    r = nominal_model(scenario).H.shape[0]
    c = build_command(scenario, t, r)
    return c if np.any(c) else None


def _controller_for_model(scenario: Scenario) -> AdaptiveController:
    """The controller of a ``[model]`` scenario: :meth:`AdaptiveController.for_model` on the
    nominal model, with the file's ``[supervisor]`` and ``[design]`` keys replacing the derived
    settings."""
    d = scenario.data
    model = nominal_model(scenario)
    design = dict(d["design"]) if "design" in d else None
    if design is not None:
        design["setpoint"] = option(scenario, "design", "setpoint")
    try:
        return AdaptiveController.for_model(
            model, sample_period(scenario), y_amp=option(scenario, "command", "y_amp"),
            known_modes=option(scenario, "model", "known_modes"),
            identifier=option(scenario, "model", "identifier"),
            mu=option(scenario, "model", "mu"), supervisor=d.get("supervisor"), design=design,
            probe=d.get("probe"), command=_calibration_command(scenario),
            merit_window_s=option(scenario, "model", "merit_window_s"))
    except (TypeError, ValueError) as exc:
        # name the scenario key: for_model's own arguments are keys of [model]
        msg = str(exc)
        head = msg.split(":")[0].split(".")[0]
        where = "model." if head in ("known_modes", "identifier", "mu", "merit_window_s") \
            else ""
        raise ScenarioError(f"{scenario.source}: {where}{msg}") from exc


def build_simulation(scenario: Scenario, seed: int) -> Simulation:
    """The scenario's sampled-data loop, ready to run (and to checkpoint).

    A scenario with a ``[supervisor]`` table gets an :class:`~equivsys.AdaptiveController`,
    otherwise its fixed compensator with a figure-of-merit tracker.

    Parameters
    ----------
    scenario : Scenario
        Validated closed-loop scenario.
    seed : int
        Seed; the plant noise and the sensor noise get independent child streams.

    Returns
    -------
    Simulation
        At sample 0.

    Examples
    --------
    >>> from equivsys.scenarios import load_scenario
    >>> sim = build_simulation(load_scenario("helicopter-failure-fixed"), 1)
    >>> sim.k, sim.N
    (0, 4000)
    """
    d = scenario.data
    dt = sample_period(scenario)
    t = sample_times(option(scenario, "sampling", "rate_hz"), run_length(scenario))
    plant, sensor = build_plant_and_sensor(scenario, seed)
    command = build_command(scenario, t, plant.r)
    if "supervisor" in d or "model" in d:
        return Simulation(plant, build_controller(scenario), command, sensor=sensor)
    comp = build_compensator(scenario)
    if comp.r != plant.r or comp.m != plant.m:
        raise ScenarioError(f"{scenario.source}: compensator: model has {comp.r} outputs and "
                            f"{comp.m} inputs, the plant {plant.r} and {plant.m}")
    window_s = option(scenario, "merit", "window_s")
    window = None if window_s is None else int(round(window_s / dt))
    merit = MeritTracker(option(scenario, "command", "y_amp"),
                         option(scenario, "merit", "normalization"), window)
    return Simulation(plant, comp, command, sensor=sensor, merit=merit)
