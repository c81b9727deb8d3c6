"""A study killed partway and rerun computes only the missing cases; results.csv is identical."""

import json
import os
import signal
import subprocess
import sys
import time

from equivsys.studies import get_study, run_study

SLOW_CLI = """
import sys, time
import equivsys.studies.cases as c
orig = c.evaluate_case
def slow(p):
    time.sleep(0.15)
    return orig(p)
c.evaluate_case = slow
from equivsys.cli import main
sys.exit(main(sys.argv[1:]))
"""


def test_killed_run_resumes_to_identical_results(tmp_path):
    total = get_study("step-size").quick.size
    full = run_study("step-size", quick=True, workers=1, out=tmp_path / "full")
    part = tmp_path / "part"
    proc = subprocess.Popen([sys.executable, "-c", SLOW_CLI, "study", "step-size", "--quick",
                             "--workers", "1", "--out", str(part)],
                            stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    deadline = time.monotonic() + 120
    try:
        while time.monotonic() < deadline:
            if part.joinpath("cases").is_dir() and any(part.joinpath("cases").glob("*.json")):
                break
            if proc.poll() is not None:
                break
            time.sleep(0.02)
        os.kill(proc.pid, signal.SIGKILL)
    finally:
        proc.wait(timeout=30)
    assert proc.returncode == -signal.SIGKILL
    assert not (part / "results.csv").exists()
    done = sorted(part.joinpath("cases").glob("*.json"))
    n_done = sum(len(json.loads(p.read_text())["cases"]) for p in done)
    assert 1 <= n_done < total
    before = {p.name: p.read_bytes() for p in done}
    res = run_study("step-size", quick=True, workers=1, out=part)
    assert (res.reused, res.computed) == (n_done, total - n_done)
    assert {p.name: p.read_bytes() for p in done} == before
    assert (part / "results.csv").read_bytes() == (tmp_path / "full/results.csv").read_bytes()
    assert full.rows == res.rows


def test_corrupt_case_file_is_recomputed(tmp_path):
    run_study("plant-b", quick=True, workers=1, out=tmp_path)
    ref = (tmp_path / "results.csv").read_bytes()
    victim = sorted((tmp_path / "cases").glob("*.json"))[0]
    n_lost = len(json.loads(victim.read_text())["cases"])
    victim.write_text("{ truncated")
    res = run_study("plant-b", quick=True, workers=1, out=tmp_path)
    assert n_lost >= 1 and res.computed == n_lost
    assert res.reused == get_study("plant-b").quick.size - n_lost
    assert (tmp_path / "results.csv").read_bytes() == ref
