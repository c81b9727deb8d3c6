"""Markdown tables for the reproduction pages and reports: written and read back."""

from __future__ import annotations

import re

__all__ = ["markdown_table", "parse_tables", "cell_numbers"]


def markdown_table(header: list[str], rows: list[list]) -> str:
    """A Markdown table; floats printed with 4 decimals.

    Parameters
    ----------
    header : list of str
        Column titles.
    rows : list of list
        Cells (str, int or float).

    Returns
    -------
    str
        The table, one line per row.

    Examples
    --------
    >>> print(markdown_table(["a", "b"], [[1, 0.5]]))
    | a | b |
    |---|---|
    | 1 | 0.5000 |
    """

    def fmt(v):
        return f"{v:.4f}" if isinstance(v, float) else str(v)

    lines = ["| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
    lines += ["| " + " | ".join(fmt(v) for v in row) + " |" for row in rows]
    return "\n".join(lines)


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


def cell_numbers(cell: str) -> list[float] | None:
    """The numbers of one table cell (None when it holds none, or an illegible value of
    the thesis marked with ``?`` or ``..``).

    Parameters
    ----------
    cell : str
        The cell's text.

    Returns
    -------
    list of float or None
        The numbers, in order.

    Examples
    --------
    >>> cell_numbers("[0, 0.25; 1, 7.5e-1]")
    [0.0, 0.25, 1.0, 0.75]
    """
    if "?" in cell or ".." in cell.replace("...", ""):
        return None  # an illegible value of the thesis
    found = _NUMBER.findall(cell)
    return [float(x) for x in found] if found else None
