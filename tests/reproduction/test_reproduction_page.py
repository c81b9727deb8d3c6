"""docs/reproduction.md and the README's reproduction summary are what `equivsys reproduce all`
writes (``reproduction.md``, ``readme-summary.md``); every verdict comes from the one table of
:mod:`equivsys.reproduce.verdicts` (Table 6.1 within .03, section VI-B's MIMO within .02 or
below SISO, the VI-A / VI-C bands, the chapter III findings).

The regeneration runs `equivsys reproduce all` once (about 20-30 s of CPU on one core: the
chapter VI scenarios, Tables 3.2/4.1/4.2 and the eleven studies' quick grids).
To refresh the pages after a deliberate change::

    equivsys reproduce all --out results
    cp results/reproduction.md docs/reproduction.md
    # and replace the README's block between the two markers with results/readme-summary.md
"""

from pathlib import Path

import pytest

from equivsys.cli import main
from equivsys.reproduce.page import README_BEGIN, README_END, page_rows
from equivsys.reproduce.verdicts import (
    TABLE_6_1,
    TOLERANCES,
    Tolerance,
    chapter6_row,
    finding_verdict,
    format_ours,
    judge,
    rule_for,
    step,
    verdicts,
)

ROOT = Path(__file__).resolve().parents[2]


@pytest.fixture(scope="module")
def run(tmp_path_factory):
    out = tmp_path_factory.mktemp("reproduce-all")
    assert main(["--quiet", "reproduce", "all", "--out", str(out)]) == 0
    return out


@pytest.mark.slow
def test_docs_reproduction_page_is_what_reproduce_all_writes(run):
    written = (run / "reproduction.md").read_text()
    assert (ROOT / "docs" / "reproduction.md").read_text() == written, (
        "docs/reproduction.md differs from `equivsys reproduce all`: regenerate it (module "
        "docstring)")


@pytest.mark.slow
def test_readme_summary_is_what_reproduce_all_writes(run):
    readme = (ROOT / "README.md").read_text()
    assert readme.count(README_BEGIN) == 1 and readme.count(README_END) == 1
    block = readme[readme.index(README_BEGIN):readme.index(README_END) + len(README_END)]
    assert block + "\n" == (run / "readme-summary.md").read_text()


@pytest.mark.slow
def test_chapter_6_verdict_cells_are_the_table_judging_the_printed_cells(run):
    """The verdict column written by the chapter VI modules is what report.html's judge
    (verdicts.verdicts, from the printed cells) gives each row: one rule, not two."""
    text = (run / "chapter-6.md").read_text()
    n = 0
    for header, judged in verdicts("chapter-6", text):
        if "verdict" not in header:
            continue
        for v in judged:
            assert v.verdict == v.cells[header.index("verdict")], v.cells
            n += 1
    assert n == 25 + len(TABLE_6_1)  # the VI-A/B/C rows and Table 6.1 in full


def test_every_judged_page_row_has_a_tolerance_entry():
    """Each chapter VI row name of the table is unique per target (rule_for finds one)."""
    for t in TOLERANCES:
        if t.target in ("chapter-6", "table-6.1"):
            assert rule_for(t.target, t.row) is t


def test_table_6_1_band_is_03_either_side():
    """Table 6.1: sigma_c within .03 of the thesis's value, judged as printed (3 decimals)."""
    th = TABLE_6_1["exact-2"]
    assert chapter6_row("exact-2", th + 0.0299, target="table-6.1")[-1] == "reproduced"
    assert chapter6_row("exact-2", th - 0.0299, target="table-6.1")[-1] == "reproduced"
    assert chapter6_row("exact-2", th + 0.031, target="table-6.1")[-1] == "open"
    assert chapter6_row("exact-2", th + 0.031, target="table-6.1")[2] == f"{th + 0.031:.3f}"


def test_mimo_rule_within_02_or_below_siso_explained():
    """Section VI-B MIMO: within .02 of .038 reproduced; otherwise below the SISO exact-3
    value explained; above it open."""
    row = "VI-B MIMO sigma_c per output, exact model"
    assert chapter6_row(row, 0.05, 0.147)[-1] == "reproduced"
    assert chapter6_row(row, 0.127, 0.147)[-1] == "explained"
    assert chapter6_row(row, 0.16, 0.147)[-1] == "open"


def test_bands_and_the_erratum_fallback():
    """Section VI-A bands: b11 error .15-.35 (LMS); the batch-LS .02-.10 band missed is
    explained by the noise-free erratum, not open."""
    assert chapter6_row("VI-A b11 error at 75 s, LMS only", 0.36)[-1] == "open"
    assert chapter6_row("VI-A b11 error at 75 s, LMS only", 0.2)[-1] == "reproduced"
    assert chapter6_row("VI-A b11 error at 75 s, batch LS", 0.0)[-1] == "explained"
    assert chapter6_row("VI-C case d sensor offset / s_b", 0.3, -0.2)[-1] == "open"
    assert chapter6_row("VI-C case d sensor offset / s_b", 0.1, -0.2)[-1] == "reproduced"


def test_rounding_is_one_decade_below_the_tolerance():
    abs03 = Tolerance("x", "r", "o", "t", "abs", 0.03)
    assert step(abs03) == pytest.approx(1e-3)
    assert step(Tolerance("x", "r", "o", "t", "abs", 0.002)) == pytest.approx(1e-4)
    assert step(Tolerance("x", "r", "o", "t", "band", lo=0.15, hi=0.35)) == pytest.approx(0.01)
    # float noise far below the step does not change the printed value
    assert format_ours(abs03, repr(0.1764 + 1e-13)) == format_ours(abs03, repr(0.1764)) == \
        "0.176"
    assert format_ours(abs03, "-0.0001") == "0.000"  # no negative zero
    # a residual at the optimizer's floor is printed as a bound, not its noisy digits
    at_most = Tolerance("x", "r", "o", "t", "at-most")
    assert format_ours(at_most, "2.117e-30", "4.01e-07") == "< 4e-10"
    assert format_ours(at_most, "3.404e-07", "3.40e-07") == "3.40e-07"


def test_at_most_and_explained_rules():
    """Tables 4.1/4.2: a residual at most the thesis's (x 1.01 in Table 4.2)."""
    t = Tolerance("x", "r", "o", "t", "at-most", 0.01)
    assert judge(t, "3.43e-7", "3.40e-7")[0] == "reproduced"
    assert judge(t, "3.44e-7", "3.40e-7")[0] == "open"
    assert judge(Tolerance("x", "r", "o", "t", "explained"), "1", "2")[0] == "explained"


def test_study_findings_and_summaries_use_the_same_rule(tmp_path):
    """A chapter III finding that holds is reproduced, one that does not is open, and the
    study's summary.txt prints that verdict."""
    from equivsys.studies import run_study

    res = run_study("phase-margin", quick=True, workers=1, out=tmp_path)
    text = (tmp_path / "summary.txt").read_text()
    for f in res.findings:
        assert f"-> {finding_verdict(f['holds'])} (" in text
    rows = page_rows({}, [res])
    assert [r.verdict for r in rows] == [finding_verdict(f["holds"]) for f in res.findings]
    assert all(r.command == "`equivsys study phase-margin --quick`" for r in rows)


def test_every_erratum_named_by_the_table_is_an_entry_of_docs_errata():
    from equivsys.reproduce.report_page import read_errata

    titles = read_errata(ROOT / "docs" / "errata.md")
    for t in TOLERANCES:
        if t.erratum:
            assert t.erratum in titles, t.erratum
