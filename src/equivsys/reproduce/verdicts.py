"""The one table of reproduction tolerances, and the verdict of every reproduced row.

Each entry of :data:`TOLERANCES` names a reproduction target, the first cell of a row of its
Markdown table, the columns holding equivsys's and the thesis's values, and the rule:

* ``"abs"`` — reproduced when ``|ours - thesis| <= tol`` (every number of a matrix cell);
* ``"at-most"`` — reproduced when ``ours <= thesis * (1 + tol)`` (a residual the thesis's
  optimizer left larger);
* ``"explained"`` — not comparable, with the erratum of ``docs/errata.md`` that says why.

A row with no entry is shown for information only. :func:`verdicts` scores the tables of a
reproduction's Markdown text; :mod:`equivsys.report.html` colours the rows by these verdicts.
"""

from __future__ import annotations

import re
from dataclasses import dataclass

__all__ = ["Tolerance", "Verdict", "TOLERANCES", "VERDICTS", "verdicts", "parse_tables"]

#: The verdicts, best first: reproduced, explained by an erratum, outside its tolerance, or
#: shown for information (no tolerance).
VERDICTS = ("reproduced", "explained", "open", "info")


@dataclass(frozen=True)
class Tolerance:
    """How one row of one reproduction is judged.

    Parameters
    ----------
    target : str
        Reproduction target (``equivsys reproduce TARGET``), e.g. ``"table-3.2"``.
    row : str
        First cell of the row.
    ours : str
        Header of the column with equivsys's value.
    thesis : str
        Header of the column with the thesis's value.
    rule : {"abs", "at-most", "explained"}
        The comparison (module docstring).
    tol : float
        Absolute tolerance (``"abs"``) or relative margin (``"at-most"``); unused for
        ``"explained"``.
    erratum : str
        Title of the ``docs/errata.md`` entry that explains the row (empty when none).

    Examples
    --------
    >>> Tolerance("table-3.2", "alpha", "equivsys", "thesis", "abs", 0.002).rule
    'abs'
    """

    target: str
    row: str
    ours: str
    thesis: str
    rule: str
    tol: float = 0.0
    erratum: str = ""


_CALLS = "Table 4.1/4.2 function calls are not comparable counts"
_NEWTON = ("Table 4.2: the partitioned Newton residual 7.36e-7 lies below the partitioned "
           "cost's minimum")
_REFIT = ("Eqs 4.64-4.66: the printed partitioned-linear refit comes from data without the "
          "0.1 s term")

#: Every tolerance of the reproduction, one entry per judged row (section numbers of the
#: thesis in the row names; acceptance of Table 3.2 as in section III-A-1).
TOLERANCES: tuple[Tolerance, ...] = (
    Tolerance("table-3.2", "alpha", "equivsys", "thesis", "abs", 0.002),
    Tolerance("table-3.2", "beta", "equivsys", "thesis", "abs", 0.003),
    Tolerance("table-3.2", "e_p (eq 3.7, RSS), %", "equivsys", "thesis", "abs", 0.1),
    *(Tolerance(t, m, "calls (ours)", "calls (thesis)", "explained", erratum=_CALLS)
      for t in ("table-4.1", "table-4.2")
      for m in ("SDFP", "partitioned SDFP", "partitioned Newton, analytical gradients")),
    Tolerance("table-4.1", "partitioned linear least squares", "calls (ours)",
              "calls (thesis)", "abs", 0.0),
    *(Tolerance("table-4.1", m, "residual J (ours)", "J (thesis)", "at-most", 0.0)
      for m in ("SDFP", "partitioned SDFP", "partitioned Newton, analytical gradients",
                "partitioned linear least squares")),
    Tolerance("table-4.1", "B (eq 4.61)", "ours", "thesis", "abs", 1e-6),
    Tolerance("table-4.1", "H (eq 4.62)", "ours", "thesis", "abs", 1e-6),
    Tolerance("table-4.2", "partitioned linear least squares", "calls (ours)",
              "calls (thesis)", "abs", 0.0),
    Tolerance("table-4.2", "SDFP", "residual J (ours)", "J (thesis)", "at-most", 0.01),
    Tolerance("table-4.2", "partitioned SDFP", "residual J (ours)", "J (thesis)", "at-most",
              0.01),
    Tolerance("table-4.2", "partitioned Newton, analytical gradients", "residual J (ours)",
              "J (thesis)", "explained", erratum=_NEWTON),
    Tolerance("table-4.2", "partitioned linear least squares", "residual J (ours)",
              "J (thesis)", "at-most", 0.01),
    Tolerance("table-4.2", "B (eq 4.64)", "ours (eq 4.63)", "thesis", "abs", 0.01),
    Tolerance("table-4.2", "refit row 2 (eq 4.66)", "ours, 0.1 s term dropped", "thesis",
              "explained", erratum=_REFIT),
)


@dataclass(frozen=True)
class Verdict:
    """The verdict of one table row: its cells, the verdict and the rule that gave it.

    Parameters
    ----------
    cells : tuple of str
        The row as printed.
    verdict : str
        One of :data:`VERDICTS`.
    reasons : tuple of str
        One line per judged column pair (the rule and, for an erratum, its title).
    errata : tuple of str
        Titles of the ``docs/errata.md`` entries that explain the row.

    Examples
    --------
    >>> Verdict(("alpha", "0.9"), "info", (), ()).verdict
    'info'
    """

    cells: tuple[str, ...]
    verdict: str
    reasons: tuple[str, ...]
    errata: tuple[str, ...]


def parse_tables(text: str) -> list[tuple[list[str], list[list[str]]]]:
    """The Markdown tables of a reproduction page, as ``(header, rows)`` pairs.

    Parameters
    ----------
    text : str
        Markdown, as :func:`equivsys.report.tables.markdown_table` writes it.

    Returns
    -------
    list of (list of str, list of list of str)
        Header cells and row cells of each table, in page order.

    Examples
    --------
    >>> parse_tables("| a | b |\\n|---|---|\\n| 1 | 2 |")
    [(['a', 'b'], [['1', '2']])]
    """
    tables = []
    lines = text.splitlines()
    i = 0
    while i < len(lines):
        if lines[i].startswith("|") and i + 1 < len(lines) and lines[i + 1].startswith("|---"):
            header = _cells(lines[i])
            rows = []
            i += 2
            while i < len(lines) and lines[i].startswith("|"):
                rows.append(_cells(lines[i]))
                i += 1
            tables.append((header, rows))
        else:
            i += 1
    return tables


def _cells(line: str) -> list[str]:
    return [c.strip() for c in line.strip().strip("|").split("|")]


_NUMBER = re.compile(r"[-+]?(?:\d+\.?\d*|\.\d+)(?:[eE][-+]?\d+)?")


def _numbers(cell: str) -> list[float] | None:
    if "?" in cell or ".." in cell.replace("...", ""):
        return None  # an illegible value of the thesis
    found = _NUMBER.findall(cell)
    return [float(x) for x in found] if found else None


def _judge(tol: Tolerance, ours: str, thesis: str) -> tuple[str, str]:
    if tol.rule == "explained":
        return "explained", f"{tol.ours} vs {tol.thesis}: explained ({tol.erratum})"
    a, b = _numbers(ours), _numbers(thesis)
    if a is None or b is None or len(a) != len(b):
        return "open", f"{tol.ours} vs {tol.thesis}: not comparable numbers"
    if tol.rule == "abs":
        ok = all(abs(x - y) <= tol.tol for x, y in zip(a, b, strict=True))
        return ("reproduced" if ok else "open",
                f"{tol.ours} vs {tol.thesis}: |difference| <= {tol.tol:g}")
    if tol.rule == "at-most":
        ok = all(x <= y * (1 + tol.tol) for x, y in zip(a, b, strict=True))
        return ("reproduced" if ok else "open",
                f"{tol.ours} vs {tol.thesis}: ours <= thesis x {1 + tol.tol:g}")
    raise ValueError(f"tol: unknown rule {tol.rule!r}")


def verdicts(target: str, text: str) -> list[tuple[list[str], list[Verdict]]]:
    """Every row of every table of one reproduction, with its verdict.

    A row judged by several entries gets the worst of their verdicts (order of
    :data:`VERDICTS`, ``info`` aside).

    Parameters
    ----------
    target : str
        Reproduction target, e.g. ``"table-3.2"``.
    text : str
        Its Markdown page.

    Returns
    -------
    list of (list of str, list of Verdict)
        Per table: the header and the rows' verdicts.

    Examples
    --------
    >>> page = "| parameter | thesis | equivsys |\\n|---|---|---|\\n| alpha | 0.904 | 0.9039 |"
    >>> verdicts("table-3.2", page)[0][1][0].verdict
    'reproduced'
    """
    out = []
    rules = [t for t in TOLERANCES if t.target == target]
    for header, rows in parse_tables(text):
        judged = []
        for row in rows:
            found, reasons, errata = [], [], []
            for tol in rules:
                if row and row[0] == tol.row and tol.ours in header and tol.thesis in header:
                    v, why = _judge(tol, row[header.index(tol.ours)],
                                    row[header.index(tol.thesis)])
                    found.append(v)
                    reasons.append(why)
                    if tol.erratum:
                        errata.append(tol.erratum)
            verdict = max(found, key=VERDICTS.index) if found else "info"
            judged.append(Verdict(tuple(row), verdict, tuple(reasons), tuple(errata)))
        out.append((header, judged))
    return out
