"""Section VI-B, Table 6.1 exact columns with the interim weights (rho = 100, rho_f = 1e3).

Issue 5 acceptance: the three closed loops (compensators on the exact 1-, 2-, 3-mode models,
run on the full sixth-order plant) are stable and sigma_c falls with the number of modes.
The thesis's .182 / .126 / .083 are not reached with these weights (spec 03 section 3.4
computes .368 / .352 / .294); the values are printed beside the thesis's, and the calibration
belongs to the supervisor issue (docs/errata.md).
"""

import pytest

from equivsys.scenarios import load_scenario, run_scenario


@pytest.fixture(scope="module")
def runs():
    return {k: run_scenario(load_scenario(f"spacecraft-exact-{k}")) for k in (1, 2, 3)}


def test_all_three_closed_loops_stable(runs):
    for k, r in runs.items():
        assert r.metrics["closed_loop_stable"], k
        assert r.metrics["closed_loop_max_abs_z"] < 1.0


def test_sigma_c_decreases_with_modes(runs, capsys):
    s = [runs[k].metrics["sigma_c"] for k in (1, 2, 3)]
    thesis = [runs[k].scenario.data["reference"]["thesis_sigma_c"] for k in (1, 2, 3)]
    with capsys.disabled():
        print("\nTable 6.1 exact columns: equivsys", [round(v, 3) for v in s], "thesis", thesis)
    assert s[0] > s[1] > s[2]
    # what the interim weights give (spec 03 section 3.4 computes .368 / .352 / .294)
    assert s == pytest.approx([0.368, 0.352, 0.294], abs=0.005)
