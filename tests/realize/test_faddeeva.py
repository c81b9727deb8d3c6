"""Observer canonical form, Leverrier-Souriau-Faddeeva-Frame and the cost (eqs 4.22-4.25, 4.41)."""

import numpy as np
import pytest

from equivsys.realize.faddeeva import (
    cost,
    faddeeva_matrices,
    normalized_residuals,
    numerator_matrices,
    observer_canonical,
    residual_weights,
    resolvent_numerators,
)


def test_observer_canonical_eq_4_55():
    assert observer_canonical([5.0, 6.0]).tolist() == [[-5.0, 1.0], [-6.0, 0.0]]


def test_resolvent_numerators_iv_f_section_1_4():
    C = resolvent_numerators([5.0, 6.0])
    assert C[0].tolist() == [[1.0, 0.0], [0.0, 1.0]]
    assert C[1].tolist() == [[0.0, 1.0], [-6.0, 5.0]]


@pytest.mark.parametrize("n", [1, 2, 3, 5, 8])
def test_eq_4_41_adjugate_identity(n):
    rng = np.random.default_rng(n)
    a = rng.normal(size=n)
    A = observer_canonical(a)
    assert np.allclose(np.poly(A)[1:], a, atol=1e-10)
    C = resolvent_numerators(a)
    for x in (0.3 + 0.7j, -1.1 + 0.2j):
        adj = np.linalg.det(x * np.eye(n) - A) * np.linalg.inv(x * np.eye(n) - A)
        series = sum(C[k] * x ** (n - 1 - k) for k in range(n))
        assert np.allclose(series, adj, atol=1e-9 * max(1.0, np.abs(adj).max()))


def test_faddeeva_general_matrix_recovers_characteristic_polynomial():
    rng = np.random.default_rng(3)
    A = rng.normal(size=(4, 4))
    C, a, ch = faddeeva_matrices(A)
    assert np.allclose(a, np.poly(A)[1:], atol=1e-12)
    assert ch < 1e-12
    with pytest.raises(ValueError, match="A"):
        faddeeva_matrices(np.ones((2, 3)))


def test_eq_4_42_numerators_of_exact_solution():
    C = resolvent_numerators([5.0, 6.0])
    Mhat = numerator_matrices([[1, 1], [4, 0]], C, [[0, 0.25], [1, 0.75]])
    assert np.array_equal(Mhat, [[[1, 1], [0, 1]], [[6, 3], [4, 3]]])


def test_eq_4_25_guard_and_cost():
    M = np.array([[[2.0, 5e-7], [-3.0, 0.0]]])
    W = residual_weights(M)
    assert W.tolist() == [[[2.0, 1.0], [-3.0, 1.0]]]  # |M| test, negatives kept
    Mfit = np.array([[[1.0, 0.0], [-1.5, 0.5]]])
    R = normalized_residuals(M, Mfit)
    assert np.allclose(R, [[[0.5, 5e-7], [0.5, -0.5]]])
    assert cost(M, Mfit) == pytest.approx(0.25 + 2.5e-13 + 0.25 + 0.25)


def test_bad_denominator_rejected():
    with pytest.raises(ValueError, match="a"):
        observer_canonical([np.nan])
    with pytest.raises(ValueError, match="a"):
        observer_canonical([])
