"""Scenario files (TOML) for the thesis's examples, their loader and validator, and the runner.

``load_scenario(name_or_path)`` validates a built-in scenario or a file;
``run_scenario(scenario)`` runs it (identification demos now; closed loop with the simulation
engine).
"""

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
