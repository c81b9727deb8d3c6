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

import math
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
    alpha : ndarray, shape (K, n) or (K, p)
        Denominator estimates (IMLMS: the incremental coefficients) after the samples listed in
        :attr:`index`; K = N (one row per sample) unless ``run(..., history=...)`` asked for
        fewer rows.
    beta : ndarray, shape (K, n_beta, r, m)
        Numerator estimates after the same samples, physical units.
    y_pred : ndarray, shape (N, r)
        One-step prediction of each measurement from past data (before the update), every
        sample.
    error : ndarray, shape (N, r)
        ``y - y_pred``, every sample.
    updates : int
        Number of samples whose weights were updated (a warm start, a guard or a divergence
        can skip some).
    diverged_at : int or None
        LMS/IMLMS with the divergence check: the index, in this record, of the first sample at
        which a prediction, or a weight the update would give, stopped being finite or
        exceeded the filter's ``divergence_bound`` (negative when the filter had been flagged
        before this record began); None when no divergence was flagged.
    index : ndarray of int, shape (K,), or None
        The record's sample index of each row of ``alpha`` and ``beta``; None when there is
        one row per sample (row k is after sample k).

    Examples
    --------
    >>> import numpy as np
    >>> from equivsys.identify import LMS
    >>> h = LMS(2, mu=0.01).run(np.ones(10), np.ones(10), history=5)
    >>> h.alpha.shape, h.index.tolist(), h.y_pred.shape, h.diverged_at
    ((2, 2), [4, 9], (10, 1), None)
    """

    alpha: np.ndarray
    beta: np.ndarray
    y_pred: np.ndarray
    error: np.ndarray
    updates: int
    diverged_at: int | None = None
    index: np.ndarray | None = None


def non_number(value) -> str | None:
    """The type name of the first entry of ``value`` that is not a real number -- text, a
    boolean, None -- looking inside lists and tuples; None when there is none.

    numpy would turn ``True`` into 1.0 and ``"1"`` into 1.0; a measurement or a setting given
    that way is a mistake to name, not a number to use.

    Parameters
    ----------
    value : object
        A number, a (nested) list or tuple, or an array.

    Returns
    -------
    str or None
        The offending type's name.

    Examples
    --------
    >>> non_number([0.1, True]), non_number([[1, 2.5]]), non_number("1")
    ('bool', None, 'str')
    """
    if isinstance(value, str | bytes | bool | np.bool_) or value is None:
        return type(value).__name__
    if isinstance(value, list | tuple):
        for v in value:
            bad = non_number(v)
            if bad is not None:
                return bad
    return None


def as_real_array(value, name: str) -> np.ndarray:
    """``value`` as a float64 array, rejecting complex, non-numeric and non-finite data."""
    if np.iscomplexobj(value):
        raise TypeError(f"{name}: expected real numbers, got complex values")
    if isinstance(value, np.ma.MaskedArray):
        raise TypeError(f"{name}: masked arrays are not accepted (fill the masked entries)")
    bad = non_number(value)
    if bad is not None:
        raise TypeError(f"{name}: expected real numbers, got {bad}")
    try:
        arr = np.asarray(value)
        if arr.dtype.kind not in "iuf":
            raise TypeError(f"an array of {arr.dtype}")
        arr = arr.astype(np.float64, copy=False)
    except (TypeError, ValueError) as exc:
        raise TypeError(f"{name}: expected real numbers, got {type(value).__name__} "
                        f"({exc})") from exc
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


#: Scales (YNORM, UNORM) must lie in this range, so that every scaled value, ratio of scales
#: and product of two of them stays a normal, finite double.
SCALE_RANGE = (1e-150, 1e150)


def scale_vector(value, length: int, name: str) -> np.ndarray:
    """Broadcast a positive scalar or per-channel scale to a new vector (within
    :data:`SCALE_RANGE`)."""
    arr = as_real_array(value, name)
    if arr.ndim == 0:
        arr = np.full(length, float(arr))
    elif arr.shape != (length,):
        raise ValueError(f"{name}: expected a scalar or shape ({length},), got shape {arr.shape}")
    else:
        arr = arr.copy()
    lo, hi = SCALE_RANGE
    if np.any(arr <= 0):
        raise ValueError(f"{name}: scales must be > 0, got {arr.tolist()}")
    if np.any(arr < lo) or np.any(arr > hi):
        raise ValueError(f"{name}: scales must lie between {lo:g} and {hi:g} (scaled signals "
                         f"and coefficients must stay finite), got {arr.tolist()}")
    return arr


def flag(value, name: str) -> bool:
    """``value`` as a bool; TypeError naming ``name`` for anything but True/False."""
    if not isinstance(value, bool | np.bool_):
        raise TypeError(f"{name}: expected True or False, got {value!r}")
    return bool(value)


def sample_period(value, name: str = "dt") -> float | None:
    """A sample period in seconds (a positive finite number) or None, else a named error."""
    if value is None:
        return None
    if isinstance(value, bool | np.bool_) or not isinstance(value, int | float | np.integer |
                                                             np.floating):
        raise TypeError(f"{name}: expected a positive sample period in seconds, got {value!r}")
    v = float(value)
    if not (np.isfinite(v) and v > 0):
        raise ValueError(f"{name}: expected a positive sample period in seconds, got {value!r}")
    return v


_F64 = np.dtype(np.float64)


def _step_vector(v):
    """``v`` as a float64 vector without copying when it already is one; None when it is not
    plainly a real vector (then the validator decides)."""
    if type(v) is np.ndarray:
        if v.dtype is _F64 and v.ndim == 1:
            return v
        if v.ndim > 1 or v.dtype.kind not in "iuf":
            return None
        return np.array(v, dtype=np.float64, ndmin=1)
    if non_number(v) is not None:
        return None  # the validator names it
    try:
        a = np.array(v, ndmin=1)
    except (TypeError, ValueError):
        return None
    if a.ndim != 1 or a.dtype.kind not in "iuf":
        return None
    return a if a.dtype is _F64 else a.astype(np.float64)


def step_vectors(y, u, sample):
    """``(y, u)`` as the float64 vectors a fixed-signature step kernel takes.

    The shared fast path of the identifiers' ``update()``: float64 vectors pass as they are
    (the step kernels take any float64 vector, strided or read-only, see
    :data:`equivsys.identify._kernels.VEC_IN`), Python numbers, lists, tuples and other real
    arrays are converted once, so that no call fails in numba's dispatcher (whose type error
    costs some 100 times a call).
    Anything else goes to ``sample(y, u)``, the filter's validator, which raises the named error
    or converts. Shapes and finiteness are left to the kernel (which changes nothing when they
    are wrong; the caller then raises the validator's error).

    Parameters
    ----------
    y, u : array_like
        The sample, as given to ``update()``.
    sample : callable
        The validator ``(y, u) -> (y, u)``.

    Returns
    -------
    y, u : ndarray
        1-d float64.

    Examples
    --------
    >>> import numpy as np
    >>> y, u = step_vectors([1, 2], 0.5, None)
    >>> y.dtype.name, y.tolist(), u.tolist()
    ('float64', [1.0, 2.0], [0.5])
    """
    if type(y) is np.ndarray and type(u) is np.ndarray and y.dtype is _F64 and \
            u.dtype is _F64 and y.ndim == 1 and u.ndim == 1:
        return y, u  # the common case, in one test
    ya, ua = _step_vector(y), _step_vector(u)
    if ya is None or ua is None:
        return sample(y, u)
    return ya, ua


def positive_int(value, name: str, low: int = 1, high: int | None = None) -> int:
    """``value`` as an int in ``[low, high]``, else ValueError naming ``name``."""
    if isinstance(value, bool) or not isinstance(value, int | np.integer):
        raise TypeError(f"{name}: expected an integer, got {value!r}")
    v = int(value)
    if v < low or (high is not None and v > high):
        rng = f">= {low}" if high is None else f"between {low} and {high}"
        raise ValueError(f"{name}: expected an integer {rng}, got {v}")
    return v


def all_finite(a: np.ndarray) -> bool:
    """Whether every entry of the float64 array ``a`` is finite, in one pass without a
    temporary array: the sum of squares (``np.dot``) is finite exactly when no entry is inf or
    NaN and no square overflows; only when it is not finite are the entries tested one by one.

    Parameters
    ----------
    a : ndarray of float64
        Any shape.

    Returns
    -------
    bool
        True when no entry is inf or NaN.

    Examples
    --------
    >>> import numpy as np
    >>> all_finite(np.array([1.0, 2.0])), all_finite(np.array([1e200, 1.0]))
    (True, True)
    >>> all_finite(np.array([[1.0], [np.nan]]))
    False
    """
    f = a.ravel()
    with np.errstate(over="ignore", invalid="ignore"):  # an overflow only sends us below
        s = float(np.dot(f, f))
    if math.isfinite(s):
        return True
    return bool(np.isfinite(f).all())  # a square overflowed, or an entry is inf or NaN


def _record_matrix(v, name: str, cols: int) -> np.ndarray:
    """A record ``(N, cols)`` (1-d when cols = 1) as a C-contiguous float64 matrix, checked;
    float64 arrays skip the conversions (a record is long: only one pass over it)."""
    if type(v) is np.ndarray and v.dtype is _F64:
        if not all_finite(v):
            raise ValueError(f"{name}: entries must be finite (got NaN or inf)")
        a = v
    else:
        a = as_real_array(v, name)
    if a.ndim == 1 and cols == 1:
        a = a.reshape(-1, 1)
    if a.ndim != 2 or a.shape[1] != cols:
        raise ValueError(f"{name}: expected shape (N, {cols}), got {a.shape}")
    return np.ascontiguousarray(a)


class RecursiveFilter:
    """Common machinery of :class:`~equivsys.identify.LMS`, ``IMLMS`` and ``RLS``.

    Subclasses set ``_n_store``, ``_n_beta`` and implement ``_step`` and ``_run``. Not public.
    """

    def _bind_choice(self, choice) -> None:
        """Bind the compiled forms chosen by ``choice`` (a
        :class:`~equivsys.identify._kernel_choice.KernelChoice`): ``run()`` asks it per record,
        ``update()`` starts with its first step and calls :meth:`_count_down` while
        ``_step_left`` is non-zero."""
        self._choice = choice
        self._step_k, self._step_left = choice.first_step()

    def _count_down(self) -> None:
        """One streaming update done: switch to the specialized step when the count is out
        (the buffer layout is the same, so the numbers continue unchanged)."""
        self._step_left -= 1
        if not self._step_left:
            self._step_k = self._choice.specialized_step()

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
        Y = _record_matrix(Y, "Y", self._r)
        U = _record_matrix(U, "U", self._m)
        if Y.shape[0] != U.shape[0]:
            raise ValueError(f"U: expected {Y.shape[0]} rows like Y, got {U.shape[0]}")
        return Y, U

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
