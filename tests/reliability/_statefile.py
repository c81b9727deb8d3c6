"""Rewrite a state file as an editor (or an attacker) would: entries read, changed, and the
digest recomputed so that only equivsys's own checks stand between the edit and a run."""

from __future__ import annotations

import io
import json

import numpy as np

from equivsys.state import _digest


def read_entries(path) -> tuple[dict, dict]:
    """(header, arrays) of a state file."""
    with np.load(path, allow_pickle=False) as z:
        arrays = {k: z[k] for k in z.files}
    header = json.loads(arrays.pop("__header__").tobytes().decode())
    return header, arrays


def write_entries(path, header: dict, arrays: dict, *, fix_digest: bool = True) -> bytes:
    """Write ``header`` and ``arrays`` as a state file (digest recomputed unless told not)."""
    if fix_digest:
        numeric = all(a.dtype != object for a in arrays.values())
        header = {**header, "arrays": sorted(arrays),
                  "sha256": _digest(header.get("kind"), header.get("body"), arrays)
                  if numeric else "0" * 64}  # an object array has no bytes to digest
    entries = dict(arrays)
    entries["__header__"] = np.frombuffer(json.dumps(header).encode(), dtype=np.uint8)
    buf = io.BytesIO()
    np.savez(buf, **entries)  # an object array is pickled: the loader must refuse it
    data = buf.getvalue()
    path.write_bytes(data)
    return data


def rewrite(src, dst, edit_header=None, edit_arrays=None, *, fix_digest: bool = True) -> bytes:
    """Copy the state file ``src`` to ``dst`` with its header and arrays edited in place."""
    header, arrays = read_entries(src)
    if edit_header is not None:
        edit_header(header)
    if edit_arrays is not None:
        edit_arrays(arrays)
    return write_entries(dst, header, arrays, fix_digest=fix_digest)
