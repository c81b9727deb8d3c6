"""realize() API: validation, s and z domains, Realization.to_state_space (eqs 4.1/4.2)."""

import numpy as np
import pytest

from equivsys import ArmaModel
from equivsys.realize import METHODS, realize
from equivsys.realize.examples import iv_f_exact


def test_model_must_be_an_arma_model():
    with pytest.raises(TypeError, match="model"):
        realize(([5.0, 6.0], np.ones((2, 2, 2))))


def test_unknown_method_and_option():
    with pytest.raises(ValueError, match="method"):
        realize(iv_f_exact(), "kalman")
    with pytest.raises(TypeError, match="options"):
        realize(iv_f_exact(), "partitioned-linear", h0=[[1, 0.25]])


def test_non_finite_and_inconsistent_models_are_rejected_by_arma_model():
    with pytest.raises(ValueError, match="beta"):
        ArmaModel([0.5], [[[np.nan]]])
    with pytest.raises(ValueError, match="beta"):
        ArmaModel([0.5], np.ones((2, 1, 1)))  # numerator order above n


def test_short_numerator_is_padded_eq_1_2():
    model = ArmaModel([0.9, -0.2], [[[1.0, 0.5]]])  # n_beta = 1 < n = 2, r = 1
    res = realize(model)
    assert res.residual < 1e-25 and np.allclose(res.M_fit[1], 0.0, atol=1e-14)


def test_z_and_s_domain_share_the_algebra():
    s_model = iv_f_exact()
    z_model = ArmaModel.from_polynomial(s_model.a, s_model.M, domain="z", dt=0.1)
    rs, rz = realize(s_model), realize(z_model)
    assert np.array_equal(rs.B, rz.B) and np.array_equal(rs.H, rz.H)
    assert rs.to_state_space().dt is None and rz.to_state_space().dt == 0.1


def test_realize_to_state_space_for_every_method():
    model = iv_f_exact()
    for method in METHODS:
        opts = {"h0": [[1.0, 0.25]]} if method.startswith("partitioned-") and method != \
            "partitioned-linear" else {}
        ss = realize(model, method=method, **opts).to_state_space()
        assert ss.n == 2 and not ss.is_discrete
        P = ss.evaluate(np.array([1j, 2.0 + 1j]))
        assert np.allclose(P, model.evaluate(np.array([1j, 2.0 + 1j])), atol=1e-5)
    assert realize(ArmaModel([0.5], [2.0], dt=0.2)).to_state_space().dt == 0.2


def test_realization_records_normalization_and_condition():
    res = realize(iv_f_exact())
    assert res.fixed == "ones" and res.cond == pytest.approx(np.linalg.cond([[1, 1], [-6, 6]]))
    assert res.L.shape == (2, 2) and not res.L.any()
