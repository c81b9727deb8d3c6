"""The adaptive controller on bad input, extreme readings and misconfiguration.

What :meth:`AdaptiveController.step` promises (docs/reliability.md, "The adaptive loop"):
every input is checked before anything changes; an extreme reading (non-finite, beyond ten
times ``loss_limit``, or beyond 1e150) is skipped like a missing one, never bricks the
controller, and is one event per episode; the control never exceeds ``u_limit``; a controller
a user builds has the protective rules of section V-E.3 on and finite limits; loss of control
is detected from the measurements whether the rules are on or off; the parts handed to the
constructor must belong together. Each test below failed at commit 7b9b3a2.
"""

import copy

import numpy as np
import pytest

from equivsys import AdaptiveController
from equivsys.controller.limits import LOSS_FACTOR, U_FACTOR, Y_FACTOR
from equivsys.identify import LMS
from equivsys.scenarios import build_controller, load_scenario, validate
from equivsys.supervise.config import SupervisorConfig


def heli(**supervisor):
    """The helicopter-failure controller (section VI-A) with these supervisor settings."""
    d = copy.deepcopy(load_scenario("helicopter-failure").data)
    d["supervisor"].update(supervisor)
    return build_controller(validate(d, "test"))


def user_controller(**supervisor):
    """The helicopter's parts, assembled by a user with a default SupervisorConfig."""
    base = heli()
    cfg = SupervisorConfig(logic="restructure", failure_at_s=25.0, **supervisor)
    return AdaptiveController(base.model, base.compensator, base.identifier, cfg, base.design,
                              base.dt, 0.25)


def state_copy(ctl):
    return copy.deepcopy(ctl.state_dict())


def same_state(a, b):
    """Two state dicts equal entry by entry (arrays bit for bit)."""
    if isinstance(a, dict):
        return a.keys() == b.keys() and all(same_state(a[k], b[k]) for k in a)
    if isinstance(a, list | tuple):
        return len(a) == len(b) and all(same_state(x, y) for x, y in zip(a, b, strict=True))
    if isinstance(a, np.ndarray):
        return np.array_equal(a, b, equal_nan=True)
    if isinstance(a, float) and np.isnan(a):
        return isinstance(b, float) and np.isnan(b)
    return a == b


# -- defaults (safe by default) -----------------------------------------------------------------

def test_a_user_built_controller_has_its_protective_rules_on_and_finite_limits():
    assert SupervisorConfig().protect
    ctl = user_controller()
    lim = ctl.limits
    assert ctl.cfg.protect
    assert np.isfinite(lim.u_limit) and np.isfinite(lim.y_limit) and np.isfinite(lim.loss_limit)
    assert lim.y_limit == pytest.approx(Y_FACTOR * 0.25)
    assert lim.loss_limit == pytest.approx(LOSS_FACTOR * 0.25)
    F = ctl.compensator.F
    assert lim.u_limit >= U_FACTOR * float(np.max(np.sum(np.abs(F), axis=1))) * 0.25 - 1e-12


def test_thesis_scenarios_switch_the_rules_off_with_a_reason_in_the_file():
    from equivsys.scenarios.loader import builtin_scenarios

    for name in builtin_scenarios():
        sc = load_scenario(name)
        if "supervisor" not in sc.data:
            continue
        assert sc.data["supervisor"].get("protect") is False, name
        text = sc.path.read_text() if hasattr(sc, "path") and sc.path else ""
        if text:
            i = text.index("protect = false")
            assert "section V-E.3" in text[max(0, i - 300):i], name


# -- step(): every input checked before anything changes ------------------------------------------

@pytest.mark.parametrize("y, exc, msg", [
    ("0.01", TypeError, "y: expected real numbers, got str"),
    (True, TypeError, "y: expected real numbers, got bool"),
    ([True], TypeError, "y: expected real numbers, got bool"),
    ([1 + 2j], TypeError, "y: expected real numbers, got an array of complex128"),
    (np.ma.masked_array([0.01], mask=[True]), TypeError, "y: masked arrays are not accepted"),
    (None, TypeError, "y: expected real numbers, got NoneType"),
    ([[0.0, 1.0]], ValueError, r"y: expected 1 value \(shape \(1,\)\), got shape \(1, 2\)"),
    (np.zeros(3), ValueError, r"y: expected 1 value \(shape \(1,\)\), got shape \(3,\)"),
    ([object()], TypeError, "y: expected real numbers, got an array of object"),
])
def test_step_refuses_bad_measurements_by_name_and_changes_nothing(y, exc, msg):
    ctl = heli()
    for _ in range(30):
        ctl.step([0.01], [0.25])
    before = state_copy(ctl)
    with pytest.raises(exc, match=msg):
        ctl.step(y, [0.25])
    assert same_state(before, state_copy(ctl))


@pytest.mark.parametrize("y_com, exc, msg", [
    ([np.nan], ValueError, "y_com: entries must be finite"),
    ("x", TypeError, "y_com: expected real numbers"),
    ([0.1, 0.2], ValueError, "y_com: expected 1 value"),
])
def test_step_refuses_bad_commands_by_name_and_changes_nothing(y_com, exc, msg):
    ctl = heli()
    for _ in range(30):
        ctl.step([0.01], [0.25])
    before = state_copy(ctl)
    with pytest.raises(exc, match=msg):
        ctl.step([0.01], y_com)
    assert same_state(before, state_copy(ctl))


def test_read_only_and_strided_measurements_give_the_same_control():
    a, b = heli(), heli()
    rng = np.random.default_rng(0)
    ys = 0.01 * rng.standard_normal((200, 1))
    big = np.repeat(ys, 3, axis=1)  # column views are strided
    for k in range(200):
        y_ro = ys[k].copy()
        y_ro.setflags(write=False)
        ua = a.step(y_ro, [0.25])
        ub = b.step(big[k, 1:2], 0.25)  # a number for the command, a strided view for y
        assert np.array_equal(ua, ub)
    assert a.k == b.k == 200


def test_a_number_is_a_measurement_when_there_is_one_output():
    a, b = heli(), heli()
    assert np.array_equal(a.step(0.01, 0.25), b.step(np.array([0.01]), np.array([0.25])))


# -- extreme readings -----------------------------------------------------------------------------

@pytest.mark.parametrize("protect", [False, True])
def test_one_extreme_finite_reading_does_not_brick_the_controller(protect):
    """Finding: after ``step([1e308])`` every later step raised "u: entries must be finite"."""
    ctl = heli(protect=protect) if not protect else user_controller()
    for _ in range(100):
        ctl.step([0.01], [0.25])
    ctl.step([1e308], [0.25])
    us = [ctl.step([0.01], [0.25]) for _ in range(200)]
    assert np.all(np.isfinite(us)) and not ctl.stopped
    assert ctl.skipped == 1
    ev = [e for e in ctl.events if e["kind"] == "skip-sample"]
    assert len(ev) == 1 and "extreme measurement" in ev[0]["rule"] and ev[0]["count"] == 1


def test_u_limit_is_honoured_on_every_sample():
    """Finding: with 1e300 and the rules on, u = -2e301 went out despite u_limit = 50."""
    ctl = user_controller(u_limit=50.0, loss_limit=1e300)
    for _ in range(50):
        ctl.step([0.01], [0.25])
    us = [ctl.step([1e300], [0.25]) for _ in range(3)]
    us += [ctl.step([0.01], [0.25]) for _ in range(100)]
    assert np.max(np.abs(us)) <= 50.0


def test_readings_far_beyond_loss_limit_are_skipped_not_fed_to_the_estimator():
    ctl = heli(loss_limit=0.1)  # rules off: nothing but the skip (5 > 10 x 0.1)
    for _ in range(50):
        ctl.step([0.01], [0.25])
    before = ctl.identifier.snapshot()
    ctl.step([5.0], [0.25])
    after = ctl.identifier.snapshot()
    for x, y in zip(before, after, strict=True):
        assert np.array_equal(x, y)
    assert ctl.skipped == 1


# -- bounded events -------------------------------------------------------------------------------

def test_intermittent_bad_readings_are_one_event_per_episode_and_memory_stays_flat():
    """Finding: intermittent NaN readings added 29 MB of events per 200k samples."""
    ctl = heli()
    for k in range(20_000):
        ctl.step([np.nan] if k % 3 == 0 else [0.01], [0.25])
    skips = [e for e in ctl.events if e["kind"] == "skip-sample"]
    assert len(skips) == 1
    assert ctl.skipped == 6667
    # a gap of a decision interval ends the episode; it reports its count
    for _ in range(ctl._every + 1):
        ctl.step([0.01], [0.25])
    assert skips[0]["count"] == 6667 and skips[0]["k_last"] == 19_998
    ctl.step([np.nan], [0.25])
    assert sum(e["kind"] == "skip-sample" for e in ctl.events) == 2


def test_a_protective_rule_firing_every_sample_is_one_event():
    """Finding: a protective rule that fires every sample added one event per sample."""
    ctl = user_controller(u_limit=1e-6)  # every control saturates
    for _ in range(5000):
        ctl.step([0.01], [0.25])
    prot = [e for e in ctl.events if e["kind"] == "protect"]
    assert len(prot) == 1 and prot[0]["count"] == 5000


# -- construction checks --------------------------------------------------------------------------

def test_update_gamma_refuses_a_free_denominator_identifier():
    """Finding: a free-denominator identifier with update = "gamma" diverged to |u| = 1.8e37
    after 279 reinitializations."""
    base = heli()
    f = base.identifier
    free = LMS(f.n, f.m, f.r, 0.005, alpha0=f.alpha, beta0=f.beta, dt=base.dt)
    with pytest.raises(ValueError, match="identifier: update 'gamma' holds the model's "
                                         "denominator; expected mu_alpha = 0"):
        AdaptiveController(base.model, base.compensator, free, base.cfg, base.design, base.dt,
                           0.25)


def test_a_compensator_not_designed_on_the_model_is_refused():
    base = load_scenario("spacecraft-model-building")
    ctl = build_controller(base)
    other = heli()
    with pytest.raises(ValueError, match="compensator: has 2 states|compensator: its"):
        AdaptiveController(ctl.model, other.compensator, ctl.identifier, ctl.cfg, ctl.design,
                           ctl.dt, 1.0, update="increment")


def test_y_amp_must_be_a_positive_number():
    base = heli()
    for bad in (0.0, -1.0, np.nan, "1", True):
        with pytest.raises(ValueError, match="y_amp: expected the command amplitude"):
            AdaptiveController(base.model, base.compensator, base.identifier, base.cfg,
                               base.design, base.dt, bad)


# -- loss of control from the measurements, rules on or off ---------------------------------------

def test_a_diverging_loop_ends_in_loss_of_control_with_the_rules_off():
    """Finding: a plant whose gain flips sign reached |u| = 3.9e236 with the protective rules
    off and no event. The measurements themselves show it: the tracking error grows."""
    from equivsys.scenarios import run_scenario

    d = copy.deepcopy(load_scenario("helicopter-failure").data)
    d["faults"] = [*d.get("faults", []), {"t": 40.0, "B_scale": -1.0}]
    res = run_scenario(validate(d, "sign-flip"))
    kinds = [e["kind"] for e in res.events]
    assert "loss-of-control" in kinds
    assert np.max(np.abs(res.u)) < 1e6 and np.max(np.abs(res.y)) < 1e6
