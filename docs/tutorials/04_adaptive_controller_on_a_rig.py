"""Tutorial 4: the adaptive controller on a real rig — a loop template.

On a rig nobody calls a simulator: your code reads the sensors, calls
``AdaptiveController.step(y, y_com)`` once per sample, writes the actuators and keeps time.
This tutorial is that loop, written so it can be copied: one function, ``run_rig``, that

1. keeps a fixed sample period on a monotonic clock and counts the samples whose computation
   overran it;
2. enforces the rig's own safety limits, independently of the controller's (a hard actuator
   clamp, an output envelope that trips to a safe state, a stop when the controller declares
   loss of control);
3. writes a checkpoint (``save_state``) at a fixed interval, atomically, so a restart resumes
   the identifier, the supervisor and the compensator where they were;
4. logs what you need afterwards: every sample (t, y, y_com, u, compute time, whether the
   reading was skipped), the controller's events, and its decision-tick figures of merit.

So that the test suite can run it, the rig here is simulated: the helicopter of section VI-A
(eq 6.1) with its 50 % actuator failure at 25 s, behind the same small interface a real rig
driver would have (``read``, ``write``, ``safe``). The clock is simulated too; on hardware,
pass ``RealClock()``.

Run it with ``python docs/tutorials/04_adaptive_controller_on_a_rig.py``. Figures and logs go
to the folder named by the environment variable ``EQUIVSYS_TUTORIAL_OUT`` (default: ``_out``
next to this file).
"""

# %% [1] The rig interface and the clocks
# A rig driver needs three calls: read() the measured outputs, write(u) the actuator
# commands, safe() put the actuators in their safe state. SimulatedRig wraps equivsys's own
# plant and sensor (exact zero-order hold, the scenario's faults and noise); replace it by
# your driver. The clock gives the time and waits for the next sample; the simulated clock
# does not sleep.
import copy
import csv
import json
import os
import time
from pathlib import Path

import numpy as np
from matplotlib.figure import Figure

from equivsys.controller import AdaptiveController
from equivsys.scenarios import build_controller, load_scenario, validate
from equivsys.scenarios.build import build_command, build_plant_and_sensor

HERE = Path(__file__).resolve().parent
OUT = Path(os.environ.get("EQUIVSYS_TUTORIAL_OUT", HERE / "_out"))
OUT.mkdir(parents=True, exist_ok=True)


def save(fig, name):
    path = OUT / name
    fig.savefig(path, dpi=100)
    print(f"wrote {path}")


class SimulatedRig:
    """A plant and sensor behind a rig driver's interface: read, write, safe."""

    def __init__(self, scenario, seed):
        self.plant, self.sensor = build_plant_and_sensor(scenario, seed)
        self.dt = self.plant.dt

    def read(self):
        return self.sensor.measure(self.plant.output(), self.plant.t)

    def write(self, u):
        self.plant.step(u)  # hold u for one sample period

    def safe(self):
        pass  # a real rig: actuators to their safe position, brakes on, power off


class RealClock:
    """Wall-clock time; wait() sleeps until the given instant."""

    def now(self):
        return time.monotonic()

    def wait_until(self, t):
        delay = t - time.monotonic()
        if delay > 0:
            time.sleep(delay)


class SimulatedClock:
    """Time advances by itself to each sample instant: the loop runs as fast as it can."""

    def __init__(self):
        self.t = 0.0

    def now(self):
        return self.t

    def wait_until(self, t):
        self.t = max(self.t, t)


# %% [2] The controller, with its protective rules on
# The thesis's scenario file switches the protective rules of section V-E.3 off, to reproduce
# the thesis; on a rig you want them on. We take the scenario, turn them on and give the
# actuator its real range (u_limit); y_limit and loss_limit are derived from the command
# amplitude when not given (equivsys.controller.limits).
data = copy.deepcopy(load_scenario("helicopter-failure").data)
data["supervisor"].update(protect=True, u_limit=8.0)
data["sampling"]["duration_s"] = 150.0
scenario = validate(data, "helicopter on the rig")
ctl = build_controller(scenario)
print(f"dt = {ctl.dt} s; limits in force: {ctl.limits}")

# The first step() compiles the controller's per-sample kernel (a second or so; cached on
# disk for the next process). Do that before the loop starts, on a copy, so that the first
# real sample is on time.
warm = AdaptiveController.from_state_dict(ctl.state_dict())
warm.step([0.0], [0.0])

rig = SimulatedRig(scenario, seed=1)
t_rec = np.arange(int(round(150.0 / ctl.dt))) * ctl.dt
y_com_rec = build_command(scenario, t_rec, 1)  # the command schedule (eq 6.13)

# %% [3] The loop
# One sample: wait for the sample instant, read, check the reading against the rig's
# envelope, step the controller, clamp, write, log. The rig's limits are separate from the
# controller's on purpose: the clamp holds even if a configuration is wrong, and the
# envelope trips to safe() before anything else runs. A checkpoint is written every
# checkpoint_s of rig time; save_state writes a temporary file and renames it, so a power cut
# leaves the previous checkpoint intact.
U_HARD = 10.0  # the actuator's physical range, |u| <= U_HARD
Y_ENVELOPE = 10.0  # beyond this the rig trips, whatever the controller thinks


def run_rig(ctl, rig, clock, y_com_rec, log_dir, checkpoint_s=30.0, k_start=0, k_stop=None):
    """Run samples k_start .. k_stop - 1; returns the per-sample log and why it stopped."""
    dt = ctl.dt
    k_stop = len(y_com_rec) if k_stop is None else k_stop
    log = {"t": [], "y": [], "y_com": [], "u": [], "compute_s": [], "skipped": []}
    overruns, reason = 0, "end of schedule"
    t0 = clock.now() - k_start * dt
    next_checkpoint = (k_start * dt // checkpoint_s + 1) * checkpoint_s
    for k in range(k_start, k_stop):
        clock.wait_until(t0 + k * dt)
        y = np.atleast_1d(rig.read())
        y_com = y_com_rec[k]
        if not np.all(np.abs(y[np.isfinite(y)]) <= Y_ENVELOPE):
            rig.safe()
            reason = f"output envelope exceeded at t = {k * dt:.2f} s"
            break
        skipped_before = ctl.skipped
        c0 = time.perf_counter()
        u = ctl.step(y, y_com)
        compute = time.perf_counter() - c0
        if compute > dt:
            overruns += 1
        u = np.clip(u, -U_HARD, U_HARD)
        rig.write(u)
        for key, val in (("t", k * dt), ("y", y[0]), ("y_com", y_com[0]), ("u", u[0]),
                         ("compute_s", compute), ("skipped", ctl.skipped > skipped_before)):
            log[key].append(val)
        if (k + 1) * dt >= next_checkpoint:
            ctl.save_state(log_dir / f"checkpoint-{k + 1:06d}.json")
            next_checkpoint += checkpoint_s
        if ctl.stopped:
            rig.safe()
            reason = f"the controller declared loss of control at t = {k * dt:.2f} s"
            break
    return log, reason, overruns


log_dir = OUT / "rig"
log_dir.mkdir(exist_ok=True)
log, reason, overruns = run_rig(ctl, rig, SimulatedClock(), y_com_rec, log_dir)
comp_ms = 1e3 * np.array(log["compute_s"])
print(f"stopped: {reason}; {len(log['t'])} samples")
print(f"step() time per sample: median {np.median(comp_ms):.3f} ms, 99th percentile "
      f"{np.percentile(comp_ms, 99):.3f} ms, max {comp_ms.max():.3f} ms; budget "
      f"{1e3 * ctl.dt:.0f} ms, overruns {overruns}")

# %% [4] What to log
# Per sample: the CSV below. Per event (a mode added, a compensator installed or refused, a
# protective rule, a skipped reading): ctl.events, as JSON. Per decision tick: ctl.trace, the
# figures of merit sigma_LMS, sigma_I and sigma_c of section V-E.2 and the estimates.
samples = log_dir / "samples.csv"
with samples.open("w", newline="") as f:
    w = csv.writer(f)
    w.writerow(["t [s]", "y [–]", "y_com [–]", "u [–]", "compute [s]", "skipped"])
    w.writerows(zip(*log.values(), strict=True))
print(f"wrote {samples}")
events = log_dir / "events.json"
events.write_text(json.dumps(ctl.events, indent=1, default=float))
print(f"wrote {events}")
for ev in ctl.events:
    extra = {k: v for k, v in ev.items() if k not in ("t", "kind")}
    print(f"  t = {ev.get('t', float('nan')):7.2f} s  {ev.get('kind')}  {extra}")
slow = [(t, c) for t, c in zip(log["t"], comp_ms, strict=True) if c > 5.0]
print("samples whose step() took more than 5 ms (decision instants with a redesign):",
      ", ".join(f"t = {t:.2f} s ({c:.0f} ms)" for t, c in slow) or "none")
tr = {key: np.array(list(v)) for key, v in ctl.trace.items()}

fig = Figure(figsize=(7, 6), layout="constrained")
ax1, ax2, ax3 = fig.subplots(3, 1, sharex=True)
ax1.plot(log["t"], log["y_com"], "k:", lw=0.8, label="y_com")
ax1.plot(log["t"], log["y"], lw=0.9, label="y")
ax1.set_ylabel("y [–]")
ax1.legend(loc="upper right")
ax2.step(log["t"], log["u"], where="post", lw=0.8)
ax2.axhline(U_HARD, color="r", lw=0.6)
ax2.axhline(-U_HARD, color="r", lw=0.6)
ax2.set_ylabel("u [–]")
ax3.semilogy(tr["t"], tr["sigma_c"], label="sigma_c")
ax3.semilogy(tr["t"], tr["sigma_lms"], label="sigma_LMS")
ax3.set_ylabel("figures of merit")
ax3.set_xlabel("t [s]")
ax3.legend(loc="upper right")
for ev in ctl.events:
    for ax in (ax1, ax2, ax3):
        ax.axvline(ev.get("t", np.nan), color="grey", lw=0.5, ls="--")
fig.suptitle("the rig run: actuator at half effectiveness from t = 25 s")
save(fig, "rig_run.png")

fig = Figure(figsize=(6, 3), layout="constrained")
ax = fig.subplots()
ax.hist(comp_ms, bins=60)
ax.axvline(1e3 * ctl.dt, color="r", label="sample period")
ax.set_xscale("log")
ax.set_xlabel("step() computation per sample [ms]")
ax.set_ylabel("samples")
ax.legend()
save(fig, "timing.png")

# %% [5] Restart from a checkpoint
# Say the rig computer restarted after the 60 s checkpoint while the rig itself went on
# (here: a second simulated rig run to that instant by a controller that never stopped).
# load_state restores the controller exactly; from there the resumed controller computes
# the same control as the one that never stopped.
ckpt = log_dir / "checkpoint-001200.json"
resumed = AdaptiveController.load_state(ckpt)
k_resume = resumed.k
print(f"resumed at sample {k_resume} from {ckpt.name}")
rig2 = SimulatedRig(scenario, seed=1)
log_a, _, _ = run_rig(build_controller(scenario), rig2, SimulatedClock(), y_com_rec,
                      log_dir, checkpoint_s=1e9, k_stop=k_resume)
log_b, _, _ = run_rig(resumed, rig2, SimulatedClock(), y_com_rec, log_dir, checkpoint_s=1e9,
                      k_start=k_resume, k_stop=k_resume + 400)
same = np.array_equal(log_b["u"], log["u"][k_resume:k_resume + 400])
print(f"the resumed controller's next 400 controls equal the uninterrupted run's: {same}")
