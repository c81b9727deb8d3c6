"""One self-contained ``report.html`` of a reproduction: tables coloured by verdict, figures
inlined as data URIs, and the errata next to the rows they explain.

This module only formats and draws: the verdicts come from
:mod:`equivsys.reproduce.verdicts` (passed in as plain data).
"""

from __future__ import annotations

import base64
import html
import io
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

from matplotlib.figure import Figure

from equivsys.io import atomic_write_text

__all__ = ["COLOURS", "render_report", "verdict_chart", "verdict_figure"]

#: Row background per verdict.
COLOURS = {"reproduced": "#d4f4d4", "explained": "#fff1c2", "open": "#f9d0d0",
           "info": "#eeeeee"}


def _png_uri(data: bytes) -> str:
    return "data:image/png;base64," + base64.b64encode(data).decode("ascii")


def verdict_chart(counts: Mapping[str, Mapping[str, int]]) -> Figure:
    """The verdict counts per target: one horizontal bar per table, stacked by verdict.

    Each segment is labelled with its count; the rows axis has integer ticks; the legend,
    of the verdicts that occur only, is outside the plot, below it.

    Parameters
    ----------
    counts : mapping of str to mapping of str to int
        ``counts[target][verdict]``.

    Returns
    -------
    matplotlib.figure.Figure
        The chart.

    Examples
    --------
    >>> fig = verdict_chart({"table-3.2": {"reproduced": 3}})
    >>> [t.get_text() for t in fig.legends[0].get_texts()]
    ['reproduced']
    """
    from matplotlib.ticker import MaxNLocator

    targets = list(counts)
    fig = Figure(figsize=(6.5, 1.2 + 0.4 * len(targets)), layout="constrained")
    ax = fig.subplots()
    left = [0] * len(targets)
    handles = []
    for v, colour in COLOURS.items():
        widths = [int(counts[t].get(v, 0)) for t in targets]
        if not any(widths):
            continue
        bars = ax.barh(targets, widths, left=left, height=0.55, color=colour, edgecolor="grey",
                       label=v)
        ax.bar_label(bars, labels=[str(w) if w else "" for w in widths], label_type="center",
                     fontsize=8)
        handles.append(bars)
        left = [a + b for a, b in zip(left, widths, strict=True)]
    ax.xaxis.set_major_locator(MaxNLocator(integer=True))
    ax.set_xlim(0, max([*left, 1]))
    ax.margins(y=0.3)
    ax.set_xlabel("rows of the table, by verdict")
    ax.invert_yaxis()
    fig.legend(handles=handles, loc="outside lower center", ncols=max(1, len(handles)),
               fontsize=8, frameon=False)
    return fig


def verdict_figure(counts: Mapping[str, Mapping[str, int]]) -> bytes:
    """:func:`verdict_chart` as PNG bytes.

    Parameters
    ----------
    counts : mapping of str to mapping of str to int
        ``counts[target][verdict]``.

    Returns
    -------
    bytes
        The PNG image.

    Examples
    --------
    >>> verdict_figure({"table-3.2": {"reproduced": 3}})[:4]
    b'\\x89PNG'
    """
    buf = io.BytesIO()
    verdict_chart(counts).savefig(buf, format="png", dpi=100)
    return buf.getvalue()


def render_report(path: Path, sections: Sequence[Mapping[str, Any]],
                  errata: Mapping[str, str]) -> Path:
    """Write the report page.

    Parameters
    ----------
    path : Path
        The ``report.html`` to write (atomically).
    sections : sequence of mapping
        One per reproduction target: ``target`` (str), ``title`` (str), ``tables`` (list of
        ``(header, verdicts)`` with :class:`~equivsys.reproduce.verdicts.Verdict`-like rows
        carrying ``cells``, ``verdict``, ``reasons``, ``errata``) and ``figures`` (list of
        PNG paths).
    errata : mapping of str to str
        Erratum title -> its text (shown under the row it explains).

    Returns
    -------
    Path
        ``path``.

    Examples
    --------
    >>> import tempfile
    >>> out = Path(tempfile.mkdtemp()) / "report.html"
    >>> render_report(out, [], {}).name
    'report.html'
    """
    counts = {}
    for s in sections:
        c: dict[str, int] = {}
        for _, rows in s["tables"]:
            for r in rows:
                c[r.verdict] = c.get(r.verdict, 0) + 1
        counts[s["target"]] = c
    e = html.escape
    css = "".join(f"tr.{v} td {{ background: {c}; }}\n" for v, c in COLOURS.items())
    parts = ["<!DOCTYPE html>", "<html lang='en'><head><meta charset='utf-8'>",
             "<title>equivsys: the thesis reproduced</title><style>",
             "body { font-family: sans-serif; max-width: 70em; margin: 2em auto; }",
             "table { border-collapse: collapse; margin: 1em 0; }",
             "td, th { border: 1px solid #bbb; padding: .25em .5em; }",
             "tr.erratum td { background: #fffbe8; font-size: 90%; }", css, "</style></head>",
             "<body><h1>The thesis reproduced, side by side</h1>",
             "<p>Each row is coloured by its verdict: "
             + ", ".join(f"<span style='background:{c}'>{v}</span>" for v, c in COLOURS.items())
             + ". The tolerances are those of <code>equivsys.reproduce.verdicts</code>.</p>"]
    if counts:
        parts.append(f"<img class='figure' alt='verdicts per table' "
                     f"src='{_png_uri(verdict_figure(counts))}'>")
    for s in sections:
        parts.append(f"<h2 id='{e(s['target'])}'>{e(s['title'])}</h2>")
        for header, rows in s["tables"]:
            parts.append("<table><tr>" + "".join(f"<th>{e(h)}</th>" for h in header)
                         + "<th>verdict</th></tr>")
            for r in rows:
                why = "; ".join(r.reasons)
                parts.append(f"<tr class='{e(r.verdict)} row' title='{e(why)}'>"
                             + "".join(f"<td>{e(c)}</td>" for c in r.cells)
                             + f"<td>{e(r.verdict)}</td></tr>")
                for title in dict.fromkeys(r.errata):
                    text = errata.get(title, "")
                    parts.append(f"<tr class='erratum'><td colspan='{len(header) + 1}'>"
                                 f"<b>Erratum: {e(title)}</b><br>{e(text)}</td></tr>")
            parts.append("</table>")
        for fig in s["figures"]:
            parts.append(f"<figure><img class='figure' alt='{e(Path(fig).stem)}' "
                         f"src='{_png_uri(Path(fig).read_bytes())}'>"
                         f"<figcaption>{e(Path(fig).name)}</figcaption></figure>")
    parts.append("</body></html>")
    atomic_write_text(path, "\n".join(parts) + "\n")
    return path
