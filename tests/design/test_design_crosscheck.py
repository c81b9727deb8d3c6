"""Cross-check of eqs 5.7/5.8 (K) and 5.13/5.14 (C) against python-control's dlqe / dlqr.

python-control (slycot backend when installed) is an independent implementation; its ``dlqe``
returns the predictor-form gain ``A P C' (C P C' + R)^-1``, the form of eq 5.7. Random systems
with n <= 10 and r, m <= 3, no eigenvalue within 0.05 of the unit circle.

Acceptance: relative gain error <= 1e-8. The comparison is only as good as the reference: on
ill-conditioned draws (rank-deficient ``rho H'H``, large rho) slycot's solution can miss its own
Riccati equation by ~1e-8 while ours solves it to ~1e-13. So: where the reference's relative
residual is <= 1e-10 the gains must agree to 1e-8; otherwise ours must solve the equation at
least as accurately as the reference and agree to 1e-6. ``test_reference_is_mostly_accurate``
keeps the first branch from being vacuous.
"""

from __future__ import annotations

import control
import numpy as np
from hypothesis import event, given, settings
from hypothesis import strategies as st

from equivsys.design import design_compensator, kalman_gain, regulator_gain
from equivsys.design.riccati import dare_residual

from ._helpers import random_system

RTOL = 1e-8
REF_RES = 1e-10

dims = st.tuples(
    st.integers(1, 10), st.integers(1, 3), st.integers(1, 3), st.integers(0, 2**32 - 1)
)


def rel(a, b) -> float:
    return float(np.linalg.norm(np.asarray(a) - np.asarray(b)) / np.linalg.norm(b))


def check(ours, ref, res_ours, res_ref) -> str:
    if res_ref <= REF_RES:
        assert rel(ours, ref) <= RTOL
        return "strict"
    assert res_ours <= res_ref
    # the reference's own Riccati residual bounds how closely it can be matched
    assert rel(ours, ref) <= max(1e-6, 10 * res_ref)
    return "reference inaccurate"


def kalman_pair(Phi, H, rho):
    n, r = Phi.shape[0], H.shape[0]
    K, P = kalman_gain(Phi, H, rho)
    L, Pc, _ = control.dlqe(Phi, np.eye(n), H, rho * np.eye(n), np.eye(r))
    W, R = rho * np.eye(n), np.eye(r)
    return K, L, dare_residual(Phi.T, H.T, W, R, P), dare_residual(Phi.T, H.T, W, R, Pc)


def regulator_pair(Phi, Gamma, H, rho, Q=None, Qu=None):
    m = Gamma.shape[1]
    C, S = regulator_gain(Phi, Gamma, H, rho, Q=Q, Qu=Qu)
    Qx = rho * (H.T @ H) if Q is None else Q
    R = np.eye(m) if Qu is None else Qu
    Kc, Sc, _ = control.dlqr(Phi, Gamma, Qx, R)
    return C, Kc, dare_residual(Phi, Gamma, Qx, R, S), dare_residual(Phi, Gamma, Qx, R, Sc)


@settings(max_examples=60, deadline=None)
@given(dims, st.floats(0.1, 1e4))
def test_kalman_gain_matches_control_dlqe(d, rho):
    n, m, r, seed = d
    Phi, _, H = random_system(np.random.default_rng(seed), n, m, r)
    event(check(*kalman_pair(Phi, H, rho)))


@settings(max_examples=60, deadline=None)
@given(dims, st.floats(0.1, 1e4))
def test_regulator_gain_matches_control_dlqr(d, rho):
    n, m, r, seed = d
    Phi, Gamma, H = random_system(np.random.default_rng(seed), n, m, r)
    event(check(*regulator_pair(Phi, Gamma, H, rho)))


@settings(max_examples=30, deadline=None)
@given(dims)
def test_general_weights_match_control_dlqr(d):
    """A given Q (full, PSD) and a matrix Qu replace rho H'H and I (eq 5.14)."""
    n, m, r, seed = d
    rng = np.random.default_rng(seed)
    Phi, Gamma, H = random_system(rng, n, m, r)
    W = rng.normal(size=(n, n))
    Q = 0.5 * (W @ W.T + (W @ W.T).T)
    V = rng.normal(size=(m, m))
    Qu = 0.5 * (V @ V.T + (V @ V.T).T) + 0.1 * np.eye(m)
    event(check(*regulator_pair(Phi, Gamma, H, 1.0, Q=Q, Qu=Qu)))


@settings(max_examples=20, deadline=None)
@given(dims)
def test_compensator_gains_match_control(d):
    """design_compensator's K and C are the same gains (rho_K = 1e3, rho_C = 50)."""
    n, m, r, seed = d
    Phi, Gamma, H = random_system(np.random.default_rng(seed), n, m, r)
    if r > min(m, n):  # a set point exists generically only for r <= min(m, n)
        r = min(m, n)
        H = H[:r]
    comp = design_compensator(Phi, Gamma, H, 1e3, 50.0)
    K, L, rk, rk_ref = kalman_pair(Phi, H, 1e3)
    C, Kc, rc, rc_ref = regulator_pair(Phi, Gamma, H, 50.0)
    np.testing.assert_array_equal(comp.K, K)
    np.testing.assert_array_equal(comp.C, C)
    check(K, L, rk, rk_ref)
    check(C, Kc, rc, rc_ref)


def test_reference_is_mostly_accurate():
    """On 200 fixed draws the strict 1e-8 branch applies to at least 90 % of the gains."""
    rng = np.random.default_rng(20240601)
    strict = total = 0
    for _ in range(100):
        n, m, r = int(rng.integers(1, 11)), int(rng.integers(1, 4)), int(rng.integers(1, 4))
        rho = float(10 ** rng.uniform(-1, 4))
        Phi, Gamma, H = random_system(rng, n, m, r)
        for pair in (kalman_pair(Phi, H, rho), regulator_pair(Phi, Gamma, H, rho)):
            strict += check(*pair) == "strict"
            total += 1
    assert strict >= 0.9 * total
