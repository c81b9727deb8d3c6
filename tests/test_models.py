"""equivsys.models: ZOH discretization, theoretical ARMA coefficients (chapter III), e_p."""

import numpy as np
import pytest
import scipy.signal

from equivsys import (
    ArmaModel,
    StateSpace,
    combine_denominators,
    discretize,
    parameter_error,
    theoretical_arma,
)
from equivsys.systems import modal_plant


def test_discretize_matches_scipy_cont2discrete():
    rng = np.random.default_rng(0)
    A = rng.standard_normal((4, 4)) - 3 * np.eye(4)
    B = rng.standard_normal((4, 2))
    H = rng.standard_normal((3, 4))
    d = discretize(StateSpace(A, B, H), 0.05)
    Ad, Bd, *_ = scipy.signal.cont2discrete((A, B, H, np.zeros((3, 2))), 0.05, method="zoh")
    np.testing.assert_allclose(d.A, Ad, rtol=1e-12)
    np.testing.assert_allclose(d.B, Bd, rtol=1e-12, atol=1e-15)


@pytest.mark.parametrize(
    "fs, a, alpha, beta",
    [(2, -0.5, 0.778801, 0.884797), (5, -0.5, 0.904837, 0.380650), (80, -0.5, 0.993769, 0.024922),
     (5, -2.0, 0.670320, 0.329680)],
)
def test_first_order_zoh_coefficients_table_3_2(fs, a, alpha, beta):
    """First order (Table 3.2 theory column): alpha = e^(aT), beta = (e^(aT) - 1) b / a, b = 2."""
    m = theoretical_arma(discretize(StateSpace([[a]], [[2.0]], [[1.0]]), 1.0 / fs))
    assert m.alpha[0] == pytest.approx(alpha, abs=5e-7)
    assert m.beta[0, 0, 0] == pytest.approx(beta, abs=5e-7)


def test_imlms_plant_coefficients_section_iii_d():
    """The sixth-order modal plant of section III-D at 10 Hz."""
    modes = [dict(omega=1.0, zeta=0.1, b=1.0, h=1.0), dict(omega=4.0, zeta=0.1, b=2.5, h=2.5),
             dict(omega=8.0, zeta=0.1, b=1.0, h=1.0)]
    m1 = theoretical_arma(discretize(modal_plant(modes[:1]), 0.1))
    np.testing.assert_allclose(m1.alpha, [1.970306, -0.980199], atol=5e-7)
    m12 = theoretical_arma(discretize(modal_plant(modes[:2]), 0.1))
    np.testing.assert_allclose(m12.beta.ravel(), [0.034994, -0.033795, -0.032321, 0.033209],
                               atol=5e-7)
    m2 = theoretical_arma(discretize(modal_plant(modes[1:2]), 0.1))
    np.testing.assert_allclose(combine_denominators(m1.alpha, m2.alpha), m12.alpha, atol=1e-12)
    full = theoretical_arma(discretize(modal_plant(modes), 0.1))
    np.testing.assert_allclose(
        full.alpha, [5.033278, -11.078346, 13.709740, -10.092620, 4.198158, -0.771052], atol=5e-6)


def test_arma_recursion_reproduces_state_space_simulation():
    """The exact ARMA model and the discrete state-space model give the same outputs."""
    rng = np.random.default_rng(1)
    A = rng.standard_normal((3, 3)) - 2 * np.eye(3)
    d = discretize(StateSpace(A, rng.standard_normal((3, 2)), rng.standard_normal((2, 3))), 0.1)
    mdl = theoretical_arma(d)
    U = rng.standard_normal((200, 2))
    x = np.zeros(3)
    Yss = np.empty((200, 2))
    for k in range(200):
        Yss[k] = d.H @ x
        x = d.A @ x + d.B @ U[k]
    Y = np.zeros((200, 2))
    for k in range(200):
        for i in range(1, 4):
            if k - i >= 0:
                Y[k] += mdl.alpha[i - 1] * Y[k - i] + mdl.beta[i - 1] @ U[k - i]
    np.testing.assert_allclose(Y, Yss, atol=1e-10)


def test_frequency_response_of_arma_equals_state_space():
    rng = np.random.default_rng(2)
    d = discretize(StateSpace(-np.eye(2) + 0.3 * rng.standard_normal((2, 2)),
                              rng.standard_normal((2, 2)), rng.standard_normal((2, 2))), 0.2)
    mdl = theoretical_arma(d)
    w = np.linspace(0.1, 10, 7)
    np.testing.assert_allclose(mdl.frequency_response(w), d.frequency_response(w), atol=1e-10)


def test_from_polynomial_mapping_eq_4_2():
    """a_i = -alpha_i, M_i = B_i (eq 4.2 times z^n)."""
    m = ArmaModel.from_polynomial([-1.2, 0.35], np.ones((2, 2, 2)), domain="z")
    np.testing.assert_array_equal(m.alpha, [1.2, -0.35])
    np.testing.assert_allclose(np.sort(m.poles().real), [0.5, 0.7])
    assert m.is_stable()
    s = ArmaModel.from_polynomial([5.0, 6.0], np.ones((2, 1, 1)), domain="s")
    assert s.is_stable() and not ArmaModel([1.0, 0.5], np.ones(2)).is_stable()


def test_parameter_error_table_3_2():
    """Eq 3.7 as root-sum-square: Table 3.2's .9040/.3857 against .9048/.3807 is 1.33 %."""
    assert parameter_error([0.9040, 0.3857], [0.904837, 0.380650]) == pytest.approx(1.33, abs=5e-3)
    assert parameter_error([0.9040, 0.3857], [0.904837, 0.380650], method="sum_abs") == \
        pytest.approx(1.42, abs=5e-3)


@pytest.mark.parametrize(
    "call, match",
    [
        (lambda: ArmaModel([], [1.0]), "alpha"),
        (lambda: ArmaModel([0.5], np.ones((2, 1, 1))), "beta"),
        (lambda: ArmaModel([np.nan], [1.0]), "alpha"),
        (lambda: ArmaModel([0.5], [1.0], domain="w"), "domain"),
        (lambda: StateSpace([[1.0, 2.0]], [[1.0]], [[1.0]]), "A"),
        (lambda: StateSpace([[1.0]], [[1.0], [2.0]], [[1.0]]), "B"),
        (lambda: StateSpace([[1.0]], [[1.0]], [[1.0, 2.0]]), "H"),
        (lambda: discretize(StateSpace([[1.0]], [[1.0]], [[1.0]]), -1.0), "dt"),
        (lambda: theoretical_arma(StateSpace([[1.0]], [[1.0]], [[1.0]])), "ss_discrete"),
        (lambda: parameter_error([1.0], [1.0, 2.0]), "estimate"),
    ],
)
def test_bad_input(call, match):
    with pytest.raises((ValueError, TypeError), match=match):
        call()


# -- direct term and delay (fit_arx's structure), model files ---------------------------------

def test_direct_term_and_delay_evaluate_the_difference_equation():
    """H(z) = (D + B_1 z^-d + B_2 z^-(d+1)) / (1 - alpha_1 z^-1 - alpha_2 z^-2)."""
    m = ArmaModel([1.2, -0.5], [[[0.3]], [[0.2]]], direct=[[0.7]], delay=3)
    z = np.exp(1j * np.linspace(0.1, 3.0, 9))
    ref = (0.7 + 0.3 * z ** -3 + 0.2 * z ** -4) / (1 - 1.2 / z + 0.5 / z ** 2)
    np.testing.assert_allclose(m.evaluate(z)[:, 0, 0], ref, atol=1e-12)
    alpha, M, D = m.proper_form()
    assert alpha.tolist() == [1.2, -0.5, 0.0, 0.0] and m.lags == 4 and D.tolist() == [[0.7]]
    with pytest.raises(ValueError, match="proper_form"):
        _ = m.M
    assert m.parameters().tolist() == [1.2, -0.5, 0.3, 0.2, 0.7]


@pytest.mark.parametrize("kw, match", [(dict(delay=0), "delay"), (dict(delay=1.5), "delay"),
                                       (dict(direct=[[1.0, 2.0]]), "direct"),
                                       (dict(delay=2, domain="s"), "delay"),
                                       (dict(direct=[[np.nan]]), "direct")])
def test_direct_and_delay_are_checked(kw, match):
    with pytest.raises((ValueError, TypeError), match=match):
        ArmaModel([0.5], [1.0], **kw)


def test_model_dict_round_trip_is_exact():
    import json

    m = ArmaModel([1.3, -0.6, 0.1], [[[0.3, 0.1], [0.0, 0.5]], [[0.2, -0.4], [0.1, 0.1]]],
                  dt=0.1, direct=[[0.2, 0.0], [0.0, -0.3]], delay=2)
    back = ArmaModel.from_dict(json.loads(json.dumps(m.to_dict())))
    for a in ("alpha", "beta", "direct"):
        assert np.array_equal(getattr(back, a), getattr(m, a))
    assert (back.delay, back.dt, back.domain) == (2, 0.1, "z")
    assert ArmaModel.from_dict(ArmaModel([0.5], [1.0]).to_dict()).has_direct is False


@pytest.mark.parametrize("edit, match", [
    (lambda d: d.pop("alpha"), "model.alpha: missing"),
    (lambda d: d.update(beta="x"), "model.beta"),
    (lambda d: d.update(beta=[[1.0], [2.0, 3.0]]), "model.beta"),
    (lambda d: d.update(format="other"), "model.format"),
    (lambda d: d.update(version=9), "model.version"),
    (lambda d: d.update(delay=0), "model.delay"),
    (lambda d: d.update(dt="fast"), "model.dt"),
    (lambda d: d.update(alpha=[]), "model.alpha")])
def test_bad_model_dicts_name_the_entry(edit, match):
    d = ArmaModel([0.5, 0.1], [1.0, 0.5], dt=0.1).to_dict()
    edit(d)
    with pytest.raises(ValueError, match=match):
        ArmaModel.from_dict(d)
