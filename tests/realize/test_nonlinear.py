"""SDFP, partitioned SDFP and partitioned Newton (sections IV-B to IV-D, eqs 4.21-4.40)."""

import numpy as np
import pytest

from equivsys import ArmaModel
from equivsys.realize import realize
from equivsys.realize.examples import SEED_H0, iv_f_inexact
from equivsys.realize.faddeeva import numerator_matrices, resolvent_numerators
from equivsys.realize.newton import partitioned_derivatives, partitioned_newton
from equivsys.realize.nonlinear import partitioned_sdfp, sdfp

SIZES = [(2, 2, 2), (3, 2, 2), (4, 3, 2), (2, 3, 1), (1, 3, 2), (3, 2, 4), (5, 4, 3)]


@pytest.mark.parametrize("n,r,m", SIZES)
def test_partitioned_newton_derivatives_match_finite_differences(n, r, m):
    """J_p and J_pp of the partitioned cost (eqs 4.33-4.35) for any size, r <= n and r > n."""
    rng = np.random.default_rng(n * 100 + r * 10 + m)
    C = resolvent_numerators(rng.normal(size=n))
    M = rng.normal(size=(n, r, m))
    h = rng.normal(size=(r - 1) * n)
    J, g, Hs = partitioned_derivatives(h, C, M)
    eye = np.eye(h.size)
    d = 1e-6
    g_fd = np.array([(partitioned_derivatives(h + d * e, C, M, order=0)
                      - partitioned_derivatives(h - d * e, C, M, order=0)) / (2 * d) for e in eye])
    H_fd = np.array([(partitioned_derivatives(h + d * e, C, M, order=1)[1]
                      - partitioned_derivatives(h - d * e, C, M, order=1)[1]) / (2 * d)
                     for e in eye])
    assert np.allclose(g, g_fd, rtol=1e-6, atol=1e-7 * np.abs(g).max())
    assert np.allclose(Hs, H_fd, rtol=1e-6, atol=1e-7 * np.abs(Hs).max())
    assert np.allclose(Hs, Hs.T, atol=1e-10 * np.abs(Hs).max())


def test_newton_both_hessian_forms_reach_partitioned_minimum_eq_4_39():
    M = iv_f_inexact()
    for form in ("full", "seed"):
        sol = partitioned_newton(M.a, M.M, h0=SEED_H0, hessian=form)
        assert f"{sol.residual:.3e}" == "4.442e-06"
        assert np.allclose(sol.H[1], [4.14186, -0.06379], atol=1e-5)  # partitioned optimum, eq 4.63


def test_partitioned_variants_share_the_minimum_eq_4_30_4_31():
    m = iv_f_inexact()
    h = partitioned_sdfp(m.a, m.M, partition="H", h0=SEED_H0)
    b = partitioned_sdfp(m.a, m.M, partition="B", start="random", seed=1)
    assert h.fixed == "ones" and b.fixed == "dual"
    assert h.residual == pytest.approx(4.4419e-6, rel=1e-4)
    assert b.residual == pytest.approx(h.residual, rel=1e-6)


def test_sdfp_has_a_spurious_local_minimum_and_restarts_escape_it():
    """Section IV-B (sensitivity to the start): about half the random starts end near J = 1.333."""
    m = iv_f_inexact()
    ends = [sdfp(m.a, m.M, start="random", seed=s, max_restarts=0).residual for s in range(8)]
    assert any(abs(j - 1.333) < 0.01 for j in ends)
    assert any(j < 1e-6 for j in ends)
    best = sdfp(m.a, m.M, start="random", seed=int(np.argmax(ends)), max_restarts=10)
    assert f"{best.residual:.2e}" == "3.40e-07" and best.restarts >= 1


def test_restarts_are_reproducible_with_a_seed():
    m = iv_f_inexact()
    one = sdfp(m.a, m.M, start="random", seed=3)
    two = sdfp(m.a, m.M, start="random", seed=3)
    assert one.function_calls == two.function_calls and np.array_equal(one.B, two.B)


@pytest.mark.parametrize("method", ["sdfp", "partitioned-sdfp", "partitioned-newton"])
def test_iterative_methods_on_random_stable_model_match_linear_on_exact_data(method):
    rng = np.random.default_rng(5)
    poles = [0.5, -0.3, 0.6 + 0.2j, 0.6 - 0.2j]
    alpha = -np.real(np.poly(poles))[1:]
    B = np.ones((4, 1))
    H = rng.normal(size=(2, 4))
    H[0] = 1.0
    from equivsys import StateSpace, theoretical_arma
    from equivsys.realize.faddeeva import observer_canonical

    A = observer_canonical(-alpha)
    model = theoretical_arma(StateSpace(A, B * rng.normal(size=(4, 2)).sum(1, keepdims=True)
                                        + rng.normal(size=(4, 2)), H, dt=1.0))
    res = realize(model, method)
    assert res.residual < 1e-12
    assert res.converged


def test_function_call_ordering_rule():
    """Counting rule (docs/realization.md): SDFP > partitioned SDFP > partitioned Newton."""
    m = iv_f_inexact()
    full = sdfp(m.a, m.M, start="random", seed=0)
    part = partitioned_sdfp(m.a, m.M, h0=SEED_H0)
    newt = partitioned_newton(m.a, m.M, h0=SEED_H0)
    assert full.function_calls > part.function_calls > newt.function_calls


def test_unstable_model_rejected_by_iterative_methods_only():
    a = np.array([-2.5, 1.0])  # poles z = 2 and 0.5
    M = numerator_matrices([[1, 1], [0.5, -2]], resolvent_numerators(a), [[1, 0], [0.2, 1]])
    unstable = ArmaModel.from_polynomial(a, M, domain="z")
    for method in ("sdfp", "partitioned-sdfp", "partitioned-newton"):
        with pytest.raises(ValueError, match="model"):
            realize(unstable, method)
    assert realize(unstable).residual < 1e-20  # partitioned linear needs no stability
    s_unstable = ArmaModel.from_polynomial(a, M, domain="s")
    with pytest.raises(ValueError, match="left half-plane"):
        realize(s_unstable, "partitioned-newton")
    res = realize(s_unstable, "partitioned-newton", allow_unstable=True)
    assert res.residual < 1e-12


def test_single_output_has_no_search_for_partitioned_methods():
    model = ArmaModel([0.5, -0.06], [[[1.0, 2.0]], [[0.3, -0.1]]])
    for method in ("partitioned-sdfp", "partitioned-newton"):
        res = realize(model, method)
        assert res.function_calls == 1 and res.residual < 1e-25


def test_bad_options_name_the_argument():
    m = iv_f_inexact()
    with pytest.raises(ValueError, match="h0"):
        partitioned_newton(m.a, m.M, h0=[1.0, 2.0, 3.0])
    with pytest.raises(ValueError, match="bounds"):
        sdfp(m.a, m.M, bounds=(1.0, -1.0))
    with pytest.raises(ValueError, match="start"):
        sdfp(m.a, m.M, start="middle")
    with pytest.raises(ValueError, match="hessian"):
        partitioned_newton(m.a, m.M, hessian="bfgs")
    with pytest.raises(ValueError, match="partition"):
        partitioned_sdfp(m.a, m.M, partition="X")
    with pytest.raises(ValueError, match="max_restarts"):
        sdfp(m.a, m.M, max_restarts=-1)
