"""Batched engine: every case is bit-identical to its filter run alone."""

import numpy as np
import pytest

from equivsys.identify import IMLMS, LMS, run_batch


def _check(res, filters, Y, U):
    for b, f in enumerate(filters):
        h = f.run(Y[b], U[b])
        assert np.array_equal(res.alpha[b], f.alpha)
        assert np.array_equal(res.beta[b], f.beta)
        assert res.updates[b] == h.updates
        if res.error is not None:
            assert np.array_equal(res.error[b], h.error)


@pytest.mark.parametrize("kw", [
    dict(),
    dict(regressor="output-error", normalization="listing", y_scale=2.0),
])
def test_lms_batch_equals_single_filters(kw):
    rng = np.random.default_rng(0)
    B, N, r, m = 11, 150, 2, 1  # B not a multiple of the block: padded lanes
    Y, U = rng.standard_normal((B, N, r)), rng.standard_normal((B, N, m))
    mua = rng.uniform(0.0, 0.01, (B, 2))
    a0 = rng.uniform(-0.2, 0.2, (B, 2))
    us = rng.uniform(0.5, 2.0, (B, 1))
    res = run_batch(Y, U, 2, mu_alpha=mua, mu_beta=0.004, alpha0=a0, u_scale=us,
                    record="error", **kw)
    fs = [LMS(2, m, r, mu_alpha=mua[b], mu_beta=0.004, alpha0=a0[b], u_scale=us[b], **kw)
          for b in range(B)]
    _check(res, fs, Y, U)


def test_imlms_batch_with_guard_equals_single_filters():
    rng = np.random.default_rng(1)
    B, N = 9, 120
    Y, U = rng.standard_normal((B, N)), rng.standard_normal((B, N))
    res = run_batch(Y, U, 2, known_alpha=[0.5], mu_alpha=0.01, mu_beta=[0.01, 0.02, 0.0],
                    guard="count", regressor="output-error")
    fs = [IMLMS([0.5], 2, mu_alpha=0.01, mu_beta=[0.01, 0.02, 0.0], guard="count",
                regressor="output-error") for _ in range(B)]
    _check(res, fs, Y, U)


def test_batch_rejects_bad_input():
    Y = np.zeros((3, 10))
    with pytest.raises(ValueError):
        run_batch(Y, np.zeros((3, 9)), 1)
    bad = Y.copy()
    bad[1, 4] = np.nan
    with pytest.raises(ValueError, match="finite"):
        run_batch(bad, Y, 1)
    with pytest.raises(ValueError):
        run_batch(Y, Y, 1, record="all")
