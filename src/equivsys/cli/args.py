"""The argument checks of the command line: the parser with one-line errors, the types of the
numeric options, names checked against their choices (with a suggestion for a misspelt one)
and output folders checked for writing. A user error is a :class:`UsageError`."""

from __future__ import annotations

import argparse
import difflib
import math
import tempfile
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import NoReturn


class UsageError(Exception):
    """A user error: reported as one line on stderr, exit status 2."""



class _Parser(argparse.ArgumentParser):
    """argparse with one-line errors (no usage block) and a pointer to ``--help``."""

    def error(self, message: str) -> NoReturn:
        self.exit(2, f"{self.prog}: error: {message} (see '{self.prog} --help')\n")


#: ``equivsys.scenarios.schema.MAX_SEED``, written out so that the command line starts without
#: importing the scenarios package (and numba); tests/reliability/test_seed_range.py checks both.
MAX_SEED = (1 << 63) - 1


def _int_at_least(low: int, high: int | None = None) -> Callable[[str], int]:
    def parse(text: str) -> int:
        want = f">= {low}" if high is None else \
            f"from {low} to {'2**63 - 1' if high == MAX_SEED else high}"
        try:
            value = int(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"expected an integer {want}, got {text!r}") \
                from None
        if value < low or (high is not None and value > high):
            raise argparse.ArgumentTypeError(f"expected an integer {want}, got {value}")
        return value

    return parse


def _positive_seconds(text: str) -> float:
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(
            f"expected a number of seconds > 0, got {text!r}") from None
    if not (math.isfinite(value) and value > 0):
        raise argparse.ArgumentTypeError(f"expected a number of seconds > 0, got {text}")
    return value


def _suggest(name: str, choices: Sequence[str]) -> str:
    """`` (did you mean 'x'?)`` for a misspelt name, or an empty string."""
    close = [repr(c) for c in difflib.get_close_matches(name, list(choices), n=3, cutoff=0.6)]
    if not close:
        return ""
    return "; did you mean " + (" or ".join(close) if len(close) < 3 else
                                f"{', '.join(close[:-1])} or {close[-1]}") + "?"


def _check_name(kind: str, name: str, choices: Sequence[str]) -> None:
    if name not in choices:
        raise UsageError(f"unknown {kind} {name!r}{_suggest(name, choices)} "
                         f"('equivsys list' shows them all)")


def _writable_folder(option: str, path: Path) -> Path:
    """Create ``path`` (a folder) if needed and check that files can be written in it; a
    folder holding a run's checkpoint is refused (only ``run --resume`` writes there)."""
    if option != "--resume" and (path / "checkpoint.state").exists():
        raise UsageError(f"{option} {path}: holds the checkpoint of an interrupted run; "
                         f"continue it with 'equivsys run --resume {path}' or choose another "
                         "folder")
    existing = path
    while not existing.exists() and existing != existing.parent:
        existing = existing.parent
    if existing.exists() and not existing.is_dir():
        what = "is a file," if existing == path else f"is inside {existing}, a file,"
        raise UsageError(f"{option} {path}: {what} not a folder")
    try:
        path.mkdir(parents=True, exist_ok=True)
        with tempfile.TemporaryFile(dir=path):
            pass
    except OSError as exc:
        reason = exc.strerror or type(exc).__name__
        raise UsageError(f"{option} {path}: cannot write files there ({reason})") from None
    return path



_UNITS = {"": 1, "K": 1024, "M": 1024 ** 2, "G": 1024 ** 3, "T": 1024 ** 4}


def _size(text: str) -> int:
    t = text.strip().upper().removesuffix("B").removesuffix("I")
    unit = t[-1:] if t[-1:] in _UNITS and t[-1:] else ""
    try:
        value = float(t[:-1] if unit else t) * _UNITS[unit]
    except ValueError:
        raise argparse.ArgumentTypeError(
            f"expected a size such as 4G, 500M or 100000 (bytes), got {text!r}") from None
    if not (math.isfinite(value) and value > 0):
        raise argparse.ArgumentTypeError(f"expected a size > 0, got {text!r}")
    return int(value)


def _fmt_size(n: float) -> str:
    for unit in ("T", "G", "M", "K"):
        if n >= _UNITS[unit]:
            return f"{n / _UNITS[unit]:.3g}{unit}"
    return f"{int(n)}B"
