"""The model file (``model.json``, :meth:`ArmaModel.to_dict` / :meth:`ArmaModel.from_dict`):
every numeric entry is checked for its JSON type, its nesting and its finiteness.

A found defect: ``"alpha": ["0.5"]`` (strings), ``true`` for a number, a numerator of the
wrong nesting (1 level instead of the 3 of ``n_beta x r x m``) and ``"version": true`` were
read as numbers. Each is now one error naming the entry (down to its index) and the type
expected; the model written by :meth:`to_dict` still reads back exactly.
"""

import json

import numpy as np
import pytest

from equivsys import ArmaModel
from equivsys.fit_file import FitError, identify_file

NAN, INF = float("nan"), float("inf")


def base() -> dict:
    return ArmaModel([0.5, 0.1], [1.0, 0.5], dt=0.1, direct=[[0.2]]).to_dict()


@pytest.mark.parametrize("key, value, match", [
    ("alpha", ["0.5", 0.1], r"model\.alpha\[0\]: expected a number, got a string"),
    ("alpha", [0.5, True], r"model\.alpha\[1\]: expected a number, got a boolean"),
    ("alpha", [0.5, None], r"model\.alpha\[1\]: expected a number, got null"),
    ("alpha", [[0.5], [0.1]], r"model\.alpha\[0\]: expected a number, got a list"),
    ("alpha", [NAN, 0.1], r"model\.alpha\[0\]: expected a finite number, got nan"),
    ("alpha", [0.5, -INF], r"model\.alpha\[1\]: expected a finite number, got -inf"),
    ("alpha", [10 ** 400, 0.1], r"model\.alpha\[0\]: expected a finite number"),
    ("alpha", "0.5", r"model\.alpha: expected a list of numbers \(n\), got a string"),
    ("beta", [1.0, 0.5], r"model\.beta\[0\]: expected 3 levels of lists of numbers "
                         r"\(n_beta x r x m\), got a number"),
    ("beta", [[["1.0"]], [[0.5]]], r"model\.beta\[0\]\[0\]\[0\]: expected a number, got a "
                                   r"string"),
    ("beta", [[[[1.0]]], [[0.5]]], r"model\.beta\[0\]\[0\]\[0\]: expected a number, got a "
                                   r"list"),
    ("beta", [[[1.0]], [[INF]]], r"model\.beta\[1\]\[0\]\[0\]: expected a finite number"),
    ("beta", [[[1.0]], [[False]]], r"model\.beta\[1\]\[0\]\[0\]: expected a number, got a "
                                   r"boolean"),
    ("direct", [["0.2"]], r"model\.direct\[0\]\[0\]: expected a number, got a string"),
    ("direct", [0.2], r"model\.direct\[0\]: expected 2 levels of lists of numbers \(r x m\), "
                          r"got a number"),
    ("direct", [[NAN]], r"model\.direct\[0\]\[0\]: expected a finite number, got nan"),
    ("dt", True, r"model\.dt: expected a number"),
    ("dt", NAN, r"model\.dt: expected a positive"),
    ("dt", 10 ** 400, r"model\.dt: expected a positive"),
    ("delay", True, r"model\.delay: expected an integer"),
    ("delay", 1.0, r"model\.delay: expected an integer"),
    ("version", True, r"model\.version: expected the integer 1, got True"),
    ("version", 1.0, r"model\.version: expected the integer 1, got 1\.0"),
], ids=lambda v: str(v)[:24] if not isinstance(v, int) or abs(v) < 10 ** 6 else "huge")
def test_each_numeric_entry_is_checked(key, value, match):
    d = base()
    d[key] = value
    before = json.dumps(d, allow_nan=True)
    with pytest.raises(ValueError, match=match) as info:
        ArmaModel.from_dict(d)
    assert "\n" not in str(info.value)
    assert json.dumps(d, allow_nan=True) == before  # the data read are left as they were


def test_the_written_model_reads_back_exactly():
    m = ArmaModel([1.3, -0.6, 0.1], [[[0.3, 0.1], [0.0, 0.5]], [[0.2, -0.4], [0.1, 0.1]]],
                  dt=0.1, direct=[[0.2, 0.0], [0.0, -3]], delay=2)
    back = ArmaModel.from_dict(json.loads(json.dumps(m.to_dict())))
    for a in ("alpha", "beta", "direct"):
        assert np.array_equal(getattr(back, a), getattr(m, a))
    d = m.to_dict()
    d["alpha"] = [1, 0, 0]  # JSON integers are numbers
    assert ArmaModel.from_dict(d).alpha.tolist() == [1.0, 0.0, 0.0]


def test_a_model_file_with_strings_is_refused_by_identify(tmp_path):
    """The CSV-to-model command reads a known model (imlms): the error names the file and the
    entry, and nothing is written."""
    d = ArmaModel([0.9], [0.4], dt=0.1).to_dict()
    d["alpha"] = ["0.9"]
    (tmp_path / "model.json").write_text(json.dumps(d))
    u = np.random.default_rng(0).standard_normal(300)
    y = np.zeros(300)
    for k in range(1, 300):
        y[k] = 0.9 * y[k - 1] + 0.4 * u[k - 1]
    from equivsys.datafile import write_csv
    p = write_csv(tmp_path / "rec.csv", ["u", "y"], np.column_stack((u, y)))
    with pytest.raises(FitError, match=r"known_model: .*model\.json: model\.alpha\[0\]: "
                                       r"expected a number, got a string"):
        identify_file(p, ["u"], ["y"], 0.1, order=2, method="imlms",
                      known_model=tmp_path / "model.json", out=tmp_path / "fit")
    assert not (tmp_path / "fit").exists()


def test_a_model_file_cannot_ask_for_a_huge_delay():
    """Found by an attacker: ``"delay": 10**12`` in a model file was accepted and only ran out
    of memory when the model was used (its proper form stores delay + n_beta - 1 numerator
    matrices). The delay is bounded by MAX_DELAY, in the constructor and so in the file."""
    from equivsys.models import MAX_DELAY

    d = ArmaModel([0.5], [1.0]).to_dict()
    for bad in (10 ** 12, MAX_DELAY + 1):
        with pytest.raises(ValueError, match=r"model\.delay: expected an integer number of "
                                             r"samples from 1 to"):
            ArmaModel.from_dict(dict(d, delay=bad))
    assert ArmaModel.from_dict(dict(d, delay=MAX_DELAY)).delay == MAX_DELAY
