"""`make bench`: run every benchmarks/bench_*.py module's ``run()`` and print its table.

Timing lives here, never in the test suite. Each module measures its own baseline in the same
run and prints ratios against it, in thread CPU time (best of rounds), with numpy's BLAS on one
thread unless ``OPENBLAS_NUM_THREADS`` says otherwise.
"""

from __future__ import annotations

import importlib.util
import os
import platform
import sys
import time
from pathlib import Path


def main() -> int:
    # single-threaded numpy/BLAS unless told otherwise: the benchmarks time thread CPU time
    # (the machine may be shared), which is the whole work only on one thread
    for var in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS"):
        os.environ.setdefault(var, "1")
    here = Path(__file__).parent
    print(f"equivsys benchmarks on {platform.machine()} {platform.processor() or ''} "
          f"python {platform.python_version()}")
    only = sys.argv[1:]
    for path in sorted(here.glob("bench_*.py")):
        if only and not any(o in path.stem for o in only):
            continue
        spec = importlib.util.spec_from_file_location(path.stem, path)
        mod = importlib.util.module_from_spec(spec)
        spec.loader.exec_module(mod)
        t0 = time.perf_counter()
        print(f"\n== {path.stem} ==")
        print(mod.run())
        print(f"({time.perf_counter() - t0:.1f} s)")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
