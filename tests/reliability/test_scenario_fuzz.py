"""Scenario files are data only: random and mutated TOML either loads into a
validated Scenario or raises ScenarioError naming the problem; nothing else escapes, and
loading never runs code. Sizes are bounded."""

import tomllib
from importlib import resources

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from equivsys.scenarios import ScenarioError, builtin_scenarios, validate
from equivsys.scenarios.loader import load_scenario
from equivsys.scenarios.schema import MAX_STATES

TEXTS = {n: (resources.files("equivsys.scenarios") / f"{n}.toml").read_text()
         for n in builtin_scenarios()}

toml_scalars = st.one_of(st.integers(-10**6, 10**6), st.floats(allow_nan=True),
                         st.text(max_size=8), st.booleans(),
                         st.lists(st.floats(-1e3, 1e3), max_size=4))


def mutate_table(d, draw):
    """Replace, delete or add one key somewhere in the nested dict."""
    tables = [d] + [v for v in d.values() if isinstance(v, dict)]
    t = draw(st.sampled_from(tables))
    keys = list(t)
    op = draw(st.sampled_from(["replace", "delete", "add"]))
    if op == "add" or not keys:
        t[draw(st.text(min_size=1, max_size=6))] = draw(toml_scalars)
    elif op == "delete":
        del t[draw(st.sampled_from(keys))]
    else:
        t[draw(st.sampled_from(keys))] = draw(toml_scalars)
    return d


@settings(max_examples=150, deadline=None, derandomize=True,
          suppress_health_check=[HealthCheck.too_slow])
@given(data=st.data(), name=st.sampled_from(sorted(TEXTS)))
def test_mutated_builtin_scenarios(data, name):
    d = tomllib.loads(TEXTS[name])
    for _ in range(data.draw(st.integers(1, 3))):
        d = mutate_table(d, data.draw)
    try:
        sc = validate(d, "fuzz.toml")
    except ScenarioError as exc:
        assert str(exc).startswith("fuzz.toml: ")
    else:
        assert sc.name == d["name"]


@settings(max_examples=150, deadline=None, derandomize=True)
@given(text=st.text(max_size=300))
def test_random_text_is_rejected_cleanly(tmp_path_factory, text):
    p = tmp_path_factory.mktemp("fz") / "random.toml"
    p.write_text(text, encoding="utf-8")
    try:
        load_scenario(p)
    except ScenarioError as exc:
        assert "random.toml" in str(exc)


def test_sizes_are_bounded():
    d = tomllib.loads(TEXTS["first-order-demo"])
    n = MAX_STATES + 1
    d["plant"] = {"A": [[0.0] * n] * n, "B": [[0.0]] * n, "H": [[0.0] * n]}
    with pytest.raises(ScenarioError, match="matrix dimensions"):
        validate(d, "big.toml")
    d = tomllib.loads(TEXTS["first-order-demo"])
    d["sampling"]["duration_s"] = 1e12
    with pytest.raises(ScenarioError, match="exceeds the limit"):
        validate(d, "long.toml")


def test_loading_never_executes_code(tmp_path):
    """TOML has no code; a string that looks like Python stays a string."""
    d = tomllib.loads(TEXTS["first-order-demo"])
    d["description"] = "__import__('os').system('touch pwned')"
    sc = validate(d, "x.toml")
    assert sc.data["description"].startswith("__import__")
    assert not (tmp_path / "pwned").exists()
