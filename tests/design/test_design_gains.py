"""Kalman predictor (eqs 5.7-5.8), LQ regulator (eqs 5.13-5.14) and the DARE fallback."""

from __future__ import annotations

import warnings

import numpy as np
import pytest
import scipy.linalg

from equivsys.design import RiccatiError, kalman_gain, regulator_gain, solve_dare
from equivsys.design import riccati as riccati_mod

from ._helpers import random_system


def test_kalman_gain_satisfies_eqs_5_7_and_5_8(heli):
    K, P = kalman_gain(heli.Phi, heli.H, heli.rho_filter)
    Phi, H, W = heli.Phi, heli.H, heli.rho_filter * np.eye(2)
    # (5.7): K = Phi P H' (R + H P H')^-1
    np.testing.assert_allclose(
        K, Phi @ P @ H.T @ np.linalg.inv(np.eye(1) + H @ P @ H.T), rtol=1e-12
    )
    # (5.8) in the printed (Joseph-like) form: P = (Phi - KH) P (Phi - KH)' + K R K' + rho Q
    A = Phi - K @ H
    np.testing.assert_allclose(A @ P @ A.T + K @ K.T + W, P, rtol=1e-10)
    assert np.all(np.linalg.eigvalsh(P) > 0)
    assert np.max(np.abs(np.linalg.eigvals(A))) < 1


def test_kalman_options_gamma_w_and_R(dutch):
    """Gamma_w and R enter as rho Gamma_w Gamma_w' and R (checked against the DARE directly)."""
    Gw = np.array([[1.0], [0.5]])
    K, P = kalman_gain(dutch.Phi, dutch.H, 3.0, Gamma_w=Gw, R=2.0)
    X = scipy.linalg.solve_discrete_are(dutch.Phi.T, dutch.H.T, 3.0 * Gw @ Gw.T, 2.0 * np.eye(1))
    np.testing.assert_allclose(P, X, rtol=1e-10)
    np.testing.assert_allclose(
        K, dutch.Phi @ X @ dutch.H.T / (2.0 + dutch.H @ X @ dutch.H.T), rtol=1e-10
    )


def test_kalman_gain_tends_to_limit_with_rho(heli):
    """Section VI-A (eq 6.10): K grows towards its large-rho limit [4.2247, 1.2038]."""
    ks = [kalman_gain(heli.Phi, heli.H, rho).K.ravel() for rho in (1e2, 1e3, 1e4, 1e8)]
    assert np.all(np.diff([k[0] for k in ks]) > 0)
    np.testing.assert_allclose(ks[-1], [4.2247, 1.2038], atol=5e-5)


def test_regulator_gain_satisfies_eqs_5_13_and_5_14(heli):
    C, S = regulator_gain(heli.Phi, heli.Gamma, heli.H, heli.rho_regulator, **heli.kwargs())
    Phi, G, Qx = heli.Phi, heli.Gamma, heli.Q
    np.testing.assert_allclose(C, np.linalg.solve(1.0 + G.T @ S @ G, G.T @ S @ Phi), rtol=1e-12)
    A = Phi - G @ C
    np.testing.assert_allclose(A.T @ S @ A + C.T @ C + Qx, S, rtol=1e-10)  # (5.14)


def test_default_weight_is_rho_HtH_and_Q_replaces_it(dutch):
    rho = dutch.rho_regulator
    C0, _ = regulator_gain(dutch.Phi, dutch.Gamma, dutch.H, rho)
    C1, _ = regulator_gain(dutch.Phi, dutch.Gamma, dutch.H, 1.0, Q=rho * dutch.H.T @ dutch.H)
    np.testing.assert_allclose(C0, C1, rtol=1e-12)
    C2, _ = regulator_gain(dutch.Phi, dutch.Gamma, dutch.H, rho, Q=np.diag([5.0, 500.0]))
    assert np.max(np.abs(C2 - C0)) > 1.0  # a given Q is not added to rho H'H: it replaces it


def test_scalar_and_matrix_Qu_agree():
    Phi, G, H = random_system(np.random.default_rng(3), 4, 2, 2)
    a, _ = regulator_gain(Phi, G, H, 10.0, Qu=3.0)
    b, _ = regulator_gain(Phi, G, H, 10.0, Qu=3.0 * np.eye(2))
    np.testing.assert_array_equal(a, b)


def test_vector_gamma_and_h_are_single_channel(dutch):
    a, _ = regulator_gain(dutch.Phi, dutch.Gamma.ravel(), dutch.H.ravel(), 2000.0)
    b, _ = regulator_gain(dutch.Phi, dutch.Gamma, dutch.H, 2000.0)
    np.testing.assert_array_equal(a, b)


def test_doubling_fallback_agrees_with_scipy():
    rng = np.random.default_rng(11)
    for n, m in ((1, 1), (4, 2), (10, 3)):
        A, B, _ = random_system(rng, n, m, 1)
        Q, R = np.eye(n), np.eye(m)
        a = solve_dare(A, B, Q, R, method="scipy")
        b = solve_dare(A, B, Q, R, method="doubling")
        assert b.method == "doubling" and b.residual < 1e-12
        np.testing.assert_allclose(b.X, a.X, rtol=1e-10, atol=1e-12 * np.abs(a.X).max())


def test_fallback_is_used_and_reported_when_scipy_fails(monkeypatch, heli):
    def broken(*args, **kwargs):
        raise np.linalg.LinAlgError("simulated failure")

    ref = regulator_gain(heli.Phi, heli.Gamma, heli.H, 1.0, Q=heli.Q).C
    monkeypatch.setattr(riccati_mod.scipy.linalg, "solve_discrete_are", broken)
    with pytest.warns(RuntimeWarning, match="doubling"):
        C, _ = regulator_gain(heli.Phi, heli.Gamma, heli.H, 1.0, Q=heli.Q)
    np.testing.assert_allclose(C, ref, rtol=1e-10)


def test_unverified_scipy_solution_is_not_accepted(monkeypatch, heli):
    """A non-stabilizing 'solution' from the primary solver triggers the fallback."""
    monkeypatch.setattr(
        riccati_mod.scipy.linalg, "solve_discrete_are", lambda *a, **k: np.zeros((2, 2))
    )
    with pytest.warns(RuntimeWarning, match="residual"):
        sol = solve_dare(heli.Phi, heli.Gamma, heli.Q, np.eye(1))
    assert sol.method == "doubling"


def test_no_solution_raises_riccati_error():
    """Unstabilizable pair given straight to the solver: both methods fail -> RiccatiError."""
    A = np.diag([1.2, 0.5])
    B = np.array([[0.0], [1.0]])
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)
        with pytest.raises(RiccatiError, match="no stabilizing"):
            solve_dare(A, B, np.eye(2), np.eye(1))
    with pytest.raises(RiccatiError):
        solve_dare(A, B, np.eye(2), np.eye(1), method="scipy")
