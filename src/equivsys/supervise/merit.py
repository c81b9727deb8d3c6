"""Figures of merit (eqs 5.31-5.34).

All three are RMS values over a window of N samples, summed over output components::

    sigma_LMS = sqrt(sum_k |y(k) - y^_LMS(k)|^2 / N)     (5.31) identifier prediction error
    sigma_I   = sqrt(sum_k |y(k) - H xh(k)|^2 / N)       (5.32) compensator-model error
    sigma_c   = sqrt(sum_k |y_com(k) - y(k)|^2 / N)      (5.34) command-following error

The window is either everything since the last compensator change (the thesis's ERREVAL
accumulation, default) or a sliding window of fixed length. sigma_c is normalized by the command
amplitude ``y_amp`` (default), ``2 y_amp``, the RMS of the command over the same window
(``"rms"``), or not at all (``"none"``): the thesis does not say which it used
(docs/errata.md).

The state of the four running sums (sigma_LMS, sigma_I, sigma_c and the command) lives in the
arrays of :attr:`MeritTracker.compiled_state`; the per-sample arithmetic is in the compiled
formulas :func:`rms_add` and :func:`sigma_values`, which the Python methods, the adaptive
controller's compiled step and the simulator's compiled loop all call.
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numba as nb
import numpy as np

from equivsys._codegen import fixed_size, formula
from equivsys.state import Reader, register

__all__ = ["RunningRMS", "MeritTracker", "MeritState", "NORMALIZATIONS", "rms_add", "rms_of",
           "sigma_c_of", "rms_value", "sigma_values", "merit_reset", "LMS", "I", "C", "COM"]

#: The normalizations of sigma_c, in the order of the ``norm`` codes of ``sigma_c_of``.
NORMALIZATIONS = ("y_amp", "2y_amp", "rms", "none")

#: Rows of the running sums: sigma_LMS, sigma_I, sigma_c and the command.
LMS, I, C, COM = 0, 1, 2, 3


class MeritState(NamedTuple):
    """Arrays of the four running sums (the compiled state of :class:`MeritTracker`).

    Attributes
    ----------
    s : ndarray, shape (4,)
        Sums of squares (rows :data:`LMS`, :data:`I`, :data:`C`, :data:`COM`).
    c : ndarray of int64, shape (4,)
        Samples added since the last reset.
    buf : ndarray, shape (4, w)
        Ring of the last ``w`` squares (``w = 1`` and unused without a sliding window).
    cfg : ndarray of int64, shape (2,)
        ``[window (0: since the last reset), normalization index]``.
    y_amp : ndarray, shape (1,)
        Command amplitude.
    """

    s: np.ndarray
    c: np.ndarray
    buf: np.ndarray
    cfg: np.ndarray
    y_amp: np.ndarray




fixed_size(MeritState, "s", "c", "cfg", "y_amp")
@formula
@nb.njit(cache=True, nogil=True, inline="always")
def rms_add(s, c, buf, w, row, e):
    """Add one sample's error vector ``e`` to running sum ``row`` (squares summed left to right).

    With a sliding window ``w > 0`` the oldest square leaves the sum as the new one enters.
    """
    sq = 0.0
    for q in range(e.shape[0]):
        sq += e[q] * e[q]
    if w > 0:
        i = c[row] % w
        s[row] += sq - buf[row, i]
        buf[row, i] = sq
    else:
        s[row] += sq
    c[row] += 1


@formula
@nb.njit(cache=True, nogil=True, inline="always")
def rms_of(s, n, w):
    """The RMS of a running sum ``s`` of ``n`` squares over a window ``w`` (0: all), or 0
    before the first sample."""
    if w > 0 and n > w:
        n = w
    v = 0.0
    if n != 0:
        if s < 0.0:
            s = 0.0
        v = math.sqrt(s / n)
    return v


@formula
@nb.njit(cache=True, nogil=True, inline="always")
def sigma_c_of(s_c, n_c, s_com, n_com, w, norm, y_amp):
    """sigma_c (eq 5.34) normalized by ``y_amp`` (norm 0), ``2 y_amp`` (1), the RMS of the
    command (2) or nothing (3)."""
    sc = rms_of(s_c, n_c, w)
    if norm == 0:
        div = y_amp
    elif norm == 1:
        div = 2.0 * y_amp
    elif norm == 2:
        div = rms_of(s_com, n_com, w)
        if div == 0.0:
            div = 1.0
    else:
        div = 1.0
    return sc / div


@formula
@nb.njit(cache=True, nogil=True, inline="always")
def sigma_values(s, c, w, norm, y_amp, out):
    """``out = [sigma_LMS, sigma_I, sigma_c / scale]`` (:meth:`MeritTracker.values`)."""
    out[0] = rms_of(s[0], c[0], w)
    out[1] = rms_of(s[1], c[1], w)
    out[2] = sigma_c_of(s[2], c[2], s[3], c[3], w, norm, y_amp)


def rms_value(s, c, w, row) -> float:
    """The RMS of running sum ``row`` (Python entry to :func:`rms_of`).

    Parameters
    ----------
    s : ndarray
        Running sums of squares.
    c : ndarray of int
        Their sample counts.
    w : int
        Sliding window (0: since the last reset).
    row : int
        Which sum.

    Returns
    -------
    float
        The RMS.

    Examples
    --------
    >>> rms_value(np.array([25.0]), np.array([2]), 0, 0)
    3.5355339059327378
    """
    return float(rms_of(float(s[row]), int(c[row]), int(w)))


@formula
@nb.njit(cache=True, nogil=True, inline="always")
def merit_reset(s, c, buf, row0, row1):
    """Start new windows for rows ``row0 .. row1 - 1``."""
    for row in range(row0, row1):
        s[row] = 0.0
        c[row] = 0
        for i in range(buf.shape[1]):
            buf[row, i] = 0.0


@nb.njit(cache=True, nogil=True)
def _add(s, c, buf, w, row, e):
    rms_add(s, c, buf, w, row, e)


@nb.njit(cache=True, nogil=True)
def _values(s, c, w, norm, y_amp, out):
    sigma_values(s, c, w, norm, y_amp, out)


@nb.njit(cache=True, nogil=True)
def _reset(s, c, buf, row0, row1):
    merit_reset(s, c, buf, row0, row1)


def _vec(e) -> np.ndarray:
    a = np.asarray(e, dtype=float).ravel()
    return a if a.flags.c_contiguous else np.ascontiguousarray(a)


class RunningRMS:
    """RMS of a vector signal since the last reset, or over a sliding window.

    Parameters
    ----------
    window : int, optional
        Sliding-window length in samples; ``None`` accumulates since the last reset.

    Examples
    --------
    >>> s = RunningRMS()
    >>> s.add([3.0]); s.add([4.0]); round(s.value(), 4)
    3.5355
    """

    def __init__(self, window: int | None = None):
        if window is not None and (isinstance(window, bool) or int(window) < 1):
            raise ValueError(f"window: expected a length >= 1 or None, got {window!r}")
        self.window = None if window is None else int(window)
        self._s = np.zeros(1)
        self._c = np.zeros(1, dtype=np.int64)
        self._b = np.zeros((1, self.window or 1))

    def reset(self) -> None:
        """Start a new accumulation window."""
        _reset(self._s, self._c, self._b, 0, 1)

    def add(self, e) -> None:
        """Add one sample's error vector.

        Parameters
        ----------
        e : array_like
            Error of one sample (its squares are summed over components).
        """
        _add(self._s, self._c, self._b, self.window or 0, 0, _vec(e))

    @property
    def count(self) -> int:
        """Samples in the current window."""
        n = int(self._c[0])
        return min(n, self.window) if self.window else n

    def value(self) -> float:
        """The RMS over the current window (0 before the first sample)."""
        return rms_value(self._s, self._c, self.window or 0, 0)


@register("merit-tracker")
class MeritTracker:
    """The three figures of merit of a closed loop, updated once per sample.

    Parameters
    ----------
    y_amp : float
        Command amplitude, for the sigma_c normalization.
    normalization : {"y_amp", "2y_amp", "rms", "none"}
        Divisor of sigma_c.
    window : int, optional
        Sliding window in samples (default: since the last compensator change).

    Examples
    --------
    >>> mt = MeritTracker(0.5)
    >>> mt.update(y=[0.5], y_com=[1.0], y_lms=[0.5], y_model=[0.4])
    >>> mt.values()["sigma_c"]
    1.0
    """

    def __init__(self, y_amp: float = 1.0, normalization: str = "y_amp",
                 window: int | None = None):
        if normalization not in NORMALIZATIONS:
            raise ValueError(f"normalization: expected one of {list(NORMALIZATIONS)}, "
                             f"got {normalization!r}")
        if isinstance(y_amp, bool) or not isinstance(y_amp, int | float | np.integer |
                                                      np.floating):
            raise TypeError(f"y_amp: expected a number, got {type(y_amp).__name__}")
        if not (np.isfinite(y_amp) and y_amp > 0):
            raise ValueError(f"y_amp: expected a positive command amplitude, got {y_amp!r}")
        if window is not None and (isinstance(window, bool) or int(window) < 1):
            raise ValueError(f"window: expected a length >= 1 or None, got {window!r}")
        w = 0 if window is None else int(window)
        self._state = MeritState(np.zeros(4), np.zeros(4, dtype=np.int64),
                                 np.zeros((4, max(w, 1))),
                                 np.array([w, NORMALIZATIONS.index(normalization)],
                                          dtype=np.int64), np.array([float(y_amp)]))
        self._out = np.empty(3)

    @property
    def y_amp(self) -> float:
        """Command amplitude (sigma_c normalization)."""
        return float(self._state.y_amp[0])

    @property
    def normalization(self) -> str:
        """The sigma_c divisor's name."""
        return NORMALIZATIONS[int(self._state.cfg[1])]

    @property
    def window(self) -> int | None:
        """Sliding window in samples, or None (since the last reset)."""
        w = int(self._state.cfg[0])
        return w or None

    @property
    def compiled_state(self) -> MeritState:
        """The arrays the compiled formulas update (shared, not a copy)."""
        return self._state

    def reset(self) -> None:
        """Start new windows (called when the compensator changes)."""
        st = self._state
        _reset(st.s, st.c, st.buf, 0, 4)

    def reset_lms(self) -> None:
        """Start a new sigma_LMS window only (after the identifier restarts)."""
        st = self._state
        _reset(st.s, st.c, st.buf, LMS, LMS + 1)

    def update(self, y, y_com, y_lms=None, y_model=None) -> None:
        """Add one sample.

        Parameters
        ----------
        y : array_like, shape (r,)
            Measured output.
        y_com : array_like, shape (r,)
            Command.
        y_lms : array_like, shape (r,), optional
            Identifier prediction (for sigma_LMS).
        y_model : array_like, shape (r,), optional
            Compensator prediction ``H xh`` (for sigma_I).
        """
        st = self._state
        w = int(st.cfg[0])
        y = np.asarray(y, dtype=float)
        yc = np.asarray(y_com, dtype=float)
        _add(st.s, st.c, st.buf, w, C, _vec(yc - y))
        _add(st.s, st.c, st.buf, w, COM, _vec(yc))
        if y_lms is not None:
            _add(st.s, st.c, st.buf, w, LMS, _vec(y - np.asarray(y_lms, dtype=float)))
        if y_model is not None:
            _add(st.s, st.c, st.buf, w, I, _vec(y - np.asarray(y_model, dtype=float)))

    def scale(self) -> float:
        """The current divisor of sigma_c."""
        st = self._state
        norm = int(st.cfg[1])
        if norm == 0:
            return self.y_amp
        if norm == 1:
            return 2.0 * self.y_amp
        if norm == 2:
            return rms_value(st.s, st.c, int(st.cfg[0]), COM) or 1.0
        return 1.0

    def values(self) -> dict[str, float]:
        """``{"sigma_lms", "sigma_i", "sigma_c"}`` (sigma_c normalized)."""
        st = self._state
        _values(st.s, st.c, int(st.cfg[0]), int(st.cfg[1]), float(st.y_amp[0]), self._out)
        o = self._out
        return {"sigma_lms": float(o[0]), "sigma_i": float(o[1]), "sigma_c": float(o[2])}

    def count(self, row: int = C) -> int:
        """Samples in the current window of running sum ``row`` (default sigma_c).

        Parameters
        ----------
        row : int
            :data:`LMS`, :data:`I`, :data:`C` or :data:`COM`.

        Returns
        -------
        int
            The count (capped at the sliding window).
        """
        n = int(self._state.c[row])
        w = int(self._state.cfg[0])
        return min(n, w) if w else n

    # -- state files -------------------------------------------------------------------------
    def state_dict(self) -> dict:
        """Configuration and running sums (see :mod:`equivsys.state`)."""
        st = self._state
        return {"y_amp": self.y_amp, "normalization": self.normalization,
                "window": int(st.cfg[0]), "s": st.s.copy(), "c": st.c.copy(),
                "buf": st.buf.copy()}

    @classmethod
    def from_state_dict(cls, d) -> MeritTracker:
        """Rebuild from :meth:`state_dict` (every entry checked).

        Parameters
        ----------
        d : dict
            The state dict.

        Returns
        -------
        MeritTracker
            The tracker.
        """
        r = Reader(d, "merit")
        w = r.int("window", 0, 10 ** 9)
        mt = cls(r.float("y_amp", 0.0), r.str("normalization", NORMALIZATIONS), w or None)
        st = mt._state
        st.s[:] = r.array("s", (4,), finite=False)  # a diverging run's sums overflow
        c = r.array("c", (4,), np.int64)
        if np.any(c < 0):
            raise ValueError("merit.c: counts must be >= 0")
        st.c[:] = c
        st.buf[:] = r.array("buf", st.buf.shape, finite=False)
        return mt
