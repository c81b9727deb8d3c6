"""Structure-preserving doubling DARE solver (issue 8 item 4), cross-checked against
scipy.linalg.solve_discrete_are to 1e-10, and the lean redesign path built on it."""

import numpy as np
import pytest
import scipy.linalg
from hypothesis import given, settings
from hypothesis import strategies as st

from equivsys import ArmaModel
from equivsys.design.doubling import residual, sda, solve_dare_fast
from equivsys.design.fast import redesign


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
