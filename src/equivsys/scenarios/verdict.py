"""Whether a closed-loop record diverged: the verdict behind ``closed_loop_stable``.

A record has **diverged** when

* it holds a ``loss-of-control`` event, or
* a finite measurement exceeds ``y_limit`` (readings beyond ``y_extreme``, which the
  controller skipped as extreme, are not evidence: a plant that really went there ends in a
  loss of control), or
* over the last decision window the tracking error RMS(y_com - y) exceeds twice that of the
  window before, and also the RMS of the command over the last window (an error larger than
  the signal it should follow: a jump of a small error, after a command step, is not a
  divergence).

A **stable record** is one that has not diverged. This judges what happened -- the loop as the
measurements show it -- not the design model's poles (those are ``final_loop_stable``).

``y_limit`` is the controller's (given, or derived with the protective rules on); where that is
infinite (the protective rules off and no ``y_limit`` given, as in the thesis reproductions) the
verdict uses the derived default ``Y_FACTOR * y_amp`` of :mod:`equivsys.controller.limits`
(:func:`verdict_y_limit`). Every verdict -- ``closed_loop_stable`` of a summary, the noise sweep
of docs/faults.md -- is this one function with these limits.
"""

from __future__ import annotations

import numpy as np

from equivsys.controller.limits import Y_FACTOR

__all__ = ["divergence", "verdict_y_limit"]


def verdict_y_limit(y_limit: float | None, y_amp: float) -> float:
    """The ``y_limit`` a record is judged by: the controller's when finite, else the derived
    default ``Y_FACTOR * y_amp`` (module docstring).

    Parameters
    ----------
    y_limit : float or None
        The controller's ``y_limit`` (inf or None: none in force).
    y_amp : float
        Command amplitude (> 0; the units of ``y``).

    Returns
    -------
    float
        The limit (units of ``y``).

    Examples
    --------
    >>> verdict_y_limit(np.inf, 0.5), verdict_y_limit(2.0, 0.5)
    (5.0, 2.0)
    """
    if y_limit is None or not np.isfinite(y_limit):
        return float(Y_FACTOR * y_amp)
    return float(y_limit)


def divergence(y, y_com, events, y_limit: float, window: int,
               y_extreme: float = np.inf) -> str | None:
    """Why the record diverged, or None when it did not (module docstring).

    Parameters
    ----------
    y, y_com : array_like, shape (N, r)
        Measurements and commands.
    events : list of dict
        The run's events (``kind``, ``t``).
    y_limit : float
        Output magnitude beyond which the record has diverged (inf: none).
    window : int
        Samples per decision window (>= 1).
    y_extreme : float
        Readings beyond this magnitude are left out of the ``y_limit`` check (the
        controller's skip threshold, its ``loss_limit``).

    Returns
    -------
    str or None
        The reason, in words.

    Examples
    --------
    >>> t = np.arange(400)
    >>> y_com = np.ones((400, 1))
    >>> divergence(1 - np.exp(-t / 20.0)[:, None], y_com, [], 10.0, 100) is None
    True
    >>> divergence(np.exp(t / 20.0)[:, None], y_com, [], np.inf, 100)
    'the tracking error RMS grew from 1.01e+06 to 1.5e+08 over the last two windows of 100 samples'
    """
    for e in events:
        if e.get("kind") == "loss-of-control":
            return f"loss of control at t = {float(e['t']):g} s ({e.get('rule', '')})"
    y = np.asarray(y, float)
    y_com = np.asarray(y_com, float)
    if y.ndim == 1:
        y, y_com = y[:, None], y_com[:, None]
    fin = np.isfinite(y) & (np.abs(y) <= y_extreme)
    if fin.any():
        ymax = float(np.max(np.abs(y[fin])))
        if ymax > y_limit:
            return f"max |y| = {ymax:.3g} beyond y_limit = {y_limit:.3g}"
    window = max(1, int(window))
    if y.shape[0] >= 2 * window:
        e = y_com - y
        ok = np.all(np.isfinite(e), axis=1)

        def rms(a, mask):
            return float(np.sqrt(np.mean(np.sum(a[mask] ** 2, axis=1)))) if mask.any() else 0.0

        last, prev = slice(-window, None), slice(-2 * window, -window)
        e_last, e_prev = rms(e[last], ok[last]), rms(e[prev], ok[prev])
        c_last = rms(y_com[last], ok[last])
        if e_last > 2.0 * e_prev and e_last > c_last:
            return (f"the tracking error RMS grew from {e_prev:.3g} to {e_last:.3g} over the "
                    f"last two windows of {window} samples")
    return None
