"""Whether a closed-loop record diverged: the verdict behind ``closed_loop_stable``.

A record has **diverged** when

* it holds a ``loss-of-control`` event, or
* a finite measurement exceeds ``y_limit`` (readings beyond ``y_extreme``, which the
  controller skipped as extreme, are not evidence: a plant that really went there ends in a
  loss of control), or
* over each of the last two decision windows the tracking error RMS(y_com - y) exceeds twice
  that of the window before it, and also the RMS of the command over that window (an error
  growing past the signal it should follow, window after window: the jump of one window after
  a command step, which a record that ends just after the step shows, is not a divergence).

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

__all__ = ["divergence", "verdict_y_limit", "GROWTH_WINDOWS_VERDICT"]

#: Consecutive decision windows whose tracking error must each exceed twice the one before
#: (module docstring).
GROWTH_WINDOWS_VERDICT = 2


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
    >>> why = divergence(np.exp(t / 20.0)[:, None], y_com, [], np.inf, 100)
    >>> for part in why.split(" over "):
    ...     print(part)
    the tracking error RMS grew from 6.79e+03 to 1.01e+06 to 1.5e+08
    the last 3 windows of 100 samples

    A record that ends just after a command step is not diverged (one window's jump):

    >>> square = np.where((t // 50) % 2 == 0, 1.0, -1.0)[:, None]
    >>> lagged = np.vstack([square[:1], square[:-1]])  # follows the command one sample late
    >>> divergence(lagged[:351], square[:351], [], np.inf, 10) is None
    True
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
    if y.shape[0] >= GROWTH_WINDOWS_VERDICT * window + window:
        e = y_com - y
        ok = np.all(np.isfinite(e), axis=1)

        def rms(a, mask):
            return float(np.sqrt(np.mean(np.sum(a[mask] ** 2, axis=1)))) if mask.any() else 0.0

        n = y.shape[0]
        errs, cmds = [], []
        for i in range(GROWTH_WINDOWS_VERDICT, -1, -1):  # oldest first
            w = slice(n - (i + 1) * window, n - i * window)
            errs.append(rms(e[w], ok[w]))
            cmds.append(rms(y_com[w], ok[w]))
        if all(errs[i] > 2.0 * errs[i - 1] and errs[i] > cmds[i]
               for i in range(1, len(errs))):
            path = " to ".join(f"{v:.3g}" for v in errs)
            return (f"the tracking error RMS grew from {path} over the last "
                    f"{len(errs)} windows of {window} samples")
    return None
