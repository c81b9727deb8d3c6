"""Batch least-squares fit of the shared-denominator ARMA model (equation error, eqs 2.25-2.30).

The recursive identifiers of chapter II minimize the equation error of eq 2.30 sample by
sample; :func:`fit_arx` solves the same criterion over a whole record at once -- what the
thesis's LMS and an RLS with lambda = 1 tend to (sections II-B, II-C). For every output l and
every sample k whose regressors are all inside the record (``k >= max(n, delay + n_beta - 1)``)::

    y_l(k) = sum_i alpha_i y_l(k-i) + sum_j D[l, j] u_j(k)
             + sum_i sum_j beta[i-1, l, j] u_j(k - delay - i + 1) + e_l(k)

with one denominator shared by all outputs (eq 2.28), so the r outputs' equations are stacked
into one least-squares problem: ``theta = [alpha (n); per output l: D[l, :] (m, if direct),
beta[0, l, :], ..., beta[n_beta-1, l, :]]``. It is solved by ``numpy.linalg.lstsq`` (SVD)
after scaling each column to unit norm, never through the normal equations.

Under white output noise this equation-error estimate is biased (the regressors hold the
noisy outputs): see ``docs/identification.md``, "Your own data".
"""

from __future__ import annotations

import warnings

import numpy as np

from equivsys.identify.numerator import ExcitationError, InsufficientExcitation
from equivsys.identify.regressor import as_real_array, positive_int
from equivsys.models import ArmaModel

__all__ = ["fit_arx"]


def as_record(Y, U) -> tuple[np.ndarray, np.ndarray]:
    """``(Y, U)`` as float arrays of shapes (N, r) and (N, m) (1-d for one channel)."""
    Y = as_real_array(Y, "Y")
    U = as_real_array(U, "U")
    if Y.ndim == 1:
        Y = Y.reshape(-1, 1)
    if U.ndim == 1:
        U = U.reshape(-1, 1)
    if Y.ndim != 2 or Y.shape[1] < 1:
        raise ValueError(f"Y: expected shape (N, r) or (N,), got {Y.shape}")
    if U.ndim != 2 or U.shape[1] < 1:
        raise ValueError(f"U: expected shape (N, m) or (N,), got {U.shape}")
    if Y.shape[0] != U.shape[0]:
        raise ValueError(f"U: expected {Y.shape[0]} rows like Y, got {U.shape[0]}")
    return np.ascontiguousarray(Y), np.ascontiguousarray(U)


def fit_arx(Y, U, n: int, *, n_beta: int | None = None, direct: bool = False,
            delay: int = 1, dt: float | None = None) -> ArmaModel:
    """Least-squares ARMA model with one shared denominator (the equation-error optimum).

    Parameters
    ----------
    Y : array_like, shape (N, r)
        Measured outputs (1-d for one output).
    U : array_like, shape (N, m)
        Inputs, ``U[k]`` applied from sample k (1-d for one input).
    n : int
        Denominator order, >= 1.
    n_beta : int, optional
        Number of delayed numerator matrices, 1 <= n_beta <= n (default n).
    direct : bool
        Also fit a direct (lag-0) term ``D``: ``y(k)`` then depends on ``u(k)``.
    delay : int
        Delay of the first numerator matrix in samples, >= 1 (default 1, eq 2.25).
    dt : float, optional
        Sample period in seconds, carried into the model.

    Returns
    -------
    ArmaModel
        ``alpha`` (n,), ``beta`` (n_beta, r, m), ``direct`` (r, m) when asked for, ``delay``.

    Raises
    ------
    ValueError, TypeError
        Bad orders or record shapes, non-finite data, or fewer equations than parameters; the
        message names the argument.
    ExcitationError
        The input is zero on every equation's regressors (an all-zero record included): no
        numerator is determined.

    Warns
    -----
    InsufficientExcitation
        The regression is rank deficient: the input does not excite every lag (a constant
        input determines only the sum of the numerator matrices) or the order exceeds the
        system's. The message gives the rank and the condition number of the column-scaled
        regression; the minimum-norm solution is returned.

    Examples
    --------
    >>> import numpy as np
    >>> rng = np.random.default_rng(0)
    >>> u = rng.standard_normal(300); y = np.zeros(300)
    >>> for k in range(1, 300): y[k] = 0.9 * y[k-1] + 0.4 * u[k-1]
    >>> m = fit_arx(y, u, 1, dt=0.2)
    >>> round(float(m.alpha[0]), 9), round(float(m.beta[0, 0, 0]), 9), m.dt
    (0.9, 0.4, 0.2)
    """
    n = positive_int(n, "n")
    n_beta = n if n_beta is None else positive_int(n_beta, "n_beta", 1, n)
    delay = positive_int(delay, "delay")
    if not isinstance(direct, bool | np.bool_):
        raise TypeError(f"direct: expected True or False, got {direct!r}")
    if dt is not None and not (isinstance(dt, int | float) and np.isfinite(dt) and dt > 0):
        raise ValueError(f"dt: expected a positive sample period in seconds, got {dt!r}")
    Y, U = as_record(Y, U)
    N, r = Y.shape
    m = U.shape[1]
    k0 = max(n, delay + n_beta - 1)
    rows = N - k0
    q = (n_beta + (1 if direct else 0)) * m
    n_par = n + r * q
    if rows * r < n_par:
        raise ValueError(f"Y: {N} samples give {max(rows, 0) * r} equations for {n_par} "
                         "parameters; give a longer record or lower orders")
    blocks = [U[k0:N]] if direct else []
    for i in range(n_beta):
        lag = delay + i
        blocks.append(U[k0 - lag:N - lag])
    Phi_u = np.hstack(blocks)
    if not np.any(Phi_u):
        raise ExcitationError(f"U: the input is zero on all {rows} equations of the record "
                              "(samples after the first lags); no numerator is identifiable")
    A = np.zeros((r * rows, n_par))
    b = np.empty(r * rows)
    for l in range(r):
        sl = slice(l * rows, (l + 1) * rows)
        for i in range(1, n + 1):
            A[sl, i - 1] = Y[k0 - i:N - i, l]
        A[sl, n + l * q:n + (l + 1) * q] = Phi_u
        b[sl] = Y[k0:, l]
    scale = np.linalg.norm(A, axis=0)
    scale[scale == 0.0] = 1.0
    theta, _, rank, sv = np.linalg.lstsq(A / scale, b, rcond=None)
    theta = theta / scale
    if rank < n_par:
        cond = sv[0] / sv[-1] if sv[-1] > 0 else np.inf
        warnings.warn(
            f"U: the regression is rank deficient (rank {rank} of {n_par} parameters, "
            f"condition number {cond:.3g}): the input does not excite every lag (a constant "
            "input determines only the sum of the numerator matrices) or the order exceeds "
            "the system's; the minimum-norm solution is returned",
            InsufficientExcitation, stacklevel=2)
    numer = theta[n:].reshape(r, q)
    D = numer[:, :m] if direct else None
    B = numer[:, (m if direct else 0):].reshape(r, n_beta, m).transpose(1, 0, 2)
    return ArmaModel(theta[:n], B, dt=dt, direct=D, delay=delay)
