"""Markdown output shared by the research scripts (tables printed for the docs to quote)."""

from __future__ import annotations

import numpy as np


def table(header, rows) -> None:
    """Print a Markdown table: ``header`` (strings) and ``rows`` (sequences of strings)."""
    print("| " + " | ".join(header) + " |")
    print("|" + "---|" * len(header))
    for row in rows:
        print("| " + " | ".join(row) + " |")
    print()


def f3(v) -> str:
    """Three decimals, or ``inf`` for a non-finite value (an unstable or missing loop)."""
    return "inf" if not np.isfinite(v) else f"{v:.3f}"
