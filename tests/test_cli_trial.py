"""Findings of a new-user trial of the command line (identify, run, reproduce) and the docs.

Each test names the finding it checks; every one failed before its fix. CLI errors are one line
on stderr, no traceback, a non-zero exit (as in tests/test_cli_errors.py).
"""

import json
import re
import warnings
from pathlib import Path

import numpy as np
import pytest

from equivsys import ArmaModel
from equivsys.cli import _EXPLAINED, main
from equivsys.datafile import DataFileError, read_csv, write_csv
from equivsys.fit_file import DivergedError, divergence_bound, identify_file
from equivsys.report.identify_summary import fit_text
from test_cli_errors import assert_one_line_error, run_cli

DATA = Path(__file__).resolve().parents[1] / "docs" / "tutorials" / "data"
TUTORIAL = DATA / "two_mode_structure.csv"
IDENT = ["identify", str(TUTORIAL), "--input", "u", "--output", "y", "--dt", "0.2"]


def _record(path: Path, n: int = 400, dt: float = 0.1, names=("t", "u", "y")) -> Path:
    """A first-order record y(k) = .9 y(k-1) + .4 u(k-1) with a time column."""
    rng = np.random.default_rng(0)
    u = rng.standard_normal(n)
    y = np.zeros(n)
    for k in range(1, n):
        y[k] = 0.9 * y[k - 1] + 0.4 * u[k - 1]
    return write_csv(path, list(names), np.column_stack((dt * np.arange(n), u, y)))


# --------------------------------------------------------------------- finding 1: divergence

def test_finding_1_lms_divergence_is_one_line_naming_mu_and_nlms(tmp_path):
    """--method lms --order 4 --mu 0.2 on a clean record: the divergence check (bound of
    divergence_bound) stops the filter; one line, non-zero exit, no model written."""
    out = tmp_path / "d"
    p = run_cli(*IDENT, "--method", "lms", "--order", "4", "--mu", "0.2", "--out", str(out))
    assert p.returncode != 0
    assert_one_line_error(p.stderr, "lms diverged at sample", "(parameters beyond ",
                          "reduce --mu (or use --method nlms)")
    assert "RuntimeWarning" not in p.stderr and not out.exists()


def test_finding_1_the_bound_follows_the_record():
    """A stable order-n denominator has coefficients of 1-norm <= 2^n (the binomial
    coefficients of (1 + z^-1)^n at most); the bound is the margin times that, scaled by
    y_rms / u_rms, and at least the margin times max |y|."""
    Y, U = np.full((4, 1), 2.0), np.full((4, 1), 0.5)
    assert divergence_bound(Y, U, 4) == pytest.approx(1e3 * 2 ** 4 * 4.0)
    Y = np.array([[0.0], [0.0], [0.0], [1e6]])
    assert divergence_bound(Y, np.ones((4, 1)), 1) == pytest.approx(1e9)
    err = DivergedError("lms", 12, 5e4)
    assert err.sample == 12 and "mu:" in str(err) and "method='nlms'" in str(err)


def test_finding_1_absurd_fits_are_printed_sanely(tmp_path):
    """mu = 0.05 gives an unstable model whose free run overflows: the fit is shown as a
    number of a few digits with what it means, and the instability is named."""
    p = run_cli(*IDENT, "--method", "lms", "--order", "4", "--mu", "0.05",
                "--out", str(tmp_path / "u"))
    assert p.returncode == 0, p.stderr
    assert not re.search(r"\d{12,}", p.stdout), p.stdout
    fit = json.loads((tmp_path / "u" / "fit.json").read_text())
    assert "the model is unstable" in p.stdout and not fit["stability"]["stable"]
    assert p.stderr == ""  # no RuntimeWarning
    assert fit_text(-4.29e28) == "-4.3e+28 % (far worse than the mean)"
    assert fit_text(float("-inf")).startswith("-inf %") and fit_text(12.345) == "12.35 %"


def test_finding_1_no_runtime_warning_from_a_wild_model(tmp_path, monkeypatch):
    """A model with coefficients near 1e89 (what a filter stopped just short of its bound can
    hold): validation overflows, and no RuntimeWarning reaches the caller."""
    import equivsys.fit_file as ff

    wild = ArmaModel([5e89, 3e89, 2e89, 4e88], np.full((4, 1, 1), 1e89), dt=0.2)
    monkeypatch.setattr(ff, "fit_model", lambda *a, **k: wild)
    with warnings.catch_warnings():
        warnings.simplefilter("error", RuntimeWarning)
        res = identify_file(TUTORIAL, ["u"], ["y"], 0.2, 4, "lms", out=tmp_path / "w")
    assert res.free_run["y"] == -np.inf or res.free_run["y"] < -1e6


def test_finding_1_help_says_how_mu_scales():
    p = run_cli("identify", "--help")
    text = " ".join(p.stdout.split())
    assert "scaled to unit RMS" in text and "does not depend on the units" in text
    doc = (Path(__file__).resolve().parents[1] / "docs" / "identification.md").read_text()
    assert "How `--mu` scales" in doc and "does not depend on the units of the record" in doc


# --------------------------------------------------------------------- finding 2: upper bound

def test_finding_2_order_at_the_top_of_the_range_warns(tmp_path, capsys):
    """The held-out free-run fit of the two-mode record still grows at order 5: with
    --max-order 5 the criterion stops at the
    bound, and the command says so in one line on stderr."""
    assert main([*IDENT, "--max-order", "5", "--out", str(tmp_path / "a")]) == 0
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("equivsys: warning: --order auto:")
    assert "upper bound" in err[0] and "raise --max-order" in err[0]
    fit = json.loads((tmp_path / "a" / "fit.json").read_text())
    assert fit["order"] == 5 and fit["order_selection"]["at_upper_bound"]
    assert main([*IDENT, "--max-order", "10", "--out", str(tmp_path / "b")]) == 0
    assert capsys.readouterr().err == ""


# --------------------------------------------------------------------- finding 3: --verbose

def test_finding_3_identify_verbose_prints_every_metric_and_timings(tmp_path, capsys):
    assert main([*IDENT, "--order", "4", "--out", str(tmp_path), "-v"]) == 0
    out = capsys.readouterr().out
    fit = json.loads((tmp_path / "fit.json").read_text())
    assert "every metric:" in out and "residuals y: white" in out
    assert out.count("    mode ") == len(fit["modes"])
    timing = next(line for line in out.splitlines() if line.startswith("  timings:"))
    assert all(f"{k} " in timing for k in ("read", "fit", "validate", "write"))


def test_finding_3_run_verbose_prints_timings(tmp_path, capsys):
    assert main(["run", "first-order-demo", "--out", str(tmp_path), "-v"]) == 0
    out = capsys.readouterr().out
    assert "timings: ran in " in out and "wrote the folder in " in out


# --------------------------------------------------------------------- finding 4: units

def test_finding_4_identify_reads_the_tools_own_timeseries(tmp_path, capsys):
    """timeseries.csv has headers with units (``u_1 [–]``): the names without the unit work."""
    assert main(["run", "first-order-demo", "--out", str(tmp_path / "run")]) == 0
    ts = tmp_path / "run" / "timeseries.csv"
    assert "u_1 [" in ts.read_text().splitlines()[0]
    assert main(["identify", str(ts), "--input", "u_1", "--output", "y_1", "--dt", "0.2",
                 "--order", "1", "--out", str(tmp_path / "fit")]) == 0
    capsys.readouterr()
    assert main(["identify", str(ts), "--input", "v", "--output", "y_1", "--dt", "0.2",
                 "--out", str(tmp_path / "x")]) == 2
    assert_one_line_error(capsys.readouterr().err, "no column 'v'", "columns: t [s], y_1 [")


def test_finding_4_a_name_without_unit_must_be_unambiguous(tmp_path):
    p = tmp_path / "r.csv"
    p.write_text("u [V],u [A],y [m]\n1,2,3\n4,5,6\n")
    assert read_csv(p, columns=["y"]).columns(["y"]).ravel().tolist() == [3.0, 6.0]
    with pytest.raises(DataFileError, match="column 'u' is ambiguous: 'u \\[V\\]', 'u \\[A\\]'"):
        read_csv(p, columns=["u"])


# --------------------------------------------------------------------- finding 5: --dt vs t

def test_finding_5_dt_against_the_t_column(tmp_path, capsys):
    rec = _record(tmp_path / "r.csv", dt=0.1)
    args = ["identify", str(rec), "--input", "u", "--output", "y", "--order", "1"]
    assert main([*args, "--dt", "0.05", "--out", str(tmp_path / "a")]) == 2
    assert_one_line_error(capsys.readouterr().err, "--dt: 0.05 s given", "steps by 0.1 s")
    assert not (tmp_path / "a").exists()
    assert main([*args, "--dt", "0.1001", "--out", str(tmp_path / "b")]) == 0
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("equivsys: warning: --dt: 0.1001 s given")
    assert "0.1 s" in err[0]
    assert main([*args, "--dt", "0.1", "--out", str(tmp_path / "c")]) == 0
    assert capsys.readouterr().err == ""


# --------------------------------------------------------------------- finding 6: command

@pytest.mark.parametrize("word, right", [("identifiy", "identify"), ("reprodcue", "reproduce"),
                                         ("lst", "list")])
def test_finding_6_misspelt_command_gets_did_you_mean(word, right):
    p = run_cli(word, "x")
    assert p.returncode == 2
    assert_one_line_error(p.stderr, f"unknown command {word!r}", f"did you mean {right!r}")


# --------------------------------------------------------------------- finding 7: option names

@pytest.mark.parametrize("extra, option", [
    (["--split", "1.5"], "--split: expected a fraction"),
    (["--order", "2", "--method", "imlms"], "--known-model: "),
    (["--method", "rls", "--direct"], "--direct: only the arx method"),
    (["--method", "rls", "--delay", "2"], "--delay: only the arx method"),
    (["--method", "lms", "--mu", "-1"], "--mu: "),
])
def test_finding_7_cli_errors_name_the_option_as_typed(extra, option, tmp_path, capsys):
    assert main([*IDENT, *extra, "--out", str(tmp_path)]) == 2
    assert_one_line_error(capsys.readouterr().err, option)


def test_finding_7_python_errors_name_the_python_argument(tmp_path):
    with pytest.raises(ValueError, match="^split: "):
        identify_file(TUTORIAL, ["u"], ["y"], 0.2, out=tmp_path, split=1.5)
    with pytest.raises(ValueError, match="^known_model: "):
        identify_file(TUTORIAL, ["u"], ["y"], 0.2, 2, "imlms", out=tmp_path)


# --------------------------------------------------------------------- finding 8: summaries

def test_finding_8_reproduce_lists_the_files_it_wrote(tmp_path, capsys):
    assert main(["reproduce", "table-3.2", "--out", str(tmp_path), "--report"]) == 0
    last = capsys.readouterr().out.strip().splitlines()[-1]
    assert last.startswith(f"wrote {tmp_path}: ")
    listed = last.split(": ", 1)[1].split(", ")
    assert "table-3.2.md" in listed and "report.html" in listed
    assert all((tmp_path / name).is_file() for name in listed)


def test_finding_8_run_summary_lines_are_aligned(tmp_path, capsys):
    """Every explained line (``final loop stable`` too) ends its value in the same column."""
    assert main(["run", "spacecraft-exact-1", "--out", str(tmp_path)]) == 0
    ends = {}
    for ln in capsys.readouterr().out.splitlines():
        short = next((s for s, _ in _EXPLAINED.values() if ln.startswith(f"  {s} ")), None)
        if short is not None:
            value = ln[2 + len(short):].split()[0]
            ends[short] = ln.index(value, 2 + len(short)) + len(value)
    assert "final loop stable" in ends and len(ends) >= 3
    assert len(set(ends.values())) == 1, ends


def test_finding_3_verbose_help_promises_what_it_prints():
    text = " ".join(run_cli("--help").stdout.split())
    assert "run, identify: print every metric and the timings" in text
