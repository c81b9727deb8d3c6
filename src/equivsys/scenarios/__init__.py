"""Scenario files (TOML) for the thesis's examples, their loader and validator, and the runner.

``load_scenario(name_or_path)`` validates a built-in scenario or a file;
``run_scenario(scenario)`` runs it (identification demos now; closed loop with the simulation
engine).
"""

from __future__ import annotations

from typing import TYPE_CHECKING

from equivsys.scenarios.loader import (
    Scenario,
    ScenarioError,
    builtin_scenarios,
    load_scenario,
    validate,
)

__all__ = ["Scenario", "ScenarioError", "builtin_scenarios", "load_scenario", "validate"]

from equivsys.scenarios.runner import (  # noqa: E402
    Result,
    RunInterrupted,
    resume_run,
    run_scenario,
)

__all__ += ["Result", "RunInterrupted", "resume_run", "run_scenario"]

if TYPE_CHECKING:
    from equivsys.controller import AdaptiveController


def build_controller(scenario: Scenario | dict) -> AdaptiveController:
    """The scenario's :class:`~equivsys.AdaptiveController` (see
    :func:`equivsys.scenarios.build.build_controller`).

    Parameters
    ----------
    scenario : Scenario or dict
        A closed-loop scenario with ``[adaptive]`` and ``[supervisor]`` tables.

    Returns
    -------
    AdaptiveController
        With its initial compensator installed.

    Examples
    --------
    >>> ctl = build_controller(load_scenario("helicopter-failure"))
    >>> ctl.compensator.n
    2
    """
    from equivsys.scenarios.build import build_controller as _build

    return _build(scenario)


__all__ += ["build_controller"]
