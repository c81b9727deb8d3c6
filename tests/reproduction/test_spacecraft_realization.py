"""Spacecraft exact ARMA model (section VI-B): poles at z = 1 need the T_H fallback.

Section IV-E: det(T_H) = d(1)^(n-1) with the thesis's row of ones, zero for the
rigid-body double pole at z = 1; the fallback H_U = e_1' (T_H = I) realizes it.
"""

import numpy as np
import pytest
import scipy.linalg

from equivsys import StateSpace, discretize, theoretical_arma
from equivsys.realize import realize
from equivsys.realize.linear import partitioned_linear

T = 0.05


def spacecraft(mimo=False, m2=0.716, m3=2.817, k1=2.0686, k2=1.3659, zeta=0.005):
    """Three masses (eqs 6.15-6.21, inferred values), modal damping zeta."""
    Mm = np.diag([1.0, m2, m3])
    K = np.array([[k1, -k1, 0.0], [-k1, k1 + k2, -k2], [0.0, -k2, k2]])
    w2, V = scipy.linalg.eigh(K, Mm)
    w = np.sqrt(np.clip(w2, 0.0, None))
    D = Mm @ V @ np.diag(2 * zeta * w * (w2 > 1e-9)) @ V.T @ Mm
    A = np.zeros((6, 6))
    A[0::2, 1::2] = np.eye(3)
    A[1::2, 0::2] = -np.linalg.solve(Mm, K)
    A[1::2, 1::2] = -np.linalg.solve(Mm, D)
    if mimo:  # the MIMO variant of section VI-B
        B = np.zeros((6, 2))
        B[3, 0] = B[5, 1] = 1.0
        H = np.zeros((2, 6))
        H[0, 2] = H[1, 4] = 1.0
    else:
        B = np.zeros((6, 1))
        B[3, 0] = 1.0
        H = np.zeros((1, 6))
        H[0, 2] = 1.0
    return StateSpace(A, B, H)


def numerator_response(coeffs, z):
    """sum_k N_k z^(n-k) at each z, shape (len(z), r, m)."""
    n = coeffs.shape[0]
    return np.einsum("zk,krm->zrm", z[:, None] ** (n - 1 - np.arange(n))[None, :], coeffs)


@pytest.mark.parametrize("mimo", [False, True])
def test_spacecraft_order_6_through_first_state_fallback(mimo):
    plant = discretize(spacecraft(mimo), T)
    model = theoretical_arma(plant)
    assert np.allclose(np.sort(np.abs(model.poles()))[-2:], 1.0, atol=1e-4)  # rigid body
    with pytest.raises(ValueError, match="singular"):
        partitioned_linear(model.a, model.M, normalization="ones")
    res = realize(model)
    assert res.fixed == "first-state" and res.n == 6 and res.cond == pytest.approx(1.0)
    assert np.allclose(np.poly(res.A)[1:], model.a, atol=1e-12)  # same d(z)
    # independent path: Markov parameters of the realization (models.theoretical_arma)
    back = theoretical_arma(res.to_state_space())
    assert np.allclose(back.alpha, model.alpha, atol=1e-10)
    # frequency response away from z = 1: P_r - P_m = (N_r - N_m)/d with d shared exactly,
    # so the relative response error is |N_r - N_m| / |N_m| (no division by the tiny d(z))
    w = np.linspace(0.05, np.pi / T, 400)
    z = np.exp(1j * w * T)
    Nm = numerator_response(model.M, z)
    Nr = numerator_response(res.M_fit, z)
    if not mimo:  # the acceptance case: pointwise relative error
        rel = np.max(np.abs(Nr - Nm), axis=(1, 2)) / np.max(np.abs(Nm), axis=(1, 2))
        assert rel.max() < 1e-8
    else:  # 2x2 variant: H_L by least squares with cond(T_B) ~ 1e10; normalized by max |N_m|
        cond_tb = partitioned_linear(model.a, model.M).cond_tb
        rel = np.max(np.abs(Nr - Nm)) / np.max(np.abs(Nm))
        assert rel < min(1e-6, 1e-13 * cond_tb)
    # direct evaluation H (zI - A)^-1 B against the physical plant, above the modes
    hi = w > 4.0
    Pr = res.to_state_space().evaluate(z[hi])
    Pp = plant.evaluate(z[hi])
    tol = 1e-8 if not mimo else min(1e-6, 1e-13 * partitioned_linear(model.a, model.M).cond_tb)
    assert np.max(np.abs(Pr - Pp)) / np.max(np.abs(Pp)) < tol
