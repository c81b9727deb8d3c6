"""The text summary of one identification (``equivsys identify``): fits, stability, metrics.

It reads the ``fit.json`` content that :func:`equivsys.fit_file.identify_file` writes (its
``summary``), so what the command prints and what the folder holds are the same numbers.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from typing import Any

__all__ = ["fit_text", "summary_lines", "metric_lines"]

#: Fits below this (percent) are printed in scientific notation: the prediction is far worse
#: than the mean of the record.
ABSURD_FIT = -1000.0


def fit_text(value: float | None) -> str:
    """A held-out fit percentage for a person: two decimals, or its size when absurd.

    Parameters
    ----------
    value : float or None
        ``100 (1 - |y - yh| / |y - mean y|)``, percent; ``-inf`` when the prediction
        overflowed, None or NaN when undefined (a constant output).

    Returns
    -------
    str
        ``"93.10 %"``, ``"-4.3e+28 % (far worse than the mean)"``, ``"-inf % (the prediction
        overflows)"`` or ``"undefined (constant output)"``.

    Examples
    --------
    >>> fit_text(93.1), fit_text(-4.29e28), fit_text(float("-inf"))
    ('93.10 %', '-4.3e+28 % (far worse than the mean)', '-inf % (the prediction overflows)')
    """
    if value is None or math.isnan(value):
        return "undefined (constant output)"
    if math.isinf(value):
        return "-inf % (the prediction overflows)"
    if value < ABSURD_FIT:
        return f"{value:.2g} % (far worse than the mean)"
    return f"{value:.2f} %"


def summary_lines(summary: Mapping[str, Any]) -> list[str]:
    """The default summary: one line per output, and a line when the model is unstable.

    Parameters
    ----------
    summary : mapping
        The ``fit.json`` content of :func:`equivsys.fit_file.identify_file`.

    Returns
    -------
    list of str
        Lines to print (indented by two spaces).

    Examples
    --------
    >>> s = {"held_out": {"one_step_fit_percent": {"y": 97.0},
    ...                   "free_run_fit_percent": {"y": -2e9}},
    ...      "stability": {"largest_pole_magnitude": 1.02, "stable": False}}
    >>> for line in summary_lines(s): print(line)
      y: held-out fit 97.00 % one-step, -2e+09 % (far worse than the mean) free run
      the model is unstable (largest |pole| 1.02 >= 1): its free run grows without bound
    """
    held = summary["held_out"]
    lines = [f"  {name}: held-out fit {fit_text(one)} one-step, "
             f"{fit_text(held['free_run_fit_percent'][name])} free run"
             for name, one in held["one_step_fit_percent"].items()]
    stab = summary.get("stability") or {}
    if stab and not stab.get("stable", True):
        z = stab.get("largest_pole_magnitude")
        size = "not finite" if z is None else f"{z:.4g} >= 1"
        lines.append(f"  the model is unstable (largest |pole| {size}): its free run grows "
                     "without bound")
    return lines


def _num(v: Any) -> str:
    if v is None:
        return "-"
    if isinstance(v, bool):
        return "yes" if v else "no"
    if isinstance(v, float):
        return f"{v:.6g}"
    return str(v)


def metric_lines(summary: Mapping[str, Any], timings: Mapping[str, float]) -> list[str]:
    """Every metric of ``fit.json`` and the stage timings (``--verbose``).

    Parameters
    ----------
    summary : mapping
        The ``fit.json`` content of :func:`equivsys.fit_file.identify_file`.
    timings : mapping
        Stage name to wall-clock seconds.

    Returns
    -------
    list of str
        Lines to print.

    Examples
    --------
    >>> s = {"split": {"estimation_samples": 70, "held_out_samples": 30},
    ...      "structure": {"n": 1, "n_beta": 1, "delay": 1, "direct": False},
    ...      "stability": {"largest_pole_magnitude": 0.9, "stable": True},
    ...      "residuals": {"max_lag": 7, "confidence": 0.95, "white": {"y": True},
    ...                    "independent_of_inputs": {"y": {"u": True}}},
    ...      "modes": [], "order_selection": None}
    >>> metric_lines(s, {"fit": 0.01})[-1]
    '  timings: fit 0.010 s'
    """
    sp, st, stab, res = (summary["split"], summary["structure"], summary["stability"],
                         summary["residuals"])
    lines = ["  every metric:",
             f"    samples            {sp['estimation_samples']} estimation, "
             f"{sp['held_out_samples']} held out",
             f"    structure          n {st['n']}, n_beta {st['n_beta']}, delay {st['delay']}, "
             f"direct {_num(st['direct'])}",
             f"    largest |pole|     {_num(stab['largest_pole_magnitude'])} "
             f"(stable {_num(stab['stable'])})"]
    for y, white in res["white"].items():
        indep = ", ".join(f"{u} {_num(ok)}" for u, ok in res["independent_of_inputs"][y].items())
        lines.append(f"    residuals {y}: white {_num(white)}; independent of {indep} "
                     f"(lags <= {res['max_lag']}, {100 * res['confidence']:g} % bounds)")
    for md in summary["modes"]:
        lines.append(f"    mode               |z| {_num(math.hypot(*md['pole']))}, frequency "
                     f"{_num(md['frequency_rad_s'])} rad/s, damping {_num(md['damping'])}")
    sel = summary.get("order_selection")
    if sel:
        lines.append(f"    order selection ({sel['criterion']}): order, AIC, one-step %, "
                     "free-run %")
        for k, n in enumerate(sel["orders"]):
            lines.append(f"      {n:3d}  {_num(sel['aic'][k]):>12s}  "
                         f"{_num(sel['one_step_fit_percent'][k]):>10s}  "
                         f"{_num(sel['free_run_fit_percent'][k]):>10s}")
    lines.append("  timings: " + ", ".join(f"{k} {v:.3f} s" for k, v in timings.items()))
    return lines
