"""Real modal (block-diagonal) coordinates of a realization.

The observer canonical form of chapter IV (section IV-B) is badly conditioned for orders
above about 4, and the Riccati equations of the design then fail their residual checks. The
transfer function does not depend on the coordinates, so the compensator is designed on a
block-diagonal similarity transform ``A' = V^-1 A V``, ``B' = V^-1 B``, ``H' = H V``:

* distinct eigenvalues: ``V`` holds the real eigenvectors (``scipy.linalg.cdf2rdf``), one 1x1
  block per real pole and one 2x2 block ``[[sigma, omega], [-omega, sigma]]`` per complex pair;
* a cluster of (nearly) repeated eigenvalues -- the rigid body's double pole at z = 1 above
  all, which an identified or rounded model gives as a pair ``1 +/- 1e-6 j`` -- has nearly
  parallel eigenvectors, and its eigenvector block would make the mode look uncontrollable to
  the PBH test. Such a cluster gets an orthonormal basis of its invariant subspace instead
  (the leading columns of a real Schur form ordered to put the cluster first), so its block
  is the upper-triangular (Jordan-like) Schur block.
"""

from __future__ import annotations

import numpy as np
import scipy.linalg
from numpy.typing import ArrayLike

__all__ = ["modal_coordinates", "eigenvalue_clusters"]


def eigenvalue_clusters(w: ArrayLike, tol: float = 1e-3) -> list[list[int]]:
    """Group eigenvalues that are (nearly) repeated; groups are closed under conjugation.

    Two eigenvalues are in one group when they are closer than ``tol * max(1, |w_i|)``
    (transitively); a complex eigenvalue is always in the group of its conjugate.

    Parameters
    ----------
    w : array_like of complex, shape (n,)
        Eigenvalues of a real matrix.
    tol : float
        Relative distance below which two eigenvalues count as repeated.

    Returns
    -------
    list of list of int
        Indices into ``w``, one list per group, in order of their first member.

    Examples
    --------
    >>> eigenvalue_clusters([1 + 2e-6j, 1 - 2e-6j, 0.5, 0.9 + 0.1j, 0.9 - 0.1j])
    [[0, 1], [2], [3, 4]]
    >>> eigenvalue_clusters([1.0, 1.0 + 1e-5, 0.5])
    [[0, 1], [2]]
    """
    w = np.asarray(w, dtype=complex).ravel()
    if not tol >= 0.0:
        raise ValueError(f"tol: expected a non-negative number, got {tol!r}")
    parent = list(range(w.size))

    def find(i: int) -> int:
        while parent[i] != i:
            parent[i] = parent[parent[i]]
            i = parent[i]
        return i

    for i in range(w.size):
        scale = tol * max(1.0, abs(w[i]))
        for j in range(i + 1, w.size):
            if abs(w[i] - w[j]) <= scale:
                parent[find(j)] = find(i)
        if w[i].imag != 0.0:
            j = int(np.argmin(np.abs(w - np.conj(w[i]))))
            parent[find(j)] = find(i)
    groups: dict[int, list[int]] = {}
    for i in range(w.size):
        groups.setdefault(find(i), []).append(i)
    return sorted(groups.values(), key=lambda g: g[0])


def _invariant_basis(A: np.ndarray, w: np.ndarray, group: list[int]) -> np.ndarray | None:
    """Orthonormal basis of the invariant subspace of ``w[group]`` (ordered real Schur)."""
    members, others = w[group], np.delete(w, group)

    def first(re: float, im: float) -> bool:
        x = complex(re, im)
        d_out = np.min(np.abs(others - x)) if others.size else np.inf
        return bool(np.min(np.abs(members - x)) < d_out)

    try:
        _, Z, sdim = scipy.linalg.schur(A, output="real", sort=first)
    except (ValueError, np.linalg.LinAlgError):
        return None
    return Z[:, :sdim] if sdim == len(group) else None


def _real_eigenbasis(w: np.ndarray, V: np.ndarray) -> np.ndarray:
    """Real basis of one real eigenvalue or one conjugate pair (the ``cdf2rdf`` convention)."""
    if w.size == 1:
        return np.real(V)
    v = V[:, int(np.argmax(w.imag))]  # the eigenvalue with positive imaginary part
    return np.column_stack([v.real, v.imag])


def modal_coordinates(A: ArrayLike, B: ArrayLike, H: ArrayLike, cond_max: float = 1e8,
                      cluster_tol: float = 1e-3
                      ) -> tuple[np.ndarray, np.ndarray, np.ndarray, bool]:
    """A similarity transform of a realization to real modal (block-diagonal) form.

    Distinct eigenvalues get real eigenvector coordinates (1x1 and 2x2 modal blocks); a group
    of nearly repeated eigenvalues (see :func:`eigenvalue_clusters`) gets an orthonormal basis
    of its invariant subspace, so that a double pole at z = 1 stays one controllable
    Jordan-like block. When the combined transform is worse conditioned than ``cond_max``, the
    given form is returned unchanged.

    Parameters
    ----------
    A : array_like, shape (n, n)
        Dynamics.
    B : array_like, shape (n, m)
        Input matrix.
    H : array_like, shape (r, n)
        Output matrix.
    cond_max : float
        Largest acceptable condition number of the transform ``V``.
    cluster_tol : float
        Relative distance below which eigenvalues count as repeated (see
        :func:`eigenvalue_clusters`).

    Returns
    -------
    A, B, H : ndarray
        The transformed (or unchanged) matrices.
    transformed : bool
        Whether the modal form was used.

    Examples
    --------
    >>> A2, B2, H2, done = modal_coordinates([[1.2, 1.0], [-0.35, 0.0]], [[1.0], [0.0]],
    ...                                      [[1.0, 0.0]])
    >>> done, sorted(np.round(np.diag(A2), 6).tolist())
    (True, [0.5, 0.7])

    A double integrator in companion form keeps its Jordan block:

    >>> A2, B2, H2, done = modal_coordinates([[2.0, 1.0], [-1.0, 0.0]], [[1.0], [1.0]],
    ...                                      [[1.0, 0.0]])
    >>> done, np.round(np.linalg.eigvals(A2).real, 6).tolist()
    (True, [1.0, 1.0])
    """
    A = np.asarray(A, dtype=float)
    B = np.asarray(B, dtype=float)
    H = np.asarray(H, dtype=float)
    w, V = np.linalg.eig(A)
    if not np.all(np.isfinite(V)):
        return A, B, H, False
    groups = eigenvalue_clusters(w, cluster_tol)
    # a group of two is a conjugate pair unless its members are within the tolerance
    repeated = [g for g in groups if len(g) > 2 or (
        len(g) == 2 and abs(w[g[0]] - w[g[1]]) <= cluster_tol * max(1.0, abs(w[g[0]])))]
    if not repeated:
        if np.linalg.cond(V) > cond_max:
            return A, B, H, False
        wr, Vr = scipy.linalg.cdf2rdf(w, V)
    else:
        cols = []
        for g in groups:
            if g in repeated:
                basis = _invariant_basis(A, w, g)
                if basis is None:
                    return A, B, H, False
            else:
                basis = _real_eigenbasis(w[g], V[:, g])
            cols.append(basis)
        Vr = np.hstack(cols)
    if np.linalg.cond(Vr) > cond_max:
        return A, B, H, False
    Vi = np.linalg.inv(Vr)
    return Vi @ A @ Vr, Vi @ B, H @ Vr, True
