"""A seed a run accepts is one its checkpoint can store: 0 to 2**63 - 1, refused beyond that
by the command line, the scenario file and ``run_scenario`` alike, before anything runs (a
seed of 1e23 used to run, write a checkpoint, and then be refused by ``--resume``, leaving the
folder stuck)."""

import copy

import pytest

from equivsys.cli import main
from equivsys.scenarios import ScenarioError, load_scenario, run_scenario
from equivsys.scenarios.loader import validate

HUGE = 99999999999999999999999


def test_command_line_seed_beyond_int64_is_one_line(tmp_path, capsys):
    with pytest.raises(SystemExit) as exc:
        main(["run", "first-order-demo", "--seed", str(HUGE), "--out", str(tmp_path / "o")])
    err = capsys.readouterr().err
    assert exc.value.code == 2 and len(err.strip().splitlines()) == 1, err
    assert "--seed" in err and "2**63 - 1" in err
    assert not (tmp_path / "o").exists()


def test_scenario_file_seed_beyond_int64_is_refused():
    data = copy.deepcopy(load_scenario("first-order-demo").data)
    data["seed"] = HUGE
    with pytest.raises(ScenarioError, match="seed"):
        validate(data, "test")


@pytest.mark.parametrize("seed", [HUGE, -1, 1.5, True, "3"])
def test_run_scenario_seed_out_of_range_is_refused(seed):
    with pytest.raises(ValueError, match="seed"):
        run_scenario(load_scenario("first-order-demo"), seed=seed)


def test_largest_seed_runs():
    res = run_scenario(load_scenario("first-order-demo"), seed=(1 << 63) - 1)
    assert res.seed == (1 << 63) - 1


def test_one_seed_bound_for_the_command_line_and_the_scenarios():
    from equivsys import cli
    from equivsys.scenarios import schema

    assert cli.MAX_SEED == schema.MAX_SEED == (1 << 63) - 1
