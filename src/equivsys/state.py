"""Versioned, portable state files that describe data and never run code.

Every stateful class of equivsys describes itself with two methods:

* ``obj.state_dict() -> dict`` -- its configuration and state as plain data: numbers, strings,
  booleans, None, lists, dicts with string keys, numeric numpy arrays, and the state dicts of the
  objects it holds;
* ``Class.from_state_dict(d) -> Class`` -- a new object from such a dict, every entry checked
  (type, dtype, shape, range) before use.

A class takes part by registering under a stable *kind* name with :func:`register`; the file
format is therefore independent of attribute names. :func:`dump` adds ``kind`` and
``version`` to a state dict, :func:`restore` dispatches a dict back to its class.

:func:`save_state` writes one file, atomically: a NumPy ``.npz`` archive (stored, not
compressed) whose ``__header__`` entry is the JSON tree (with references to the other entries,
one per array) and a SHA-256 digest of everything else -- the kind, the tree and every array's
name, dtype, shape and bytes -- so that no part of a file can change without the digest
noticing. :func:`load_state` reads the archive's directory and every entry's ``.npy`` header
before any data, refuses anything but numeric dtypes and entries whose size does not match
their header (never pickles), checks the digest, then restores, and each class's
``from_state_dict`` checks every entry against the configuration it describes. Every
failure -- a missing, truncated, damaged, mixed or edited file, an unknown kind, an older or a
newer format, an entry out of range -- is a :class:`StateFileError` with a one-line message;
nothing a file holds is imported or executed.

This module is on the ground floor: it imports only :mod:`equivsys.io`.

Examples
--------
>>> import tempfile, pathlib
>>> p = pathlib.Path(tempfile.mkdtemp()) / "demo.state"
>>> _ = save_state({"x": np.arange(3.0), "note": "hi"}, p)
>>> load_state(p)["x"].tolist()
[0.0, 1.0, 2.0]
"""

from __future__ import annotations

import builtins
import hashlib
import json
import math
import os
import stat
import zipfile
import zlib
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any, TypeVar

import numpy as np

from equivsys.io import atomic_write

__all__ = ["FORMAT_VERSION", "StateFileError", "Reader", "register", "registered", "dump",
           "restore", "save_state", "load_state", "encode", "decode", "plain"]

#: Version of the file layout (the header and the array entries), not of any class's dict.
#: Version 3: the digest covers the header's tree too (version 2 covered the arrays only).
FORMAT_VERSION = 3

#: dtypes an array entry may have.
_DTYPES = (np.dtype(np.float64), np.dtype(np.int64), np.dtype(np.bool_),
           np.dtype(np.complex128))

_REGISTRY: dict[str, tuple[type[Any], int]] = {}
_C = TypeVar("_C", bound=type[Any])


class StateFileError(ValueError):
    """A state file or state dict is missing, damaged, of another kind, or inconsistent.

    Its message is one line and names the file and, where one is at fault, the entry
    (``checkpoint.state: simulation.k: expected an integer <= 400, got 1000000000``).

    Examples
    --------
    >>> issubclass(StateFileError, ValueError)
    True
    """


def plain(v: Any) -> Any:
    """``v`` with everything that is not plain data left out (for a record such as a design's
    ``info``: numbers, strings, numeric arrays, and lists and dicts of them are kept).

    Parameters
    ----------
    v : object
        Any value.

    Returns
    -------
    object
        The plain part (None where nothing of ``v`` is plain data).

    Examples
    --------
    >>> plain({"rho": 2.0, "fn": print, "S": np.eye(1)})
    {'rho': 2.0, 'fn': None, 'S': array([[1.]])}
    """
    if v is None or isinstance(v, bool | int | float | str | complex):
        return v
    if isinstance(v, np.generic):
        return v.item()
    if isinstance(v, np.ndarray):
        return v.copy() if v.dtype.kind in "biufc" else None
    if isinstance(v, list | tuple):
        return [plain(x) for x in v]
    if isinstance(v, dict):
        return {str(k): plain(x) for k, x in v.items() if not str(k).startswith("__")}
    return None


def register(kind: str, version: int = 1) -> Callable[[_C], _C]:
    """Class decorator: make ``cls`` restorable from state dicts of ``kind``.

    Parameters
    ----------
    kind : str
        Stable name written in the files (e.g. ``"compensator"``).
    version : int
        Version of the class's state dict; :func:`restore` refuses newer ones.

    Returns
    -------
    callable
        The decorator (returns the class unchanged).

    Examples
    --------
    >>> @register("demo-point")
    ... class Point:
    ...     def __init__(self, x): self.x = x
    ...     def state_dict(self): return {"x": self.x}
    ...     @classmethod
    ...     def from_state_dict(cls, d): return cls(Reader(d, "demo-point").float("x"))
    >>> restore(dump(Point(2.5))).x
    2.5
    """

    def deco(cls: _C) -> _C:
        for name in ("state_dict", "from_state_dict"):
            if not callable(getattr(cls, name, None)):
                raise TypeError(f"{cls.__name__}: a registered class needs {name}()")
        prev = _REGISTRY.get(kind)
        if prev is not None and prev[0].__qualname__ != cls.__qualname__:
            raise ValueError(f"kind {kind!r} is already registered for {prev[0].__qualname__}")
        _REGISTRY[kind] = (cls, int(version))
        cls._state_kind = kind
        return cls

    return deco


def registered(kind: str) -> type[Any]:
    """The class registered under ``kind`` (``StateFileError`` when none is).

    Parameters
    ----------
    kind : str
        A name given to :func:`register`.

    Returns
    -------
    type
        The class.
    """
    try:
        return _REGISTRY[kind][0]
    except KeyError:
        raise StateFileError(f"kind {kind!r}: no such kind of equivsys object") from None


def dump(obj: Any) -> dict[str, Any]:
    """``obj.state_dict()`` with its ``kind`` and ``version`` added.

    Parameters
    ----------
    obj : object
        An instance of a registered class.

    Returns
    -------
    dict
        Plain data (see the module docstring).
    """
    kind = getattr(type(obj), "_state_kind", None)
    if kind is None or kind not in _REGISTRY:
        raise TypeError(f"{type(obj).__name__}: not a registered equivsys state class")
    d = obj.state_dict()
    return {"kind": kind, "version": _REGISTRY[kind][1], **d}


def restore(d: dict[str, Any] | Reader, kind: str | None = None,
            where: str = "state") -> Any:
    """Rebuild an object from a dict made by :func:`dump`.

    Parameters
    ----------
    d : dict or Reader
        The state dict.
    kind : str, optional
        The kind expected (another one is refused).
    where : str
        Path of ``d`` in the file, for messages.

    Returns
    -------
    object
        A new instance of the registered class.
    """
    r = d if isinstance(d, Reader) else Reader(d, where)
    got = r.str("kind")
    if kind is not None and got != kind:
        raise StateFileError(f"{r.where}: holds {got!r}, expected {kind!r}")
    cls = registered(got)
    version = r.int("version", 1)
    if version > _REGISTRY[got][1]:
        raise StateFileError(f"{r.where}: {got} state version {version} is newer than this "
                             f"equivsys reads ({_REGISTRY[got][1]})")
    try:
        return cls.from_state_dict(r)
    except StateFileError:
        raise
    except (ValueError, TypeError, KeyError, IndexError, ArithmeticError) as exc:
        msg = " ".join(str(exc).split()) or type(exc).__name__
        raise StateFileError(f"{r.where}: {msg}") from None
    except (MemoryError, RecursionError):
        raise StateFileError(f"{r.where}: too large or nested too deeply") from None


class Reader:
    """Checked access to a state dict: every getter names the key in its error.

    Parameters
    ----------
    d : dict or Reader
        The state dict.
    where : str
        Its path in the file (``"controller.compensator"``), used in messages.

    Examples
    --------
    >>> r = Reader({"n": 3, "x": np.zeros(3)}, "demo")
    >>> r.int("n", 1, 10), r.array("x", shape=(3,)).tolist()
    (3, [0.0, 0.0, 0.0])
    >>> r.int("n", 5)
    Traceback (most recent call last):
    ...
    equivsys.state.StateFileError: demo.n: expected an integer >= 5, got 3
    """

    def __init__(self, d: dict[str, Any] | Reader, where: str = "state") -> None:
        if isinstance(d, Reader):
            where = d.where
            d = d.data
        if not isinstance(d, dict):
            raise StateFileError(f"{where}: expected a table, got {type(d).__name__}")
        self.data: dict[str, Any] = d
        self.where: str = where

    def _get(self, key: str) -> Any:
        if key not in self.data:
            raise StateFileError(f"{self.where}.{key}: missing")
        return self.data[key]

    def has(self, key: str) -> bool:
        """Whether ``key`` is present (and not None).

        Parameters
        ----------
        key : str
            The entry.

        Returns
        -------
        bool
            True when it holds a value.
        """
        return self.data.get(key) is not None

    def _fail(self, key: str, what: str, got: Any) -> StateFileError:
        shown = repr(got) if not isinstance(got, np.ndarray) else f"an array {got.shape}"
        if len(shown) > 60:
            shown = shown[:57] + "..."
        return StateFileError(f"{self.where}.{key}: expected {what}, got {shown}")

    def int(self, key: str, lo: int | None = None, hi: int | None = None) -> int:
        """An integer in ``[lo, hi]``.

        Parameters
        ----------
        key : str
            The entry.
        lo, hi : int, optional
            Bounds (inclusive).

        Returns
        -------
        int
            The value.
        """
        v = self._get(key)
        if isinstance(v, bool) or not isinstance(v, int | np.integer):
            raise self._fail(key, "an integer", v)
        v = int(v)
        if not -(1 << 63) <= v < 1 << 63:  # every counter fits the compiled code's int64
            raise self._fail(key, "a 64-bit integer", v)
        if lo is not None and v < lo:
            raise self._fail(key, f"an integer >= {lo}", v)
        if hi is not None and v > hi:
            raise self._fail(key, f"an integer <= {hi}", v)
        return v

    def float(self, key: str, lo: float | None = None, hi: float | None = None, *,
              finite: bool = True) -> float:
        """A real number in ``[lo, hi]``.

        Parameters
        ----------
        key : str
            The entry.
        lo, hi : float, optional
            Bounds (inclusive).
        finite : bool
            Refuse NaN and infinities.

        Returns
        -------
        float
            The value.
        """
        v = self._get(key)
        if isinstance(v, bool) or not isinstance(v, int | float | np.integer | np.floating):
            raise self._fail(key, "a number", v)
        v = float(v)
        if finite and not math.isfinite(v):
            raise self._fail(key, "a finite number", v)
        if (lo is not None and not v >= lo) or (hi is not None and not v <= hi):
            raise self._fail(key, f"a number in [{lo}, {hi}]", v)
        return v

    def bool(self, key: str) -> bool:
        """A boolean.

        Parameters
        ----------
        key : str
            The entry.

        Returns
        -------
        bool
            The value.
        """
        v = self._get(key)
        if not isinstance(v, bool | np.bool_):
            raise self._fail(key, "true or false", v)
        return bool(v)

    def str(self, key: str, choices: Sequence[str] | None = None) -> str:
        """A string.

        Parameters
        ----------
        key : str
            The entry.
        choices : sequence of str, optional
            The values allowed.

        Returns
        -------
        str
            The value.
        """
        v = self._get(key)
        if not isinstance(v, str):
            raise self._fail(key, "a string", v)
        if choices is not None and v not in choices:
            raise self._fail(key, f"one of {list(choices)}", v)
        return v

    def array(self, key: builtins.str, shape: Sequence[builtins.int | None] | None = None,
              dtype: Any = np.float64, *, finite: builtins.bool = True,
              ndim: builtins.int | None = None) -> np.ndarray:
        """A new C-contiguous array.

        Parameters
        ----------
        key : str
            The entry.
        shape : tuple, optional
            Expected shape; None entries match any size.
        dtype : numpy dtype
            Expected dtype (float64 by default; no conversion).
        finite : bool
            Refuse NaN and infinities (float and complex arrays).
        ndim : int, optional
            Expected number of dimensions.

        Returns
        -------
        ndarray
            A copy.
        """
        v = self._get(key)
        if not isinstance(v, np.ndarray) or v.dtype != np.dtype(dtype):
            raise self._fail(key, f"an array of {np.dtype(dtype).name}", v)
        if ndim is not None and v.ndim != ndim:
            raise self._fail(key, f"a {ndim}-d array", v)
        if shape is not None:
            shape = tuple(shape)
            if v.ndim != len(shape) or any(s is not None and s != g
                                           for s, g in zip(shape, v.shape, strict=True)):
                raise StateFileError(f"{self.where}.{key}: expected shape "
                                     f"{tuple('*' if s is None else s for s in shape)}, "
                                     f"got {v.shape}")
        if finite and v.dtype.kind in "fc" and not np.all(np.isfinite(v)):
            raise StateFileError(f"{self.where}.{key}: entries must be finite")
        return np.array(v, dtype=dtype, order="C")

    def list(self, key: builtins.str, max_len: builtins.int | None = None) -> list[Any]:
        """A list.

        Parameters
        ----------
        key : str
            The entry.
        max_len : int, optional
            Most items allowed.

        Returns
        -------
        list
            The items, unchecked.
        """
        v = self._get(key)
        if not isinstance(v, list):
            raise self._fail(key, "a list", v)
        if max_len is not None and len(v) > max_len:
            raise self._fail(key, f"at most {max_len} items", f"{len(v)} items")
        return v

    def sub(self, key: builtins.str) -> Reader:
        """The table under ``key``.

        Parameters
        ----------
        key : str
            The entry.

        Returns
        -------
        Reader
            A reader of it (its messages name the full path).
        """
        return Reader(self._get(key), f"{self.where}.{key}")

    def obj(self, key: builtins.str, kind: builtins.str | None = None) -> Any:
        """The object whose state dict is under ``key`` (:func:`restore`).

        Parameters
        ----------
        key : str
            The entry.
        kind : str, optional
            The kind expected.

        Returns
        -------
        object
            The rebuilt object.
        """
        return restore(self._get(key), kind, f"{self.where}.{key}")

    def raw(self, key: builtins.str) -> Any:
        """The entry as stored (plain data; check it yourself).

        Parameters
        ----------
        key : str
            The entry.

        Returns
        -------
        object
            Its value.
        """
        return self._get(key)


# ---------------------------------------------------------------------------------------------
# the file: one npz archive, JSON header + arrays
# ---------------------------------------------------------------------------------------------

def encode(tree: Any, arrays: dict[str, np.ndarray], where: str = "state") -> Any:
    """Replace arrays in a plain-data tree by references into ``arrays`` (for the header).

    Parameters
    ----------
    tree : object
        Plain data and numeric arrays.
    arrays : dict
        Filled with ``name -> ndarray``.
    where : str
        Path, for messages.

    Returns
    -------
    object
        The JSON-able tree.
    """
    if tree is None or isinstance(tree, bool | str):
        return tree
    if isinstance(tree, np.bool_):
        return bool(tree)
    if isinstance(tree, int | np.integer):
        return int(tree)
    if isinstance(tree, float | np.floating):
        f = float(tree)
        return f if math.isfinite(f) else {"__float__": repr(f)}
    if isinstance(tree, complex | np.complexfloating):
        return {"__complex__": [encode(tree.real, arrays), encode(tree.imag, arrays)]}
    if isinstance(tree, np.ndarray):
        a = np.ascontiguousarray(tree)
        if a.dtype not in _DTYPES:
            if a.dtype.kind in "iu":
                a = a.astype(np.int64)
            elif a.dtype.kind == "f":
                a = a.astype(np.float64)
            else:
                raise TypeError(f"{where}: cannot store an array of {a.dtype}")
        key = f"a{len(arrays)}"
        arrays[key] = a
        return {"__array__": key}
    if isinstance(tree, list | tuple):
        return [encode(x, arrays, f"{where}[{i}]") for i, x in enumerate(tree)]
    if isinstance(tree, dict):
        if not all(isinstance(k, str) for k in tree):
            raise TypeError(f"{where}: only string keys can be stored")
        if any(k.startswith("__") for k in tree):
            raise TypeError(f"{where}: keys may not start with '__'")
        return {k: encode(v, arrays, f"{where}.{k}") for k, v in tree.items()}
    raise TypeError(f"{where}: cannot store a {type(tree).__name__}")


def decode(tree: Any, arrays: dict[str, np.ndarray], where: str = "state") -> Any:
    """Inverse of :func:`encode` (each array reference used at most once).

    Parameters
    ----------
    tree : object
        The JSON tree.
    arrays : dict
        ``name -> ndarray`` as read.
    where : str
        Path, for messages.

    Returns
    -------
    object
        Plain data and arrays.
    """
    if isinstance(tree, list):
        return [decode(x, arrays, f"{where}[{i}]") for i, x in enumerate(tree)]
    if not isinstance(tree, dict):
        if tree is None or isinstance(tree, bool | int | float | str):
            return tree
        raise StateFileError(f"{where}: unexpected {type(tree).__name__}")
    if "__array__" in tree:
        key = tree["__array__"]
        if not isinstance(key, str) or key not in arrays:
            raise StateFileError(f"{where}: reference to a missing array {key!r}")
        return arrays.pop(key)
    if "__float__" in tree:
        s = tree["__float__"]
        if s not in ("nan", "inf", "-inf"):
            raise StateFileError(f"{where}: bad non-finite number {s!r}")
        return float(s)
    if "__complex__" in tree:
        v = tree["__complex__"]
        if not (isinstance(v, list) and len(v) == 2):
            raise StateFileError(f"{where}: bad complex number")
        re_, im_ = (decode(x, arrays, where) for x in v)
        if not all(isinstance(x, int | float) and not isinstance(x, bool) for x in (re_, im_)):
            raise StateFileError(f"{where}: bad complex number")
        return complex(re_, im_)
    if any(k.startswith("__") for k in tree):
        raise StateFileError(f"{where}: unrecognized entry {sorted(tree)}")
    return {k: decode(v, arrays, f"{where}.{k}") for k, v in tree.items()}


def _digest(kind: Any, body: Any, arrays: dict[str, np.ndarray]) -> str:
    """SHA-256 of everything a file holds but the digest: kind, tree, each array's bytes."""
    h = hashlib.sha256()
    meta = json.dumps({"kind": kind, "body": body, "arrays": sorted(arrays)}, sort_keys=True,
                      separators=(",", ":"), allow_nan=False)
    h.update(meta.encode())
    for key in sorted(arrays):
        a = arrays[key]
        h.update(f";{key}:{a.dtype.str}:{a.shape}:".encode())
        h.update(np.ascontiguousarray(a).reshape(-1).view(np.uint8).data)
    return h.hexdigest()


def save_state(obj: Any, path: str | os.PathLike[str], kind: str | None = None) -> Path:
    """Write ``obj`` to the single file ``path``, atomically.

    Parameters
    ----------
    obj : object
        A registered object, or plain data (dicts, lists, numbers, strings, numeric arrays,
        and registered objects' state dicts made with :func:`dump`).
    path : path-like
        The file, written exactly there (no suffix is added or replaced).
    kind : str, optional
        What the file holds (checked by :func:`load_state`); default the object's kind, or
        ``"data"`` for plain data.

    Returns
    -------
    Path
        ``path``.

    Examples
    --------
    >>> import tempfile, pathlib
    >>> d = pathlib.Path(tempfile.mkdtemp())
    >>> [save_state({"v": i}, d / f"x.{i}").name for i in "ab"]  # two paths, two files
    ['x.a', 'x.b']
    >>> load_state(d / "x.a"), load_state(d / "x.b")
    ({'v': 'a'}, {'v': 'b'})
    """
    path = Path(path)
    if getattr(type(obj), "_state_kind", None) in _REGISTRY:
        tree = dump(obj)
        kind = kind or tree["kind"]
    else:
        tree = obj
        kind = kind or "data"
    arrays: dict = {}
    body = encode(tree, arrays)
    header = {"format": "equivsys-state", "version": FORMAT_VERSION, "kind": kind,
              "arrays": sorted(arrays), "sha256": _digest(kind, body, arrays), "body": body}
    entries = dict(arrays)
    entries["__header__"] = np.frombuffer(json.dumps(header, allow_nan=False).encode(),
                                          dtype=np.uint8)
    return atomic_write(path, lambda fh: np.savez(fh, **entries))


#: Refuse files larger than this many bytes (a state file is small).
MAX_FILE_BYTES = 2 * 1024 ** 3
#: Most entries (arrays) a state file may hold.
MAX_ENTRIES = 100_000


def _read_entries(path: Path, size: int) -> dict[str, np.ndarray]:
    """The archive's entries as arrays, every ``.npy`` header checked before its data."""
    fmt = np.lib.format
    out: dict[str, np.ndarray] = {}
    with zipfile.ZipFile(path) as zf:
        infos = zf.infolist()
        if len(infos) > MAX_ENTRIES:
            raise StateFileError(f"{path}: {len(infos)} entries is too many for a state file")
        for info in infos:
            name = info.filename
            if not name.endswith(".npy") or "/" in name or name[:-4] in out:
                raise StateFileError(f"{path}: unexpected entry {name[:40]!r}")
            if info.compress_type != zipfile.ZIP_STORED or info.file_size > size:
                raise StateFileError(f"{path}: entry {name[:40]!r} is compressed or too large")
            with zf.open(info) as fh:
                version = fmt.read_magic(fh)
                if version == (1, 0):
                    shape, fortran, dtype = fmt.read_array_header_1_0(fh)
                elif version == (2, 0):
                    shape, fortran, dtype = fmt.read_array_header_2_0(fh)
                else:
                    raise StateFileError(f"{path}: entry {name[:40]!r}: unknown .npy version")
                allowed = (np.dtype(np.uint8),) if name == "__header__.npy" else _DTYPES
                if dtype not in allowed:
                    raise StateFileError(f"{path}: array {name[:-4]} has dtype {dtype}; only "
                                         "float64, int64, bool and complex128 are allowed")
                count = math.prod(shape)
                nbytes = count * dtype.itemsize
                if nbytes != info.file_size - fh.tell():
                    raise StateFileError(f"{path}: array {name[:-4]}: its size does not match "
                                         f"its shape {shape}")
                data = fh.read(nbytes)
                if len(data) != nbytes or fh.read(1):
                    raise StateFileError(f"{path}: array {name[:-4]} is truncated")
            a = np.frombuffer(data, dtype=dtype, count=count)
            out[name[:-4]] = a.reshape(shape, order="F" if fortran else "C")
    return out


def load_state(path: str | os.PathLike[str], kind: str | None = None) -> Any:
    """Read a file written by :func:`save_state`.

    Parameters
    ----------
    path : path-like
        The file.
    kind : str, optional
        The kind expected.

    Returns
    -------
    object
        The restored object (a registered class), or the plain data.

    Raises
    ------
    StateFileError
        For anything but an intact file of the expected kind and a format this version reads.

    Examples
    --------
    >>> import tempfile, pathlib
    >>> p = pathlib.Path(tempfile.mkdtemp()) / "cut.state"
    >>> _ = save_state({"x": np.zeros(4)}, p)
    >>> _ = p.write_bytes(p.read_bytes()[:-30])
    >>> load_state(p)
    Traceback (most recent call last):
    ...
    equivsys.state.StateFileError: ...cut.state: damaged state file (File is not a zip file)
    """
    path = Path(path)
    try:
        st = path.stat()
    except FileNotFoundError:
        raise StateFileError(f"{path}: no such state file") from None
    except OSError as exc:
        raise StateFileError(f"{path}: cannot read ({exc.strerror})") from None
    if not stat.S_ISREG(st.st_mode):  # a FIFO would block the reader for ever
        raise StateFileError(f"{path}: not a regular file")
    size = st.st_size
    if size > MAX_FILE_BYTES:
        raise StateFileError(f"{path}: {size} bytes is too large for a state file")
    try:
        entries = _read_entries(path, size)
        raw = entries.pop("__header__", None)
        if raw is None:
            raise StateFileError(f"{path}: not an equivsys state file (no header)")
        if raw.ndim != 1:
            raise StateFileError(f"{path}: damaged header")
        header = json.loads(raw.tobytes().decode("utf-8"))
        if not isinstance(header, dict) or header.get("format") != "equivsys-state":
            raise StateFileError(f"{path}: not an equivsys state file")
        version = header.get("version")
        if not isinstance(version, int) or isinstance(version, bool):
            raise StateFileError(f"{path}: damaged header (version)")
        if version > FORMAT_VERSION:
            raise StateFileError(f"{path}: format version {version} is newer than this "
                                 f"equivsys reads ({FORMAT_VERSION})")
        if version < FORMAT_VERSION:
            raise StateFileError(f"{path}: format version {version} is from an older "
                                 "equivsys and is no longer read; rerun to make a new one")
        listed = header.get("arrays")
        if (not isinstance(listed, list) or not all(isinstance(x, str) for x in listed)
                or sorted(entries) != sorted(listed)):
            raise StateFileError(f"{path}: the arrays do not match the header")
        if header.get("sha256") != _digest(header.get("kind"), header.get("body"), entries):
            raise StateFileError(f"{path}: damaged state file (checksum mismatch)")
    except StateFileError:
        raise
    except (OSError, ValueError, EOFError, KeyError, TypeError, zipfile.BadZipFile,
            zlib.error, UnicodeDecodeError, RecursionError, MemoryError, OverflowError,
            NotImplementedError) as exc:
        msg = " ".join(str(exc).split()) or type(exc).__name__
        raise StateFileError(f"{path}: damaged state file ({msg[:120]})") from None
    if kind is not None and header.get("kind") != kind:
        raise StateFileError(f"{path}: holds {header.get('kind')!r}, expected {kind!r}")
    try:
        tree = decode(header.get("body"), dict(entries), "state")
    except RecursionError:
        raise StateFileError(f"{path}: damaged state file (nested too deeply)") from None
    if header.get("kind") in _REGISTRY:  # a registered object: the body must be one
        return restore(tree, header["kind"], where=str(path.name))
    if isinstance(tree, dict) and tree.get("kind") in _REGISTRY and "version" in tree:
        return restore(tree, where=str(path.name))
    return tree
