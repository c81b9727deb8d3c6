"""Batch least-squares numerator (section II-E, eqs 2.52-2.63)."""

import numpy as np
import pytest

from equivsys.identify import InsufficientExcitation, NumeratorWindow, estimate_numerator
from equivsys.sim.signals import pulsed_wave

from .test_lms import EXAMPLE_ALPHA, EXAMPLE_BETA, arma_data


def test_mimo_true_alphas_recover_every_entry():
    """With the true alphas the 2x2 numerator is recovered within 1e-8 (N = 60,000)."""
    N = 60_000
    t = np.arange(N) * 1.0
    U = np.column_stack([pulsed_wave(t, 1.0, 2 * np.pi / 40), pulsed_wave(t, 1.0, 2 * np.pi / 23)])
    Y, U = arma_data(EXAMPLE_ALPHA, EXAMPLE_BETA, N, None, U=U)
    beta, fit = estimate_numerator(Y, U, EXAMPLE_ALPHA, 2, full_output=True)
    assert fit.rank == 4
    np.testing.assert_allclose(beta, EXAMPLE_BETA, rtol=0, atol=1e-8)


def test_ordering_is_input_major_lag_minor():
    """Eq 2.55/2.56 ordering, returned in the API layout beta[i-1, l, j]."""
    rng = np.random.default_rng(0)
    beta_true = rng.standard_normal((3, 2, 3))
    Y, U = arma_data([0.5, 0.1, -0.05], beta_true, 500, rng)
    np.testing.assert_allclose(estimate_numerator(Y, U, [0.5, 0.1, -0.05], 3), beta_true,
                               atol=1e-10)


def test_rank_deficiency_is_reported():
    U = np.ones((100, 1))  # a constant input cannot separate two lags
    Y = np.zeros((100, 1))
    with pytest.warns(InsufficientExcitation):
        estimate_numerator(Y, U, [0.5, 0.2], 2)


def test_too_few_samples():
    with pytest.raises(ValueError, match="unknowns"):
        estimate_numerator(np.zeros(3), np.zeros(3), [0.5, 0.2], 2)


def test_window_min_and_max():
    """Chapter VI window: refuse below min_samples; keep at most max_samples equations."""
    w = NumeratorWindow(1, 1, history=1, min_samples=400, max_samples=1000)
    y = 0.0
    for k in range(1500):
        u = 1.0 if (k // 25) % 2 else -1.0
        if k == 300:
            assert not w.ready
            with pytest.raises(ValueError, match="min_samples"):
                w.estimate([0.9], 1)
        w.append([y], [u])
        y = 0.9 * y + 0.4 * u
    assert w.length == 1000
    Yw, Uw = w.records()
    assert Yw.shape == (1001, 1)
    np.testing.assert_allclose(w.estimate([0.9], 1).ravel(), [0.4], atol=1e-12)


def test_estimate_increment_is_the_equation_error_imlms_asymptote():
    """Batch counterpart of IMLMS: exact on noise-free data (known part .5, .7; new mode .9),
    and the alpha_2 preset is honoured."""
    from equivsys import combine_denominators
    from equivsys.identify import estimate_increment

    rng = np.random.default_rng(4)
    known, inc = np.array([1.2, -0.35]), np.array([1.6, -0.8])
    beta = rng.standard_normal((4, 2, 2)) * 0.1
    Y, U = arma_data(combine_denominators(known, inc), beta, 600, rng)
    a, b = estimate_increment(Y, U, known, 2)
    np.testing.assert_allclose(a, inc, atol=1e-9)
    np.testing.assert_allclose(b, beta, atol=1e-9)
    a, _ = estimate_increment(Y, U, known, 2, alpha_fixed=[np.nan, -0.8])
    assert a[1] == -0.8 and abs(a[0] - 1.6) < 1e-9
