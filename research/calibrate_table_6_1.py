"""Reproducible Table 6.1 calibration search (docs/chapter6.md, Calibration).

Runs :func:`equivsys.reproduce.table_6_1.calibrate` (grid over rho_C, rho_K, the sigma_c
normalization and the averaging window on the exact truncated models) and writes
``calibration-6.1.md`` to the folder given (default ``out/calibration``).

Usage::

    python research/calibrate_table_6_1.py [OUT_DIR]
"""

import sys
from pathlib import Path

from equivsys.reproduce.table_6_1 import calibrate

if __name__ == "__main__":
    out = Path(sys.argv[1]) if len(sys.argv) > 1 else Path("out/calibration")
    print(calibrate(out))
