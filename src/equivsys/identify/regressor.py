"""Regressor histories, scaling and input validation shared by the recursive identifiers.

Implements the conventions of chapter II and of the Appendix II listings:

* the output store ``XS`` (lags x outputs) holds measured outputs (``"equation-error"``,
  series-parallel, as in eqs 2.1/2.2 and the LMS listing) or the filter's own predictions
  (``"output-error"``, parallel, as in the IMLMS listing);
* the input store ``US`` (lags x inputs) holds past inputs;
* scaling by ``y_scale`` (YNORM) and ``u_scale`` (UNORM): ``normalization="consistent"``
  scales the target and the regressors (physical alphas unchanged, ``beta = beta_int *
  y_scale / u_scale``), ``"listing"`` scales only the regressors as Appendix II does (the
  error stays in raw units, ``alpha = ALPHA / YNORM``, ``beta = BETA / UNORM``).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

__all__ = ["History", "RecursiveFilter"]

REGRESSORS = ("equation-error", "output-error")
NORMALIZATIONS = ("consistent", "listing")


@dataclass(frozen=True)
class History:
    """Trajectory of a recursive identifier over a record of N samples.

    Attributes
    ----------
    alpha : ndarray, shape (N, n) or (N, p)
        Denominator estimates after each sample (IMLMS: the incremental coefficients).
    beta : ndarray, shape (N, n_beta, r, m)
        Numerator estimates after each sample, physical units.
    y_pred : ndarray, shape (N, r)
        One-step prediction of each measurement from past data (before the update).
    error : ndarray, shape (N, r)
        ``y - y_pred``.
    updates : int
        Number of samples whose weights were updated (IMLMS guards can skip some).
    """

    alpha: np.ndarray
    beta: np.ndarray
    y_pred: np.ndarray
    error: np.ndarray
    updates: int


def as_real_array(value, name: str) -> np.ndarray:
    """``value`` as a float64 array, rejecting complex, non-numeric and non-finite data."""
    if np.iscomplexobj(value):
        raise TypeError(f"{name}: expected real numbers, got complex values")
    try:
        arr = np.asarray(value, dtype=np.float64)
    except (TypeError, ValueError) as exc:
        raise TypeError(f"{name}: expected real numbers, got {type(value).__name__}") from exc
    if not np.all(np.isfinite(arr)):
        raise ValueError(f"{name}: entries must be finite (got NaN or inf)")
    return arr


def step_vector(value, length: int, name: str) -> np.ndarray:
    """Broadcast a scalar or length-``length`` step size to a new vector; each must be >= 0."""
    arr = as_real_array(value, name)
    if arr.ndim == 0:
        arr = np.full(length, float(arr))
    elif arr.shape != (length,):
        raise ValueError(f"{name}: expected a scalar or shape ({length},), got shape {arr.shape}")
    else:
        arr = arr.copy()
    if np.any(arr < 0):
        raise ValueError(f"{name}: step sizes must be >= 0, got {arr.tolist()}")
    return arr


def scale_vector(value, length: int, name: str) -> np.ndarray:
    """Broadcast a positive scalar or per-channel scale to a new vector."""
    arr = as_real_array(value, name)
    if arr.ndim == 0:
        arr = np.full(length, float(arr))
    elif arr.shape != (length,):
        raise ValueError(f"{name}: expected a scalar or shape ({length},), got shape {arr.shape}")
    else:
        arr = arr.copy()
    if np.any(arr <= 0):
        raise ValueError(f"{name}: scales must be > 0, got {arr.tolist()}")
    return arr


def positive_int(value, name: str, low: int = 1, high: int | None = None) -> int:
    """``value`` as an int in ``[low, high]``, else ValueError naming ``name``."""
    if isinstance(value, bool) or not isinstance(value, int | np.integer):
        raise TypeError(f"{name}: expected an integer, got {value!r}")
    v = int(value)
    if v < low or (high is not None and v > high):
        rng = f">= {low}" if high is None else f"between {low} and {high}"
        raise ValueError(f"{name}: expected an integer {rng}, got {v}")
    return v


class RecursiveFilter:
    """Common machinery of :class:`~equivsys.identify.LMS`, ``IMLMS`` and ``RLS``.

    Subclasses set ``_n_store``, ``_n_beta`` and implement ``_step`` and ``_run``. Not public.
    """

    def _init_common(self, m, r, regressor, normalization, y_scale, u_scale, n_store, n_beta):
        self._m = positive_int(m, "m")
        self._r = positive_int(r, "r")
        if regressor not in REGRESSORS:
            raise ValueError(f"regressor: expected one of {list(REGRESSORS)}, got {regressor!r}")
        if normalization not in NORMALIZATIONS:
            raise ValueError(
                f"normalization: expected one of {list(NORMALIZATIONS)}, got {normalization!r}"
            )
        self.regressor = regressor
        self.normalization = normalization
        self._ysr = scale_vector(y_scale, self._r, "y_scale")
        self._us = scale_vector(u_scale, self._m, "u_scale")
        if normalization == "listing":
            if np.ptp(self._ysr) != 0.0:
                raise ValueError(
                    "y_scale: normalization='listing' uses one YNORM for all outputs; "
                    "give a scalar (or use normalization='consistent')"
                )
            self._yst = np.ones(self._r)
        else:
            self._yst = self._ysr.copy()
        self._n_store = n_store
        self._n_beta = n_beta
        self._XS = np.zeros((n_store, self._r))
        self._US = np.zeros((n_beta, self._m))
        self._count = 0

    # -- unit conversion between internal (scaled) and physical coefficients ----------------
    def _alpha_ratio(self) -> float:
        return float(self._yst[0] / self._ysr[0])

    def _beta_to_phys(self, beta_int: np.ndarray) -> np.ndarray:
        return beta_int * (self._yst[:, None] / self._us[None, :])

    def _beta_to_int(self, beta_phys: np.ndarray) -> np.ndarray:
        return beta_phys * (self._us[None, :] / self._yst[:, None])

    def _initial_beta(self, beta0) -> np.ndarray:
        shape = (self._n_beta, self._r, self._m)
        if beta0 is None:
            return np.zeros(shape)
        b = as_real_array(beta0, "beta0")
        if b.ndim == 1 and self._r == 1 and self._m == 1:
            b = b.reshape(-1, 1, 1)
        if b.shape != shape:
            raise ValueError(f"beta0: expected shape {shape}, got {b.shape}")
        return self._beta_to_int(b)

    # -- sample validation ------------------------------------------------------------------
    def _sample(self, y, u):
        y = as_real_array(y, "y").reshape(-1) if np.ndim(y) <= 1 else None
        if y is None or y.shape != (self._r,):
            raise ValueError(f"y: expected shape ({self._r},), got {np.shape(y)}")
        u_arr = as_real_array(u, "u")
        if u_arr.ndim > 1 or u_arr.reshape(-1).shape != (self._m,):
            raise ValueError(f"u: expected shape ({self._m},), got {np.shape(u)}")
        return np.ascontiguousarray(y), np.ascontiguousarray(u_arr.reshape(-1))

    def _record(self, Y, U):
        Y = as_real_array(Y, "Y")
        U = as_real_array(U, "U")
        if Y.ndim == 1 and self._r == 1:
            Y = Y.reshape(-1, 1)
        if U.ndim == 1 and self._m == 1:
            U = U.reshape(-1, 1)
        if Y.ndim != 2 or Y.shape[1] != self._r:
            raise ValueError(f"Y: expected shape (N, {self._r}), got {Y.shape}")
        if U.ndim != 2 or U.shape[1] != self._m:
            raise ValueError(f"U: expected shape (N, {self._m}), got {U.shape}")
        if Y.shape[0] != U.shape[0]:
            raise ValueError(f"U: expected {Y.shape[0]} rows like Y, got {U.shape[0]}")
        return np.ascontiguousarray(Y), np.ascontiguousarray(U)

    @property
    def m(self) -> int:
        """Number of inputs."""
        return self._m

    @property
    def r(self) -> int:
        """Number of outputs."""
        return self._r

    @property
    def n_beta(self) -> int:
        """Numerator order."""
        return self._n_beta

    @property
    def samples(self) -> int:
        """Number of samples processed so far."""
        return self._count
