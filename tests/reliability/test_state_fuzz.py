"""State files that cannot be turned against equivsys: every damaged, edited, mixed or foreign
file is a one-line StateFileError (exit status 2 at the command line), never a crash, and a
loop that loads runs exactly as the saved one would.

The tampering of the issue's findings is replayed through the real entry point
(``python -m equivsys run --resume``, where a crash is a negative exit status), and
``_fuzz_states.py`` fuzzes with hypothesis in a subprocess of its own."""

import copy
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from equivsys.cli import main
from equivsys.scenarios import RunInterrupted, load_scenario, run_scenario, validate
from equivsys.scenarios.runner import CHECKPOINT, load_checkpoint
from equivsys.state import StateFileError, load_state, save_state

from ._statefile import read_entries, rewrite, write_entries

HERE = Path(__file__).resolve().parent
SRC = str(HERE.parents[1] / "src")


def _env():
    return {**os.environ, "PYTHONPATH": SRC + os.pathsep + os.environ.get("PYTHONPATH", "")}


def _short(name, horizon):
    d = copy.deepcopy(load_scenario(name).data)
    d["sampling"]["duration_s"] = horizon
    if "faults" in d:
        d["faults"] = [{**f, "t": min(f["t"], horizon / 2)} for f in d["faults"]]
    d.get("merit", {}).pop("windows", None)
    return validate(d, name)


def _checkpoint(folder, name="helicopter-failure", horizon=30.0, stop=401):
    try:
        run_scenario(_short(name, horizon), checkpoint_dir=folder, stop_at=stop)
    except RunInterrupted:
        pass
    return folder / CHECKPOINT


@pytest.fixture(scope="module")
def saved(tmp_path_factory):
    """Checkpoints of an adaptive LMS run (at samples 401 and 410) and of an IMLMS run."""
    root = tmp_path_factory.mktemp("ck")
    return {"lms": _checkpoint(root / "lms"), "lms-later": _checkpoint(root / "lms2", stop=410),
            "imlms": _checkpoint(root / "imlms", "dutch-roll-oscillation-classified", 30.0,
                                 333)}


def _resume_cli(folder, timeout=600):
    """`equivsys run --resume folder` in a subprocess: (returncode, stderr)."""
    p = subprocess.run([sys.executable, "-m", "equivsys", "run", "--resume", str(folder), "-q"],
                       capture_output=True, text=True, env=_env(), timeout=timeout)
    return p.returncode, p.stderr


def _tampered(tmp_path, src, edit_header=None, edit_arrays=None, fix_digest=True):
    folder = tmp_path / "run"
    folder.mkdir()
    rewrite(src, folder / CHECKPOINT, edit_header, edit_arrays, fix_digest=fix_digest)
    return folder


def _assert_refused(rc, err, *fragments):
    assert rc == 2, (rc, err)  # a crash is a negative status (-11 for a segfault)
    lines = err.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("equivsys: error: "), err
    assert "Traceback" not in err
    for f in fragments:
        assert f in lines[0], (f, lines[0])


def _array_of(header, arrays, *path):
    node = header["body"]
    for k in path:
        node = node[k]
    return node["__array__"]


def test_object_dtype_entry_is_refused_not_a_segfault(tmp_path, saved):
    """Finding 2: an array entry of dtype object (|O) made `run --resume` segfault."""
    def edit(arrays):
        header, _ = read_entries(saved["lms"])
        key = _array_of(header, arrays, "sim", "controller", "compensator", "xh")
        arrays[key] = arrays[key].astype(object)

    rc, err = _resume_cli(_tampered(tmp_path, saved["lms"], edit_arrays=edit))
    _assert_refused(rc, err, "checkpoint.state", "dtype object")


def test_identifier_n_beta_edited_is_refused_not_a_double_free(tmp_path, saved):
    """Finding 2: the identifier's n_beta raised from its value to 30 gave "double free or
    corruption"; now its arrays' shapes are checked against it."""
    def edit(h):
        h["body"]["sim"]["controller"]["identifier"]["n_beta"] = 30

    rc, err = _resume_cli(_tampered(tmp_path, saved["lms"], edit))
    _assert_refused(rc, err, "identifier", "n_beta")


def test_imlms_p_edited_is_refused_not_run_with_nan(tmp_path, saved):
    """Finding 2: the IMLMS incremental order p changed from 2 to 40 loaded and ran with NaN
    alpha."""
    def edit(h):
        ident = h["body"]["sim"]["controller"]["identifier"]
        assert ident["p"] == 2
        ident["p"] = 40

    rc, err = _resume_cli(_tampered(tmp_path, saved["imlms"], edit))
    _assert_refused(rc, err, "identifier")


@pytest.mark.parametrize("how", ["truncated", "empty", "flipped"])
def test_truncated_empty_or_flipped_file_is_one_line(tmp_path, saved, capsys, how):
    """Finding 2: truncated, empty or bit-flipped files gave BadZipFile / EOFError
    tracebacks."""
    data = bytearray(saved["lms"].read_bytes())
    if how == "truncated":
        data = data[: len(data) * 2 // 3]
    elif how == "empty":
        data = bytearray()
    else:
        data[len(data) // 2] ^= 0x10
    folder = tmp_path / "run"
    folder.mkdir()
    (folder / CHECKPOINT).write_bytes(bytes(data))
    assert main(["run", "--resume", str(folder), "-q"]) == 2
    _assert_refused(2, capsys.readouterr().err, "checkpoint.state")


def test_mixed_checkpoint_of_two_generations_is_refused(tmp_path, saved):
    """Finding 3: the json of sample 401 with the npz of sample 410 resumed silently. The
    checkpoint is one file now; its header with another checkpoint's arrays fails the digest,
    and with the digest recomputed, the counters."""
    header, _ = read_entries(saved["lms"])
    _, later = read_entries(saved["lms-later"])
    for fix in (False, True):
        folder = tmp_path / f"mixed-{fix}"
        folder.mkdir()
        write_entries(folder / CHECKPOINT, copy.deepcopy(header), dict(later), fix_digest=fix)
        with pytest.raises(StateFileError) as info:
            load_checkpoint(folder)
        assert "\n" not in str(info.value)
        assert ("checksum" in str(info.value)) == (not fix), str(info.value)


@pytest.mark.parametrize("k", [-100, 10 ** 9, 400, 402])
def test_edited_sample_counter_is_refused(tmp_path, saved, capsys, k):
    """Finding 3: k = -100 wrote rows out of order and k = 1e9 wrote rows never simulated;
    any k out of step with the plant's and the controller's counters is refused."""
    def edit(h):
        h["body"]["sim"]["k"] = k

    folder = _tampered(tmp_path, saved["lms"], edit)
    assert main(["run", "--resume", str(folder), "-q"]) == 2
    _assert_refused(2, capsys.readouterr().err, "k")
    assert not (folder / "timeseries.csv").exists()


@pytest.mark.parametrize("what", ["fifo", "directory", "device"])
def test_a_checkpoint_that_is_not_a_regular_file_is_refused_not_waited_on(tmp_path, what):
    """Attack: a FIFO named checkpoint.state made `run --resume` wait for ever (the state
    reader opened it, blocking for a writer); a folder or a device in its place must be one
    line as well."""
    folder = tmp_path / "run"
    folder.mkdir()
    ck = folder / CHECKPOINT
    if what == "fifo":
        os.mkfifo(ck)
    elif what == "directory":
        ck.mkdir()
    else:
        ck.symlink_to("/dev/zero")
    rc, err = _resume_cli(folder, timeout=60)
    _assert_refused(rc, err, "checkpoint.state")
    # the library's reader itself, in a subprocess so that a blocked open fails the test
    code = ("import sys; from equivsys.state import StateFileError, load_state\n"
            "try:\n    load_state(sys.argv[1])\nexcept StateFileError as e:\n    print(e)\n")
    p = subprocess.run([sys.executable, "-c", code, str(ck)], capture_output=True, text=True,
                       env=_env(), timeout=60)
    assert p.returncode == 0 and p.stdout.strip().endswith(": not a regular file"), p


def test_distinct_paths_never_collide(tmp_path):
    """Finding 3: save_state("x.a") and save_state("x.b") wrote the same x.json."""
    a = save_state({"v": np.arange(3.0)}, tmp_path / "x.a")
    b = save_state({"v": np.arange(4.0)}, tmp_path / "x.b")
    assert a != b and sorted(p.name for p in tmp_path.iterdir()) == ["x.a", "x.b"]
    assert load_state(a)["v"].size == 3 and load_state(b)["v"].size == 4


def test_older_format_is_refused_with_its_reason(tmp_path, saved):
    folder = _tampered(tmp_path, saved["lms"], lambda h: h.update(version=2))
    with pytest.raises(StateFileError, match="older equivsys"):
        load_checkpoint(folder)


def test_checkpoint_of_another_scenario_is_refused(tmp_path, saved):
    """The loop in a checkpoint must be the one its scenario builds (sizes, sample period,
    command, plant, sensor and controller configuration)."""
    other = read_entries(saved["imlms"])[0]["body"]["scenario"]

    def edit(h):
        h["body"]["scenario"] = other

    with pytest.raises(StateFileError, match="not the scenario's|differ"):
        load_checkpoint(_tampered(tmp_path, saved["lms"], edit))


@pytest.mark.parametrize("name", ["../../x", "/tmp/abs", ".."])
def test_checkpoint_scenario_named_as_a_path_is_refused(tmp_path, saved, name):
    """Attack: the scenario inside a checkpoint is checked as a scenario file is -- its name
    cannot be a path (it names the results folder of a rerun)."""
    def edit(h):
        h["body"]["scenario"]["name"] = name

    rc, err = _resume_cli(_tampered(tmp_path, saved["lms"], edit))
    _assert_refused(rc, err, "checkpoint.state", "name")


def test_fuzzed_state_files_load_or_refuse_and_never_crash():
    """Hypothesis (derandomized) mutates saved checkpoints and identifier states: byte flips,
    truncation, another run's or another kind's file, an older format, a compressed entry,
    edited scalars (counters, sizes, flags), array dtypes, shapes and values, swapped arrays,
    sub-trees of other runs. Every load raises StateFileError, or runs identically (damage)
    or to its end (edits). Run in a subprocess: an interpreter crash fails this test."""
    p = subprocess.run([sys.executable, str(HERE / "_fuzz_states.py")], capture_output=True,
                       text=True, env=_env(), timeout=900)
    last = p.stdout.strip().splitlines()[-1] if p.stdout.strip() else ""
    assert p.returncode == 0, (p.returncode, last, p.stderr[-3000:])
    assert last.startswith("fuzz: "), last
    counts = dict(zip(("examples", "refused", "identical", "edited"),
                      (int(w) for w in last.replace(",", "").split() if w.isdigit()),
                      strict=True))
    assert counts["examples"] > 500 and counts["refused"] > 300, counts
    assert counts["identical"] > 0 and counts["edited"] > 0, counts
