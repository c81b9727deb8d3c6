"""Regulator and feedforward gains with sensor-noise and disturbance modes (section VI-C).

:func:`partitioned_regulator` handles sensor-noise and disturbance modes (section VI-C, cases
b and c). A mode the input cannot reach (the VI-C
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
them; noise states must not drive the other states either): the modal block form of
the thesis's FORM/ADMODE routines (Table I-1). Their rows of Gamma are ignored (they are the
uncontrollable part).
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike

from equivsys.design._validate import as_weight
from equivsys.design.errors import DesignError
from equivsys.design.regulator import _regulator, state_weight
from equivsys.design.setpoint import setpoint_gain

__all__ = ["partitioned_regulator"]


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
    Q: ArrayLike | None,
    Qu: ArrayLike | float | None,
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
