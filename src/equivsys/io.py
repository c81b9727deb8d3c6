"""Atomic file output: write to a temporary name in the same folder, then rename.

Every file is created with mode ``0666`` less the process's umask (``0644`` under the usual
umask 022), as ``open()`` would; the temporary file is made with ``O_CREAT | O_EXCL`` under a
random name, so nothing else can be written in its place. JSON is strict (RFC 8259): a
non-finite number is written as ``null`` and the file says which entries were (see
:func:`strict_json`).
"""

from __future__ import annotations

import json
import math
import os
import re
import secrets
from collections.abc import Callable
from pathlib import Path
from typing import IO, Any

__all__ = ["atomic_write", "atomic_write_text", "atomic_write_bytes", "atomic_write_json",
           "strict_json", "TEMP_PREFIX", "STAGING_PREFIX", "is_leftover"]

#: Temporary files are named ``.NAME.<random>.tmp`` (a leftover of a killed process is
#: recognized by this shape).
TEMP_PREFIX = "."
#: Prefix of the staging folder a run's files are written into (``tempfile.mkdtemp``).
STAGING_PREFIX = ".staging-"
_TEMP_NAME = re.compile(r"\..+\.[0-9a-f]{12}\.tmp")  # as _temp_file names them
_STAGING_NAME = re.compile(re.escape(STAGING_PREFIX) + r"[a-z0-9_]{8}")  # mkdtemp's names


def is_leftover(name: str) -> bool:
    """Whether ``name`` has the shape of a temporary file or staging folder of equivsys (what a
    killed process leaves behind), and no other: a user's ``.notes.tmp`` is not one.

    Parameters
    ----------
    name : str
        A file or folder name (no path).

    Returns
    -------
    bool
        True for ``.NAME.<12 hex digits>.tmp`` and ``.staging-<8 characters>``.

    Examples
    --------
    >>> is_leftover(".summary.json.0123456789ab.tmp"), is_leftover(".notes.tmp")
    (True, False)
    """
    return bool(_TEMP_NAME.fullmatch(name) or _STAGING_NAME.fullmatch(name))


def _temp_file(path: Path) -> tuple[int, Path]:
    for _ in range(100):
        tmp = path.parent / f"{TEMP_PREFIX}{path.name}.{secrets.token_hex(6)}.tmp"
        try:
            fd = os.open(tmp, os.O_WRONLY | os.O_CREAT | os.O_EXCL | getattr(os, "O_BINARY", 0),
                         0o666)
        except FileExistsError:  # pragma: no cover - 48 random bits
            continue
        return fd, tmp
    raise FileExistsError(f"{path}: no free temporary name")  # pragma: no cover


def atomic_write(path: str | os.PathLike, write: Callable[[IO[bytes]], Any]) -> Path:
    """Create ``path`` atomically from what ``write(fh)`` writes to a binary file handle.

    The content goes to a temporary file in the same folder, is flushed to disk, and replaces
    ``path`` in one rename: a reader sees the old file or the new one, never a part. On any
    exception (KeyboardInterrupt included) the temporary file is removed and ``path`` is left
    as it was.

    Parameters
    ----------
    path : path-like
        Destination; its folder is created if missing.
    write : callable
        ``write(fh)`` writes the content (for output too large to hold in memory at once).

    Returns
    -------
    Path
        The destination path.

    Examples
    --------
    >>> import tempfile, pathlib
    >>> p = atomic_write(pathlib.Path(tempfile.mkdtemp()) / "x.txt", lambda f: f.write(b"ok"))
    >>> p.read_bytes(), oct(p.stat().st_mode & 0o777) == oct(0o666 & ~_umask())
    (b'ok', True)
    """
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = _temp_file(path)
    try:
        with os.fdopen(fd, "wb") as fh:
            write(fh)
            fh.flush()
            os.fsync(fh.fileno())
        os.replace(tmp, path)
    except BaseException:
        try:
            os.unlink(tmp)
        except OSError:
            pass
        raise
    return path


def _umask() -> int:
    """The process's umask (read from /proc where possible, else set and restored)."""
    try:
        with open("/proc/self/status", encoding="ascii") as fh:
            for line in fh:
                if line.startswith("Umask:"):
                    return int(line.split()[1], 8)
    except (OSError, ValueError):
        pass
    mask = os.umask(0o022)  # pragma: no cover - not Linux
    os.umask(mask)  # pragma: no cover
    return mask  # pragma: no cover


def atomic_write_bytes(path: str | os.PathLike, data: bytes) -> Path:
    """Write ``data`` to ``path`` atomically (see :func:`atomic_write`).

    Parameters
    ----------
    path : path-like
        Destination; its folder is created if missing.
    data : bytes
        Content.

    Returns
    -------
    Path
        The destination path.

    Examples
    --------
    >>> import tempfile, pathlib
    >>> p = atomic_write_bytes(pathlib.Path(tempfile.mkdtemp()) / "x.bin", b"ok")
    >>> p.read_bytes()
    b'ok'
    """
    return atomic_write(path, lambda fh: fh.write(data))


def atomic_write_text(path: str | os.PathLike, text: str) -> Path:
    """Write UTF-8 ``text`` to ``path`` atomically; see :func:`atomic_write_bytes`.

    Parameters
    ----------
    path : path-like
        Destination.
    text : str
        Content.

    Returns
    -------
    Path
        The destination path.

    Examples
    --------
    >>> import tempfile, pathlib
    >>> atomic_write_text(pathlib.Path(tempfile.mkdtemp()) / "t.md", "# hi").read_text()
    '# hi'
    """
    return atomic_write_bytes(path, text.encode("utf-8"))


#: Key under which :func:`strict_json` records the entries it wrote as null.
NON_FINITE_KEY = "non_finite_as_null"


def strict_json(obj: Any) -> Any:
    """``obj`` made strict JSON: non-finite numbers become None, and a top-level dict records
    which (under ``"non_finite_as_null"``: JSON path to ``"NaN"``, ``"Infinity"`` or
    ``"-Infinity"``).

    numpy scalars and arrays become numbers and lists; tuples become lists.

    Parameters
    ----------
    obj : object
        Dicts (string keys), lists, tuples, numbers, strings, booleans, None, numpy values.

    Returns
    -------
    object
        The same structure, every number finite or None.

    Examples
    --------
    >>> strict_json({"ep": float("nan"), "x": [1.0, float("inf")]})
    {'ep': None, 'x': [1.0, None], 'non_finite_as_null': {'ep': 'NaN', 'x[1]': 'Infinity'}}
    """
    seen: dict[str, str] = {}

    def walk(v: Any, where: str) -> Any:
        if hasattr(v, "tolist") and not isinstance(v, str | bytes):
            v = v.tolist()
        if isinstance(v, float) and not math.isfinite(v):
            seen[where] = "NaN" if math.isnan(v) else ("Infinity" if v > 0 else "-Infinity")
            return None
        if isinstance(v, dict):
            return {k: walk(x, f"{where}.{k}" if where else str(k)) for k, x in v.items()}
        if isinstance(v, list | tuple):
            return [walk(x, f"{where}[{i}]") for i, x in enumerate(v)]
        return v

    out = walk(obj, "")
    if seen and isinstance(out, dict):
        out[NON_FINITE_KEY] = seen
    return out


def atomic_write_json(path: str | os.PathLike, obj: Any) -> Path:
    """Write ``obj`` as indented, strict JSON atomically (see :func:`strict_json`).

    Parameters
    ----------
    path : path-like
        Destination.
    obj : object
        JSON-serialisable object (numpy scalars and arrays are converted; NaN and infinities
        are written as null and listed under ``"non_finite_as_null"``).

    Returns
    -------
    Path
        The destination path.

    Examples
    --------
    >>> import tempfile, pathlib
    >>> atomic_write_json(pathlib.Path(tempfile.mkdtemp()) / "s.json", {"a": 1}).read_text()
    '{\\n  "a": 1\\n}\\n'
    """

    def default(o):
        if hasattr(o, "tolist"):
            return o.tolist()
        raise TypeError(f"not JSON serialisable: {type(o).__name__}")

    text = json.dumps(strict_json(obj), indent=2, default=default, allow_nan=False)
    return atomic_write_text(path, text + "\n")
