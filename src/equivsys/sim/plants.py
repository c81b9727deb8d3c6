"""Continuous LTI plants simulated through a zero-order hold (spec 01 section 9, spec 03 5.2).

* :func:`modal_plant` -- block-diagonal second-order modes, eqs 3.26-3.28.
* :func:`simulate_open_loop` -- exact-ZOH propagation ``x(k+1) = Phi x(k) + Gamma (u(k) +
  w(k))`` with the process noise entering like the input and held over the sample, and
  ``y(k) = H x(k)``.
"""

from __future__ import annotations

import numpy as np

from equivsys.models import StateSpace, discretize

__all__ = ["modal_plant", "simulate_open_loop"]


def modal_plant(modes) -> StateSpace:
    """Continuous plant from second-order modes (eqs 3.26-3.28).

    Each mode ``(omega, zeta, b, h)`` gives ``A_i = [[0, 1], [-omega^2, -2 zeta omega]]``,
    ``B_i = [0, b]'`` and ``H_i = [h, 0]``; blocks are stacked diagonally (one input, one
    output).

    Parameters
    ----------
    modes : sequence of mapping
        Each with keys ``omega`` (rad/s), ``zeta``, ``b``, ``h``.

    Returns
    -------
    StateSpace
        Continuous, order ``2 * len(modes)``.

    Examples
    --------
    >>> modal_plant([{"omega": 1.0, "zeta": 0.1, "b": 1.0, "h": 1.0}]).A.tolist()
    [[0.0, 1.0], [-1.0, -0.2]]
    """
    modes = list(modes)
    if not modes:
        raise ValueError("modes: expected at least one mode")
    n = 2 * len(modes)
    A = np.zeros((n, n))
    B = np.zeros((n, 1))
    H = np.zeros((1, n))
    for q, md in enumerate(modes):
        w, z = float(md["omega"]), float(md["zeta"])
        i = 2 * q
        A[i, i + 1] = 1.0
        A[i + 1, i] = -w * w
        A[i + 1, i + 1] = -2.0 * z * w
        B[i + 1, 0] = float(md["b"])
        H[0, i] = float(md["h"])
    return StateSpace(A, B, H)


def simulate_open_loop(plant: StateSpace, dt: float, U, W=None, x0=None):
    """Open-loop exact-ZOH simulation of a continuous plant.

    Parameters
    ----------
    plant : StateSpace
        Continuous plant (A, B, H), no feed-through.
    dt : float
        Sample period in seconds.
    U : array_like, shape (N, m)
        Inputs held over each sample (1-d for m = 1).
    W : array_like, shape (N, m), optional
        Process noise entering like the input (held over the sample).
    x0 : array_like, shape (n,), optional
        Initial state (default zero).

    Returns
    -------
    Y : ndarray, shape (N, r)
        Outputs ``y(k) = H x(k)`` at the sample instants.
    X : ndarray, shape (N, n)
        States at the sample instants.

    Examples
    --------
    >>> import numpy as np
    >>> Y, X = simulate_open_loop(StateSpace([[-0.5]], [[2.0]], [[1.0]]), 0.2, np.ones(3))
    >>> np.round(Y.ravel(), 4).tolist()
    [0.0, 0.3807, 0.7251]
    """
    d = discretize(plant, dt)
    U = np.asarray(U, dtype=float)
    if U.ndim == 1:
        U = U[:, None]
    if U.ndim != 2 or U.shape[1] != plant.m:
        raise ValueError(f"U: expected shape (N, {plant.m}), got {U.shape}")
    drive = U if W is None else U + np.asarray(W, dtype=float).reshape(U.shape)
    N = U.shape[0]
    X = np.empty((N, plant.n))
    x = np.zeros(plant.n) if x0 is None else np.asarray(x0, dtype=float).reshape(plant.n)
    Phi, Gam = d.A, d.B
    for k in range(N):
        X[k] = x
        x = Phi @ x + Gam @ drive[k]
    return X @ plant.H.T, X
