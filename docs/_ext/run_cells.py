"""Run a tutorial script cell by cell (``# %%`` markers) and record each cell's printed output.

``python run_cells.py SCRIPT RESULT.json`` executes SCRIPT in one namespace, as ``python
SCRIPT`` would (``__file__`` and ``__name__ == "__main__"`` set), and writes a JSON list with
one ``{"source": ..., "stdout": ...}`` per cell. Used by ``tutorials.py`` for the docs site.
"""

from __future__ import annotations

import contextlib
import io
import json
import sys
from pathlib import Path


def cells(text: str) -> list[str]:
    """The script split before every line that starts with ``# %%`` (the first part too)."""
    out: list[list[str]] = [[]]
    for line in text.splitlines(keepends=True):
        if line.startswith("# %%"):
            out.append([])
        out[-1].append(line)
    return ["".join(c) for c in out if "".join(c).strip()]


def main(script: str, result: str) -> None:
    path = Path(script).resolve()
    sys.path.insert(0, str(path.parent))
    ns = {"__file__": str(path), "__name__": "__main__"}
    record = []
    for src in cells(path.read_text()):
        buf = io.StringIO()
        with contextlib.redirect_stdout(buf):
            exec(compile(src, str(path), "exec"), ns)  # noqa: S102 - the tutorial itself
        record.append({"source": src, "stdout": buf.getvalue()})
    Path(result).write_text(json.dumps(record, indent=1))


if __name__ == "__main__":
    main(sys.argv[1], sys.argv[2])
