"""Interrupted runs resume bit-identically: SIGINT and SIGTERM stop a closed-loop run at a
sample boundary and write its checkpoint; after SIGKILL the last periodic checkpoint resumes.
Real subprocesses and real signals, and the interrupt that lands inside a sample.

The run: the helicopter with its published gains over 4000 s with a (zero) sensor bias fault
from the start, which keeps the loop on the per-sample Python path, so that a signal lands in
the middle of a sample as often as not."""

import os
import re
import signal
import subprocess
import sys
import time
from importlib import resources
from pathlib import Path

import numpy as np
import pytest

from equivsys.cli import main
from equivsys.design import Compensator
from equivsys.report.run_output import write_run
from equivsys.scenarios import RunInterrupted, load_scenario, resume_run, run_scenario
from equivsys.scenarios.runner import CHECKPOINT, load_checkpoint

SRC = str(Path(__file__).resolve().parents[2] / "src")
DURATION = 4000.0


def _env():
    return {**os.environ, "PYTHONPATH": SRC + os.pathsep + os.environ.get("PYTHONPATH", "")}


@pytest.fixture(scope="module")
def slow(tmp_path_factory):
    """The scenario file and the timeseries.csv of its uninterrupted run."""
    root = tmp_path_factory.mktemp("slow")
    text = (resources.files("equivsys.scenarios") / "helicopter-failure-fixed.toml").read_text()
    text = text.replace("duration_s = 200.0", f"duration_s = {DURATION}")
    text += '\n[[sensor_faults]]\nkind = "bias"\nt0 = 0.0\nvalue = 0.0\n'
    path = root / "slow.toml"
    path.write_text(text)
    ref = root / "ref"
    res = run_scenario(load_scenario(path))
    write_run(res, ref, figures=False)
    return path, (ref / "timeseries.csv").read_bytes(), res


def _start(scenario, out, every="0.2"):
    return subprocess.Popen([sys.executable, "-m", "equivsys", "run", str(scenario), "--out",
                             str(out), "--checkpoint-every", every, "-q"],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                            env=_env())


def _wait_for_checkpoint(proc, out, timeout=300.0):
    t0 = time.monotonic()
    while not (out / CHECKPOINT).is_file():
        assert proc.poll() is None, ("the run ended before its first checkpoint",
                                     proc.communicate())
        assert time.monotonic() - t0 < timeout, "no checkpoint"
        time.sleep(0.02)


def _resume_and_compare(out, ref_csv):
    assert main(["run", "--resume", str(out), "-q"]) == 0
    assert not (out / CHECKPOINT).exists()
    assert not [p for p in out.iterdir() if p.name.startswith(".")]  # no leftovers
    assert (out / "timeseries.csv").read_bytes() == ref_csv


@pytest.mark.parametrize("sig, status", [(signal.SIGINT, 130), (signal.SIGTERM, 143)])
def test_signal_writes_a_checkpoint_that_resumes_bit_identically(tmp_path, slow, sig,
                                                                 status):
    """Finding 1: Ctrl-C resumed to a different record (the interrupted sample half applied),
    and SIGTERM wrote no checkpoint and printed nothing."""
    scenario, ref_csv, ref = slow
    out = tmp_path / "run"
    proc = _start(scenario, out)
    _wait_for_checkpoint(proc, out)
    time.sleep(0.3)
    proc.send_signal(sig)
    _, err = proc.communicate(timeout=300)
    assert proc.returncode == status, err
    m = re.search(r"run stopped at sample (\d+); resume with `equivsys run --resume ", err)
    assert m, err
    k = int(m.group(1))
    assert 0 < k <= int(DURATION * 20)
    assert load_checkpoint(out)[2].k == k  # written at the signal, not an older periodic one
    _resume_and_compare(out, ref_csv)


def test_sigkill_after_a_periodic_checkpoint_resumes_bit_identically(tmp_path, slow):
    scenario, ref_csv, ref = slow
    out = tmp_path / "run"
    proc = _start(scenario, out, every="0.1")
    _wait_for_checkpoint(proc, out)
    time.sleep(0.5)
    proc.kill()
    proc.communicate(timeout=60)
    assert proc.returncode == -signal.SIGKILL
    assert 0 < load_checkpoint(out)[2].k
    _resume_and_compare(out, ref_csv)


def _mid_sample(monkeypatch, action, at=1500):
    """Make the compensator's update (the middle of a sample on the per-sample path) do
    ``action`` at its ``at``-th call."""
    calls = [0]
    update = Compensator.update

    def patched(self, *args, **kwargs):
        calls[0] += 1
        if calls[0] == at:
            action()
        return update(self, *args, **kwargs)

    monkeypatch.setattr(Compensator, "update", patched)


def test_ctrl_c_inside_a_sample_finishes_the_sample(tmp_path, slow, monkeypatch):
    """Finding 1's deterministic reproduction: a SIGINT delivered inside the compensator's
    update at its 1500th call. The sample is completed, the checkpoint is written at a later
    boundary, and the resumed record is the uninterrupted one."""
    scenario, ref_csv, ref = slow
    sc = load_scenario(scenario)
    _mid_sample(monkeypatch, lambda: os.kill(os.getpid(), signal.SIGINT))
    with pytest.raises(RunInterrupted) as info:
        run_scenario(sc, checkpoint_dir=tmp_path, checkpoint_every=3600.0)
    # the sample is finished, and the loop stops at the next boundary it checks (the end of
    # its 1 % slice of the run)
    assert 1500 <= info.value.k <= 1500 + int(DURATION * 20) // 100
    assert info.value.signal == signal.SIGINT
    monkeypatch.undo()
    res = resume_run(tmp_path)
    assert np.array_equal(res.record.u, ref.record.u)
    assert np.array_equal(res.record.y, ref.record.y)


def test_keyboard_interrupt_inside_a_sample_saves_nothing_half_applied(tmp_path, slow,
                                                                      monkeypatch):
    """A KeyboardInterrupt raised inside a sample (not through the signal handler: a second
    Ctrl-C, or a callback's) leaves the state half way through that sample: it is not saved.
    Without an earlier checkpoint the interrupt propagates; with one, that checkpoint is what
    resumes, bit-identically."""
    scenario, ref_csv, ref = slow
    sc = load_scenario(scenario)

    def boom():
        raise KeyboardInterrupt

    _mid_sample(monkeypatch, boom)
    with pytest.raises(KeyboardInterrupt):
        run_scenario(sc, checkpoint_dir=tmp_path / "a", checkpoint_every=3600.0)
    assert not (tmp_path / "a" / CHECKPOINT).exists()
    monkeypatch.undo()
    _mid_sample(monkeypatch, boom, at=20000)
    with pytest.raises(RunInterrupted) as info:
        run_scenario(sc, checkpoint_dir=tmp_path / "b", checkpoint_every=0.1)
    assert 0 < info.value.k < 20000
    monkeypatch.undo()
    assert np.array_equal(resume_run(tmp_path / "b").record.u, ref.record.u)
