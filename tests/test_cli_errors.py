"""The command line's user errors: each is one line on stderr, a non-zero exit status and no
traceback; names get a "did you mean"; --version, --quiet and --verbose; the progress bar and
the explained run summary."""

import io
import os
import subprocess
import sys
from pathlib import Path

import pytest

from equivsys.cli import Progress, main

SRC = str(Path(__file__).resolve().parents[1] / "src")


def run_cli(*args, cwd=None):
    """`python -m equivsys ARGS` in a subprocess (the real entry point, real stderr)."""
    env = {**os.environ, "PYTHONPATH": SRC + os.pathsep + os.environ.get("PYTHONPATH", "")}
    return subprocess.run([sys.executable, "-m", "equivsys", *args], capture_output=True,
                          text=True, env=env, cwd=cwd, timeout=600)


def assert_one_line_error(err: str, *fragments: str) -> None:
    lines = err.strip().splitlines()
    assert len(lines) == 1, err
    assert "Traceback" not in err and "error" in lines[0], err
    for f in fragments:
        assert f in lines[0], (f, lines[0])


def test_out_under_proc_is_one_line(tmp_path):
    p = run_cli("run", "first-order-demo", "--out", "/proc/x")
    assert p.returncode == 2
    assert_one_line_error(p.stderr, "--out /proc/x", "cannot write files there")


def test_out_inside_a_file_is_one_line(tmp_path):
    f = tmp_path / "afile"
    f.write_text("x")
    p = run_cli("run", "first-order-demo", "--out", str(f / "sub"))
    assert p.returncode == 2
    assert_one_line_error(p.stderr, f"--out {f / 'sub'}", "a file, not a folder")
    assert f.read_text() == "x"


def test_out_that_is_a_file(tmp_path, capsys):
    f = tmp_path / "afile"
    f.write_text("x")
    assert main(["reproduce", "table-3.2", "--out", str(f)]) == 2
    assert_one_line_error(capsys.readouterr().err, "is a file, not a folder")


def test_negative_seed_is_one_line():
    p = run_cli("run", "first-order-demo", "--seed", "-1")
    assert p.returncode == 2
    assert_one_line_error(p.stderr, "--seed", "expected an integer from 0 to 2**63 - 1, got -1")


@pytest.mark.parametrize("value", ["0", "-3", "two"])
def test_study_workers_below_one_is_one_line(value, capsys):
    with pytest.raises(SystemExit) as info:
        main(["study", "phase-gain", "--quick", "--workers", value])
    assert info.value.code == 2
    assert_one_line_error(capsys.readouterr().err, "--workers", "expected an integer >= 1")


def test_study_workers_zero_in_a_subprocess():
    p = run_cli("study", "phase-gain", "--quick", "--workers", "0")
    assert p.returncode == 2
    assert_one_line_error(p.stderr, "--workers")


@pytest.mark.parametrize("value", ["-1", "0", "nan", "inf", "soon"])
def test_checkpoint_every_must_be_positive(value, capsys):
    with pytest.raises(SystemExit) as info:
        main(["run", "dutch-roll-bias", "--checkpoint-every", value])
    assert info.value.code == 2
    assert_one_line_error(capsys.readouterr().err, "--checkpoint-every",
                          "expected a number of seconds > 0")


def test_run_without_argument_says_what_is_expected(capsys):
    assert main(["run"]) == 2
    assert_one_line_error(capsys.readouterr().err, "expected a SCENARIO", "--resume DIR",
                          "equivsys list")


def test_run_with_scenario_and_resume(tmp_path, capsys):
    assert main(["run", "first-order-demo", "--resume", str(tmp_path)]) == 2
    assert_one_line_error(capsys.readouterr().err, "not both")


def test_resume_of_a_missing_folder(tmp_path, capsys):
    assert main(["run", "--resume", str(tmp_path / "nothing")]) == 2
    assert_one_line_error(capsys.readouterr().err, "no such folder")


def test_no_command(capsys):
    assert main([]) == 2
    assert_one_line_error(capsys.readouterr().err, "expected a command")


def test_unknown_option_is_one_line(capsys):
    with pytest.raises(SystemExit) as info:
        main(["run", "first-order-demo", "--sede", "3"])
    assert info.value.code == 2
    assert_one_line_error(capsys.readouterr().err, "unrecognized arguments", "--help")


@pytest.mark.parametrize("argv, wrong, right", [
    (["run", "first-ordr-demo"], "scenario 'first-ordr-demo'", "'first-order-demo'"),
    (["run", "helicopter-falure"], "scenario", "'helicopter-failure'"),
    (["study", "phase-gian"], "study 'phase-gian'", "'phase-gain'"),
    (["reproduce", "tabel-3.2"], "reproduction 'tabel-3.2'", "'table-3.2'"),
    (["reproduce", "chapter6"], "reproduction", "'chapter-6'"),
])
def test_misspelt_names_get_did_you_mean(argv, wrong, right, capsys):
    assert main(argv) == 2
    assert_one_line_error(capsys.readouterr().err, f"unknown {wrong}", "did you mean", right)


def test_missing_scenario_file(tmp_path, capsys):
    assert main(["run", str(tmp_path / "nosuch.toml")]) == 2
    assert_one_line_error(capsys.readouterr().err, "no such scenario file")


def test_bad_scheduler_address(capsys):
    assert main(["study", "phase-gain", "--quick", "--scheduler", "localhost"]) == 2
    assert_one_line_error(capsys.readouterr().err, "--scheduler localhost", "tcp://HOST:PORT")


def test_version():
    import equivsys

    p = run_cli("--version")
    assert p.returncode == 0 and p.stdout.strip() == f"equivsys {equivsys.__version__}"


def test_quiet_prints_nothing_and_still_writes(tmp_path, capsys):
    out = tmp_path / "q"
    assert main(["run", "first-order-demo", "--out", str(out), "--quiet"]) == 0
    assert main(["-q", "reproduce", "table-3.2", "--out", str(out)]) == 0
    got = capsys.readouterr()
    assert got.out == "" and got.err == ""
    assert (out / "summary.json").is_file() and (out / "table-3.2.md").is_file()


def test_quiet_still_reports_errors(capsys):
    assert main(["-q", "run", "first-ordr-demo"]) == 2
    assert_one_line_error(capsys.readouterr().err, "did you mean")


def test_quiet_and_verbose_exclude_each_other(capsys):
    with pytest.raises(SystemExit):
        main(["run", "first-order-demo", "-q", "-v"])
    assert_one_line_error(capsys.readouterr().err, "not allowed with")


def test_verbose_prints_every_metric(tmp_path, capsys):
    assert main(["run", "first-order-demo", "--out", str(tmp_path), "--verbose"]) == 0
    out = capsys.readouterr().out
    assert "every metric:" in out and "ep_alpha_final" in out and "updates" in out


def test_identification_summary_explains_its_metrics(tmp_path, capsys):
    assert main(["run", "first-order-demo", "--out", str(tmp_path)]) == 0
    out = capsys.readouterr().out
    assert out.startswith("first-order-demo: identification run, 250 samples (50 s at 5 Hz)")
    assert "e_p [%]" in out and "parameter error against the exact ZOH model (eq 3.7)" in out
    assert "final denominator estimate" in out
    assert "ep_alpha_final" not in out  # the full list only with --verbose
    last = out.strip().splitlines()[-1]
    assert last.startswith(f"wrote {tmp_path}: ") and "timeseries.csv" in last


def test_closed_loop_summary_explains_its_metrics(tmp_path, capsys):
    assert main(["run", "spacecraft-exact-1", "--out", str(tmp_path)]) == 0
    out = capsys.readouterr().out
    assert "(50 time units at 20 samples per time unit)" in out
    assert "command-following error RMS(y_com - y) / (2 y_amp) (eq 5.34)" in out
    assert "all closed-loop poles inside the unit circle (largest |z| = " in out
    assert len(out.strip().splitlines()) <= 10


def test_progress_bar_shows_rate_and_eta():
    ticks = iter([10.0, 11.0, 12.0, 14.0])
    buf = io.StringIO()
    bar = Progress("samples", stream=buf, clock=lambda: next(ticks), min_interval=0.0,
                   force=True)
    for k in (0, 100, 200, 400):
        bar(k, 400)
    frames = buf.getvalue().split("\r")[1:]
    assert "100 samples/s" in frames[1] and "ETA 0:03" in frames[1]
    assert frames[-1].rstrip().endswith("ETA 0:00") and buf.getvalue().endswith("\n")
    assert "[" + "#" * 30 + "] 100%" in frames[-1]


def test_progress_bar_is_silent_off_a_terminal():
    buf = io.StringIO()
    bar = Progress("samples", stream=buf)
    bar(1, 2)
    bar(2, 2)
    assert buf.getvalue() == ""


def test_progress_bar_rate_counts_only_new_work():
    """A resumed run starts at k > 0: the rate counts the samples done since."""
    ticks = iter([0.0, 1.0])
    buf = io.StringIO()
    bar = Progress("cases", stream=buf, clock=lambda: next(ticks), min_interval=0.0,
                   force=True)
    bar(90, 100)
    bar(95, 100)
    assert "5 cases/s  ETA 0:01" in buf.getvalue()


def test_the_verdict_lines_say_what_the_answer_means(tmp_path):
    """Found by a new user: "loop stable NO   the record did not diverge (...)" contradicted
    itself, and the final-loop line did not say it judges the plant before any scheduled
    fault. Each verdict's explanation now follows its answer: a loop without feedback on the
    open-loop unstable helicopter diverges and says why."""
    import copy

    from equivsys.cli.console import _Console
    from equivsys.cli.run import _run_summary
    from equivsys.scenarios import load_scenario, run_scenario, validate

    def summary(data):
        buf = io.StringIO()
        _run_summary(run_scenario(validate(data, "t")), tmp_path, 0.0,
                     _Console(out=buf, err=io.StringIO()))
        return {ln.strip().split("  ")[0]: ln for ln in buf.getvalue().splitlines()
                if ln.strip().startswith(("loop stable", "final loop"))}

    good = summary(copy.deepcopy(load_scenario("helicopter-failure-fixed").data))
    assert " yes " in good["loop stable"] and "did not diverge" in good["loop stable"]
    assert "the plant before any scheduled fault: all closed-loop poles" in good[
        "final loop stable"]
    d = copy.deepcopy(load_scenario("helicopter-failure-fixed").data)
    d["compensator"]["C"] = [[0.0] * len(d["compensator"]["C"][0])]  # no feedback
    bad = summary(d)
    assert " NO " in bad["loop stable"] and "the record diverged: " in bad["loop stable"]
    assert "did not diverge" not in bad["loop stable"]
    assert "on or outside the unit circle" in bad["final loop stable"]
