"""The adaptive controller's parts that keep Python-side state across samples -- the skip-sample
episode, the known probe input (section VI-B MIMO) and the decision-tick trace -- checkpointed
in the middle of their work: the continued controller records the same events and trace as the
uninterrupted one. And the estimate an installed compensator starts from (figs V-3/V-4: the
retained modal blocks' estimates)."""

import numpy as np
import pytest

from equivsys import AdaptiveController
from equivsys.controller.decisions import install_estimate
from equivsys.scenarios import build_controller, load_scenario


def _both(ctl, samples):
    """``ctl`` and its copy through the state dict, each driven by ``samples``."""
    twin = AdaptiveController.from_state_dict(ctl.state_dict())
    for y, yc in samples:
        ctl.step([y], [yc])
        twin.step([y], [yc])
    return ctl, twin


def test_skip_episode_open_at_a_checkpoint_is_completed_in_the_continued_run():
    ctl = build_controller(load_scenario("helicopter-failure"))
    for _ in range(50):
        ctl.step([0.01], [0.25])
    for _ in range(3):
        ctl.step([np.nan], [0.25])  # the episode is open when the state is saved
    a, b = _both(ctl, [(0.01, 0.25)] * (4 * ctl._every))
    skips = [e for e in b.events if e["kind"] == "skip-sample"]
    assert len(skips) == 1 and skips[0]["count"] == 3  # completed after the reload
    assert b.events == a.events


def test_probe_running_at_a_checkpoint_stops_once_in_the_continued_run():
    ctl = build_controller(load_scenario("spacecraft-model-building"))
    ctl.set_probe({"amplitude": 0.1, "pulse_s": 1.0, "period_s": 2.0, "until_s": 5.0})
    for _ in range(20):
        ctl.step([0.0], [0.0])
    assert not ctl.probe_finished
    a, b = _both(ctl, [(0.0, 0.0)] * 200)
    kinds = [e["kind"] for e in b.events]
    assert kinds.count("probe-start") == 1 and kinds.count("probe-stop") == 1
    assert b.events == a.events and b.probe_finished


def test_trace_drained_before_a_checkpoint_continues_in_the_reloaded_controller():
    ctl = build_controller(load_scenario("helicopter-failure"))
    for _ in range(5 * ctl._every):
        ctl.step([0.01], [0.25])
    a, b = _both(ctl, [(0.01, 0.25)] * (5 * ctl._every))
    ta, tb = a.trace, b.trace
    assert len(ta["t"]) == len(tb["t"]) > 5
    for key in ("t", "sigma_c", "sigma_i", "sigma_lms", "n_alpha"):
        assert list(ta[key]) == list(tb[key]), key
    np.testing.assert_array_equal(np.array(list(ta["b11"])), np.array(list(tb["b11"])))


def test_episodes_with_an_index_beyond_the_events_are_refused():
    ctl = build_controller(load_scenario("helicopter-failure"))
    ctl.step([np.nan], [0.25])
    d = ctl.state_dict()
    d["episodes"] = [len(d["events"]), 0, None]
    with pytest.raises(ValueError, match="episodes"):
        AdaptiveController.from_state_dict(d)


@pytest.mark.parametrize("n_new, action, kind, expected", [
    (3, "add-mode", "increment", [1.0, 2.0, 0.0]),   # a block appended: zeros for it
    (1, "remove-mode", "increment", [1.0]),           # a block removed: the retained one
    (2, "update-model", "gamma", [1.0, 2.0]),         # Gamma re-estimated (VI-A): same space
    (None, "redesign-regulator", "gamma", [1.0, 2.0]),  # the model stays
    (2, "update-model", "realize", None),             # a realization: its own coordinates
])
def test_install_estimate_keeps_the_retained_estimates(n_new, action, kind, expected):
    xh = np.array([1.0, 2.0])
    got = install_estimate(xh, n_new, action, kind)
    assert (got is None) if expected is None else got.tolist() == expected


def test_reinit_decisions_at_consecutive_instants_are_one_event():
    """Found by an attacker: under heavy sensor noise the supervisor restarts the identifier
    at every decision instant, and each restart was an event (1203 in a 1500-unit run), so
    the record grew with the run. Consecutive reinit-identifier decisions are now one event
    with a count (the episodes of skip-sample and protect work the same way); the restarts
    themselves are unchanged."""
    import copy

    from equivsys.scenarios import load_scenario, run_scenario, validate

    d = copy.deepcopy(load_scenario("spacecraft-mimo").data)
    d["sensor"] = {"noise_std": 0.2}  # 40 % of y_amp
    res = run_scenario(validate(d, "noisy"))
    ev = [e for e in res.events if e["kind"] == "reinit-identifier"]
    every = int(round(1.0 / 0.05))
    restarts = sum(e["count"] for e in ev)
    assert restarts > 10 * len(ev)  # many restarts, few events
    for e in ev:
        assert e["k_last"] - e["k"] == (e["count"] - 1) * every  # one per decision instant
