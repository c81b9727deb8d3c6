"""Where the commands write: results on stdout, errors and progress on stderr, and the
progress bar of ``run`` and ``study``."""

from __future__ import annotations

import math
import sys
import time
from collections.abc import Callable
from typing import IO


class _Console:
    """Where the commands write: results on stdout, errors and progress on stderr.

    ``verbosity`` is 0 with ``--quiet`` (errors only), 1 by default, 2 with ``--verbose``.
    """

    def __init__(self, verbosity: int = 1, out: IO[str] | None = None,
                 err: IO[str] | None = None) -> None:
        self.verbosity = verbosity
        self.out = out if out is not None else sys.stdout
        self.err = err if err is not None else sys.stderr

    def info(self, text: str = "") -> None:
        if self.verbosity >= 1:
            print(text, file=self.out)

    def detail(self, text: str = "") -> None:
        if self.verbosity >= 2:
            print(text, file=self.out)

    def warn(self, text: str) -> None:
        """One line on stderr, ``equivsys: warning: ...`` (not with ``--quiet``)."""
        if self.verbosity >= 1:
            print(f"equivsys: warning: {' '.join(text.split())}", file=self.err)

    def progress(self, unit: str) -> Progress | None:
        return Progress(unit, stream=self.err) if self.verbosity >= 1 else None


def _fmt_duration(seconds: float) -> str:
    seconds = max(0, int(round(seconds)))
    h, rem = divmod(seconds, 3600)
    m, s = divmod(rem, 60)
    return f"{h}:{m:02d}:{s:02d}" if h else f"{m}:{s:02d}"


class Progress:
    """A one-line progress bar with rate and remaining time, for ``progress(k, n)`` hooks.

    Draws on a terminal only (nothing when ``stream`` is not a TTY, so logs and pipes stay
    clean), at most every ``min_interval`` seconds and always at the end.

    Parameters
    ----------
    unit : str
        What is counted (``"samples"``, ``"cases"``).
    stream : file, optional
        Where to draw (default ``sys.stderr``).
    clock : callable, optional
        Monotonic clock in seconds (default :func:`time.monotonic`).
    min_interval : float
        Seconds between redraws.
    force : bool
        Draw even when ``stream`` is not a terminal.

    Examples
    --------
    >>> import io
    >>> ticks = iter([0.0, 2.0])
    >>> buf = io.StringIO()
    >>> bar = Progress("samples", stream=buf, clock=lambda: next(ticks), force=True)
    >>> bar(0, 100); bar(50, 100)
    >>> buf.getvalue().split("\\r")[-1].split("] ")[1].rstrip()
    ' 50%  50/100 samples  25 samples/s  ETA 0:02'
    """

    def __init__(self, unit: str, stream: IO[str] | None = None,
                 clock: Callable[[], float] = time.monotonic, min_interval: float = 0.2,
                 force: bool = False) -> None:
        self.unit = unit
        self.stream = stream if stream is not None else sys.stderr
        self.clock = clock
        self.min_interval = min_interval
        isatty = getattr(self.stream, "isatty", None)
        self.enabled = force or bool(isatty and isatty())
        self._start: tuple[float, int] | None = None
        self._last = -math.inf

    def __call__(self, k: int, n: int) -> None:
        """Report ``k`` of ``n`` done.

        Parameters
        ----------
        k : int
            Units done.
        n : int
            Units in all.
        """
        if not self.enabled or n <= 0:
            return
        now = self.clock()
        if self._start is None:
            self._start = (now, k)
        if k < n and now - self._last < self.min_interval:
            return
        self._last = now
        t0, k0 = self._start
        width = 30
        done = int(width * k / n)
        line = f"\r[{'#' * done}{'.' * (width - done)}] {100 * k // n:3d}%  {k}/{n} {self.unit}"
        if now > t0 and k > k0:
            rate = (k - k0) / (now - t0)
            line += f"  {rate:,.0f} {self.unit}/s  ETA {_fmt_duration((n - k) / rate)}"
        self.stream.write(line.ljust(90))
        if k >= n:
            self.stream.write("\n")
        self.stream.flush()
