"""Compensator synthesis: K, C and F for a discrete model (chapter V, section VI-C).

:func:`design_compensator` implements spec 02 section 7 (fig. V-1): K from
:func:`~equivsys.design.kalman.kalman_gain` on the full model, C from
:func:`~equivsys.design.regulator.regulator_gain` and F = C F1 + F2 from
:func:`~equivsys.design.setpoint.setpoint_gain`, returned as a
:class:`~equivsys.design.compensator.Compensator` (eqs 6.6/6.7 with +K).

:func:`partitioned_regulator` handles sensor-noise and disturbance modes (section VI-C; spec 02
section 8.5 and spec 03 section 4.4). A mode the input cannot reach (the VI-C
sensor sinusoid) makes the full regulator DARE ill-posed: an undamped uncontrollable mode has no
stabilizing solution. Given its states, the regulator is designed on the rest:

* ``noise`` states (case c): C and F are computed on the reduced model without those states
  (the cost output of eq 5.11 with the noise columns of H zeroed) and C is padded with zeros.
* ``dist`` states (case b, the mode treated as part of the output): plant-part LQ gain ``C_p``
  plus the exact disturbance-feedforward gain. With plant part ``x_p`` and autonomous
  disturbance ``x_d(k+1) = S x_d`` (``x_p(k+1) = Phi_p x_p + Phi_pd x_d + Gamma_p u``), the value
  function ``x_p' P x_p + 2 x_p' M x_d + ...`` gives the Stein (discrete Sylvester) equation::

      M   = Q_pd + (Phi_p - Gamma_p C_p)' (P Phi_pd + M S)
      C_d = (Q_u + Gamma_p' P Gamma_p)^-1 Gamma_p' (P Phi_pd + M S)

  solved by Kronecker vectorization; F from the plant part.

Both kinds of states must form autonomous blocks (no coupling from the regulated states into
them; noise states must not drive the other states either): the block form of spec 02 section
7.5. Their rows of Gamma are ignored (they are the uncontrollable part).
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike

from equivsys.design._validate import as_indices, as_positive, as_weight, system_matrices
from equivsys.design.compensator import Compensator
from equivsys.design.errors import DesignError
from equivsys.design.kalman import _kalman
from equivsys.design.regulator import _regulator, state_weight
from equivsys.design.setpoint import SETPOINT_METHODS, setpoint_gain

__all__ = ["design_compensator", "partitioned_regulator"]


def _block_check(Phi, rows, cols, what: str) -> None:
    if rows.size == 0 or cols.size == 0:
        return
    blk = Phi[np.ix_(rows, cols)]
    if np.max(np.abs(blk)) > 1e-10 * max(1.0, float(np.max(np.abs(Phi)))):
        raise ValueError(f"{what}: the model is not in block form (Phi couples these states)")


def partitioned_regulator(
    Phi: np.ndarray,
    Gamma: np.ndarray,
    H: np.ndarray,
    rho: float,
    Q,
    Qu,
    noise: np.ndarray,
    dist: np.ndarray,
    setpoint: str = "pinv",
) -> tuple[np.ndarray, np.ndarray, np.ndarray, str, np.ndarray]:
    """Regulator C and feedforward F with sensor-noise and disturbance states (module docstring).

    Parameters
    ----------
    Phi : ndarray, shape (n, n)
        Discrete model dynamics (checked, float).
    Gamma : ndarray, shape (n, m)
        Model input matrix.
    H : ndarray, shape (r, n)
        Model output matrix.
    rho : float
        Output weight ``rho_C`` (> 0).
    Q : array_like, shape (n, n), optional
        State weight replacing ``rho H'H`` (None for the default).
    Qu : array_like or float, optional
        Input weight (None for ``I``).
    noise : ndarray of int
        Sorted 0-based sensor-noise states (may be empty).
    dist : ndarray of int
        Sorted 0-based disturbance states (may be empty).
    setpoint : {"pinv", "constrained"}
        Set-point generalization for r > m.

    Returns
    -------
    tuple
        ``(C, F, S, solver, regulated)``: C (m, n) padded with zeros on the noise states and with
        the feedforward gain on the disturbance states, F (m, r), the regulator Riccati solution
        over the regulated states, the solver name, and the regulated state indices.

    Examples
    --------
    >>> Phi = np.diag([0.5, 1.0])
    >>> C, F, S, solver, p = partitioned_regulator(
    ...     Phi, np.array([[1.0], [0.0]]), np.array([[1.0, 1.0]]), 1.0, None, None,
    ...     np.array([1]), np.array([], dtype=int))
    >>> C.round(6).tolist(), p.tolist()
    ([[0.265564, 0.0]], [0])
    """
    n, m = Gamma.shape
    excl = np.union1d(noise, dist)
    if np.intersect1d(noise, dist).size:
        raise ValueError("noise_states, disturbance_states: a state cannot be in both")
    p = np.setdiff1d(np.arange(n), excl)
    if p.size == 0:
        raise ValueError("noise_states, disturbance_states: no regulated states are left")
    _block_check(Phi, excl, p, "noise_states/disturbance_states (plant into mode)")
    _block_check(Phi, p, noise, "noise_states (noise into plant)")
    _block_check(Phi, dist, noise, "noise_states (noise into disturbance)")
    Hc = H.copy()
    Hc[:, noise] = 0.0  # eq 5.11 modified: the cost output is the non-noise part
    Qx = state_weight(Hc, rho, Q)
    Pp, Gp, Hp = Phi[np.ix_(p, p)], Gamma[p], H[:, p]
    Qpp = None if Q is None else Qx[np.ix_(p, p)]
    Cp, Sp, solver = _regulator(Pp, Gp, Hp, rho, Qpp, Qu)
    C = np.zeros((m, n))
    C[:, p] = Cp
    if dist.size:
        R = np.eye(m) if Qu is None else as_weight(Qu, "Qu", m, definite=True)
        Sd = Phi[np.ix_(dist, dist)]
        Ppd = Phi[np.ix_(p, dist)]
        Acl = Pp - Gp @ Cp
        rhs = Qx[np.ix_(p, dist)] + Acl.T @ Sp @ Ppd
        # vec(A X B) = (B' kron A) vec(X), column-major vec
        lhs = np.eye(p.size * dist.size) - np.kron(Sd.T, Acl.T)
        if np.linalg.cond(lhs) > 1e12:
            raise DesignError(
                "disturbance_states: the Stein equation for the disturbance feedforward is "
                "singular (a disturbance eigenvalue times a regulator eigenvalue equals 1)"
            )
        Mx = np.linalg.solve(lhs, rhs.reshape(-1, order="F")).reshape(rhs.shape, order="F")
        C[:, dist] = np.linalg.solve(R + Gp.T @ Sp @ Gp, Gp.T @ (Sp @ Ppd + Mx @ Sd))
    F = setpoint_gain(Pp, Gp, Hp, Cp, method=setpoint)
    return C, F, Sp, solver, p


def design_compensator(
    Phi: ArrayLike,
    Gamma: ArrayLike,
    H: ArrayLike,
    rho_filter: float,
    rho_regulator: float,
    *,
    Q: ArrayLike | None = None,
    Qu: ArrayLike | float | None = None,
    noise_states=None,
    disturbance_states=None,
    setpoint: str = "pinv",
) -> Compensator:
    """Design K, C and F for a discrete model (chapter V; spec 02 section 7).

    Parameters
    ----------
    Phi : array_like, shape (n, n)
        Discrete model dynamics.
    Gamma : array_like, shape (n, m)
        Discrete model input matrix.
    H : array_like, shape (r, n)
        Model output matrix.
    rho_filter : float
        Kalman process-noise intensity ``rho_K`` (> 0; measurement noise ``I``).
    rho_regulator : float
        Regulator output weight ``rho_C`` (> 0; unused when ``Q`` is given).
    Q : array_like, shape (n, n), optional
        State weight replacing ``rho_C H'H`` (full-model coordinates; restricted to the
        regulated states when noise/disturbance states are given).
    Qu : array_like or float, optional
        Input weight, default ``I_m``.
    noise_states : sequence of int, optional
        0-based states of modes classified as sensor noise (VI-C case c).
    disturbance_states : sequence of int, optional
        0-based states of a mode the regulator counteracts by feedforward (VI-C case b).
    setpoint : {"pinv", "constrained"}
        Set-point generalization for more outputs than inputs (module :mod:`setpoint`).

    Returns
    -------
    Compensator
        With ``.K`` (n, r), ``.C`` (m, n), ``.F`` (m, r) and the estimate at zero.

    Raises
    ------
    UncontrollableModeError, UndetectableModeError
        The model (or its regulated part) is not stabilizable / detectable.
    SetpointError
        No set point exists (transmission zero at z = 1).
    ValueError, TypeError
        Bad shapes, non-finite entries, non-positive weights, overlapping or coupled
        noise/disturbance states; the message names the argument.

    Examples
    --------
    Dutch roll of section VI-C with ``rho = 2000``, ``rho_K = 1e3`` (spec 03 section 4.2):

    >>> from equivsys.models import StateSpace, discretize
    >>> d = discretize(StateSpace([[0.0, 1.0], [-1.0, -0.2]], [[0.0], [2.0]], [[2.0, 0.0]]), 0.05)
    >>> comp = design_compensator(d.A, d.B, d.H, 1e3, 2000.0)
    >>> np.round(comp.C.ravel(), 2).tolist(), round(float(comp.F[0, 0]), 2)
    ([55.84, 7.4], 28.17)
    """
    Phi, Gamma, H = system_matrices(Phi, Gamma, H)
    n = Phi.shape[0]
    rho_f = as_positive(rho_filter, "rho_filter")
    rho_c = as_positive(rho_regulator, "rho_regulator")
    if setpoint not in SETPOINT_METHODS:
        raise ValueError(f"setpoint: expected one of {SETPOINT_METHODS}, got {setpoint!r}")
    noise = as_indices(noise_states, "noise_states", n)
    dist = as_indices(disturbance_states, "disturbance_states", n)
    K, P, kf_solver = _kalman(Phi, H, rho_f, None, None)
    C, F, S, reg_solver, _ = partitioned_regulator(
        Phi, Gamma, H, rho_c, Q, Qu, noise, dist, setpoint
    )
    info = dict(
        rho_filter=rho_f,
        rho_regulator=rho_c,
        Q=Q,
        Qu=Qu,
        P=P,
        S=S,
        setpoint=setpoint,
        filter_solver=kf_solver,
        regulator_solver=reg_solver,
    )
    return Compensator(
        Phi, Gamma, H, K, C, F, noise_states=noise, disturbance_states=dist, info=info
    )
