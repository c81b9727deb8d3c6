"""DFP iteration, difference gradients and the sine transformation (section IV-B, eqs 4.26-4.40)."""

import numpy as np
import pytest
import scipy.optimize

from equivsys.realize.dfp import (
    CountedFunction,
    SineTransform,
    dfp_minimize,
    difference_gradient,
    line_minimize,
)
from equivsys.realize.examples import iv_f_inexact
from equivsys.realize.faddeeva import cost, numerator_matrices, resolvent_numerators
from equivsys.realize.newton import partitioned_derivatives
from equivsys.realize.nonlinear import b_from_h


def test_sine_transform_eqs_4_26_4_27_4_40():
    t = SineTransform([-10.0, 0.0], [10.0, 4.0])
    assert np.allclose(t.to_p([1.0, -1.0]), [10.0, 0.0])
    assert np.allclose(t.to_p([0.0, 0.0]), [0.0, 2.0])
    p = np.array([3.3, 0.7])
    assert np.allclose(t.to_p(t.to_z(p)), p)
    assert np.all(np.abs(t.to_z(p)) <= 1)
    z = np.array([0.3, -0.6])
    h = 1e-6
    fd1 = (t.to_p(z + h) - t.to_p(z - h)) / (2 * h)
    fd2 = (t.dp_dz(z + h) - t.dp_dz(z - h)) / (2 * h)
    assert np.allclose(t.dp_dz(z), fd1, rtol=1e-8)
    assert np.allclose(t.d2p_dz2(z), fd2, rtol=1e-6)
    zz = np.linspace(-1, 1, 101)
    assert np.all(np.diff(SineTransform(-1.0, 1.0).to_p(zz)) > 0)  # monotonic on -1..1
    assert np.all(np.abs(SineTransform(-1.0, 1.0).to_p(5 * zz)) <= 1.0)  # any z maps inside
    with pytest.raises(ValueError, match="bounds"):
        SineTransform(1.0, 1.0)


@pytest.mark.parametrize("scheme,tol", [("central", 1e-8), ("forward", 1e-6)])
def test_difference_gradient(scheme, tol):
    f = lambda z: float(np.sin(z[0]) * np.exp(z[1]) + z[0] ** 3)  # noqa: E731
    z = np.array([0.4, -0.2])
    exact = [np.cos(0.4) * np.exp(-0.2) + 3 * 0.16, np.sin(0.4) * np.exp(-0.2)]
    assert np.allclose(difference_gradient(f, z, scheme=scheme), exact, atol=tol)
    with pytest.raises(ValueError, match="scheme"):
        difference_gradient(f, z, scheme="backward")


def test_line_minimize_respects_step_limit():
    t, ft = line_minimize(lambda t: (t - 5.0) ** 2, 25.0, t_max=2.0)
    assert t == pytest.approx(2.0) and ft == pytest.approx(9.0)
    t, _ = line_minimize(lambda t: (t - 0.123) ** 2 + 1.0, 1.0 + 0.123**2)
    assert t == pytest.approx(0.123, rel=1e-5)


def test_dfp_quadratic_terminates_in_p_steps():
    """DFP with an exact line search minimizes a p-variable quadratic in p iterations."""
    rng = np.random.default_rng(2)
    Q = rng.normal(size=(4, 4))
    Q = Q @ Q.T + 4 * np.eye(4)
    b = rng.normal(size=4)
    xs = np.linalg.solve(Q, b)
    f = lambda z: float(0.5 * z @ Q @ z - b @ z + 0.5 * b @ xs)  # noqa: E731
    res = dfp_minimize(f, np.zeros(4), max_step=10.0)
    assert np.allclose(res.z, xs, atol=1e-6)
    assert res.iterations <= 4 + 2


def test_function_calls_are_every_evaluation():
    counter = CountedFunction(lambda z: float((z[0] - 1) ** 2 + 3 * (z[1] + 0.5) ** 2))
    res = dfp_minimize(counter, [0.0, 0.0])
    assert res.calls == counter.calls  # difference points and line-search points all counted
    assert res.calls > 2 * 2 * res.iterations  # at least one central gradient per iteration


def _partitioned_cost_z():
    model = iv_f_inexact()
    C = resolvent_numerators(model.a)
    t = SineTransform(-10.0, 10.0)

    def f(z):
        H = np.array([[1.0, 1.0], t.to_p(z)])
        return cost(model.M, numerator_matrices(H, C, b_from_h(H, C, model.M)))

    return f, t


def test_dfp_matches_scipy_on_partitioned_cost_eq_4_63():
    f, t = _partitioned_cost_z()
    z0 = t.to_z([1.0, 0.25])  # the IV-F initial guess
    ours = dfp_minimize(f, z0)
    C = resolvent_numerators(iv_f_inexact().a)

    def jac(z):  # analytic gradient (eq 4.38) for scipy's reference run
        return partitioned_derivatives(t.to_p(z), C, iv_f_inexact().M, order=1)[1] * t.dp_dz(z)

    ref = scipy.optimize.minimize(f, z0, jac=jac, method="BFGS", options=dict(gtol=1e-13))
    assert ours.fun == pytest.approx(ref.fun, rel=1e-6)
    assert np.allclose(t.to_p(ours.z), t.to_p(ref.x), atol=1e-5)
    assert f"{ours.fun:.3e}" == "4.442e-06"  # Table 4.2, partitioned SDFP 4.44e-6


def test_dfp_rosenbrock_reaches_minimum():
    rosen = scipy.optimize.rosen
    res = dfp_minimize(rosen, [-1.2, 1.0], max_step=10.0)
    assert res.converged and np.allclose(res.z, [1.0, 1.0], atol=1e-5)


def test_dfp_matches_scipy_on_full_sdfp_cost_eq_4_25():
    """The 6-variable cost of the original method (eq 4.21-4.25) on eq 4.63."""
    model = iv_f_inexact()
    C = resolvent_numerators(model.a)
    t = SineTransform(-10.0, 10.0)

    def f(z):
        p = t.to_p(z)
        H = np.vstack([np.ones(2), p[4:]])
        return cost(model.M, numerator_matrices(H, C, p[:4].reshape(2, 2)))

    z0 = t.to_z([0.0, 0.2, 1.0, 0.8, 4.0, 0.0])
    ours = dfp_minimize(f, z0)
    ref = scipy.optimize.minimize(f, z0, jac="3-point", method="BFGS", options=dict(gtol=1e-12))
    assert ours.fun == pytest.approx(ref.fun, rel=1e-4)
    assert np.allclose(t.to_p(ours.z), t.to_p(ref.x), atol=1e-4)
    assert f"{ours.fun:.2e}" == "3.40e-07"  # Table 4.2, SDFP
