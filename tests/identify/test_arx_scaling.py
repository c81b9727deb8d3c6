"""fit_arx on records of extreme magnitude (the least-squares problem of eq 2.30).

A found defect (by an attacker): ``fit_arx(y * 1e300, u * 1e300, 1)`` on a finite record
returned alpha = 0, beta = 0 with an overflow RuntimeWarning and a "rank 0" warning: the
column norms of the regression (a sum of squares) overflowed to inf, so every scaled column
was 0. The equation-error optimum is invariant under scaling: multiplying the outputs by c_y
and the inputs by c_u leaves alpha as it is and multiplies each numerator coefficient by
c_y / c_u. That is checked here for magnitudes from 1e-300 to 1e307; for a record of ordinary
magnitude the result is still that of the plain column-scaled solve, bit for bit.
"""

import warnings

import numpy as np
import pytest

from equivsys.identify import fit_arx


def noisy_second_order(N=400, seed=3):
    rng = np.random.default_rng(seed)
    u = rng.standard_normal(N)
    y = np.zeros(N)
    for k in range(2, N):
        y[k] = 1.5 * y[k - 1] - 0.7 * y[k - 2] + 0.4 * u[k - 1] + 0.2 * u[k - 2]
    return y + 0.05 * rng.standard_normal(N), u  # noise: the fit is not exact


@pytest.mark.parametrize("c_y, c_u", [(1e300, 1e300), (1e307, 1e307), (1e-300, 1e-300),
                                      (1e160, 1.0), (1e200, 1e-100), (1e-200, 1e100)])
def test_scaling_the_record_scales_the_model(c_y, c_u):
    y, u = noisy_second_order()
    ref = fit_arx(y, u, 2)
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # no overflow, no rank deficiency
        got = fit_arx(y * c_y, u * c_u, 2)
    np.testing.assert_allclose(got.alpha, ref.alpha, rtol=1e-9)
    np.testing.assert_allclose(got.beta, ref.beta * (c_y / c_u), rtol=1e-9)


def test_ordinary_record_gives_the_plain_column_scaled_solve_bit_for_bit():
    y, u = noisy_second_order()
    n, N = 2, y.size
    A = np.array([[y[k - 1], y[k - 2], u[k - 1], u[k - 2]] for k in range(n, N)])
    norms = np.linalg.norm(A, axis=0)
    theta = np.linalg.lstsq(A / norms, y[n:], rcond=None)[0] / norms
    got = fit_arx(y, u, n)
    np.testing.assert_array_equal(np.concatenate((got.alpha, got.beta.ravel())), theta)
