"""design/checks.py: PBH stabilizability/detectability, per-mode controllability, stability."""

from __future__ import annotations

import numpy as np
import pytest

from equivsys.design import (
    closed_loop_matrix,
    is_detectable,
    is_schur_stable,
    is_stabilizable,
    mode_controllability,
    uncontrollable_blocks,
    uncontrollable_modes,
    unobservable_modes,
)
from equivsys.design.checks import pbh_measure, spectral_radius

from ._helpers import random_system


def test_pbh_on_diagonal_systems():
    Phi = np.diag([1.2, 0.5, -1.0])
    assert uncontrollable_modes(Phi, [[1.0], [0.0], [1.0]]).size == 0
    np.testing.assert_allclose(uncontrollable_modes(Phi, [[1.0], [1.0], [0.0]]), [-1.0])
    # a stable uncontrollable mode does not break stabilizability but is found when asked
    assert is_stabilizable(Phi, [[1.0], [0.0], [1.0]])
    np.testing.assert_allclose(
        uncontrollable_modes(Phi, [[1.0], [0.0], [1.0]], only_unstable=False), [0.5]
    )
    assert not is_detectable(Phi, [[0.0, 1.0, 1.0]])
    np.testing.assert_allclose(unobservable_modes(Phi, [[0.0, 1.0, 1.0]]), [1.2])


def test_pbh_tolerance_is_relative():
    Phi = np.diag([1.1, 0.3])
    for g, ok in ((1e-6, True), (1e-9, False)):
        assert is_stabilizable(Phi, [[g], [1.0]]) is ok
    # scaling the whole model scales the threshold
    assert not is_stabilizable(1e3 * Phi, [[1e-6], [1e3]], tol=1e-7)


def test_pbh_is_coordinate_free():
    """An uncontrollable mode hidden by a similarity transform is still found."""
    rng = np.random.default_rng(4)
    T = rng.normal(size=(3, 3))
    Phi = T @ np.diag([1.05, 0.7, 0.2]) @ np.linalg.inv(T)
    Gamma = T @ np.array([[0.0], [1.0], [1.0]])
    found = uncontrollable_modes(Phi, Gamma)
    assert found.size == 1 and found[0] == pytest.approx(1.05, abs=1e-10)


def test_mode_controllability_blocks_and_modal_default():
    Phi = np.zeros((4, 4))
    Phi[:2, :2] = [[0.9, 0.1], [-0.1, 0.9]]
    Phi[2:, 2:] = [[0.99, 0.15], [-0.15, 0.99]]
    Gamma = np.array([[0.0], [0.1], [2e-5], [0.0]])
    res = mode_controllability(Phi, Gamma, [[0, 1], [2, 3]])
    assert res[0].states == (0, 1) and res[1].max_gamma == pytest.approx(2e-5)
    assert res[0].pbh > 1e-2 and 0 < res[1].pbh < 1e-4
    assert uncontrollable_blocks(Phi, Gamma, [[0, 1], [2, 3]]) == [1]
    assert uncontrollable_blocks(Phi, Gamma, [[0, 1], [2, 3]], threshold=1e-6) == []
    modal = mode_controllability(Phi, Gamma)  # one entry per conjugate pair
    assert len(modal) == 2
    weak = min(modal, key=lambda r: r.pbh)
    assert abs(abs(weak.eigenvalues[0]) - np.hypot(0.99, 0.15)) < 1e-12
    assert weak.max_gamma < 1e-4 < max(r.max_gamma for r in modal)


def test_mode_controllability_argument_errors():
    Phi, Gamma = np.eye(2) * 0.5, np.ones((2, 1))
    with pytest.raises(ValueError, match="blocks"):
        mode_controllability(Phi, Gamma, [[0], [0, 1]])
    with pytest.raises(ValueError, match="blocks"):
        mode_controllability(Phi, Gamma, [[2]])
    with pytest.raises(ValueError, match="measure"):
        uncontrollable_blocks(Phi, Gamma, [[0], [1]], measure="gramian")
    with pytest.raises(ValueError, match="threshold"):
        uncontrollable_blocks(Phi, Gamma, [[0], [1]], threshold=-1.0)


def test_closed_loop_matrix_is_the_eq_6_6_6_7_loop():
    rng = np.random.default_rng(8)
    Phi, Gamma, H = random_system(rng, 3, 1, 1)
    K, C = rng.normal(size=(3, 1)), rng.normal(size=(1, 3))
    M = closed_loop_matrix(Phi, Gamma, H, K, C)
    x, xh = rng.normal(size=3), rng.normal(size=3)
    u = -C @ xh
    nxt = np.concatenate([Phi @ x + Gamma @ u, Phi @ xh + Gamma @ u + K @ (H @ x - H @ xh)])
    np.testing.assert_allclose(M @ np.concatenate([x, xh]), nxt, rtol=1e-13)
    # separation: with the model as plant, eig = eig(Phi - Gamma C) U eig(Phi - K H)
    ev = np.sort_complex(np.linalg.eigvals(M))
    union = np.sort_complex(
        np.concatenate([np.linalg.eigvals(Phi - Gamma @ C), np.linalg.eigvals(Phi - K @ H)])
    )
    np.testing.assert_allclose(ev, union, atol=1e-8)
    with pytest.raises(ValueError, match="all three"):
        closed_loop_matrix(Phi, Gamma, H, K, C, Phi_plant=Phi)
    with pytest.raises(ValueError, match="Gamma_plant"):
        closed_loop_matrix(
            Phi, Gamma, H, K, C, Phi_plant=Phi, Gamma_plant=np.ones((3, 2)), H_plant=H
        )


def test_stability_helpers():
    assert spectral_radius([[0.0, 1.0], [-0.81, 0.0]]) == pytest.approx(0.9)
    assert is_schur_stable([[0.0, 1.0], [-0.81, 0.0]])
    assert not is_schur_stable([[0.0, 1.0], [-0.81, 0.0]], margin=0.2)
    with pytest.raises(ValueError, match="margin"):
        is_schur_stable([[0.5]], margin=1.5)
    assert pbh_measure([[0.5]], [[0.0]], 0.5) == 0.0
