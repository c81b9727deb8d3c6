"""The sigma_c goal of a controller built for a nominal model: what the nominal design achieves.

A fixed goal (the 10 % of section V-E) is a number about the thesis's scenarios, not about a
user's plant and command: on a two-mode plant tracking a +-1 square wave, the compensator
designed on the exact model gives sigma_c = 0.104, so a goal of 0.10 keeps figure V-3 updating
a model that is right, and each Gamma update (eq 4.42) turns the identifier's misadjustment
into a wrong model (and a wrong setpoint gain F, eq 5.14). Instead the goal is calibrated once,
at construction: the nominal compensator is run on the nominal model (no noise) under the
command the controller is meant for, sigma_c (eq 5.34, divided as the supervisor divides it)
is measured over the record, and

    ``sigma_c_goal = GOAL_FACTOR * sigma_c_nominal``  (with a floor of ``GOAL_FLOOR``).

The supervisor then acts only when tracking is clearly worse than the nominal design on the
nominal model, i.e. when the plant has left the model. Without a given command the record is
:func:`default_command`: a +-``y_amp`` square wave of period ``8 T_ref`` (``T_ref`` the slowest
mode's natural period), more demanding than the eq 6.13 pulse of the same period (two jumps of
``2 y_amp`` per period instead of four of ``y_amp``), so its goal errs on the side of leaving
a good loop alone.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike

from equivsys.design import Compensator
from equivsys.supervise.merit import MeritTracker

__all__ = ["GOAL_FACTOR", "GOAL_FLOOR", "CALIBRATION_PERIODS", "default_command",
           "as_command", "nominal_sigma_c"]

#: The sigma_c goal over the nominal loop's sigma_c.
GOAL_FACTOR = 1.25
#: The smallest goal (a loop with no tracking error at all still gets a finite one).
GOAL_FLOOR = 1e-3
#: Periods of the default command (and of the record run to calibrate the goal).
CALIBRATION_PERIODS = 4


def default_command(dt: float, time_scale: float, y_amp: float, r: int) -> np.ndarray:
    """The calibration command when none is given: a +-``y_amp`` square wave.

    Parameters
    ----------
    dt : float
        Sample period, s.
    time_scale : float
        ``T_ref``, s (the slowest mode's natural period); the period is ``8 T_ref``.
    y_amp : float
        Command amplitude, output units.
    r : int
        Number of outputs (the same command on each).

    Returns
    -------
    ndarray, shape (N, r)
        ``CALIBRATION_PERIODS`` periods, starting at ``+y_amp``.

    Examples
    --------
    >>> c = default_command(1.0, 1.0, 2.0, 1)
    >>> c.shape, c[:9, 0].tolist()
    ((32, 1), [2.0, 2.0, 2.0, 2.0, -2.0, -2.0, -2.0, -2.0, 2.0])
    """
    period = 8.0 * time_scale
    n = max(2, int(round(CALIBRATION_PERIODS * period / dt)))
    t = np.arange(n) * dt
    c = np.where(np.floor(2.0 * t / period) % 2 == 0, y_amp, -y_amp)
    return np.repeat(c[:, None], r, axis=1)


def as_command(command: ArrayLike, r: int) -> np.ndarray:
    """Check a calibration command: samples at ``dt``, shape (N,) or (N, r), finite.

    Parameters
    ----------
    command : array_like, shape (N,) or (N, r)
        The command samples (one column: the same on every output).
    r : int
        Number of outputs.

    Returns
    -------
    ndarray, shape (N, r)

    Raises
    ------
    TypeError, ValueError
        Not numbers, the wrong shape, fewer than 2 samples, non-finite, or all zero; the
        message names ``command``.

    Examples
    --------
    >>> as_command([0.0, 1.0, 1.0], 2).shape
    (3, 2)
    """
    try:
        c = np.array(command, dtype=float)
    except (TypeError, ValueError) as exc:
        raise TypeError(f"command: expected command samples (numbers), got "
                        f"{type(command).__name__}") from exc
    if c.ndim == 1:
        c = np.repeat(c[:, None], r, axis=1)
    if c.ndim != 2 or c.shape[1] != r or c.shape[0] < 2:
        raise ValueError(f"command: expected shape (N,) or (N, {r}) with N >= 2, got "
                         f"{np.shape(command)}")
    if not np.all(np.isfinite(c)):
        raise ValueError("command: entries must be finite")
    if not np.any(c):
        raise ValueError("command: expected a command that moves (all samples are zero)")
    return c


def nominal_sigma_c(comp: Compensator, Phi: ArrayLike, Gamma: ArrayLike, H: ArrayLike,
                    command: np.ndarray, y_amp: float, normalization: str, *,
                    window: int | None = None) -> float:
    """sigma_c (eq 5.34) of the compensator on a noise-free model under a command record.

    Parameters
    ----------
    comp : Compensator
        The nominal compensator (its estimate is left as it was).
    Phi : array_like, shape (n, n)
        The model's dynamics (discrete, the plant the record is run on).
    Gamma : array_like, shape (n, m)
        Input matrix.
    H : array_like, shape (r, n)
        Output matrix.
    command : ndarray, shape (N, r)
        Command samples.
    y_amp : float
        Command amplitude (the divisor's scale).
    normalization : str
        The divisor's name (:class:`~equivsys.supervise.merit.MeritTracker`).
    window : int, optional
        The supervisor's sliding window in samples: then the largest windowed sigma_c over
        the record's samples from the first full window on (the whole record when it is
        shorter). Default None: sigma_c over the whole record.

    Returns
    -------
    float
        sigma_c as the supervisor measures it, divided as it divides it.

    Examples
    --------
    >>> from equivsys.design import design_compensator
    >>> comp = design_compensator([[0.9]], [[0.1]], [[1.0]], 10.0, 10.0)
    >>> s = nominal_sigma_c(comp, [[0.9]], [[0.1]], [[1.0]], np.ones((50, 1)), 1.0, "y_amp")
    >>> 0.0 < s < 1.0
    True
    """
    Phi, Gamma, H = (np.asarray(a, dtype=float) for a in (Phi, Gamma, H))
    saved = comp.xh.copy()
    comp.reset()
    merit = MeritTracker(y_amp, normalization, window=window)
    x = np.zeros(Phi.shape[0])
    worst = -np.inf
    try:
        for k, yc in enumerate(command):
            y = H @ x
            u = comp.step(y, yc)
            merit.update(y, yc)
            x = Phi @ x + Gamma @ u
            if window is not None and k + 1 >= window:
                worst = max(worst, float(merit.values()["sigma_c"]))
    finally:
        comp.reset(saved)
    if window is not None and np.isfinite(worst):
        return worst
    return float(merit.values()["sigma_c"])
