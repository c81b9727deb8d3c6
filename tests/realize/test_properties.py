"""Properties of the partitioned linear realization on random systems (section IV-E).

Worst cases are printed (run with ``-s``) and attached with ``record_property``.
"""

import warnings

import control
import numpy as np
import pytest
from _realize_helpers import random_model, unit_circle
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from equivsys.realize import realize


def _error_and_tolerance(seed, n, r, m):
    rng = np.random.default_rng(seed)
    _, model = random_model(rng, n, r, m)
    res = realize(model)
    z = unit_circle(48)
    Pm = model.evaluate(z)
    err = float(np.max(np.abs(res.to_state_space().evaluate(z) - Pm)) / np.max(np.abs(Pm)))
    cond_tb = res_cond_tb(model)
    tol = min(1e-6, 1e-13 * res.cond * cond_tb)
    return res, model, err, tol


def res_cond_tb(model):
    from equivsys.realize.linear import partitioned_linear

    c = partitioned_linear(model.a, model.M).cond_tb
    return 1.0 if not np.isfinite(c) else c


@settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(seed=st.integers(0, 2**31 - 1), n=st.integers(1, 8), r=st.integers(1, 3),
       m=st.integers(1, 3))
def test_exact_coefficients_give_order_n_and_matching_response(seed, n, r, m):
    res, model, err, tol = _error_and_tolerance(seed, n, r, m)
    assert res.n == n
    assert err <= tol, (seed, n, r, m, err, tol)


def test_worst_case_over_a_fixed_sample(record_property):
    worst = (0.0, None)
    for seed in range(150):
        rng = np.random.default_rng(seed)
        n, r, m = int(rng.integers(1, 9)), int(rng.integers(1, 4)), int(rng.integers(1, 4))
        res, model, err, tol = _error_and_tolerance(seed, n, r, m)
        assert err <= tol
        if err / tol > worst[0]:
            worst = (err / tol, (seed, n, r, m, err, tol, res.cond))
    record_property("worst_error_over_tolerance", worst)
    print("\nworst err/tol (seed, n, r, m, err, tol, cond_TH):", worst)
    assert worst[0] < 1.0


@pytest.mark.parametrize("r,m,overdetermined", [(2, 2, True), (3, 2, True), (2, 3, True),
                                                (1, 3, False), (3, 1, False)])
def test_residual_grows_like_eps_squared(r, m, overdetermined):
    """Numerator perturbed by relative eps: J ~ eps^2 when r, m >= 2, round-off otherwise."""
    rng = np.random.default_rng(40 + 10 * r + m)
    _, model = random_model(rng, 4, r, m)
    direction = rng.normal(size=model.M.shape)
    eps_grid = 10.0 ** np.arange(-8, -1)
    J = []
    for eps in eps_grid:
        pert = type(model).from_polynomial(model.a, model.M * (1 + eps * direction))
        J.append(realize(pert).residual)
    J = np.array(J)
    if overdetermined:
        ratio = J / eps_grid**2
        assert ratio.max() / ratio.min() < 10.0, ratio
    else:
        assert J.max() < 1e-20, J


def _python_control_model(model):
    r, m = model.r, model.m
    num = [[list(model.M[:, i, j]) for j in range(m)] for i in range(r)]
    den = [[list(model.denominator()) for _ in range(m)] for _ in range(r)]
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        full = control.tf2ss(control.tf(num, den, 1.0))
        reduced = control.minreal(full, verbose=False)
    return full, reduced


@pytest.mark.parametrize("noise", [0.0, 1e-9, 1e-6])
def test_cross_check_with_python_control_tf2ss_minreal(noise, record_property):
    """Same random systems: python-control's tf2ss + minreal against ours (order and response).

    Exact coefficients: the responses agree to 1e-7. With relative noise on the numerator
    coefficients python-control realizes the noisy transfer function exactly (its order may grow);
    ours stays at order n and its response stays within 100 * noise of theirs.
    """
    orders = []
    for seed, (n, r, m) in enumerate([(2, 2, 2), (4, 2, 2), (6, 3, 2), (5, 2, 3), (8, 3, 3),
                                      (3, 1, 2), (4, 2, 1)]):
        rng = np.random.default_rng(1000 + seed)
        _, exact = random_model(rng, n, r, m)
        model = type(exact).from_polynomial(
            exact.a, exact.M * (1 + noise * rng.normal(size=exact.M.shape)))
        ours = realize(model).to_state_space()
        full, reduced = _python_control_model(model)
        z = unit_circle(40)
        Pc = np.array([reduced(zz) for zz in z]).reshape(len(z), r, m)
        Po = ours.evaluate(z)
        assert np.max(np.abs(Pc - Po)) / np.max(np.abs(Po)) < max(1e-7, 100 * noise)
        assert ours.n == n and reduced.nstates >= n
        orders.append(((n, r, m), ours.n, full.nstates, reduced.nstates))
    record_property("orders(n,r,m): ours, tf2ss, minreal", orders)
    print(f"\nnoise {noise:g}: (n, r, m), ours, python-control tf2ss, after minreal:", orders)
