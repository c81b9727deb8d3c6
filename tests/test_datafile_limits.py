"""read_csv on hostile records: a header of very many columns.

Found by an attacker: reading a header of W columns without ``columns=`` took time growing as
W^2 (each column's position looked up by a scan of the header: 60,000 columns took 24 s). The
work of finding the positions is counted here (the header's ``index`` calls and the names they
scan), not timed; the time is in ``benchmarks/bench_datafile.py``.
"""

import pytest

from equivsys import datafile
from equivsys.datafile import DataFileError, read_csv


class ScanCountingList(list):
    """A list whose ``index`` counts the elements it scans (what a lookup by scan costs)."""

    scanned = 0

    def index(self, value, *args):
        k = super().index(value, *args)
        ScanCountingList.scanned += k + 1
        return k


@pytest.mark.parametrize("width", [50, 500])
def test_finding_the_columns_of_a_wide_header_is_linear(tmp_path, monkeypatch, width):
    split = datafile._split
    monkeypatch.setattr(datafile, "_split", lambda ln, sep: ScanCountingList(split(ln, sep)))
    ScanCountingList.scanned = 0
    p = tmp_path / "wide.csv"
    p.write_text(",".join(f"c{i}" for i in range(width)) + "\n"
                 + ",".join(str(i) for i in range(width)) + "\n")
    table = read_csv(p)
    assert len(table.names) == width
    assert [float(table.data[f"c{i}"][0]) for i in range(width)] == list(range(width))
    # a scan per column would be width (width + 1) / 2 elements: 1275 and 125250
    assert ScanCountingList.scanned <= width


def test_duplicate_names_in_a_wide_header_are_still_found(tmp_path):
    p = tmp_path / "dup.csv"
    p.write_text(",".join(f"c{i}" for i in range(1000)) + ",c7\n" + ",".join("1" * 1001) + "\n")
    with pytest.raises(DataFileError, match=r"line 1: column name 'c7' appears twice$"):
        read_csv(p)
