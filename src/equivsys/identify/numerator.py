"""Batch least-squares numerator with a known denominator (section II-E, eqs 2.52-2.63).

For each output l, with the shared alpha (order n) and numerator order n'::

    y'_l(k) = y_l(k) - sum_{i=1..n} alpha_i y_l(k-i)                 (2.54)
    u(k)    = [u_1(k-1) .. u_1(k-n'), .., u_m(k-1) .. u_m(k-n')]'    (2.56)
    Y'_l    = U theta_l + e_l,   theta_l = argmin |e_l|^2             (2.60-2.63, W = I)

solved for all outputs at once with ``scipy.linalg.lstsq`` (SVD), rows from
``k0 = max(n, n')`` within the window. :class:`NumeratorWindow` keeps the sliding window of
chapter VI (at least 400, at most 1000 samples).
"""

from __future__ import annotations

import warnings
from dataclasses import dataclass
from typing import NamedTuple

import numba as nb
import numpy as np
import scipy.linalg

from equivsys._codegen import fixed_size, formula
from equivsys.identify.regressor import as_real_array, positive_int

__all__ = ["estimate_numerator", "estimate_increment", "NumeratorWindow", "WindowState",
           "window_append", "NumeratorFit",
           "InsufficientExcitation", "ExcitationError"]


class InsufficientExcitation(UserWarning):
    """The numerator regression is rank deficient: the input did not excite every lag."""


class ExcitationError(ValueError):
    """The record determines no numerator: the input never varies (or is zero throughout)."""


@dataclass(frozen=True)
class NumeratorFit:
    """Diagnostics of a batch numerator fit.

    Attributes
    ----------
    beta : ndarray, shape (n_beta, r, m)
        Estimated numerator matrices.
    rank : int
        Rank of the regression matrix (full rank is ``n_beta * m``).
    rows : int
        Number of equations used.
    residual : ndarray, shape (r,)
        Sum of squared residuals per output.
    """

    beta: np.ndarray
    rank: int
    rows: int
    residual: np.ndarray


def estimate_numerator(Y, U, alpha, n_beta: int, *, full_output: bool = False):
    """Batch least-squares numerator given the shared denominator (eq 2.63).

    Parameters
    ----------
    Y : array_like, shape (N, r)
        Output record (1-d for r = 1).
    U : array_like, shape (N, m)
        Input record; ``U[k]`` is the control applied at sample k (1-d for m = 1).
    alpha : array_like, shape (n,)
        Shared denominator coefficients (thesis sign convention).
    n_beta : int
        Numerator order n', 1 <= n_beta <= n.
    full_output : bool
        Also return a :class:`NumeratorFit` with rank and residuals.

    Returns
    -------
    beta : ndarray, shape (n_beta, r, m)
        ``beta[i-1, l, j]`` multiplies ``u_j(k-i)`` in output l.
    fit : NumeratorFit
        Only when ``full_output`` is true.

    Warns
    -----
    InsufficientExcitation
        When the regression is rank deficient (the minimum-norm solution is returned).

    Examples
    --------
    >>> import numpy as np
    >>> u = np.sign(np.sin(0.3 * np.arange(300))); y = np.zeros(300)
    >>> for k in range(1, 300): y[k] = 0.9 * y[k-1] + 0.4 * u[k-1]
    >>> round(float(estimate_numerator(y, u, [0.9], 1)[0, 0, 0]), 10)
    0.4
    """
    Y = as_real_array(Y, "Y")
    U = as_real_array(U, "U")
    if Y.ndim == 1:
        Y = Y[:, None]
    if U.ndim == 1:
        U = U[:, None]
    if Y.ndim != 2 or U.ndim != 2:
        raise ValueError(f"Y, U: expected 2-d records, got shapes {Y.shape} and {U.shape}")
    if Y.shape[0] != U.shape[0]:
        raise ValueError(f"U: expected {Y.shape[0]} rows like Y, got {U.shape[0]}")
    alpha = as_real_array(alpha, "alpha")
    if alpha.ndim != 1 or alpha.size < 1:
        raise ValueError(f"alpha: expected a non-empty 1-d array, got shape {alpha.shape}")
    n = alpha.size
    n_beta = positive_int(n_beta, "n_beta", 1, n)
    N, r = Y.shape
    m = U.shape[1]
    k0 = max(n, n_beta)
    rows = N - k0
    if rows < n_beta * m:
        raise ValueError(
            f"Y: {N} samples give {max(rows, 0)} equations, fewer than the {n_beta * m} unknowns"
        )
    Yp = Y[k0:].copy()  # y'(k) = y(k) - sum alpha_i y(k-i)     (2.54)
    for i in range(1, n + 1):
        Yp -= alpha[i - 1] * Y[k0 - i: N - i]
    # regressors, input-major, lag-minor (2.56): column j*n_beta + (i-1) holds u_j(k-i)
    Phi = np.empty((rows, m * n_beta))
    for j in range(m):
        for i in range(1, n_beta + 1):
            Phi[:, j * n_beta + i - 1] = U[k0 - i: N - i, j]
    theta, res, rank, _ = scipy.linalg.lstsq(Phi, Yp, lapack_driver="gelsd")
    if rank < m * n_beta:
        warnings.warn(
            f"numerator regression has rank {rank} < {m * n_beta}: insufficient excitation",
            InsufficientExcitation,
            stacklevel=2,
        )
    beta = theta.reshape(m, n_beta, r).transpose(1, 2, 0).copy()
    if not full_output:
        return beta
    resid = np.sum((Yp - Phi @ theta) ** 2, axis=0)
    return beta, NumeratorFit(beta=beta, rank=int(rank), rows=rows, residual=resid)


class WindowState(NamedTuple):
    """Arrays of a :class:`NumeratorWindow` (its compiled state).

    Parameters
    ----------
    Y : ndarray, shape (capacity, r)
        Ring of measurements.
    U : ndarray, shape (capacity, m)
        Ring of controls.
    cnt : ndarray of int64, shape (1,)
        Samples appended so far.

    Examples
    --------
    >>> NumeratorWindow(1, 1, history=2, min_samples=3, max_samples=5).compiled_state.Y.shape
    (7, 1)
    """

    Y: np.ndarray
    U: np.ndarray
    cnt: np.ndarray




fixed_size(WindowState, "cnt")
@formula
@nb.njit(cache=True, nogil=True, inline="always")
def window_append(Y, U, cnt, y, u):
    """Store sample ``(y, u)`` in the ring (the oldest is overwritten when full)."""
    i = cnt[0] % Y.shape[0]
    for l in range(Y.shape[1]):
        Y[i, l] = y[l]
    for j in range(U.shape[1]):
        U[i, j] = u[j]
    cnt[0] += 1


@nb.njit(cache=True, nogil=True)
def _append(Y, U, cnt, y, u):
    window_append(Y, U, cnt, y, u)


class NumeratorWindow:
    """Sliding record for the batch numerator of chapter VI (eq 2.63 over a window).

    Keeps the last ``max_samples`` samples (plus the n lags the regression needs) and solves
    :func:`estimate_numerator` on demand once at least ``min_samples`` are stored.

    Parameters
    ----------
    r : int
        Number of outputs.
    m : int
        Number of inputs.
    history : int
        Lags needed before the first equation (the model order n).
    min_samples : int
        Minimum window length before a solve is allowed (chapter VI: 400, i.e. 20 s at 20 Hz).
    max_samples : int
        Maximum window length (chapter VI: 1000, i.e. 50 s).

    Examples
    --------
    >>> import numpy as np
    >>> w = NumeratorWindow(1, 1, history=1, min_samples=50, max_samples=100)
    >>> y = 0.0
    >>> for k in range(120):
    ...     u = 1.0 if (k // 10) % 2 else -1.0
    ...     w.append([y], [u]); y = 0.9 * y + 0.4 * u
    >>> w.ready, round(float(w.estimate([0.9], 1)[0, 0, 0]), 10)
    (True, 0.4)
    """

    def __init__(self, r: int, m: int, history: int, min_samples: int = 400,
                 max_samples: int = 1000):
        self.r = positive_int(r, "r")
        self.m = positive_int(m, "m")
        self.history = positive_int(history, "history")
        self.min_samples = positive_int(min_samples, "min_samples")
        self.max_samples = positive_int(max_samples, "max_samples", self.min_samples)
        cap = self.max_samples + self.history
        self._st = WindowState(np.zeros((cap, self.r)), np.zeros((cap, self.m)),
                               np.zeros(1, dtype=np.int64))
        self._cap = cap

    @property
    def _count(self) -> int:
        return int(self._st.cnt[0])

    @property
    def compiled_state(self) -> WindowState:
        """The window's arrays (shared, not copies), for compiled code."""
        return self._st

    @property
    def length(self) -> int:
        """Number of equations currently available (stored samples minus the lags)."""
        return max(0, min(self._count, self._cap) - self.history)

    @property
    def ready(self) -> bool:
        """True once at least ``min_samples`` equations are stored."""
        return self.length >= self.min_samples

    def append(self, y, u) -> None:
        """Store one sample (measurement y(k), control u(k)).

        Parameters
        ----------
        y : array_like, shape (r,)
            Measurement.
        u : array_like, shape (m,)
            Control applied at the same sample.
        """
        y = as_real_array(y, "y").reshape(-1)
        u = as_real_array(u, "u").reshape(-1)
        if y.shape != (self.r,) or u.shape != (self.m,):
            raise ValueError(f"y, u: expected shapes ({self.r},), ({self.m},)")
        st = self._st
        _append(st.Y, st.U, st.cnt, np.ascontiguousarray(y), np.ascontiguousarray(u))

    def reset(self) -> None:
        """Forget every stored sample (e.g. after a model change)."""
        self._st.cnt[0] = 0

    def records(self) -> tuple[np.ndarray, np.ndarray]:
        """The stored samples in time order, shapes (L, r) and (L, m)."""
        count = self._count
        L = min(count, self._cap)
        start = count - L
        idx = (np.arange(start, start + L)) % self._cap
        return self._st.Y[idx].copy(), self._st.U[idx].copy()

    def estimate(self, alpha, n_beta: int) -> np.ndarray:
        """Solve the batch numerator over the stored window.

        Parameters
        ----------
        alpha : array_like, shape (n,)
            Shared denominator, n <= ``history``.
        n_beta : int
            Numerator order.

        Returns
        -------
        ndarray, shape (n_beta, r, m)
            The numerator matrices.
        """
        if not self.ready:
            raise ValueError(
                f"min_samples: only {self.length} samples stored, need {self.min_samples}"
            )
        alpha = as_real_array(alpha, "alpha")
        if alpha.size > self.history:
            raise ValueError(f"alpha: order {alpha.size} exceeds the window's history "
                             f"{self.history}")
        Y, U = self.records()
        return estimate_numerator(Y, U, alpha, n_beta)


def estimate_increment(Y, U, known_alpha, p: int, n_beta: int | None = None, *,
                       alpha_fixed=None):
    """Batch least squares of the equation-error IMLMS model (eqs 2.69, 2.72).

    The record is prefiltered by the known denominator, ``w_l(k) = y_l(k) - sum_i a_i y_l(k-i)``,
    and ``w_l(k) = sum_f alpha_f w_l(k-f) + sum_i B_i[l, :] u(k-i)`` is solved by least squares
    for the incremental coefficients (shared by the outputs) and the numerator: the asymptote the
    recursive equation-error IMLMS converges to, reached in one solve. Not in the thesis (which
    adapts the denominator recursively); offered as the batch counterpart of eq 2.63.

    Parameters
    ----------
    Y : array_like, shape (N, r)
        Output record.
    U : array_like, shape (N, m)
        Input record.
    known_alpha : array_like, shape (n,)
        Known denominator.
    p : int
        Incremental order.
    n_beta : int, optional
        Numerator order (default n + p).
    alpha_fixed : array_like of shape (p,), optional
        Values for incremental coefficients that are held (NaN: estimated), e.g.
        ``[nan, -1.0]`` for the alpha_2 = -1 preset of eq 6.25.

    Returns
    -------
    alpha_inc : ndarray, shape (p,)
        Incremental denominator.
    beta : ndarray, shape (n_beta, r, m)
        Numerator over the combined denominator.

    Examples
    --------
    >>> import numpy as np
    >>> k = np.arange(400); y = np.sin(0.3 * k); u = np.zeros(400)
    >>> try:
    ...     estimate_increment(y, u + np.sign(np.sin(0.05 * k)) * 0, [0.0], 2,
    ...                        alpha_fixed=[np.nan, -1.0])
    ... except ExcitationError as exc:
    ...     print(exc)
    U: the input never changes; the numerator is not identifiable
    """
    Y = as_real_array(Y, "Y")
    U = as_real_array(U, "U")
    Y = Y[:, None] if Y.ndim == 1 else Y
    U = U[:, None] if U.ndim == 1 else U
    if Y.shape[0] != U.shape[0]:
        raise ValueError(f"U: expected {Y.shape[0]} rows like Y, got {U.shape[0]}")
    ak = as_real_array(known_alpha, "known_alpha")
    n = ak.size
    p = positive_int(p, "p")
    n_beta = n + p if n_beta is None else positive_int(n_beta, "n_beta", 1, n + p)
    fixed = np.full(p, np.nan) if alpha_fixed is None else np.asarray(alpha_fixed, float)
    if fixed.shape != (p,):
        raise ValueError(f"alpha_fixed: expected shape ({p},), got {fixed.shape}")
    if np.ptp(U, axis=0).max(initial=0.0) == 0.0:
        raise ExcitationError("U: the input never changes; the numerator is not identifiable")
    N, r = Y.shape
    m = U.shape[1]
    W = Y.copy()
    for i in range(1, n + 1):
        W[i:] -= ak[i - 1] * Y[:-i]
    k0 = n + max(p, n_beta)
    rows = N - k0
    free = np.flatnonzero(np.isnan(fixed))
    n_unk = free.size + n_beta * m * r
    if rows * r < n_unk:
        raise ValueError(f"Y: {N} samples are too few for {n_unk} unknowns")
    # stack the r outputs: shared alpha columns, per-output numerator columns
    A = np.zeros((rows * r, n_unk))
    b = np.empty(rows * r)
    for l in range(r):
        sl = slice(l * rows, (l + 1) * rows)
        target = W[k0:, l].copy()
        for f in range(1, p + 1):
            lag = W[k0 - f: N - f, l]
            if np.isnan(fixed[f - 1]):
                A[sl, int(np.flatnonzero(free == f - 1)[0])] = lag
            else:
                target -= fixed[f - 1] * lag
        for i in range(1, n_beta + 1):
            for j in range(m):
                col = free.size + ((i - 1) * r + l) * m + j
                A[sl, col] = U[k0 - i: N - i, j]
        b[sl] = target
    theta = scipy.linalg.lstsq(A, b, lapack_driver="gelsd")[0]
    alpha = fixed.copy()
    alpha[free] = theta[: free.size]
    beta = theta[free.size:].reshape(n_beta, r, m)
    return alpha, beta
