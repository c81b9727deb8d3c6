"""MIMO LMS (section II-C, eqs 2.38/2.40): equations, streaming vs batch, scaling, peers."""

import numpy as np
import pytest

from equivsys import ArmaModel
from equivsys.identify import LMS

from .reference import lms_reference


def arma_data(alpha, beta, N, rng, U=None):
    """Noise-free data from the ARMA recursion y_l(k) = sum alpha y_l(k-i) + sum B_i u(k-i)."""
    alpha = np.asarray(alpha)
    beta = np.asarray(beta)
    n = alpha.size
    _, r, m = beta.shape
    if U is None:
        U = rng.standard_normal((N, m))
    Y = np.zeros((N, r))
    for k in range(N):
        acc = np.zeros(r)
        for i in range(1, n + 1):
            if k - i >= 0:
                acc += alpha[i - 1] * Y[k - i] + beta[i - 1] @ U[k - i] if i <= beta.shape[0] \
                    else alpha[i - 1] * Y[k - i]
        Y[k] = acc
    return Y, U


EXAMPLE_ALPHA = [1.2, -0.35]  # 2x2, n = 2 example: poles .5 and .7
EXAMPLE_BETA = [[[0.06, 0.07], [0.13, -0.015]], [[-0.027, -0.0215], [-0.046, 0.093]]]


@pytest.mark.parametrize("regressor", ["equation-error", "output-error"])
def test_eqs_2_38_2_40_match_reference(regressor):
    """Kernel equals an explicit-loop statement of 2.38/2.40 (2x2, n = 2, per-lag mu)."""
    rng = np.random.default_rng(3)
    Y, U = arma_data(EXAMPLE_ALPHA, EXAMPLE_BETA, 300, rng)
    mu_a, mu_b = np.array([0.01, 0.02]), np.array([0.03, 0.015])
    a0 = np.array([0.5, 0.1])
    b0 = rng.standard_normal((2, 2, 2)) * 0.1
    f = LMS(2, 2, 2, mu_alpha=mu_a, mu_beta=mu_b, alpha0=a0, beta0=b0, regressor=regressor)
    h = f.run(Y, U)
    ra, rb = lms_reference(Y, U, 2, 2, mu_a, mu_b, a0, b0,
                           output_error=regressor != "equation-error")
    assert np.all(np.isfinite(h.alpha)) and np.all(np.isfinite(h.beta))
    np.testing.assert_allclose(h.alpha, ra, rtol=1e-12, atol=1e-14)
    np.testing.assert_allclose(h.beta, rb, rtol=1e-12, atol=1e-14)


@pytest.mark.parametrize("normalization", ["consistent", "listing"])
@pytest.mark.parametrize("regressor", ["equation-error", "output-error"])
def test_run_equals_repeated_update(normalization, regressor):
    """run() is identical to N update() calls (the streaming contract), bit for bit."""
    rng = np.random.default_rng(5)
    Y, U = arma_data(EXAMPLE_ALPHA, EXAMPLE_BETA, 500, rng)
    kw = dict(mu=0.01, regressor=regressor, normalization=normalization, y_scale=2.0,
              u_scale=[1.5, 0.5], alpha0=[0.3, 0.1])
    f, g = LMS(2, 2, 2, **kw), LMS(2, 2, 2, **kw)
    h = f.run(Y, U)
    preds = np.array([g.update(Y[k], U[k])[0] for k in range(len(Y))])
    assert np.array_equal(h.y_pred, preds)
    assert np.array_equal(f.alpha, g.alpha) and np.array_equal(f.beta, g.beta)
    assert np.array_equal(h.alpha[-1], g.alpha)


def test_run_in_chunks_equals_one_run():
    """State carries across run() calls: two halves equal one record."""
    rng = np.random.default_rng(6)
    Y, U = arma_data(EXAMPLE_ALPHA, EXAMPLE_BETA, 400, rng)
    f, g = LMS(2, 2, 2, mu=0.01), LMS(2, 2, 2, mu=0.01)
    h = f.run(Y, U)
    g.run(Y[:123], U[:123])
    h2 = g.run(Y[123:], U[123:])
    assert np.array_equal(h.beta[123:], h2.beta)


def test_consistent_scaling_leaves_physical_estimates_invariant():
    """YNORM/UNORM, consistent form: the consistent scaling is the same filter on y/Yn, u/Un."""
    rng = np.random.default_rng(7)
    Y, U = arma_data([0.8], [[[0.5]]], 400, rng)
    ys, us = 3.0, 0.25
    f = LMS(1, mu=0.02, y_scale=ys, u_scale=us)
    h = f.run(Y, U)
    g = LMS(1, mu=0.02)
    hg = g.run(Y / ys, U / us)
    np.testing.assert_allclose(h.alpha, hg.alpha, rtol=1e-12)
    np.testing.assert_allclose(h.beta, hg.beta * ys / us, rtol=1e-12)


def test_listing_normalization_is_appendix_ii():
    """Listing mode scales only the regressors: ALPHA = alpha * YNORM, BETA = beta * UNORM."""
    rng = np.random.default_rng(8)
    Y, U = arma_data([0.8], [[[0.5]]], 300, rng)
    ys, us = 4.0, 2.0
    f = LMS(1, mu=0.003, y_scale=ys, u_scale=us, normalization="listing")
    h = f.run(Y, U)
    # explicit listing (Appendix II LMS)
    ALPHA, BETA, XS, US = 0.0, 0.0, 0.0, 0.0
    for k in range(len(Y)):
        yp = ALPHA * XS + BETA * US
        err = Y[k, 0] - yp
        ALPHA += 2 * 0.003 * XS * err
        BETA += 2 * 0.003 * US * err
        XS, US = Y[k, 0] / ys, U[k, 0] / us
    np.testing.assert_allclose(h.alpha[-1, 0], ALPHA / ys, rtol=1e-12)
    np.testing.assert_allclose(h.beta[-1, 0, 0, 0], BETA / us, rtol=1e-12)


def test_zero_step_size_freezes_a_coefficient():
    """Eq 6.25: mu = 0 holds alpha_2 at its preset value."""
    rng = np.random.default_rng(9)
    Y, U = arma_data(EXAMPLE_ALPHA, EXAMPLE_BETA, 300, rng)
    f = LMS(2, 2, 2, mu_alpha=[0.01, 0.0], mu_beta=0.01, alpha0=[1.0, -1.0])
    h = f.run(Y, U)
    assert np.all(h.alpha[:, 1] == -1.0)
    assert np.ptp(h.alpha[:, 0]) > 0


def test_numerator_order_below_n():
    """n_beta < n: beta has n_beta lags and the model pads the rest with zeros."""
    f = LMS(3, mu=0.01, n_beta=1)
    assert f.beta.shape == (1, 1, 1)
    assert f.model.M.shape == (3, 1, 1)


def test_mimo_2x2_shared_alphas_converge():
    """The 2x2, n = 2 example (poles .5 and .7) with pulse trains of different
    frequencies on the two inputs, N = 60,000: each shared alpha within 2 % of the truth."""
    from equivsys.sim.signals import pulsed_wave

    N = 60_000
    t = np.arange(N) * 1.0
    U = np.column_stack([pulsed_wave(t, 1.0, 2 * np.pi / 40), pulsed_wave(t, 1.0, 2 * np.pi / 23)])
    Y, U = arma_data(EXAMPLE_ALPHA, EXAMPLE_BETA, N, None, U=U)
    f = LMS(2, 2, 2, mu=0.05)  # mu recorded in docs/identification.md
    f.run(Y, U)
    rel = np.abs(f.alpha - EXAMPLE_ALPHA) / np.abs(EXAMPLE_ALPHA)
    assert np.all(rel < 0.02), rel


def test_padasip_filter_lms_same_trajectory():
    """Cross-check with padasip's FilterLMS (its mu = 2 * ours, regressor [y(k-1..), u(k-1..)])."""
    pa = pytest.importorskip("padasip")
    rng = np.random.default_rng(11)
    Y, U = arma_data([1.5, -0.7], [[[0.2]], [[0.1]]], 800, rng)
    mu = 0.004
    f = LMS(2, mu=mu, alpha0=[0.1, 0.0], beta0=[0.05, 0.0])
    h = f.run(Y, U)
    peer = pa.filters.FilterLMS(n=4, mu=2 * mu, w=np.array([0.1, 0.0, 0.05, 0.0]))
    traj = []
    y, u = Y[:, 0], U[:, 0]
    for k in range(len(y)):
        x = np.array([y[k - 1] if k >= 1 else 0.0, y[k - 2] if k >= 2 else 0.0,
                      u[k - 1] if k >= 1 else 0.0, u[k - 2] if k >= 2 else 0.0])
        peer.adapt(y[k], x)
        traj.append(peer.w.copy())
    traj = np.array(traj)
    np.testing.assert_allclose(h.alpha, traj[:, :2], rtol=0, atol=1e-10)
    np.testing.assert_allclose(h.beta[:, :, 0, 0], traj[:, 2:], rtol=0, atol=1e-10)


def test_model_is_arma_model():
    f = LMS(2, 1, 2, mu=0.01, alpha0=[0.5, 0.2], dt=0.05)
    mdl = f.model
    assert isinstance(mdl, ArmaModel) and mdl.r == 2 and mdl.m == 1 and mdl.dt == 0.05
    np.testing.assert_array_equal(mdl.alpha, [0.5, 0.2])
