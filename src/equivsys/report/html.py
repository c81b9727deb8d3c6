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

__all__ = ["COLOURS", "render_report", "verdict_figure"]

#: Row background per verdict.
COLOURS = {"reproduced": "#d4f4d4", "explained": "#fff1c2", "open": "#f9d0d0",
           "info": "#eeeeee"}


def _png_uri(data: bytes) -> str:
    return "data:image/png;base64," + base64.b64encode(data).decode("ascii")


def verdict_figure(counts: Mapping[str, Mapping[str, int]]) -> bytes:
    """A bar chart of the verdict counts per target, as PNG bytes.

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
    fig = Figure(figsize=(6, 2.6), layout="constrained")
    ax = fig.subplots()
    targets = list(counts)
    left = [0] * len(targets)
    for v, colour in COLOURS.items():
        widths = [counts[t].get(v, 0) for t in targets]
        ax.barh(targets, widths, left=left, color=colour, edgecolor="grey", label=v)
        left = [a + b for a, b in zip(left, widths, strict=True)]
    ax.set_xlabel("table rows")
    ax.invert_yaxis()
    ax.legend(ncols=4, fontsize=8, loc="lower right")
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=100)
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
