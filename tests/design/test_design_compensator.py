"""The compensator of eqs 6.6/6.7 (+K form): per-sample step, poles, step-command simulations."""

from __future__ import annotations

import numpy as np
import pytest

from equivsys.design import Compensator, design_compensator, setpoint_partition
from equivsys.models import StateSpace, discretize

from ._helpers import match_eigenvalues, random_system, simulate_design_loop

CASES = ("heli", "dutch")


def designed(case):
    return design_compensator(
        case.Phi, case.Gamma, case.H, case.rho_filter, case.rho_regulator, **case.kwargs()
    )


def one_step_map(comp, Phi, Gamma, H):
    """Closed-loop matrix of [x; xh] obtained only by calling comp.step (y_com = 0)."""
    n, q = comp.n, Phi.shape[0]
    cols = []
    for j in range(q + n):
        z = np.zeros(q + n)
        z[j] = 1.0
        x, xh = z[:q], z[q:]
        comp.reset(xh)
        u = comp.step(H @ x, np.zeros(comp.r))
        cols.append(np.concatenate([Phi @ x + Gamma @ u, comp.xh]))
    comp.reset()
    return np.array(cols).T


@pytest.mark.parametrize("name", CASES)
def test_step_command_has_zero_steady_state_error(name, request):
    """Chapter VI design model + its compensator, step command: |y - y_com| < 1e-6 at the end."""
    case = request.getfixturevalue(name)
    comp = designed(case)
    y_com = 0.25  # the pulse amplitude of sections VI-A and VI-C
    Y, U = simulate_design_loop(comp, case.Phi, case.Gamma, case.H, y_com, 2000)
    assert abs(Y[-1, 0] - y_com) < 1e-6
    assert np.max(np.abs(Y[-200:, 0] - y_com)) < 1e-6
    # and the input settles at u_ss = F2 y_com (eq 5.24)
    F2 = setpoint_partition(case.Phi, case.Gamma, case.H).F2
    assert U[-1, 0] == pytest.approx(F2[0, 0] * y_com, abs=1e-6)


@pytest.mark.parametrize("name", CASES)
def test_step_map_has_the_reported_closed_loop_eigenvalues(name, request):
    """The loop that step() implements has eig = regulator poles U estimator poles (sec 7.4)."""
    case = request.getfixturevalue(name)
    comp = designed(case)
    M = one_step_map(comp, case.Phi, case.Gamma, case.H)
    ev = np.linalg.eigvals(M)
    union = np.concatenate([comp.regulator_poles(), comp.estimator_poles()])
    assert match_eigenvalues(ev, union) < 1e-9
    assert match_eigenvalues(ev, comp.closed_loop_poles()) < 1e-9
    assert comp.is_stable()


def test_step_is_eq_6_6_and_6_7_with_plus_K(heli):
    comp = designed(heli)
    rng = np.random.default_rng(1)
    xh = rng.normal(size=2)
    comp.reset(xh)
    y, yc = np.array([0.3]), np.array([0.25])
    u = comp.step(y, yc)
    np.testing.assert_allclose(u, -comp.C @ xh + comp.F @ yc, rtol=1e-15)
    np.testing.assert_allclose(
        comp.xh, heli.Phi @ xh + heli.Gamma @ u + comp.K @ (y - heli.H @ xh), rtol=1e-14
    )


def test_control_update_split_equals_step_and_uses_applied_input(dutch):
    a, b = designed(dutch), designed(dutch)
    rng = np.random.default_rng(2)
    for _ in range(50):
        y, yc = rng.normal(size=1), rng.normal(size=1)
        u = a.step(y, yc)
        u2 = b.control(yc)
        np.testing.assert_array_equal(u, u2)
        b.update(y, u2)
    np.testing.assert_array_equal(a.xh, b.xh)
    # a clipped input enters the estimator, not the computed one
    xh = b.xh
    b.update([0.1], [0.0])
    np.testing.assert_allclose(b.xh, dutch.Phi @ xh + b.K @ ([0.1] - dutch.H @ xh), rtol=1e-14)


def test_y_pred_reset_and_scalar_inputs(heli):
    comp = designed(heli)
    assert comp.y_pred.tolist() == [0.0]
    comp.step(0.1, 0.25)  # scalars are accepted for r = m = 1
    assert comp.y_pred == pytest.approx(heli.H @ comp.xh)
    comp.reset()
    assert comp.xh.tolist() == [0.0, 0.0]
    with pytest.raises(ValueError, match="xh0"):
        comp.reset([1.0])


def test_gains_are_read_only(heli):
    comp = designed(heli)
    with pytest.raises(ValueError):
        comp.C[0, 0] = 1.0
    with pytest.raises(AttributeError):
        comp.K = np.zeros((2, 1))


def test_failed_actuator_loop_poles(heli):
    """Section VI-A: nominal gains, failed plant (B halved): zeta .117; b11 = .25: unstable."""
    comp = designed(heli)
    A = [[2.0, -2.0], [1.0, 0.0]]
    half = discretize(StateSpace(A, [[1.0], [0.0]], [[0.0, 1.0]]), heli.dt)
    p = comp.closed_loop_poles(half)
    dom = p[np.argmax(np.abs(p))]
    s = np.log(dom) / heli.dt
    assert -s.real / abs(s) == pytest.approx(0.117, abs=0.002)
    quarter = discretize(StateSpace(A, [[0.25], [0.0]], [[0.0, 1.0]]), heli.dt)
    assert np.max(np.abs(comp.closed_loop_poles(quarter))) == pytest.approx(1.038, abs=0.001)
    with pytest.raises(ValueError, match="discrete"):
        comp.closed_loop_poles(StateSpace(A, [[1.0], [0.0]], [[0.0, 1.0]]))


def test_with_regulator_keeps_K_and_estimate(dutch):
    comp = designed(dutch)
    comp.step(0.2, 0.25)
    new = comp.with_regulator(4 * dutch.rho_regulator)
    np.testing.assert_array_equal(new.K, comp.K)
    np.testing.assert_array_equal(new.xh, comp.xh)
    ref = design_compensator(
        dutch.Phi, dutch.Gamma, dutch.H, dutch.rho_filter, 4 * dutch.rho_regulator
    )
    np.testing.assert_allclose(new.C, ref.C, rtol=1e-12)
    np.testing.assert_allclose(new.F, ref.F, rtol=1e-12)
    assert np.max(np.abs(new.regulator_poles())) < np.max(np.abs(comp.regulator_poles()))


def test_mimo_compensator_tracks_both_outputs():
    rng = np.random.default_rng(5)
    Phi, Gamma, H = random_system(rng, 6, 2, 2)
    comp = design_compensator(Phi, Gamma, H, 1e3, 100.0)
    assert comp.K.shape == (6, 2) and comp.C.shape == (2, 6) and comp.F.shape == (2, 2)
    y_com = np.array([0.5, -0.25])
    Y, _ = simulate_design_loop(comp, Phi, Gamma, H, y_com, 3000)
    np.testing.assert_allclose(Y[-1], y_com, atol=1e-6)


def test_hand_built_compensator_validates_shapes():
    with pytest.raises(ValueError, match="K"):
        Compensator([[0.5]], [[1.0]], [[1.0]], [[0.2, 0.1]], [[0.1]], [[0.6]])
    with pytest.raises(ValueError, match="F"):
        Compensator([[0.5]], [[1.0]], [[1.0]], [[0.2]], [[0.1]], [[0.6, 1.0]])


@pytest.mark.parametrize(("g_scale", "h_scale"), [(1e6, 1e-4), (1e-6, 1e4), (1e-8, 1.0)])
def test_badly_scaled_models_still_design(dutch, g_scale, h_scale):
    """Input/output scalings over 14 decades: a verified, stable design that tracks a step."""
    Gamma, H = dutch.Gamma * g_scale, dutch.H * h_scale
    comp = design_compensator(dutch.Phi, Gamma, H, dutch.rho_filter, dutch.rho_regulator)
    assert comp.is_stable()
    assert comp.info["filter_solver"] == comp.info["regulator_solver"] == "scipy"
    Y, _ = simulate_design_loop(comp, dutch.Phi, Gamma, H, 0.25, 4000)
    assert abs(Y[-1, 0] - 0.25) < 1e-6
