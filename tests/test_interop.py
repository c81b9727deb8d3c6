"""python-control and scipy both ways; feed-through D carried everywhere or refused by name.

Round trips are checked against python-control's own evaluation of the transfer matrix.
"""

import subprocess
import sys

import numpy as np
import pytest
import scipy.signal

from equivsys import ArmaModel, StateSpace, discretize, theoretical_arma
from equivsys.design import Compensator, design_compensator
from equivsys.realize import Realization, realize
from equivsys.sim.plants import Plant, simulate_open_loop
from equivsys.systems import as_state_space

control = pytest.importorskip("control")

W = np.linspace(0.05, 3.0, 17)  # rad/s
DT = 0.1


def ctl_response(sys, dt, w=W):
    """python-control's own evaluation at z = exp(j w dt) (s = j w if dt is None), (len, r, m)."""
    x = 1j * w if dt is None else np.exp(1j * w * dt)
    out = np.asarray(sys(x))
    if out.ndim == 1:
        out = out[None, None, :]
    return np.moveaxis(out, -1, 0)


MIMO = ArmaModel([1.3, -0.6, 0.1], [[[0.3, 0.1], [0.0, 0.5]], [[0.2, -0.4], [0.1, 0.1]]],
                 dt=DT, direct=[[0.2, 0.0], [0.0, -0.3]], delay=2)


def test_feed_through_is_simulated_like_python_control():
    """Example: D = 5 gives [5, 5.381, 5.725], as control.forced_response."""
    sys_ = control.ss([[-0.5]], [[2.0]], [[1.0]], [[5.0]])
    y = simulate_open_loop(sys_, 0.2, np.ones(3))[0][:, 0]
    ref = control.forced_response(control.c2d(sys_, 0.2), U=np.ones(3)).outputs
    np.testing.assert_allclose(y, ref, atol=1e-12)
    np.testing.assert_allclose(y, [5.0, 5.38065, 5.725077], atol=1e-6)


@pytest.mark.parametrize("make", [
    lambda A, B, C, D: control.ss(A, B, C, D), lambda A, B, C, D: scipy.signal.lti(A, B, C, D),
    lambda A, B, C, D: StateSpace(A, B, C, D)])
def test_discretize_and_theoretical_arma_take_any_state_space(make):
    A, B, C, D = [[0.0, 1.0], [-4.0, -0.4]], [[0.0], [1.0]], [[1.0, 0.0]], [[0.5]]
    d = discretize(make(A, B, C, D), DT)
    ref = control.c2d(control.ss(A, B, C, D), DT)
    np.testing.assert_allclose(d.A, ref.A, atol=1e-12)
    np.testing.assert_allclose(d.B, ref.B, atol=1e-12)
    np.testing.assert_allclose(d.L, ref.D)
    arma = theoretical_arma(ref)
    np.testing.assert_allclose(arma.frequency_response(W), ctl_response(ref, DT), atol=1e-10)
    assert arma.has_direct


def test_arma_model_to_control_and_back():
    tf = MIMO.to_control()
    assert tf.dt == DT and tf.ninputs == 2 and tf.noutputs == 2
    np.testing.assert_allclose(MIMO.frequency_response(W), ctl_response(tf, DT), atol=1e-12)
    back = ArmaModel.from_control(tf)
    np.testing.assert_allclose(back.frequency_response(W), MIMO.frequency_response(W),
                               atol=1e-10)
    ss = ArmaModel.from_control(control.ss(tf))  # a state space gives its exact ARMA form
    np.testing.assert_allclose(ss.frequency_response(W), MIMO.frequency_response(W), atol=1e-8)


def test_transfer_functions_with_different_denominators_share_their_product():
    tf = control.tf([[[1.0], [2.0, 0.0]]], [[[1.0, -0.5], [1.0, -0.8, 0.2]]], DT)
    m = ArmaModel.from_control(tf)
    assert m.n == 3
    np.testing.assert_allclose(m.frequency_response(W), ctl_response(tf, DT), atol=1e-12)
    cont = ArmaModel.from_control(control.tf([1.0, 3.0], [1.0, 2.0, 5.0]))
    assert cont.domain == "s"
    np.testing.assert_allclose(cont.frequency_response(W),
                               ctl_response(control.tf([1.0, 3.0], [1.0, 2.0, 5.0]), None))
    with pytest.raises(ValueError, match="improper"):
        ArmaModel.from_control(control.tf([1.0, 0.0, 0.0], [1.0, 0.5], DT))


def test_arma_model_to_scipy():
    siso = ArmaModel([1.5, -0.7], [0.5, 0.2], dt=DT, direct=[[0.1]], delay=2)
    g = siso.to_scipy()
    assert isinstance(g, scipy.signal.dlti) and g.dt == DT
    _, h = scipy.signal.dfreqresp(g, W * DT)
    np.testing.assert_allclose(h, siso.frequency_response(W)[:, 0, 0], atol=1e-12)
    s = MIMO.to_scipy()
    ref = control.ss(s.A, s.B, s.C, s.D, DT)
    np.testing.assert_allclose(ctl_response(ref, DT), MIMO.frequency_response(W), atol=1e-12)
    wide = ArmaModel([0.5], [[[1.0, 2.0, 3.0]]], dt=DT)  # r < m: observer form, order N r
    assert wide.to_scipy().A.shape == (1, 1)


@pytest.mark.parametrize("dt", [None, DT])
def test_state_space_both_ways(dt):
    ss = StateSpace([[0.5, 0.1], [0.0, 0.3]], [[1.0], [0.5]], [[1.0, 0.0], [0.2, 1.0]],
                    [[0.0], [2.0]], dt=dt)
    c = ss.to_control()
    assert (c.dt == 0) if dt is None else (c.dt == dt)
    np.testing.assert_allclose(ss.frequency_response(W), ctl_response(c, dt), atol=1e-12)
    for back in (StateSpace.from_control(c), StateSpace.from_control(ss.to_scipy())):
        assert back.dt == dt and np.array_equal(back.L, ss.L) and np.array_equal(back.A, ss.A)


def test_realization_carries_the_direct_term_and_converts():
    """Chapter IV realizes an order-n MIMO model exactly when its McMillan degree is n: a
    model made from an order-3 2x2 state space with feed-through; and a SISO model with a
    direct term and a 3-sample delay (two origin poles added)."""
    rng = np.random.default_rng(7)
    plant = StateSpace(np.diag([0.9, 0.5, -0.3]) + 0.05 * rng.standard_normal((3, 3)),
                       rng.standard_normal((3, 2)), rng.standard_normal((2, 3)),
                       [[0.2, 0.0], [0.1, -0.3]], dt=DT)
    siso = ArmaModel([1.5, -0.7], [0.5, 0.2], dt=DT, direct=[[0.1]], delay=3)
    for model in (theoretical_arma(plant), siso):
        res = realize(model)
        np.testing.assert_allclose(res.L, model.direct)
        assert res.n == model.lags
        np.testing.assert_allclose(ctl_response(res.to_control(), DT),
                                   model.frequency_response(W), atol=1e-9)
        s = res.to_scipy()
        assert s.dt == DT and np.array_equal(s.D, model.direct)
        back = Realization.from_control(model.to_control())
        np.testing.assert_allclose(back.to_state_space().frequency_response(W),
                                   model.frequency_response(W), atol=1e-9)
    np.testing.assert_allclose(theoretical_arma(plant).frequency_response(W),
                               plant.frequency_response(W), atol=1e-10)


def _compensator():
    d = discretize(StateSpace([[0.0, 1.0], [-1.0, -0.2]], [[0.0], [2.0]], [[2.0, 0.0]]), 0.05)
    return d, design_compensator(d.A, d.B, d.H, 1e3, 2000.0)


def test_compensator_to_control_is_its_step():
    d, comp = _compensator()
    rng = np.random.default_rng(0)
    y, ycom = rng.standard_normal(60), rng.standard_normal(60)
    u = np.array([comp.step(y[k], ycom[k])[0] for k in range(60)])
    ref = control.forced_response(comp.to_control(0.05), U=np.vstack((y, ycom))).outputs[0]
    np.testing.assert_allclose(u, ref, atol=1e-10)
    back = Compensator.from_control(comp.to_control(0.05), d)
    for name in ("K", "C", "F"):
        np.testing.assert_allclose(getattr(back, name), getattr(comp, name), atol=1e-12)
    back2 = Compensator.from_control(comp.to_scipy(0.05), (d.A, d.B, d.H))
    assert np.allclose(back2.C, comp.C)
    with pytest.raises(ValueError, match="A is not"):
        Compensator.from_control(comp.to_control(0.05), (d.A * 0.9, d.B, d.H))


def test_closed_loop_poles_take_any_plant_and_carry_its_feed_through():
    d, comp = _compensator()
    ref = np.sort_complex(comp.closed_loop_poles(d))
    for plant in (control.ss(d.A, d.B, d.H, 0, 0.05), d.to_scipy(), (d.A, d.B, d.H)):
        np.testing.assert_allclose(np.sort_complex(comp.closed_loop_poles(plant)), ref)
    pd = control.ss(d.A, d.B, d.H, [[0.3]], 0.05)  # plant with a feed-through
    # u = K_c y (the compensator from y with y_com = 0), y = P u: positive feedback
    kc = comp.to_control(0.05)[:, 0]
    loop = control.feedback(pd, kc, sign=1)
    np.testing.assert_allclose(np.sort_complex(comp.closed_loop_poles(pd)),
                               np.sort_complex(loop.poles()), atol=1e-9)


@pytest.mark.parametrize("kind", ["control", "scipy", "equivsys"])
def test_design_compensator_takes_a_discrete_state_space(kind):
    d, comp = _compensator()
    sys_ = {"control": control.ss(d.A, d.B, d.H, 0, 0.05), "scipy": d.to_scipy(),
            "equivsys": d}[kind]
    new = design_compensator(sys_, 1e3, 2000.0)
    assert np.array_equal(new.C, comp.C) and np.array_equal(new.K, comp.K)
    assert np.array_equal(design_compensator(sys_, rho_filter=1e3, rho_regulator=2000.0).F,
                          comp.F)


def test_design_compensator_refuses_what_it_cannot_carry():
    d, _ = _compensator()
    with pytest.raises(ValueError, match="feed-through"):
        design_compensator(control.ss(d.A, d.B, d.H, [[1.0]], 0.05), 1e3, 2000.0)
    with pytest.raises(ValueError, match="discrete"):
        design_compensator(control.ss(d.A, d.B, d.H, 0), 1e3, 2000.0)
    with pytest.raises(TypeError, match="rho_filter"):
        design_compensator(d, 1e3)


def test_plant_takes_foreign_continuous_plants_and_refuses_a_feed_through():
    p = Plant(control.ss([[-0.5]], [[2.0]], [[1.0]], [[0.0]]), 0.2)
    p.step([1.0])
    assert round(float(p.output()[0]), 4) == 0.3807
    with pytest.raises(ValueError, match="feed-through"):
        Plant(control.ss([[-0.5]], [[2.0]], [[1.0]], [[5.0]]), 0.2)
    with pytest.raises(ValueError, match="continuous"):
        Plant(control.ss([[0.5]], [[1.0]], [[1.0]], [[0.0]], 0.1), 0.2)


def test_unusable_foreign_systems_are_refused_by_name():
    with pytest.raises(ValueError, match="unspecified sample period"):
        as_state_space(control.ss([[0.5]], [[1.0]], [[1.0]], [[0.0]], True))
    with pytest.raises(TypeError, match="^plant: expected a state space"):
        as_state_space(control.frd([1.0, 2.0], [1.0, 2.0]), "plant")
    with pytest.raises(ValueError, match="^plant: cannot realize the transfer function"):
        as_state_space(control.tf([1.0, 0.0, 0.0], [1.0, 1.0]), "plant")  # improper


def test_a_python_control_transfer_function_is_realized():
    """control.TransferFunction becomes a state space with the same transfer matrix."""
    for dt in (None, DT):
        tf = control.tf([1.0, 0.5], [1.0, 0.3, 2.0], dt if dt else 0)
        ss = as_state_space(tf)
        assert ss.dt == dt
        x = 1j * W if dt is None else np.exp(1j * W * dt)
        np.testing.assert_allclose(ss.evaluate(x)[:, 0, 0], ctl_response(tf, dt)[:, 0, 0],
                                   rtol=1e-10)
    with pytest.raises(ValueError, match="ss_discrete: expected a discrete"):
        theoretical_arma(control.ss([[-1.0]], [[1.0]], [[1.0]], [[0.0]]))


def test_python_control_is_not_imported_with_equivsys():
    """python-control is optional; the conversions are installed with equivsys itself (models
    imports nothing from equivsys: tests/test_layers.py)."""
    code = ("import sys, equivsys.models, equivsys.systems, equivsys.validate, "
            "equivsys.design, equivsys.sim.plants, equivsys.fit_file; "
            "print('control' in sys.modules, bool(equivsys.models._INTEROP))")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         check=True).stdout.split()
    assert out == ["False", "True"]
