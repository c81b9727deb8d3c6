"""What the ``run`` summary prints beyond the metrics: why an update was refused (with the
``[supervisor]`` key that sets each install check) and sigma_c per merit window beside the
scenario's ``[reference]`` values."""

from __future__ import annotations

import re
from typing import Any

#: Install check (the name its refusal starts with) -> the [supervisor] key that sets it.
CHECK_KEYS = {"current": "current_tol; 1e9: off", "margin": "stability_margin; 0: off",
              "validation": "validate_ratio; 1e9: off",
              "data": "min_updates_per_parameter; 0: off",
              "identified": "identified_check", "gain margin": "gain_margin; 1: off",
              "new mode": "controllability_tol"}

_WINDOW = re.compile(r"sigma_c_(\d+(?:\.\d+)?)_(\d+(?:\.\d+)?)s")


def refusal_lines(events: list[dict], unit: str, most: int = 3) -> list[str]:
    """One line per refused update (the first ``most``), each check named with its key.

    Parameters
    ----------
    events : list of dict
        The run's events (``kind``, ``t``, ``rule``).
    unit : str
        Time unit of ``t`` (``"s"`` or ``"time units"``).
    most : int
        Lines printed before a closing count.

    Returns
    -------
    list of str

    Examples
    --------
    >>> refusal_lines([{"kind": "rejected", "t": 100.0, "rule": "add-mode: current: loop "
    ...                 "with the current design model has radius 1.003 > 1 + 0.0002"}], "s")
    ['    refused at 100 s: add-mode: current: loop with the current design model has radius \
1.003 > 1 + 0.0002 (set by [supervisor] current_tol; 1e9: off)']
    """
    rejected = [e for e in events if e.get("kind") == "rejected"]
    lines = []
    for e in rejected[:most]:
        rule = str(e.get("rule", ""))
        action, _, tests = rule.partition(": ")
        parts = []
        for part in tests.split("; ") if tests else [rule]:
            name = part.split(":")[0]
            key = CHECK_KEYS.get(name)
            parts.append(f"{part} (set by [supervisor] {key})" if key else part)
        text = f"{action}: " + "; ".join(parts) if tests else rule
        lines.append(f"    refused at {float(e['t']):.4g} {unit}: {text}")
    if len(rejected) > most:
        lines.append(f"    and {len(rejected) - most} more refusals (summary.json, events)")
    return lines


def window_line(metrics: dict[str, Any], reference: Any) -> str | None:
    """sigma_c of each ``[merit] windows`` entry, with the thesis's values when
    ``[reference] thesis_sigma_c`` has one per window.

    Parameters
    ----------
    metrics : dict
        The run's metrics (keys ``sigma_c_A_Bs``).
    reference : float, list of float or None
        ``[reference] thesis_sigma_c``.

    Returns
    -------
    str or None
        None when the run has no windows.

    Examples
    --------
    >>> window_line({"sigma_c_0_50s": 0.184, "sigma_c_50_100s": 0.134}, [0.182, 0.131])
    '0-50: 0.184 (thesis 0.182), 50-100: 0.134 (thesis 0.131)'
    """
    wins = sorted((float(m.group(1)), float(m.group(2)), k) for k in metrics
                   if (m := _WINDOW.fullmatch(k)) and metrics[k] is not None)
    if not wins:
        return None
    ref = reference if isinstance(reference, list) and len(reference) == len(wins) else None
    return ", ".join(f"{a:g}-{b:g}: {float(metrics[k]):.4g}"
                     + (f" (thesis {float(ref[i]):g})" if ref else "")
                     for i, (a, b, k) in enumerate(wins))
