"""AdaptiveController through its public API: bad samples, bad identifier states, rejections.

Section V-E.1 (fig V-3): identifier results never reach the compensator while the identifier is
diverging or the model fails the pole/zero checks (section V-E.3).
"""

import copy

import numpy as np
import pytest

from equivsys import AdaptiveController
from equivsys.identify import LMS
from equivsys.scenarios import build_controller, load_scenario, validate
from equivsys.supervise.assembly import Block, ModalModel
from equivsys.supervise.config import SupervisorConfig


def heli(**supervisor):
    d = copy.deepcopy(load_scenario("helicopter-failure").data)
    d["supervisor"].update(supervisor)
    return build_controller(validate(d, "test"))


def test_non_finite_measurement_is_skipped_and_counted():
    ctl = heli()
    for _ in range(10):
        ctl.step([0.01], [0.25])
    before = ctl.identifier.snapshot()
    xh_pred = ctl.compensator.Phi @ ctl.compensator.xh
    u = ctl.step([np.nan], [0.25])
    assert np.all(np.isfinite(u))
    after = ctl.identifier.snapshot()
    for a, b in zip(before, after, strict=True):
        assert np.array_equal(a, b)
    # the estimator ran on its own prediction: innovation zero
    np.testing.assert_allclose(ctl.compensator.xh,
                               xh_pred + ctl.compensator.Gamma @ u, rtol=1e-12)
    ctl.step([np.inf], [0.25])
    assert ctl.skipped == 2
    assert sum(e["kind"] == "skip-sample" for e in ctl.events) == 1  # one event per stretch


def test_diverged_loop_ends_control_cleanly():
    """A non-finite measurement while the estimator's own state has overflowed (the loop has
    diverged): nothing is left to predict from, so the controller records loss of control,
    returns zero control and sets ``stopped``; the simulator ends the run there (its record is
    truncated) instead of failing inside the compensator."""
    ctl = heli()
    for _ in range(5):
        ctl.step([0.01], [0.25])
    ctl.compensator.reset(np.zeros(ctl.compensator.n))
    ctl.compensator.compiled_state.xh[:] = np.inf  # overflowed with a diverged plant
    u = ctl.step([np.inf], [0.25])
    assert np.array_equal(u, np.zeros(1)) and ctl.stopped
    assert [e["kind"] for e in ctl.events][-1] == "loss-of-control"
    ctl.step([np.nan], [0.25])
    u = ctl.step([0.01], [0.25])  # a finite sample after the stop: still stopped, no error
    assert np.array_equal(u, np.zeros(1)) and ctl.k == 8
    assert sum(e["kind"] == "loss-of-control" for e in ctl.events) == 1


def test_rejected_regulator_redesign_leaves_the_controller_unchanged(monkeypatch):
    """Fig V-3 'redesign the regulator only' refused by the design: the
    event is 'rejected', and rho, the compensator, the model and the identifier are as they
    were (rho used to be raised before the design was tried)."""
    from equivsys.supervise import updates

    ctl = heli(failure_at_s=0.0, wait_s=1.0, sigma_i_max=1e9, sigma_c_goal=0.0)

    def refuse(*args, **kwargs):
        raise ValueError("LQ regulator: no stabilizing Riccati solution found (injected)")

    monkeypatch.setattr(updates, "redesign_regulator", refuse)
    rho0, comp0, model0 = ctl.rho, ctl.compensator, ctl.model
    for _ in range(30):
        ctl.step([0.01], [0.25])
    kinds = [(e["kind"], e["rule"][:20]) for e in ctl.events]
    assert ("rejected", "redesign-regulator: ") in kinds
    assert ctl.rho == rho0 and ctl.compensator is comp0 and ctl.model is model0
    assert ctl.changes == 0


def _diverging_lms3():
    """spacecraft-lms-3 with the LMS started at the IMLMS's prior and mu_alpha 1e-6, mu_beta
    1e-2 (research/calibrate_lms_columns.py item 7): a whole-model update that diverges."""
    from equivsys.models import combine_denominators
    from equivsys.scenarios.build import initial_model
    from equivsys.supervise.assembly import known_numerator, prior_numerator

    d = copy.deepcopy(load_scenario("spacecraft-lms-3").data)
    rigid = initial_model(load_scenario("spacecraft-lms-3"))
    inc = combine_denominators([2 * np.cos(0.9 * 0.05), -1.0], [2 * np.cos(2.3 * 0.05), -1.0])
    d["identifier"].update(alpha0=combine_denominators(rigid.alpha(), inc).tolist(),
                           beta0=prior_numerator(known_numerator(rigid), inc).tolist(),
                           mu_alpha=1e-6, mu_beta=1e-2)
    d["sampling"]["duration_s"] = 400.0
    return d


def test_diverging_scenario_run_ends_early():
    """The loss-of-control path (section V-E.3): with the install checks off, the designed
    loop diverges to overflow; the run ends early with a loss-of-control event rather than
    raising."""
    import warnings

    from equivsys.scenarios import run_scenario
    from equivsys.supervise.config import INSTALL_CHECKS_OFF

    d = _diverging_lms3()
    d["supervisor"].update(INSTALL_CHECKS_OFF)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        r = run_scenario(validate(d, "diverging"))
    assert r.metrics["ended_early_at_s"] is not None
    assert r.events[-1]["kind"] == "loss-of-control"


def test_diverging_update_is_refused_or_undone_by_default():
    """The same whole-model updates with the install checks on (section V-E.3 extended): each
    is refused before the install (its compensator loses the known rigid body) or undone on
    probation; the run finishes with the output bounded."""
    import warnings

    from equivsys.scenarios import run_scenario

    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        r = run_scenario(validate(_diverging_lms3(), "diverging"))
    kinds = [e["kind"] for e in r.events]
    assert r.metrics["ended_early_at_s"] is None
    assert "loss-of-control" not in kinds
    assert "rejected" in kinds or "fallback" in kinds
    assert float(np.max(np.abs(r.y))) < 4 * 0.5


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


def test_renormalize_on_parameter_blow_up():
    """Protective rule 2 (section V-E.3): blown-up parameters rescale and restart the
    identifier with the largest |y|, |u| seen; the physical estimates start over finite."""
    ctl = heli(failure_at_s=0.0, wait_s=1.0, protect=True, renormalize=True)
    for k in range(50):
        if k == 30:
            ctl.identifier.beta = np.full(ctl.identifier.beta.shape, 1e9)
        ctl.step([0.02 * np.sin(0.3 * k)], [0.25])
    ev = [e for e in ctl.events if e["kind"] == "renormalize"]
    assert ev and "y_scale" in ev[0]["rule"]
    f = ctl.identifier
    assert np.all(np.isfinite(f.beta)) and np.max(np.abs(f.beta)) < 1.0
    k_ev = ev[0]["k"]  # the decision sample; its measurement is counted
    expected = max(abs(0.02 * np.sin(0.3 * k)) for k in range(k_ev + 1))
    assert f._ysr[0] == pytest.approx(expected, rel=1e-12)


def test_rescale_keeps_physical_estimates():
    from equivsys.identify import LMS

    rng = np.random.default_rng(0)
    f, g = LMS(2, mu=0.01, alpha0=[0.5, 0.1], beta0=[0.2, 0.1]), LMS(2, mu=0.01)
    Y, U = rng.standard_normal((100, 1)), rng.standard_normal((100, 1))
    f.run(Y, U)
    a, b = f.alpha, f.beta
    f.rescale(3.0, 0.5)
    np.testing.assert_allclose(f.alpha, a, rtol=1e-12)
    np.testing.assert_allclose(f.beta, b, rtol=1e-12)
    f.reset()
    np.testing.assert_allclose(f.alpha, [0.5, 0.1], rtol=1e-12)
    assert g.alpha.shape == (2,)


def test_whole_model_update_of_order_six_designs_in_modal_coordinates():
    """A realized 6th-order model is too ill-conditioned in observer canonical form for the
    Riccati solvers; the update designs in real modal coordinates and installs."""
    from equivsys import StateSpace, discretize, theoretical_arma
    from equivsys.design import design_compensator

    rng = np.random.default_rng(0)
    n = 6
    A = np.diag(-np.arange(1, n + 1) * 0.5) + 0.1 * rng.standard_normal((n, n))
    d = discretize(StateSpace(A, rng.standard_normal((n, 1)), rng.standard_normal((1, n))), 0.1)
    truth = theoretical_arma(d)
    comp = design_compensator(d.A, d.B, d.H, 1e3, 10.0)
    model = ModalModel([Block(np.array(d.A), np.array(d.B), np.array(d.H), "known",
                              known=True)], 0.1)
    ident = LMS(n, mu=0.0, alpha0=truth.alpha, beta0=truth.beta)
    cfg = SupervisorConfig(logic="restructure", wait_s=0.0, sigma_c_goal=0.0, use_convergence=False,
                           sigma_lms_conv=1e9, decision_interval_s=0.1, max_changes=1,
                           sigma_i_max=-1.0)
    ctl = AdaptiveController(model, comp, ident, cfg, {"rho_filter": 1e3, "rho_regulator": 10.0},
                             0.1, update="realize")
    for _ in range(3):
        ctl.step([0.0], [1.0])
    assert [e["kind"] for e in ctl.events] == ["update-model"]
    w = np.logspace(-2, 1, 7)
    np.testing.assert_allclose(StateSpace(ctl.compensator.Phi, ctl.compensator.Gamma,
                                          ctl.compensator.H, dt=0.1).frequency_response(w),
                               d.frequency_response(w), rtol=1e-6)


def test_identifier_n_beta_reaches_the_realize_path_and_is_refused_elsewhere():
    """[identifier] n_beta sets the plain LMS's numerator order (update = "realize"); with
    "gamma" or "increment" the model fixes it, so giving it is an error naming the key."""
    from equivsys.scenarios import ScenarioError

    d = copy.deepcopy(load_scenario("spacecraft-lms-3").data)  # order 6, scalar steps
    d["identifier"]["n_beta"] = 3
    ctl = build_controller(validate(d, "lms-3+n_beta"))
    assert ctl.identifier.n_beta == 3 and ctl.identifier.beta.shape[0] == 3
    d = copy.deepcopy(load_scenario("helicopter-failure").data)
    d.setdefault("identifier", {})["n_beta"] = 1
    with pytest.raises(ScenarioError, match="identifier.n_beta"):
        build_controller(validate(d, "heli+n_beta"))
