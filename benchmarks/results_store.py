"""benchmarks/results.json: the figures of the last `make bench`, one entry per benchmark."""

from __future__ import annotations

import json
import os
import tempfile
from pathlib import Path

RESULTS = Path(__file__).with_name("results.json")


def store(key: str, value) -> None:
    """Put ``value`` under ``key`` in benchmarks/results.json, written atomically (a temporary
    file beside it, then a rename), the other entries kept."""
    data = json.loads(RESULTS.read_text()) if RESULTS.exists() else {}
    data[key] = value
    fd, tmp = tempfile.mkstemp(dir=RESULTS.parent, suffix=".tmp")
    with os.fdopen(fd, "w") as fh:
        json.dump(data, fh, indent=2)
    os.replace(tmp, RESULTS)
