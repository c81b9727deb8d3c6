"""Sensor-noise and disturbance modes (section VI-C, cases b and c).

The Dutch roll design model augmented with an *exact* noise mode: the sensor sinusoid
``s_a sin(s_w t)``, ``s_w = 3 rad/s``, as the autonomous block ``R(s_w T)`` with zero control
influence, seen through ``h_n = [1, 0]``.
"""

from __future__ import annotations

import numpy as np
import pytest
import scipy.linalg

from equivsys.design import (
    UncontrollableModeError,
    design_compensator,
    regulator_gain,
    uncontrollable_blocks,
)

S_W = 3.0  # rad/s (section VI-C)
S_A = 0.05


def rotation(theta):
    c, s = np.cos(theta), np.sin(theta)
    return np.array([[c, s], [-s, c]])  # [sin, cos](k+1) from [sin, cos](k)


def augmented(case, *, damping=1.0, gamma_n=0.0):
    Phi = scipy.linalg.block_diag(case.Phi, damping * rotation(S_W * case.dt))
    Gamma = np.vstack([case.Gamma, [[gamma_n], [gamma_n]]])
    H = np.hstack([case.H, [[1.0, 0.0]]])
    return Phi, Gamma, H


def nominal(case):
    return design_compensator(case.Phi, case.Gamma, case.H, case.rho_filter, case.rho_regulator)


def test_unclassified_noise_mode_is_reported_as_uncontrollable(dutch):
    Phi, Gamma, H = augmented(dutch)
    with pytest.raises(UncontrollableModeError, match="not stabilizable") as info:
        design_compensator(Phi, Gamma, H, dutch.rho_filter, dutch.rho_regulator)
    np.testing.assert_allclose(np.sort(np.angle(info.value.eigenvalues)), [-0.15, 0.15], atol=1e-12)


def test_noise_mode_is_classified_uncontrollable_by_the_block_measure(dutch):
    for g, expect in ((0.0, [1]), (1e-5, [1]), (1e-2, [])):
        Phi, Gamma, _ = augmented(dutch, gamma_n=g)
        for measure in ("pbh", "max-gamma"):
            assert uncontrollable_blocks(Phi, Gamma, [[0, 1], [2, 3]], measure=measure) == expect


def test_case_c_noise_states_pad_C_with_zeros(dutch):
    Phi, Gamma, H = augmented(dutch, gamma_n=1e-5)
    comp = design_compensator(
        Phi, Gamma, H, dutch.rho_filter, dutch.rho_regulator, noise_states=[2, 3]
    )
    ref = nominal(dutch)
    np.testing.assert_allclose(comp.C[:, :2], ref.C, rtol=1e-12)
    assert comp.C[0, 2] == 0.0 and comp.C[0, 3] == 0.0
    np.testing.assert_allclose(comp.F, ref.F, rtol=1e-12)
    assert comp.K.shape == (4, 1)  # the estimator keeps the noise states
    assert np.max(np.abs(comp.estimator_poles())) < 1
    assert comp.is_stable()
    # the uncontrollable mode stays on the unit circle in Phi - Gamma C (to within Gamma_n C)
    assert np.max(np.abs(comp.regulator_poles())) == pytest.approx(1.0, abs=1e-4)
    assert comp.regulated_states == (0, 1)


def test_case_c_plant_output_tracks_while_sensor_keeps_the_noise(dutch):
    """Exact noise mode in the plant: the estimator subtracts it, the plant output tracks."""
    Phi, Gamma, H = augmented(dutch)
    comp = design_compensator(
        Phi, Gamma, H, dutch.rho_filter, dutch.rho_regulator, noise_states=[2, 3]
    )
    x = np.array([0.0, 0.0, 0.0, S_A])
    y_com = np.array([0.25])
    plant_y, sensor_y = [], []
    for _ in range(2000):
        y = H @ x
        u = comp.step(y, y_com)
        plant_y.append(dutch.H @ x[:2])
        sensor_y.append(y[0])
        x = Phi @ x + Gamma @ u
    plant_y = np.array(plant_y).ravel()
    assert np.max(np.abs(plant_y[-200:] - 0.25)) < 1e-6
    assert np.ptp(np.array(sensor_y[-200:])) == pytest.approx(2 * S_A, rel=1e-3)


def test_case_b_disturbance_gain_equals_full_lq_on_a_damped_noise_mode(dutch):
    """With a slightly damped mode the full DARE exists: [C_p, C_d] must equal its gain."""
    Phi, Gamma, H = augmented(dutch, damping=0.98)
    rho = dutch.rho_regulator
    full, _ = regulator_gain(Phi, Gamma, H, rho)  # stabilizable: the mode is stable
    comp = design_compensator(Phi, Gamma, H, dutch.rho_filter, rho, disturbance_states=[2, 3])
    np.testing.assert_allclose(comp.C, full, rtol=1e-8)
    np.testing.assert_allclose(comp.C[:, :2], nominal(dutch).C, rtol=1e-12)
    np.testing.assert_allclose(comp.F, nominal(dutch).F, rtol=1e-12)  # F from the plant part


def test_case_b_disturbance_feedforward_lowers_the_sensor_cost(dutch):
    """Undamped noise: the cost rate of sensor output + input is lower with C_d than with 0."""
    Phi, Gamma, H = augmented(dutch)
    rho = dutch.rho_regulator
    kw = dict(rho_filter=dutch.rho_filter, rho_regulator=rho)
    b = design_compensator(Phi, Gamma, H, disturbance_states=[2, 3], **kw)
    c = design_compensator(Phi, Gamma, H, noise_states=[2, 3], **kw)
    assert np.all(b.C[:, 2:] != 0.0)
    costs = []
    for comp in (b, c):
        x = np.array([0.0, 0.0, 0.0, S_A])
        comp.reset(x)
        J = 0.0
        for _ in range(4000):
            y = H @ x
            u = comp.step(y, [0.0])
            J += rho * float(y @ y) + float(u @ u)
            x = Phi @ x + Gamma @ u
        costs.append(J)
    assert costs[0] < 0.9 * costs[1]


def test_noise_and_disturbance_states_need_block_form(dutch):
    Phi, Gamma, H = augmented(dutch)
    coupled = Phi.copy()
    coupled[2, 0] = 0.01  # plant drives the "noise"
    with pytest.raises(ValueError, match="block form"):
        design_compensator(coupled, Gamma, H, 1e3, 2000.0, noise_states=[2, 3])
    coupled = Phi.copy()
    coupled[0, 2] = 0.01  # noise drives the plant: not sensor noise
    with pytest.raises(ValueError, match="block form"):
        design_compensator(coupled, Gamma, H, 1e3, 2000.0, noise_states=[2, 3])
    # a disturbance may drive the plant (Phi_pd != 0)
    comp = design_compensator(coupled, Gamma, H, 1e3, 2000.0, disturbance_states=[2, 3])
    assert comp.is_stable()


def test_state_index_arguments_are_checked(dutch):
    Phi, Gamma, H = augmented(dutch)
    with pytest.raises(ValueError, match="both"):
        design_compensator(Phi, Gamma, H, 1e3, 2000.0, noise_states=[2, 3], disturbance_states=[3])
    with pytest.raises(ValueError, match="noise_states"):
        design_compensator(Phi, Gamma, H, 1e3, 2000.0, noise_states=[4])
    with pytest.raises(TypeError, match="noise_states"):
        design_compensator(Phi, Gamma, H, 1e3, 2000.0, noise_states=[2.0, 3.0])
    with pytest.raises(ValueError, match="no regulated states"):
        design_compensator(Phi, Gamma, H, 1e3, 2000.0, noise_states=[0, 1, 2, 3])


def test_nearly_uncontrollable_unclassified_mode_designs_but_is_flagged(dutch):
    """Gamma_n = 1e-5 passes PBH (so the DARE is solved, poles just inside the unit circle),
    while the VI-C block measure classifies the mode uncontrollable for the supervisor."""
    Phi, Gamma, H = augmented(dutch, gamma_n=1e-5)
    comp = design_compensator(Phi, Gamma, H, dutch.rho_filter, dutch.rho_regulator)
    radius = np.max(np.abs(comp.regulator_poles()))
    assert 1 - 1e-4 < radius < 1
    assert uncontrollable_blocks(Phi, Gamma, [[0, 1], [2, 3]]) == [1]
