"""Set-point feedforward F = C F1 + F2 (eqs 5.15-5.30)."""

from __future__ import annotations

import numpy as np
import pytest
import scipy.linalg
from hypothesis import given, settings
from hypothesis import strategies as st

from equivsys.design import (
    SetpointError,
    design_compensator,
    regulator_gain,
    setpoint_gain,
    setpoint_partition,
)
from equivsys.design.checks import closed_loop_matrix

from ._helpers import random_system


def block(Phi, Gamma, H):
    n, m, r = Phi.shape[0], Gamma.shape[1], H.shape[0]
    return np.block([[Phi - np.eye(n), Gamma], [H, np.zeros((r, m))]])


def steady_state_output(comp, y_com):
    """Design model + compensator, constant command: solve the closed-loop fixed point."""
    n = comp.n
    M = closed_loop_matrix(comp.Phi, comp.Gamma, comp.H, comp.K, comp.C)
    B = np.vstack([comp.Gamma @ comp.F, comp.Gamma @ comp.F])
    z = np.linalg.solve(np.eye(2 * n) - M, B @ y_com)
    return comp.H @ z[:n]


def test_eq_5_22_partition_on_the_helicopter(heli):
    """Helicopter, section VI-A: F1 = [0, 1]', F2 = 1, so F = C_2 + 1 for any C."""
    F1, F2 = setpoint_partition(heli.Phi, heli.Gamma, heli.H)
    inv = np.linalg.inv(block(heli.Phi, heli.Gamma, heli.H))
    np.testing.assert_allclose(F1, inv[:2, 2:], atol=1e-14)
    np.testing.assert_allclose(F2, inv[2:, 2:], atol=1e-14)
    np.testing.assert_allclose(F1.ravel(), [0.0, 1.0], atol=1e-12)
    np.testing.assert_allclose(F2.ravel(), [1.0], atol=1e-12)
    C = np.array([[5.26, 15.4]])
    assert setpoint_gain(heli.Phi, heli.Gamma, heli.H, C)[0, 0] == pytest.approx(16.4, abs=1e-12)


def test_eq_5_22_partition_on_the_dutch_roll(dutch):
    """Dutch roll, section VI-C: F1 = [.5, 0]', F2 = .25."""
    F1, F2 = setpoint_partition(dutch.Phi, dutch.Gamma, dutch.H)
    np.testing.assert_allclose(F1.ravel(), [0.5, 0.0], atol=1e-12)
    np.testing.assert_allclose(F2.ravel(), [0.25], atol=1e-12)


shapes = st.tuples(
    st.integers(1, 10), st.integers(1, 3), st.integers(1, 3), st.integers(0, 2**32 - 1)
)


@settings(max_examples=40, deadline=None)
@given(shapes)
def test_r_le_m_steady_state_output_equals_command(d):
    """r <= m: the design model's closed-loop steady state equals the command to 1e-9."""
    n, m, r, seed = d
    r = min(r, m, n)
    rng = np.random.default_rng(seed)
    Phi, Gamma, H = random_system(rng, n, m, r)
    comp = design_compensator(Phi, Gamma, H, 1e3, 10.0)
    y_com = rng.normal(size=r)
    y_ss = steady_state_output(comp, y_com)
    assert np.linalg.norm(y_ss - y_com) <= 1e-9 * max(1.0, np.linalg.norm(y_com))
    # and the equilibrium equations of 5.17-5.20 hold for x_ss = F1 y, u_ss = F2 y
    F1, F2 = setpoint_partition(Phi, Gamma, H)
    Z = np.vstack([F1, F2])
    np.testing.assert_allclose(
        block(Phi, Gamma, H) @ Z, np.vstack([np.zeros((n, r)), np.eye(r)]), atol=1e-9
    )


@settings(max_examples=30, deadline=None)
@given(shapes)
def test_r_gt_m_pinv_satisfies_least_squares_conditions(d):
    """r > m (pseudo-inverse, as MATINV): normal equations M'(M Z - E) = 0, Z in range(M')."""
    n, m, r, seed = d
    m = min(m, 2)
    r = m + 1
    n = max(n, r)
    Phi, Gamma, H = random_system(np.random.default_rng(seed), n, m, r)
    F1, F2 = setpoint_partition(Phi, Gamma, H)
    M = block(Phi, Gamma, H)
    Z = np.vstack([F1, F2])
    E = np.vstack([np.zeros((n, r)), np.eye(r)])
    scale = np.linalg.norm(M) ** 2 * max(1.0, np.linalg.norm(Z))
    assert np.linalg.norm(M.T @ (M @ Z - E)) <= 1e-10 * scale
    N = scipy.linalg.null_space(M)
    if N.size:
        assert np.linalg.norm(N.T @ Z) <= 1e-10 * max(1.0, np.linalg.norm(Z))
    # the least-squares compromise does not satisfy the equilibrium rows exactly
    assert np.linalg.norm((M @ Z - E)[:n]) > 1e-8


@settings(max_examples=30, deadline=None)
@given(shapes)
def test_r_gt_m_constrained_enforces_equilibrium(d):
    """Implementation choice: (Phi - I) x + Gamma u = 0 exactly, output fitted in LS (KKT)."""
    n, m, r, seed = d
    m = min(m, 2)
    r = m + 1
    n = max(n, r)
    Phi, Gamma, H = random_system(np.random.default_rng(seed), n, m, r)
    F1, F2 = setpoint_partition(Phi, Gamma, H, method="constrained")
    eq = (Phi - np.eye(n)) @ F1 + Gamma @ F2
    assert np.linalg.norm(eq) <= 1e-10 * max(1.0, np.linalg.norm(F1))
    N = scipy.linalg.null_space(np.hstack([Phi - np.eye(n), Gamma]))
    resid = H @ F1 - np.eye(r)
    # optimality over the feasible set: the output residual is orthogonal to [H 0] N
    G = np.hstack([H, np.zeros((r, m))]) @ N
    assert np.linalg.norm(G.T @ resid) <= 1e-10 * max(1.0, np.linalg.norm(G) ** 2)
    # so no feasible perturbation improves the fit (convex problem: KKT = optimal)
    rng = np.random.default_rng(seed)
    for _ in range(3):
        Zp = np.vstack([F1, F2]) + N @ rng.normal(size=(N.shape[1], r)) * 1e-3
        assert np.linalg.norm(H @ Zp[:n] - np.eye(r)) >= np.linalg.norm(resid) - 1e-12


def test_transmission_zero_at_one_is_reported():
    """A numerator with a zero at z = 1 leaves no set point: SetpointError, not garbage."""
    Phi = np.array([[0.5, 0.0], [0.0, 0.8]])
    Gamma = np.array([[1.0], [1.0]])
    # H (zI - Phi)^-1 Gamma = h1/(z - .5) + h2/(z - .8); zero at z = 1 when h1/.5 = -h2/.2
    H = np.array([[0.5, -0.2]])
    C, _ = regulator_gain(Phi, Gamma, H, 1.0)
    with pytest.raises(SetpointError, match="z = 1"):
        setpoint_gain(Phi, Gamma, H, C)
    with pytest.raises(SetpointError):
        design_compensator(Phi, Gamma, H, 1.0, 1.0)


def test_bad_setpoint_arguments(heli):
    with pytest.raises(ValueError, match="method"):
        setpoint_partition(heli.Phi, heli.Gamma, heli.H, method="lsq")
    with pytest.raises(ValueError, match="C"):
        setpoint_gain(heli.Phi, heli.Gamma, heli.H, [[1.0, 2.0, 3.0]])
    with pytest.raises(ValueError, match="L"):
        setpoint_partition(heli.Phi, heli.Gamma, heli.H, L=[[1.0, 2.0]])
