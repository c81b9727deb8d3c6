"""Tutorial 2: an LQG compensator for your plant, with python-control objects in and out.

You have a plant model as a python-control ``StateSpace`` (from first principles, from a
vendor, or identified as in tutorial 1). We

1. discretize it with a zero-order hold (python-control's ``c2d`` and equivsys's
   ``discretize`` give the same matrices);
2. design the suboptimal LQG compensator of chapter V: the steady Kalman gain ``K``
   (process-noise weight rho_K), the regulator gain ``C`` (output weight rho_C) and the
   set-point gain ``F`` that makes the output follow a constant command;
3. get the compensator back as a python-control ``StateSpace`` from ``[y, y_com]`` to ``u``
   (eqs 6.6/6.7) and close the loop with python-control's own ``feedback``;
4. check the closed loop: its poles are the regulator's and the filter's (the separation
   principle), the step follows the command, and the loop has gain and phase margins;
5. see what the output weight trades: tighter tracking against a larger input;
6. read a compensator back from python-control (``Compensator.from_control``).

Run it with ``python docs/tutorials/02_lqg_with_python_control.py`` (it needs
python-control: ``pip install -e '.[interop]'``; the ``[dev]`` install of ``make test`` has
it). Figures go to the
folder named by the environment variable ``EQUIVSYS_TUTORIAL_OUT`` (default: ``_out`` next
to this file).
"""

# %% [1] The plant, as python-control sees it
# A flexible arm: a 1 rad/s mode with 2 % damping and a 3 rad/s mode with 1 % damping, one
# actuator, one sensor; each mode contributes s-domain residue w^2 / (s^2 + 2 zeta w s + w^2).
# Sampled at 10 Hz through a zero-order hold.
import os
from pathlib import Path

import control
import numpy as np
from matplotlib.figure import Figure

from equivsys.models import StateSpace, discretize

HERE = Path(__file__).resolve().parent
OUT = Path(os.environ.get("EQUIVSYS_TUTORIAL_OUT", HERE / "_out"))
OUT.mkdir(parents=True, exist_ok=True)


def save(fig, name):
    path = OUT / name
    fig.savefig(path, dpi=100)
    print(f"wrote {path}")


s = control.tf("s")
plant_tf = 0.6 * 1.0 / (s**2 + 2 * 0.02 * 1.0 * s + 1.0) + 0.4 * 9.0 / (s**2 + 2 * 0.01 * 3.0 * s
                                                                          + 9.0)
plant = control.ss(plant_tf)
dt = 0.1
plant_d = control.c2d(plant, dt, "zoh")
print(f"continuous poles: {np.round(control.poles(plant), 4)}")
print(f"{plant_d.nstates} states, dt = {plant_d.dt} s")

# The same hold computed by equivsys (exact ZOH by the matrix exponential, section II-A):
ours = discretize(StateSpace.from_control(plant), dt)
print("c2d and equivsys.discretize agree:",
      np.allclose(ours.A, plant_d.A) and np.allclose(ours.B, plant_d.B))

# %% [2] Design: Kalman filter, regulator, set point
# design_compensator takes the discrete python-control system directly (its D must be zero:
# the compensator of eqs 6.6/6.7 has no feed-through). rho_K weights the process noise
# against a unit measurement noise (eq 5.14); rho_C weights the output against a unit input
# (eq 5.6); F makes y follow a constant y_com.
from equivsys.design import design_compensator  # noqa: E402

rho_K, rho_C = 10.0, 30.0
comp = design_compensator(plant_d, rho_K, rho_C)
print(f"compensator: n={comp.n}, m={comp.m}, r={comp.r}; stable design: {comp.is_stable()}")
print(f"K = {np.round(comp.K.ravel(), 4)}")
print(f"C = {np.round(comp.C.ravel(), 4)}")
print(f"F = {np.round(comp.F.ravel(), 4)}")

# %% [3] The compensator back in python-control, and the loop closed there
# comp.to_control(dt) is the state space from [y, y_com] to u. Its first input column is the
# feedback path, its second the command path; u = G_y y + G_r y_com, so the loop is a
# positive feedback of G_y around the plant.
K_ss = comp.to_control(dt)
G_y, G_r = K_ss[0, 0], K_ss[0, 1]
closed = control.feedback(plant_d, G_y, sign=1) * G_r  # y_com -> y
print(f"closed loop: {closed.nstates} states, dt = {closed.dt}")

# %% [4] Check the closed loop
# Separation principle: the closed-loop poles are those of Phi - Gamma C (the regulator) and
# Phi - K H (the filter), which is what comp.closed_loop_poles() returns.
cl_poles = np.sort_complex(control.poles(closed))
sep = np.sort_complex(comp.closed_loop_poles())
print(f"largest closed-loop pole radius {np.max(np.abs(cl_poles)):.4f}")
print("python-control's loop has the separation-principle poles:",
      all(np.min(np.abs(cl_poles - p)) < 1e-6 for p in sep))
print(f"DC gain y_com -> y: {control.dcgain(closed):.6f} (1 means the output follows)")

gm, pm, *_ = control.stability_margins(-G_y * plant_d)
print(f"gain margin {20 * np.log10(gm):.1f} dB, phase margin {pm:.1f} deg")

t = np.arange(0, 30, dt)
resp_y = control.forced_response(closed, T=t, U=np.ones_like(t))
resp_u = control.forced_response(G_r + G_y * closed, T=t, U=np.ones_like(t))  # u = G_r r + G_y y
open_resp = control.forced_response(plant_d, T=t, U=np.ones_like(t) / control.dcgain(plant_d))

fig = Figure(figsize=(7, 4.5), layout="constrained")
ax1, ax2 = fig.subplots(2, 1, sharex=True)
ax1.plot(t, open_resp.outputs, color="grey", lw=0.8, label="open loop, scaled input")
ax1.plot(t, resp_y.outputs, label="closed loop")
ax1.axhline(1.0, color="k", ls=":", lw=0.8)
ax1.set_ylabel("y [–]")
ax1.legend(loc="lower right")
ax2.step(t, resp_u.outputs, where="post")
ax2.set_ylabel("u [–]")
ax2.set_xlabel("t [s]")
fig.suptitle(f"unit command step, rho_K = {rho_K:g}, rho_C = {rho_C:g}")
save(fig, "step.png")

w = np.logspace(-1, np.log10(np.pi / dt), 400)
L = (-G_y * plant_d)(np.exp(1j * w * dt))
fig = Figure(figsize=(7, 4.5), layout="constrained")
ax1, ax2 = fig.subplots(2, 1, sharex=True)
ax1.semilogx(w, 20 * np.log10(np.abs(L)))
ax1.axhline(0, color="k", lw=0.8)
ax1.set_ylabel("|L| [dB]")
ax2.semilogx(w, np.degrees(np.unwrap(np.angle(L))))
ax2.axhline(-180, color="k", lw=0.8)
ax2.set_ylabel("phase of L [deg]")
ax2.set_xlabel("frequency [rad/s]")
fig.suptitle("loop gain L = -G_y P at the plant input")
save(fig, "loop_gain.png")

# %% [5] What the weights trade
# A larger rho_C weights the output error more against the input: the output follows the
# command more tightly and the input peaks higher. The table prints the regulator's largest
# pole radius |eig(Phi - Gamma C)| and the input's peak for three weights.
fig = Figure(figsize=(7, 3.2), layout="constrained")
ax1, ax2 = fig.subplots(1, 2)
print(" rho_C   regulator pole radius   peak |u|")
for rc in (1.0, 30.0, 1000.0):
    c = design_compensator(plant_d, rho_K, rc)
    ks = c.to_control(dt)
    cl = control.feedback(plant_d, ks[0, 0], sign=1) * ks[0, 1]
    yr = control.forced_response(cl, T=t, U=np.ones_like(t)).outputs
    ur = control.forced_response(ks[0, 1] + ks[0, 0] * cl, T=t, U=np.ones_like(t)).outputs
    ax1.plot(t, yr, label=f"rho_C = {rc:g}")
    ax2.plot(t, ur, label=f"rho_C = {rc:g}")
    print(f"{rc:6g}   {np.max(np.abs(np.linalg.eigvals(c.Phi - c.Gamma @ c.C))):21.4f}"
          f"   {np.max(np.abs(ur)):8.3f}")
ax1.set_xlabel("t [s]")
ax1.set_ylabel("y [–]")
ax2.set_xlabel("t [s]")
ax2.set_ylabel("u [–]")
ax1.legend(fontsize=8)
save(fig, "weights.png")

# %% [6] From python-control back to a Compensator
# A compensator stored as a python-control system (say, after editing it there) is read back
# with its model: the state space alone only fixes Phi - Gamma C - K H.
from equivsys.design import Compensator  # noqa: E402

back = Compensator.from_control(K_ss, plant_d)
print("K, C and F read back:", np.allclose(back.K, comp.K) and np.allclose(back.C, comp.C)
      and np.allclose(back.F, comp.F))
