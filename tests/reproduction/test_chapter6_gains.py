"""Chapter VI published compensator gains (eqs 6.8-6.12 and 6.31-6.35).

Design models and weights come from the scenario files ``helicopter-failure.toml`` and
``dutch-roll-oscillation.toml`` (``[plant]``, ``[sampling]``, ``[design]``); the printed values
from their ``[reference]`` tables. Where the thesis misprints, the test asserts what we compute
and ``docs/errata.md`` ("Chapter V and VI") explains it.
"""

from __future__ import annotations

import numpy as np
import pytest
import scipy.optimize

from equivsys.design import design_compensator, kalman_gain, regulator_gain, setpoint_gain
from equivsys.models import StateSpace, discretize
from equivsys.scenarios import load_scenario


def design_from(name):
    sc = load_scenario(name)
    p, d = sc.data["plant"], sc.data["design"]
    dt = 1.0 / sc.data["sampling"]["rate_hz"]
    model = discretize(StateSpace(p["A"], p["B"], p["H"]), dt)
    Q = np.array(d["Q"], dtype=float) if "Q" in d else None
    comp = design_compensator(
        model.A, model.B, model.H, d["rho_filter"], d["rho_regulator"], Q=Q, Qu=d.get("Qu")
    )
    return model, comp, sc.data["reference"], dt


def upper(poles):
    """The eigenvalue with the largest imaginary part (the upper one of a complex pair)."""
    return poles[np.argmax(poles.imag)]


def s_plane(z, dt):
    s = np.log(z) / dt
    return abs(s), -s.real / abs(s)  # natural frequency (rad/s), damping ratio


@pytest.fixture(scope="module")
def heli():
    return design_from("helicopter-failure")


@pytest.fixture(scope="module")
def dutch():
    return design_from("dutch-roll-oscillation")


# --- VI-A, helicopter (eqs 6.8-6.12) -------------------------------------------------------------


def test_helicopter_open_loop_z_eq_6_8(heli):
    model, _, ref, _ = heli
    z = upper(np.linalg.eigvals(model.A))
    assert abs(z - complex(*ref["thesis_open_loop_z"])) < 0.005


def test_helicopter_K_eq_6_10(heli):
    _, comp, ref, _ = heli
    np.testing.assert_allclose(comp.K.ravel(), ref["thesis_K"], rtol=0.01)


def test_helicopter_C_eq_6_11(heli):
    _, comp, ref, _ = heli
    np.testing.assert_allclose(comp.C.ravel(), ref["thesis_C"], rtol=0.01)


def test_helicopter_F_eq_6_12(heli):
    _, comp, ref, _ = heli
    assert comp.F[0, 0] == pytest.approx(ref["thesis_F"], rel=0.01)


def test_helicopter_closed_loop_eigenvalues_and_damping(heli):
    """z = .754 +/- .16j are eig(Phi - Gamma C); zeta = .780 (the printed .48 is a misprint)."""
    _, comp, ref, dt = heli
    z = upper(comp.regulator_poles())
    assert abs(z - complex(*ref["thesis_closed_loop_z"])) < 0.005
    wn, zeta = s_plane(z, dt)
    assert wn == pytest.approx(ref["thesis_natural_frequency"], abs=0.02)
    assert zeta == pytest.approx(0.780, abs=0.005)
    assert abs(zeta - ref["thesis_damping_printed"]) > 0.25


def test_helicopter_C_needs_the_state_weight(heli):
    """No pure output weight rho H'H gives the printed C: matching C_2 = 15.4 leaves C_1 ~ 4.93."""
    model, _, ref, _ = heli
    c1_ref, c2_ref = ref["thesis_C"]

    def c(rho):
        return regulator_gain(model.A, model.B, model.H, rho).C.ravel()

    rho = scipy.optimize.brentq(lambda r: c(r)[1] - c2_ref, 50.0, 5000.0, xtol=1e-10)
    c1 = c(rho)[0]
    assert rho == pytest.approx(472.4, abs=0.1)
    assert c1 == pytest.approx(4.934, abs=0.001)
    assert abs(c1 / c1_ref - 1) > 0.05


def test_eq_6_6_minus_K_is_a_misprint(heli, dutch):
    """With the printed sign (-K) the estimator is unstable; with +K it is stable."""
    for model, comp, _, _ in (heli, dutch):
        assert np.max(np.abs(np.linalg.eigvals(model.A + comp.K @ model.H))) > 2.0
        assert np.max(np.abs(comp.estimator_poles())) < 0.96


# --- VI-C, Dutch roll (eqs 6.31-6.35) -------------------------------------------------------------


def test_dutch_roll_K_eq_6_33(dutch):
    _, comp, ref, _ = dutch
    np.testing.assert_allclose(comp.K.ravel(), ref["thesis_K"], rtol=0.01)


def test_dutch_roll_C_eq_6_34_has_positive_sign(dutch):
    """We compute C = +[55.8, 7.40]; the printed minus signs are misprints."""
    _, comp, ref, _ = dutch
    printed = np.array(ref["thesis_C_printed"])
    np.testing.assert_allclose(comp.C.ravel(), -printed, rtol=0.01)
    assert np.all(comp.C > 0)


def test_dutch_roll_printed_C_sign_contradicts_F_and_stability(dutch):
    model, comp, ref, _ = dutch
    printed = np.array([ref["thesis_C_printed"]])
    F_printed_sign = setpoint_gain(model.A, model.B, model.H, printed)[0, 0]
    assert F_printed_sign == pytest.approx(-27.65, abs=0.01)
    assert np.max(np.abs(np.linalg.eigvals(model.A - model.B @ printed))) > 2.0


def test_dutch_roll_F_eq_6_35(dutch):
    _, comp, ref, _ = dutch
    assert comp.F[0, 0] == pytest.approx(ref["thesis_F"], rel=0.01)


def test_dutch_roll_closed_loop_real_part_is_556_not_586(dutch):
    _, comp, ref, dt = dutch
    z = upper(comp.regulator_poles())
    printed = complex(*ref["thesis_closed_loop_z"])
    assert z.imag == pytest.approx(printed.imag, abs=0.001)
    assert z.real == pytest.approx(0.556, abs=0.0005)
    assert abs(z.real - printed.real) > 0.025
    wn, zeta = s_plane(z, dt)
    assert wn == pytest.approx(13.38, abs=0.01)
    assert zeta == pytest.approx(0.699, abs=0.001)


def test_dutch_roll_weights_are_narrowly_determined(dutch):
    """Eqs 6.33-6.35: only rho_C near 2000 rounds to [55.8, 7.40]; rho_K >= ~920 for K."""
    model, _, ref, _ = dutch

    def rounds(rho):
        c = regulator_gain(model.A, model.B, model.H, rho).C.ravel()
        return np.round(c[0], 1) == 55.8 and np.round(c[1], 2) == 7.40

    assert rounds(2000.0) and not rounds(1990.0) and not rounds(2010.0)
    np.testing.assert_array_equal(
        np.round(kalman_gain(model.A, model.H, 1e3).K.ravel(), 3), ref["thesis_K"]
    )
    k = kalman_gain(model.A, model.H, 500.0).K.ravel()
    assert not np.array_equal(np.round(k, 3), ref["thesis_K"])


@pytest.mark.parametrize(
    ("which", "rho_below", "rho_from", "digits"),
    [("heli", 402.0, 403.0, 2), ("dutch", 921.0, 922.0, 3)],
)
def test_filter_weight_thresholds(which, rho_below, rho_from, digits, request):
    """The printed K is the large-rho_K limit to the printed digits (rho_K >= 403 / >= 922)."""
    model, _, ref, _ = request.getfixturevalue(which)

    def rounded(rho):
        return np.round(kalman_gain(model.A, model.H, rho).K.ravel(), digits)

    assert not np.array_equal(rounded(rho_below), ref["thesis_K"])
    for rho in (rho_from, 1e3, 1e6, 1e10):
        np.testing.assert_array_equal(rounded(rho), ref["thesis_K"])
