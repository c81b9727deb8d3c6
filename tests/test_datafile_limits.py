"""read_csv on hostile records: a header of very many columns, huge fields and names.

Found by an attacker:

* reading a header of W columns without ``columns=`` took time growing as W^2 (each column's
  position looked up by a scan of the header: 60,000 columns took 24 s). The work of finding
  the positions is counted here (the header's ``index`` calls and the names they scan), not
  timed; the time is in ``benchmarks/bench_datafile.py``;
* the one-line messages held whole fields and names: a 50 MB non-numeric field made a 50 MB
  message, a 5000-digit number a 5069-character one, and a missing column listed every name of
  the header. A field or name is now shown by its first ``SHOWN_CHARS`` characters and its
  length, and at most ``SHOWN_NAMES`` names are listed, then a count.
"""

import pytest

from equivsys import datafile
from equivsys.datafile import SHOWN_CHARS, SHOWN_NAMES, DataFileError, read_csv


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


def one_line_and_short(exc, limit=4 * SHOWN_CHARS + 200):
    msg = str(exc)
    assert "\n" not in msg
    assert len(msg) < limit, len(msg)
    return msg


def test_a_huge_non_numeric_field_is_shown_cut_with_its_length(tmp_path):
    p = tmp_path / "big.csv"
    field = "a" * 1_000_000
    p.write_text(f"u,y\n1,{field}\n")
    with pytest.raises(DataFileError) as info:
        read_csv(p)
    msg = one_line_and_short(info.value)
    assert f"line 2, column 'y': {'a' * SHOWN_CHARS!r}... (1000000 characters) is not a " \
           "number" in msg


def test_a_5000_digit_number_is_shown_cut_with_its_length(tmp_path):
    p = tmp_path / "digits.csv"
    p.write_text("u,y\n1," + "9" * 5000 + "\n")
    with pytest.raises(DataFileError) as info:
        read_csv(p)
    msg = one_line_and_short(info.value)
    assert f"column 'y': {'9' * SHOWN_CHARS}... (5000 characters) is not a finite number" in msg


def test_short_values_are_shown_whole(tmp_path):
    p = tmp_path / "short.csv"
    p.write_text("u,y\n1,abc\n")
    with pytest.raises(DataFileError, match=r"line 2, column 'y': 'abc' is not a number$"):
        read_csv(p)
    p.write_text("u,y\n1,inf\n")
    with pytest.raises(DataFileError, match=r"column 'y': inf is not a finite number$"):
        read_csv(p)


def test_a_missing_column_lists_a_few_names_and_a_count(tmp_path):
    width = 20_000
    p = tmp_path / "wide.csv"
    p.write_text(",".join(f"c{i}" for i in range(width)) + "\n" + ",".join("1" * width) + "\n")
    with pytest.raises(DataFileError) as info:
        read_csv(p, columns=["y"])
    msg = one_line_and_short(info.value, limit=SHOWN_NAMES * 10 + 200)
    listed = ", ".join(f"c{i}" for i in range(SHOWN_NAMES))
    assert msg.endswith(f"no column 'y' (columns: {listed} and {width - SHOWN_NAMES} more)")


def test_huge_names_are_shown_cut(tmp_path):
    name = "n" * 100_000
    p = tmp_path / "names.csv"
    p.write_text(f"{name},{name}\n1,2\n")
    with pytest.raises(DataFileError) as info:
        read_csv(p)
    assert "(100000 characters) appears twice" in one_line_and_short(info.value)
    p.write_text(f"u,{name}\n1,x\n")
    with pytest.raises(DataFileError) as info:
        read_csv(p)
    assert "(100000 characters): 'x' is not a number" in one_line_and_short(info.value)
    with pytest.raises(DataFileError) as info:
        read_csv(p, columns=[name + "z"])
    assert "no column 'nnn" in one_line_and_short(info.value)


def test_an_ambiguous_column_lists_a_few_of_its_matches_and_a_count(tmp_path):
    p = tmp_path / "units.csv"
    p.write_text(",".join(f"u [unit{i}]" for i in range(50)) + "\n" + ",".join("1" * 50) + "\n")
    with pytest.raises(DataFileError) as info:
        read_csv(p, columns=["u"])
    msg = one_line_and_short(info.value, limit=SHOWN_NAMES * 20 + 200)
    assert msg.endswith(f"'u [unit{SHOWN_NAMES - 1}]' and {50 - SHOWN_NAMES} more; give the "
                        "full name")
