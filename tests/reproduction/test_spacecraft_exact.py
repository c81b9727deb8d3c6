"""Section VI-B, Table 6.1 exact columns with the calibrated setting (rho = 100, rho_f = 1e3).

Issue 5 acceptance: the three closed loops (compensators on the exact 1-, 2-, 3-mode models,
run on the full sixth-order plant) are stable and sigma_c falls with the number of modes.
The Table 6.1 calibration (benchmarks/calibrate_table_6_1.py, docs/chapter6.md) keeps these
weights and divides sigma_c by 2 y_amp: the RMS values are spec 03 section 3.4's .368 / .352 /
.294, halved. The thesis's .182 is matched; .126 / .083 are not (docs/chapter6.md).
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
    # calibrated setting: spec 03 section 3.4's .368 / .352 / .294 divided by 2
    assert s == pytest.approx([0.184, 0.176, 0.147], abs=0.003)


def test_vi_b_mimo_exact_below_siso(runs):
    """Spec 03 section 3.5: the second collocated pair adds damping; the exact-model MIMO loop
    follows better (per output) than the SISO exact-3 loop (thesis .038 vs .083). The IMLMS-built
    MIMO model (thesis .051) is not implemented yet (docs/chapter6.md)."""
    mimo = run_scenario(load_scenario("spacecraft-mimo-exact")).metrics
    assert mimo["closed_loop_stable"]
    assert mimo["sigma_c_per_output"] < runs[3].metrics["sigma_c_per_output"]


def test_vi_b_mimo_imlms_built_pinned(runs):
    """Spec 03 section 3.5: exact < IMLMS holds; 'both below the SISO values' is not reached for
    the IMLMS-built MIMO model (per-output sigma_c .257 against SISO exact-3 .147; identified
    modes .93 and 2.37 rad/unit, 7 % and 6 % low with the untuned SISO step sizes). Pinned;
    docs/chapter6.md explains."""
    imlms = run_scenario(load_scenario("spacecraft-mimo")).metrics
    exact = run_scenario(load_scenario("spacecraft-mimo-exact")).metrics
    assert imlms["closed_loop_stable"]
    assert exact["sigma_c_per_output"] < imlms["sigma_c_per_output"]
    assert imlms["sigma_c_per_output"] == pytest.approx(0.257, abs=0.01)
