"""Measured records as text tables (CSV), read without pandas; errors name the line or column.

A record is a text file with one header row of column names and one row per sample::

    # lines starting with '#' and blank lines are skipped
    t,u,y
    0.00,1.0,0.000
    0.05,1.0,0.019

The separator is a comma, a semicolon, a tab or white space (taken from the header row). A
column whose name carries a unit in brackets (``u_1 [V]``, as in the ``timeseries.csv`` that
``equivsys run`` writes) may be asked for by its name without the unit (``u_1``) when that is
unambiguous.
Every failure is a :class:`DataFileError` with a one-line message naming the file and the
line or column (``data.csv: line 12, column 'y': 'abc' is not a number``).
"""

from __future__ import annotations

import array
import io
import math
import os
import stat
from collections.abc import Iterator, Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from numpy.typing import ArrayLike

from equivsys.io import atomic_write_text

__all__ = ["DataFileError", "DataTable", "read_csv", "write_csv", "resolve_column"]

#: Refuse files larger than this (a record for identification is small).
MAX_BYTES = 512 * 1024 ** 2


class DataFileError(ValueError):
    """A data file is missing, unreadable or malformed (one-line message)."""


def _base(name: str) -> str:
    head, sep, _ = name.partition(" [")
    return head.strip() if sep and name.endswith("]") else name


def resolve_column(path: str, name: str, names: Sequence[str]) -> str:
    """The header name a requested column means: itself, or the one name ``NAME [unit]``.

    Parameters
    ----------
    path : str
        The file (for the message).
    name : str
        The column asked for.
    names : sequence of str
        The header's names.

    Returns
    -------
    str
        The header name.

    Raises
    ------
    DataFileError
        No such column (the message lists the available names), or more than one column with
        that name and different units.

    Examples
    --------
    >>> resolve_column("r.csv", "u_1", ["t [s]", "u_1 [V]", "y_1 [m]"])
    'u_1 [V]'
    """
    if name in names:
        return name
    hits = [n for n in names if _base(n) == name]
    if len(hits) == 1:
        return hits[0]
    if hits:
        raise DataFileError(f"{path}: column {name!r} is ambiguous: "
                            f"{', '.join(repr(h) for h in hits)}; give the full name")
    raise DataFileError(f"{path}: no column {name!r} (columns: {', '.join(names)})")


@dataclass(frozen=True)
class DataTable:
    """Columns of a record read by :func:`read_csv`.

    Attributes
    ----------
    path : str
        The file.
    names : tuple of str
        Column names, in file order.
    data : dict
        Name to a float array of length N, for the columns parsed.
    """

    path: str
    names: tuple[str, ...]
    data: dict[str, np.ndarray]

    def __len__(self) -> int:
        return len(next(iter(self.data.values()))) if self.data else 0

    def columns(self, names: Sequence[str]) -> np.ndarray:
        """The named columns as one array.

        Parameters
        ----------
        names : sequence of str
            Column names.

        Returns
        -------
        ndarray, shape (N, len(names))
            The values.

        Examples
        --------
        >>> t = DataTable("x.csv", ("u", "y"), {"u": np.ones(2), "y": np.zeros(2)})
        >>> t.columns(["y", "u"]).tolist()
        [[0.0, 1.0], [0.0, 1.0]]
        """
        keys = [resolve_column(self.path, n, tuple(self.data)) for n in names]
        return np.column_stack([self.data[k] for k in keys]) if names else \
            np.zeros((len(self), 0))


def _split(line: str, sep: str | None) -> list[str]:
    return [f.strip() for f in (line.split(sep) if sep else line.split())]


def read_csv(path: str | os.PathLike, columns: Sequence[str] | None = None) -> DataTable:
    """Read a record (header row of names, one row per sample).

    Parameters
    ----------
    path : path-like
        The file.
    columns : sequence of str, optional
        Columns to parse as numbers (default all); they must exist, named in full or without
        a bracketed unit (:func:`resolve_column`). Other columns may hold anything.

    Returns
    -------
    DataTable
        Names and the parsed columns.

    Raises
    ------
    DataFileError
        Missing or unreadable file, no header, a missing or duplicated column, a row with the
        wrong number of fields, a value that is not a finite number, no data rows.

    Notes
    -----
    The text is read and parsed :data:`CHUNK_CHARS` characters at a time, each value checked
    and stored as a double as it is read: the memory taken is that of the values parsed (8
    bytes each) and of one chunk, about twice the file for a record of 3-character fields and
    less than the file for full-precision ones (``python benchmarks/run.py datafile``).

    Examples
    --------
    >>> import tempfile, pathlib
    >>> p = pathlib.Path(tempfile.mkdtemp()) / "r.csv"
    >>> _ = p.write_text("# a record\\nu,y\\n1,0.5\\n0,0.25\\n")
    >>> read_csv(p).columns(["u", "y"]).tolist()
    [[1.0, 0.5], [0.0, 0.25]]
    >>> _ = p.write_text("t [s],u [V]\\n0,1\\n0.1,2\\n")
    >>> t = read_csv(p, columns=["u"]); t.names, t.columns(["u"]).ravel().tolist()
    (('t [s]', 'u [V]'), [1.0, 2.0])
    """
    p = Path(path)
    try:
        st = p.stat()
    except FileNotFoundError:
        raise DataFileError(f"{p}: no such file") from None
    except OSError as exc:
        raise DataFileError(f"{p}: cannot read ({exc.strerror})") from None
    if p.is_dir():
        raise DataFileError(f"{p}: is a folder, expected a data file")
    if not stat.S_ISREG(st.st_mode):  # a FIFO would block for ever, a device never end
        raise DataFileError(f"{p}: not a regular file, expected a data file")
    size = st.st_size
    if size > MAX_BYTES:
        raise DataFileError(f"{p}: {size} bytes is too large for a record")
    try:
        with open(p, encoding="utf-8-sig", newline="") as fh:
            try:
                return _parse(p, _lines(fh), columns)
            except DataFileError:
                while fh.read(CHUNK_CHARS):  # a file that is no text is said so first
                    pass
                raise
    except UnicodeDecodeError:
        raise DataFileError(f"{p}: not a text file (UTF-8 expected)") from None
    except OSError as exc:
        raise DataFileError(f"{p}: cannot read ({exc.strerror})") from None


#: Characters read from a record at a time: the text is parsed a chunk at a time, so that
#: reading takes the parsed values (8 bytes each) and one chunk of memory, not a Python
#: object per line and per value.
CHUNK_CHARS = 1 << 20


def _lines(fh: io.TextIOBase) -> Iterator[tuple[int, str]]:
    """``(number, stripped line)`` of the non-blank lines not starting with '#', numbered
    as ``str.splitlines`` numbers the whole text (every line break it knows)."""
    pending: list[str] = []  # the end of the text read, not known to be a whole line yet
    number = 0
    while True:
        chunk = fh.read(CHUNK_CHARS)
        if not chunk:
            parts = "".join(pending).splitlines()
        else:
            parts = chunk.splitlines(keepends=True)
            if len(parts) < 2:  # no line ends inside the chunk: a long line, or a final
                pending.append(chunk)  # "\r" that a "\n" may follow
                continue
            # the first part completes the pending text (which may hold whole lines that
            # ended in "\r"); the last may go on in the next chunk; the others are lines
            parts[:1] = ("".join(pending) + parts[0]).splitlines()
            pending = [parts.pop()]
        for ln in parts:
            number += 1
            ln = ln.strip()  # also the line break a part keeps (str.isspace characters)
            if ln and not ln.startswith("#"):
                yield number, ln
        if not chunk:
            return


def _parse(p: Path, lines: Iterator[tuple[int, str]],
           columns: Sequence[str] | None) -> DataTable:
    """The header and the rows of a record, each value checked as it is read."""
    first = next(lines, None)
    if first is None:
        raise DataFileError(f"{p}: empty file (expected a header row of column names)")
    hline, header = first
    sep = next((s for s in (",", ";", "\t") if s in header), None)
    names = _split(header, sep)
    seen: set[str] = set()
    for k, name in enumerate(names, start=1):
        if not name:
            raise DataFileError(f"{p}: line {hline}: column {k} has no name")
        if name in seen:  # one pass: a header of many columns is read in linear time
            raise DataFileError(f"{p}: line {hline}: column name {name!r} appears twice")
        seen.add(name)
    if all(_is_number(n) for n in names):
        raise DataFileError(f"{p}: line {hline}: expected a header row of column names, got "
                            "numbers")
    wanted = list(names) if columns is None else list(
        dict.fromkeys(resolve_column(str(p), c, names) for c in columns))
    values = {name: array.array("d") for name in wanted}  # 8 bytes a value, no object each
    parse = [(name, names.index(name), values[name].append) for name in wanted]
    width = len(names)
    rows = 0
    for i, ln in lines:
        fields = _split(ln, sep)
        if len(fields) != width:
            raise DataFileError(f"{p}: line {i}: expected {width} fields like the header, "
                                f"got {len(fields)}")
        for name, k, append in parse:
            try:
                v = float(fields[k])
            except ValueError:
                raise DataFileError(f"{p}: line {i}, column {name!r}: {fields[k]!r} is not a "
                                    "number") from None
            if not math.isfinite(v):
                raise DataFileError(f"{p}: line {i}, column {name!r}: {fields[k]} is not a "
                                    "finite number")
            append(v)
        rows += 1
    if rows == 0:
        raise DataFileError(f"{p}: no data rows after the header")
    return DataTable(str(p), tuple(names),
                     {n: np.frombuffer(v, dtype=np.float64) for n, v in values.items()})


def _is_number(s: str) -> bool:
    try:
        float(s)
    except ValueError:
        return False
    return True


def write_csv(path: str | os.PathLike, names: Sequence[str], data: ArrayLike,
              comments: Sequence[str] = (), fmt: str = "%.10g") -> Path:
    """Write a record readable by :func:`read_csv`, atomically.

    Parameters
    ----------
    path : path-like
        Destination.
    names : sequence of str
        Column names.
    data : array_like, shape (N, len(names))
        Values.
    comments : sequence of str
        Lines written first, each prefixed by ``"# "``.
    fmt : str
        printf-style format of each value.

    Returns
    -------
    Path
        The destination.

    Examples
    --------
    >>> import tempfile, pathlib
    >>> p = write_csv(pathlib.Path(tempfile.mkdtemp()) / "w.csv", ["u", "y"], [[1, 2.5]])
    >>> p.read_text()
    'u,y\\n1,2.5\\n'
    """
    data = np.asarray(data, dtype=float)
    names = list(names)
    if data.ndim != 2 or data.shape[1] != len(names):
        raise ValueError(f"data: expected shape (N, {len(names)}), got {data.shape}")
    out = [f"# {c}" for c in comments] + [",".join(names)]
    out += [",".join(fmt % v for v in row) for row in data]
    return atomic_write_text(path, "\n".join(out) + "\n")
