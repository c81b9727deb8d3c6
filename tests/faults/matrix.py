"""The fault matrix: every adaptive built-in scenario x every fault, with the
protective rules on, over a short horizon. `FAULTS` is the table docs/faults.md is generated
from (`python -m tests.faults.matrix > docs/faults.md`)."""

SCENARIOS = ["helicopter-failure", "helicopter-failure-batch-ls", "spacecraft-model-building",
             "spacecraft-mimo", "spacecraft-lms-2", "spacecraft-lms-3",
             "dutch-roll-oscillation-added", "dutch-roll-oscillation-classified"]

HORIZON_S = 100.0  # 2,000 samples at 20 Hz; faults act from 40 s
T0, T1 = 40.0, 45.0

#: name -> (scenario overrides, events that must appear (any of), expected behaviour)
FAULTS = {
    "sensor dropout": (
        {"sensor_faults": [{"kind": "dropout", "t0": T0, "t1": T1}]},
        {"skip-sample"},
        "NaN readings for 5 s: each is skipped by the identifier and counted, the estimator "
        "runs on its own prediction (one skip-sample event per stretch); the run finishes, "
        "except for the open-loop unstable helicopter: blind for 5 s, it needs up to |u| = 372 "
        "to come back, and with the control held to u_limit = 50 it is lost."),
    "stuck sensor": (
        {"sensor_faults": [{"kind": "stuck", "t0": T0, "t1": T1}]},
        set(),
        "the reading freezes for 5 s and the compensator acts on a wrong measurement; where the "
        "output then leaves y_limit the compensator is switched off; a marginally stable plant "
        "left in open loop (the spacecraft's rigid body) may drift to loss_limit; the helicopter, "
        "its control held to u_limit, is lost."),
    "spike 1e6": (
        {"sensor_faults": [{"kind": "spike", "t0": T0, "t1": T0 + 0.05, "value": 1e6}]},
        {"protect"},
        "one reading of 1e6: beyond ten times loss_limit, an extreme reading, so it is skipped "
        "(not fed to the estimator or the identifier); it is beyond y_limit, so the "
        "compensator is replaced (last known-good or open loop) and identification "
        "restarted; every run finishes."),
    "sensor bias step": (
        {"sensor_faults": [{"kind": "bias", "t0": T0, "value": 0.05}]},
        set(),
        "a .05 bias from 40 s offsets the loop (the scheme does not model bias, VI-C); the run "
        "goes on (the MIMO spacecraft, whose identification it upsets, is lost)."),
    "actuator saturation": (
        {"faults": [{"t": T0, "u_min": -0.2, "u_max": 0.2}]},
        {"protect"},
        "the actuator clips at |u| = .2 from 40 s; the commanded control reaches u_limit and the "
        "protective rule acts; the run finishes or, for the unstable helicopter, loss of control "
        "is detected and the run ends cleanly."),
    "actuator sign flip": (
        {"faults": [{"t": T0, "B_scale": -1.0}]},
        {"protect", "loss-of-control"},
        "the control acts with the wrong sign from 40 s: the output grows past y_limit and the "
        "compensator is switched off (open loop for the stable plants; last known-good for the "
        "helicopter, where loss of control is then detected and the run ends cleanly)."),
    "plant parameter jump": (
        {"faults": [{"t": T0, "B_scale": 0.7}]},
        set(),
        "the control influence drops 30 % at 40 s (for the helicopter, after its halving at "
        "25 s: .35 of nominal, past the thesis's stability limit, so control is lost); the "
        "other loops stay closed."),
    "scaling off by 1e3": (
        {"faults": [{"t": T0, "B_scale": 1000.0}]},
        {"protect", "loss-of-control"},
        "the actuator gain jumps by 1e3: the output leaves y_limit within samples; the "
        "compensator is switched off or, where the plant cannot be held, loss of control is "
        "detected and the run ends cleanly."),
}


#: Outcome of every cell, measured and pinned ("finished" or "loss of control": the run ended
#: cleanly with a loss-of-control event). Regenerate deliberately when behaviour changes.
OUTCOMES = {
    ('helicopter-failure', 'sensor dropout'): 'loss of control',
    ('helicopter-failure', 'stuck sensor'): 'loss of control',
    ('helicopter-failure', 'spike 1e6'): 'finished',
    ('helicopter-failure', 'sensor bias step'): 'finished',
    ('helicopter-failure', 'actuator saturation'): 'loss of control',
    ('helicopter-failure', 'actuator sign flip'): 'loss of control',
    ('helicopter-failure', 'plant parameter jump'): 'loss of control',
    ('helicopter-failure', 'scaling off by 1e3'): 'loss of control',
    ('helicopter-failure-batch-ls', 'sensor dropout'): 'loss of control',
    ('helicopter-failure-batch-ls', 'stuck sensor'): 'loss of control',
    ('helicopter-failure-batch-ls', 'spike 1e6'): 'finished',
    ('helicopter-failure-batch-ls', 'sensor bias step'): 'finished',
    ('helicopter-failure-batch-ls', 'actuator saturation'): 'loss of control',
    ('helicopter-failure-batch-ls', 'actuator sign flip'): 'loss of control',
    ('helicopter-failure-batch-ls', 'plant parameter jump'): 'loss of control',
    ('helicopter-failure-batch-ls', 'scaling off by 1e3'): 'loss of control',
    ('spacecraft-model-building', 'sensor dropout'): 'loss of control',
    ('spacecraft-model-building', 'stuck sensor'): 'loss of control',
    ('spacecraft-model-building', 'spike 1e6'): 'finished',
    ('spacecraft-model-building', 'sensor bias step'): 'finished',
    ('spacecraft-model-building', 'actuator saturation'): 'finished',
    ('spacecraft-model-building', 'actuator sign flip'): 'loss of control',
    ('spacecraft-model-building', 'plant parameter jump'): 'finished',
    ('spacecraft-model-building', 'scaling off by 1e3'): 'loss of control',
    ('spacecraft-mimo', 'sensor dropout'): 'finished',
    ('spacecraft-mimo', 'stuck sensor'): 'loss of control',
    ('spacecraft-mimo', 'spike 1e6'): 'finished',
    ('spacecraft-mimo', 'sensor bias step'): 'loss of control',
    ('spacecraft-mimo', 'actuator saturation'): 'finished',
    ('spacecraft-mimo', 'actuator sign flip'): 'loss of control',
    ('spacecraft-mimo', 'plant parameter jump'): 'finished',
    ('spacecraft-mimo', 'scaling off by 1e3'): 'loss of control',
    # LMS-2/3 re-pinned: the LMS starts at the rigid-body model (Table 6.1 recalibration,
    # research/recalibrate_table_6_1.py stage C2); bias step and parameter jump now finish
    ('spacecraft-lms-2', 'sensor dropout'): 'finished',
    ('spacecraft-lms-2', 'stuck sensor'): 'loss of control',
    ('spacecraft-lms-2', 'spike 1e6'): 'finished',
    ('spacecraft-lms-2', 'sensor bias step'): 'finished',
    ('spacecraft-lms-2', 'actuator saturation'): 'finished',
    ('spacecraft-lms-2', 'actuator sign flip'): 'loss of control',
    ('spacecraft-lms-2', 'plant parameter jump'): 'finished',
    ('spacecraft-lms-2', 'scaling off by 1e3'): 'loss of control',
    ('spacecraft-lms-3', 'sensor dropout'): 'finished',
    ('spacecraft-lms-3', 'stuck sensor'): 'loss of control',
    ('spacecraft-lms-3', 'spike 1e6'): 'finished',
    ('spacecraft-lms-3', 'sensor bias step'): 'finished',
    ('spacecraft-lms-3', 'actuator saturation'): 'finished',
    ('spacecraft-lms-3', 'actuator sign flip'): 'loss of control',
    ('spacecraft-lms-3', 'plant parameter jump'): 'finished',
    ('spacecraft-lms-3', 'scaling off by 1e3'): 'loss of control',
    ('dutch-roll-oscillation-added', 'sensor dropout'): 'finished',
    ('dutch-roll-oscillation-added', 'stuck sensor'): 'finished',
    ('dutch-roll-oscillation-added', 'spike 1e6'): 'finished',
    ('dutch-roll-oscillation-added', 'sensor bias step'): 'finished',
    ('dutch-roll-oscillation-added', 'actuator saturation'): 'finished',
    ('dutch-roll-oscillation-added', 'actuator sign flip'): 'finished',
    ('dutch-roll-oscillation-added', 'plant parameter jump'): 'finished',
    ('dutch-roll-oscillation-added', 'scaling off by 1e3'): 'loss of control',
    ('dutch-roll-oscillation-classified', 'sensor dropout'): 'finished',
    ('dutch-roll-oscillation-classified', 'stuck sensor'): 'finished',
    ('dutch-roll-oscillation-classified', 'spike 1e6'): 'finished',
    ('dutch-roll-oscillation-classified', 'sensor bias step'): 'finished',
    ('dutch-roll-oscillation-classified', 'actuator saturation'): 'finished',
    ('dutch-roll-oscillation-classified', 'actuator sign flip'): 'finished',
    ('dutch-roll-oscillation-classified', 'plant parameter jump'): 'finished',
    ('dutch-roll-oscillation-classified', 'scaling off by 1e3'): 'loss of control',
}


def protection(scenario_data) -> dict:
    """Protective-rule overrides (limits from the command amplitude)."""
    y_amp = scenario_data.get("command", {}).get("y_amp", 1.0)
    unstable = scenario_data["name"].startswith("helicopter")
    return {"protect": True, "y_limit": 4.0 * y_amp, "loss_limit": 40.0 * y_amp,
            "u_limit": 50.0,
            "protect_action": "last-good" if unstable else "open-loop"}


def markdown() -> str:
    lines = ["# Fault matrix", "",
             "Generated from `tests/faults/matrix.py` (`python -m tests.faults.matrix > "
             "docs/faults.md`); `tests/faults/test_fault_matrix.py` runs every row for every "
             "adaptive built-in scenario with the protective rules on (section V-E.3; "
             "on by default, switched off in the thesis reproductions) and asserts: the run "
             "finishes or ends "
             "cleanly with a loss-of-control event, the listed events occur, and no NaN or inf "
             "ever enters the identifier's parameters or the controller's state (checked at "
             "every sample).", "",
             f"Scenarios: {', '.join('`' + s + '`' for s in SCENARIOS)}; horizon {HORIZON_S:g} s, "
             f"faults from {T0:g} s. Protective limits: y_limit = 4 y_amp, loss_limit = 40 y_amp, "
             "u_limit = 50 (and the saturation row lowers it to the actuator limit); action "
             "last-good for the open-loop unstable helicopter, open loop otherwise.", "",
             "| fault | injected as | events required | expected behaviour |", "|---|---|---|---|"]
    for name, (over, events, text) in FAULTS.items():
        inj = "; ".join(f"{k} = {v}" for k, v in over.items())
        lines.append(f"| {name} | `{inj}` | {', '.join(sorted(events)) or '—'} | {text} |")
    lines += ["", "## Outcome of every cell (measured, pinned by the test)", "",
              "| fault | " + " | ".join(SCENARIOS) + " |", "|---" * (len(SCENARIOS) + 1) + "|"]
    for name in FAULTS:
        lines.append(f"| {name} | " + " | ".join(OUTCOMES[(s, name)] for s in SCENARIOS) + " |")
    return "\n".join(lines) + "\n"


if __name__ == "__main__":
    print(markdown(), end="")
