"""Shared test helpers."""

import os

from hypothesis import settings

os.environ.setdefault("MPLBACKEND", "Agg")

# Property tests are reproducible in CI: the same examples every run, no example database,
# no wall-clock deadline (numba compilation would trip it). Tests may tighten max_examples.
settings.register_profile("equivsys", derandomize=True, deadline=None, database=None,
                          print_blob=True)
settings.load_profile("equivsys")
