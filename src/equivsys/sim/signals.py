"""Input and command signals, evaluated at sample instants (spec 01 section 10, spec 03 0.4).

* :func:`square_wave` -- ``u_con + u_amp sgn(sin(omega t))`` (section III-A-2).
* :func:`pulsed_wave` -- the three-level wave of eq 3.11 / command of eq 6.13.
* :func:`table_3_1` -- the five-segment schedule of Table 3.1 (section III-A-1).
"""

from __future__ import annotations

import numpy as np

__all__ = ["square_wave", "pulsed_wave", "table_3_1", "sample_times"]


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


def square_wave(t, u_amp: float, omega: float, u_con: float = 0.0) -> np.ndarray:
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


def pulsed_wave(t, u_amp: float, omega: float, threshold: float = 0.707) -> np.ndarray:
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


def table_3_1(t, u_con: float, u_amp: float, omega: float, rng: np.random.Generator,
              variance: float = 0.1) -> tuple[np.ndarray, np.ndarray]:
    """Input ``u`` and process noise ``w`` of the Table 3.1 schedule (spec 01 section 10.1).

    ====== ==================================== =====================
    t, s   u                                    w
    ====== ==================================== =====================
    0-10   u_con (a step at t = 0)              0
    10-20  u_con + u_amp sin(omega (t - 10))    0
    20-30  u_con + u_amp sgn(sin(omega (t-10))) 0
    30-40  n(0, variance) per sample            0
    40-50  0                                    n(0, variance)
    ====== ==================================== =====================

    ``n(a, b)`` is a normal draw with mean a and *variance* b (spec 01 section 9).

    Parameters
    ----------
    t : array_like, shape (N,)
        Sample times in seconds.
    u_con : float
        Constant part.
    u_amp : float
        Amplitude of the sine and square segments.
    omega : float
        Frequency of the sine and square segments, rad/s (spec 01 A7: 1).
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
