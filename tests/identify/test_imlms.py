"""IMLMS (section II-F, eqs 2.64-2.73) and its Appendix II options."""

import numpy as np
import pytest

from equivsys import combine_denominators
from equivsys.identify import IMLMS, LMS

from .reference import lms_reference
from .test_lms import arma_data

KNOWN = np.array([1.2, -0.35])  # fixed part (poles .5, .7)
INC = np.array([0.9])  # incremental first-order mode at z = .9


def data(N=400, seed=0, m=1, r=1):
    rng = np.random.default_rng(seed)
    alpha = combine_denominators(KNOWN, INC)
    beta = rng.standard_normal((3, r, m)) * 0.2
    Y, U = arma_data(alpha, beta, N, rng)
    return Y, U, beta


@pytest.mark.parametrize("regressor", ["equation-error", "output-error"])
def test_eqs_2_69_2_73_match_reference(regressor):
    """Kernel equals an explicit-loop statement of the IMLMS predictor and updates."""
    Y, U, _ = data(300, m=2, r=2)
    mu_a, mu_b = [0.002], [0.004, 0.002, 0.001]  # small: the output-error form is fragile
    b0 = np.full((3, 2, 2), 0.05)
    f = IMLMS(KNOWN, 1, 2, 2, mu_alpha=mu_a, mu_beta=mu_b, alpha0=[0.5], beta0=b0,
              regressor=regressor)
    h = f.run(Y, U)
    ra, rb = lms_reference(Y, U, 1, 3, mu_a, mu_b, [0.5], b0,
                           output_error=regressor == "output-error", known=KNOWN)
    assert np.all(np.isfinite(h.alpha)) and np.all(np.isfinite(h.beta))
    np.testing.assert_allclose(h.alpha, ra, rtol=1e-12, atol=1e-14)
    np.testing.assert_allclose(h.beta, rb, rtol=1e-12, atol=1e-14)


def test_equation_error_imlms_is_lms_on_prefiltered_output():
    """Identity of eqs 2.69/2.73: with w = y - sum alpha_i y(k-i), IMLMS is an LMS on w."""
    Y, U, _ = data(500)
    f = IMLMS(KNOWN, 1, mu_alpha=0.01, mu_beta=0.0, alpha0=[0.3], beta0=np.zeros(3))
    h = f.run(Y, U)
    # with the numerator frozen at zero, the alpha_f update is LMS on w with AR order 1
    W = Y.copy()
    for i, a in enumerate(KNOWN, start=1):
        W[i:] -= a * Y[:-i]
    g = LMS(1, mu_alpha=0.01, mu_beta=0.0, alpha0=[0.3])
    # LMS predicts w(k) from w(k-1); IMLMS's target is y(k) = w(k) + sum alpha_i y(k-i)
    hg = g.run(W, np.zeros_like(U))
    np.testing.assert_allclose(h.alpha, hg.alpha, rtol=1e-10, atol=1e-13)


def test_exact_parameters_are_a_fixed_point():
    """Noise-free data from the model itself: started at the truth, nothing moves."""
    Y, U, beta = data(300)
    f = IMLMS(KNOWN, 1, mu_alpha=0.05, mu_beta=0.05, alpha0=INC, beta0=beta)
    h = f.run(Y, U)
    np.testing.assert_allclose(h.error, 0.0, atol=1e-13)
    np.testing.assert_allclose(f.alpha, INC, atol=1e-13)


def test_combined_model_order_and_denominator():
    """Eq 2.65/2.68: .model is the order n + p product of the two denominators."""
    f = IMLMS(KNOWN, 1, alpha0=INC)
    assert f.model.n == 3 and f.n_beta == 3
    np.testing.assert_allclose(np.sort(f.model.poles().real), [0.5, 0.7, 0.9], atol=1e-12)


def test_listing_guard_blocks_until_store_is_nonzero():
    """Appendix II IMLMS listing: the guard skips updates while XS(n + p, 1) == 0."""
    Y, U, _ = data(50)
    f = IMLMS(KNOWN, 1, mu_alpha=0.01, mu_beta=0.01, guard="listing")
    h = f.run(Y, U)
    first_nonzero = int(np.argmax(Y[:, 0] != 0))
    # the oldest slot (lag 3) holds y(k-3): non-zero from k = first_nonzero + 3
    assert h.updates == len(Y) - (first_nonzero + 3)


def test_count_guard_skips_first_store_length_samples():
    Y, U, _ = data(50)
    f = IMLMS(KNOWN, 1, mu_alpha=0.01, mu_beta=0.01, guard="count")
    assert f.run(Y, U).updates == 50 - 3


def test_run_equals_update_imlms():
    Y, U, _ = data(300, m=2, r=2)
    kw = dict(mu_alpha=0.002, mu_beta=0.002, regressor="output-error", alpha0=[0.4],
              beta0=np.full((3, 2, 2), 0.1), guard="listing")
    f, g = IMLMS(KNOWN, 1, 2, 2, **kw), IMLMS(KNOWN, 1, 2, 2, **kw)
    h = f.run(Y, U)
    for k in range(len(Y)):
        g.update(Y[k], U[k])
    assert np.array_equal(h.alpha[-1], g.alpha) and np.array_equal(f.beta, g.beta)
    assert g.updates == h.updates
