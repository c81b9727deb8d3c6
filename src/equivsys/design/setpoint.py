"""Non-zero set-point feedforward gain (thesis section V-D, eqs 5.15-5.30).

Steady state of the design model under a constant command (zeros ignored, thesis ref 21)::

    [ Phi - I   Gamma ] [ x_ss ]   [ 0    ]
    [ H         L     ] [ u_ss ] = [ y_ss ]                       (5.17-5.20; L = 0 normally)

    [ Phi - I  Gamma ]^-1   [ S1  F1 ]      F1: (n, r),  F2: (m, r)
    [ H        L     ]    = [ S2  F2 ]                            (5.22)

    x_ss = F1 y_com,  u_ss = F2 y_com                             (5.23-5.25)
    u = F y_com - C x,   F = C F1 + F2   (m, r)                   (5.27-5.30)

The block matrix ``M`` is (n + r) x (n + m).

* ``r = m``: the ordinary inverse (only its last r columns are computed). ``M`` is singular
  when the model has a transmission zero at z = 1; that is reported as
  :class:`~equivsys.design.checks.SetpointError` (no set point exists).
* ``r != m`` (not in the thesis's examples; its MATINV returns a pseudo-inverse), default
  ``method="pinv"``: ``[F1; F2]`` = the last r columns of the Moore-Penrose pseudo-inverse.
  For ``r < m`` (full row rank) this is a right inverse, so the equilibrium equations and
  ``H x_ss + L u_ss = y_com`` hold exactly (minimum-norm ``[x_ss; u_ss]``). For ``r > m`` it is
  the least-squares compromise: ``M' (M [F1; F2] - [0; I]) = 0`` (normal equations), with
  ``[F1; F2]`` in the range of ``M'``; the equilibrium equations then hold only approximately.
* **Implementation choice (not in seed)**, ``method="constrained"``: enforce
  ``(Phi - I) x + Gamma u = 0`` exactly and fit ``H x + L u ~ y_com`` in least squares:
  ``[F1; F2] = N pinv([H L] N)`` with ``N`` an orthonormal basis of the null space of
  ``[Phi - I, Gamma]``.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np
import scipy.linalg
from numpy.typing import ArrayLike

from equivsys.design._validate import as_matrix, system_matrices
from equivsys.design.checks import SetpointError

__all__ = ["SetpointPartition", "setpoint_partition", "setpoint_gain", "SETPOINT_METHODS"]

SETPOINT_METHODS = ("pinv", "constrained", "pinv-always")
#: Reciprocal condition number below which the square set-point matrix counts as singular.
SINGULAR_RCOND = 1e-12


class SetpointPartition(NamedTuple):
    """Blocks ``F1``, ``F2`` of the inverse in eq 5.22 (unpacks as ``F1, F2``).

    Parameters
    ----------
    F1 : ndarray, shape (n, r)
        Steady-state state per unit command, ``x_ss = F1 y_com``.
    F2 : ndarray, shape (m, r)
        Steady-state input per unit command, ``u_ss = F2 y_com``.

    Examples
    --------
    >>> F1, F2 = setpoint_partition([[0.5]], [[1.0]], [[1.0]])
    >>> float(F1[0, 0]), float(F2[0, 0])
    (1.0, 0.5)
    """

    F1: np.ndarray
    F2: np.ndarray


def setpoint_partition(
    Phi: ArrayLike,
    Gamma: ArrayLike,
    H: ArrayLike,
    *,
    L: ArrayLike | None = None,
    method: str = "pinv",
) -> SetpointPartition:
    """Blocks ``F1`` and ``F2`` of eq 5.22 (module docstring).

    Parameters
    ----------
    Phi : array_like, shape (n, n)
        Discrete dynamics matrix.
    Gamma : array_like, shape (n, m)
        Discrete input matrix.
    H : array_like, shape (r, n)
        Output matrix.
    L : array_like, shape (r, m), optional
        Direct feed-through (zero for the unit-delay ARMA models).
    method : {"pinv", "constrained", "pinv-always"}
        Generalization used when ``r > m``; ``r = m`` uses the inverse and ``r < m`` the
        pseudo-inverse (exact there) whatever the method. ``"pinv-always"`` uses the
        pseudo-inverse in every case, also when the matrix is singular (a least-squares,
        minimum-norm set point, e.g. for a MIMO model whose modes cannot separate the
        outputs; not in the thesis).

    Returns
    -------
    SetpointPartition
        ``F1`` (n, r) and ``F2`` (m, r).

    Raises
    ------
    SetpointError
        ``r <= m`` and the block matrix has no (right) inverse: transmission zero at z = 1.

    Examples
    --------
    Helicopter hover model of section VI-A (``F1 = [0, 1]'``, ``F2 = 1``; printed F: eq 6.12):

    >>> from equivsys.models import StateSpace, discretize
    >>> d = discretize(StateSpace([[2.0, -2.0], [1.0, 0.0]], [[2.0], [0.0]], [[0.0, 1.0]]), 0.05)
    >>> F1, F2 = setpoint_partition(d.A, d.B, d.H)
    >>> np.round(F1.ravel(), 9).tolist(), np.round(F2.ravel(), 9).tolist()
    ([-0.0, 1.0], [1.0])
    """
    Phi, Gamma, H = system_matrices(Phi, Gamma, H)
    n, m, r = Phi.shape[0], Gamma.shape[1], H.shape[0]
    Lm = np.zeros((r, m)) if L is None else as_matrix(L, "L", (r, m))
    if method not in SETPOINT_METHODS:
        raise ValueError(f"method: expected one of {SETPOINT_METHODS}, got {method!r}")
    M = np.block([[Phi - np.eye(n), Gamma], [H, Lm]])
    rhs = np.vstack([np.zeros((n, r)), np.eye(r)])
    sv = np.linalg.svd(M, compute_uv=False)
    if method == "pinv-always":
        Z = np.linalg.pinv(M) @ rhs
        return SetpointPartition(Z[:n].copy(), Z[n:].copy())
    if r <= m and sv[-1] <= SINGULAR_RCOND * sv[0]:
        raise SetpointError(
            "set-point matrix [[Phi - I, Gamma], [H, L]] is singular (smallest singular value "
            f"{sv[-1]:.3g}): the model has a transmission zero at z = 1, no set point exists"
        )
    if r == m:
        Z = np.linalg.solve(M, rhs)
    elif method == "pinv" or r < m:
        Z = np.linalg.pinv(M) @ rhs
    else:
        N = scipy.linalg.null_space(np.hstack([Phi - np.eye(n), Gamma]))
        if N.shape[1] == 0:
            raise SetpointError("[Phi - I, Gamma] has no null space: no equilibrium exists")
        Z = N @ (np.linalg.pinv(np.hstack([H, Lm]) @ N))
    return SetpointPartition(Z[:n].copy(), Z[n:].copy())


def setpoint_gain(
    Phi: ArrayLike,
    Gamma: ArrayLike,
    H: ArrayLike,
    C: ArrayLike,
    *,
    L: ArrayLike | None = None,
    method: str = "pinv",
) -> np.ndarray:
    """Feedforward gain ``F = C F1 + F2`` of eq 5.30.

    Parameters
    ----------
    Phi : array_like, shape (n, n)
        Discrete dynamics matrix.
    Gamma : array_like, shape (n, m)
        Discrete input matrix.
    H : array_like, shape (r, n)
        Output matrix.
    C : array_like, shape (m, n)
        Regulator gain (``u = -C x + F y_com``).
    L : array_like, shape (r, m), optional
        Direct feed-through (default zero).
    method : {"pinv", "constrained"}
        Generalization for ``r > m`` (see the module docstring); ignored for ``r <= m``.

    Returns
    -------
    ndarray, shape (m, r)
        ``F``; with it the design model's closed-loop steady-state output equals a constant
        command (exactly for ``r <= m``, in least squares for ``r > m``).

    Raises
    ------
    SetpointError
        No set point exists (transmission zero at z = 1).

    Examples
    --------
    Helicopter with the printed C = [5.26, 15.4] gives the printed F = 16.4 (eq 6.12):

    >>> from equivsys.models import StateSpace, discretize
    >>> d = discretize(StateSpace([[2.0, -2.0], [1.0, 0.0]], [[2.0], [0.0]], [[0.0, 1.0]]), 0.05)
    >>> round(float(setpoint_gain(d.A, d.B, d.H, [[5.26, 15.4]])[0, 0]), 6)
    16.4
    """
    F1, F2 = setpoint_partition(Phi, Gamma, H, L=L, method=method)
    C = as_matrix(C, "C", (F2.shape[0], F1.shape[0]))
    return C @ F1 + F2
