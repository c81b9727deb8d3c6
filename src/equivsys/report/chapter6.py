"""``equivsys reproduce chapter-6``: every chapter VI result beside the thesis's, with figures.

Rows from section VI-A (:mod:`equivsys.report.vi_a`) and, where available, sections VI-B and
VI-C (:mod:`equivsys.report.table_6_1`), written as ``chapter-6.md`` with figures VI-1 to VI-4.
"""

from __future__ import annotations

import importlib
from pathlib import Path

from equivsys.report.io import atomic_write_text
from equivsys.report.tables import markdown_table
from equivsys.report.vi_a import VARIANTS, run_vi_a, vi_a_figures, vi_a_rows

__all__ = ["chapter_6"]


def chapter_6(out: Path) -> str:
    """Run the chapter VI reproductions and write ``out / "chapter-6.md"`` and the figures.

    Parameters
    ----------
    out : Path
        Output folder.

    Returns
    -------
    str
        The Markdown text.
    """
    out = Path(out)
    runs = {n: run_vi_a(n) for n in VARIANTS}
    rows = vi_a_rows(runs)
    figs = vi_a_figures(out, runs)
    text = ["# Chapter VI reproduction", "",
            "Thesis value, equivsys value, difference and verdict. Commands: "
            "`equivsys reproduce chapter-6` (this file), `equivsys reproduce table-6.1`.", "",
            markdown_table(["quantity", "thesis", "equivsys", "difference", "verdict"], rows), ""]
    try:
        mod = importlib.import_module("equivsys.report.table_6_1")
        if hasattr(mod, "chapter_6"):
            text += [mod.chapter_6(out), ""]
    except ImportError:
        pass
    text += ["Figures: " + ", ".join(f.name for f in figs), ""]
    md = "\n".join(text)
    atomic_write_text(out / "chapter-6.md", md)
    return md
