"""AdaptiveController through its public API: bad samples, bad identifier states, rejections.

Spec 02 section 8.2: identifier results never reach the compensator while the identifier is
diverging or the model fails the pole/zero checks (section 8.4 item 4).
"""

import copy

import numpy as np

from equivsys import AdaptiveController
from equivsys.identify import LMS
from equivsys.scenarios import load_scenario, validate
from equivsys.supervise.assembly import Block, ModalModel
from equivsys.supervise.config import SupervisorConfig


def heli(**supervisor):
    d = copy.deepcopy(load_scenario("helicopter-failure").data)
    d["supervisor"].update(supervisor)
    return AdaptiveController.from_config(validate(d, "test"))


def test_non_finite_measurement_is_skipped_and_counted():
    ctl = heli()
    for _ in range(10):
        ctl.step([0.01], [0.25])
    before = ctl.identifier.state_dict()
    xh_pred = ctl.compensator.Phi @ ctl.compensator.xh
    u = ctl.step([np.nan], [0.25])
    assert np.all(np.isfinite(u))
    after = ctl.identifier.state_dict()
    for k in ("alpha_int", "beta_int", "XS", "US"):
        assert np.array_equal(before[k], after[k])
    # the estimator ran on its own prediction: innovation zero
    np.testing.assert_allclose(ctl.compensator.xh,
                               xh_pred + ctl.compensator.Gamma @ u, rtol=1e-12)
    ctl.step([np.inf], [0.25])
    assert ctl.skipped == 2
    assert sum(e["kind"] == "skip-sample" for e in ctl.events) == 1  # one event per stretch


def test_huge_identifier_parameters_reinitialize_not_install():
    """Injected blow-up: the supervisor re-initializes the filter; the compensator stays."""
    ctl = heli(failure_at_s=0.0, wait_s=1.0)
    comp0 = ctl.compensator
    for k in range(50):  # decisions every 20 samples: the tick at k = 40 sees it
        if k == 30:
            ctl.identifier.beta = np.full(ctl.identifier.beta.shape, 1e9)
        ctl.step([0.0], [0.0])
    kinds = [e["kind"] for e in ctl.events]
    assert "reinit-identifier" in kinds
    assert ctl.compensator is comp0
    assert np.max(np.abs(ctl.identifier.beta)) < 1e3


def test_negative_real_pole_model_is_rejected():
    """A whole-model update with a negative-real z pole is refused (event 'rejected')."""
    Phi = np.array([[0.9]])
    model = ModalModel([Block(Phi, np.array([[0.1]]), np.array([[1.0]]), "known", known=True)],
                       0.05)
    from equivsys.design import design_compensator

    comp = design_compensator(Phi, [[0.1]], [[1.0]], 10.0, 10.0)
    ident = LMS(1, mu=0.0, alpha0=[-0.5], beta0=[0.1])  # frozen at a pole z = -.5
    cfg = SupervisorConfig(logic="restructure", wait_s=0.0, sigma_c_goal=0.0,
                           use_convergence=False, sigma_lms_conv=1e9, pole_zero="reject",
                           decision_interval_s=0.05)
    ctl = AdaptiveController(model, comp, ident, cfg, {"rho_filter": 10.0, "rho_regulator": 10.0},
                             0.05, update="realize")
    for _ in range(5):
        ctl.step([0.1], [1.0])
    assert any(e["kind"] == "rejected" and "negative-real" in e["rule"] for e in ctl.events)
    assert ctl.compensator is comp
