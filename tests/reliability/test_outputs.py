"""The output folder of `equivsys run` and `equivsys identify` never destroys data: another
run's or identify's folder is refused unless --overwrite (which removes that run's files, and
only those), a folder with a checkpoint is left to --resume, scenario names cannot leave
results/, an unwritable folder is an error before the simulation, files are 0666 less the
umask, and summary.json is strict JSON."""

import json
import math
import os
import subprocess
import sys
import tomllib
from importlib import resources
from pathlib import Path

import numpy as np
import pytest

from equivsys.cli import main
from equivsys.datafile import write_csv
from equivsys.fit_file import FILES
from equivsys.io import atomic_write_json, strict_json
from equivsys.scenarios import RunInterrupted, ScenarioError, load_scenario, run_scenario
from equivsys.scenarios.runner import CHECKPOINT

SRC = str(Path(__file__).resolve().parents[2] / "src")


def _toml(name: str) -> str:
    return (resources.files("equivsys.scenarios") / f"{name}.toml").read_text()


def _one_line(err: str, *fragments):
    lines = err.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("equivsys: error: "), err
    for f in fragments:
        assert f in lines[0], (f, lines[0])


def test_out_into_another_runs_folder_is_refused_without_overwrite(tmp_path, capsys):
    """Finding 5: --out into another run's folder overwrote summary.json and
    timeseries.csv and left that run's other files, mixing two runs."""
    out = tmp_path / "run"
    assert main(["run", "first-order-demo", "--out", str(out), "-q"]) == 0
    before = {p.name: p.read_bytes() for p in out.iterdir()}
    assert main(["run", "imlms-demo", "--out", str(out), "-q"]) == 2
    _one_line(capsys.readouterr().err, f"--out {out}", "holds another run", "--overwrite")
    assert {p.name: p.read_bytes() for p in out.iterdir()} == before


def test_overwrite_removes_the_old_runs_files_and_only_those(tmp_path):
    out = tmp_path / "run"
    assert main(["run", "first-order-demo", "--out", str(out), "-q"]) == 0
    (out / "notes.txt").write_text("mine")  # not a file of the run
    old = set(json.loads((out / "summary.json").read_text())["files"])
    assert "parameters.png" in old
    (out / ".timeseries.csv.0123456789ab.tmp").write_text("left by a killed run")
    (out / ".staging-ab12_xyz").mkdir()  # a killed run's staging folder
    # the user's own files, dot-named like a temporary file but not one of equivsys's
    mine = {"notes.txt", ".notes.tmp", ".staging-mine", ".draft.summary.json.tmp"}
    for name in mine - {".staging-mine"}:
        (out / name).write_text("mine")
    (out / ".staging-mine").mkdir()
    assert main(["run", "helicopter-failure-fixed", "--out", str(out), "--overwrite",
                 "-q"]) == 0
    new = set(json.loads((out / "summary.json").read_text())["files"])
    assert {p.name for p in out.iterdir()} == new | mine
    assert "parameters.png" not in new and (out / "notes.txt").read_text() == "mine"


def test_a_folder_with_a_checkpoint_is_left_to_resume(tmp_path, capsys):
    """Finding 5: a run into another run's folder deleted its checkpoint."""
    out = tmp_path / "run"
    with pytest.raises(RunInterrupted):
        run_scenario(load_scenario("dutch-roll-bias"), checkpoint_dir=out, stop_at=500)
    data = (out / CHECKPOINT).read_bytes()
    for extra in ([], ["--overwrite"]):
        assert main(["run", "first-order-demo", "--out", str(out), "-q", *extra]) == 2
        _one_line(capsys.readouterr().err, "checkpoint", "--resume")
        assert [p.name for p in out.iterdir()] == [CHECKPOINT]
        assert (out / CHECKPOINT).read_bytes() == data
    assert main(["reproduce", "table-3.2", "--out", str(out)]) == 2
    assert [p.name for p in out.iterdir()] == [CHECKPOINT]
    assert main(["run", "--resume", str(out), "-q"]) == 0


def _first_order_record(path: Path, n: int = 300) -> Path:
    """A first-order record y(k) = .9 y(k-1) + .4 u(k-1) (eq 2.1 with n = m = r = 1)."""
    rng = np.random.default_rng(0)
    u = rng.standard_normal(n)
    y = np.zeros(n)
    for k in range(1, n):
        y[k] = 0.9 * y[k - 1] + 0.4 * u[k - 1]
    return write_csv(path, ["u", "y"], np.column_stack((u, y)))


def _identify(rec: Path, out: Path, *extra: str) -> int:
    return main(["identify", str(rec), "--input", "u", "--output", "y", "--dt", "0.1",
                 "--order", "1", "--out", str(out), "-q", *extra])


def _contents(out: Path) -> dict[str, bytes]:
    return {p.name: p.read_bytes() for p in out.iterdir()}


def test_identify_into_a_checkpoint_folder_is_refused(tmp_path, capsys):
    """Attack on identify --out: it wrote model.json, fit.json and PNGs beside an interrupted
    run's checkpoint; the folder is left to --resume, with or without --overwrite."""
    rec = _first_order_record(tmp_path / "r.csv")
    out = tmp_path / "run"
    with pytest.raises(RunInterrupted):
        run_scenario(load_scenario("dutch-roll-bias"), checkpoint_dir=out, stop_at=500)
    before = _contents(out)
    assert list(before) == [CHECKPOINT]
    for extra in ([], ["--overwrite"]):
        assert _identify(rec, out, *extra) == 2
        _one_line(capsys.readouterr().err, f"--out {out}", "checkpoint", "--resume")
        assert _contents(out) == before
    assert main(["run", "--resume", str(out), "-q"]) == 0


def test_identify_into_a_run_folder_is_refused_without_overwrite(tmp_path, capsys):
    """Attack on identify --out: it wrote into another run's folder, mixing the two; now
    refused, and --overwrite removes that run's files (those its summary.json lists) and only
    those."""
    rec = _first_order_record(tmp_path / "r.csv")
    out = tmp_path / "run"
    assert main(["run", "first-order-demo", "--out", str(out), "-q"]) == 0
    (out / "notes.txt").write_text("mine")
    before = _contents(out)
    old = set(json.loads((out / "summary.json").read_text())["files"])
    assert {"summary.json", "timeseries.csv", "parameters.csv"} <= old
    assert _identify(rec, out) == 2
    _one_line(capsys.readouterr().err, f"--out {out}", "holds another run", "summary.json",
              "--overwrite")
    assert _contents(out) == before
    # a bad input with --overwrite fails before anything is removed
    assert main(["identify", str(rec), "--input", "v", "--output", "y", "--dt", "0.1",
                 "--out", str(out), "--overwrite", "-q"]) == 2
    _one_line(capsys.readouterr().err, "no column 'v'")
    assert _contents(out) == before
    assert _identify(rec, out, "--overwrite") == 0
    assert {p.name for p in out.iterdir()} == set(FILES) | {"notes.txt"}
    assert (out / "notes.txt").read_text() == "mine"


def test_identify_twice_into_one_folder_needs_overwrite(tmp_path, capsys):
    """Attack on identify --out: a second identify silently replaced the first one's
    model.json; now refused without --overwrite, and 'run --out' refuses the folder too."""
    rec = _first_order_record(tmp_path / "r.csv")
    out = tmp_path / "fit"
    assert _identify(rec, out) == 0
    first = _contents(out)
    assert set(first) == set(FILES)
    assert main(["identify", str(rec), "--input", "u", "--output", "y", "--dt", "0.1",
                 "--order", "2", "--out", str(out), "-q"]) == 2
    _one_line(capsys.readouterr().err, f"--out {out}", "holds an identify result",
              "model.json", "--overwrite")
    assert _contents(out) == first
    assert main(["run", "first-order-demo", "--out", str(out), "-q"]) == 2
    _one_line(capsys.readouterr().err, f"--out {out}", "holds an identify result")
    assert _contents(out) == first
    assert main(["identify", str(rec), "--input", "u", "--output", "y", "--dt", "0.1",
                 "--order", "2", "--out", str(out), "-q", "--overwrite"]) == 0
    model = json.loads((out / "model.json").read_text())
    assert model != json.loads(first["model.json"])
    assert set(_contents(out)) == set(FILES)


@pytest.mark.parametrize("name", ["../../../x", "/tmp/abs", "a/b", "..", ".hidden", "a\\b",
                                  "x..y", ""])
def test_scenario_name_cannot_leave_results(tmp_path, name):
    """Finding 5: a scenario named "../../../x" or an absolute path, run without --out,
    wrote outside results/."""
    d = tomllib.loads(_toml("first-order-demo"))
    d["name"] = name
    path = tmp_path / "work" / "evil.toml"
    path.parent.mkdir()
    lines = [f"name = {json.dumps(name)}"] + [
        line for line in _toml("first-order-demo").splitlines()
        if not line.startswith("name =")]
    path.write_text("\n".join(lines) + "\n")
    with pytest.raises(ScenarioError, match="evil.toml: name: "):
        load_scenario(path)
    env = {**os.environ, "PYTHONPATH": SRC}
    p = subprocess.run([sys.executable, "-m", "equivsys", "run", str(path)], cwd=path.parent,
                       capture_output=True, text=True, env=env, timeout=600)
    assert p.returncode == 2
    _one_line(p.stderr, "name")
    assert sorted(q.name for q in tmp_path.rglob("*")) == ["evil.toml", "work"]


def test_unwritable_out_fails_before_the_simulation(tmp_path, capsys, monkeypatch):
    """Finding 5: an unwritable --out failed with a traceback after the whole simulation."""
    import equivsys.scenarios as scenarios

    def never(*a, **k):
        raise AssertionError("simulated before checking the folder")

    monkeypatch.setattr(scenarios, "run_scenario", never)
    locked = tmp_path / "locked"
    locked.mkdir()
    locked.chmod(0o500)
    try:
        if os.access(locked, os.W_OK):  # root may write anyway: a file in the way instead
            locked.chmod(0o700)
            target = locked / "file"
            target.write_text("x")
            out = target / "sub"
        else:
            out = locked / "sub"
        assert main(["run", "first-order-demo", "--out", str(out)]) == 2
        _one_line(capsys.readouterr().err, f"--out {out}")
        assert main(["run", "first-order-demo", "--out", "/proc/nowhere"]) == 2
        _one_line(capsys.readouterr().err, "--out /proc/nowhere", "cannot write files there")
    finally:
        locked.chmod(0o700)


@pytest.mark.parametrize("umask, mode", [(0o022, 0o644), (0o077, 0o600), (0o002, 0o664)])
def test_files_are_written_0666_less_the_umask(tmp_path, umask, mode):
    """Finding 5: every file was written 0600 whatever the umask."""
    out = tmp_path / "run"
    code = ("import os, sys; os.umask(int(sys.argv[1], 8)); from equivsys.cli import main; "
            "sys.exit(main(sys.argv[2:]))")
    p = subprocess.run([sys.executable, "-c", code, oct(umask), "run", "dutch-roll-bias",
                        "--out", str(out), "-q"], capture_output=True, text=True,
                       env={**os.environ, "PYTHONPATH": SRC}, timeout=600)
    assert p.returncode == 0, p.stderr
    files = list(out.iterdir())
    assert files and {oct(f.stat().st_mode & 0o777) for f in files} == {oct(mode)}


def test_summary_json_is_strict_and_says_which_values_were_not_finite(tmp_path):
    """Finding 5: summary.json could hold NaN/Infinity, which is not JSON."""
    d = tomllib.loads(_toml("first-order-demo"))
    d["identifier"]["mu"] = 5.0  # diverges: non-finite estimates
    d["identifier"].pop("alpha0")
    d["identifier"].pop("beta0")
    from equivsys.report.run_output import write_run
    from equivsys.scenarios import validate

    res = run_scenario(validate(d, "diverging.toml"))
    res.metrics["extra"] = [float("nan"), float("-inf")]
    write_run(res, tmp_path, figures=False)
    text = (tmp_path / "summary.json").read_text()
    assert "NaN" not in text.replace('"NaN"', "") and "Infinity" not in text.replace(
        '"Infinity"', "").replace('"-Infinity"', "")
    s = json.loads(text, parse_constant=lambda c: pytest.fail(f"non-JSON constant {c}"))
    assert s["metrics"]["extra"] == [None, None]
    assert s["non_finite_as_null"]["metrics.extra[0]"] == "NaN"
    assert s["non_finite_as_null"]["metrics.extra[1]"] == "-Infinity"


def test_strict_json_helpers():
    assert strict_json({"a": math.inf, "b": [1, math.nan]}) == {
        "a": None, "b": [1, None], "non_finite_as_null": {"a": "Infinity", "b[1]": "NaN"}}
    assert strict_json([1.0, 2.0]) == [1.0, 2.0]


def test_atomic_json_leaves_no_temporary_file(tmp_path):
    atomic_write_json(tmp_path / "x.json", {"v": float("nan")})
    assert [p.name for p in tmp_path.iterdir()] == ["x.json"]
