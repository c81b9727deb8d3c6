"""Table 4.2 (IV-F inexact case, eqs 4.63-4.66, reconstructed where garbled)."""

import numpy as np
import pytest

from equivsys.realize import realize
from equivsys.realize.examples import SEED_H0, THESIS, iv_f_inexact

OPTIONS = {
    "sdfp": dict(start="random", seed=0),
    "partitioned-sdfp": dict(h0=SEED_H0),
    "partitioned-newton": dict(h0=SEED_H0),
    "partitioned-linear": {},
}


@pytest.fixture(scope="module")
def results():
    return {meth: realize(iv_f_inexact(), meth, **opt) for meth, opt in OPTIONS.items()}


def test_sdfp_reaches_3_40e_7(results):
    thesis = f"{THESIS['table-4.2']['sdfp'][1]:.2e}"
    assert f"{results['sdfp'].residual:.2e}" == "3.40e-07" == thesis
    assert np.allclose(results["sdfp"].H[1], [4.13456, -0.06121], atol=1e-4)  # full optimum


def test_partitioned_sdfp_reaches_4_44e_6(results):
    assert f"{results['partitioned-sdfp'].residual:.2e}" == "4.44e-06"


def test_partitioned_newton_reaches_partitioned_minimum_not_7_36e_7(results):
    """The printed 7.36e-7 lies below the partitioned cost's global minimum (docs/errata.md)."""
    newton = results["partitioned-newton"]
    assert f"{newton.residual:.2e}" == "4.44e-06"
    assert newton.residual == pytest.approx(results["partitioned-sdfp"].residual, rel=1e-6)
    assert newton.residual > THESIS["table-4.2"]["partitioned-newton"][1]


def test_partitioned_linear_least_squares_optimum_eq_4_64(results):
    res = results["partitioned-linear"]
    assert res.function_calls == 1
    assert f"{res.residual:.3e}" == "2.479e-04"
    assert np.allclose(res.B, [[0.03979, 0.22930], [1.07021, 0.79070]], atol=5e-6)
    assert np.allclose(res.B, THESIS["B-4.64"], atol=0.005)  # printed to two decimals
    assert np.allclose(res.H[1], [4.13692, -0.06183], atol=5e-6)


def test_dropped_s_term_reproduces_printed_refit_eq_4_66():
    res = realize(iv_f_inexact(drop_s_term=True))
    row2 = res.M_fit[:, 1, :]  # [[s coeff (1,0), s coeff (1,1)], [const (1,0), const (1,1)]]
    assert round(row2[0, 0], 3) == 0.057 and round(row2[0, 1], 3) == 0.907
    assert round(row2[1, 1], 3) == 3.156
    assert round(row2[1, 0], 3) == 4.080  # printed 4.086: errata
    assert round(res.H[1, 0], 2) == 4.33 and round(res.H[1, 1], 2) == -0.11  # ".32 ... -.?0"
    assert f"{res.residual:.3e}" == "3.508e-03"  # printed 3.51E-4: exponent differs (errata)


def test_function_call_ordering(results):
    calls = {k: v.function_calls for k, v in results.items()}
    assert calls["sdfp"] > calls["partitioned-sdfp"] > calls["partitioned-newton"] > 1
