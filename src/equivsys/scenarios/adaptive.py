"""Adaptive closed-loop scenarios: the loop around an :class:`~equivsys.AdaptiveController`.

The controller is built by :func:`~equivsys.scenarios.build.build_controller`: the scenario's
``[adaptive]`` table says how models are updated, ``[supervisor]`` holds the thresholds of
:class:`~equivsys.supervise.config.SupervisorConfig`, ``[identifier]`` the filter, ``[design]``
the weights and ``[probe]`` an optional known probe input
(:func:`~equivsys.probe.probe_schedule`); the initial compensator and the known part of the
model come from ``[compensator]`` (published gains or a design on ``model_modes``).
"""

from __future__ import annotations

from collections.abc import Callable
from typing import TYPE_CHECKING, Any

from equivsys.scenarios.loader import Scenario, ScenarioError

if TYPE_CHECKING:
    from equivsys.controller import AdaptiveController
    from equivsys.sim.loop import Record

__all__ = ["run_adaptive"]


def run_adaptive(scenario: Scenario, seed: int,
                 progress: Callable[[int, int], None] | None = None
                 ) -> tuple[Record, AdaptiveController, dict[str, Any]]:
    """Run an adaptive scenario: the sampled-data loop driving an AdaptiveController.

    Parameters
    ----------
    scenario : Scenario
        Validated closed-loop scenario with ``[adaptive]`` and ``[supervisor]``.
    seed : int
        Seed (independent child streams for plant and sensor noise).
    progress : callable, optional
        ``progress(k, N)``.

    Returns
    -------
    record : Record
        The per-sample log (with the controller's events).
    controller : AdaptiveController
        The controller after the run (its ``trace`` holds the decision-tick history).
    metrics : dict
        As :func:`~equivsys.scenarios.closed_loop.score`, plus the number of changes and
        skipped samples.
    """
    from equivsys.scenarios.build import build_simulation
    from equivsys.scenarios.closed_loop import finish_closed_loop

    if not ({"supervisor", "model"} & set(scenario.data)):
        raise ScenarioError(f"{scenario.source}: supervisor: required for an adaptive run "
                            f"(or a [model] to build the controller for)")
    sim = build_simulation(scenario, seed)
    sim.run(progress=progress)
    return finish_closed_loop(scenario, sim)
