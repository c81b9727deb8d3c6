"""AdaptiveController.for_model: the sigma_c goal is calibrated on the nominal loop.

Finding (a new-user trial): with an exact nominal model and the fixed goal of section V-E
(sigma_c 0.10), the nominal design itself gave sigma_c 0.104 on a +-1 square wave, so figure
V-3 kept updating Gamma (eq 4.42) from the identifier's misadjusted numerator: the setpoint gain
F (eq 5.14) of each updated model was wrong and the output settled at 1.30 times the command.
The goal is now ``GOAL_FACTOR`` times sigma_c (eq 5.34) of the nominal compensator on the
nominal model under the command (equivsys.controller.calibrate), and the LMS step is small
enough that a Gamma update after a real failure helps.
"""

from pathlib import Path

import control
import numpy as np
import pytest

from equivsys import AdaptiveController
from equivsys.controller import calibrate
from equivsys.controller import for_model as fm
from equivsys.models import discretize
from equivsys.systems import modal_plant

DT, Y_AMP = 0.05, 1.0
MODES = [{"omega": 2.0, "zeta": 0.03, "b": 4.0, "h": 1.0},
         {"omega": 7.0, "zeta": 0.05, "b": 24.5, "h": 1.0}]
TWO_MODE = modal_plant(MODES)
FIXTURE = Path(__file__).parent / "data" / "twomode_gain_loss.toml"


def square_loop(ctl, n: int, seed: int = 1, noise: float = 0.005):
    """The exact plant (the nominal model, ZOH) under a +-1 square command of 20 s period."""
    d = discretize(TWO_MODE, DT)
    rng = np.random.default_rng(seed)
    t = np.arange(n) * DT
    y_com = np.where((t // 10) % 2 == 0, Y_AMP, -Y_AMP)
    x = np.zeros(d.A.shape[0])
    y = np.empty(n)
    for k in range(n):
        y[k] = float(d.H[0] @ x) + noise * rng.standard_normal()
        u = ctl.step([y[k]], [y_com[k]])
        x = d.A @ x + d.B[:, 0] * u[0]
    return t, y_com, y


def test_the_goal_is_a_multiple_of_what_the_nominal_design_achieves():
    t = np.arange(4000) * DT
    cmd = np.where((t // 10) % 2 == 0, Y_AMP, -Y_AMP)
    plan = fm.plan_for_model(TWO_MODE, DT, y_amp=Y_AMP, command=cmd)
    # sigma_c (eq 5.34, / 2 y_amp) of the nominal compensator on the noise-free nominal model
    d = discretize(TWO_MODE, DT)
    comp = plan.compensator
    comp.reset()
    x = np.zeros(d.A.shape[0])
    e2 = 0.0
    for yc in cmd:
        y = d.H @ x
        e2 += float((yc - y[0]) ** 2)
        x = d.A @ x + d.B @ comp.step(y, [yc])
    comp.reset()
    sigma = np.sqrt(e2 / cmd.size) / (2 * Y_AMP)
    assert plan.nominal_sigma_c == pytest.approx(sigma, rel=1e-9)
    assert plan.supervisor.sigma_c_goal == pytest.approx(calibrate.GOAL_FACTOR * sigma)
    # the fixed goal of section V-E is below what this design achieves: the finding
    assert sigma > 0.10


def test_the_default_command_is_a_square_wave_of_eight_slowest_periods():
    plan = fm.plan_for_model(TWO_MODE, DT, y_amp=Y_AMP)
    cmd = calibrate.default_command(DT, plan.time_scale, Y_AMP, 1)
    assert cmd.shape[0] == round(calibrate.CALIBRATION_PERIODS * 8 * plan.time_scale / DT)
    assert set(np.unique(cmd)) == {-Y_AMP, Y_AMP}
    assert plan.supervisor.sigma_c_goal > calibrate.GOAL_FLOOR


@pytest.mark.parametrize("command, exc, msg", [
    ("x", TypeError, "command: expected command samples"),
    (np.ones((10, 2)), ValueError, r"command: expected shape \(N,\) or \(N, 1\)"),
    ([np.nan, 1.0], ValueError, "command: entries must be finite"),
    (np.zeros(10), ValueError, "command: expected a command that moves"),
])
def test_a_bad_command_is_refused_by_name(command, exc, msg):
    with pytest.raises(exc, match=msg):
        AdaptiveController.for_model(TWO_MODE, DT, y_amp=Y_AMP, command=command)


def test_an_exact_model_without_a_fault_is_left_alone():
    """Finding: 23 update-model events from 32 s, RMS error 0.51 against 0.207 without."""
    G = control.tf([4.0], [1, 0.12, 4.0]) + control.tf([24.5], [1, 0.7, 49.0])
    n = 4000  # 200 s
    ctl = AdaptiveController.for_model(G, DT, y_amp=Y_AMP)
    t, y_com, y = square_loop(ctl, n)
    fixed = AdaptiveController.for_model(G, DT, y_amp=Y_AMP, supervisor={"logic": "none"})
    _, _, y_fixed = square_loop(fixed, n)
    assert [e for e in ctl.events if e["kind"] == "update-model"] == []
    rms = float(np.sqrt(np.mean((y_com - y) ** 2)))
    rms_fixed = float(np.sqrt(np.mean((y_com - y_fixed) ** 2)))
    assert rms <= rms_fixed * (1 + 1e-9)
    # settled level of each half period (its last 3 s): the command, not 1.30 times it
    late = (t % 10) > 7
    assert np.mean(y[late] / y_com[late]) == pytest.approx(1.0, abs=0.03)


@pytest.mark.parametrize("seed", [1, 3])
def test_after_the_gain_loss_adaptation_is_no_worse_than_none(seed):
    """Finding: sigma_c over 300-400 s 0.237 with adaptation, 0.161 without (the fixture)."""
    from equivsys.scenarios import load_scenario, run_scenario, validate

    sc = load_scenario(FIXTURE)
    fixed = validate(sc.data | {"supervisor": {"logic": "none"}}, "no-adaptation")

    def sigma_late(res):
        e = (res.y_com - res.y)[:, 0]
        m = (res.t >= 300.0) & (res.t < 400.0)
        return float(np.sqrt(np.mean(e[m] ** 2)) / (2 * Y_AMP))

    adapted, held = run_scenario(sc, seed=seed), run_scenario(fixed, seed=seed)
    assert any(e["kind"] == "update-model" for e in adapted.events)  # it did adapt
    assert sigma_late(adapted) <= sigma_late(held)
