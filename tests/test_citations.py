"""The product cites the thesis by its own numbers, never the team's working papers.

Docstrings, comments, docs and the README must cite S. M. Sliwa's thesis by its equation,
section, table and figure numbers ("eq 2.69", "section V-C", "Table 6.1", "fig III-14") and the
repository's own pages (``docs/*.md``). This test scans every tracked text file under ``src/``
and ``docs/`` and ``README.md`` for citations of the internal working specification ("spec 01",
"spec 05 section 3", "spec section", "(spec ...)", "the spec's"), of tracker issues ("issue 14",
"issue #3"), of helpers ("helper-2"), of ``DESIGN.md`` and of issue nicknames ("the
loop-safety issue"), and lists every hit as ``file:line``.
"""

from __future__ import annotations

import re
import subprocess
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
SCANNED = ("src", "docs", "README.md")

#: (name, compiled pattern). Case-insensitive unless stated; each is written so that ordinary
#: words ("specified", "specific", "inspect", "spectral", an "issue" without a number) and
#: code that merely names a variable ``spec`` (``dict(spec)``, ``isinstance(spec, Table)``,
#: ``spec.keys``) do not match.
PATTERNS: list[tuple[str, re.Pattern[str]]] = [
    # "spec 01", "Spec 3", "spec01", "SPEC02_ALPHA", "spec §2"
    ("spec number", re.compile(r"\bspecs?[\s_-]*§?\s*\d", re.IGNORECASE)),
    # "spec section 3", "specification section 2"
    ("spec section", re.compile(r"\bspec(?:ification)?\s+sections?\b", re.IGNORECASE)),
    # "(spec: 5.34 %)", "(spec 03 ...)", "(spec's reading)"; not "f(spec)", "(spec, Table)"
    ("(spec ...)", re.compile(r"(?<![\w.\]])\(\s*spec\b(?!\s*[,.)\]=])", re.IGNORECASE)),
    # "the spec says", "see the spec", "the spec's", "the specification"
    ("the spec", re.compile(r"\b(?:the|see)\s+(?:working\s+|internal\s+|team'?s?\s+)?"
                            r"spec(?:ification)?\b(?!\s*[=(])", re.IGNORECASE)),
    ("spec's", re.compile(r"\bspec['’]s\b", re.IGNORECASE)),
    # "issue 14", "Issue #3", "issues 2 and 5", "issue-8"
    ("issue number", re.compile(r"\bissues?[\s#-]*#?\s*\d", re.IGNORECASE)),
    ("helper-N", re.compile(r"\bhelper-\d", re.IGNORECASE)),
    # the internal design notes; the repository's own docs/design.md is lower case
    ("DESIGN.md", re.compile(r"(?<![\w/.-])DESIGN\.md\b")),
    # "the one-controller issue", "the loop-safety issue"
    ("issue nickname", re.compile(r"\bthe\s+[a-z0-9]+(?:-[a-z0-9]+)+\s+issue\b", re.IGNORECASE)),
    # the specification's own arabic section numbers ("§7.3", "section 10.2"); the thesis
    # numbers its sections in roman numerals (II-E, V-C, III-A-2)
    ("§N", re.compile(r"§\s*\d")),
    ("section N.M", re.compile(r"\bsections?\s+\d+\.\d", re.IGNORECASE)),
]


def scanned_files() -> list[Path]:
    """Tracked files under ``src/``, ``docs/`` and ``README.md`` (all files if git is absent)."""
    try:
        out = subprocess.run(["git", "ls-files", "-z", "--", *SCANNED], cwd=ROOT,
                             capture_output=True, check=True).stdout
        files = [ROOT / p for p in out.decode().split("\0") if p]
    except (OSError, subprocess.CalledProcessError):
        files = []
    if not files:  # an sdist or a tree without git metadata: walk the directories
        files = [p for top in SCANNED for p in ([ROOT / top] if (ROOT / top).is_file()
                                               else sorted((ROOT / top).rglob("*")))]
    return sorted(p for p in files if p.is_file() and "__pycache__" not in p.parts)


def read_text(path: Path) -> str | None:
    """The file's text, or None for a binary file."""
    data = path.read_bytes()
    if b"\0" in data[:8192]:
        return None
    try:
        return data.decode("utf-8")
    except UnicodeDecodeError:
        return None


def find_citations(text: str) -> list[tuple[int, str, str]]:
    """``(line number, pattern name, line)`` for every forbidden citation in ``text``."""
    hits = []
    for lineno, line in enumerate(text.splitlines(), 1):
        for name, pat in PATTERNS:
            if pat.search(line):
                hits.append((lineno, name, line.strip()))
    return hits


def test_scan_covers_the_product():
    files = {p.relative_to(ROOT).as_posix() for p in scanned_files()}
    assert "README.md" in files
    assert "src/equivsys/__init__.py" in files
    assert any(f.startswith("docs/") and f.endswith(".md") for f in files)
    assert any(f.endswith(".toml") for f in files)  # the built-in scenario files


def test_no_internal_citations():
    hits = []
    for path in scanned_files():
        text = read_text(path)
        if text is None:
            continue
        rel = path.relative_to(ROOT).as_posix()
        hits += [f"{rel}:{lineno}: [{name}] {line}" for lineno, name, line in find_citations(text)]
    assert not hits, ("cite the thesis (eq, section, table, fig) or docs/*.md instead of:\n"
                      + "\n".join(hits))


@pytest.mark.parametrize("line", [
    "Implements spec 01 sections 1 and 6.2.",
    "see Spec 3 for the details",
    "the reconstruction in spec05 section 3",
    "SPEC02_ALPHA = [1.2, -0.35]",
    "as described in the spec section on LMS",
    "| (spec: 5.34 %) |",
    "the weights (spec 02 eq 1.2)",
    "The spec says the MIMO numerator needs twice the time.",
    "see the spec",
    "the spec's reading of 3.7",
    "Batched engine (issue 8 item 2).",
    "Fixed in Issue #14.",
    "acceptance bands of issues 5 and 6",
    "found by helper-3",
    'shared by the design modules (DESIGN.md "Errors")',
    "as the one-controller issue showed",
    "see the loop-safety issue",
    "(spec 01 §7.3; tested)",
    "the setup of section 10.2",
])
def test_patterns_flag_internal_citations(line):
    assert find_citations(line), line


@pytest.mark.parametrize("line", [
    "Steady-state Kalman predictor (thesis section V-B, eqs 5.1-5.9).",
    "Table 6.1, fig III-14, eq 2.69, section III-A-2, Tables 4.1 and 4.2",
    "the sample rate is specified in Hz; a specific choice; inspect the result",
    "spectral radius; respect the bounds; unspecified",
    "This issue is well known: the pole/zero issues are recorded.",
    "_SCRATCH[cls] = dict(spec)",
    "elif isinstance(spec, Scalars | ArrayRef):",
    "owner = _owner_defaults(spec)",
    "groups = sorted({r.get(spec.group) for r in rows})",
    "def scratch_fields(cls: type, spec: dict) -> None:",
    "mod = importlib.util.module_from_spec(spec)",
    "* [docs/design.md](docs/design.md) -- Kalman filter, regulator",
    "perturbations (section 6 of the script)",
])
def test_patterns_spare_ordinary_text(line):
    assert not find_citations(line), line
