"""Argument checking shared by the design modules (chapter V).

Every helper raises ``TypeError`` for values that are not real numeric arrays and ``ValueError``
for wrong shapes, non-finite entries or out-of-range weights; the message names the argument.
"""

from __future__ import annotations

import numbers

import numpy as np

__all__ = [
    "as_matrix",
    "as_square",
    "as_vector",
    "as_weight",
    "as_positive",
    "as_indices",
    "as_output",
    "system_matrices",
]


def _real_array(value, name: str) -> np.ndarray:
    if isinstance(value, str | bytes):
        raise TypeError(f"{name}: expected a real numeric array, got a string")
    try:
        arr = np.array(value, copy=True)
    except (TypeError, ValueError) as exc:  # ragged nesting
        raise ValueError(f"{name}: expected a rectangular numeric array ({exc})") from exc
    if arr.dtype == object or arr.dtype.kind not in "biuf":
        if arr.dtype.kind == "c":
            raise TypeError(f"{name}: expected real entries, got complex")
        raise TypeError(f"{name}: expected a real numeric array, got dtype {arr.dtype}")
    arr = arr.astype(float)
    if not np.all(np.isfinite(arr)):
        raise ValueError(f"{name}: entries must be finite (found NaN or inf)")
    return arr


def as_matrix(value, name: str, shape: tuple[int | None, int | None] | None = None) -> np.ndarray:
    """Return ``value`` as a finite 2-d float array, checking ``shape`` (None = any size)."""
    arr = _real_array(value, name)
    if arr.ndim != 2:
        raise ValueError(f"{name}: expected a 2-d matrix, got shape {arr.shape}")
    if arr.shape[0] < 1 or arr.shape[1] < 1:
        raise ValueError(f"{name}: expected a non-empty matrix, got shape {arr.shape}")
    if shape is not None:
        for axis, want in enumerate(shape):
            if want is not None and arr.shape[axis] != want:
                expected = tuple("any" if s is None else s for s in shape)
                raise ValueError(f"{name}: expected shape {expected}, got {arr.shape}")
    return arr


def as_square(value, name: str, n: int | None = None) -> np.ndarray:
    """Return a finite square (n, n) float matrix."""
    arr = as_matrix(value, name)
    if arr.shape[0] != arr.shape[1]:
        raise ValueError(f"{name}: expected a square matrix, got shape {arr.shape}")
    if n is not None and arr.shape[0] != n:
        raise ValueError(f"{name}: expected shape ({n}, {n}), got {arr.shape}")
    return arr


def as_vector(value, name: str, size: int) -> np.ndarray:
    """Return a finite float vector of length ``size`` (a scalar is accepted when size == 1)."""
    arr = _real_array(value, name)
    if arr.ndim == 0 and size == 1:
        return arr.reshape(1)
    if arr.ndim != 1 or arr.shape[0] != size:
        raise ValueError(f"{name}: expected shape ({size},), got {arr.shape}")
    return arr


def as_positive(value, name: str) -> float:
    """Return a finite real number > 0."""
    if isinstance(value, bool) or not isinstance(value, numbers.Real):
        if isinstance(value, np.ndarray) and value.shape == () and value.dtype.kind in "iuf":
            value = value.item()
        else:
            raise TypeError(f"{name}: expected a positive real number, got {type(value).__name__}")
    value = float(value)
    if not np.isfinite(value) or value <= 0.0:
        raise ValueError(f"{name}: expected a finite number > 0, got {value!r}")
    return value


def as_weight(value, name: str, size: int, *, definite: bool) -> np.ndarray:
    """Return a symmetric (size, size) weight; a scalar means ``value * I``.

    ``definite=True`` requires positive definiteness, otherwise positive semi-definiteness
    (eigenvalues >= -1e-12 times the largest magnitude).
    """
    arr = _real_array(value, name)
    if arr.ndim == 0:
        arr = arr * np.eye(size)
    elif arr.ndim == 1 and arr.shape == (1,) and size == 1:
        arr = arr.reshape(1, 1)
    if arr.shape != (size, size):
        raise ValueError(f"{name}: expected a scalar or a ({size}, {size}) matrix, got {arr.shape}")
    scale = max(1.0, float(np.max(np.abs(arr))))
    if not np.allclose(arr, arr.T, rtol=0.0, atol=1e-12 * scale):
        raise ValueError(f"{name}: expected a symmetric matrix")
    arr = 0.5 * (arr + arr.T)
    ev = np.linalg.eigvalsh(arr)
    if definite and ev[0] <= 0.0:
        raise ValueError(
            f"{name}: expected a positive definite matrix (min eigenvalue {ev[0]:.3g})"
        )
    if not definite and ev[0] < -1e-12 * scale:
        raise ValueError(
            f"{name}: expected a positive semi-definite matrix (min eigenvalue {ev[0]:.3g})"
        )
    return arr


def as_indices(value, name: str, n: int) -> np.ndarray:
    """Return sorted unique 0-based state indices in ``range(n)`` (empty when ``value`` is None)."""
    if value is None:
        return np.zeros(0, dtype=int)
    try:
        items = list(value)
    except TypeError as exc:
        raise TypeError(f"{name}: expected a sequence of state indices") from exc
    out = []
    for i in items:
        if isinstance(i, bool) or not isinstance(i, numbers.Integral):
            raise TypeError(f"{name}: expected integer state indices, got {i!r}")
        if not 0 <= int(i) < n:
            raise ValueError(f"{name}: state index {int(i)} is outside 0..{n - 1}")
        out.append(int(i))
    if len(set(out)) != len(out):
        raise ValueError(f"{name}: state indices must not repeat, got {out}")
    return np.array(sorted(out), dtype=int)


def as_output(H, n: int | None = None, name: str = "H") -> np.ndarray:
    """Return an output matrix (r, n); a length-n vector is one output row."""
    Hm = _real_array(H, name)
    if Hm.ndim == 1 and (n is None or Hm.shape[0] == n):
        Hm = Hm.reshape(1, -1)
    return as_matrix(Hm, name, (None, n))


def system_matrices(Phi, Gamma, H) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Check a discrete model ``(Phi, Gamma, H)`` and return float copies.

    ``Gamma`` may be given as a length-n vector (one input), ``H`` as a length-n vector
    (one output).
    """
    Phi = as_square(Phi, "Phi")
    n = Phi.shape[0]
    G = _real_array(Gamma, "Gamma")
    if G.ndim == 1 and G.shape[0] == n:
        G = G.reshape(n, 1)
    G = as_matrix(G, "Gamma", (n, None))
    return Phi, G, as_output(H, n)
