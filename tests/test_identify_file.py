"""equivsys identify: the CSV reader, the file workflow and the command (one-line errors)."""

import json
import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from equivsys import ArmaModel
from equivsys.cli import main
from equivsys.datafile import DataFileError, read_csv, write_csv
from equivsys.fit_file import FILES, FitError, fit_model, identify_file
from equivsys.validate import fit_percent, predict, simulate

DATA = Path(__file__).resolve().parents[1] / "docs" / "tutorials" / "data"
TUTORIAL = DATA / "two_mode_structure.csv"
CD_ARM = DATA / "cd_player_arm.csv"


def test_reader_handles_separators_comments_and_extra_columns(tmp_path):
    p = tmp_path / "r.txt"
    p.write_text("# comment\n\nt; u; y; note\n0; 1; 0.5; a\n0.1; 0; 0.25; b\n")
    t = read_csv(p, columns=["u", "y"])
    assert t.names == ("t", "u", "y", "note") and len(t) == 2
    assert t.columns(["y"]).ravel().tolist() == [0.5, 0.25]
    p.write_text("u y\n1 2\n3 4\n")
    assert read_csv(p).columns(["u", "y"]).tolist() == [[1.0, 2.0], [3.0, 4.0]]


@pytest.mark.parametrize("text, columns, match", [
    ("", None, "empty file"), ("u,y\n", None, "no data rows"),
    ("1,2\n3,4\n", None, "line 1: expected a header"),
    ("u,y\n1,2\n3\n", None, "line 3: expected 2 fields"),
    ("u,y\n1,2\n3,x\n", None, "line 3, column 'y': 'x' is not a number"),
    ("u,y\n1,nan\n", None, "line 2, column 'y': nan is not a finite number"),
    ("u,u\n1,2\n", None, "column name 'u' appears twice"),
    ("u,,y\n1,2,3\n", None, "line 1: column 2 has no name"),
    ("u,y\n1,2\n", ["u", "z"], "no column 'z' \\(columns: u, y\\)")])
def test_reader_errors_name_the_line_or_column(tmp_path, text, columns, match):
    p = tmp_path / "bad.csv"
    p.write_text(text)
    with pytest.raises(DataFileError, match=match) as info:
        read_csv(p, columns=columns)
    assert "\n" not in str(info.value) and str(p) in str(info.value)


def test_reader_refuses_missing_and_binary_files(tmp_path):
    with pytest.raises(DataFileError, match="no such file"):
        read_csv(tmp_path / "none.csv")
    (tmp_path / "b.csv").write_bytes(b"\xff\xfe\x00\x81")
    with pytest.raises(DataFileError, match="not a text file"):
        read_csv(tmp_path / "b.csv")


def test_identify_writes_every_file_and_figure(tmp_path):
    out = tmp_path / "fit"
    assert main(["identify", str(TUTORIAL), "--input", "u", "--output", "y", "--dt", "0.2",
                 "--out", str(out)]) == 0
    for name in FILES:
        assert (out / name).is_file() and (out / name).stat().st_size > 0, name
    for name in ("compare.png", "residuals.png", "poles.png"):
        assert (out / name).read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    model = ArmaModel.from_dict(json.loads((out / "model.json").read_text()))
    fit = json.loads((out / "fit.json").read_text())
    assert fit["order"] == model.n and fit["order_selection"]["criterion"] == "validation"
    t = read_csv(TUTORIAL)
    y, u = t.columns(["y"]), t.columns(["u"])
    ne = fit["split"]["estimation_samples"]
    assert fit["held_out"]["free_run_fit_percent"]["y"] == pytest.approx(
        fit_percent(y[ne:], simulate(model, u)[ne:])[0], abs=1e-9)
    assert fit["held_out"]["one_step_fit_percent"]["y"] == pytest.approx(
        fit_percent(y[ne:], predict(model, y, u)[ne:])[0], abs=1e-9)
    assert fit["held_out"]["free_run_fit_percent"]["y"] > 95.0
    freqs = sorted(md["frequency_rad_s"] for md in fit["modes"])[:2]
    np.testing.assert_allclose(freqs, [1.5, 4.0], rtol=2e-3)  # the two structural modes
    assert "| 1 |" in (out / "modes.md").read_text()


@pytest.mark.parametrize("method", ["rls", "lms"])
def test_recursive_methods_from_the_command(tmp_path, method, capsys):
    assert main(["identify", str(TUTORIAL), "--input", "u", "--output", "y", "--dt", "0.2",
                 "--order", "4", "--method", method, "--out", str(tmp_path / method)]) == 0
    assert f"{method} model of order 4" in capsys.readouterr().out
    assert all((tmp_path / method / f).is_file() for f in FILES)


def test_imlms_holds_the_known_modes(tmp_path):
    """IMLMS around the first mode of a fitted order-2 model, order 4 in all."""
    t = read_csv(TUTORIAL)
    known = fit_model("arx", t.columns(["y"])[:1000], t.columns(["u"])[:1000], 2, dt=0.2)
    (tmp_path / "known.json").write_text(json.dumps(known.to_dict()))
    res = identify_file(TUTORIAL, ["u"], ["y"], 0.2, 4, "imlms", out=tmp_path / "im",
                        known_model=tmp_path / "known.json", mu=0.002)
    assert res.model.n == 4
    poles = res.model.poles()  # the known factor of eq 2.66 is kept exactly
    assert all(np.min(np.abs(poles - p)) < 1e-9 for p in known.poles())
    with pytest.raises(FitError, match="known_model"):
        identify_file(TUTORIAL, ["u"], ["y"], 0.2, 4, "imlms", out=tmp_path / "x")
    with pytest.raises(FitError, match="order: 2 must exceed"):
        identify_file(TUTORIAL, ["u"], ["y"], 0.2, 2, "imlms", out=tmp_path / "x",
                      known_model=known)


def test_nlms_from_the_command_is_the_normalized_lms(tmp_path, capsys):
    """--method nlms: LMS(normalized=True) (the steps of eqs 2.38/2.40 divided by
    eps + |phi|^2) on unit-RMS data with a warm start, the same model as built by hand."""
    assert main(["identify", str(TUTORIAL), "--input", "u", "--output", "y", "--dt", "0.2",
                 "--order", "4", "--method", "nlms", "--out", str(tmp_path / "n")]) == 0
    assert "nlms model of order 4" in capsys.readouterr().out
    assert all((tmp_path / "n" / f).is_file() for f in FILES)
    got = ArmaModel.from_dict(json.loads((tmp_path / "n" / "model.json").read_text()))
    t = read_csv(TUTORIAL)
    U, Y = t.columns(["u"]), t.columns(["y"])
    ne = int(round(0.7 * len(t)))
    from equivsys.identify import LMS

    ys, us = np.sqrt(np.mean(Y[:ne] ** 2, axis=0)), np.sqrt(np.mean(U[:ne] ** 2, axis=0))
    f = LMS(4, mu=0.1, normalized=True, warm_start=True, y_scale=ys, u_scale=us, dt=0.2)
    f.run(Y[:ne], U[:ne])
    np.testing.assert_allclose(got.alpha, f.alpha, rtol=1e-12)
    np.testing.assert_allclose(got.beta, f.beta, rtol=1e-12)
    assert fit_model("nlms", Y[:ne], U[:ne], 4, dt=0.2).alpha.tolist() == f.alpha.tolist()


def test_a_diverging_lms_is_reported_in_one_line(tmp_path):
    """A step size far too large: the divergence check flags it, and the command says so."""
    with pytest.raises(FitError, match="mu: lms diverged at sample"):
        identify_file(TUTORIAL, ["u"], ["y"], 0.2, 4, "lms", out=tmp_path / "d", mu=50.0)
    assert not (tmp_path / "d").exists()


def test_public_measured_record_mimo(tmp_path):
    """DaISy 96-007 (CD player arm, 2 inputs, 2 outputs) through the whole workflow."""
    res = identify_file(CD_ARM, ["u1", "u2"], ["y1", "y2"], 1.0, "auto", out=tmp_path / "cd")
    assert res.model.r == 2 and res.model.m == 2
    assert all(v > 60.0 for v in res.free_run.values()), res.free_run
    rls = identify_file(CD_ARM, ["u1", "u2"], ["y1", "y2"], 1.0, res.order, "rls",
                        out=tmp_path / "cd-rls")
    for y in ("y1", "y2"):  # RLS with the exact warm start against the batch fit
        assert abs(rls.one_step[y] - res.one_step[y]) <= 0.01


def _run(*args, cwd):
    return subprocess.run([sys.executable, "-m", "equivsys", "identify", *args], cwd=cwd,
                          capture_output=True, text=True)


def test_a_bad_file_gives_one_line_from_the_command_line_process(tmp_path):
    (tmp_path / "bad.csv").write_text("t,u,y\n0,1,0\n0.2,1,0.1\n0.4,1,oops\n")
    r = _run("bad.csv", "--input", "u", "--output", "y", "--dt", "0.2", "--out", "o",
             cwd=tmp_path)
    assert r.returncode == 2 and r.stdout == ""
    assert r.stderr.strip().splitlines() == [
        "equivsys: error: bad.csv: line 4, column 'y': 'oops' is not a number"]


@pytest.mark.parametrize("args, match", [
    (["missing.csv", "--input", "u", "--output", "y", "--dt", "0.2"], "no such file"),
    (["bad.csv", "--input", "u", "--output", "y", "--dt", "0.2"], "line 4, column 'y'"),
    (["rec.csv", "--input", "u", "--output", "z", "--dt", "0.2"], "no column 'z'"),
    (["rec.csv", "--input", "u", "--output", "y", "--dt", "-1"], "dt"),
    (["rec.csv", "--input", "u", "--output", "y", "--dt", "0.2", "--order", "x"], "--order"),
    (["rec.csv", "--input", "u", "--output", "y", "--dt", "0.2", "--split", "1.5"], "split"),
    (["rec.csv", "--input", "u", "--output", "y", "--dt", "0.2", "--method", "rls",
      "--direct"], "direct"),
    (["rec.csv", "--input", "u", "--output", "y"], "required: --dt"),
    (["rec.csv", "--input", "u", "--output", "y", "--dt", "0.2", "--method", "xx"], "method")])
def test_errors_are_one_line(tmp_path, args, match, capsys, monkeypatch):
    shutil.copy(TUTORIAL, tmp_path / "rec.csv")
    (tmp_path / "bad.csv").write_text("t,u,y\n0,1,0\n0.2,1,0.1\n0.4,1,oops\n")
    monkeypatch.chdir(tmp_path)
    try:
        status = main(["identify", *args, "--out", "o"])
    except SystemExit as exc:  # argparse's own errors
        status = exc.code
    assert status == 2
    lines = capsys.readouterr().err.strip().splitlines()
    assert len(lines) == 1 and "Traceback" not in lines[0], lines
    assert match in lines[0], lines[0]
    assert not (tmp_path / "o").exists()


def test_write_csv_round_trip(tmp_path):
    data = np.array([[0.0, 1.0], [0.5, -2.25]])
    p = write_csv(tmp_path / "w.csv", ["a", "b"], data, comments=["note"])
    assert p.read_text().startswith("# note\na,b\n")
    assert np.array_equal(read_csv(p).columns(["a", "b"]), data)
