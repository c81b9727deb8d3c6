"""``report.html`` of ``equivsys reproduce``: the pages just written, judged and inlined.

The verdicts are :func:`equivsys.reproduce.verdicts.verdicts` of each target's Markdown
page; the errata are the entries of the repository's ``docs/errata.md`` (titles only when
equivsys runs from an installed wheel, without the docs folder).
"""

from __future__ import annotations

import re
from collections.abc import Mapping, Sequence
from pathlib import Path

from equivsys.report.html import render_report
from equivsys.reproduce.verdicts import verdicts

__all__ = ["write_report", "read_errata"]

_ERRATA = Path(__file__).resolve().parents[3] / "docs" / "errata.md"


def read_errata(path: Path = _ERRATA) -> dict[str, str]:
    """The ``###`` entries of an errata page: title -> text.

    Parameters
    ----------
    path : Path
        The Markdown page (default the repository's ``docs/errata.md``).

    Returns
    -------
    dict of str to str
        Empty when the page is not there.

    Examples
    --------
    >>> isinstance(read_errata(Path("no-such-file.md")), dict)
    True
    """
    if not path.is_file():
        return {}
    out = {}
    for block in re.split(r"^### ", path.read_text(), flags=re.M)[1:]:
        title, _, body = block.partition("\n")
        body = re.split(r"^## ", body, flags=re.M)[0]
        out[title.strip()] = " ".join(body.split())
    return out


def write_report(out: Path, pages: Mapping[str, str],
                 figures: Sequence[Path] = ()) -> Path:
    """Write ``out / "report.html"`` for the reproduction pages of one run.

    Parameters
    ----------
    out : Path
        The reproduction's output folder.
    pages : mapping of str to str
        Target -> the Markdown text its function returned.
    figures : sequence of Path
        PNG files to show, each under the target whose name starts its file name (the rest
        at the end).

    Returns
    -------
    Path
        The report.

    Examples
    --------
    >>> import tempfile
    >>> page = ("# Table 3.2\\n\\n| parameter | thesis | equivsys |\\n|---|---|---|\\n"
    ...         "| alpha | .904 | .9039 |")
    >>> write_report(Path(tempfile.mkdtemp()), {"table-3.2": page}).name
    'report.html'
    """
    sections: list[dict] = []
    figs = [Path(f) for f in figures]
    for target, text in pages.items():
        first = text.splitlines()[0] if text else target
        mine = [f for f in figs if f.name.startswith(target)]
        sections.append({"target": target, "title": first.lstrip("# ").strip(),
                         "tables": verdicts(target, text), "figures": mine})
    rest = [f for f in figs if not any(f in s["figures"] for s in sections)]
    if rest and sections:
        sections[-1]["figures"].extend(rest)
    return render_report(Path(out) / "report.html", sections, read_errata())
