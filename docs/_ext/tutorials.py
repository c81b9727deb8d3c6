"""The tutorials on the docs site: each ``docs/tutorials/NN_*.py`` run, its figures inline.

At ``builder-inited`` every tutorial script is run cell by cell (``run_cells.py``, in a
subprocess, figures written to ``docs/_build/tutorial-out/<name>``), and a page
``docs/gallery/<name>.md`` is written: the module docstring, then per ``# %%`` cell its
comment text, its code, what it printed and the figures it wrote (the ``wrote PATH`` lines).
A run is reused while neither the script, its data folder nor the package's source changed
(a hash in ``result.json``), so a second ``make docs`` does not rerun the tutorials;
``EQUIVSYS_DOCS_REUSE=1`` reuses any earlier run (for editing the pages only).

The same scripts are run by ``tests/test_tutorials.py``; here they only feed the pages.
"""

from __future__ import annotations

import hashlib
import json
import os
import re
import shutil
import subprocess
import sys
import textwrap
from pathlib import Path

HERE = Path(__file__).resolve().parent
DOCS = HERE.parent
REPO = DOCS.parent


def _fingerprint(script: Path) -> str:
    h = hashlib.sha256()
    files = [script, *sorted((script.parent / "data").rglob("*")),
             *sorted((REPO / "src" / "equivsys").rglob("*.py")), HERE / "run_cells.py"]
    for f in files:
        if f.is_file():
            h.update(str(f.relative_to(REPO)).encode())
            h.update(f.read_bytes())
    return h.hexdigest()


def _say(text: str) -> None:
    """One line of progress on stdout (``make docs`` runs Sphinx with ``-q``)."""
    print(f"==> {text}", flush=True)


def run(script: Path, out: Path) -> list[dict]:
    """The cells of ``script`` with their output, from the cache when nothing changed."""
    result = out / "result.json"
    key = _fingerprint(script)
    if result.is_file():
        cached = json.loads(result.read_text())
        if cached.get("key") == key or os.environ.get("EQUIVSYS_DOCS_REUSE") == "1":
            _say(f"tutorial {script.name}: unchanged, reusing its last run")
            return cached["cells"]
    _say(f"tutorial {script.name}: running it")
    if out.exists():
        shutil.rmtree(out)
    out.mkdir(parents=True)
    env = dict(os.environ, EQUIVSYS_TUTORIAL_OUT=str(out), MPLBACKEND="Agg")
    raw = out / "cells.json"
    r = subprocess.run([sys.executable, str(HERE / "run_cells.py"), str(script), str(raw)],
                       cwd=out, env=env, capture_output=True, text=True)
    if r.returncode != 0:
        raise RuntimeError(f"tutorial {script.name} failed:\n{r.stderr[-4000:]}")
    cells = json.loads(raw.read_text())
    _say(f"tutorial {script.name}: {len(cells)} cells run")
    result.write_text(json.dumps({"key": key, "cells": cells}))
    return cells


def _docstring(src: str) -> tuple[str, str]:
    m = re.match(r'\s*"""(.*?)"""', src, re.S)
    if not m:
        return "", src
    return textwrap.dedent(m.group(1)).strip(), src[m.end():]


def _split_comment(src: str) -> tuple[str, list[str], str]:
    """(title from the ``# %%`` line, leading comment paragraph, the code)."""
    lines = src.splitlines()
    title = ""
    if lines and lines[0].startswith("# %%"):
        title = lines.pop(0)[4:].strip()
        title = re.sub(r"^\[\d+\]\s*", "", title)
    text = []
    while lines and lines[0].startswith("#"):
        text.append(lines.pop(0)[1:].removeprefix(" "))
    return title, text, "\n".join(lines).strip("\n")


def render(script: Path, cells: list[dict], out: Path, pages: Path) -> str:
    """The MyST Markdown page of one tutorial; its figures are copied next to it."""
    name = script.stem
    figdir = pages / name
    figdir.mkdir(parents=True, exist_ok=True)
    doc, _ = _docstring(cells[0]["source"]) if cells else ("", "")
    first, _, rest = doc.partition("\n")
    # the docstring says how to run the script (its "Run it with" paragraph): said once
    lines = [f"(tutorial-{name})=", f"# {first.strip()}", "", rest.strip(), ""]
    for i, cell in enumerate(cells):
        src = cell["source"]
        if i == 0:
            _, src = _docstring(src)
        ctitle, text, code = _split_comment(src.strip("\n"))
        if ctitle:
            lines += [f"## {ctitle}", ""]
        if text:
            lines += [" ".join(t.strip() for t in text), ""]
        if code.strip():
            lines += ["```python", code, "```", ""]
        printed = cell["stdout"].splitlines()
        shown = [ln for ln in printed if not ln.startswith("wrote ")]
        if any(s.strip() for s in shown):
            lines += ["```text", *shown, "```", ""]
        for ln in printed:
            m = re.match(r"^wrote (.+\.png)$", ln)
            if m:
                png = Path(m.group(1))
                shutil.copyfile(png, figdir / png.name)
                lines += [f"![{png.stem}]({name}/{png.name})", ""]
    return "\n".join(lines) + "\n"


def build(app) -> None:
    pages = Path(app.srcdir) / "gallery"
    pages.mkdir(exist_ok=True)
    scripts = sorted((Path(app.srcdir) / "tutorials").glob("[0-9]*.py"))
    names = []
    for old in pages.glob("*.rst"):
        if old.name != "index.rst":
            old.unlink()
    for script in scripts:
        out = Path(app.outdir).parent / "tutorial-out" / script.stem
        cells = run(script, out)
        text = render(script, cells, out, pages)
        page = pages / f"{script.stem}.md"
        if not page.exists() or page.read_text() != text:
            page.write_text(text)
        names.append(script.stem)
    index = ["Tutorials", "=========", "",
             "Each tutorial is a script in ``docs/tutorials/``, run by the test suite "
             "(``tests/test_tutorials.py``) and by ``make docs``, which shows its code, what "
             "it printed and its figures.", "", ".. toctree::", "   :maxdepth: 1", ""]
    index += [f"   {n}" for n in names]
    text = "\n".join(index) + "\n"
    idx = pages / "index.rst"
    if not idx.exists() or idx.read_text() != text:
        idx.write_text(text)


def setup(app):  # pragma: no cover - exercised by the Sphinx build
    app.connect("builder-inited", build)
    return {"parallel_read_safe": True, "parallel_write_safe": True}
