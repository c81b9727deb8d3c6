"""Design checks: stabilizability/detectability, per-mode controllability, closed-loop stability.

Implements the checks that thesis sections V-B, V-C and VI-C and chapter V's stability check require
around the compensator design, for the design code and for the supervisor (which calls these
rather than rewriting them):

* PBH (Popov-Belevitch-Hautus) rank test with a tolerance: a mode ``lambda`` of ``Phi`` is
  uncontrollable through ``Gamma`` when ``sigma_min([lambda I - Phi, Gamma]) <= tol * scale``
  with ``scale = max(1, ||[Phi, Gamma]||_2)``. ``(Phi, Gamma)`` is *stabilizable* when no mode
  with ``|lambda| >= 1 - margin`` is uncontrollable; ``(Phi, H)`` is *detectable* when
  ``(Phi', H')`` is stabilizable (existence conditions of the DAREs 5.8 and 5.14).
* Per-mode-block controllability (section VI-C): for each block of a
  block-diagonal model the thesis's measure ``max |Gamma_i|`` and the PBH distance
  ``min over the block's eigenvalues of sigma_min([lambda I - Phi_i, Gamma_i])``; a block whose
  measure is below a threshold (default 1e-4, normalized units) is classified uncontrollable.
* Closed-loop stability of the compensator with the design model or another plant:
  ``x(k+1) = Phi_p x + Gamma_p u``, ``u = -C xh``, ``xh(k+1) = Phi xh + Gamma u + K (H_p x - H xh)``
  (eqs 6.6/6.7), i.e. the matrix ``[[Phi_p, -Gamma_p C], [K H_p, Phi - Gamma C - K H]]``.

The closed-loop functions live in :mod:`equivsys.design.stability` and the exceptions
(:class:`DesignError`, a ``ValueError``, and its subclasses) in :mod:`equivsys.design.errors`;
both are re-exported here so that callers need only this module.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike

from equivsys.design._validate import as_matrix, as_square, system_matrices
from equivsys.design.errors import (
    DesignError,
    RiccatiError,
    SetpointError,
    UncontrollableModeError,
    UndetectableModeError,
)
from equivsys.design.stability import closed_loop_matrix, is_schur_stable, spectral_radius

__all__ = [
    "DesignError",
    "UncontrollableModeError",
    "UndetectableModeError",
    "RiccatiError",
    "SetpointError",
    "pbh_measure",
    "uncontrollable_modes",
    "unobservable_modes",
    "is_stabilizable",
    "is_detectable",
    "ModeControllability",
    "mode_controllability",
    "uncontrollable_blocks",
    "closed_loop_matrix",
    "spectral_radius",
    "is_schur_stable",
]

#: Default relative tolerance of the PBH rank test.
PBH_TOL = 1e-7
#: Default margin inside the unit circle within which a mode counts as "not stable".
UNIT_MARGIN = 1e-9
#: Default control-influence threshold of section VI-C (normalized units).
CTRL_THRESHOLD = 1e-4


def _fmt(ev) -> str:
    return ", ".join(f"{complex(z).real:.6g}{complex(z).imag:+.6g}j" for z in np.atleast_1d(ev))


def pbh_measure(Phi: ArrayLike, Gamma: ArrayLike, eigenvalue: complex) -> float:
    """Smallest singular value of the PBH matrix ``[lambda I - Phi, Gamma]``.

    Parameters
    ----------
    Phi : array_like, shape (n, n)
        Discrete dynamics matrix.
    Gamma : array_like, shape (n, m)
        Input (or, transposed, output) matrix.
    eigenvalue : complex
        The mode ``lambda`` to test (normally an eigenvalue of ``Phi``).

    Returns
    -------
    float
        ``sigma_min([lambda I - Phi, Gamma])`` (absolute, same units as ``Gamma``); zero when the
        mode is exactly uncontrollable.

    Examples
    --------
    >>> pbh_measure([[0.5, 0.0], [0.0, 0.9]], [[1.0], [0.0]], 0.9)
    0.0
    """
    Phi = as_square(Phi, "Phi")
    Gamma = as_matrix(Gamma, "Gamma", (Phi.shape[0], None))
    n = Phi.shape[0]
    M = np.hstack([complex(eigenvalue) * np.eye(n) - Phi, Gamma])
    return float(np.linalg.svd(M, compute_uv=False)[-1])


def uncontrollable_modes(
    Phi: ArrayLike, Gamma: ArrayLike, *, tol: float = PBH_TOL, only_unstable: bool = True,
    margin: float = UNIT_MARGIN,
) -> np.ndarray:
    """Eigenvalues of ``Phi`` that fail the PBH controllability test.

    Parameters
    ----------
    Phi : array_like, shape (n, n)
        Discrete dynamics matrix.
    Gamma : array_like, shape (n, m)
        Input matrix.
    tol : float
        Relative tolerance: a mode is uncontrollable when its PBH measure is at most
        ``tol * max(1, ||[Phi, Gamma]||_2)``.
    only_unstable : bool
        Test only modes with ``|lambda| >= 1 - margin`` (the stabilizability test); False tests all.
    margin : float
        Distance inside the unit circle still counted as not stable.

    Returns
    -------
    ndarray, complex, shape (k,)
        The failing eigenvalues (empty when none).

    Examples
    --------
    >>> uncontrollable_modes([[1.0, 0.0], [0.0, 0.5]], [[0.0], [1.0]])
    array([1.+0.j])
    """
    Phi = as_square(Phi, "Phi")
    Gamma = as_matrix(Gamma, "Gamma", (Phi.shape[0], None))
    scale = max(1.0, float(np.linalg.norm(np.hstack([Phi, Gamma]), 2)))
    out = []
    for lam in np.linalg.eigvals(Phi):
        if only_unstable and abs(lam) < 1.0 - margin:
            continue
        if pbh_measure(Phi, Gamma, lam) <= tol * scale:
            out.append(lam)
    return np.array(out, dtype=complex)


def unobservable_modes(
    Phi: ArrayLike, H: ArrayLike, *, tol: float = PBH_TOL, only_unstable: bool = True,
    margin: float = UNIT_MARGIN,
) -> np.ndarray:
    """Eigenvalues of ``Phi`` that fail the PBH observability test (dual of the above).

    Parameters
    ----------
    Phi : array_like, shape (n, n)
        Discrete dynamics matrix.
    H : array_like, shape (r, n)
        Output matrix (or a square root of a state weight).
    tol : float
        Relative PBH tolerance, as in :func:`uncontrollable_modes`.
    only_unstable : bool
        Test only modes with ``|lambda| >= 1 - margin`` (the detectability test).
    margin : float
        Distance inside the unit circle still counted as not stable.

    Returns
    -------
    ndarray, complex, shape (k,)
        The failing eigenvalues.

    Examples
    --------
    >>> unobservable_modes([[1.0, 0.0], [0.0, 0.5]], [[0.0, 1.0]])
    array([1.+0.j])
    """
    Phi = as_square(Phi, "Phi")
    H = as_matrix(H, "H", (None, Phi.shape[0]))
    return uncontrollable_modes(Phi.T, H.T, tol=tol, only_unstable=only_unstable, margin=margin)


def is_stabilizable(Phi: ArrayLike, Gamma: ArrayLike, *, tol: float = PBH_TOL,
                    margin: float = UNIT_MARGIN) -> bool:
    """True when every mode with ``|lambda| >= 1 - margin`` passes the PBH test.

    Parameters
    ----------
    Phi : array_like, shape (n, n)
        Discrete dynamics matrix.
    Gamma : array_like, shape (n, m)
        Input matrix.
    tol : float
        Relative PBH tolerance.
    margin : float
        Distance inside the unit circle still counted as not stable.

    Returns
    -------
    bool
        Stabilizability of ``(Phi, Gamma)``.

    Examples
    --------
    >>> is_stabilizable([[1.1, 0.0], [0.0, 0.5]], [[1.0], [0.0]])
    True
    """
    return uncontrollable_modes(Phi, Gamma, tol=tol, margin=margin).size == 0


def is_detectable(Phi: ArrayLike, H: ArrayLike, *, tol: float = PBH_TOL,
                  margin: float = UNIT_MARGIN) -> bool:
    """True when ``(Phi, H)`` is detectable (PBH with a tolerance).

    Parameters
    ----------
    Phi : array_like, shape (n, n)
        Discrete dynamics matrix.
    H : array_like, shape (r, n)
        Output matrix.
    tol : float
        Relative PBH tolerance.
    margin : float
        Distance inside the unit circle still counted as not stable.

    Returns
    -------
    bool
        Detectability of ``(Phi, H)``.

    Examples
    --------
    >>> is_detectable([[1.1, 0.0], [0.0, 0.5]], [[0.0, 1.0]])
    False
    """
    return unobservable_modes(Phi, H, tol=tol, margin=margin).size == 0


@dataclass(frozen=True)
class ModeControllability:
    """Controllability measures of one mode block (section VI-C).

    Parameters
    ----------
    states : tuple of int
        0-based state indices of the block.
    eigenvalues : ndarray, complex
        Eigenvalues of the block's dynamics matrix.
    max_gamma : float
        ``max |Gamma_i|`` over the block's rows of Gamma: the thesis's "control influence terms"
        (meaningful in modal coordinates, normalized units).
    pbh : float
        ``min over the block's eigenvalues of sigma_min([lambda I - Phi_i, Gamma_i])``: a
        coordinate-independent version of the same test (zero for an exactly uncontrollable mode).

    Examples
    --------
    >>> res = mode_controllability([[0.9, 0.0], [0.0, 0.5]], [[1.0], [0.0]], blocks=[[0], [1]])
    >>> res[1].states, res[1].max_gamma, res[1].pbh
    ((1,), 0.0, 0.0)
    """

    states: tuple
    eigenvalues: np.ndarray
    max_gamma: float
    pbh: float


def _blocks(blocks, n: int) -> list[tuple[int, ...]]:
    out = []
    seen: set[int] = set()
    for b in blocks:
        idx = (int(b),) if isinstance(b, int | np.integer) else tuple(int(i) for i in b)
        if not idx:
            raise ValueError("blocks: a block must hold at least one state index")
        for i in idx:
            if not 0 <= i < n:
                raise ValueError(f"blocks: state index {i} is outside 0..{n - 1}")
            if i in seen:
                raise ValueError(f"blocks: state index {i} appears in two blocks")
            seen.add(i)
        out.append(idx)
    return out


def mode_controllability(
    Phi: ArrayLike, Gamma: ArrayLike, blocks: Sequence[Sequence[int]] | None = None
) -> list[ModeControllability]:
    """Per-mode-block controllability measures (section VI-C).

    Parameters
    ----------
    Phi : array_like, shape (n, n)
        Discrete dynamics matrix, block diagonal over ``blocks`` (off-block coupling is ignored).
    Gamma : array_like, shape (n, m)
        Input matrix.
    blocks : sequence of sequences of int, optional
        0-based state indices of each mode block (e.g. ``[[0, 1], [2, 3]]``). Default (None):
        every eigenvalue of the full ``Phi`` (a conjugate pair once) is its own entry, with
        ``pbh`` computed on the full model and ``max_gamma`` the largest modulus in its modal
        input row ``(V^-1 Gamma)_i`` (unit-norm right eigenvectors ``V``).

    Returns
    -------
    list of ModeControllability
        One entry per block, in the order given.

    Examples
    --------
    >>> Phi = [[0.9, 0.0, 0.0], [0.0, 0.99, 0.1], [0.0, -0.1, 0.99]]
    >>> res = mode_controllability(Phi, [[1.0], [1e-6], [0.0]], blocks=[[0], [1, 2]])
    >>> [r.max_gamma < 1e-4 for r in res]
    [False, True]
    """
    Phi, Gamma, _ = system_matrices(Phi, Gamma, np.zeros((1, np.shape(Phi)[0])))
    n = Phi.shape[0]
    out: list[ModeControllability] = []
    if blocks is None:
        lam, V = np.linalg.eig(Phi)
        if np.linalg.cond(V) > 1e12:
            raise DesignError("Phi: eigenvectors are (nearly) defective; pass explicit blocks")
        modal = np.linalg.solve(V, Gamma.astype(complex))
        for i, z in enumerate(lam):
            if z.imag < 0 and np.any(np.isclose(lam, np.conj(z), rtol=0, atol=1e-12)):
                continue
            out.append(
                ModeControllability(
                    states=(i,),
                    eigenvalues=np.array([z]),
                    max_gamma=float(np.max(np.abs(modal[i]))),
                    pbh=pbh_measure(Phi, Gamma, z),
                )
            )
        return out
    for idx in _blocks(blocks, n):
        sl = np.array(idx)
        Pb, Gb = Phi[np.ix_(sl, sl)], Gamma[sl]
        ev = np.linalg.eigvals(Pb)
        out.append(
            ModeControllability(
                states=idx,
                eigenvalues=ev.astype(complex),
                max_gamma=float(np.max(np.abs(Gb))),
                pbh=min(pbh_measure(Pb, Gb, z) for z in ev),
            )
        )
    return out


def uncontrollable_blocks(
    Phi: ArrayLike,
    Gamma: ArrayLike,
    blocks: Sequence[Sequence[int]],
    *,
    threshold: float = CTRL_THRESHOLD,
    measure: str = "pbh",
) -> list[int]:
    """Indices of the mode blocks classified uncontrollable (measure below ``threshold``).

    Parameters
    ----------
    Phi : array_like, shape (n, n)
        Block-diagonal discrete dynamics matrix.
    Gamma : array_like, shape (n, m)
        Input matrix.
    blocks : sequence of sequences of int
        0-based state indices of each block.
    threshold : float
        Classification threshold (default 1e-4: the thesis's control-influence level, VI-C).
    measure : {"pbh", "max-gamma"}
        ``"pbh"`` (default, coordinate independent) or the thesis's ``max |Gamma_i|``.

    Returns
    -------
    list of int
        Positions in ``blocks`` of the uncontrollable blocks (candidates for sensor noise).

    Examples
    --------
    >>> Phi = [[0.9, 0.0, 0.0], [0.0, 0.99, 0.1], [0.0, -0.1, 0.99]]
    >>> uncontrollable_blocks(Phi, [[1.0], [1e-6], [0.0]], [[0], [1, 2]])
    [1]
    """
    if measure not in ("pbh", "max-gamma"):
        raise ValueError(f"measure: expected 'pbh' or 'max-gamma', got {measure!r}")
    if not (np.isfinite(threshold) and threshold > 0):
        raise ValueError(f"threshold: expected a finite number > 0, got {threshold!r}")
    res = mode_controllability(Phi, Gamma, blocks)
    key = "pbh" if measure == "pbh" else "max_gamma"
    return [i for i, r in enumerate(res) if getattr(r, key) < threshold]
