"""read_csv parses its file a chunk at a time and gives what reading it whole gives.

A found defect: the reader held the whole text, a list of its lines and a Python float per
value, about 70 times the size of a record of short fields. It now keeps the values only (8
bytes each) and one chunk of text (memory: ``benchmarks/bench_datafile.py``). Here the values,
the names and the line numbers of the messages are compared with a reference that reads the
whole text (``str.splitlines``, one ``float`` per field: the reader's documented rules), on
the shipped records and on texts with every line break ``str.splitlines`` knows, with chunks
so small that lines, "\\r\\n" pairs and the byte-order mark are cut.
"""

import math
from pathlib import Path

import numpy as np
import pytest

from equivsys import datafile
from equivsys.datafile import DataFileError, read_csv

DATA = Path(__file__).resolve().parents[1] / "docs" / "tutorials" / "data"


def reference(path):
    """(names, {name: values}) or the error message, reading the whole text at once."""
    text = Path(path).read_bytes().decode("utf-8-sig")
    lines = [(i, ln.strip()) for i, ln in enumerate(text.splitlines(), start=1)]
    lines = [(i, ln) for i, ln in lines if ln and not ln.startswith("#")]
    if not lines:
        return "empty file"
    _, header = lines[0]
    sep = next((s for s in (",", ";", "\t") if s in header), None)

    def split(ln):
        return [f.strip() for f in (ln.split(sep) if sep else ln.split())]

    names = split(header)
    cols = {n: [] for n in names}
    for i, ln in lines[1:]:
        fields = split(ln)
        if len(fields) != len(names):
            return f"line {i}: expected {len(names)} fields"
        for n, f in zip(names, fields, strict=True):
            v = float(f)
            if not math.isfinite(v):
                return f"line {i}, column {n!r}"
            cols[n].append(v)
    return tuple(names), cols


def same_as_reference(path):
    ref = reference(path)
    if isinstance(ref, str):
        with pytest.raises(DataFileError, match=ref):
            read_csv(path)
        return
    t = read_csv(path)
    assert t.names == ref[0]
    for n, v in ref[1].items():
        assert t.data[n].dtype == np.float64 and t.data[n].tolist() == v, n


@pytest.mark.parametrize("chunk", [1, 2, 3, 7, 64, datafile.CHUNK_CHARS])
@pytest.mark.parametrize("record", sorted(p.name for p in DATA.glob("*.csv")))
def test_shipped_records_read_as_whole_text(monkeypatch, chunk, record):
    if chunk < 64 and record != "cd_player_arm.csv":
        pytest.skip("one record is enough at the smallest chunks")
    monkeypatch.setattr(datafile, "CHUNK_CHARS", chunk)
    same_as_reference(DATA / record)


TEXTS = {
    "crlf": "t,u\r\n0,1\r\n0.1,2\r\n",
    "cr": "t;u\r0;1\r\r0.1;2\r",
    "mixed breaks": "# c\x0bt u\x0c0 1\x1c\x1d0.1 2\x85\u20280.2 3\u2029",
    "bom and comments": "\ufeff# head\n\n  t,u \n# mid\n0,1\n\n1e-3,-2.5E+2\n",
    "no final break": "a,b\n1,2\n3,4",
    "spaces in fields": "a\tb\n 1 \t 2\n",
    "non-ascii names": "tâ [s],ü\n0,1\n",
    "bad width": "a,b\n1,2\r\n3\r\n",
    "inf": "a,b\n1,2\n3,inf\n",
    "only comments": "# x\n\n#y\n",
}


@pytest.mark.parametrize("chunk", [1, 2, 3, 5, datafile.CHUNK_CHARS])
@pytest.mark.parametrize("name", list(TEXTS))
def test_line_breaks_and_chunk_edges(tmp_path, monkeypatch, chunk, name):
    monkeypatch.setattr(datafile, "CHUNK_CHARS", chunk)
    p = tmp_path / "r.csv"
    p.write_bytes(TEXTS[name].encode("utf-8"))
    same_as_reference(p)


def test_a_file_that_is_no_text_is_said_so_before_a_bad_row(tmp_path, monkeypatch):
    """As when the whole text was decoded first: the bad bytes come after the bad row."""
    monkeypatch.setattr(datafile, "CHUNK_CHARS", 8)
    p = tmp_path / "r.csv"
    p.write_bytes(b"u,y\n1,x\n" + b"2,3\n" * 10 + b"\xff\xfe\n")
    with pytest.raises(DataFileError, match="not a text file"):
        read_csv(p)
