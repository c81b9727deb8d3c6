"""Model updates of the supervisor (equivsys.supervise.updates; section V-E)
and the IMLMS stages (equivsys.supervise.stages)."""

from __future__ import annotations

import numpy as np
import pytest

from equivsys.identify import IMLMS
from equivsys.scenarios import load_scenario, run_scenario
from equivsys.supervise.assembly import Block, ModalModel
from equivsys.supervise.config import SupervisorConfig
from equivsys.supervise.stages import next_stage, stage_option, stage_value
from equivsys.supervise.updates import (
    add_mode,
    check_issues,
    design_checked,
    update_realize,
)

DESIGN = {"rho_filter": 100.0}


def _known():
    return ModalModel([Block(np.array([[0.5]]), np.array([[1.0]]), np.array([[1.0]]),
                             "known", known=True)], 0.1)


def test_record_mode_keeps_the_issues_with_the_update_facts():
    """Section V-E.3 pole/zero check: in "record" mode the pole/zero issues are recorded in the
    decision's event alongside the update's own facts (identified poles)."""
    cfg = SupervisorConfig(pole_zero="record")
    comp, model, info = update_realize(np.array([-0.5]), np.array([[[1.0]]]), DESIGN, 1.0,
                                       cfg, 0.1)
    assert info["identified_poles"] == [[-0.5, 0.0]]
    assert info["pole_zero_issues"] and "negative" in info["pole_zero_issues"][0]
    with pytest.raises(ValueError, match="pole/zero check"):
        update_realize(np.array([-0.5]), np.array([[[1.0]]]), DESIGN, 1.0,
                       SupervisorConfig(pole_zero="reject"), 0.1)
    info = {}
    check_issues(["x"], "off", info)
    assert info == {}


def test_lms_2_event_records_its_negative_real_root():
    """Table 6.1 LMS-2: the order-4 fit's negative-real z root is designed on
    (pole_zero = "record") and appears in the update event."""
    r = run_scenario(load_scenario("spacecraft-lms-2"))
    ev = [e for e in r.events if e["kind"] == "update-model"]
    assert len(ev) == 1
    assert any("negative" in s for s in ev[0]["pole_zero_issues"])
    assert ev[0]["identified_poles"]


def test_add_mode_rejected_leaves_the_model():
    """An incremental pair z, 1/z with |z| >> 1 (alpha_1 thrown by stale stores) is refused;
    the model passed in is not changed."""
    m = _known()
    f = IMLMS([0.5], 2, 1, 1, 0.0, 0.0, n_beta=3, alpha0=[189.0 + 1 / 189.0, -1.0])
    with pytest.raises(ValueError, match=r"unstable incremental pole \|z\| = 189"):
        add_mode(m, f, None, DESIGN, 1.0, SupervisorConfig(pole_zero="reject"))
    assert m.n_blocks == 1 and m.n == 1
    # refused later, by the design on the model with the new block (an invalid weight)
    good = IMLMS([0.5], 2, 1, 1, 0.0, 0.0, n_beta=3, alpha0=[1.6, -0.8],
                 beta0=[[[1.0]], [[-0.5]], [[0.2]]])
    with pytest.raises(ValueError, match="rho"):
        add_mode(m, good, None, DESIGN, -1.0, SupervisorConfig())
    assert m.n_blocks == 1 and m.n == 1 and len(m.blocks) == 1


def test_add_mode_classifies_an_uncontrollable_block():
    """VI-C: a mode with control influence below the tolerance is marked
    sensor noise when classify_noise is on, a disturbance mode otherwise."""
    f = IMLMS([0.5], 2, 1, 1, 0.0, 0.0, n_beta=3, alpha0=[2 * np.cos(0.15), -1.0],
              beta0=[[[1.0]], [[-2 * np.cos(0.15)]], [[1.0]]])  # N_known d_mode: no residue
    for classify in (True, False):
        comp, new, info = add_mode(_known(), f, None, DESIGN, 1.0,
                                   SupervisorConfig(classify_noise=classify))
        assert info["uncontrollable"] and info["control_influence"] < 1e-12
        assert new.blocks[-1].noise == classify and new.blocks[-1].disturbance != classify


def test_design_checked_refuses_an_unstable_design():
    with pytest.raises(ValueError, match="not stabilizable|not stable on its model"):
        design_checked([[1.5]], [[0.0]], [[1.0]], DESIGN, 1.0)


def test_stages_take_their_slice_of_the_options():
    o = {"p": 2, "alpha0": [1.99, -1.0, 1.98, -1.0], "mu_alpha": [0.5, 0.0, 2.0, 0.0],
         "mu_beta": [0.001, 0.005]}
    assert stage_value(o["alpha0"], 5, 2).tolist() == [1.98, -1.0]  # last stage reused
    assert stage_option(o, "mu_beta", 0, 2) == 0.001
    with pytest.raises(ValueError, match="not a multiple of p = 2"):
        stage_value([1.0, 2.0, 3.0], 0, 2)
    g = next_stage(IMLMS([0.5], 2, 1, 1, 0.0, 0.0), _known(), o, 1, 0.1)
    assert g.alpha.tolist() == [1.98, -1.0] and g.n_beta == 3
