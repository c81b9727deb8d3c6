"""The reproduction page (``reproduction.md``, the repository's docs/reproduction.md): every
judged row of every reproduction with its thesis value, our value, tolerance and verdict.

``equivsys reproduce all`` writes it next to the target pages. Rows come from the pages the run
just wrote (Tables 3.2, 4.1, 4.2 and the chapter VI page, judged by
:func:`equivsys.reproduce.verdicts.verdicts`) and from the chapter III studies run on their
``--quick`` grids (the findings of :mod:`equivsys.studies.builtin`, judged by
:func:`equivsys.reproduce.verdicts.finding_verdict`). Our values are printed as
:func:`equivsys.reproduce.verdicts.format_ours` rounds them, so the page does not depend on the
machine; :func:`readme_block` is the README's summary of the same rows.
"""

from __future__ import annotations

import re
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from equivsys.io import atomic_write_text
from equivsys.report.tables import markdown_table
from equivsys.reproduce.verdicts import (
    VERDICTS,
    finding_verdict,
    format_ours,
    tolerance_text,
    verdicts,
)

__all__ = ["PageRow", "page_rows", "page_markdown", "readme_block", "quick_studies",
           "write_page", "README_BEGIN", "README_END"]

#: The README's generated block lies between these two lines.
README_BEGIN = "<!-- reproduction summary: written by `equivsys reproduce all` -->"
README_END = "<!-- end of the reproduction summary -->"

#: Target -> (chapter, title prefix of its rows).
_TARGETS = {"table-3.2": ("III", "Table 3.2"), "table-4.1": ("IV", "Table 4.1"),
            "table-4.2": ("IV", "Table 4.2"), "chapter-6": ("VI", "")}
_CHAPTERS = {"III": "Chapter III — identification", "IV": "Chapter IV — realization",
             "VI": "Chapter VI — adaptive examples"}
_COLUMN = {"calls (ours)": "function calls", "residual J (ours)": "residual J"}


@dataclass(frozen=True)
class PageRow:
    """One row of the reproduction page.

    Parameters
    ----------
    chapter : str
        Thesis chapter (``"III"``, ``"IV"``, ``"VI"``).
    result : str
        What is compared.
    thesis, ours, tolerance, verdict : str
        The cells (verdict one of :data:`~equivsys.reproduce.verdicts.VERDICTS`).
    command : str
        The command that computes it.

    Examples
    --------
    >>> PageRow("III", "alpha", ".9040", "0.9039", "±0.002", "reproduced", "x").verdict
    'reproduced'
    """

    chapter: str
    result: str
    thesis: str
    ours: str
    tolerance: str
    verdict: str
    command: str


_TINY = re.compile(r"(?<![\w.])\d(?:\.\d+)?e-(\d+)")


def _stable(text: str) -> str:
    """A study's own words with the values below 1e-4 (the floor of e_p in %, set by float
    noise) printed as the bound."""
    return _TINY.sub(lambda m: "< 1e-4" if int(m.group(1)) >= 5 else m.group(0), text)


def quick_studies() -> list:
    """Run every chapter III study on its ``--quick`` grid, in this process, writing nothing.

    Returns
    -------
    list of StudyResult
        In :func:`equivsys.studies.list_studies` order.

    Examples
    --------
    >>> len(quick_studies())  # doctest: +SKIP
    11
    """
    from equivsys.studies import list_studies, run_study

    return [run_study(name, quick=True, workers=1) for name in list_studies()]


def page_rows(pages: Mapping[str, str], studies: Sequence[Any]) -> list[PageRow]:
    """The judged rows of one run's pages and studies, in thesis order.

    Parameters
    ----------
    pages : mapping of str to str
        Target -> its Markdown page (targets outside Tables 3.2, 4.1, 4.2 and chapter-6 are
        ignored: chapter-6 embeds Table 6.1).
    studies : sequence of StudyResult
        The quick-grid studies (:func:`quick_studies`).

    Returns
    -------
    list of PageRow
        One per judged (row, column) of the pages and one per study finding.

    Examples
    --------
    >>> page = "| parameter | thesis | equivsys |\\n|---|---|---|\\n| alpha | 0.9040 | 0.90391 |"
    >>> page_rows({"table-3.2": page}, [])[0].ours
    '0.9039'
    """
    rows = []
    for target, (chapter, title) in _TARGETS.items():
        if target not in pages:
            continue
        for _, judged in verdicts(target, pages[target]):
            for v in judged:
                for tol, verdict, ours, thesis in v.parts:
                    if tol.target != target:
                        continue  # Table 6.1 in full repeats the VI-B rows
                    name = f"{title} {tol.row}".strip()
                    if len(v.parts) > 1:
                        name += f": {_COLUMN.get(tol.ours, tol.ours)}"
                    how = tolerance_text(tol)
                    if tol.erratum:
                        how += f" (erratum: {tol.erratum})"
                    elif tol.where and verdict != "reproduced":
                        how += f" ({tol.where})"
                    rows.append(PageRow(chapter, name, thesis, format_ours(tol, ours, thesis),
                                        how, verdict, f"`equivsys reproduce {target}`"))
    for res in studies:
        st = res.study
        for f in res.findings:
            how = f"{f['kind']}; {f['setting']}" if f["setting"] else f["kind"]
            rows.append(PageRow("III", f"study {st.name} (fig {st.figure})", f["thesis"],
                                _stable(f["ours"]), how, finding_verdict(f["holds"]),
                                f"`equivsys study {st.name} --quick`"))
    order = list(_CHAPTERS)
    return sorted(rows, key=lambda r: order.index(r.chapter))


def _esc(cell: str) -> str:
    return cell.replace("|", "\\|")


def _counts(rows: Sequence[PageRow]) -> dict[str, int]:
    return {v: sum(r.verdict == v for r in rows) for v in VERDICTS}


def _count_line(rows: Sequence[PageRow]) -> str:
    c = _counts(rows)
    return (f"{len(rows)} rows: {c['reproduced']} reproduced, {c['explained']} explained, "
            f"{c['open']} open, {c['info']} info (the quick grid cannot tell)")


def page_markdown(rows: Sequence[PageRow]) -> str:
    """The reproduction page.

    Parameters
    ----------
    rows : sequence of PageRow
        :func:`page_rows`.

    Returns
    -------
    str
        Markdown.

    Examples
    --------
    >>> page_markdown([PageRow("IV", "r", "1", "1", "equal", "reproduced", "c")])[:21]
    '# Reproduction status'
    """
    out = ["# Reproduction status", "",
           "Written by `equivsys reproduce all --out DIR` (`DIR/reproduction.md`); do not edit: "
           "`tests/reproduction/test_reproduction_page.py` regenerates it and compares. Every "
           "tolerance and verdict rule is the table of `equivsys.reproduce.verdicts`: "
           "*reproduced* within the tolerance, *explained* outside it with the erratum or "
           "page that accounts for the gap (docs/errata.md, docs/chapter6.md), *open* "
           "outside it unexplained, *info* when the grid cannot decide.", "",
           "Our values are rounded one decade finer than their tolerance (±.03 -> .001) and "
           "judged as printed; residuals at the optimizers' rounding floor are printed as a "
           "bound, uncompared call counts to one significant digit. The chapter III study rows "
           "come from the studies' `--quick` grids (`equivsys study NAME --quick`), not the "
           "full grids of docs/studies.md; their values below 1e-4 (% of e_p, float noise) "
           "are printed as the bound.", "",
           f"**{_count_line(rows)}.**", ""]
    for chapter, heading in _CHAPTERS.items():
        mine = [r for r in rows if r.chapter == chapter]
        if not mine:
            continue
        out += [f"## {heading}", "", _count_line(mine) + ".", "",
                markdown_table(["result", "thesis", "equivsys", "tolerance", "verdict",
                                "command"],
                               [[_esc(r.result), _esc(r.thesis), _esc(r.ours),
                                 _esc(r.tolerance), r.verdict, r.command] for r in mine]), ""]
    out += ["Where the thesis cannot be reached, the explanations are in docs/errata.md, "
            "docs/chapter6.md (chapter VI), docs/studies.md (chapter III) and "
            "docs/realization.md (chapter IV); results checked by the test suite only "
            "(chapter V gains, section III-D) are listed in those pages.", ""]
    return "\n".join(out)


def readme_block(rows: Sequence[PageRow]) -> str:
    """The README's reproduction summary: verdict counts per chapter and the rows not
    reproduced, between :data:`README_BEGIN` and :data:`README_END`.

    Parameters
    ----------
    rows : sequence of PageRow
        :func:`page_rows`.

    Returns
    -------
    str
        Markdown, markers included.

    Examples
    --------
    >>> readme_block([]).splitlines()[0] == README_BEGIN
    True
    """
    table = []
    for chapter in _CHAPTERS:
        c = _counts([r for r in rows if r.chapter == chapter])
        table.append([chapter, *(c[v] for v in VERDICTS)])
    c = _counts(rows)
    table.append(["all", *(c[v] for v in VERDICTS)])
    missed = [[_esc(r.result), _esc(r.thesis), _esc(r.ours), _esc(r.tolerance), r.verdict]
              for r in rows
              if r.verdict in ("open", "explained") and r.chapter != "III"]
    out = [README_BEGIN, "", markdown_table(["chapter", *VERDICTS], table), "",
           "Not reproduced outside chapter III (the chapter III trends are on the page):", "",
           markdown_table(["result", "thesis", "equivsys", "tolerance", "verdict"], missed),
           "", README_END]
    return "\n".join(out)


def write_page(out: Path, pages: Mapping[str, str], studies: Sequence[Any] | None = None
               ) -> Path:
    """Write ``out / "reproduction.md"`` and ``out / "readme-summary.md"`` (atomically).

    Parameters
    ----------
    out : Path
        The reproduction's output folder.
    pages : mapping of str to str
        Target -> the Markdown text its function returned.
    studies : sequence of StudyResult, optional
        Quick-grid studies (run here when not given).

    Returns
    -------
    Path
        The page.

    Examples
    --------
    >>> write_page(Path("/tmp/repro"), pages)  # doctest: +SKIP
    """
    rows = page_rows(pages, quick_studies() if studies is None else studies)
    out = Path(out)
    atomic_write_text(out / "readme-summary.md", readme_block(rows) + "\n")
    path = out / "reproduction.md"
    atomic_write_text(path, page_markdown(rows))
    return path
