"""Real modal coordinates of a realization (equivsys.realize.modal), used by the whole-model
update of the plain-LMS columns of Table 6.1 before the design."""

from __future__ import annotations

import numpy as np
import pytest

from equivsys import StateSpace, discretize, theoretical_arma
from equivsys.design import design_compensator
from equivsys.design.checks import is_stabilizable
from equivsys.realize import realize
from equivsys.realize.modal import eigenvalue_clusters, modal_coordinates
from equivsys.scenarios import load_scenario
from equivsys.scenarios.build import continuous_plant


def _pbh_min(A, B):
    """Smallest singular value of [zI - A, B] over the eigenvalues z of A (PBH test)."""
    n = A.shape[0]
    return min(np.linalg.svd(np.hstack([z * np.eye(n) - A, B.astype(complex)]),
                             compute_uv=False)[-1] for z in np.linalg.eigvals(A))


def test_distinct_eigenvalues_give_the_real_eigenvector_form():
    """Without repeated eigenvalues the transform is the cdf2rdf modal form: 2x2 blocks
    [[sigma, omega], [-omega, sigma]] and diagonal real poles."""
    A = np.array([[0.9, 0.2, 0.0], [-0.2, 0.9, 0.1], [0.0, 0.0, 0.5]])
    B, H = np.array([[1.0], [0.0], [1.0]]), np.array([[1.0, 1.0, 1.0]])
    A2, B2, H2, done = modal_coordinates(A, B, H)
    assert done
    off = A2.copy()
    off[:2, :2] = 0.0
    off[2, 2] = 0.0
    np.testing.assert_allclose(off, 0.0, atol=1e-12)
    assert A2[0, 0] == pytest.approx(A2[1, 1]) and A2[0, 1] == pytest.approx(-A2[1, 0])
    np.testing.assert_allclose(H2 @ np.linalg.solve(np.eye(3) * 2.0 - A2, B2),
                               H @ np.linalg.solve(np.eye(3) * 2.0 - A, B), rtol=1e-12)


def test_clusters_group_repeated_and_conjugate_eigenvalues():
    """The rigid body's double pole comes out of a rounded model as 1 +/- 1e-6 j or as two
    close real roots: one group; a flexible pair is its own group."""
    w = [1 + 1e-6j, 1 - 1e-6j, 0.9985 + 0.05j, 0.9985 - 0.05j, 0.3]
    assert eigenvalue_clusters(w) == [[0, 1], [2, 3], [4]]
    assert eigenvalue_clusters([1.0, 1.0 + 2e-4, 0.99]) == [[0, 1], [2]]
    assert eigenvalue_clusters([1.0, 1.0 + 2e-4, 0.99], tol=1e-5) == [[0], [1], [2]]
    with pytest.raises(ValueError, match="tol"):
        eigenvalue_clusters(w, tol=-1.0)


def test_true_sixth_order_spacecraft_model_survives_realization_and_design():
    """Table 6.1: the true order-6 ARMA model of the spacecraft (the point a
    fully converged LMS-3 reaches) realized in observer canonical form has its double pole at
    z = 1 split into a near-defective pair. Its eigenvector coordinates make the rigid body
    look uncontrollable; the invariant-subspace block keeps it controllable, the transfer
    function is unchanged and the LQ design exists."""
    plant = discretize(continuous_plant(load_scenario("spacecraft-lms-3")), 0.05)
    res = realize(theoretical_arma(plant))
    w = np.linalg.eigvals(res.A)
    rigid = w[np.abs(w - 1.0) < 1e-3]
    assert rigid.size == 2  # split by rounding (a close pair, real or complex)
    A2, B2, H2, done = modal_coordinates(res.A, res.B, res.H)
    assert done
    freqs = np.exp(1j * np.array([0.01, 0.05, 0.2, 1.0]))
    for z in freqs:
        np.testing.assert_allclose(H2 @ np.linalg.solve(z * np.eye(6) - A2, B2),
                                   res.H @ np.linalg.solve(z * np.eye(6) - res.A, res.B),
                                   rtol=1e-5)  # cond(V) ~ 5e6 near a double pole
    # the eigenvector form of the same realization: the rigid directions are nearly parallel
    lam, V = np.linalg.eig(res.A)
    assert np.linalg.cond(V) > 1e5
    assert not is_stabilizable(*_eigvec_form(res.A, res.B))
    assert is_stabilizable(A2, B2)
    comp = design_compensator(A2, B2, H2, 1e3, 100.0)
    assert np.max(np.abs(np.linalg.eigvals(comp.Phi - comp.Gamma @ comp.C))) < 1.0


def _eigvec_form(A, B):
    import scipy.linalg

    w, V = np.linalg.eig(A)
    _, Vr = scipy.linalg.cdf2rdf(w, V)
    Vi = np.linalg.inv(Vr)
    return Vi @ A @ Vr, Vi @ B


def test_double_integrator_keeps_a_jordan_block():
    """An exact double pole (defective A) is transformed, not rejected."""
    d = discretize(StateSpace([[0.0, 1.0], [0.0, 0.0]], [[0.0], [1.0]], [[1.0, 0.0]]), 0.05)
    A2, B2, H2, done = modal_coordinates(d.A, d.B, d.H)
    assert done
    np.testing.assert_allclose(np.linalg.eigvals(A2), [1.0, 1.0], atol=1e-7)
    assert _pbh_min(A2, B2) > 1e-4


def test_failed_schur_reorder_falls_back_to_the_given_form(monkeypatch):
    """When the ordered Schur form of a cluster cannot be computed, the realization is returned
    unchanged (``transformed`` False) rather than a wrong basis."""
    import equivsys.realize.modal as modal

    def fail(*args, **kwargs):
        raise np.linalg.LinAlgError("reordering failed")

    monkeypatch.setattr(modal.scipy.linalg, "schur", fail)
    A = np.array([[2.0, 1.0], [-1.0, 0.0]])  # double pole at 1 (companion form)
    A2, B2, H2, done = modal_coordinates(A, [[1.0], [1.0]], [[1.0, 0.0]])
    assert not done and np.array_equal(A2, A)
