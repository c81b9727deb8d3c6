"""Sweep expansion, case keys, backends' batching and argument checks."""

import pytest

from equivsys.studies import Sweep, evaluate_case, get_study, run_study
from equivsys.studies.backends import make_batches, run_batches
from equivsys.studies.sweep import case_key


def test_grid_order_seeds_and_dict_values():
    sw = Sweep({"model": "first-order", "x": 0}, {"v": [{"label": "A", "x": 1}, "B"],
                                                  "mu": [1, 2]}, seeds=2, base_seed=5)
    cs = sw.cases()
    assert [(c.values["v"], c.values["mu"], c.values["seed"]) for c in cs][:3] == [
        ("A", 1, 5), ("A", 1, 6), ("A", 2, 5)]
    assert cs[0].params["x"] == 1 and cs[-1].params["x"] == 0
    assert [c.index for c in cs] == list(range(8))
    assert len({c.key for c in cs}) == 8 and cs[0].key == case_key(cs[0].params)


def test_list_mode_zips():
    sw = Sweep({"model": "m"}, {"a": [1, 2, 3], "b": [4, 5, 6]}, mode="list")
    assert [(c.values["a"], c.values["b"]) for c in sw.cases()] == [(1, 4), (2, 5), (3, 6)]


@pytest.mark.parametrize("kwargs, word", [
    (dict(base=[], axes={"a": [1]}), "base"),
    (dict(base={}, axes={}), "axes"),
    (dict(base={}, axes={"a": []}), "axes"),
    (dict(base={}, axes={"a": [1], "b": [1, 2]}, mode="list"), "axes"),
    (dict(base={}, axes={"a": [1]}, mode="zip"), "mode"),
    (dict(base={}, axes={"a": [1]}, seeds=0), "seeds"),
])
def test_sweep_rejects_bad_input(kwargs, word):
    with pytest.raises(ValueError, match=word):
        Sweep(**kwargs)


def test_repeated_axis_values_and_bad_values_rejected():
    with pytest.raises(ValueError, match="axes"):
        Sweep({}, {"a": [1, 1]}).cases()
    with pytest.raises(ValueError, match="label"):
        Sweep({}, {"a": [{"x": 1}]}).cases()


def test_batches_cover_items_in_order():
    items = list(range(23))
    for w in (1, 2, 3, 8):
        bs = make_batches(items, w)
        assert [x for b in bs for x in b] == items
    with pytest.raises(ValueError, match="workers"):
        make_batches(items, 0)


def test_bad_arguments_name_the_argument(tmp_path):
    with pytest.raises(ValueError, match="name"):
        run_study("no-such-study")
    with pytest.raises(ValueError, match="workers"):
        run_study("step-size", quick=True, workers=0)
    with pytest.raises(ValueError, match="model"):
        evaluate_case({"model": "nope"})
    with pytest.raises(ValueError, match="mu"):
        evaluate_case({**get_study("step-size").sweep.base, "mu": "big", "seed": 0})
    with pytest.raises(ValueError, match="workers"):
        run_batches([[("k", {})]], workers=0)


def test_case_evaluation_is_a_pure_function_of_params():
    c = get_study("n-parameters").quick.cases()[1]
    assert evaluate_case(dict(c.params)) == evaluate_case(dict(c.params))
    other = dict(c.params, seed=c.params["seed"] + 1)
    assert evaluate_case(other) != evaluate_case(dict(c.params))  # noise from the case seed
