"""Simulation engine (Appendix I): ZOH vs RK2, dlsim, faults, sensors, loop order."""

import numpy as np
import pytest
import scipy.signal

from equivsys import StateSpace, discretize
from equivsys.sim.loop import simulate
from equivsys.sim.plants import Fault, Plant
from equivsys.sim.sensors import Sensor
from equivsys.systems import chain_modes, mass_spring_chain, modal_plant

HELI = StateSpace([[2.0, -2.0], [1.0, 0.0]], [[2.0], [0.0]], [[0.0, 1.0]])
CHAIN = dict(masses=[1.0, 0.716, 2.817], springs=[2.0686, 1.3659], zeta=0.005)


def prony_roots(e, order):
    """Roots of a least-squares linear-prediction fit (with a constant term) of order `order`."""
    rows = [[e[k - i] for i in range(1, order + 1)] + [1.0] for k in range(order, len(e))]
    c = np.linalg.lstsq(np.array(rows), np.asarray(e[order:]), rcond=None)[0]
    return np.roots(np.concatenate(([1.0], -c[:order])))


def zeta_of(z, dt):
    s = np.log(complex(z)) / dt
    return -s.real / abs(s)


def test_zoh_engine_matches_scipy_dlsim_open_loop():
    """Exact ZOH; the engine equals dlsim on the discretized plant."""
    rng = np.random.default_rng(0)
    u = rng.standard_normal((400, 1))
    p = Plant(HELI, 0.05)
    rec = simulate(p, None, np.zeros((400, 1)), excitation=u)
    d = discretize(HELI, 0.05)
    _, y_ref, _ = scipy.signal.dlsim((d.A, d.B, d.H, d.L, 0.05), u)
    # the outputs grow to ~2e4 (the helicopter is unstable open loop): agreement to rounding,
    # relative 1e-12 (the two paths sum the matrix products in different orders)
    np.testing.assert_allclose(rec.y_plant, y_ref, rtol=1e-12, atol=1e-10)


def test_rk2_section_5_2_flexible_mode_damping_loss():
    """One RK2 step per sample removes about 4 % of the .005 damping of the 2.52 rad mode; the
    test reports, per substep count, the fitted damping and the largest difference from ZOH."""
    ss = mass_spring_chain(**CHAIN, actuators=[2], sensors=[2])
    md = chain_modes(**CHAIN, actuators=[2], sensors=[2])
    w3 = md[2]["omega"]
    # start in the mode-3 shape: free response of that mode alone
    vals, vecs = np.linalg.eig(ss.A)
    i3 = np.argmin(np.abs(vals - (-0.005 * w3 + 1j * w3 * np.sqrt(1 - 0.005**2))))
    x0 = np.real(vecs[:, i3]) / np.max(np.abs(vecs[:, i3]))
    N, dt = 2000, 0.05

    def run(method, substeps):
        p = Plant(ss, dt, x0=x0, method=method, substeps=substeps)
        return simulate(p, None, np.zeros((N, 1))).y_plant[:, 0]

    exact = run("zoh", 1)
    rows = []
    for ns in (1, 2, 4, 8, 16, 32, 64):
        y = run("rk2", ns)
        z = [q for q in prony_roots(y, 2) if q.imag > 0][0]
        rows.append((ns, zeta_of(z, dt), float(np.max(np.abs(y - exact)))))
    z_exact = [q for q in prony_roots(exact, 2) if q.imag > 0][0]
    assert zeta_of(z_exact, dt) == pytest.approx(0.005, rel=1e-3)
    loss_1 = 1 - rows[0][1] / 0.005
    assert 0.03 < loss_1 < 0.055  # independent estimate: about 4.2 %
    assert abs(1 - rows[1][1] / 0.005) < 0.01  # 2 substeps: about .4 %
    within = [ns for ns, _, diff in rows if diff < 1e-4]
    assert within, rows
    print("substeps, fitted zeta, max |y_rk2 - y_zoh|:", rows, "-> within 1e-4 from", within[0])


def test_faults_take_effect_at_sample_boundaries():
    p = Plant(HELI, 0.05, faults=[Fault(t=0.1, B_scale=0.5), Fault(t=0.2, u_max=0.1)])
    for _ in range(2):
        p.step([1.0])
    np.testing.assert_allclose(p.B, HELI.B)
    p.step([1.0])  # k = 2, t = .1: the actuator fault applies now
    np.testing.assert_allclose(p.B, 0.5 * np.asarray(HELI.B))
    p.step([1.0])
    assert p.saturate([5.0])[0] == 5.0
    p.step([1.0])  # k = 4, t = .2: saturation from now on
    assert p.saturate([5.0])[0] == 0.1
    assert [e["k"] for e in p.events] == [2, 4]


def test_sensor_bias_and_oscillation():
    s = Sensor(1, bias=0.05, amplitude=0.05, omega=3.0)
    np.testing.assert_allclose(s.measure([1.0], np.pi / 6), [1.0 + 0.05 + 0.05])
    with pytest.raises(ValueError, match="rng"):
        Sensor(1, noise_std=0.1)


def test_loop_order_estimator_sees_applied_input():
    """u(k) from xh(k) (eqs 6.6/6.7); the estimator is updated with the applied input."""
    from equivsys.design import Compensator

    d = discretize(HELI, 0.05)
    comp = Compensator(d.A, d.B, d.H, [[4.22], [1.20]], [[5.26, 15.4]], [[16.4]])
    p = Plant(HELI, 0.05, u_max=0.5, u_min=-0.5)
    rec = simulate(p, comp, np.full((50, 1), 0.25))
    assert np.all(np.abs(rec.u) <= 0.5)
    # with an exact model and no noise the estimator tracks the plant exactly
    np.testing.assert_allclose(rec.y_model[1:, 0], rec.y_plant[1:, 0], atol=1e-12)


def test_modal_plant_mimo_and_chain_agree():
    md = chain_modes(**CHAIN, actuators=[2, 3], sensors=[2, 3])
    a = modal_plant(md)
    b = mass_spring_chain(**CHAIN, actuators=[2, 3], sensors=[2, 3])
    w = np.linspace(0.2, 4.0, 11)
    np.testing.assert_allclose(a.frequency_response(w), b.frequency_response(w), atol=1e-10)


def test_plant_from_python_control():
    control = pytest.importorskip("control")
    from equivsys.systems import from_control

    sys_ = control.ss([[2.0, -2.0], [1.0, 0.0]], [[2.0], [0.0]], [[0.0, 1.0]], [[0.0]])
    ss = from_control(sys_)
    np.testing.assert_array_equal(ss.A, HELI.A)
    with pytest.raises(ValueError, match="continuous"):
        from_control(control.ss([[0.5]], [[1.0]], [[1.0]], [[0.0]], 0.1))
