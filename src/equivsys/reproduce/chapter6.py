"""``equivsys reproduce chapter-6``: every chapter VI result beside the thesis's, with figures.

One table of rows -- quantity, thesis value, equivsys value, difference, tolerance, verdict --
from section VI-A (:mod:`equivsys.reproduce.vi_a`), VI-B (:mod:`equivsys.reproduce.vi_b`,
including Table 6.1) and VI-C (:mod:`equivsys.reproduce.vi_c`), written as ``chapter-6.md`` with
figures VI-1 to VI-18 (VI-5 is a schematic of the spacecraft) and ``table-6.1.md``. Every
scenario is run once.
"""

from __future__ import annotations

from pathlib import Path

from equivsys.io import atomic_write_text
from equivsys.report.tables import markdown_table
from equivsys.reproduce.table_6_1 import table_6_1, table_6_1_values
from equivsys.reproduce.vi_a import VARIANTS, run_vi_a, vi_a_figures, vi_a_rows
from equivsys.reproduce.vi_b import run_vi_b, vi_b_figures, vi_b_rows
from equivsys.reproduce.vi_c import run_vi_c, vi_c_figures, vi_c_rows

__all__ = ["chapter_6"]

_HEADER = ["quantity", "thesis", "equivsys", "difference", "tolerance", "verdict"]


def chapter_6(out: Path) -> str:
    """Run the chapter VI reproductions and write ``out / "chapter-6.md"`` and the figures.

    Parameters
    ----------
    out : Path
        Output folder (created if needed).

    Returns
    -------
    str
        The Markdown text.

    Examples
    --------
    >>> md = chapter_6(Path("/tmp/ch6"))  # doctest: +SKIP
    >>> md.splitlines()[0]  # doctest: +SKIP
    '# Chapter VI reproduction'
    """
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    runs_a = {n: run_vi_a(n) for n in VARIANTS}
    runs_b = run_vi_b()
    runs_c = run_vi_c()
    vals = table_6_1_values(runs_b)
    figs = vi_a_figures(out, runs_a) + vi_b_figures(out, runs_b) + vi_c_figures(out, runs_c)
    figs.sort(key=lambda p: (len(p.stem), p.stem))
    sections = [("VI-A: restructurable control after an actuator failure",
                 vi_a_rows(runs_a), "docs/chapter6.md#vi-a; docs/errata.md"),
                ("VI-B: model building for a flexible spacecraft",
                 vi_b_rows(runs_b, vals), "docs/chapter6.md#vi-b"),
                ("VI-C: control with sensor noise", vi_c_rows(runs_c),
                 "docs/chapter6.md#vi-c; in VI-C the thesis column is the acceptance band")]
    text = ["# Chapter VI reproduction", "",
            "Thesis value, equivsys value, difference, tolerance and verdict (the table of "
            "`equivsys.reproduce.verdicts`). Commands: "
            "`equivsys reproduce chapter-6` (this file), `equivsys reproduce table-6.1`.", ""]
    for title, rows, where in sections:
        text += [f"## {title}", "", markdown_table(_HEADER, rows), "", f"Explained in {where}.",
                 ""]
    t61 = table_6_1(out, vals).replace("# Table 6.1: ", "## Table 6.1 in full: ", 1)
    text += [t61]
    text += ["## Figures", ""] + [f"![{p.stem}]({p.name})" for p in figs] + [""]
    md = "\n".join(text)
    atomic_write_text(out / "chapter-6.md", md)
    return md
