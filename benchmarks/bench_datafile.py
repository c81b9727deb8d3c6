"""Memory and time of ``read_csv`` (the reader of ``equivsys identify``) on 20 MB records,
against baselines measured in the same run.

Two records of 4 columns (:data:`RECORDS`): short fields (a sample count, a two-level input,
outputs of 2-3 digits: about 3 bytes a value, where a Python object per value costs most) and
the full precision of doubles (about 20 bytes a value). Read by

* this tree's :func:`equivsys.datafile.read_csv`;
* the same function at :data:`BASELINE` (the commit before the reader streamed its file: the
  text held whole, a list of lines, a Python float per value), its source taken with
  ``git show`` and run against this tree's other modules;
* ``numpy.loadtxt`` on the same file (a numeric parser with no per-line messages).

Each reads the whole file (every column) in a fresh interpreter, twice: once under
``tracemalloc`` (peak of the memory Python and numpy allocate while reading) and once without
it (the process's peak resident set, ``VmHWM`` of ``/proc/self/status``, less its resident
set before the read; includes what the allocator keeps). Figures are ratios to the file
size; target: this tree at most 4 x in both (the 8-byte doubles of a record of 3-byte fields
are 2.7 x already). Also shown: thread CPU time of the read, best of :data:`ROUNDS`, and the
ratio to ``numpy.loadtxt``.

Also the CPU time of reading a header of :data:`WIDTHS` columns and one row (no ``columns=``),
whose ratio shows how the time grows with the width: 10 for 10 times the columns if the
reader's work is linear (Python's cyclic garbage collector, which scans the whole heap more
often as more objects are made, adds to it: about 20 measured), 100 when it looked each column
up by a scan of the header (6,000 / 60,000 columns: 0.19 / 18 s).

Results go to ``benchmarks/results.json`` under ``"datafile"``.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
import tempfile
from pathlib import Path

import numpy as np
from results_store import store  # benchmarks/ is on sys.path (run.py is the script)

HERE = Path(__file__).parent
ROOT = HERE.parent
#: The commit whose reader is the baseline.
BASELINE = "bee1f8d"
#: Size of the record read, bytes (about).
SIZE = 20 * 1024 ** 2
#: Timing rounds (best of).
ROUNDS = 3
#: Header widths (columns) of the wide records, the second ten times the first.
WIDTHS = (6_000, 60_000)

_SCRIPT = r'''
import json, sys, time, tracemalloc, types
import numpy as np
which, path, mode, src = sys.argv[1], sys.argv[2], sys.argv[3], sys.argv[4]
if which == "tree":
    from equivsys.datafile import read_csv
    read = lambda: read_csv(path)
elif which == "baseline":
    mod = types.ModuleType("baseline_datafile")
    sys.modules["baseline_datafile"] = mod  # dataclasses look their module up
    exec(compile(open(src).read(), "baseline_datafile.py", "exec"), mod.__dict__)
    read = lambda: mod.read_csv(path)
else:
    read = lambda: np.loadtxt(path, delimiter=",", skiprows=1)
if mode == "trace":
    tracemalloc.start()
    out = read()
    peak = tracemalloc.get_traced_memory()[1]
    tracemalloc.stop()
    print(json.dumps({"peak": peak}))
elif mode == "rss":
    def status(key):  # kB; VmHWM is this process's peak (ru_maxrss keeps the parent's)
        line = next(ln for ln in open("/proc/self/status") if ln.startswith(key + ":"))
        return int(line.split()[1]) * 1024
    before = status("VmRSS")
    out = read()
    print(json.dumps({"rss": max(0, status("VmHWM") - before)}))
else:
    best = float("inf")
    for _ in range(int(mode)):
        t0 = time.thread_time(); out = read(); best = min(best, time.thread_time() - t0)
        del out
    print(json.dumps({"cpu": best}))
'''


#: The records read: name to (bytes per row, the text of a row of 4 values).
RECORDS = {
    # a logger's record: a sample count, an input of a few levels, two outputs of 3 digits
    "short fields": (22, lambda k, v: f"{k},{int(v[0] > 0)},{v[1]:.3g},{v[2]:.2g}"),
    # the full precision of doubles (what write_csv with fmt="%r" would write)
    "full precision": (80, lambda k, v: f"{k * 0.05!r},{v[0]!r},{v[1]!r},{v[2]!r}"),
}


def make_record(path: Path, kind: str, size: int = SIZE) -> int:
    """Write a record of about ``size`` bytes of the kind named in :data:`RECORDS`."""
    per_row, row = RECORDS[kind]
    rows = size // per_row
    data = np.random.default_rng(0).standard_normal((rows, 3)).tolist()
    lines = ["t,u,y_1,y_2"] + [row(k, v) for k, v in enumerate(data)]
    path.write_text("\n".join(lines) + "\n")
    return path.stat().st_size


def _measure(which: str, path: Path, mode: str, src: Path) -> float:
    env = dict(os.environ, OPENBLAS_NUM_THREADS="1", OMP_NUM_THREADS="1")
    out = subprocess.run([sys.executable, "-c", _SCRIPT, which, str(path), mode, str(src)],
                         capture_output=True, text=True, env=env, cwd=ROOT)
    if out.returncode:
        raise RuntimeError(f"{which} {mode}: {out.stderr.strip().splitlines()[-1:]}")
    return float(next(iter(json.loads(out.stdout.strip().splitlines()[-1]).values())))


def run() -> str:
    """Measure and return the printed table.

    Returns
    -------
    str
        The ratios and the figures they come from.
    """
    names = {"tree": "read_csv (this tree)", "baseline": f"read_csv at {BASELINE}",
             "loadtxt": "numpy.loadtxt"}
    lines = [f"load average {os.getloadavg()[0]:.2f}; fresh interpreter per figure; peak "
             "traced (tracemalloc) and peak RSS growth (VmHWM) over the read, as multiples "
             "of the file size; target: this tree <= 4 x"]
    stored: dict = {"baseline": BASELINE, "loadavg": os.getloadavg()[0]}
    with tempfile.TemporaryDirectory() as tmp:
        tmpd = Path(tmp)
        src = tmpd / "baseline_datafile.py"
        src.write_text(subprocess.run(["git", "show", f"{BASELINE}:src/equivsys/datafile.py"],
                                      capture_output=True, text=True, check=True,
                                      cwd=ROOT).stdout)
        for kind in RECORDS:
            path = tmpd / "record.csv"
            size = make_record(path, kind)
            res = {w: {"peak": _measure(w, path, "trace", src),
                       "rss": _measure(w, path, "rss", src),
                       "cpu": _measure(w, path, str(ROUNDS), src)} for w in names}
            lines.append(f"-- {kind}: {size / 1e6:.1f} MB, 4 columns")
            for w, r in res.items():
                lines.append(f"{names[w]:<24} peak traced {r['peak'] / size:5.1f} x "
                             f"({r['peak'] / 1e6:7.1f} MB), peak RSS growth "
                             f"{r['rss'] / size:5.1f} x ({r['rss'] / 1e6:7.1f} MB), "
                             f"{r['cpu']:.2f} s CPU ({r['cpu'] / res['loadtxt']['cpu']:.1f} x "
                             "loadtxt)")
            t, b = res["tree"], res["baseline"]
            lines.append(f"this tree / baseline: peak traced {t['peak'] / b['peak']:.3f}, "
                         f"peak RSS growth {t['rss'] / b['rss']:.3f}, CPU "
                         f"{t['cpu'] / b['cpu']:.2f}")
            stored[kind] = {"file_bytes": size, **{f"{w}_{k}": v for w, r in res.items()
                                                   for k, v in r.items()}}
        stored["wide header"] = wide = wide_headers(tmpd)
        a, b = (wide[f"{w}_columns_cpu"] for w in WIDTHS)
        lines.append(f"-- header of {WIDTHS[0]} / {WIDTHS[1]} columns, one row: {a:.3f} / "
                     f"{b:.3f} s CPU, ratio {b / a:.1f} (10 if linear in the width)")
    store("datafile", stored)
    return "\n".join(lines)


def wide_headers(tmpd: Path) -> dict:
    """Thread CPU time (s, best of :data:`ROUNDS`) of ``read_csv`` on a header of each of
    :data:`WIDTHS` columns and one row, in this process."""
    import time

    from equivsys.datafile import read_csv

    out = {}
    for width in WIDTHS:
        path = tmpd / f"wide_{width}.csv"
        path.write_text(",".join(f"c{i}" for i in range(width)) + "\n"
                        + ",".join("1" * width) + "\n")
        best = float("inf")
        for _ in range(ROUNDS):
            t0 = time.thread_time()
            read_csv(path)
            best = min(best, time.thread_time() - t0)
        out[f"{width}_columns_cpu"] = best
    return out


if __name__ == "__main__":
    print(run())
