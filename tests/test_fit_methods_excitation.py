"""The excitation check of ``equivsys identify`` for every method (eq 2.30 over a record).

A found defect (by an attacker): only ``--method arx`` checked the input. With an input that
is zero throughout, ``--method rls`` (and lms, nlms) wrote a model.json without a word, though
the record determines no numerator; arx refused it. The recursive identifiers minimize the
same equation error as the batch fit (sections II-B, II-C), so the same check now applies to
every method: an all-zero input is an error naming ``U``, a rank-deficient regression (a
constant input exciting the sum of the numerator matrices only) the same note as arx's, with
the rank computed here from the regression itself.
"""

import warnings

import numpy as np
import pytest

from equivsys import ArmaModel
from equivsys.datafile import write_csv
from equivsys.fit_file import FitError, identify_file
from equivsys.fit_methods import fit_model
from equivsys.identify import ExcitationError, InsufficientExcitation

RECURSIVE = ["rls", "lms", "nlms", "imlms"]


def first_order(u, a=0.9, b=0.4):
    y = np.zeros(u.size)
    for k in range(1, u.size):
        y[k] = a * y[k - 1] + b * u[k - 1]
    return y


def options(method):
    """imlms holds the mode of a first-order model fixed (total order 2 = 1 known + 1)."""
    return {"known_model": ArmaModel([0.9], [0.4], dt=0.1)} if method == "imlms" else {}


@pytest.mark.parametrize("method", RECURSIVE)
def test_a_zero_input_is_refused_by_every_method(tmp_path, method):
    y = np.sin(0.3 * np.arange(400))  # a free response: the input never acts
    p = write_csv(tmp_path / "zero.csv", ["u", "y"], np.column_stack((np.zeros(400), y)))
    with pytest.raises(FitError, match=r"^U: the input is zero on all"):
        identify_file(p, ["u"], ["y"], 0.1, order=2, method=method, out=tmp_path / "fit",
                      **options(method))
    assert not (tmp_path / "fit").exists()
    with pytest.raises(ExcitationError, match=r"^U: "):
        fit_model(method, y[:, None], np.zeros((400, 1)), 2, dt=0.1, **options(method))


@pytest.mark.parametrize("method", RECURSIVE)
def test_a_constant_input_gives_the_arx_note_for_every_method(tmp_path, method):
    u = np.ones(400)
    y = first_order(u) + 1e-3 * np.random.default_rng(2).standard_normal(400)
    N, n = 280, 2  # the estimation part of the record (split .7), order 2
    A = np.array([[y[k - 1], y[k - 2], u[k - 1], u[k - 2]] for k in range(n, N)])
    rank = np.linalg.matrix_rank(A / np.linalg.norm(A, axis=0))
    assert rank == 3  # the two input lags are the same column
    p = write_csv(tmp_path / "step.csv", ["u", "y"], np.column_stack((u, y)))
    with warnings.catch_warnings():
        warnings.simplefilter("error", InsufficientExcitation)
        arx = identify_file(p, ["u"], ["y"], 0.1, order=n, out=tmp_path / "arx")
        res = identify_file(p, ["u"], ["y"], 0.1, order=n, method=method,
                            out=tmp_path / method, **options(method))
    notes = [t for t in res.notes if t.startswith("U: ")]
    assert len(notes) == 1 and f"rank {rank} of 4" in notes[0], res.notes
    assert notes == [t for t in arx.notes if t.startswith("U: ")]


@pytest.mark.parametrize("method", RECURSIVE)
def test_an_exciting_input_gives_no_excitation_warning(method):
    u = np.random.default_rng(0).standard_normal(400)
    y = first_order(u, 0.5) + 0.01 * np.random.default_rng(1).standard_normal(400)
    with warnings.catch_warnings():
        warnings.simplefilter("error", InsufficientExcitation)
        fit_model(method, y[:, None], u[:, None], 2, dt=0.1, **options(method))
