"""Section VI-C side by side with the thesis: rows and figures VI-11 to VI-18 for
``equivsys reproduce chapter-6`` (cases a-d of section VI-C).

Cases: (a) nominal compensator, sensor oscillation s_a = .05 at 3 rad/s; (b) the oscillation
identified by IMLMS at 100 s and kept as a plant mode; (c) the same, classified as sensor noise;
(d) nominal compensator, constant sensor bias s_b = .05. The thesis's results here are
qualitative, so the thesis column holds an acceptance band (the table of
:mod:`equivsys.reproduce.verdicts`) and the verdict says whether the computed value is inside
it. Windows: 105-150 s for a-c (after the change), 5-50 s for d (the first 5 s excluded).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from equivsys.report.figures import save_figure, window_figure
from equivsys.reproduce.verdicts import chapter6_row

__all__ = ["run_vi_c", "vi_c_rows", "vi_c_figures", "CASES"]

#: VI-C case -> scenario.
CASES = {"a": "dutch-roll-oscillation", "b": "dutch-roll-oscillation-added",
         "c": "dutch-roll-oscillation-classified", "d": "dutch-roll-bias"}


def run_vi_c() -> dict:
    """Run the four VI-C cases once.

    Returns
    -------
    dict
        ``{case: Result}`` for the keys of :data:`CASES`.

    Examples
    --------
    >>> sorted(run_vi_c())  # doctest: +SKIP
    ['a', 'b', 'c', 'd']
    """
    from equivsys.scenarios import load_scenario, run_scenario

    return {c: run_scenario(load_scenario(n)) for c, n in CASES.items()}


def vi_c_rows(runs: dict | None = None) -> list[list]:
    """Rows ``[quantity, thesis (band), equivsys, difference, tolerance, verdict]`` of section
    VI-C (bands of :mod:`equivsys.reproduce.verdicts`).

    Parameters
    ----------
    runs : dict, optional
        :func:`run_vi_c` output (computed when not given).

    Returns
    -------
    list of list
        Table rows.

    Examples
    --------
    >>> rows = vi_c_rows()  # doctest: +SKIP
    >>> rows[0][0]  # doctest: +SKIP
    'VI-C identified oscillation frequency (rad/s)'
    """
    runs = runs if runs is not None else run_vi_c()
    m = {c: r.metrics for c, r in runs.items()}
    add = [e for e in runs["b"].events if e["kind"] == "add-mode"]
    dt = 1.0 / runs["b"].scenario.data["sampling"]["rate_hz"]
    w = abs(np.angle(complex(*add[0]["identified_poles"][0]))) / dt if add else float("nan")
    infl = add[0]["control_influence"] if add else float("nan")
    s_b = float(runs["d"].scenario.data["sensor"]["bias"])

    def rms(case, which, win="105_150s"):
        return m[case][f"rms_{which}_error_{win}"]

    pb = rms("b", "plant") / rms("a", "plant") - 1.0
    pc = rms("c", "plant") / rms("a", "plant") - 1.0
    off_p, off_s = m["d"]["offset_plant_5_50s"], m["d"]["offset_sensor_5_50s"]
    return [
        chapter6_row("VI-C identified oscillation frequency (rad/s)", w),
        chapter6_row("VI-C control influence of the identified mode", infl),
        chapter6_row("VI-C case b sensor RMS / case a", rms("b", "sensor") / rms("a", "sensor")),
        chapter6_row("VI-C case b plant RMS change vs a", pb),
        chapter6_row("VI-C case c plant RMS change vs a", pc),
        chapter6_row("VI-C case c sensor RMS / case a", rms("c", "sensor") / rms("a", "sensor")),
        chapter6_row("VI-C case d plant offset / s_b", off_p / s_b),
        chapter6_row("VI-C case d sensor offset / s_b", off_s / s_b, off_p / s_b),
    ]


def vi_c_figures(out: Path, runs: dict | None = None) -> list[Path]:
    """Figures VI-11 to VI-18 as PNG files in ``out`` (plant and sensor output per case).

    Following the plot titles rather than the swapped captions of Figs VI-15/16: VI-15
    is case c's sensor output and VI-16 its plant output.

    Parameters
    ----------
    out : Path
        Output folder.
    runs : dict, optional
        :func:`run_vi_c` output.

    Returns
    -------
    list of Path
        The files written.

    Examples
    --------
    >>> files = vi_c_figures(Path("/tmp/vic"))  # doctest: +SKIP
    """
    runs = runs if runs is not None else run_vi_c()
    figs = [("VI-11", "a", "plant", 100.0), ("VI-12", "a", "sensor", 100.0),
            ("VI-13", "b", "plant", 100.0), ("VI-14", "b", "sensor", 100.0),
            ("VI-15", "c", "sensor", 100.0), ("VI-16", "c", "plant", 100.0),
            ("VI-17", "d", "plant", 0.0), ("VI-18", "d", "sensor", 0.0)]
    what = {"a": "nominal compensator, sensor oscillation",
            "b": "oscillation identified and kept as a plant mode",
            "c": "oscillation classified as sensor noise",
            "d": "nominal compensator, sensor bias"}
    files = []
    for no, case, output, t0 in figs:
        fig = window_figure(runs[case], t0, t0 + 50.0,
                            f"fig {no}: case {case}, {what[case]}: {output} output",
                            output=output)
        files.append(save_figure(fig, Path(out) / f"fig-{no}.png"))
    return files
