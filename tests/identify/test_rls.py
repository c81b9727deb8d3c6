"""RLS baseline (spec 01 section 2.2, eqs 2.15/2.16)."""

import numpy as np
import pytest

from equivsys.identify import RLS

from .reference import rls_reference
from .test_lms import SPEC02_ALPHA, SPEC02_BETA, arma_data


def test_eq_2_16_sequential_mimo_matches_reference():
    rng = np.random.default_rng(1)
    Y, U = arma_data(SPEC02_ALPHA, SPEC02_BETA, 200, rng)
    f = RLS(2, 2, 2, p0=100.0, forgetting=0.99)
    h = f.run(Y, U)
    ref = rls_reference(Y, U, 2, 100.0, lam=0.99)
    np.testing.assert_allclose(h.alpha, ref[:, :2], rtol=1e-9, atol=1e-12)
    np.testing.assert_allclose(h.beta.reshape(len(Y), -1), ref[:, 2:], rtol=1e-9, atol=1e-12)


def test_noise_free_mimo_recovered_exactly():
    """Spec 01 section 3.3: noise-free 2x2 data give back all 10 parameters."""
    rng = np.random.default_rng(2)
    Y, U = arma_data(SPEC02_ALPHA, SPEC02_BETA, 400, rng)
    f = RLS(2, 2, 2)
    f.run(Y, U)
    np.testing.assert_allclose(f.alpha, SPEC02_ALPHA, atol=1e-6)
    np.testing.assert_allclose(f.beta, SPEC02_BETA, atol=1e-6)


def test_run_equals_update():
    rng = np.random.default_rng(3)
    Y, U = arma_data(SPEC02_ALPHA, SPEC02_BETA, 200, rng)
    f, g = RLS(2, 2, 2, forgetting=0.98), RLS(2, 2, 2, forgetting=0.98)
    h = f.run(Y, U)
    preds = np.array([g.update(Y[k], U[k])[0] for k in range(len(Y))])
    assert np.array_equal(h.y_pred, preds) and np.array_equal(f.P, g.P)


@pytest.mark.parametrize("bad", [0.0, 1.5, -1.0])
def test_forgetting_out_of_range(bad):
    with pytest.raises(ValueError, match="forgetting"):
        RLS(1, forgetting=bad)
