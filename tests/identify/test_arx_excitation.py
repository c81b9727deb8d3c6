"""fit_arx on records that do not excite the model (eq 2.30 solved over a record).

A found defect: a constant or an all-zero input was fitted without a word, though the
regression of eq 2.30 is then rank deficient and its numerator undetermined. An input that is
zero throughout determines no numerator at all (an error naming ``U``); one that excites some
lags only (a constant input determines the sum of the numerator matrices, not each of them)
gives the minimum-norm solution with an :class:`InsufficientExcitation` warning stating the
rank and the condition number. The expected rank is computed here from the regression itself.
"""

import re
import warnings

import numpy as np
import pytest

from equivsys.datafile import write_csv
from equivsys.fit_file import FitError, identify_file
from equivsys.identify import ExcitationError, InsufficientExcitation, fit_arx
from equivsys.validate import select_order


def first_order(u, a=0.9, b=0.4):
    y = np.zeros(u.size)
    for k in range(1, u.size):
        y[k] = a * y[k - 1] + b * u[k - 1]
    return y


def regression(y, u, n):
    """Rows y(k-1..k-n), u(k-1..k-n) of eq 2.30 for one input and one output (n_beta = n)."""
    N = y.size
    return np.array([[y[k - i] for i in range(1, n + 1)] + [u[k - i] for i in range(1, n + 1)]
                     for k in range(n, N)])


def test_zero_input_is_an_error_naming_u():
    y = np.sin(0.3 * np.arange(200))  # a free response: the input never acts
    with pytest.raises(ExcitationError, match=r"^U: .*zero") as info:
        fit_arx(y, np.zeros(200), 2)
    assert isinstance(info.value, ValueError)


def test_all_zero_record_is_an_error():
    with pytest.raises(ExcitationError, match=r"^U: "):
        fit_arx(np.zeros(100), np.zeros(100), 1)


def test_constant_input_warns_with_rank_and_condition_number():
    u = np.ones(300)
    y = first_order(u)
    A = regression(y, u, 2)
    rank = np.linalg.matrix_rank(A / np.linalg.norm(A, axis=0))
    assert rank < 4  # the two input lags are the same column
    with pytest.warns(InsufficientExcitation) as rec:
        model = fit_arx(y, u, 2)
    msg = str(rec[0].message)
    assert f"rank {rank} of 4" in msg
    cond = float(re.search(r"condition number ([^ )]+)", msg).group(1))
    assert cond > 1e10
    assert model.beta.shape == (2, 1, 1)  # the minimum-norm solution is still returned


def test_constant_input_from_rest_determines_a_first_order_model():
    """A step from rest excites the one lag of a first-order model: no warning, exact fit."""
    u = np.ones(200)
    y = first_order(u)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        model = fit_arx(y, u, 1)
    np.testing.assert_allclose([model.alpha[0], model.beta[0, 0, 0]], [0.9, 0.4], atol=1e-9)


def test_exciting_input_gives_no_warning():
    u = np.random.default_rng(0).standard_normal(300)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        fit_arx(first_order(u), u, 1)


def test_identify_file_reports_the_constant_input(tmp_path):
    """The CSV-to-model path: the warning becomes a note of the result, starting with U."""
    u = np.ones(400)
    p = write_csv(tmp_path / "rec.csv", ["u", "y"], np.column_stack((u, first_order(u))))
    with warnings.catch_warnings():
        warnings.simplefilter("error", InsufficientExcitation)
        res = identify_file(p, ["u"], ["y"], 0.1, order=2, out=tmp_path / "fit")
    assert any(n.startswith("U: ") and "rank" in n for n in res.notes), res.notes


def test_identify_file_refuses_a_zero_input(tmp_path):
    y = np.sin(0.3 * np.arange(400))
    p = write_csv(tmp_path / "rec.csv", ["u", "y"], np.column_stack((np.zeros(400), y)))
    with pytest.raises(FitError, match=r"^U: .*zero"):
        identify_file(p, ["u"], ["y"], 0.1, order=2, out=tmp_path / "fit")
    assert not (tmp_path / "fit").exists()


def test_select_order_warns_about_the_chosen_order_only():
    """Orders above an exact record's are rank deficient by construction (a common factor in
    numerator and denominator): trying them is no defect of the data; choosing one is."""
    u = np.random.default_rng(0).standard_normal(400)
    y = first_order(u)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        assert select_order(y, u, [1, 2, 3]).order == 1
    c = np.ones(400)
    with pytest.warns(InsufficientExcitation, match="rank"):
        select_order(first_order(c), c, [2, 3])
