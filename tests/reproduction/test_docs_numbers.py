"""The Table 4.1/4.2 numbers quoted in the docs are the ones the CLI computes now (section IV-F).

``equivsys reproduce table-4.1`` / ``table-4.2`` (i.e. :mod:`equivsys.reproduce.tables_4`) write
the function calls and residuals of every method; docs/realization.md and docs/errata.md quote
them (docs/reproduction.md is generated: tests/reproduction/test_reproduction_page.py). Each
quoted number is re-read here from a fresh run: call counts must be equal, residuals equal to
the quoted digits (values at the rounding floor, below 1e-20, only need to stay below 1e-20 and
within a decade of the quote).
"""

import math
import re
from pathlib import Path

import pytest

from equivsys.reproduce.tables_4 import table_4_1, table_4_2

DOCS = Path(__file__).parents[2] / "docs"
ORDER = ("sdfp", "partitioned-sdfp", "partitioned-newton", "partitioned-linear")


def _cli_rows(md: str) -> list[tuple[int, float]]:
    rows = [line for line in md.splitlines()
            if line.startswith("| ") and re.match(r"\| [SP]|\| partitioned", line)
            and line.count("|") == 6]
    out = [(int(c[2]), float(c[4])) for c in (r.split("|") for r in rows)]
    assert len(out) == 4
    return out


@pytest.fixture(scope="module")
def fresh(tmp_path_factory):
    out = tmp_path_factory.mktemp("tables4")
    return {"4.1": _cli_rows(table_4_1(out)), "4.2": _cli_rows(table_4_2(out))}


def _same(quoted: str, value: float) -> bool:
    q = float(quoted)
    if q < 1e-20:
        return value < 1e-20 and abs(math.log10(value / q)) <= 1.0
    digits = len(re.sub(r"e.*|\.|^0+", "", quoted.lstrip("0.")))
    return f"{value:.{max(digits, 1)}g}" == f"{q:.{max(digits, 1)}g}"


def _doc_table(text: str, heading: str) -> list[tuple[int, str]]:
    block = text.split(heading, 1)[1].split("\n\n", 2)[1]
    rows = [r.split("|") for r in block.splitlines() if r.startswith("| ") and
            not r.startswith("| method")]
    return [(int(r[2]), r[4].strip()) for r in rows]


@pytest.mark.parametrize("table, heading", [("4.1", "Table 4.1 (exact"),
                                            ("4.2", "Table 4.2 (inexact")])
def test_realization_page_quotes_the_cli(fresh, table, heading):
    quoted = _doc_table((DOCS / "realization.md").read_text(), heading)
    assert len(quoted) == 4
    for (calls, j), (qc, qj) in zip(fresh[table], quoted, strict=True):
        assert calls == qc
        assert _same(qj, j), (qj, j)


def test_errata_page_quotes_the_cli(fresh):
    errata = (DOCS / "errata.md").read_text()
    m = re.search(r"count (\d+)/(\d+)/(\d+)/(\d+) and (\d+)/(\d+)/(\d+)/(\d+)", errata)
    assert m is not None
    assert [int(v) for v in m.groups()] == [c for c, _ in fresh["4.1"] + fresh["4.2"]]
    j_lin = fresh["4.1"][3][1]
    m = re.search(r"J = ([0-9.e-]+)[,)]", errata)
    assert m is not None and _same(m.group(1), j_lin)
