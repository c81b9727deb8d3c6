"""Helpers for the design tests: chapter VI design models from the scenario files, random systems,
a closed-loop simulator.

The weights come from the ``[design]`` tables of ``helicopter-failure.toml`` and
``dutch-roll-oscillation.toml`` (fitted to eqs 6.10-6.12 and 6.33-6.35), never from the tests.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from equivsys.models import StateSpace, discretize
from equivsys.scenarios import load_scenario


@dataclass(frozen=True)
class DesignCase:
    name: str
    Phi: np.ndarray
    Gamma: np.ndarray
    H: np.ndarray
    dt: float
    rho_filter: float
    rho_regulator: float
    Q: np.ndarray | None
    Qu: np.ndarray | float | None
    reference: dict

    def kwargs(self) -> dict:
        return {"Q": self.Q, "Qu": self.Qu}


def design_case(name: str) -> DesignCase:
    sc = load_scenario(name)
    p, d = sc.data["plant"], sc.data["design"]
    dt = 1.0 / sc.data["sampling"]["rate_hz"]
    disc = discretize(StateSpace(p["A"], p["B"], p["H"]), dt)
    Q = None if "Q" not in d else np.array(d["Q"], dtype=float)
    Qu = d.get("Qu")
    return DesignCase(
        name,
        np.array(disc.A),
        np.array(disc.B),
        np.array(disc.H),
        dt,
        d["rho_filter"],
        d["rho_regulator"],
        Q,
        Qu,
        sc.data.get("reference", {}),
    )


def random_system(rng: np.random.Generator, n: int, m: int, r: int, *, margin: float = 0.05):
    """Random (Phi, Gamma, H) with no eigenvalue within ``margin`` of the unit circle."""
    for _ in range(100):
        Phi = rng.normal(size=(n, n)) * rng.uniform(0.3, 1.1) / np.sqrt(n)
        if np.all(np.abs(np.abs(np.linalg.eigvals(Phi)) - 1.0) > margin):
            return Phi, rng.normal(size=(n, m)), rng.normal(size=(r, n))
    raise RuntimeError("could not draw a system away from the unit circle")


def simulate_design_loop(comp, Phi, Gamma, H, y_com, n_steps, x0=None):
    """Plant (Phi, Gamma, H) driven by ``comp.step``; returns outputs (n_steps, r) and inputs."""
    x = np.zeros(Phi.shape[0]) if x0 is None else np.array(x0, dtype=float)
    ycom = np.atleast_1d(np.asarray(y_com, dtype=float))
    Y = np.empty((n_steps, H.shape[0]))
    U = np.empty((n_steps, Gamma.shape[1]))
    for k in range(n_steps):
        y = H @ x
        u = comp.step(y, ycom)
        Y[k], U[k] = y, u
        x = Phi @ x + Gamma @ u
    return Y, U


def match_eigenvalues(a, b) -> float:
    """Largest distance between two eigenvalue sets after a greedy nearest matching."""
    a, b = list(np.asarray(a, complex)), list(np.asarray(b, complex))
    assert len(a) == len(b)
    worst = 0.0
    for z in a:
        j = int(np.argmin([abs(z - w) for w in b]))
        worst = max(worst, abs(z - b.pop(j)))
    return worst
