"""Every tutorial script docs/tutorials/[0-9]*.py runs to the end and writes its figures.

Each script is run with the same interpreter in a temporary folder, with its output folder
(``EQUIVSYS_TUTORIAL_OUT``) there too; it prints ``wrote PATH`` for every file it writes.
"""

import json
import os
import re
import subprocess
import sys
from pathlib import Path

import pytest

TUTORIALS = sorted((Path(__file__).resolve().parents[1] / "docs" / "tutorials").glob("[0-9]*.py"))


def test_there_is_a_tutorial():
    assert TUTORIALS


@pytest.mark.parametrize("script", TUTORIALS, ids=lambda p: p.stem)
def test_tutorial_runs_and_writes_its_figures(script, tmp_path):
    out = tmp_path / "out"
    env = dict(os.environ, EQUIVSYS_TUTORIAL_OUT=str(out), MPLBACKEND="Agg")
    src = str(Path(__file__).resolve().parents[1] / "src")
    env["PYTHONPATH"] = os.pathsep.join(p for p in (src, env.get("PYTHONPATH")) if p)
    r = subprocess.run([sys.executable, str(script)], cwd=tmp_path, env=env,
                       capture_output=True, text=True, timeout=600)
    assert r.returncode == 0, r.stderr[-3000:]
    written = [Path(p) for p in re.findall(r"^wrote (.+)$", r.stdout, re.M)]
    figures = [p for p in written if p.suffix == ".png"]
    assert figures, "the tutorial wrote no figure"
    for p in written:
        assert p.is_file() and p.stat().st_size > 0, p
        assert out in p.parents, f"{p} is outside EQUIVSYS_TUTORIAL_OUT"


def _ext():
    import importlib.util

    path = Path(__file__).resolve().parents[1] / "docs" / "_ext" / "tutorials.py"
    spec = importlib.util.spec_from_file_location("docs_tutorials_ext", path)
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


@pytest.mark.parametrize("script", TUTORIALS, ids=lambda p: p.stem)
def test_tutorial_title_has_its_number(script):
    """Trial finding 9: tutorial NN's title is "Tutorial N: ..." (03's said "Tutorial 2")."""
    first = script.read_text(encoding="utf-8").split("\n", 1)[0]
    assert first.startswith(f'"""Tutorial {int(script.name[:2])}: '), first


@pytest.mark.parametrize("script", TUTORIALS, ids=lambda p: p.stem)
def test_tutorial_page_says_how_to_run_it_once(script, tmp_path):
    """Trial finding 9: the page of a tutorial says "run it with" once (the docstring's
    paragraph), not again in a paragraph of the docs extension."""
    cells = [{"source": script.read_text(encoding="utf-8"), "stdout": ""}]
    page = _ext().render(script, cells, tmp_path, tmp_path)
    assert page.lower().count("run it with") == 1, page[:1500]


def test_readme_lists_every_tutorial():
    """Trial finding 9: the README's list of tutorials names all of them, in order."""
    readme = (Path(__file__).resolve().parents[1] / "README.md").read_text(encoding="utf-8")
    for script in TUTORIALS:
        assert f"{int(script.name[:2])}. " in readme.split("[the tutorials]")[1][:600], script


def test_docs_build_says_what_it_runs(tmp_path, capsys):
    """Trial finding 9: ``make docs`` runs Sphinx with -q; the tutorial extension prints a
    line per tutorial it runs or reuses."""
    ext = _ext()
    out = tmp_path / "out"
    out.mkdir()
    script = TUTORIALS[0]
    (out / "result.json").write_text(json.dumps({"key": ext._fingerprint(script), "cells": []}))
    assert ext.run(script, out) == []
    line = capsys.readouterr().out.strip()
    assert line == f"==> tutorial {script.name}: unchanged, reusing its last run"
