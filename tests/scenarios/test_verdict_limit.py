"""docs/reliability.md, promise 8: the record's verdict (``closed_loop_stable``) judges the
output against the controller's ``y_limit`` or, where that is infinite (protective rules off,
as in the thesis reproductions), against the derived default ``Y_FACTOR * y_amp`` of
equivsys.controller.limits; and the summary's verdict is :func:`divergence` of the record."""

import copy

import numpy as np
import pytest

from equivsys.controller.limits import EXTREME_FACTOR, Y_FACTOR
from equivsys.scenarios import load_scenario
from equivsys.scenarios.build import build_simulation, continuous_plant
from equivsys.scenarios.closed_loop import finish_closed_loop, score
from equivsys.scenarios.verdict import divergence, verdict_y_limit


@pytest.fixture(scope="module")
def run():
    sc = load_scenario("spacecraft-mimo")  # protect = false, no y_limit: infinite
    sim = build_simulation(sc, 1)
    sim.run()
    rec, ctl, metrics = finish_closed_loop(sc, sim)
    return sc, sim, rec, ctl, metrics


def test_summary_verdict_is_the_record_divergence_at_the_default_limit(run):
    sc, sim, rec, ctl, metrics = run
    y_amp = sc.data["command"]["y_amp"]
    assert not np.isfinite(ctl.limits.y_limit)
    window = int(round(ctl.cfg.decision_interval_s / ctl.dt))
    why = divergence(rec.y, rec.y_com, rec.events, Y_FACTOR * y_amp, window,
                     EXTREME_FACTOR * ctl.limits.loss_limit)
    assert metrics["divergence"] == why
    assert metrics["closed_loop_stable"] == (why is None)


@pytest.mark.parametrize("factor, diverged", [(0.95, False), (1.05, True)])
def test_an_output_beyond_ten_y_amp_is_a_divergence_with_the_rules_off(run, factor, diverged):
    """One reading at 0.95 or 1.05 times Y_FACTOR y_amp, early in the run (so that only the
    y_limit test can see it)."""
    sc, sim, rec, ctl, metrics = run
    y_amp = sc.data["command"]["y_amp"]
    assert verdict_y_limit(ctl.limits.y_limit, y_amp) == Y_FACTOR * y_amp
    r2 = copy.deepcopy(rec)
    r2.y[100, 0] = factor * Y_FACTOR * y_amp
    m = score(sc, r2, ctl.compensator, continuous_plant(sc), ctl.dt, y_amp,
              sc.data["merit"]["normalization"], ctl.limits.y_limit,
              EXTREME_FACTOR * ctl.limits.loss_limit, window_s=ctl.cfg.decision_interval_s)
    assert m["closed_loop_stable"] is (not diverged)
    if diverged:
        assert m["divergence"].startswith("max |y|")



def test_a_stable_loop_ending_just_after_a_command_step_is_not_diverged():
    """Found by a new user: a bounded loop whose run ended 8 samples after a command step was
    reported diverged (its last window's tracking error jumped past twice the one before and
    past the command's RMS). A divergence now needs that growth over the last two windows in a
    row (equivsys.scenarios.verdict); a growing error still is one."""
    from equivsys.scenarios.verdict import divergence

    t = np.arange(3000)
    c = np.where((t // 250) % 2 == 0, 1.0, -1.0)
    y = np.zeros_like(c)
    for k in range(1, len(c)):
        y[k] = y[k - 1] + 0.1 * (c[k - 1] - y[k - 1])  # a stable first-order lag, tau 10
    end = 250 * 11 + 8
    assert divergence(y[:end, None], c[:end, None], [], np.inf, 10) is None
    growing = c - 1e-9 * np.exp(t / 12.0)  # an error growing by e^(10/12) = 2.3 per window
    assert "grew" in divergence(growing[:end, None], c[:end, None], [], np.inf, 10)
