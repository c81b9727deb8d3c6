"""`equivsys study` smoke tests: output files, printed setup and findings."""

import csv

from equivsys.cli import main
from equivsys.studies import get_study, list_studies

NAMES = ["step-size", "amplitude", "frequency", "sample-rate", "plant-a", "plant-b", "damping",
         "phase-gain", "phase-margin", "unmodelled-mode", "n-parameters"]


def test_list_has_the_eleven_studies():
    assert list_studies() == NAMES
    assert {get_study(n).figure for n in NAMES} >= {"III-5", "III-14", "III-15", "III-16"}


def test_study_command_writes_results_and_figure(tmp_path, capsys):
    out = tmp_path / "pm"
    assert main(["study", "phase-margin", "--quick", "--workers", "1", "--out", str(out)]) == 0
    text = capsys.readouterr().out
    assert "base setup:" in text and "[reported] thesis:" in text and f"wrote {out}" in text
    rows = list(csv.DictReader((out / "results.csv").open()))
    assert len(rows) == get_study("phase-margin").quick.size
    assert {"omega_ratio", "rate_hz", "phase_deg", "gain_db"} <= set(rows[0])
    assert (out / "summary.csv").exists() and (out / "study.json").exists()
    png = (out / "phase-margin.png").read_bytes()
    assert png[:8] == b"\x89PNG\r\n\x1a\n" and len(png) > 10_000


def test_unknown_study_is_an_error(capsys):
    assert main(["study", "no-such", "--quick"]) == 2
    assert "unknown study" in capsys.readouterr().err
