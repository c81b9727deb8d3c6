"""Section VI-B side by side with the thesis: rows and figures VI-5 to VI-10 for
``equivsys reproduce chapter-6`` (Table 6.1 and the MIMO variant).

Rows: the seven columns of Table 6.1 (:mod:`equivsys.reproduce.table_6_1`), the IMLMS mode
frequencies, and the MIMO variant (``spacecraft-mimo-exact``, ``spacecraft-mimo``). The
tolerances are those of :mod:`equivsys.reproduce.verdicts`: sigma_c within .03 of the
thesis, IMLMS frequencies within 5 % of the exact ones, the MIMO values within .02 of the
thesis's .038 / .051, or (explained) below the like-with-like SISO column.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from equivsys.report.figures import chain_schematic, save_figure, window_figure
from equivsys.reproduce.table_6_1 import THESIS_6_1, run_table_6_1, table_6_1_values
from equivsys.reproduce.verdicts import chapter6_row

__all__ = ["run_vi_b", "vi_b_rows", "vi_b_figures", "MIMO_SCENARIOS", "THESIS_MODES"]

#: MIMO run -> scenario (the MIMO variant of section VI-B).
MIMO_SCENARIOS = {"mimo-exact": "spacecraft-mimo-exact", "mimo": "spacecraft-mimo"}
#: The Table 6.1 columns whose IMLMS mode frequencies are compared (thesis values and the
#: exact ones in :data:`equivsys.reproduce.verdicts.TOLERANCES`).
THESIS_MODES = ("IMLMS-2", "IMLMS-3")


def run_vi_b() -> dict:
    """Run every VI-B scenario once (Table 6.1 and the MIMO pair).

    Returns
    -------
    dict
        ``{run: Result}`` with the keys of ``table_6_1.SCENARIOS`` and :data:`MIMO_SCENARIOS`.

    Examples
    --------
    >>> sorted(run_vi_b())  # doctest: +SKIP
    ['LMS-2', 'LMS-3', 'exact-1', 'exact-2', 'exact-3', 'mimo', 'mimo-exact', 'model-building']
    """
    from equivsys.scenarios import load_scenario, run_scenario

    runs = run_table_6_1()
    runs.update({k: run_scenario(load_scenario(n)) for k, n in MIMO_SCENARIOS.items()})
    return runs


def mimo_sigma(result, window: str | None = None) -> float:
    """sigma_c per output of a MIMO run: RMS over the outputs / sqrt(r), / (2 y_amp).

    Parameters
    ----------
    result : Result
        A closed-loop run.
    window : str, optional
        Metric window suffix such as ``"100_150s"``; the whole run when not given.

    Returns
    -------
    float
        The per-output value (the SISO sigma_c for r = 1).

    Examples
    --------
    >>> from equivsys.scenarios import load_scenario, run_scenario
    >>> round(mimo_sigma(run_scenario(load_scenario("spacecraft-mimo-exact"))), 3)
    0.102
    """
    if window is None:
        return float(result.metrics["sigma_c_per_output"])
    r = result.record.y.shape[1]
    return float(result.metrics[f"sigma_c_{window}"] / np.sqrt(r))


def vi_b_rows(runs: dict | None = None, values: dict | None = None) -> list[list]:
    """Rows ``[quantity, thesis, equivsys, difference, tolerance, verdict]`` of section VI-B.

    Parameters
    ----------
    runs : dict, optional
        :func:`run_vi_b` output (computed when not given).
    values : dict, optional
        :func:`~equivsys.reproduce.table_6_1.table_6_1_values` of ``runs``.

    Returns
    -------
    list of list
        Table rows.

    Examples
    --------
    >>> rows = vi_b_rows()  # doctest: +SKIP
    >>> rows[0][:2]  # doctest: +SKIP
    ['VI-B Table 6.1 sigma_c, exact-1', '0.182']
    """
    runs = runs if runs is not None else run_vi_b()
    vals = values if values is not None else table_6_1_values(runs)
    rows = [chapter6_row(f"VI-B Table 6.1 sigma_c, {col}", vals[col]["sigma_c"])
            for col in THESIS_6_1]
    for col in THESIS_MODES:
        roots = [r for r in vals[col]["roots"] if r.imag > 0]
        w = float(max(r.imag for r in roots)) if roots else None
        rows.append(chapter6_row(f"VI-B {col} identified mode frequency (rad/unit)", w))
    # like with like: the exact MIMO loop against SISO exact-3, the IMLMS-built one against
    # SISO IMLMS-3 (both over the window after the last change)
    s_ex, s_im = vals["exact-3"]["sigma_c"], vals["IMLMS-3"]["sigma_c"]
    rows.append(chapter6_row("VI-B MIMO sigma_c per output, exact model",
                             mimo_sigma(runs["mimo-exact"]), s_ex))
    rows.append(chapter6_row("VI-B MIMO sigma_c per output, IMLMS-built, 100-150",
                             mimo_sigma(runs["mimo"], "100_150s"), s_im))
    return rows


def vi_b_figures(out: Path, runs: dict | None = None) -> list[Path]:
    """Figures VI-5 to VI-10 as PNG files in ``out``.

    VI-5 the three-mass spacecraft; VI-6 to VI-8 the exact 1-, 2- and 3-mode compensators
    (0-50); VI-9 and VI-10 the model-building run after the first (50-100) and the second
    (100-150) IMLMS mode; plus ``fig-VI-B-mimo.png``, the IMLMS-built MIMO run's first output.

    Parameters
    ----------
    out : Path
        Output folder.
    runs : dict, optional
        :func:`run_vi_b` output.

    Returns
    -------
    list of Path
        The files written.

    Examples
    --------
    >>> files = vi_b_figures(Path("/tmp/vib"))  # doctest: +SKIP
    """
    runs = runs if runs is not None else run_vi_b()
    out = Path(out)
    chain = runs["exact-1"].scenario.data["plant"]["chain"]
    files = [save_figure(chain_schematic(
        chain["masses"], chain["actuators"], "fig VI-5: the flexible spacecraft "
        f"(k = {', '.join(f'{k:g}' for k in chain['springs'])}, zeta {chain['zeta']:g})"),
        out / "fig-VI-5.png")]
    figs = [("VI-6", "exact-1", 0.0, 50.0, "compensator on the exact rigid-body model"),
            ("VI-7", "exact-2", 0.0, 50.0, "exact rigid body + first flexible mode"),
            ("VI-8", "exact-3", 0.0, 50.0, "exact model, all three modes"),
            ("VI-9", "model-building", 50.0, 100.0, "first flexible mode from IMLMS"),
            ("VI-10", "model-building", 100.0, 150.0, "second flexible mode from IMLMS")]
    for no, key, t0, t1, what in figs:
        fig = window_figure(runs[key], t0, t1, f"fig VI-{no[3:]}: {what} ({t0:g}-{t1:g})")
        files.append(save_figure(fig, out / f"fig-{no}.png"))
    fig = window_figure(runs["mimo"], 0.0, 150.0, "VI-B MIMO: IMLMS-built model, output at m2")
    files.append(save_figure(fig, out / "fig-VI-B-mimo.png"))
    return files
