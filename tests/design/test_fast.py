"""Redesign path (issue 8 item 4): the single-threaded scipy path gives the same results as the
direct calls, and the lean compiled path (solver="doubling") agrees with it."""

import numpy as np
import pytest

from equivsys import ArmaModel
from equivsys.design import design_compensator
from equivsys.design._fastdesign import lean_design, lean_realize
from equivsys.design.checks import SetpointError
from equivsys.design.doubling import residual
from equivsys.design.fast import redesign, single_thread_blas
from equivsys.realize import realize


def _model(n, seed=0, scale=1.0, r=2, m=2):
    rng = np.random.default_rng(seed)
    poles = rng.uniform(0.3, 0.9, n) * rng.choice([-1, 1], n)
    alpha = -np.poly(poles)[1:]
    return ArmaModel(alpha, scale * rng.standard_normal((n, r, m)))


def rel(a, b):
    return float(np.linalg.norm(np.asarray(a) - np.asarray(b)) / np.linalg.norm(b))


def test_redesign_equals_direct_path():
    for n in (2, 6):
        mdl = _model(n, n)
        rz, comp = redesign(mdl, 1e3, 10.0)
        rz0 = realize(mdl)
        comp0 = design_compensator(rz0.A, rz0.B, rz0.H, 1e3, 10.0)
        for a, b in ((rz.A, rz0.A), (rz.B, rz0.B), (comp.K, comp0.K), (comp.C, comp0.C),
                     (comp.F, comp0.F)):
            assert np.array_equal(a, b)


def test_single_thread_blas_restores():
    with single_thread_blas():
        x = np.linalg.solve(np.eye(4) * 2.0, np.ones(4))
    assert np.array_equal(x, np.full(4, 0.5))


@pytest.mark.parametrize("n", [1, 2, 3, 6, 12, 20])
@pytest.mark.parametrize("normalization", ["auto", "ones", "first-state"])
def test_lean_realize_matches_reference(n, normalization):
    mdl = _model(n, 10 + n, 0.1)
    ref = realize(mdl, normalization=normalization)
    got = lean_realize(mdl.a, mdl.M, normalization=normalization)
    assert got.fixed == ref.fixed
    assert np.array_equal(got.A, ref.A)
    tol = 1e-12 if n <= 6 else 1e-9  # T_B' is ill-conditioned at n = 20 (cond ~1e5)
    for a, b in ((got.B, ref.B), (got.H, ref.H), (got.M_fit, ref.M_fit)):
        assert rel(a, b) <= tol
    assert got.cond == pytest.approx(ref.cond, rel=1e-9)
    assert got.residual == pytest.approx(ref.residual, rel=1e-9, abs=1e-20)


def test_lean_realize_declines_what_it_does_not_do():
    assert lean_realize([0.5], [[[1.0]]], normalization="dual") is None
    assert lean_realize([np.nan], [[[1.0]]]) is None
    # d(1) = 0 with H_U = ones: T_H singular, the reference raises
    mdl = ArmaModel([1.5, -0.5], [[[1.0]], [[0.3]]])
    with pytest.raises(ValueError, match="singular"):
        realize(mdl, normalization="ones")
    assert lean_realize(mdl.a, mdl.M, normalization="ones") is None
    with pytest.raises(ValueError, match="singular"):
        redesign(mdl, 1e3, 10.0, solver="doubling", realize_options={"normalization": "ones"})


@pytest.mark.parametrize("n", [2, 3, 4, 6, 12])
def test_lean_redesign_agrees_with_scipy_path_to_1e8(n):
    mdl = _model(n, n, 0.1)
    rz0, ref = redesign(mdl, 1e3, 10.0)
    rz, fast = redesign(mdl, 1e3, 10.0, solver="doubling")
    assert fast.info["regulator_solver"] == fast.info["filter_solver"] == "doubling"
    assert rz.fixed == rz0.fixed and rz.method == rz0.method and rz.dt == rz0.dt
    for name in ("K", "C", "F"):
        assert rel(getattr(fast, name), getattr(ref, name)) <= 1e-8, name
    assert max(fast.info["residuals"]) <= 1e-12


def test_lean_redesign_order_20_by_riccati_residual():
    """n = 20 observer canonical form: both solutions are only as good as their residuals
    (scipy's own ~1e-11..1e-10); the lean one must be at least as good as the tolerance."""
    rng = np.random.default_rng(0)
    for n in (2, 6, 12, 20):  # the benchmark's models
        poles = rng.uniform(0.3, 0.9, n) * rng.choice([-1, 1], n)
        mdl = ArmaModel(-np.poly(poles)[1:], 0.1 * rng.standard_normal((n, 2, 2)))
    rz, ref = redesign(mdl, 1e3, 10.0)
    _, fast = redesign(mdl, 1e3, 10.0, solver="doubling")
    assert fast.info["regulator_solver"] == "doubling"
    A, B, H = rz.A, rz.B, rz.H
    filt = (A.T, H.T, 1e3 * np.eye(n), np.eye(2))
    reg = (A, B, 10.0 * H.T @ H, np.eye(2))
    assert residual(*filt, fast.info["P"]) <= 1e-9
    assert residual(*reg, fast.info["S"]) <= 1e-9
    assert residual(*filt, fast.info["P"]) <= 10 * max(residual(*filt, ref.info["P"]), 1e-13)
    for name in ("K", "C", "F"):
        assert rel(getattr(fast, name), getattr(ref, name)) <= 1e-7, name


@pytest.mark.parametrize(("r", "m"), [(1, 2), (2, 1), (3, 2), (1, 1)])
def test_lean_non_square_setpoint_and_weights(r, m):
    mdl = _model(3, 7 * r + m, 0.5, r=r, m=m)
    Qu = 2.0 * np.eye(m)
    rz, ref = redesign(mdl, 1e2, 5.0, Qu=Qu)
    _, fast = redesign(mdl, 1e2, 5.0, Qu=Qu, solver="doubling")
    assert fast.info["regulator_solver"] == "doubling"
    for name in ("K", "C", "F"):
        assert rel(getattr(fast, name), getattr(ref, name)) <= 1e-8, name
    Q = np.diag(np.arange(1.0, 4.0))
    ref = design_compensator(rz.A, rz.B, rz.H, 1e2, 5.0, Q=Q, Qu=0.5)
    d = lean_design(rz.A, rz.B, rz.H, 1e2, 5.0, Q=Q, Qu=0.5)
    for name in ("K", "C", "F"):
        assert rel(getattr(d, name), getattr(ref, name)) <= 1e-8, name


def test_lean_falls_back_and_raises_like_scipy():
    # numerator z - 1: transmission zero at z = 1, no set point
    mdl = ArmaModel([1.2, -0.35], [[[1.0]], [[-1.0]]])
    with pytest.raises(SetpointError):
        redesign(mdl, 1e3, 10.0)
    with pytest.raises(SetpointError):
        redesign(mdl, 1e3, 10.0, solver="doubling")
    assert lean_design([[0.5]], [[1.0]], [[1.0]], 1.0, -1.0) is None
    # an unstable mode the input cannot reach: no stabilizing regulator, scipy path raises
    Phi, Gamma, H = np.diag([1.5, 0.5]), np.array([[0.0], [1.0]]), np.array([[1.0, 1.0]])
    assert lean_design(Phi, Gamma, H, 1.0, 1.0) is None
    # options the lean path does not handle go to the scipy path
    mdl = _model(2, 3)
    _, comp = redesign(mdl, 1e3, 10.0, solver="doubling", setpoint="pinv")
    assert comp.info["regulator_solver"] == "scipy"
    _, comp = redesign(mdl, 1e3, 10.0, solver="doubling",
                       realize_options={"normalization": "dual"})
    assert comp.info["regulator_solver"] == "doubling"
    with pytest.raises(ValueError, match="solver"):
        redesign(mdl, 1e3, 10.0, solver="newton")
