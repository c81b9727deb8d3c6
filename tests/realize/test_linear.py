"""Partitioned linear algorithm, eqs 4.41-4.53, and its conditioning fallback (section IV-E)."""

import numpy as np
import pytest
from _realize_helpers import random_model, relative_response_error, unit_circle

from equivsys import ArmaModel
from equivsys.realize import realize
from equivsys.realize.examples import iv_f_exact, iv_f_inexact
from equivsys.realize.faddeeva import resolvent_numerators
from equivsys.realize.linear import partitioned_linear

B1 = [[0.06, 0.07], [0.13, -0.015]]
B2 = [[-0.027, -0.0215], [-0.046, 0.093]]


def test_section_1_2_worked_mapping_example_and_simulation():
    model = ArmaModel([1.2, -0.35], [B1, B2])
    res = realize(model)
    assert np.allclose(res.A, [[1.2, 1], [-0.35, 0]], atol=1e-15)
    assert np.allclose(res.B, [[0.1, 0.05], [-0.04, 0.02]], atol=1e-14)
    assert np.allclose(res.H, [[1, 1], [0.5, -2]], atol=1e-13)
    assert res.residual < 1e-25
    # ARMA recursion (sign convention of eqs 2.1/2.2) against x(k+1) = Phi x + Gamma u, y = H x
    rng = np.random.default_rng(0)
    U = rng.normal(size=(200, 2))
    y_arma = np.zeros((200, 2))
    for k in range(200):
        for i in (1, 2):
            if k - i >= 0:
                y_arma[k] += model.alpha[i - 1] * y_arma[k - i] + model.beta[i - 1] @ U[k - i]
    x = np.zeros(2)
    y_ss = np.zeros((200, 2))
    for k in range(200):
        y_ss[k] = res.H @ x
        x = res.A @ x + res.B @ U[k]
    assert np.max(np.abs(y_ss - y_arma)) < 1e-13


@pytest.mark.parametrize("n", [2, 3, 4])
def test_det_T_H_equals_d1_power_n_minus_1(n):
    rng = np.random.default_rng(10 + n)
    a = rng.normal(size=n)
    C = resolvent_numerators(a)
    T_H = np.stack([np.ones(n) @ C[k] for k in range(n)])
    d1 = 1.0 + a.sum()
    assert np.linalg.det(T_H) == pytest.approx(d1 ** (n - 1), rel=1e-9)
    sol = partitioned_linear(a, rng.normal(size=(n, 2, 2)), normalization="ones")
    assert sol.cond == pytest.approx(np.linalg.cond(T_H), rel=1e-9)


def test_pole_at_z_1_falls_back_to_first_state():
    # (z - 1)(z - 0.5): d(1) = 0, T_H singular with the thesis's row of ones
    a = np.poly([1.0, 0.5])[1:]
    M = np.array([[[1.0, 2.0], [0.5, -1.0]], [[-0.3, 0.4], [0.2, 0.7]]])
    with pytest.raises(ValueError, match="normalization"):
        partitioned_linear(a, M, normalization="ones")
    sol = partitioned_linear(a, M)
    assert sol.fixed == "first-state"
    assert sol.cond == pytest.approx(1.0)  # T_H = I
    assert np.array_equal(sol.H[0], [1.0, 0.0])


def test_auto_keeps_thesis_normalization_below_cond_limit():
    a = iv_f_inexact().a
    M = iv_f_inexact().M
    assert partitioned_linear(a, M).fixed == "ones"
    sol = partitioned_linear(a, M, cond_limit=6.0)  # cond(T_H) = 6.34 > 6
    assert sol.fixed == "first-state"


def test_first_state_gives_the_same_refit_as_ones_on_eq_4_63():
    m = iv_f_inexact()
    ones = partitioned_linear(m.a, m.M, normalization="ones")
    first = partitioned_linear(m.a, m.M, normalization="first-state")
    assert np.allclose(first.M_fit, ones.M_fit, atol=1e-13)
    assert first.residual == pytest.approx(ones.residual, rel=1e-10)
    # the two are related by T = C_1 + ... + C_n
    T = resolvent_numerators(m.a).sum(axis=0)
    assert np.allclose(first.H @ T, ones.H, atol=1e-12)
    assert np.allclose(np.linalg.solve(T, first.B), ones.B, atol=1e-12)


def test_dual_normalization_is_exact_on_exact_data_eq_4_54():
    sol = partitioned_linear(iv_f_exact().a, iv_f_exact().M, normalization="dual")
    assert sol.fixed == "dual"
    assert np.array_equal(sol.B[:, 0], [1.0, 1.0])
    assert sol.residual < 1e-25


@pytest.mark.parametrize("r,m", [(1, 1), (1, 3), (3, 1), (2, 2)])
@pytest.mark.parametrize("normalization", ["ones", "first-state", "dual"])
def test_exact_realization_all_normalizations_and_edge_sizes(r, m, normalization):
    rng = np.random.default_rng(100 * r + m)
    ss, model = random_model(rng, 4, r, m)
    res = realize(model, normalization=normalization)
    assert res.A.shape == (4, 4) and res.B.shape == (4, m) and res.H.shape == (r, 4)
    assert relative_response_error(res.to_state_space(), model, unit_circle()) < 1e-9


@pytest.mark.parametrize("r,m", [(1, 2), (3, 1)])
def test_inexact_r1_or_m1_fit_exactly(r, m):
    """With r = 1 or m = 1 there is no overdetermined step: any coefficients are fitted."""
    rng = np.random.default_rng(7)
    M = rng.normal(size=(3, r, m))
    sol = partitioned_linear([0.2, -0.1, 0.05], M)
    assert sol.residual < 1e-24


def test_bad_input_names_the_argument():
    with pytest.raises(ValueError, match="M"):
        partitioned_linear([1.0, 2.0], np.ones((3, 2, 2)))
    with pytest.raises(ValueError, match="M"):
        partitioned_linear([1.0], [[[np.inf]]])
    with pytest.raises(ValueError, match="a"):
        partitioned_linear([[1.0]], [[[1.0]]])
    with pytest.raises(ValueError, match="normalization"):
        partitioned_linear([1.0], [[[1.0]]], normalization="twos")
    with pytest.raises(ValueError, match="cond_limit"):
        partitioned_linear([1.0], [[[1.0]]], cond_limit=0.5)
    with pytest.raises(TypeError, match="a, M"):
        partitioned_linear(["x"], [[[1.0]]])
