"""The spacecraft scenarios as the Table 6.1 searches before stage F ran them.

Stage F of research/recalibrate_table_6_1.py (docs/chapter6.md) changed the shipped
spacecraft scenarios: a weight per model size (``[compensator] rho_regulator = 100`` for the
initial rigid-body design, ``[design] rho_regulator = 550``) and, in the model-building run,
the current-model install check off. The earlier stages and studies searched from the single
weight rho_C = 100 for every design with the default install checks; :func:`before_stage_f`
gives them that data again, so that their printed tables stay reproducible
(``tests/research`` is not involved: a check at the bottom of this file compares it with the
files as they were, when run as a script).
"""

from __future__ import annotations

#: The scenarios stage F changed.
CHANGED = ("spacecraft-exact-2", "spacecraft-exact-3", "spacecraft-mimo-exact",
           "spacecraft-lms-2", "spacecraft-lms-3", "spacecraft-model-building")
RHO_C = 100.0  # the single weight of stages A-E


def before_stage_f(name: str, data: dict) -> dict:
    """``data`` (a deep copy of ``load_scenario(name).data``) with the single weight rho_C =
    100 for every design and the default current-model check; unchanged for other scenarios.
    Returns ``data`` (edited in place)."""
    if name in CHANGED:
        data["design"]["rho_regulator"] = RHO_C
        for key in ("rho_filter", "rho_regulator"):
            data.get("compensator", {}).pop(key, None)
        data.get("supervisor", {}).pop("current_tol", None)
    return data


if __name__ == "__main__":  # compare with the scenario files before stage F (git history)
    import copy
    import subprocess
    import sys
    import tomllib

    from equivsys.scenarios import load_scenario

    rev = sys.argv[1] if len(sys.argv) > 1 else "16e9faf"
    for name in CHANGED:
        old = tomllib.loads(subprocess.check_output(
            ["git", "show", f"{rev}:src/equivsys/scenarios/{name}.toml"], text=True))
        now = before_stage_f(name, copy.deepcopy(load_scenario(name).data))
        print(name, "same" if now == old else f"DIFFERENT: {old} != {now}")
