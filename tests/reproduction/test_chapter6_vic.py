"""Section VI-C: control with sensor noise (cases a-d, Figs VI-11 to VI-18).

IMLMS (here its batch least-squares counterpart over the last 1000 samples, documented in
docs/chapter6.md) adds one mode at 100 s over the known Dutch-roll denominator. Acceptance:
the oscillation frequency within 2 % of 3 rad/s, control influence below 1e-4 (classified
uncontrollable); case b (added as a plant mode) improves the sensor RMS on case a while the
plant RMS improves by no more than about 10 %; case c (classified as sensor noise) improves the
plant RMS by at least 30 %. Windows 105-150 s (after the change).
"""

import numpy as np
import pytest

from equivsys.scenarios import load_scenario, run_scenario


@pytest.fixture(scope="module")
def runs():
    return {c: run_scenario(load_scenario(n)) for c, n in
            (("a", "dutch-roll-oscillation"), ("b", "dutch-roll-oscillation-added"),
             ("c", "dutch-roll-oscillation-classified"))}


@pytest.mark.parametrize("case", ["b", "c"])
def test_mode_identified_and_classified_uncontrollable(runs, case):
    ev = [e for e in runs[case].events if e["kind"] == "add-mode"]
    assert len(ev) == 1 and ev[0]["t"] == pytest.approx(100.0)
    z = complex(*ev[0]["identified_poles"][0])
    w = abs(np.angle(z)) / 0.05
    assert w == pytest.approx(3.0, rel=0.02)
    assert ev[0]["control_influence"] < 1e-4 and ev[0]["uncontrollable"]
    assert ev[0]["noise"] == (case == "c")


def test_case_b_sensor_better_plant_not_much(runs):
    a, b = runs["a"].metrics, runs["b"].metrics
    assert b["rms_sensor_error_105_150s"] < a["rms_sensor_error_105_150s"]
    assert b["rms_plant_error_105_150s"] >= 0.9 * a["rms_plant_error_105_150s"]


def test_case_c_plant_much_better_sensor_worse(runs):
    a, c = runs["a"].metrics, runs["c"].metrics
    assert c["rms_plant_error_105_150s"] <= 0.7 * a["rms_plant_error_105_150s"]
    assert c["rms_sensor_error_105_150s"] > a["rms_sensor_error_105_150s"]


def test_loops_stay_stable(runs):
    for case in ("b", "c"):
        assert runs[case].metrics["closed_loop_stable"]
