"""Known probe input: a deterministic excitation the adaptive controller adds to its control.

Pulses or doublets on one input at a time, alternating between the inputs, during a time window
(the ``[probe]`` table of a scenario). :func:`probe_schedule` validates a configuration and
converts its times to sample counts; :func:`probe_value` gives the probe at sample ``k`` by
integer arithmetic on ``k`` alone, so a resumed run continues it exactly. The controller adds
it to the compensator's control, and the applied control ``u = u_comp + probe`` is what the
Kalman estimator and the identifier see (section VI-B MIMO: "pulsing both inputs for both
outputs").
"""

from __future__ import annotations

import numpy as np

__all__ = ["probe_schedule", "probe_value", "PROBE_SHAPES"]


#: Probe pulse shapes: one pulse of ``+a``, or a doublet ``+a`` then ``-a`` (zero mean, no net
#: impulse: a rigid body is moved but not set drifting).
PROBE_SHAPES = ("doublet", "pulse")
_PROBE_KEYS = ("amplitude", "shape", "pulse_s", "period_s", "start_s", "until_s")


def _probe_number(cfg, key, default, lo, strict, what):
    v = cfg.get(key, default)
    ok = (isinstance(v, int | float | np.integer | np.floating) and not isinstance(v, bool)
          and bool(np.isfinite(v)) and (v > lo if strict else v >= lo))
    if not ok:
        raise ValueError(f"probe.{key}: expected {what}, got {v!r}")
    return float(v)


def probe_schedule(probe: dict | None, m: int, dt: float) -> dict | None:
    """Validate a probe configuration and convert its times to sample counts.

    Pulse ``i`` (``i = 0, 1, ...``, one every ``period_s`` from ``start_s``) goes to input
    ``i mod m`` alone, with that input's amplitude: a ``"pulse"`` of ``+a`` for ``pulse_s``,
    or a ``"doublet"`` of ``+a`` for ``pulse_s`` then ``-a`` for ``pulse_s``. The probe acts
    from ``start_s`` up to (not including) ``until_s``. Times are rounded to whole samples.

    Parameters
    ----------
    probe : dict or None
        ``amplitude`` (number, or one number per input, >= 0; default 0 = off), ``shape``
        (``"doublet"``, default, or ``"pulse"``), ``pulse_s`` (> 0, at least one sample;
        default 1.0), ``period_s`` (time between pulse starts, at least one pulse (doublet:
        two) long; default 10.0), ``start_s`` (>= 0, default 0.0), ``until_s`` (> start_s,
        default: never stops).
    m : int
        Number of inputs.
    dt : float
        Sample period, s.

    Returns
    -------
    dict or None
        The schedule (the values above plus ``pulse_n``, ``period_n``, ``start_k`` and
        ``until_k`` in samples, ``until_k = -1`` for never), or None when the probe is off.

    Raises
    ------
    ValueError
        A bad value; the message names the key (``probe.<key>``) and what was expected.

    Examples
    --------
    >>> s = probe_schedule({"amplitude": [0.1, 0.2], "pulse_s": 1.0, "period_s": 5.0,
    ...                     "until_s": 20.0}, 2, 0.05)
    >>> s["pulse_n"], s["period_n"], s["start_k"], s["until_k"]
    (20, 100, 0, 400)
    >>> probe_schedule({"amplitude": 0.0}, 2, 0.05) is None
    True
    >>> probe_schedule({"amplitude": 0.1, "pulse_s": 3.0, "period_s": 5.0}, 1, 0.05)
    Traceback (most recent call last):
    ...
    ValueError: probe.period_s: expected >= 6 s (two pulse_s: a doublet), got 5.0
    """
    if probe is None:
        return None
    if not isinstance(probe, dict):
        raise ValueError(f"probe: expected a table (dict) of {', '.join(_PROBE_KEYS)}, "
                         f"got {type(probe).__name__}")
    for key in probe:
        if key not in _PROBE_KEYS:
            raise ValueError(f"probe.{key}: unknown key (expected one of "
                             f"{', '.join(_PROBE_KEYS)})")
    a = probe.get("amplitude", 0.0)
    try:
        amp = np.asarray(a, dtype=float)
    except (TypeError, ValueError):
        amp = np.array([np.nan])
    if amp.ndim == 0:
        amp = np.full(m, float(amp))
    if (isinstance(a, bool) or amp.shape != (m,) or not np.all(np.isfinite(amp))
            or np.any(amp < 0)):
        what = "a number >= 0" + (f" or {m} numbers >= 0 (one per input)" if m > 1 else "")
        raise ValueError(f"probe.amplitude: expected {what}, got {a!r}")
    shape = probe.get("shape", "doublet")
    if shape not in PROBE_SHAPES:
        raise ValueError(f"probe.shape: expected one of {', '.join(PROBE_SHAPES)}, "
                         f"got {shape!r}")
    pulse_s = _probe_number(probe, "pulse_s", 1.0, 0.0, True, "a number > 0, s")
    period_s = _probe_number(probe, "period_s", 10.0, 0.0, True, "a number > 0, s")
    start_s = _probe_number(probe, "start_s", 0.0, 0.0, False, "a number >= 0, s")
    until = probe.get("until_s")
    until_s = (float("inf") if until is None else
               _probe_number(probe, "until_s", None, start_s, True, f"a number > start_s "
                             f"= {start_s:g}, s"))
    pulse_n = int(round(pulse_s / dt))
    if pulse_n < 1:
        raise ValueError(f"probe.pulse_s: expected at least one sample period ({dt:g} s), "
                         f"got {pulse_s!r}")
    per_pulse = 2 if shape == "doublet" else 1
    period_n = int(round(period_s / dt))
    if period_n < per_pulse * pulse_n:
        what = "two pulse_s: a doublet" if per_pulse == 2 else "pulse_s"
        raise ValueError(f"probe.period_s: expected >= {per_pulse * pulse_s:g} s ({what}), "
                         f"got {period_s!r}")
    start_k = int(round(start_s / dt))
    until_k = -1 if until is None else int(round(until_s / dt))
    if until_k != -1 and until_k <= start_k:
        raise ValueError(f"probe.until_s: expected at least one sample after start_s "
                         f"= {start_s:g}, got {until_s!r}")
    if not np.any(amp > 0):
        return None
    return {"amplitude": amp, "shape": shape, "pulse_s": pulse_s, "period_s": period_s,
            "start_s": start_s, "until_s": until_s, "pulse_n": pulse_n, "period_n": period_n,
            "start_k": start_k, "until_k": until_k}


def probe_value(schedule: dict | None, k: int) -> np.ndarray | None:
    """The probe added to the control at sample ``k``.

    Parameters
    ----------
    schedule : dict or None
        From :func:`probe_schedule`.
    k : int
        Sample index (controller time ``k dt``).

    Returns
    -------
    ndarray, shape (m,), or None
        The probe (zero between pulses) while the schedule is on; None outside it.

    Examples
    --------
    >>> s = probe_schedule({"amplitude": 0.5, "pulse_s": 0.1, "period_s": 0.4}, 2, 0.1)
    >>> [probe_value(s, k).tolist() for k in range(6)]
    [[0.5, 0.0], [-0.5, 0.0], [0.0, 0.0], [0.0, 0.0], [0.0, 0.5], [0.0, -0.5]]
    """
    if schedule is None:
        return None
    j = k - schedule["start_k"]
    if j < 0 or 0 <= schedule["until_k"] <= k:
        return None
    amp = schedule["amplitude"]
    out = np.zeros(amp.size)
    n, phase = divmod(j, schedule["period_n"])
    i = n % amp.size
    if phase < schedule["pulse_n"]:
        out[i] = amp[i]
    elif schedule["shape"] == "doublet" and phase < 2 * schedule["pulse_n"]:
        out[i] = -amp[i]
    return out
