"""Random stable MIMO discrete systems for the realization tests (section IV-E)."""

from __future__ import annotations

import numpy as np

from equivsys import StateSpace, theoretical_arma


def random_poles(rng: np.random.Generator, n: int, radius: float = 0.9,
                 separation: float = 0.05) -> np.ndarray:
    """Distinct poles, closed under conjugation, all with modulus <= radius."""
    while True:
        poles: list[complex] = []
        while len(poles) < n:
            if n - len(poles) >= 2 and rng.random() < 0.6:
                p = rng.uniform(0.05, radius) * np.exp(1j * rng.uniform(0.05, np.pi - 0.05))
                poles += [p, np.conj(p)]
            else:
                poles.append(complex(rng.uniform(-radius, radius)))
        P = np.array(poles)
        gaps = np.abs(P[:, None] - P[None, :]) + np.eye(n) * 10
        if gaps.min() >= separation:
            return P


def random_system(rng: np.random.Generator, n: int, r: int, m: int,
                  radius: float = 0.9) -> StateSpace:
    """Real discrete system with the poles of :func:`random_poles` in a random basis."""
    P = random_poles(rng, n, radius)
    A = np.zeros((n, n))
    i = 0
    for p in P:
        if p.imag > 0:
            A[i:i + 2, i:i + 2] = [[p.real, -p.imag], [p.imag, p.real]]
            i += 2
        elif p.imag == 0:
            A[i, i] = p.real
            i += 1
    T = rng.normal(size=(n, n)) + 2 * np.eye(n)
    A = T @ A @ np.linalg.inv(T)
    return StateSpace(A, rng.normal(size=(n, m)), rng.normal(size=(r, n)), dt=1.0)


def random_model(rng: np.random.Generator, n: int, r: int, m: int):
    """(plant, exact ARMA model) pair."""
    ss = random_system(rng, n, r, m)
    return ss, theoretical_arma(ss)


def unit_circle(points: int = 64) -> np.ndarray:
    """Points z = exp(j w), w in [0, pi]."""
    return np.exp(1j * np.linspace(0.0, np.pi, points))


def relative_response_error(ss_a, model, z) -> float:
    """max_z |P_a(z) - P_model(z)| / max_z |P_model(z)| (element-wise max norms)."""
    Pa = ss_a.evaluate(z)
    Pm = model.evaluate(z)
    return float(np.max(np.abs(Pa - Pm)) / np.max(np.abs(Pm)))
