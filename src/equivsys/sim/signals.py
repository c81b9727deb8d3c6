"""Input and command signals, evaluated at sample instants (chapter III, eq 3.11, eq 6.13).

* :func:`square_wave` -- ``u_con + u_amp sgn(sin(omega t))`` (section III-A-2).
* :func:`pulsed_wave` -- the three-level wave of eq 3.11 / command of eq 6.13.
* :func:`table_3_1` -- the five-segment schedule of Table 3.1 (section III-A-1).
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike

__all__ = ["square_wave", "pulsed_wave", "command_pulse", "step", "window", "table_3_1",
           "sample_times"]


def sample_times(rate_hz: float, duration_s: float) -> np.ndarray:
    """Sample instants ``t_k = k / rate_hz`` for k = 0 .. N-1, ``N = round(duration * rate)``.

    Parameters
    ----------
    rate_hz : float
        Sample rate in Hz, > 0.
    duration_s : float
        Run length in seconds, > 0.

    Returns
    -------
    ndarray, shape (N,)
        Times in seconds.

    Examples
    --------
    >>> sample_times(5.0, 1.0).tolist()
    [0.0, 0.2, 0.4, 0.6, 0.8]
    """
    if not (np.isfinite(rate_hz) and rate_hz > 0):
        raise ValueError(f"rate_hz: expected a positive sample rate, got {rate_hz!r}")
    if not (np.isfinite(duration_s) and duration_s > 0):
        raise ValueError(f"duration_s: expected a positive duration, got {duration_s!r}")
    N = int(round(duration_s * rate_hz))
    return np.arange(N) / float(rate_hz)


def square_wave(t: ArrayLike, u_amp: float, omega: float, u_con: float = 0.0) -> np.ndarray:
    """Square wave ``u_con + u_amp sgn(sin(omega t))`` with ``sgn(0) = 0``.

    Parameters
    ----------
    t : array_like
        Times in seconds.
    u_amp : float
        Amplitude.
    omega : float
        Frequency in rad/s.
    u_con : float
        Constant offset.

    Returns
    -------
    ndarray
        Same shape as ``t``.

    Examples
    --------
    >>> square_wave([0.0, 1.0, 4.0], 1.5, 1.0).tolist()
    [0.0, 1.5, -1.5]
    """
    t = np.asarray(t, dtype=float)
    return u_con + u_amp * np.sign(np.sin(omega * t))


def pulsed_wave(t: ArrayLike, u_amp: float, omega: float, threshold: float = 0.707) -> np.ndarray:
    """Three-level pulsed wave of eq 3.11 (and the command of eq 6.13).

    ``u_amp sgn(sin(omega t))`` where ``|sin(omega t)| >= threshold``, else 0: quarter-period
    segments ``+u_amp, 0, -u_amp, 0`` with the first edge at ``t = pi / (4 omega)``.

    Parameters
    ----------
    t : array_like
        Times in seconds.
    u_amp : float
        Pulse amplitude.
    omega : float
        Frequency in rad/s.
    threshold : float
        Level of ``|sin|`` above which the pulse is on (the thesis's .707).

    Returns
    -------
    ndarray
        Same shape as ``t``.

    Examples
    --------
    >>> pulsed_wave([0.0, 1.0, 2.5, 4.0], 0.5, 1.0).tolist()
    [0.0, 0.5, 0.0, -0.5]
    """
    t = np.asarray(t, dtype=float)
    s = np.sin(omega * t)
    return np.where(np.abs(s) >= threshold, u_amp * np.sign(s), 0.0)


def command_pulse(t: ArrayLike, y_amp: float, omega: float) -> np.ndarray:
    """Three-level pulse command of eq 6.13 (``+y_amp`` while ``sin(omega t) > .707``, ``-y_amp``
    while ``sin(omega t) < -.707``, else 0), evaluated at the sample instants.

    Parameters
    ----------
    t : array_like
        Times, s.
    y_amp : float
        Command amplitude.
    omega : float
        Frequency, rad/s.

    Returns
    -------
    ndarray
        Same shape as ``t``.

    Examples
    --------
    >>> command_pulse([0.0, 6.0, 20.0], 0.25, 0.25).tolist()
    [0.0, 0.25, -0.25]
    """
    t = np.asarray(t, dtype=float)
    s = np.sin(omega * t)
    return np.where(s > 0.707, y_amp, np.where(s < -0.707, -y_amp, 0.0))


def step(t: ArrayLike, t0: float, amplitude: float = 1.0) -> np.ndarray:
    """Step of ``amplitude`` at ``t0``: 0 before, ``amplitude`` from ``t0`` on.

    Parameters
    ----------
    t : array_like
        Times, s.
    t0 : float
        Step time, s.
    amplitude : float
        Height.

    Returns
    -------
    ndarray
        Same shape as ``t``.

    Examples
    --------
    >>> step([0.0, 1.0, 2.0], 1.0, 3.0).tolist()
    [0.0, 3.0, 3.0]
    """
    t = np.asarray(t, dtype=float)
    return np.where(t >= t0, float(amplitude), 0.0)


def window(t: ArrayLike, t0: float, t1: float) -> np.ndarray:
    """Indicator of ``t0 <= t < t1`` (multiply a signal by it to keep a time window).

    Parameters
    ----------
    t : array_like
        Times, s.
    t0, t1 : float
        Window start (inclusive) and end (exclusive), s.

    Returns
    -------
    ndarray
        1.0 inside, 0.0 outside.

    Examples
    --------
    >>> window([0.0, 1.0, 2.0], 1.0, 2.0).tolist()
    [0.0, 1.0, 0.0]
    """
    t = np.asarray(t, dtype=float)
    return ((t >= t0) & (t < t1)).astype(float)


def table_3_1(t: ArrayLike, u_con: float, u_amp: float, omega: float, rng: np.random.Generator,
              variance: float = 0.1) -> tuple[np.ndarray, np.ndarray]:
    """Input ``u`` and process noise ``w`` of the Table 3.1 schedule (section III-A-1).

    ====== ==================================== =====================
    t, s   u                                    w
    ====== ==================================== =====================
    0-10   u_con (a step at t = 0)              0
    10-20  u_con + u_amp sin(omega (t - 10))    0
    20-30  u_con + u_amp sgn(sin(omega (t-10))) 0
    30-40  n(0, variance) per sample            0
    40-50  0                                    n(0, variance)
    ====== ==================================== =====================

    ``n(a, b)`` is a normal draw with mean a and *variance* b (the n(a, b) of Table 3.1).

    Parameters
    ----------
    t : array_like, shape (N,)
        Sample times in seconds.
    u_con : float
        Constant part.
    u_amp : float
        Amplitude of the sine and square segments.
    omega : float
        Frequency of the sine and square segments, rad/s (1: Table 3.1's garbled "sin(R-10)"
        read as sin(t - 10)).
    rng : numpy.random.Generator
        Source of the random segments.
    variance : float
        Variance of the random input and of the process noise.

    Returns
    -------
    u, w : ndarray, shape (N,)
        Input and process noise.

    Examples
    --------
    >>> import numpy as np
    >>> u, w = table_3_1(np.array([0.0, 12.0, 45.0]), 0.5, 1.5, 1.0, np.random.default_rng(0))
    >>> float(u[0]), float(w[0]), float(u[2])
    (0.5, 0.0, 0.0)
    """
    if not isinstance(rng, np.random.Generator):
        raise TypeError(f"rng: expected a numpy.random.Generator, got {type(rng).__name__}")
    t = np.asarray(t, dtype=float)
    sd = np.sqrt(variance)
    u = np.zeros_like(t)
    w = np.zeros_like(t)
    seg = [(t < 10), (t >= 10) & (t < 20), (t >= 20) & (t < 30), (t >= 30) & (t < 40),
           (t >= 40)]
    u[seg[0]] = u_con
    u[seg[1]] = u_con + u_amp * np.sin(omega * (t[seg[1]] - 10.0))
    u[seg[2]] = u_con + u_amp * np.sign(np.sin(omega * (t[seg[2]] - 10.0)))
    u[seg[3]] = rng.normal(0.0, sd, size=int(seg[3].sum()))
    w[seg[4]] = rng.normal(0.0, sd, size=int(seg[4].sum()))
    return u, w
