"""Closed-loop stability of a compensator with a plant (eqs 6.6/6.7).

Plant ``x(k+1) = Phi_p x + Gamma_p u``, ``y = H_p x``; compensator ``u = -C xh`` (command zero),
``xh(k+1) = Phi xh + Gamma u + K (y - H xh)``; so the loop with state ``[x; xh]`` has the matrix
``[[Phi_p, -Gamma_p C], [K H_p, Phi - Gamma C - K H]]``. With the design model as the plant its
eigenvalues are those of ``Phi - Gamma C`` and ``Phi - K H`` together (separation). Re-exported by
:mod:`equivsys.design.checks`.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike

from equivsys.design._validate import as_matrix, as_square, system_matrices

__all__ = ["closed_loop_matrix", "spectral_radius", "is_schur_stable"]


def closed_loop_matrix(
    Phi: ArrayLike, Gamma: ArrayLike, H: ArrayLike, K: ArrayLike, C: ArrayLike, *,
    Phi_plant: ArrayLike | None = None, Gamma_plant: ArrayLike | None = None,
    H_plant: ArrayLike | None = None,
) -> np.ndarray:
    """State matrix of plant plus compensator (eqs 6.6/6.7), state ``[x; xh]``.

    Parameters
    ----------
    Phi, Gamma, H : array_like
        The compensator's model, shapes (n, n), (n, m), (r, n).
    K : array_like, shape (n, r)
        Predictor gain.
    C : array_like, shape (m, n)
        Regulator gain.
    Phi_plant, Gamma_plant, H_plant : array_like, optional
        The discrete plant, shapes (q, q), (q, m), (r, q); default: the model itself.

    Returns
    -------
    ndarray, shape (q + n, q + n)
        ``[[Phi_p, -Gamma_p C], [K H_p, Phi - Gamma C - K H]]``.

    Examples
    --------
    >>> M = closed_loop_matrix([[0.5]], [[1.0]], [[1.0]], [[0.2]], [[0.1]])
    >>> np.round(np.sort(np.linalg.eigvals(M).real), 6).tolist()
    [0.3, 0.4]
    """
    Phi, Gamma, H = system_matrices(Phi, Gamma, H)
    n, m, r = Phi.shape[0], Gamma.shape[1], H.shape[0]
    K = as_matrix(K, "K", (n, r))
    C = as_matrix(C, "C", (m, n))
    if Phi_plant is None and Gamma_plant is None and H_plant is None:
        Pp, Gp, Hp = Phi, Gamma, H
    else:
        if Phi_plant is None or Gamma_plant is None or H_plant is None:
            raise ValueError("Phi_plant, Gamma_plant, H_plant: give all three or none")
        Pp, Gp, Hp = system_matrices(Phi_plant, Gamma_plant, H_plant)
        if Gp.shape[1] != m:
            raise ValueError(f"Gamma_plant: expected {m} inputs like Gamma, got {Gp.shape[1]}")
        if Hp.shape[0] != r:
            raise ValueError(f"H_plant: expected {r} outputs like H, got {Hp.shape[0]}")
    return np.block([[Pp, -Gp @ C], [K @ Hp, Phi - Gamma @ C - K @ H]])


def spectral_radius(M: ArrayLike) -> float:
    """Largest eigenvalue modulus of a square matrix.

    Parameters
    ----------
    M : array_like, shape (n, n)
        Square matrix.

    Returns
    -------
    float
        ``max |eig(M)|``.

    Examples
    --------
    >>> spectral_radius([[0.5, 1.0], [0.0, -0.8]])
    0.8
    """
    return float(np.max(np.abs(np.linalg.eigvals(as_square(M, "M")))))


def is_schur_stable(M: ArrayLike, *, margin: float = 0.0) -> bool:
    """True when every eigenvalue of ``M`` satisfies ``|z| < 1 - margin`` (discrete stability).

    Parameters
    ----------
    M : array_like, shape (n, n)
        Closed-loop state matrix.
    margin : float
        Required distance inside the unit circle (>= 0).

    Returns
    -------
    bool
        Stability of ``x(k+1) = M x(k)``.

    Examples
    --------
    >>> is_schur_stable([[0.99]]), is_schur_stable([[1.0]])
    (True, False)
    """
    if not (np.isfinite(margin) and 0.0 <= margin < 1.0):
        raise ValueError(f"margin: expected 0 <= margin < 1, got {margin!r}")
    return spectral_radius(M) < 1.0 - margin
