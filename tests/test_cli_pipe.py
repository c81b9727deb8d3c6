"""`equivsys ... | head`: a reader that goes away early ends the command quietly (status 141,
as after SIGPIPE), with no traceback."""

import os
import subprocess
import sys

import pytest


@pytest.mark.parametrize("args", [["list"], ["-v", "run", "first-order-demo"]])
def test_a_closed_pipe_ends_the_command_quietly(args, tmp_path):
    if args[-1] == "first-order-demo":
        args = args + ["--out", str(tmp_path / "run")]
    env = dict(os.environ, MPLBACKEND="Agg")
    p = subprocess.Popen([sys.executable, "-m", "equivsys", *args], stdout=subprocess.PIPE,
                         stderr=subprocess.PIPE, env=env, cwd=tmp_path)
    assert p.stdout is not None and p.stderr is not None
    p.stdout.readline()
    p.stdout.close()  # the reader has gone, like `| head -1`
    err = p.stderr.read().decode()
    rc = p.wait(timeout=300)
    assert "Traceback" not in err, err
    assert rc in (0, 141), (rc, err)
