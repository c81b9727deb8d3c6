"""Tutorial 3: an adaptive controller for your own model.

The plant is none of the thesis's examples: a lightly damped oscillator (natural frequency
2 rad/s, damping ratio .02, DC gain 1). You know its nominal model; the true plant loses half
of its actuator gain midway through the run, and the sensor adds white noise of .4 % of the
command amplitude. We

1. write the nominal model (a python-control transfer function; an equivsys or scipy system
   works the same, continuous or discrete) and list its modes;
2. build the controller with ``AdaptiveController.for_model`` and read the settings it derived
   from the model (``plan_for_model``);
3. run it one sample at a time against a plant simulated in plain numpy, as on a rig;
4. run the same set-up as a scenario file (``oscillator-gain-loss``: the nominal model in
   ``[model]``, the true plant in ``[plant]``) for seeds 1 to 5, check that the loop tracks as
   well after the failure as before it, and compare with no adaptation;
5. draw the figures;
6. use ``known_modes`` for a model with a mode you do not trust.

Run it with ``python docs/tutorials/03_controller_for_your_model.py`` (it needs
python-control: ``pip install -e '.[interop]'``; the ``[dev]`` install of ``make test`` has
it). Figures go to the folder
named by the environment variable ``EQUIVSYS_TUTORIAL_OUT`` (default: ``_out`` next to this
file).
"""

# %% [1] The nominal model
# 4 / (s^2 + .08 s + 4): one lightly damped mode. nominal_modes numbers the modes of a model by
# natural frequency (the numbers known_modes takes, section 6).
import os
from pathlib import Path

import control
import numpy as np

from equivsys import AdaptiveController
from equivsys.controller.for_model import nominal_modes, plan_for_model

HERE = Path(__file__).resolve().parent
OUT = Path(os.environ.get("EQUIVSYS_TUTORIAL_OUT", HERE / "_out"))
OUT.mkdir(parents=True, exist_ok=True)

G = control.tf([4.0], [1.0, 0.08, 4.0])
DT = 0.05  # 20 Hz
Y_AMP = 1.0  # command amplitude, output units
for m in nominal_modes(G, DT):
    print(f"mode {m.number}: {m.label}, omega {m.omega:.3f} rad/s, zeta {m.zeta:.3f}")

# %% [2] The controller, and what it derived
# for_model discretizes the model (zero-order hold), designs the chapter V compensator with
# weights scaled by the model's gain (so the design does not depend on the units of u and y),
# scales the identifier by the command amplitude and the control it needs, times the
# supervisor by the slowest mode, and switches the protective rules of section V-E.3 on.
# Every mode is known here, so the identifier is an LMS with the denominator held, and the
# supervisor re-estimates Gamma (section VI-A, figure V-3) when sigma_c exceeds its goal.
# The goal is calibrated on the command the loop will follow (here the eq 6.13 pulse): 1.25
# times the sigma_c the nominal design achieves on the nominal model, so an exact model is left
# alone (equivsys.controller.calibrate). sigma_c is measured since the last change (eq 5.34):
# a fault after a long good stretch shows slowly. ``merit_window_s=`` (here it could be the
# command's 25 s period) measures it over a sliding window instead, the goal calibrated on the
# same window, so that the supervisor sees a fault within that span.
from equivsys.sim.signals import command_pulse, sample_times  # noqa: E402

T_END, T_FAIL = 400.0, 200.0
t = sample_times(1 / DT, T_END)
y_com = command_pulse(t, Y_AMP, 0.25)  # the three-level pulse of eq 6.13, 25 s period
plan = plan_for_model(G, DT, y_amp=Y_AMP, command=y_com)
sup = plan.supervisor
print(f"model gain g = {plan.gain:.3f}; rho_C = {plan.design['rho_regulator']:.3g}, "
      f"rho_K = {plan.design['rho_filter']:.3g}")
print(f"regulator poles |z| = {np.abs(plan.compensator.regulator_poles()).round(4).tolist()}, "
      f"estimator poles |z| = {np.abs(plan.compensator.estimator_poles()).round(4).tolist()}")
print(f"identifier: {type(plan.identifier).__name__}, y_scale = {Y_AMP}, "
      f"u_scale = u_ref = {plan.u_ref:.3f}, mu = {plan.mu:.4f} (normalized units)")
print(f"T_ref = {plan.time_scale:.3f} s: decisions every {sup.decision_interval_s:.2f} s, "
      f"first change after {sup.wait_s:.1f} s, later ones {sup.rewait_s:.1f} s apart")
print(f"nominal sigma_c {plan.nominal_sigma_c:.4f}: goal {sup.sigma_c_goal:.4f}")
ctl = AdaptiveController.for_model(G, DT, y_amp=Y_AMP, command=y_com)
print(f"limits: {ctl.limits}")

# %% [3] Sample by sample, as on a rig
# The controller sees only measurements: each sample, step(y, y_com) returns the control to
# hold until the next one. Here the "rig" is the true plant simulated in numpy: the nominal
# model until t = 200 s, then half the actuator gain; the sensor adds white noise.
true = control.c2d(control.ss(G), DT, "zoh")
Phi, Gam, H = (np.asarray(a, float) for a in (true.A, true.B, true.C))
rng = np.random.default_rng(2024)
x = np.zeros(Phi.shape[0])
y_rig, u_rig = np.empty(t.size), np.empty(t.size)
for k in range(t.size):
    y = float(H[0] @ x) + 0.004 * Y_AMP * rng.standard_normal()
    u = ctl.step([y], [y_com[k]])
    gain = 1.0 if t[k] < T_FAIL else 0.5
    x = Phi @ x + Gam[:, 0] * gain * u[0]
    y_rig[k], u_rig[k] = y, u[0]
e = y_com - y_rig
n = t.size


def rms(a):
    return float(np.sqrt(np.mean(a ** 2)))


print(f"rig run: RMS(y_com - y) {rms(e[n // 4: n // 2]):.4f} over 100-200 s, "
      f"{rms(e[3 * n // 4:]):.4f} over 300-400 s; "
      f"decisions {[(ev['kind'], round(ev['t'], 1)) for ev in ctl.events]}")

# %% [4] The same as a scenario file, seeds 1 to 5
# oscillator-gain-loss.toml gives the nominal model in [model] (the controller is
# for_model's), the true plant in [plant] with its fault, the sensor noise and the command; no
# [supervisor], [design] or [identifier] table. The acceptance: RMS(y_com - y) over the last
# 25 % of the run at most 1.5 times its value over the 25 % before the failure.
from equivsys.scenarios import load_scenario, run_scenario, validate  # noqa: E402

sc = load_scenario("oscillator-gain-loss")
fixed = validate(sc.data | {"supervisor": {"logic": "none"}}, "no adaptation")
results = {}
print("seed  ratio (adaptive)  ratio (no adaptation)  first update")
for seed in range(1, 6):
    res = run_scenario(sc, seed=seed)
    ref = run_scenario(fixed, seed=seed)
    ratio, ratio0 = (r.metrics["rms_sensor_error_300_400s"]
                     / r.metrics["rms_sensor_error_100_200s"] for r in (res, ref))
    first = next(ev["t"] for ev in res.events if ev["kind"] == "update-model")
    print(f"{seed:4d}  {ratio:16.3f}  {ratio0:21.3f}  {first:9.1f} s")
    assert ratio <= 1.5 < ratio0, seed
    results[seed] = res
# Where the output settles: the plant output once a pulse has lasted 2 s, as a fraction of
# the command, before the failure, between the failure and the first update, and at the end.
rec = results[1].record
first = next(ev["t"] for ev in results[1].events if ev["kind"] == "update-model")
lag = int(round(2.0 / DT))
held = np.zeros(rec.t.size, bool)
held[lag:] = (rec.y_com[lag:, 0] != 0) & (rec.y_com[lag:, 0] == rec.y_com[:-lag, 0])
level = rec.y_plant[:, 0] / np.where(rec.y_com[:, 0] != 0, rec.y_com[:, 0], 1.0)
for name, lo, hi in (("before the failure", 0.0, T_FAIL), ("failed, old compensator", T_FAIL,
                                                           first), ("last 25 %", 300.0, T_END)):
    w = held & (rec.t >= lo) & (rec.t < hi)
    print(f"settled output / command, {name}: {np.mean(level[w]):.3f}")

# %% [5] Figures
# The response and the figures of merit of seed 1 (equivsys.report), the DC gain the LMS
# identifies (the sum of its numerator over one minus the sum of its denominator, at each
# decision tick) against the plant's, and the rig run.
from equivsys.report.figures import (  # noqa: E402
    closed_loop_figures,
    save_figure,
    traces_figure,
)


def save(fig, name):
    path = save_figure(fig, OUT / name)
    print(f"wrote {path}")


for name, fig in closed_loop_figures(results[1]).items():
    save(fig, f"oscillator_{name}.png")
tr = results[1].trace
th = np.array(list(tr["theta"]))
dc = th[:, 2:].sum(axis=1) / (1.0 - th[:, :2].sum(axis=1))
tt = np.array(list(tr["t"]))
save(traces_figure(tt, [("identified (LMS)", dc),
                        ("plant", np.where(tt < T_FAIL, 1.0, 0.5))],
                   xlabel="t [s]", ylabel="DC gain [–]",
                   title="the LMS numerator, as a DC gain (section VI-A)",
                   marks=[(T_FAIL, "actuator failure")]
                   + [(ev["t"], "update-model") for ev in results[1].events
                      if ev["kind"] == "update-model"][:1]),
     "oscillator_dc_gain.png")
save(traces_figure(t, [("y_com", y_com), ("y (sensor)", y_rig)], xlabel="t [s]",
                   ylabel="output y [–]", title="the rig loop of section 3", steps=["y_com"],
                   marks=[(T_FAIL, "actuator failure")]), "oscillator_rig.png")

# %% [6] A mode you do not trust: known_modes
# With two modes in the nominal model and only the first trusted, known_modes=[1] designs the
# first compensator on mode 1 alone and lets the IMLMS add the other (figure V-4), starting
# from the nominal model's guess for it. for_model refuses the split when that compensator
# would not hold the whole nominal model: here the 6 rad/s mode matters.
from equivsys.systems import modal_plant  # noqa: E402

two = modal_plant([{"omega": 2.0, "zeta": 0.02, "b": 4.0, "h": 1.0},
                   {"omega": 6.0, "zeta": 0.05, "b": 18.0, "h": 1.0}])
print([(m.number, m.label) for m in nominal_modes(two, DT)])
try:
    AdaptiveController.for_model(two, DT, y_amp=Y_AMP, known_modes=[1])
except ValueError as exc:
    print(f"refused: {exc}")
soft = AdaptiveController.for_model(two, DT, y_amp=Y_AMP, known_modes=[1],
                                    design={"rho_filter": 100.0, "rho_regulator": 1.0})
print(f"with a softer design: {type(soft.identifier).__name__} over mode 1, "
      f"{soft.cfg.logic} logic, up to {soft.cfg.n_max} mode(s) to add")
