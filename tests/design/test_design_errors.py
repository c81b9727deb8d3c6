"""Bad input gives clear errors naming the argument; model defects are reported, not crashes."""

from __future__ import annotations

import numpy as np
import pytest

from equivsys.design import (
    DesignError,
    UncontrollableModeError,
    UndetectableModeError,
    design_compensator,
    kalman_gain,
    regulator_gain,
)

PHI = np.array([[1.1, 0.1], [0.0, 0.9]])
GAM = np.array([[0.0], [1.0]])
H = np.array([[1.0, 0.0]])


@pytest.mark.parametrize(
    ("kwargs", "exc", "match"),
    [
        (dict(Phi=np.ones((2, 3))), ValueError, "Phi: expected a square"),
        (dict(Phi=np.ones(2)), ValueError, "Phi: expected a 2-d"),
        (dict(Gamma=np.ones((3, 1))), ValueError, "Gamma: expected shape"),
        (dict(H=np.ones((1, 3))), ValueError, "H: expected shape"),
        (dict(Phi=[[np.nan, 0.0], [0.0, 0.5]]), ValueError, "Phi: entries must be finite"),
        (dict(Gamma=[[np.inf], [1.0]]), ValueError, "Gamma: entries must be finite"),
        (dict(H=[[1.0 + 1j, 0.0]]), TypeError, "H: expected real"),
        (dict(Phi="abc"), TypeError, "Phi"),
        (dict(Phi=[[1.0, 0.0], [0.0]]), ValueError, "Phi"),
        (dict(rho_filter=0.0), ValueError, "rho_filter"),
        (dict(rho_regulator=-1.0), ValueError, "rho_regulator"),
        (dict(rho_filter=np.nan), ValueError, "rho_filter"),
        (dict(rho_regulator="big"), TypeError, "rho_regulator"),
        (dict(Q=np.ones((3, 3))), ValueError, "Q: expected"),
        (dict(Q=[[1.0, 2.0], [0.0, 1.0]]), ValueError, "Q: expected a symmetric"),
        (dict(Q=[[1.0, 0.0], [0.0, -1.0]]), ValueError, "Q: expected a positive semi-definite"),
        (dict(Qu=0.0), ValueError, "Qu: expected a positive definite"),
        (dict(Qu=np.eye(2)), ValueError, "Qu: expected"),
        (dict(setpoint="exact"), ValueError, "setpoint"),
    ],
)
def test_design_compensator_rejects_bad_arguments(kwargs, exc, match):
    args = dict(Phi=PHI, Gamma=GAM, H=H, rho_filter=1e3, rho_regulator=10.0)
    args.update(kwargs)
    with pytest.raises(exc, match=match):
        design_compensator(**args)


def test_undetectable_pair_is_reported():
    """(Phi, H) with an unobservable unstable mode: UndetectableModeError naming the mode."""
    with pytest.raises(UndetectableModeError, match="not detectable") as info:
        kalman_gain(PHI, [[0.0, 1.0]], 1e3)
    np.testing.assert_allclose(info.value.eigenvalues, [1.1])
    with pytest.raises(UndetectableModeError):
        design_compensator(PHI, GAM, [[0.0, 1.0]], 1e3, 10.0)


def test_uncontrollable_mode_is_reported():
    """An unstable mode the input cannot reach: UncontrollableModeError, not a solver crash."""
    Phi = np.diag([1.1, 0.9])
    with pytest.raises(UncontrollableModeError, match="z = 1.1") as info:
        regulator_gain(Phi, [[0.0], [1.0]], [[1.0, 1.0]], 10.0)
    np.testing.assert_allclose(info.value.eigenvalues, [1.1])
    assert isinstance(info.value, DesignError) and isinstance(info.value, ValueError)


def test_state_weight_must_detect_unstable_modes():
    """A Q blind to an unstable mode leaves the DARE without a stabilizing solution."""
    with pytest.raises(UndetectableModeError, match="state weight Q"):
        regulator_gain(PHI, GAM, H, 1.0, Q=np.diag([0.0, 1.0]))


def test_kalman_and_regulator_argument_errors():
    with pytest.raises(ValueError, match="rho"):
        kalman_gain(PHI, H, 0.0)
    with pytest.raises(ValueError, match="R: expected a positive definite"):
        kalman_gain(PHI, H, 1.0, R=-1.0)
    with pytest.raises(ValueError, match="Gamma_w"):
        kalman_gain(PHI, H, 1.0, Gamma_w=np.ones((3, 1)))
    with pytest.raises(UncontrollableModeError, match="Gamma_w"):
        kalman_gain(PHI, H, 1.0, Gamma_w=[[0.1], [-0.2]])  # eigenvector of the 0.9 mode
    with pytest.raises(ValueError, match="rho"):
        regulator_gain(PHI, GAM, H, np.inf)


def test_step_rejects_bad_samples():
    comp = design_compensator(PHI, GAM, H, 1e3, 10.0)
    with pytest.raises(ValueError, match="y_com"):
        comp.step([0.0], [0.0, 1.0])
    with pytest.raises(ValueError, match="y: entries must be finite"):
        comp.step(np.array([np.nan]), [0.0])
    with pytest.raises(ValueError, match="u"):
        comp.update([0.0], [1.0, 2.0])
    with pytest.raises(ValueError, match="margin"):
        comp.is_stable(margin=-0.1)


def test_detectability_does_not_depend_on_the_weight_magnitude():
    """Eq 5.14 needs (Phi, (rho H'H)^(1/2)) detectable, which holds for every rho > 0 or for
    none. Found by a new user: the model-building design on this model (the rigid body and a
    first IMLMS mode, section VI-B) was refused at rho_C 1e8 as "does not detect z = 1"
    while it designed at 550; the PBH test's tolerance, relative to the norm of
    [Phi; Q^(1/2)], grew with sqrt(rho)."""
    Phi = [[1.0, 0.05, 0.0, 0.0], [0.0, 1.0, 0.0, 0.0],
           [0.0, 0.0, 1.9975775268394542, 1.0], [0.0, 0.0, -1.0, 0.0]]
    Gamma = [[0.00042036851039966], [0.01681474041598634], [-0.1607744144616541],
             [0.1609701517163669]]
    H = [[0.4696854864800653, 0.0, 1.0, 1.0]]
    for rho in (1.0, 550.0, 1e8, 1e9, 1e12):
        gain = regulator_gain(Phi, Gamma, H, rho)
        assert np.max(np.abs(np.linalg.eigvals(
            np.asarray(Phi) - np.asarray(Gamma) @ gain.C))) < 1.0, rho
