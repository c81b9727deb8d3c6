"""Property tests (hypothesis), bounded so they cannot be flaky.

Stable first- and second-order plants (first order: a in [-5, -.2]; second order: omega in
[.5, 5] rad/s, zeta in [.2, 1]), sampled 10-20 times faster than the mode's frequency in Hz,
noise-free, pulsed input (eq 3.11) at half the mode frequency, 20,000 samples, unit-normalized
outputs, mu = .15, started from zero: e_p after the run is below a tenth of e_p at the start.
Over 300 random draws (see docs/identification.md) the worst ratio measured was 1.6e-6.
"""

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from equivsys import StateSpace, discretize, parameter_error, theoretical_arma
from equivsys.identify import IMLMS, LMS
from equivsys.sim.plants import simulate_open_loop
from equivsys.sim.signals import pulsed_wave

N = 20_000


def plant_and_data(order, speed, rate, zeta, gain):
    if order == 1:
        w = rate
        plant = StateSpace([[-rate]], [[gain]], [[1.0]])
    else:
        w = rate
        plant = StateSpace([[0, 1], [-w * w, -2 * zeta * w]], [[0], [w * w * gain]], [[1.0, 0]])
    dt = 2 * np.pi / (speed * w)
    t = np.arange(N) * dt
    u = pulsed_wave(t, 1.0, w / 2)
    Y, _ = simulate_open_loop(plant, dt, u)
    return plant, dt, Y, u


@settings(max_examples=25, deadline=None, derandomize=True)
@given(order=st.sampled_from([1, 2]), speed=st.floats(10, 20), rate=st.floats(0.5, 5.0),
       zeta=st.floats(0.2, 1.0), gain=st.floats(0.5, 3.0))
def test_lms_reduces_parameter_error_tenfold(order, speed, rate, zeta, gain):
    plant, dt, Y, u = plant_and_data(order, speed, rate, zeta, gain)
    truth = theoretical_arma(discretize(plant, dt))
    f = LMS(order, mu=0.15, y_scale=float(np.sqrt(np.mean(Y**2))))
    e0 = parameter_error(f.model.parameters(), truth.parameters())
    f.run(Y, u)
    e1 = parameter_error(f.model.parameters(), truth.parameters())
    assert e1 < e0 / 10


@settings(max_examples=20, deadline=None, derandomize=True)
@given(order=st.sampled_from([1, 2]), speed=st.floats(10, 20), rate=st.floats(0.5, 5.0),
       zeta=st.floats(0.2, 1.0), mu=st.floats(1e-4, 0.2),
       regressor=st.sampled_from(["equation-error", "output-error"]))
def test_run_equals_update_property(order, speed, rate, zeta, mu, regressor):
    _, _, Y, u = plant_and_data(order, speed, rate, zeta, 1.0)
    Y, u = Y[:300], u[:300]
    f = LMS(order, mu=mu, regressor=regressor, y_scale=float(np.abs(Y).max() or 1.0))
    g = LMS(order, mu=mu, regressor=regressor, y_scale=float(np.abs(Y).max() or 1.0))
    h = f.run(Y, u)
    for k in range(len(u)):
        g.update(Y[k], u[k])
    np.testing.assert_allclose(h.alpha[-1], g.alpha, rtol=1e-12, atol=1e-12)
    np.testing.assert_allclose(f.beta, g.beta, rtol=1e-12, atol=1e-12)


@settings(max_examples=15, deadline=None, derandomize=True)
@given(mu_a=st.floats(1e-4, 0.05), mu_b=st.floats(0.0, 0.05), p=st.sampled_from([1, 2]))
def test_imlms_run_equals_update_property(mu_a, mu_b, p):
    rng = np.random.default_rng(0)
    Y, U = rng.standard_normal((200, 1)), rng.standard_normal((200, 1))
    kw = dict(mu_alpha=mu_a, mu_beta=mu_b, alpha0=np.full(p, 0.1))
    f, g = IMLMS([0.5, -0.1], p, **kw), IMLMS([0.5, -0.1], p, **kw)
    h = f.run(Y, U)
    for k in range(200):
        g.update(Y[k], U[k])
    np.testing.assert_array_equal(h.alpha[-1], g.alpha)
