"""The fault matrix: every adaptive built-in scenario x every fault, with the protective rules
on, over a short horizon; and the noise sweep: every adaptive built-in scenario x white sensor
noise at three levels x five seeds, over the whole scenario, protective rules as the scenario
sets them. `FAULTS`, `OUTCOMES`, `NOISE_SIGMA_C`, `NOISE_DIVERGED` and `ABLATION` are what
docs/faults.md is generated from (`python -m tests.faults.matrix > docs/faults.md`);
`NOISE_SIGMA_C`, `NOISE_DIVERGED` and `ABLATION` are measured by `python
research/noise_sweep.py`."""

import copy

import numpy as np

from equivsys.controller.limits import EXTREME_FACTOR
from equivsys.scenarios import load_scenario, validate
from equivsys.scenarios.build import build_simulation
from equivsys.scenarios.closed_loop import finish_closed_loop
from equivsys.scenarios.verdict import divergence, verdict_y_limit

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
        "goes on (the identification it upsets fails the install checks and is refused)."),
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
        "other loops stay closed (an update identified across the jump is refused or undone)."),
    "scaling off by 1e3": (
        {"faults": [{"t": T0, "B_scale": 1000.0}]},
        {"protect", "loss-of-control"},
        "the actuator gain jumps by 1e3: the output leaves y_limit within samples; the "
        "compensator is switched off or, where the plant cannot be held, loss of control is "
        "detected and the run ends cleanly."),
}


#: Outcome of every cell, measured and pinned ("finished" or "loss of control": the run ended
#: cleanly with a loss-of-control event). Regenerate deliberately when behaviour changes. (The
#: install checks turned five losses into finished runs: spacecraft-model-building / dropout,
#: spacecraft-mimo and spacecraft-lms-2 / bias step, spacecraft-lms-2 and -3 / parameter jump.)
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
    ('spacecraft-model-building', 'sensor dropout'): 'finished',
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
    ('spacecraft-mimo', 'sensor bias step'): 'finished',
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


# -- the noise sweep ----------------------------------------------------------------------------
#: White sensor noise of each sweep cell, as a fraction of the scenario's command amplitude
#: y_amp (0.04 %, 0.4 %, 4 %), and the seeds of each.
NOISE_FRACTIONS = (0.0004, 0.004, 0.04)
NOISE_SEEDS = (1, 2, 3, 4, 5)

#: Why the cells of a scenario diverge (every cell not in NOISE_DIVERGED must not diverge).
NOISE_DIVERGED_WHY: dict = {}


def mimo_start() -> str:
    """The paragraph of docs/faults.md on spacecraft-mimo's start, its numbers from
    :data:`BIAS` and :data:`INITIAL`."""
    raw = {f: v[0] for f, v in BIAS.items()}
    pct = ", ".join(f"{raw[f]:.3g} at {100 * f:g} %" for f in NOISE_FRACTIONS if f in raw)
    lowpass = ", ".join(f"{v[1]:.3g}" for v in BIAS.values())
    shipped = INITIAL.get((100.0, 3.0))
    drift = (f" ({shipped[4]} of the 15 cells diverged, loop radius {shipped[0]:.4f} per "
             "sample)") if shipped else ""
    return (
        "Under sensor noise the equation-error IMLMS's flexible modes are biased (its first "
        "stage run offline over the noise-free loop's first 50 s plus noise identifies "
        f"{raw.get(0.0, float('nan')):.3g} rad/s noise-free, {pct}; the true mode is 1.00 "
        "rad/unit: "
        "the known denominator's second difference multiplies the noise's variance by 6 and "
        "the mode's power by (omega T)^2 = .0025), so the output-error validation refuses "
        "them and the loop stays on its initial compensator. The rigid-body design at the "
        "[design] weight rho_C = 100 is unstable on the true plant (the flexible mode "
        f"destabilized), and those runs drifted out{drift}. The scenario therefore starts on a "
        "low-authority design ([compensator] rho_regulator = 1), whose loop grows slowly "
        "enough to hold until a mode is identified, and switches the probation's |u| test off "
        "(it compares the first design's control with the low-authority start's); the designs "
        "it installs keep [design]'s weights. Tried and not kept: a longer identification "
        "before the first install (the bias grows with time); an output-error refit of the "
        "refused mode (it finds 1.00 rad/s, but its design is undone by the probation); a "
        "looser validation (0.95: it installs worse modes in spacecraft-model-building at "
        "0.4 %); a second-order Butterworth low-pass at 3 rad/s on the identifier's y and u "
        "(the same filter on both leaves the model unchanged; offline, noise-free and at each "
        f"noise level in turn: {lowpass} rad/s): it removes most of the bias, but with the "
        "regressors' power it also slows the adaptation, and a prototype in the loop, with "
        "step sizes raised to compensate, did not bring the noise-free run back to its "
        "sigma_c)")


#: ``research/noise_sweep.py --initial``: the first IMLMS stage of spacecraft-mimo offline,
#: noise fraction -> (identified frequency rad/s, raw data; with the 3 rad/s low-pass).
#: ``research/noise_sweep.py --initial``: spacecraft-mimo's stage step sizes at its shipped
#: start, factors (a1, a2, b1, b2) on the stage-1 / stage-2 mu_alpha (3.0, 7.0) and mu_beta
#: (.0015, .003) of the rho_C = 100 calibration -> (frequencies of the modes installed,
#: rad/unit; noise-free sigma_c per output over 100-150; final loop max abs z).
#: The factors spacecraft-mimo.toml ships (mu_alpha [78, 0, 3.5, 0], mu_beta [.003, .0015]).
SHIPPED_STEPS = (26.0, 0.5, 2.0, 0.5)

# STEPS:begin
STEPS: dict = {
    (1.0, 0.3, 0.5, 0.5): ([0.906, 2.46], 0.191, 1.000216),
    (1.0, 0.3, 0.5, 1.0): ([0.906, 2.435], 0.1931, 1.000215),
    (1.0, 0.3, 0.5, 2.0): ([0.906, 2.399], 0.1958, 1.000217),
    (1.0, 0.3, 1.0, 0.5): ([0.906, 2.459], 0.1913, 1.000203),
    (1.0, 0.3, 1.0, 1.0): ([0.906, 2.434], 0.1932, 1.000199),
    (1.0, 0.3, 1.0, 2.0): ([0.906, 2.398], 0.1959, 1.000198),
    (1.0, 0.3, 2.0, 0.5): ([0.906, 2.458], 0.1915, 1.000198),
    (1.0, 0.3, 2.0, 1.0): ([0.906, 2.434], 0.1933, 1.000193),
    (1.0, 0.3, 2.0, 2.0): ([0.906, 2.398], 0.1959, 1.00019),
    (1.0, 0.5, 0.5, 0.5): ([0.906, 2.56], 0.192, 1.000207),
    (1.0, 0.5, 0.5, 1.0): ([0.906, 2.52], 0.1935, 1.000208),
    (1.0, 0.5, 0.5, 2.0): ([0.906, 2.462], 0.1959, 1.000214),
    (1.0, 0.5, 1.0, 0.5): ([0.906, 2.56], 0.1922, 1.000194),
    (1.0, 0.5, 1.0, 1.0): ([0.906, 2.52], 0.1936, 1.000192),
    (1.0, 0.5, 1.0, 2.0): ([0.906, 2.462], 0.1959, 1.000195),
    (1.0, 0.5, 2.0, 0.5): ([0.906, 2.558], 0.1923, 1.000189),
    (1.0, 0.5, 2.0, 1.0): ([0.906, 2.518], 0.1937, 1.000186),
    (1.0, 0.5, 2.0, 2.0): ([0.906, 2.461], 0.1959, 1.000186),
    (1.0, 0.7, 0.5, 0.5): ([0.906, 2.657], 0.1939, 1.000195),
    (1.0, 0.7, 0.5, 1.0): ([0.906, 2.603], 0.1945, 1.000199),
    (1.0, 0.7, 0.5, 2.0): ([0.906, 2.524], 0.1962, 1.000208),
    (1.0, 0.7, 1.0, 0.5): ([0.906, 2.656], 0.1941, 1.000182),
    (1.0, 0.7, 1.0, 1.0): ([0.906, 2.602], 0.1946, 1.000183),
    (1.0, 0.7, 1.0, 2.0): ([0.906, 2.523], 0.1962, 1.00019),
    (1.0, 0.7, 2.0, 0.5): ([0.906, 2.654], 0.1942, 1.000177),
    (1.0, 0.7, 2.0, 1.0): ([0.906, 2.6], 0.1946, 1.000177),
    (1.0, 0.7, 2.0, 2.0): ([0.906, 2.522], 0.1962, 1.000181),
    (1.0, 1.0, 0.5, 0.5): ([0.906, 2.795], 0.1984, 1.000174),
    (1.0, 1.0, 0.5, 1.0): ([0.906, 2.722], 0.1969, 1.000183),
    (1.0, 1.0, 0.5, 2.0): ([0.906, 2.613], 0.1971, 1.000198),
    (1.0, 1.0, 1.0, 0.5): ([0.906, 2.794], 0.1986, 1.000161),
    (1.0, 1.0, 1.0, 1.0): ([0.906, 2.721], 0.1969, 1.000167),
    (1.0, 1.0, 1.0, 2.0): ([0.906, 2.612], 0.1971, 1.00018),
    (1.0, 1.0, 2.0, 0.5): ([0.906, 2.791], 0.1986, 1.000156),
    (1.0, 1.0, 2.0, 1.0): ([0.906, 2.718], 0.197, 1.000161),
    (1.0, 1.0, 2.0, 2.0): ([0.906, 2.61], 0.1971, 1.000172),
    (16.0, 0.3, 0.5, 0.5): ([0.989, 2.46], 0.196, 1.000507),
    (16.0, 0.3, 0.5, 1.0): ([0.989, 2.435], 0.203, 1.000611),
    (16.0, 0.3, 0.5, 2.0): ([0.989, 2.399], 0.2126, 1.000732),
    (16.0, 0.3, 1.0, 0.5): ([0.988, 2.459], 0.1927, 0.999963),
    (16.0, 0.3, 1.0, 1.0): ([0.988, 2.434], 0.1972, 1.000019),
    (16.0, 0.3, 1.0, 2.0): ([0.988, 2.398], 0.2028, 1.00009),
    (16.0, 0.3, 2.0, 0.5): ([0.986, 2.458], 0.1935, 0.999779),
    (16.0, 0.3, 2.0, 1.0): ([0.986, 2.433], 0.1971, 0.99981),
    (16.0, 0.3, 2.0, 2.0): ([0.986, 2.398], 0.2016, 0.999853),
    (16.0, 0.5, 0.5, 0.5): ([0.989, 2.56], 0.1972, 1.000493),
    (16.0, 0.5, 0.5, 1.0): ([0.989, 2.52], 0.2033, 1.000595),
    (16.0, 0.5, 0.5, 2.0): ([0.989, 2.462], 0.2122, 1.000716),
    (16.0, 0.5, 1.0, 0.5): ([0.988, 2.559], 0.1937, 0.999951),
    (16.0, 0.5, 1.0, 1.0): ([0.988, 2.52], 0.1975, 1.000005),
    (16.0, 0.5, 1.0, 2.0): ([0.988, 2.461], 0.2026, 1.000076),
    (16.0, 0.5, 2.0, 0.5): ([0.986, 2.558], 0.1944, 0.999769),
    (16.0, 0.5, 2.0, 1.0): ([0.986, 2.518], 0.1973, 0.999798),
    (16.0, 0.5, 2.0, 2.0): ([0.986, 2.46], 0.2014, 0.999841),
    (16.0, 0.7, 0.5, 0.5): ([0.989, 2.656], 0.1997, 1.000479),
    (16.0, 0.7, 0.5, 1.0): ([0.989, 2.603], 0.2044, 1.000578),
    (16.0, 0.7, 0.5, 2.0): ([0.989, 2.523], 0.2121, 1.0007),
    (16.0, 0.7, 1.0, 0.5): ([0.988, 2.655], 0.1958, 0.999941),
    (16.0, 0.7, 1.0, 1.0): ([0.988, 2.602], 0.1985, 0.999992),
    (16.0, 0.7, 1.0, 2.0): ([0.988, 2.523], 0.2028, 1.000063),
    (16.0, 0.7, 2.0, 0.5): ([0.986, 2.653], 0.1963, 0.999759),
    (16.0, 0.7, 2.0, 1.0): ([0.986, 2.6], 0.1982, 0.999786),
    (16.0, 0.7, 2.0, 2.0): ([0.986, 2.522], 0.2016, 0.99983),
    (16.0, 1.0, 0.5, 0.5): ([0.989, 2.794], 0.2054, 1.000457),
    (16.0, 1.0, 0.5, 1.0): ([0.989, 2.721], 0.2071, 1.000555),
    (16.0, 1.0, 0.5, 2.0): ([0.989, 2.613], 0.2125, 1.000677),
    (16.0, 1.0, 1.0, 0.5): ([0.988, 2.793], 0.2008, 0.999926),
    (16.0, 1.0, 1.0, 1.0): ([0.988, 2.72], 0.201, 0.999974),
    (16.0, 1.0, 1.0, 2.0): ([0.988, 2.612], 0.2034, 1.000044),
    (16.0, 1.0, 2.0, 0.5): ([0.986, 2.79], 0.2009, 0.999746),
    (16.0, 1.0, 2.0, 1.0): ([0.986, 2.718], 0.2005, 0.99977),
    (16.0, 1.0, 2.0, 2.0): ([0.986, 2.61], 0.2022, 0.999814),
    (20.0, 0.3, 0.5, 0.5): ([1.01, 2.459], 0.2039, 1.000754),
    (20.0, 0.3, 0.5, 1.0): ([1.01, 2.435], 0.2143, 1.000885),
    (20.0, 0.3, 0.5, 2.0): ([1.01, 2.398], 0.229, 1.001035),
    (20.0, 0.3, 1.0, 0.5): ([1.008, 2.459], 0.1939, 0.999942),
    (20.0, 0.3, 1.0, 1.0): ([1.008, 2.434], 0.1991, 1.000015),
    (20.0, 0.3, 1.0, 2.0): ([1.008, 2.398], 0.2056, 1.000106),
    (20.0, 0.3, 2.0, 0.5): ([1.006, 2.458], 0.1943, 0.999677),
    (20.0, 0.3, 2.0, 1.0): ([1.006, 2.433], 0.1983, 0.999718),
    (20.0, 0.3, 2.0, 2.0): ([1.006, 2.398], 0.2033, 0.999773),
    (20.0, 0.5, 0.5, 0.5): ([1.01, 2.56], 0.2051, 1.000739),
    (20.0, 0.5, 0.5, 1.0): ([1.01, 2.52], 0.2144, 1.000867),
    (20.0, 0.5, 0.5, 2.0): ([1.01, 2.462], 0.2281, 1.001018),
    (20.0, 0.5, 1.0, 0.5): ([1.008, 2.559], 0.1949, 0.99993),
    (20.0, 0.5, 1.0, 1.0): ([1.008, 2.519], 0.1993, 0.999999),
    (20.0, 0.5, 1.0, 2.0): ([1.008, 2.461], 0.2053, 1.000089),
    (20.0, 0.5, 2.0, 0.5): ([1.006, 2.558], 0.1951, 0.999667),
    (20.0, 0.5, 2.0, 1.0): ([1.006, 2.518], 0.1985, 0.999704),
    (20.0, 0.5, 2.0, 2.0): ([1.006, 2.46], 0.2031, 0.999759),
    (20.0, 0.7, 0.5, 0.5): ([1.01, 2.656], 0.2075, 1.000722),
    (20.0, 0.7, 0.5, 1.0): ([1.01, 2.603], 0.2152, 1.000849),
    (20.0, 0.7, 0.5, 2.0): ([1.01, 2.523], 0.2275, 1.001),
    (20.0, 0.7, 1.0, 0.5): ([1.008, 2.655], 0.197, 0.99992),
    (20.0, 0.7, 1.0, 1.0): ([1.008, 2.602], 0.2003, 0.999985),
    (20.0, 0.7, 1.0, 2.0): ([1.008, 2.523], 0.2053, 1.000074),
    (20.0, 0.7, 2.0, 0.5): ([1.006, 2.653], 0.1971, 0.999658),
    (20.0, 0.7, 2.0, 1.0): ([1.006, 2.6], 0.1993, 0.999692),
    (20.0, 0.7, 2.0, 2.0): ([1.006, 2.521], 0.2032, 0.999745),
    (20.0, 1.0, 0.5, 0.5): ([1.01, 2.794], 0.2133, 1.000697),
    (20.0, 1.0, 0.5, 1.0): ([1.01, 2.721], 0.2175, 1.000822),
    (20.0, 1.0, 0.5, 2.0): ([1.01, 2.613], 0.2272, 1.000974),
    (20.0, 1.0, 1.0, 0.5): ([1.008, 2.793], 0.2021, 0.999906),
    (20.0, 1.0, 1.0, 1.0): ([1.008, 2.72], 0.2027, 0.999967),
    (20.0, 1.0, 1.0, 2.0): ([1.008, 2.612], 0.2059, 1.000053),
    (20.0, 1.0, 2.0, 0.5): ([1.006, 2.79], 0.2017, 0.999647),
    (20.0, 1.0, 2.0, 1.0): ([1.006, 2.718], 0.2016, 0.999677),
    (20.0, 1.0, 2.0, 2.0): ([1.006, 2.61], 0.2037, 0.999728),
    (26.0, 0.3, 0.5, 0.5): ([1.039, 2.459], 0.235, 1.00126),
    (26.0, 0.3, 0.5, 1.0): ([1.039, 2.435], 0.2578, 1.001428),
    (26.0, 0.3, 0.5, 2.0): ([1.039, 2.398], 0.2899, 1.001612),
    (26.0, 0.3, 1.0, 0.5): ([1.038, 2.459], 0.1965, 0.999952),
    (26.0, 0.3, 1.0, 1.0): ([1.038, 2.434], 0.2028, 1.000051),
    (26.0, 0.3, 1.0, 2.0): ([1.038, 2.398], 0.2107, 1.000173),
    (26.0, 0.3, 2.0, 0.5): ([1.035, 2.458], 0.1956, 0.999534),
    (26.0, 0.3, 2.0, 1.0): ([1.035, 2.433], 0.2002, 0.999588),
    (26.0, 0.3, 2.0, 2.0): ([1.035, 2.398], 0.2058, 0.999662),
    (26.0, 0.5, 0.5, 0.5): ([1.039, 2.56], 0.2361, 1.001244),
    (26.0, 0.5, 0.5, 1.0): ([1.039, 2.52], 0.2571, 1.001409),
    (26.0, 0.5, 0.5, 2.0): ([1.039, 2.462], 0.2878, 1.001595),
    (26.0, 0.5, 1.0, 0.5): ([1.038, 2.559], 0.1974, 0.99994),
    (26.0, 0.5, 1.0, 1.0): ([1.038, 2.519], 0.2029, 1.000033),
    (26.0, 0.5, 1.0, 2.0): ([1.038, 2.461], 0.2102, 1.000152),
    (26.0, 0.5, 2.0, 0.5): ([1.035, 2.558], 0.1964, 0.999524),
    (26.0, 0.5, 2.0, 1.0): ([1.035, 2.518], 0.2003, 0.999573),
    (26.0, 0.5, 2.0, 2.0): ([1.035, 2.46], 0.2055, 0.999644),
    (26.0, 0.7, 0.5, 0.5): ([1.039, 2.656], 0.2381, 1.001225),
    (26.0, 0.7, 0.5, 1.0): ([1.039, 2.602], 0.257, 1.001389),
    (26.0, 0.7, 0.5, 2.0): ([1.039, 2.523], 0.2858, 1.001577),
    (26.0, 0.7, 1.0, 0.5): ([1.038, 2.655], 0.1995, 0.999929),
    (26.0, 0.7, 1.0, 1.0): ([1.038, 2.602], 0.2037, 1.000017),
    (26.0, 0.7, 1.0, 2.0): ([1.038, 2.523], 0.2101, 1.000134),
    (26.0, 0.7, 2.0, 0.5): ([1.035, 2.653], 0.1982, 0.999516),
    (26.0, 0.7, 2.0, 1.0): ([1.035, 2.6], 0.2011, 0.99956),
    (26.0, 0.7, 2.0, 2.0): ([1.035, 2.521], 0.2055, 0.999629),
    (26.0, 1.0, 0.5, 0.5): ([1.039, 2.794], 0.2429, 1.001194),
    (26.0, 1.0, 0.5, 1.0): ([1.039, 2.721], 0.2576, 1.001358),
    (26.0, 1.0, 0.5, 2.0): ([1.039, 2.613], 0.2834, 1.001549),
    (26.0, 1.0, 1.0, 0.5): ([1.038, 2.793], 0.2047, 0.999917),
    (26.0, 1.0, 1.0, 1.0): ([1.038, 2.72], 0.2061, 0.999998),
    (26.0, 1.0, 1.0, 2.0): ([1.038, 2.612], 0.2104, 1.000109),
    (26.0, 1.0, 2.0, 0.5): ([1.035, 2.79], 0.2029, 0.999509),
    (26.0, 1.0, 2.0, 1.0): ([1.035, 2.718], 0.2033, 0.999546),
    (26.0, 1.0, 2.0, 2.0): ([1.035, 2.61], 0.206, 0.999609),
    (32.0, 0.3, 0.5, 0.5): ([1.068, 2.459], 0.3422, 1.001902),
    (32.0, 0.3, 0.5, 1.0): ([1.068, 2.434], 0.3982, 1.002096),
    (32.0, 0.3, 0.5, 2.0): ([1.068, 2.398], 0.463, 1.002269),
    (32.0, 0.3, 1.0, 0.5): ([1.066, 2.459], 0.2003, 1.000016),
    (32.0, 0.3, 1.0, 1.0): ([1.066, 2.434], 0.2078, 1.00014),
    (32.0, 0.3, 1.0, 2.0): ([1.066, 2.398], 0.2174, 1.000292),
    (32.0, 0.3, 2.0, 0.5): ([1.062, 2.458], 0.197, 0.999402),
    (32.0, 0.3, 2.0, 1.0): ([1.062, 2.433], 0.2021, 0.99947),
    (32.0, 0.3, 2.0, 2.0): ([1.062, 2.398], 0.2083, 0.999563),
    (32.0, 0.5, 0.5, 0.5): ([1.068, 2.56], 0.3442, 1.001888),
    (32.0, 0.5, 0.5, 1.0): ([1.068, 2.52], 0.3977, 1.002081),
    (32.0, 0.5, 0.5, 2.0): ([1.068, 2.462], 0.4614, 1.002269),
    (32.0, 0.5, 1.0, 0.5): ([1.066, 2.559], 0.2011, 1.000003),
    (32.0, 0.5, 1.0, 1.0): ([1.066, 2.519], 0.2078, 1.00012),
    (32.0, 0.5, 1.0, 2.0): ([1.066, 2.461], 0.2167, 1.000269),
    (32.0, 0.5, 2.0, 0.5): ([1.062, 2.558], 0.1977, 0.999393),
    (32.0, 0.5, 2.0, 1.0): ([1.062, 2.518], 0.2022, 0.999454),
    (32.0, 0.5, 2.0, 2.0): ([1.062, 2.46], 0.2079, 0.999542),
    (32.0, 0.7, 0.5, 0.5): ([1.068, 2.656], 0.3454, 1.001868),
    (32.0, 0.7, 0.5, 1.0): ([1.068, 2.602], 0.3964, 1.002062),
    (32.0, 0.7, 0.5, 2.0): ([1.068, 2.523], 0.459, 1.002269),
    (32.0, 0.7, 1.0, 0.5): ([1.066, 2.655], 0.2031, 0.999992),
    (32.0, 0.7, 1.0, 1.0): ([1.066, 2.601], 0.2084, 1.000103),
    (32.0, 0.7, 1.0, 2.0): ([1.066, 2.523], 0.2164, 1.000247),
    (32.0, 0.7, 2.0, 0.5): ([1.062, 2.653], 0.1995, 0.999387),
    (32.0, 0.7, 2.0, 1.0): ([1.062, 2.6], 0.2029, 0.999441),
    (32.0, 0.7, 2.0, 2.0): ([1.062, 2.521], 0.2079, 0.999525),
    (32.0, 1.0, 0.5, 0.5): ([1.068, 2.794], 0.3468, 1.001833),
    (32.0, 1.0, 0.5, 1.0): ([1.068, 2.721], 0.3935, 1.002028),
    (32.0, 1.0, 0.5, 2.0): ([1.068, 2.612], 0.4608, 1.002245),
    (32.0, 1.0, 1.0, 0.5): ([1.066, 2.793], 0.2082, 0.999979),
    (32.0, 1.0, 1.0, 1.0): ([1.066, 2.72], 0.2106, 1.000081),
    (32.0, 1.0, 1.0, 2.0): ([1.066, 2.612], 0.2164, 1.000219),
    (32.0, 1.0, 2.0, 0.5): ([1.062, 2.79], 0.2041, 0.999383),
    (32.0, 1.0, 2.0, 1.0): ([1.062, 2.717], 0.205, 0.999427),
    (32.0, 1.0, 2.0, 2.0): ([1.062, 2.61], 0.2082, 0.999502),
}
# STEPS:end

#: ``research/noise_sweep.py --initial``: spacecraft-mimo over 1500 units (10 x its own) with
#: each sweep noise level, seed 1 -> (max |y|, the verdict's reason or None, modes installed).
# LONG:begin
LONG: dict = {
    0.0004: (18.22, 'max |y| = 18.2 beyond y_limit = 5', 0),
    0.004: (16.036, 'max |y| = 16 beyond y_limit = 5', 0),
    0.04: (8.03, 'max |y| = 8.03 beyond y_limit = 5', 0),
}
# LONG:end

# BIAS:begin
BIAS: dict = {
    0.0: (1.035, 0.94),
    0.0004: (9.893, 0.94),
    0.004: (45.309, 0.972),
    0.04: (41.746, 2.575),
}
# BIAS:end

#: ``research/noise_sweep.py --initial``: spacecraft-mimo with [compensator] rho_regulator =
#: rho and [supervisor] fallback_u_ratio = fu: (rho, fu) -> (the initial loop's spectral
#: radius with the true plant, noise-free sigma_c per output over 100-150, modes installed
#: and fallbacks noise-free, noise cells diverged of 15).
# INITIAL:begin
INITIAL: dict = {
    (0.01, 3.0): (0.999873, 0.3934, 2, 2, 0),
    (0.01, 1000000000.0): (0.999873, 0.1969, 1, 0, 0),
    (0.1, 3.0): (1.000032, 0.2848, 2, 2, 0),
    (0.1, 1000000000.0): (1.000032, 0.433, 1, 0, 0),
    (0.5, 3.0): (1.000198, 0.2401, 2, 2, 0),
    (0.5, 1000000000.0): (1.000198, 0.5554, 1, 0, 0),
    (0.7, 3.0): (1.000224, 0.2347, 2, 2, 0),
    (0.7, 1000000000.0): (1.000224, 0.195, 2, 0, 0),
    (1.0, 3.0): (1.000241, 0.2305, 2, 2, 0),
    (1.0, 1000000000.0): (1.000241, 0.1969, 2, 0, 0),
    (1.5, 3.0): (1.000246, 0.2271, 2, 2, 0),
    (1.5, 1000000000.0): (1.000246, 0.1994, 2, 0, 0),
    (2.0, 3.0): (1.00024, 0.2254, 2, 2, 0),
    (2.0, 1000000000.0): (1.00024, 0.2018, 2, 0, 0),
    (3.0, 3.0): (1.000219, 0.2243, 2, 2, 0),
    (3.0, 1000000000.0): (1.000219, 0.2073, 2, 0, 0),
    (10.0, 3.0): (1.000815, 0.3418, 1, 1, 0),
    (10.0, 1000000000.0): (1.000815, 0.263, 2, 0, 0),
    (30.0, 3.0): (1.00156, 0.3772, 2, 0, 0),
    (30.0, 1000000000.0): (1.00156, 0.3772, 2, 0, 0),
    (100.0, 3.0): (1.002076, 0.1889, 2, 0, 11),
    (100.0, 1000000000.0): (1.002076, 0.1889, 2, 0, 11),
}
# INITIAL:end

#: The cells whose record diverged, with the kind of the verdict's reason
#: (:func:`verdict_kind`; research/noise_sweep.py pins it).
# NOISE_DIVERGED:begin
NOISE_DIVERGED: dict = {
}
# NOISE_DIVERGED:end


def verdict_kind(why: str | None) -> str | None:
    """The kind of a divergence reason of :func:`equivsys.scenarios.verdict.divergence`."""
    if why is None:
        return None
    for kind in ("loss of control", "max |y|", "the tracking error"):
        if why.startswith(kind):
            return kind
    raise ValueError(f"unknown divergence reason: {why!r}")


#: sigma_c of every cell with the defaults (research/noise_sweep.py pins it).
# NOISE_SIGMA_C:begin
NOISE_SIGMA_C = {
    ('helicopter-failure', 0.0004, 1): 0.12716227856732235,
    ('helicopter-failure', 0.0004, 2): 0.12716656728518558,
    ('helicopter-failure', 0.0004, 3): 0.12714876367034073,
    ('helicopter-failure', 0.0004, 4): 0.12715581545900304,
    ('helicopter-failure', 0.0004, 5): 0.12716189098361572,
    ('helicopter-failure', 0.004, 1): 0.12678806420598643,
    ('helicopter-failure', 0.004, 2): 0.12673569470104798,
    ('helicopter-failure', 0.004, 3): 0.1265521439522854,
    ('helicopter-failure', 0.004, 4): 0.12667312732332964,
    ('helicopter-failure', 0.004, 5): 0.12666169829316887,
    ('helicopter-failure', 0.04, 1): 0.18959301967167644,
    ('helicopter-failure', 0.04, 2): 0.18822775021917262,
    ('helicopter-failure', 0.04, 3): 0.1870225165874714,
    ('helicopter-failure', 0.04, 4): 0.18679798838391068,
    ('helicopter-failure', 0.04, 5): 0.18728454915733553,
    ('helicopter-failure-batch-ls', 0.0004, 1): 0.1246767630454592,
    ('helicopter-failure-batch-ls', 0.0004, 2): 0.12461461550227611,
    ('helicopter-failure-batch-ls', 0.0004, 3): 0.12464629463466295,
    ('helicopter-failure-batch-ls', 0.0004, 4): 0.12467647236444816,
    ('helicopter-failure-batch-ls', 0.0004, 5): 0.12461022057932813,
    ('helicopter-failure-batch-ls', 0.004, 1): 0.12544473497443648,
    ('helicopter-failure-batch-ls', 0.004, 2): 0.12471603929714213,
    ('helicopter-failure-batch-ls', 0.004, 3): 0.12514149038149575,
    ('helicopter-failure-batch-ls', 0.004, 4): 0.12547667183172115,
    ('helicopter-failure-batch-ls', 0.004, 5): 0.12471035958886612,
    ('helicopter-failure-batch-ls', 0.04, 1): 0.18959301967167644,
    ('helicopter-failure-batch-ls', 0.04, 2): 0.18822775021917262,
    ('helicopter-failure-batch-ls', 0.04, 3): 0.1870225165874714,
    ('helicopter-failure-batch-ls', 0.04, 4): 0.18679798838391068,
    ('helicopter-failure-batch-ls', 0.04, 5): 0.18728454915733553,
    ('spacecraft-model-building', 0.0004, 1): 0.167728337652742,
    ('spacecraft-model-building', 0.0004, 2): 0.16897604865931085,
    ('spacecraft-model-building', 0.0004, 3): 0.16867081643690332,
    ('spacecraft-model-building', 0.0004, 4): 0.16674594256943592,
    ('spacecraft-model-building', 0.0004, 5): 0.168291768919894,
    ('spacecraft-model-building', 0.004, 1): 0.17833032836895393,
    ('spacecraft-model-building', 0.004, 2): 0.17827969577807404,
    ('spacecraft-model-building', 0.004, 3): 0.17835737656933717,
    ('spacecraft-model-building', 0.004, 4): 0.17822807921887385,
    ('spacecraft-model-building', 0.004, 5): 0.1784219492256557,
    ('spacecraft-model-building', 0.04, 1): 0.18047157653691367,
    ('spacecraft-model-building', 0.04, 2): 0.17938238874511944,
    ('spacecraft-model-building', 0.04, 3): 0.18004275631182973,
    ('spacecraft-model-building', 0.04, 4): 0.17939900853836158,
    ('spacecraft-model-building', 0.04, 5): 0.18066955596711862,
    ('spacecraft-mimo', 0.0004, 1): 0.32181366449259446,
    ('spacecraft-mimo', 0.0004, 2): 0.32181687342141674,
    ('spacecraft-mimo', 0.0004, 3): 0.3218222986705976,
    ('spacecraft-mimo', 0.0004, 4): 0.3218051844315944,
    ('spacecraft-mimo', 0.0004, 5): 0.3218359010034222,
    ('spacecraft-mimo', 0.004, 1): 0.32178461692980814,
    ('spacecraft-mimo', 0.004, 2): 0.3218339158063774,
    ('spacecraft-mimo', 0.004, 3): 0.3218709746801022,
    ('spacecraft-mimo', 0.004, 4): 0.3217100494879017,
    ('spacecraft-mimo', 0.004, 5): 0.32201613296259274,
    ('spacecraft-mimo', 0.04, 1): 0.32277480512896795,
    ('spacecraft-mimo', 0.04, 2): 0.32497457440301225,
    ('spacecraft-mimo', 0.04, 3): 0.32363655344387454,
    ('spacecraft-mimo', 0.04, 4): 0.32305307504917646,
    ('spacecraft-mimo', 0.04, 5): 0.32598554538615165,
    ('spacecraft-lms-2', 0.0004, 1): 0.17058464276888116,
    ('spacecraft-lms-2', 0.0004, 2): 0.17048214320535932,
    ('spacecraft-lms-2', 0.0004, 3): 0.1703258755431113,
    ('spacecraft-lms-2', 0.0004, 4): 0.17045596568018737,
    ('spacecraft-lms-2', 0.0004, 5): 0.17044269512587398,
    ('spacecraft-lms-2', 0.004, 1): 0.17152140884745756,
    ('spacecraft-lms-2', 0.004, 2): 0.17057679358337216,
    ('spacecraft-lms-2', 0.004, 3): 0.16892072126504995,
    ('spacecraft-lms-2', 0.004, 4): 0.1703258623892986,
    ('spacecraft-lms-2', 0.004, 5): 0.17014806737630564,
    ('spacecraft-lms-2', 0.04, 1): 0.24602465218431924,
    ('spacecraft-lms-2', 0.04, 2): 0.18176966901780103,
    ('spacecraft-lms-2', 0.04, 3): 0.1816648506954418,
    ('spacecraft-lms-2', 0.04, 4): 0.1806765095942948,
    ('spacecraft-lms-2', 0.04, 5): 0.2464740942419832,
    ('spacecraft-lms-3', 0.0004, 1): 0.16689309487280576,
    ('spacecraft-lms-3', 0.0004, 2): 0.16685488044695546,
    ('spacecraft-lms-3', 0.0004, 3): 0.16683601395471973,
    ('spacecraft-lms-3', 0.0004, 4): 0.1668262846624984,
    ('spacecraft-lms-3', 0.0004, 5): 0.16684695829706056,
    ('spacecraft-lms-3', 0.004, 1): 0.1685589540571766,
    ('spacecraft-lms-3', 0.004, 2): 0.16701242705676303,
    ('spacecraft-lms-3', 0.004, 3): 0.1690853910037613,
    ('spacecraft-lms-3', 0.004, 4): 0.1666892607616799,
    ('spacecraft-lms-3', 0.004, 5): 0.1668562076848966,
    ('spacecraft-lms-3', 0.04, 1): 0.18117265552321132,
    ('spacecraft-lms-3', 0.04, 2): 0.18176966901780103,
    ('spacecraft-lms-3', 0.04, 3): 0.1816648506954418,
    ('spacecraft-lms-3', 0.04, 4): 0.1806765095942948,
    ('spacecraft-lms-3', 0.04, 5): 0.1822525668604423,
    ('dutch-roll-oscillation-added', 0.0004, 1): 0.12726964164003884,
    ('dutch-roll-oscillation-added', 0.0004, 2): 0.12726629996686564,
    ('dutch-roll-oscillation-added', 0.0004, 3): 0.12726034633533076,
    ('dutch-roll-oscillation-added', 0.0004, 4): 0.1272701326157519,
    ('dutch-roll-oscillation-added', 0.0004, 5): 0.12726587911782666,
    ('dutch-roll-oscillation-added', 0.004, 1): 0.12740908035124904,
    ('dutch-roll-oscillation-added', 0.004, 2): 0.12737874102464108,
    ('dutch-roll-oscillation-added', 0.004, 3): 0.127316883034971,
    ('dutch-roll-oscillation-added', 0.004, 4): 0.12741378516963742,
    ('dutch-roll-oscillation-added', 0.004, 5): 0.12736757565884754,
    ('dutch-roll-oscillation-added', 0.04, 1): 0.13567895597315138,
    ('dutch-roll-oscillation-added', 0.04, 2): 0.1356799359504564,
    ('dutch-roll-oscillation-added', 0.04, 3): 0.13487534009736737,
    ('dutch-roll-oscillation-added', 0.04, 4): 0.13570440202950648,
    ('dutch-roll-oscillation-added', 0.04, 5): 0.13491956012134837,
    ('dutch-roll-oscillation-classified', 0.0004, 1): 0.12726964164003884,
    ('dutch-roll-oscillation-classified', 0.0004, 2): 0.12726629996686564,
    ('dutch-roll-oscillation-classified', 0.0004, 3): 0.12726034633533076,
    ('dutch-roll-oscillation-classified', 0.0004, 4): 0.1272701326157519,
    ('dutch-roll-oscillation-classified', 0.0004, 5): 0.12726587911782666,
    ('dutch-roll-oscillation-classified', 0.004, 1): 0.12740908035124904,
    ('dutch-roll-oscillation-classified', 0.004, 2): 0.12737874102464108,
    ('dutch-roll-oscillation-classified', 0.004, 3): 0.127316883034971,
    ('dutch-roll-oscillation-classified', 0.004, 4): 0.12741378516963742,
    ('dutch-roll-oscillation-classified', 0.004, 5): 0.12736757565884754,
    ('dutch-roll-oscillation-classified', 0.04, 1): 0.13567895597315138,
    ('dutch-roll-oscillation-classified', 0.04, 2): 0.1356799359504564,
    ('dutch-roll-oscillation-classified', 0.04, 3): 0.13487534009736737,
    ('dutch-roll-oscillation-classified', 0.04, 4): 0.13570440202950648,
    ('dutch-roll-oscillation-classified', 0.04, 5): 0.13491956012134837,
}
# NOISE_SIGMA_C:end

#: (setting, what it is, diverged cells of 120, diverged per noise level, noise-free
#: reproductions changed of 8, rejections by test and fallbacks over the sweep), measured by
#: ``python research/noise_sweep.py --ablation``.
# ABLATION:begin
ABLATION = [('defaults (every check)', 'the install checks and the probation as shipped', 0,
             {0.0004: 0, 0.004: 0, 0.04: 0}, 0,
             {'fallback': 2, 'rejected by current': 8, 'rejected by validation': 115}),
            ('thesis only (section V-E)', 'pole/zero and convergence tests as the scenario sets them',  # noqa: E501
             46, {0.0004: 9, 0.004: 10, 0.04: 27}, 0, {}),
            ('thesis only + pole/zero reject + convergence', "the thesis's own tools, all switched on",  # noqa: E501
             12, {0.0004: 2, 0.004: 0, 0.04: 10}, 6, {}),
            ('without validation', 'output-error validation off', 12, {0.0004: 5, 0.004: 1, 0.04: 6},  # noqa: E501
             0, {'fallback': 73, 'rejected by current': 8, 'rejected by pole/zero check': 6}),
            ('looser validation (0.95)', "new model's output error below 0.95 x the current's", 0,
             {0.0004: 0, 0.004: 0, 0.04: 0}, 0,
             {'fallback': 12, 'rejected by current': 8, 'rejected by validation': 105}),
            ('without current-model test', 'current-model loop test off', 0,
             {0.0004: 0, 0.004: 0, 0.04: 0}, 0, {'fallback': 10, 'rejected by validation': 115}),
            ('without data test', 'identifier-data test off', 0, {0.0004: 0, 0.004: 0, 0.04: 0}, 0,
             {'fallback': 2, 'rejected by current': 8, 'rejected by validation': 115}),
            ('without stability margin', 'margin 0 (plain < 1)', 0, {0.0004: 0, 0.004: 0, 0.04: 0}, 0,  # noqa: E501
             {'fallback': 2, 'rejected by current': 8, 'rejected by validation': 115}),
            ('without probation (no fallback)', 'no fallback after installs', 2,
             {0.0004: 0, 0.004: 0, 0.04: 2}, 0,
             {'rejected by current': 8, 'rejected by validation': 115}),
            ('+ identified-model test (reject)', 'loop with the identified model must be stable', 0,
             {0.0004: 0, 0.004: 0, 0.04: 0}, 2,
             {'fallback': 2,
              'rejected by current': 8,
              'rejected by identified': 57,
              'rejected by validation': 110}),
            ('+ gain margin 2.5', 'input gain x [0.4, 2.5] must stay stable', 0,
             {0.0004: 0, 0.004: 0, 0.04: 0}, 4,
             {'fallback': 2,
              'rejected by current': 8,
              'rejected by gain margin': 110,
              'rejected by validation': 115})]
# ABLATION:end


def noise_data(name: str, fraction: float, supervisor=None, overrides=None) -> dict:
    """The scenario's data with white sensor noise ``fraction * y_amp`` (its own sensor errors
    kept; none at fraction 0), optional ``[supervisor]`` overrides (the ablation) and other
    tables' overrides ``{table: {key: value}}``."""
    d = copy.deepcopy(load_scenario(name).data)
    if fraction:
        d["sensor"] = {**d.get("sensor", {}), "noise_std": fraction * d["command"]["y_amp"]}
    if supervisor:
        d["supervisor"].update(supervisor)
    for table, keys in (overrides or {}).items():
        d.setdefault(table, {}).update(keys)
    return d


def noise_run(name: str, fraction: float, seed: int, supervisor=None, overrides=None) -> dict:
    """One cell of the noise sweep: the whole scenario with sensor noise, protective rules as
    the scenario sets them (off in the reproductions). Returns sigma_c (the scenario's own
    normalization, whole run), max |y|, the summary's verdict (``diverged``: the reason of
    :func:`equivsys.scenarios.verdict.divergence`, None when the record is stable), that verdict
    recomputed here from the record and the controller's limits (``recomputed``), and the
    supervisor's actions."""
    import warnings

    d = noise_data(name, fraction, supervisor, overrides)
    sc = validate(d, f"{name}+noise {fraction:g}")
    sim = build_simulation(sc, seed)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # overflow in a diverged record's metrics
        sim.run()
        rec, ctl, metrics = finish_closed_loop(sc, sim)
    lim = ctl.limits
    window = max(1, int(round(ctl.cfg.decision_interval_s / ctl.dt)))
    recomputed = divergence(rec.y, rec.y_com, rec.events,
                            verdict_y_limit(lim.y_limit, d["command"]["y_amp"]), window,
                            EXTREME_FACTOR * lim.loss_limit)
    counts: dict = {}
    for e in ctl.events:
        counts[e["kind"]] = counts.get(e["kind"], 0) + 1
        if e["kind"] == "rejected":  # "add-mode: validation: ...; current: ..." -> the tests
            for part in e["rule"].split(": ", 1)[-1].split("; "):
                key = "rejected by " + part.split(":")[0]
                counts[key] = counts.get(key, 0) + 1
    return {"sigma_c": float(metrics["sigma_c"]), "max_y": float(np.max(np.abs(rec.y))),
            "closed_loop_stable": bool(metrics["closed_loop_stable"]),
            "diverged": metrics["divergence"], "recomputed": recomputed,
            "events": counts, "u": rec.u.copy(),
            "windows": {k: float(v) for k, v in metrics.items()
                        if k.startswith("sigma_c_") and k.endswith("s")},
            "final_max_abs_z": float(metrics["closed_loop_max_abs_z"]),
            "mode_frequencies": [max(abs(np.angle(complex(*z))) for z in e["identified_poles"])
                                 / ctl.dt for e in ctl.events
                                 if e["kind"] == "add-mode" and e.get("identified_poles")],
            "event_times": [(e["kind"], float(e["t"])) for e in ctl.events]}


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
    lines += noise_markdown()
    return "\n".join(lines) + "\n"


def ablation_summary() -> str:
    """The ablation's reading, its numbers taken from :data:`ABLATION`."""
    rows = {label: (n, per, changed, acts) for label, _, n, per, changed, acts in ABLATION}

    def div(label):
        return rows[label][0] if label in rows else None

    base = div("defaults (every check)")
    parts = [f"With every check as shipped {base} cells diverge; the thesis's supervisor alone "
             f"(section V-E): {div('thesis only (section V-E)')}; with its own pole/zero and "
             "convergence tools switched on: "
             f"{div('thesis only + pole/zero reject + convergence')}."]
    for label, what in (("without validation", "the output-error validation"),
                        ("without probation (no fallback)", "the probation"),
                        ("without current-model test", "the current-model test"),
                        ("without data test", "the identifier-data test"),
                        ("without stability margin", "the stability margin")):
        if label in rows:
            n, _, changed, _ = rows[label]
            parts.append(f"Without {what}: {n} (noise-free reproductions changed: {changed}).")
    for label in ("looser validation (0.95)", "+ identified-model test (reject)",
                  "+ gain margin 2.5"):
        if label in rows:
            n, _, changed, _ = rows[label]
            parts.append(f"{label[0].upper() + label[1:]}: {n} (noise-free reproductions "
                         f"changed: {changed}).")
    parts.append("The validation refuses the equation-error identifiers' noise-biased modes "
                 "(eqs 2.38/2.69), which would otherwise be installed; the optional "
                 "identified-model and gain-margin tests are off by default because they "
                 "alter noise-free reproductions. spacecraft-model-building ships with the "
                 "current-model test off (it refuses the thesis's correct second add; "
                 "docs/chapter6.md), so that row changes nothing there; below the sweep's "
                 "noise levels that test does refuse wrong third modes (research/"
                 "recalibrate_table_6_1.py --stage F, table F6).")
    return " ".join(parts)


def noise_markdown() -> list:
    """The noise sweep's section of docs/faults.md."""
    pct = ", ".join(f"{100 * f:g} %" for f in NOISE_FRACTIONS)
    lines = ["", "## Noise sweep", "",
             f"Every scenario above with white sensor noise at {pct} of its command amplitude "
             f"y_amp, seeds {NOISE_SEEDS[0]} to {NOISE_SEEDS[-1]}, over its whole duration, "
             "protective rules as the scenario sets them (off in the reproductions): what "
             "keeps these runs from diverging is the model-update path alone. "
             "`tests/faults/test_fault_matrix.py` runs every cell and asserts that it does not "
             "diverge (the cells listed below excepted) and that its sigma_c is the one "
             "pinned here. A record is diverged when it has a loss-of-control event, or max "
             "|y| above y_limit (the controller's; where that is infinite, as in every "
             "scenario here, the derived default 10 y_amp), or RMS(y_com - y) over each of "
             "the last two decision intervals above 2 x that of the interval before and above "
             "the command's: the verdict behind `closed_loop_stable` in summary.json "
             "(`equivsys.scenarios.verdict`, docs/reliability.md), recomputed here from "
             "each record. The table gives "
             "sigma_c of the whole run in the scenario's normalization (`[merit]`); measured "
             "by `python research/noise_sweep.py`.", "",
             "| scenario | noise | " + " | ".join(f"seed {s}" for s in NOISE_SEEDS) + " |",
             "|---|---|" + "---|" * len(NOISE_SEEDS)]
    for name in SCENARIOS:
        for f in NOISE_FRACTIONS:
            cells = []
            for seed in NOISE_SEEDS:
                v = NOISE_SIGMA_C.get((name, f, seed))
                cells.append("—" if v is None else f"{v:.4g}")
            div = [str(seed) for seed in NOISE_SEEDS if (name, f, seed) in NOISE_DIVERGED]
            mark = f" (diverges: seed {', '.join(div)})" if div else ""
            lines.append(f"| {name} | {100 * f:g} %{mark} | " + " | ".join(cells) + " |")
    if NOISE_DIVERGED:
        lines += ["", "Cells that diverge:", ""]
        for name, why in NOISE_DIVERGED_WHY.items():
            cells = [(f, seed, kind) for (n2, f, seed), kind in NOISE_DIVERGED.items()
                     if n2 == name]
            if cells:
                lines.append(f"- `{name}`, {len(cells)} cells ("
                             + ", ".join(sorted({k for _, _, k in cells}))
                             + f"): {why}.")
    lines += ["", "### What holds spacecraft-mimo", "", mimo_start() + "."]
    if INITIAL:
        lines += ["", "The search (`python research/noise_sweep.py --initial`): the initial "
                  "design's weight rho_C and the probation's |u| ratio (1e9: off), the initial "
                  "loop's spectral radius per sample with the true plant, the noise-free run "
                  "(sigma_c per output over 100-150, the reproduction's number; modes "
                  "installed; fallbacks) and the noise cells of this scenario that diverge.",
                  "", "| rho_C (initial) | fallback_u_ratio | radius | noise-free sigma_c "
                  "100-150 | installed | fallbacks | diverged of 15 |",
                  "|---|---|---|---|---|---|---|"]
        for (rho, fu), (rad, sig, adds, fbs, div) in INITIAL.items():
            lines.append(f"| {rho:g} | {fu:g} | {rad:.6f} | {sig:.3f} | {adds} | {fbs} | "
                         f"{div} |")
    if STEPS:
        ranked = sorted(((k, v) for k, v in STEPS.items() if len(v[0]) == 2 and v[2] < 1.0),
                        key=lambda kv: kv[1][1])
        lines += ["", "At the chosen start (rho_C = 1, the |u| test off) the stage step sizes "
                  "were searched again: factors on the stage-1 / stage-2 mu_alpha (3.0, 7.0) "
                  "and mu_beta (.0015, .003) of the rho_C = 100 calibration, "
                  f"{len(STEPS)} settings, {len(ranked)} of them with both modes installed "
                  "and the final loop stable with the true plant. The best by sigma_c (ten at "
                  "most) among those whose modes are within 2 % of the thesis's 1.04 and 2 % "
                  "of 2.52 rad/unit, and the shipped one (marked):", "",
                  "| mu_alpha factors | mu_beta factors | modes installed (rad/unit) | "
                  "noise-free sigma_c 100-150 | final loop max abs z |", "|---|---|---|---|---|"]
        near = [(k, v) for k, v in ranked
                if abs(v[0][0] / 1.04 - 1) <= 0.02 and abs(v[0][1] / 2.52 - 1) <= 0.02]
        shown = near[:10] + [kv for kv in STEPS.items() if kv[0] == SHIPPED_STEPS
                             and kv not in near[:10]]
        for (a1, a2, b1, b2), (freqs, sig, z) in shown:
            mark = " (shipped)" if (a1, a2, b1, b2) == SHIPPED_STEPS else ""
            lines.append(f"| {a1:g}, {a2:g}{mark} | {b1:g}, {b2:g} | "
                         f"{', '.join(f'{w:.3f}' for w in freqs)} | {sig:.3f} | {z:.6f} |")
    if LONG:
        lines += ["", "The start is itself slightly unstable on the true plant (the radius "
                  "above), so it holds for the scenario's 150 units but not indefinitely "
                  "when every mode is refused: the scenario over 1500 units, seed 1 "
                  "(`python research/noise_sweep.py --initial`):", "",
                  "| noise | max abs y | verdict | modes installed |", "|---|---|---|---|"]
        for f, (ymax, why, adds) in LONG.items():
            verdict = (why or "stable").replace("|", "\\|")
            lines.append(f"| {100 * f:g} % | {ymax:.3g} | {verdict} | {adds} |")
    if ABLATION:
        lines += ["", "### Which check does the work", "",
                  "The sweep again with one setting changed at a time (`python "
                  "research/noise_sweep.py --ablation`): diverged cells of "
                  f"{len(SCENARIOS) * len(NOISE_FRACTIONS) * len(NOISE_SEEDS)}, per noise "
                  "level, the noise-free reproductions whose run changes (of "
                  f"{len(SCENARIOS)}), and over the sweep the refusals by each install test "
                  "and the fallbacks of the probation.", "",
                  "| setting | what | diverged | " + " | ".join(
                      f"{100 * f:g} %" for f in NOISE_FRACTIONS)
                  + " | noise-free changed | refusals and fallbacks |",
                  "|---|---|---|" + "---|" * len(NOISE_FRACTIONS) + "---|---|"]
        for label, what, n, per, changed, acts in ABLATION:
            a = ", ".join(f"{k.replace('rejected by ', '')} {v}" for k, v in sorted(
                acts.items())) or "—"
            lines.append(f"| {label} | {what} | {n} | " + " | ".join(
                str(per[f]) for f in NOISE_FRACTIONS) + f" | {changed} | {a} |")
        lines += ["", ablation_summary()]
    return lines


if __name__ == "__main__":
    print(markdown(), end="")
