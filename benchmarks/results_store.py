"""benchmarks/results.json: the figures of the last `make bench`, one entry per benchmark."""

from __future__ import annotations

import json
from pathlib import Path

from equivsys.io import atomic_write_text

RESULTS = Path(__file__).with_name("results.json")


def store(key: str, value) -> None:
    """Put ``value`` under ``key`` in benchmarks/results.json, written atomically
    (:func:`equivsys.io.atomic_write_text`), the other entries kept."""
    data = json.loads(RESULTS.read_text()) if RESULTS.exists() else {}
    data[key] = value
    atomic_write_text(RESULTS, json.dumps(data, indent=2))
