"""Section VI-A: restructurable control after a half actuator failure (figs VI-1 to VI-4).

The AdaptiveController is driven from a plain Python loop against a separately simulated plant
(exact ZOH, B halved at 25 s), so the compensator installed at 75 s can be examined against the
true failed plant. sigma_c is divided by 2 y_amp over the window since the last change
(docs/chapter6.md). Bands: LMS-only redesign damping .35-.60 with a
set-point bias above 5 %; batch-LS redesign damping above .60, bias below 5 %; b11 error at
75 s 15-35 % (LMS) and 2-10 % (batch LS; noise-free we reach 0, pinned and explained in
docs/errata.md); goal reached between 100 and 150 s.
"""

import numpy as np
import pytest

from equivsys.models import StateSpace, discretize
from equivsys.scenarios import build_controller, load_scenario
from equivsys.scenarios.build import build_command
from equivsys.scenarios.closed_loop import closed_loop_poles, damping
from equivsys.sim.plants import Fault, Plant
from equivsys.sim.signals import sample_times

DT = 0.05
A = np.array([[2.0, -2.0], [1.0, 0.0]])
H = np.array([[0.0, 1.0]])
PLANT_OK = discretize(StateSpace(A, [[2.0], [0.0]], H), DT)
PLANT_FAILED = discretize(StateSpace(A, [[1.0], [0.0]], H), DT)


def drive(name):
    """Run the scenario's controller against the plant in a plain loop; keep the 75 s design."""
    sc = load_scenario(name)
    ctl = build_controller(sc)
    t = sample_times(20.0, 200.0)
    cmd = build_command(sc, t, 1)
    # the plant is simulated here, outside the simulator's loop (a Plant object: its exact
    # ZOH arithmetic is the one the simulator's record was made with)
    plant = Plant(StateSpace(A, [[2.0], [0.0]], H), DT, faults=[Fault(t=25.0, B_scale=0.5)])
    ys, us, comp_75 = [], [], None
    for k in range(t.size):
        y = plant.output()
        u = ctl.step(y, cmd[k])
        ys.append(y[0])
        us.append(u[0])
        if comp_75 is None and any(e["kind"] == "update-model" for e in ctl.events):
            comp_75 = ctl.compensator
        plant.step(u)
    return ctl, np.array(ys), np.array(us), comp_75


@pytest.fixture(scope="module", params=["helicopter-failure", "helicopter-failure-batch-ls"])
def run(request):
    return request.param, *drive(request.param)


def loop_quality(comp):
    """Dominant damping and steady-state output/command of the failed plant with `comp`."""
    poles = closed_loop_poles(PLANT_FAILED.A, PLANT_FAILED.B, PLANT_FAILED.H, comp)
    pair = [p for p in poles if p.imag > 1e-9]
    zeta = min(damping(p, DT)[0] for p in pair)
    A_cl = np.block([[PLANT_FAILED.A, -PLANT_FAILED.B @ comp.C],
                     [comp.K @ PLANT_FAILED.H, comp.Phi - comp.Gamma @ comp.C - comp.K @ comp.H]])
    B_cl = np.vstack([PLANT_FAILED.B @ comp.F, comp.Gamma @ comp.F])
    x_ss = np.linalg.solve(np.eye(4) - A_cl, B_cl)
    return zeta, float((PLANT_FAILED.H @ x_ss[:2, 0])[0])


def test_first_redesign_at_75_s(run):
    name, ctl, _, _, comp_75 = run
    kinds = [(e["t"], e["kind"]) for e in ctl.events]
    assert (25.0, "failure-flagged") in kinds
    first = [e for e in ctl.events if e["kind"] == "update-model"][0]
    assert first["t"] == pytest.approx(75.0)
    assert comp_75 is not None


def test_b11_error_at_75_s(run):
    name, ctl, _, _, _ = run
    b11 = [e for e in ctl.events if e["kind"] == "update-model"][0]["b11"]
    err = abs(b11 - 1.0)
    if name == "helicopter-failure":
        assert 0.15 <= err <= 0.35  # thesis 25 %
    else:
        # noise-free batch LS over post-failure data recovers b11 exactly (thesis 5 %)
        assert err < 1e-6


def test_redesigned_loop_damping_and_bias(run):
    name, _, _, _, comp_75 = run
    zeta, ratio = loop_quality(comp_75)
    bias = abs(ratio - 1.0)
    if name == "helicopter-failure":
        assert 0.35 <= zeta <= 0.60 and bias > 0.05
    else:
        assert zeta > 0.60 and bias < 0.05


def test_goal_reached_between_100_and_150_s(run):
    """First decision after the last change, one wait later, with sigma_c <= goal."""
    _, ctl, _, _, _ = run
    tr = ctl.trace
    last = max(e["t"] for e in ctl.events if e["kind"] in ("update-model", "redesign-regulator"))
    cfg = ctl.cfg
    met = [t for t, s in zip(tr["t"], tr["sigma_c"], strict=True)
           if t >= last + cfg.rewait_s and s <= cfg.sigma_c_goal]
    assert met and 100.0 <= met[0] <= 150.0
    assert ctl.changes <= cfg.max_changes


def test_plain_loop_equals_simulator_record(run):
    """The simulator drives the same object: its record equals the plain loop's, exactly."""
    from equivsys.scenarios import run_scenario

    name, _, ys, us, _ = run
    res = run_scenario(load_scenario(name))
    assert np.array_equal(res.record.y[:, 0], ys)
    assert np.array_equal(res.record.u[:, 0], us)
