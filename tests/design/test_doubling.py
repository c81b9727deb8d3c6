"""Structure-preserving doubling DARE solver (issue 8 item 4), cross-checked against
scipy.linalg.solve_discrete_are to 1e-10, and the lean redesign path built on it."""

import numpy as np
import pytest
import scipy.linalg
from hypothesis import given, settings
from hypothesis import strategies as st

from equivsys import ArmaModel
from equivsys.design._fastdesign import _solve
from equivsys.design.doubling import dare, residual, schur_stable, sda, solve_dare_fast
from equivsys.design.fast import redesign
from equivsys.realize import realize


def rel(a, b):
    return float(np.linalg.norm(np.asarray(a) - np.asarray(b)) / np.linalg.norm(b))


@settings(max_examples=60, deadline=None)
@given(n=st.integers(1, 10), m=st.integers(1, 3), seed=st.integers(0, 2**31 - 1),
       rho=st.sampled_from([1.0, 10.0, 1e3]))
def test_doubling_matches_scipy(n, m, seed, rho):
    rng = np.random.default_rng(seed)
    A = rng.standard_normal((n, n))
    A *= rng.uniform(0.3, 1.3) / max(np.max(np.abs(np.linalg.eigvals(A))), 1e-9)
    B = rng.standard_normal((n, m))
    Hm = rng.standard_normal((1, n))
    Q = rho * Hm.T @ Hm + 1e-3 * np.eye(n)
    R = np.eye(m)
    ref = scipy.linalg.solve_discrete_are(A, B, Q, R)
    if residual(A, B, Q, R, ref) > 1e-10:
        return  # the reference itself is not accurate enough to judge
    X, it = sda(A, B, Q, R)
    assert it > 0
    assert rel(X, ref) <= 1e-10
    X2, it2, steps, res = dare(A, B, Q, R)  # doubling + Newton refinement
    assert it2 > 0 and res <= 1e-12
    assert rel(X2, ref) <= 1e-10


def test_newton_refinement_rescues_the_order_20_canonical_form():
    """Doubling alone loses accuracy on the n = 20 observer canonical form (the benchmark's
    model); the Newton steps bring the residual to scipy's level."""
    rng = np.random.default_rng(0)
    for n in (2, 6, 12, 20):
        poles = rng.uniform(0.3, 0.9, n) * rng.choice([-1, 1], n)
        mdl = ArmaModel(-np.poly(poles)[1:], 0.1 * rng.standard_normal((n, 2, 2)))
    rz = realize(mdl)
    for A, B, Q, R in ((rz.A.T, rz.H.T, 1e3 * np.eye(n), np.eye(2)),
                       (rz.A, rz.B, 10.0 * rz.H.T @ rz.H, np.eye(2))):
        ref = scipy.linalg.solve_discrete_are(A, B, Q, R)
        X0, _ = sda(A, B, Q, R)
        X, it, steps, res = dare(A, B, Q, R)
        assert residual(A, B, Q, R, X0) > 1e-8  # doubling alone
        assert steps >= 1 and res == pytest.approx(residual(A, B, Q, R, X), rel=0.5)
        assert res <= max(10 * residual(A, B, Q, R, ref), 1e-12)
        assert rel(X, ref) <= 1e-7
        X1, _, s1, _ = dare(A, B, Q, R, max_newton=0)
        assert s1 == 0 and np.array_equal(X1, X0)


@settings(max_examples=40, deadline=None)
@given(n=st.integers(1, 8), seed=st.integers(0, 2**31 - 1), rad=st.floats(0.05, 1.5))
def test_schur_stable_agrees_with_eigenvalues(n, seed, rad):
    rng = np.random.default_rng(seed)
    A = rng.standard_normal((n, n))
    A *= rad / max(np.max(np.abs(np.linalg.eigvals(A))), 1e-12)
    rho = np.max(np.abs(np.linalg.eigvals(A)))
    if abs(rho - 1.0) < 1e-6:
        return
    assert bool(schur_stable(A)) == (rho < 1.0)


def test_schur_stable_non_normal_and_boundary():
    assert schur_stable(np.array([[0.99, 1e4], [0.0, 0.99]]))  # large transient growth
    assert not schur_stable(np.array([[1.0, 1.0], [0.0, 0.5]]))
    assert not schur_stable(np.array([[np.nan]]))


@pytest.mark.parametrize("n", [1, 3, 8, 20])
def test_small_solve_matches_lapack(n):
    rng = np.random.default_rng(n)
    A = rng.standard_normal((n, n))
    B = rng.standard_normal((n, 2 * n))
    np.testing.assert_allclose(_solve(A, B), np.linalg.solve(A, B), rtol=1e-9, atol=1e-12)
    P = np.eye(n)[::-1].copy()  # zero leading pivot: needs the row exchange
    np.testing.assert_allclose(_solve(P, B), P.T @ B, rtol=0, atol=0)


def test_fallback_to_scipy_when_doubling_does_not_converge():
    A, B, Q, R = np.array([[0.9]]), np.array([[1.0]]), np.array([[1.0]]), np.array([[1.0]])
    X, it = sda(A, B, Q, R, maxit=1, tol=0.0)
    assert it == -1
    X, solver = solve_dare_fast(A, B, Q, R)
    assert solver == "doubling"
    np.testing.assert_allclose(X, scipy.linalg.solve_discrete_are(A, B, Q, R), rtol=1e-12)


@pytest.mark.parametrize("n", [2, 4, 6])
def test_lean_redesign_agrees_with_scipy_path(n):
    rng = np.random.default_rng(n)
    poles = rng.uniform(0.3, 0.9, n) * rng.choice([-1, 1], n)
    mdl = ArmaModel(-np.poly(poles)[1:], 0.1 * rng.standard_normal((n, 2, 2)))
    _, ref = redesign(mdl, 1e3, 10.0)
    _, fast = redesign(mdl, 1e3, 10.0, solver="doubling")
    assert fast.info["regulator_solver"] == "doubling"
    for name in ("K", "C", "F"):
        assert rel(getattr(fast, name), getattr(ref, name)) <= 1e-8, name
