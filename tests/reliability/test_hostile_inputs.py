"""Hostile scenario and model files give one-line errors, quickly (found by an attacker):
TOML nested thousands deep or a key of 50,000 dotted parts (the parser's cost grows with its
square: gigabytes), a model.json nested 100,000 deep, a FIFO or a device as the known model."""

import os
import subprocess
import sys
import time

import pytest

from equivsys.scenarios import ScenarioError, load_scenario

DATA = os.path.join(os.path.dirname(__file__), "..", "..", "docs", "tutorials", "data",
                    "two_mode_structure.csv")


@pytest.mark.parametrize("body", ["y = " + "[" * 100_000 + "]" * 100_000 + "\n",
                                  "q = " + "{a=" * 50_000 + "1" + "}" * 50_000 + "\n",
                                  "[z]\n" + ".".join(["a"] * 50_000) + " = 1\n"])
def test_hostile_toml_is_one_scenario_error_quickly(tmp_path, body):
    p = tmp_path / "bomb.toml"
    p.write_text('name = "x"\n' + body)
    t0 = time.process_time()
    with pytest.raises(ScenarioError):
        load_scenario(p)
    assert time.process_time() - t0 < 20  # seconds, not the minutes a quadratic parse takes


def _identify(tmp_path, known):
    return subprocess.run([sys.executable, "-m", "equivsys", "identify", DATA, "--input", "u",
                           "--output", "y", "--dt", "0.2", "--order", "4", "--method", "imlms",
                           "--known-model", str(known), "--out", str(tmp_path / "fit")],
                          capture_output=True, text=True, timeout=120)


def test_deeply_nested_model_json_is_one_line(tmp_path):
    known = tmp_path / "model.json"
    known.write_text("[" * 100_000 + "]" * 100_000)
    p = _identify(tmp_path, known)
    assert p.returncode == 2 and "Traceback" not in p.stderr, p.stderr
    assert len(p.stderr.strip().splitlines()) == 1 and "--known-model" in p.stderr


@pytest.mark.skipif(not hasattr(os, "mkfifo"), reason="needs FIFOs")
def test_fifo_or_device_as_known_model_is_refused_not_waited_on(tmp_path):
    fifo = tmp_path / "fifo.json"
    os.mkfifo(fifo)
    for known in (fifo, "/dev/zero"):
        p = _identify(tmp_path, known)
        assert p.returncode == 2 and "not a regular file" in p.stderr, p.stderr


@pytest.mark.skipif(not hasattr(os, "mkfifo"), reason="needs FIFOs")
def test_fifo_or_device_as_data_file_is_refused_not_waited_on(tmp_path):
    fifo = tmp_path / "data.csv"
    os.mkfifo(fifo)
    code = ("import sys\nfrom equivsys.datafile import DataFileError, read_csv\n"
            "try:\n    read_csv(sys.argv[1])\nexcept DataFileError as e:\n    print(e)\n")
    for path in (fifo, "/dev/zero"):  # in a subprocess: a reader that blocks fails the test
        p = subprocess.run([sys.executable, "-c", code, str(path)], capture_output=True,
                           text=True, timeout=60)
        assert "not a regular file" in p.stdout, (p.stdout, p.stderr)


def test_a_header_of_many_columns_is_read_in_linear_time(tmp_path):
    from equivsys.datafile import read_csv

    names = [f"c{i}" for i in range(100_000)]
    p = tmp_path / "wide.csv"
    p.write_text(",".join(names) + "\n" + ",".join("1" for _ in names) + "\n")
    t0 = time.process_time()
    t = read_csv(p, columns=["c7"])
    assert time.process_time() - t0 < 20  # a quadratic scan of the header takes minutes
    assert t.columns(["c7"]).ravel().tolist() == [1.0]
