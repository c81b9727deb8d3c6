"""Table 6.1 and the VI-B part of the chapter VI report (figs VI-6 to VI-10).

:func:`table_6_1` runs the seven columns of Table 6.1 -- compensators designed on the exact
truncated models (1, 2, 3 modes), on the IMLMS-built models (2, 3 modes, one run of
``spacecraft-model-building``, windows 50-100 and 100-150) and on plain-LMS models (orders 4 and
6, ``spacecraft-lms-2``/``-3``, window 50-100) -- and writes the side-by-side table (thesis
value, equivsys value, difference, tolerance, verdict: :mod:`equivsys.reproduce.verdicts`).
:func:`calibrate` reruns the documented search over design weights and sigma_c normalization
(docs/chapter6.md, Calibration): the thesis states neither. The VI-B section of the chapter VI
report is :mod:`equivsys.reproduce.vi_b`.
"""

from __future__ import annotations

import itertools
from pathlib import Path

import numpy as np

from equivsys.io import atomic_write_text
from equivsys.reproduce.verdicts import TABLE_6_1, chapter6_row

__all__ = ["table_6_1", "table_6_1_values", "run_table_6_1", "calibrate", "THESIS_6_1",
           "SCENARIOS"]

#: Table 6.1's normalized command-following errors, by column (the table of tolerances,
#: :data:`equivsys.reproduce.verdicts.TABLE_6_1`).
THESIS_6_1 = dict(TABLE_6_1)


def _s_roots(poles, dt: float) -> list[complex]:
    return [complex(np.log(complex(*p)) / dt) for p in poles]


#: Table 6.1 column (or run) -> scenario.
SCENARIOS = {"exact-1": "spacecraft-exact-1", "exact-2": "spacecraft-exact-2",
             "exact-3": "spacecraft-exact-3", "model-building": "spacecraft-model-building",
             "LMS-2": "spacecraft-lms-2", "LMS-3": "spacecraft-lms-3"}


def run_table_6_1() -> dict:
    """Run the scenarios behind Table 6.1 (one run of each, see :data:`SCENARIOS`).

    Returns
    -------
    dict
        ``{key of SCENARIOS: Result}``.

    Examples
    --------
    >>> sorted(run_table_6_1())  # doctest: +SKIP
    ['LMS-2', 'LMS-3', 'exact-1', 'exact-2', 'exact-3', 'model-building']
    """
    from equivsys.scenarios import load_scenario, run_scenario

    return {k: run_scenario(load_scenario(name)) for k, name in SCENARIOS.items()}


def table_6_1_values(results: dict | None = None) -> dict:
    """The seven columns: sigma_c, loop stability and identified roots per column.

    Parameters
    ----------
    results : dict, optional
        The runs of :func:`run_table_6_1` (run here when not given).

    Returns
    -------
    dict
        ``{column: {"sigma_c", "stable", "max_abs_z", "roots"}}`` (roots: continuous
        equivalents ``ln z / T`` of the identified modes, where a model was identified).

    Examples
    --------
    >>> v = table_6_1_values()  # doctest: +SKIP
    >>> sorted(v)  # doctest: +SKIP
    ['IMLMS-2', 'IMLMS-3', 'LMS-2', 'LMS-3', 'exact-1', 'exact-2', 'exact-3']
    """
    res = results if results is not None else run_table_6_1()
    out = {}
    for k in (1, 2, 3):
        r = res[f"exact-{k}"]
        out[f"exact-{k}"] = {"sigma_c": r.metrics["sigma_c"],
                             "stable": r.metrics["final_loop_stable"],
                             "max_abs_z": r.metrics["closed_loop_max_abs_z"], "roots": []}
    mb = res["model-building"]
    adds = [e for e in mb.events if e["kind"] == "add-mode"]
    dt = 1.0 / mb.scenario.data["sampling"]["rate_hz"]
    for i, (tag, win) in enumerate((("IMLMS-2", "50_100s"), ("IMLMS-3", "100_150s"))):
        roots = _s_roots(adds[i]["identified_poles"], dt) if i < len(adds) else []
        out[tag] = {"sigma_c": mb.metrics[f"sigma_c_{win}"],
                    "stable": mb.metrics["final_loop_stable"] if i == 1 else None,
                    "max_abs_z": mb.metrics["closed_loop_max_abs_z"] if i == 1 else None,
                    "roots": roots}
    for k in (2, 3):
        r = res[f"LMS-{k}"]
        ups = [e for e in r.events if e["kind"] == "update-model"]
        roots = _s_roots(ups[0]["identified_poles"], dt) if ups else []
        out[f"LMS-{k}"] = {"sigma_c": r.metrics["sigma_c_50_100s"],
                           "stable": r.metrics["final_loop_stable"],
                           "max_abs_z": r.metrics["closed_loop_max_abs_z"], "roots": roots,
                           "pole_zero_issues": ups[0].get("pole_zero_issues", []) if ups
                           else []}
    return out


def _fmt_roots(roots) -> str:
    up = [r for r in roots if r.imag >= 0]
    return ", ".join(f"{r.real:.3f}{r.imag:+.3f}j" for r in up) or "-"


def table_6_1(out: Path, values: dict | None = None) -> str:
    """Run Table 6.1 and write ``out/"table-6.1.md"`` (atomically).

    Parameters
    ----------
    out : Path
        Output folder (created if needed).
    values : dict, optional
        :func:`table_6_1_values` output (computed when not given).

    Returns
    -------
    str
        The Markdown table: thesis value, equivsys value, difference, verdict per column.

    Examples
    --------
    >>> md = table_6_1(Path("/tmp/t61"))  # doctest: +SKIP
    """
    vals = values if values is not None else table_6_1_values()
    lines = ["# Table 6.1: normalized command-following error sigma_c", "",
             "Setting (one for every column, research/recalibrate_table_6_1.py): rho_C = 550 "
             "on y for every design model with a flexible mode, 100 for the rigid-only one, "
             "rho_K = 1e3, Qu = 1, sigma_c = RMS(y_com - y) / (2 y_amp) over the 50 units "
             "since the last compensator change; the model-building run without the "
             "current-model install check.", "",
             "| column | thesis | equivsys | difference | tolerance | verdict | loop stable | "
             "identified roots (s) |", "|---|---|---|---|---|---|---|---|"]
    for col in THESIS_6_1:
        v = vals[col]
        st = "-" if v["stable"] is None else ("yes" if v["stable"] else "NO")
        cells = chapter6_row(col, v["sigma_c"], target="table-6.1")
        lines.append("| " + " | ".join([*cells, st, _fmt_roots(v["roots"])]) + " |")
    md = "\n".join(lines) + "\n"
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    atomic_write_text(out / "table-6.1.md", md)
    return md


def _exact_sigma(rho: float, rho_f: float, k: int, norm: float, t0: float) -> float:
    from equivsys.design import design_compensator
    from equivsys.models import discretize
    from equivsys.scenarios import load_scenario
    from equivsys.scenarios.build import build_command, continuous_plant, design_model
    from equivsys.scenarios.closed_loop import closed_loop_poles
    from equivsys.sim.loop import simulate
    from equivsys.sim.plants import Plant
    from equivsys.sim.signals import sample_times

    sc = load_scenario(f"spacecraft-exact-{k}")
    ss = continuous_plant(sc)
    dm = design_model(sc)
    comp = design_compensator(dm.A, dm.B, dm.H, rho_f, rho)
    d = discretize(ss, 0.05)
    if np.max(np.abs(closed_loop_poles(d.A, d.B, d.H, comp))) >= 1.0:
        return float("inf")
    t = sample_times(20.0, 50.0)
    rec = simulate(Plant(ss, 0.05), comp, build_command(sc, t, 1))
    w = rec.t >= t0
    return float(np.sqrt(np.mean((rec.y_com[w] - rec.y[w]) ** 2)) / norm)


def calibrate(out: Path) -> str:
    """The documented Table 6.1 calibration search; writes ``out/"calibration-6.1.md"``.

    Grid: output weight rho_C in {30, 100, 300, 1000, 3000}, filter weight rho_K in
    {10, 100, 1000}, sigma_c divisor y_amp or 2 y_amp, window from rest or after the first
    5 units; exact truncated models (the columns the weights alone decide). Score: the sum
    of squared deviations from .182 / .126 / .083, infinite for an unstable loop. The chosen
    setting must also keep the IMLMS and LMS runs stable (checked by the Table 6.1 tests).

    Parameters
    ----------
    out : Path
        Output folder.

    Returns
    -------
    str
        Markdown table of the grid, best first.
    """
    target = np.array([THESIS_6_1["exact-1"], THESIS_6_1["exact-2"], THESIS_6_1["exact-3"]])
    rows = []
    for rho, rho_f, (nname, div), t0 in itertools.product(
            (30.0, 100.0, 300.0, 1000.0, 3000.0), (10.0, 100.0, 1000.0),
            (("y_amp", 0.5), ("2y_amp", 1.0)), (0.0, 5.0)):
        s = np.array([_exact_sigma(rho, rho_f, k, div, t0) for k in (1, 2, 3)])
        score = float(np.sum((s - target) ** 2)) if np.all(np.isfinite(s)) else float("inf")
        rows.append((score, rho, rho_f, nname, t0, s))
    rows.sort(key=lambda r: r[0])
    lines = ["# Table 6.1 calibration (exact columns)", "",
             "| score | rho_C | rho_K | normalization | window from | exact-1 | exact-2 | "
             "exact-3 |", "|---|---|---|---|---|---|---|---|"]
    for score, rho, rho_f, nname, t0, s in rows:
        lines.append(f"| {score:.4g} | {rho:g} | {rho_f:g} | {nname} | {t0:g} | "
                     + " | ".join(f"{v:.3f}" for v in s) + " |")
    md = "\n".join(lines) + "\n"
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    atomic_write_text(out / "calibration-6.1.md", md)
    return md
