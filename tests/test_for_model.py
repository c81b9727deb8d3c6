"""AdaptiveController.for_model: a ready controller for a nominal model of one's own plant.

Conversions (equivsys, python-control, scipy; continuous and discrete), the derivation rules of
equivsys.controller.for_model (modes, units, weights, scales, timers, limits), bad inputs named,
and the oscillator acceptance (RMS(y_com - y) over the last 25 % of the run at most 1.5 times
that over the 25 % before the failure, sensor noise .4 %, seeds 1 to 5).
"""

import control
import numpy as np
import pytest
import scipy.signal

from equivsys import AdaptiveController, ArmaModel, StateSpace
from equivsys.controller import for_model as fm
from equivsys.controller.limits import LOSS_FACTOR, U_FACTOR, Y_FACTOR, dc_gain, model_gain
from equivsys.identify import IMLMS, LMS
from equivsys.models import discretize, theoretical_arma
from equivsys.sim.loop import Simulation
from equivsys.sim.plants import Fault, Plant
from equivsys.sim.sensors import Sensor
from equivsys.sim.signals import command_pulse, sample_times
from equivsys.systems import arma_from_control, mass_spring_chain, modal_plant

DT = 0.05
NUM, DEN = [4.0], [1.0, 0.08, 4.0]  # 2 rad/s, zeta .02, DC gain 1
OSC = modal_plant([{"omega": 2.0, "zeta": 0.02, "b": 4.0, "h": 1.0}])
CHAIN = mass_spring_chain([1.0, 0.716, 2.817], [2.0686, 1.3659], 0.005, [2], [2])


def same_controller(a, b, rtol=1e-9):
    for name in ("Phi", "Gamma", "H", "K", "C", "F"):
        np.testing.assert_allclose(getattr(a.compensator, name), getattr(b.compensator, name),
                                   rtol=rtol, atol=1e-12, err_msg=name)
    np.testing.assert_allclose(a.identifier.alpha, b.identifier.alpha, rtol=rtol, atol=1e-12)
    np.testing.assert_allclose(a.identifier.beta, b.identifier.beta, rtol=rtol, atol=1e-12)
    ca, cb = a.cfg.state_dict(), b.cfg.state_dict()
    assert ca.keys() == cb.keys()
    for key, v in ca.items():
        assert v == (pytest.approx(cb[key], rel=rtol) if isinstance(v, float) else cb[key]), key
    assert a.limits == pytest.approx(b.limits, rel=rtol)


# -- the model in every form ----------------------------------------------------------------

CONTINUOUS = {
    "equivsys StateSpace": lambda: OSC,
    "control.TransferFunction": lambda: control.tf(NUM, DEN),
    "control.StateSpace": lambda: control.ss(control.tf(NUM, DEN)),
    "scipy lti (transfer function)": lambda: scipy.signal.lti(NUM, DEN),
    "scipy StateSpace": lambda: scipy.signal.StateSpace(*scipy.signal.tf2ss(NUM, DEN)),
    "equivsys ArmaModel (s domain)": lambda: arma_from_control(control.tf(NUM, DEN)),
}
DISCRETE = {
    "equivsys discrete": lambda: discretize(OSC, DT),
    "control discrete": lambda: control.c2d(control.tf(NUM, DEN), DT, "zoh"),
    "equivsys ArmaModel (z domain)": lambda: theoretical_arma(discretize(OSC, DT)),
    "scipy dlti": lambda: scipy.signal.dlti(*scipy.signal.cont2discrete(
        scipy.signal.tf2ss(NUM, DEN), DT, "zoh")[:4], dt=DT),
}


@pytest.mark.parametrize("name", list(CONTINUOUS) + list(DISCRETE))
def test_every_form_of_the_model_gives_the_same_controller(name):
    ref = AdaptiveController.for_model(OSC, DT, y_amp=1.0)
    make = {**CONTINUOUS, **DISCRETE}[name]
    ctl = AdaptiveController.for_model(make(), DT, y_amp=1.0)
    # the blocks are put in output-unit modal coordinates: the realization does not matter
    same_controller(ctl, ref, rtol=1e-7)
    assert ctl.update_kind == "gamma" and ctl.cfg.logic == "restructure"


def test_a_continuous_model_is_discretized_with_a_zero_order_hold():
    plan = fm.plan_for_model(OSC, DT, y_amp=1.0)
    d = discretize(OSC, DT)
    Phi, G, H = plan.model.assemble()
    z = np.sort_complex(np.linalg.eigvals(Phi))
    np.testing.assert_allclose(z, np.sort_complex(np.linalg.eigvals(d.A)), atol=1e-12)
    np.testing.assert_allclose(dc_gain(Phi, G, H), dc_gain(d.A, d.B, d.H), rtol=1e-10)


def test_a_continuous_mode_above_the_nyquist_frequency_is_refused():
    """Sampled at dt, a mode at |Im s| >= pi / dt aliases: the ZOH model would misplace it."""
    dt = 2.0  # pi / dt = 1.571 rad/s, below the 2 rad/s mode
    with pytest.raises(ValueError, match=r"^dt: 2 s samples the model's mode at 2 rad/s at or "
                                         r"above the Nyquist frequency"):
        AdaptiveController.for_model(OSC, dt, y_amp=1.0)
    AdaptiveController.for_model(OSC, 1.5, y_amp=1.0)  # pi / 1.5 = 2.09 rad/s: above the mode


def test_discrete_model_at_another_sample_period_is_refused():
    with pytest.raises(ValueError, match=r"^dt: 0.1 s, but the discrete model's sample period "
                                         r"is 0.05 s"):
        AdaptiveController.for_model(discretize(OSC, DT), 0.1, y_amp=1.0)
    with pytest.raises(ValueError, match="^model: discrete with an unspecified sample period"):
        AdaptiveController.for_model(control.tf(NUM, DEN, True), DT, y_amp=1.0)


class _Duck:
    """A duck-typed state space with a non-square A."""

    A = np.zeros((2, 3))
    B = np.zeros((2, 1))
    C = np.zeros((1, 2))
    D = np.zeros((1, 1))
    dt = None


@pytest.mark.parametrize("model, exc, msg", [
    ([[0.5]], TypeError, r"^model: expected a state space"),
    ("4 / (s^2 + 4)", TypeError, r"^model: expected a state space"),
    (_Duck(), ValueError, r"^model: A: expected a square \(n, n\) matrix"),
    (control.tf([1.0, 0.0, 0.0], [1.0, 1.0]), ValueError,
     r"^model: cannot realize the transfer function"),
    (StateSpace([[-1.0]], [[1.0]], [[1.0]], [[0.5]]), ValueError,
     r"^model: has a direct feed-through"),
    (StateSpace([[-1.0, 0.0], [0.0, -2.0]], [[1.0], [1.0]], [[1.0, 0.0]]), ValueError,
     r"^model: mode 2 \(poles z = .*\) does not reach the outputs"),
    (StateSpace([[-1.0]], [[0.0]], [[1.0]]), ValueError, r"^model: its gain is 0"),
    # python-control gives a static gain no time base; named as what it is
    (control.tf([2.0], [1.0]), ValueError, r"^model: a static gain \(no states\)"),
    (ArmaModel([0.5], [[[1.0]]]), ValueError, r"^model: an ArmaModel with no sample period"),
    (ArmaModel([0.5], [[[1.0]]], dt=DT, direct=[[1.0]]), ValueError,
     r"^model: has a direct feed-through"),
])
def test_a_bad_model_is_refused_by_name(model, exc, msg):
    with pytest.raises(exc, match=msg):
        AdaptiveController.for_model(model, DT, y_amp=1.0)


@pytest.mark.parametrize("kwargs, exc, msg", [
    ({"dt": 0.0}, ValueError, "^dt: expected a positive finite number"),
    ({"dt": "0.05"}, TypeError, "^dt: expected a positive number, got str"),
    ({"dt": True}, TypeError, "^dt: expected a positive number, got bool"),
    ({"y_amp": -1.0}, ValueError, "^y_amp: expected a positive finite number"),
    ({"y_amp": float("nan")}, ValueError, "^y_amp: "),
    ({"identifier": "rls"}, ValueError, "^identifier: expected 'imlms' or 'lms', got 'rls'"),
    ({"u_limit": 0.0}, ValueError, "^u_limit: "),
    ({"y_limit": "big"}, TypeError, "^y_limit: "),
    ({"mu": -0.1}, ValueError, "^mu: "),
    ({"supervisor": {"wait": 3.0}}, ValueError, r"^supervisor: unknown keys \['wait'\]"),
    ({"supervisor": {"logic": "fuzzy"}}, ValueError, "^supervisor.logic: "),
    ({"supervisor": [("wait_s", 3.0)]}, TypeError, "^supervisor: expected a dict"),
    ({"design": {"rho_filter": -1.0}}, ValueError, "^design: rho_filter"),
    ({"design": "fast"}, TypeError, "^design: expected a dict"),
    ({"probe": {"amplitude": -1.0}}, ValueError, "^probe.amplitude: "),
])
def test_bad_arguments_are_refused_by_name(kwargs, exc, msg):
    args = {"dt": DT, "y_amp": 1.0} | kwargs
    with pytest.raises(exc, match=msg):
        AdaptiveController.for_model(OSC, args.pop("dt"), **args)


def test_y_amp_is_required():
    with pytest.raises(TypeError, match="y_amp"):
        AdaptiveController.for_model(OSC, DT)  # type: ignore[call-arg]


# -- modes and known_modes ---------------------------------------------------------------------

def test_modes_are_numbered_by_natural_frequency():
    modes = fm.nominal_modes(CHAIN, DT)
    assert [m.number for m in modes] == [1, 2, 3]
    assert [m.label for m in modes] == ["rigid body", "mode at 1 rad/s", "mode at 2.52 rad/s"]
    np.testing.assert_allclose([m.omega for m in modes[1:]], [1.0, 2.52], atol=1e-3)
    np.testing.assert_allclose([m.zeta for m in modes[1:]], [0.005, 0.005], atol=1e-6)
    real = fm.nominal_modes(StateSpace([[-3.0, 0.0], [0.0, -0.5]], [[1.0], [1.0]],
                                       [[1.0, 1.0]]), DT)
    assert [(m.label, round(m.omega, 6)) for m in real] == [("real pole", 0.5),
                                                             ("real pole", 3.0)]


def test_known_modes_default_to_all_and_the_lms_holds_the_denominator():
    ctl = AdaptiveController.for_model(CHAIN, DT, y_amp=0.25)
    assert [b.label for b in ctl.model.blocks] == ["rigid body", "mode 2 (nominal)",
                                                   "mode 3 (nominal)"]
    assert type(ctl.identifier) is LMS and np.all(ctl.identifier.mu_alpha == 0.0)
    np.testing.assert_allclose(ctl.identifier.alpha, ctl.model.alpha(), atol=1e-12)


def test_known_modes_pick_the_blocks_the_imlms_holds_fixed():
    plan = fm.plan_for_model(CHAIN, DT, y_amp=0.25, known_modes=[1])
    assert plan.update == "increment" and plan.supervisor.logic == "model-building"
    assert [b.label for b in plan.model.blocks] == ["rigid body"]
    f = plan.identifier
    assert isinstance(f, IMLMS) and f.p == 2
    np.testing.assert_allclose(f.known_alpha, [2.0, -1.0], atol=1e-9)  # the double pole
    # each stage starts at the omitted nominal mode's denominator: z^2 - 2 cos(w T) z + ...
    z2 = fm.nominal_modes(CHAIN, DT)[1].z
    np.testing.assert_allclose(f.alpha, -np.real(np.poly(z2))[1:], atol=1e-12)
    z3 = fm.nominal_modes(CHAIN, DT)[2].z
    np.testing.assert_allclose(plan.imlms_options["alpha0"][2:], -np.real(np.poly(z3))[1:],
                               atol=1e-12)
    assert plan.supervisor.n_max == 2
    ctl = AdaptiveController(**plan.arguments())
    assert ctl.update_kind == "increment" and ctl.compensator.n == 2


def test_every_mode_known_with_an_imlms_looks_for_one_more_mode():
    plan = fm.plan_for_model(OSC, DT, y_amp=1.0, identifier="imlms")
    assert plan.update == "increment" and plan.supervisor.n_max == 1
    np.testing.assert_allclose(plan.identifier.alpha, [0.0, 0.0])
    assert "alpha0" not in plan.imlms_options


@pytest.mark.parametrize("known, exc, msg", [
    ([0], ValueError, r"^known_modes: mode 0 does not exist; the model has 3 modes"),
    ([4], ValueError, r"^known_modes: mode 4 does not exist"),
    ([1.0], TypeError, r"^known_modes: expected integer mode numbers, got 1.0"),
    ([True], TypeError, r"^known_modes: expected integer mode numbers"),
    ("1", TypeError, r"^known_modes: expected a sequence of mode numbers"),
    (1, TypeError, r"^known_modes: expected a sequence of mode numbers"),
    ([], ValueError, r"^known_modes: expected at least one known mode"),
    ([1, 1], ValueError, r"^known_modes: mode 1 is given twice"),
])
def test_bad_known_modes_are_refused_by_name(known, exc, msg):
    with pytest.raises(exc, match=msg):
        AdaptiveController.for_model(CHAIN, DT, y_amp=0.25, known_modes=known)


def test_an_lms_identifier_needs_every_mode_known():
    with pytest.raises(ValueError, match=r"^known_modes: an 'lms' identifier holds the whole"):
        AdaptiveController.for_model(CHAIN, DT, y_amp=0.25, known_modes=[1], identifier="lms")


def test_a_design_on_some_modes_that_loses_the_whole_model_is_refused():
    two = modal_plant([{"omega": 2.0, "zeta": 0.02, "b": 4.0, "h": 1.0},
                       {"omega": 6.0, "zeta": 0.05, "b": 18.0, "h": 1.0}])
    with pytest.raises(ValueError, match=r"^known_modes: the compensator designed on modes "
                                         r"\[1\] does not hold the whole nominal model"):
        AdaptiveController.for_model(two, DT, y_amp=1.0, known_modes=[1])
    AdaptiveController.for_model(two, DT, y_amp=1.0)  # all modes known: fine


# -- the rules ---------------------------------------------------------------------------------

def test_design_weights_are_scaled_by_the_model_gain():
    plan = fm.plan_for_model(OSC, DT, y_amp=1.0)
    assert plan.gain == pytest.approx(1.0)  # DC gain of 4 / (s^2 + .08 s + 4)
    assert plan.design == {"rho_filter": fm.RHO_K, "rho_regulator": fm.RHO_C / plan.gain ** 2}
    big = fm.plan_for_model(modal_plant([{"omega": 2.0, "zeta": 0.02, "b": 40.0, "h": 1.0}]),
                            DT, y_amp=1.0)
    assert big.gain == pytest.approx(10.0)
    assert big.design["rho_regulator"] == pytest.approx(fm.RHO_C / 100.0)
    # a rigid body has no DC gain: the gain at half the slowest non-zero natural frequency
    d = discretize(CHAIN, DT)
    w = 0.5 * 1.0
    G = CHAIN.evaluate(1j * w)[0]  # ~ the ZOH model's response at that frequency
    assert model_gain(d.A, d.B, d.H) == pytest.approx(float(np.abs(G[0, 0])), rel=1e-3)


def test_the_controller_does_not_depend_on_the_units_of_u_and_y():
    """y in 1000 times smaller units, u in 100 times larger ones: the same loop, scaled."""
    a, b = 1000.0, 0.01

    def run(a, b):
        model = control.tf([4.0 * a / b], DEN)
        t = sample_times(1 / DT, 300.0)
        # the sigma_c goal calibrated on the command the loop runs (in its units)
        ctl = AdaptiveController.for_model(model, DT, y_amp=a, command=command_pulse(t, a, 0.25))
        plant = Plant(StateSpace.from_control(control.ss(model)), DT,
                      faults=[Fault(t=150.0, B_scale=0.5)])
        sensor = Sensor(1, noise_std=0.004 * a, rng=np.random.default_rng(1))
        rec = Simulation(plant, ctl, command_pulse(t, a, 0.25)[:, None], sensor=sensor).run()
        return rec, ctl

    r1, c1 = run(1.0, 1.0)
    r2, c2 = run(a, b)
    assert [(e["kind"], e["t"]) for e in c2.events] == [(e["kind"], e["t"]) for e in c1.events]
    assert c1.changes > 0
    np.testing.assert_allclose(r2.y / a, r1.y, rtol=1e-9, atol=1e-12)
    np.testing.assert_allclose(r2.u / b, r1.u, rtol=1e-9, atol=1e-9)


def test_identifier_scales_and_step_size_come_from_the_signal_scales():
    plan = fm.plan_for_model(OSC, DT, y_amp=0.5)
    f = plan.identifier
    np.testing.assert_array_equal(f.y_scale, [0.5])
    np.testing.assert_allclose(f.u_scale, [plan.u_ref])
    # u_ref: the control a command of amplitude y_amp asks for (limits.reference_control)
    assert plan.u_ref == pytest.approx(max(abs(plan.compensator.F[0, 0]) * 0.5, 0.5 / 1.0))
    # n_w = 2 numerator weights (the denominator held)
    assert plan.mu == pytest.approx(fm.MU / 2)
    np.testing.assert_allclose(f.mu_beta, plan.mu)
    assert fm.plan_for_model(OSC, DT, y_amp=0.5, mu=0.01).mu == 0.01
    inc = fm.plan_for_model(CHAIN, DT, y_amp=0.25, known_modes=[1])
    assert inc.mu == pytest.approx(fm.MU / (2 + 4))  # p + (n_known + p) m weights


def test_the_supervisor_runs_on_the_slowest_modes_time_scale():
    plan = fm.plan_for_model(OSC, DT, y_amp=1.0)
    T = 2 * np.pi / 2.0
    sup = plan.supervisor
    assert plan.time_scale == pytest.approx(T)
    assert sup.decision_interval_s == pytest.approx(0.8)  # T / 4, rounded to 16 samples
    assert sup.wait_s == pytest.approx(10 * T) and sup.rewait_s == pytest.approx(5 * T)
    assert sup.convergence_window_s == pytest.approx(2 * T)
    assert sup.t_div_s == pytest.approx(2 * T)
    assert sup.protect and sup.max_changes == 1000
    assert plan.merit_normalization == "2y_amp"
    # every pole at s = 0: 100 samples
    rigid = fm.plan_for_model(StateSpace([[0.0, 1.0], [0.0, 0.0]], [[0.0], [1.0]],
                                         [[1.0, 0.0]]), DT, y_amp=1.0)
    assert rigid.time_scale == pytest.approx(100 * DT)


def test_limits_default_to_multiples_of_the_command_and_the_control_it_needs():
    ctl = AdaptiveController.for_model(OSC, DT, y_amp=2.0)
    plan = fm.plan_for_model(OSC, DT, y_amp=2.0)
    lim = ctl.limits
    assert lim.u_limit == pytest.approx(U_FACTOR * plan.u_ref)
    assert lim.y_limit == pytest.approx(Y_FACTOR * 2.0)
    assert lim.loss_limit == pytest.approx(LOSS_FACTOR * 2.0)
    assert np.all(np.isfinite(lim))
    given = AdaptiveController.for_model(OSC, DT, y_amp=2.0, u_limit=7.0, y_limit=3.0)
    assert given.limits[:2] == (7.0, 3.0)


def test_overrides_replace_the_derived_settings():
    ctl = AdaptiveController.for_model(OSC, DT, y_amp=1.0,
                                       supervisor={"wait_s": 5.0, "sigma_c_goal": 0.2},
                                       design={"rho_filter": 10.0, "rho_regulator": 1.0})
    assert ctl.cfg.wait_s == 5.0 and ctl.cfg.sigma_c_goal == 0.2
    assert ctl.cfg.decision_interval_s == pytest.approx(0.8)
    assert ctl.design["rho_regulator"] == 1.0 and ctl.rho == 1.0


def test_a_mimo_and_a_non_square_model():
    A = [[0.0, 1.0, 0.0, 0.0], [-4.0, -0.2, 0.0, 0.0], [0.0, 0.0, 0.0, 1.0],
         [0.0, 0.0, -9.0, -0.3]]
    mimo = StateSpace(A, [[0.0, 0.0], [1.0, 0.2], [0.0, 0.0], [0.1, 1.0]],
                      [[1.0, 0.0, 0.5, 0.0], [0.0, 0.0, 1.0, 0.0]])
    ctl = AdaptiveController.for_model(mimo, DT, y_amp=0.5)
    assert ctl.step([0.0, 0.0], [0.5, 0.5]).shape == (2,)
    tall = StateSpace(A, [[0.0], [1.0], [0.0], [1.0]], [[1.0, 0.0, 0.5, 0.0],
                                                         [0.0, 0.0, 1.0, 0.0]])
    ctl = AdaptiveController.for_model(tall, DT, y_amp=0.5)  # r > m: the pinv set point
    assert ctl.step([0.0, 0.0], [0.5, 0.5]).shape == (1,)


@pytest.mark.parametrize("tf", [([1.0], [1.0, -0.5]), ([4.0], [1.0, -0.1, 4.0]),
                                ([1.0], [1.0, 0.0, 0.0])],
                         ids=["unstable real pole", "unstable oscillator", "double integrator"])
def test_an_open_loop_unstable_model_gets_a_compensator_that_holds_it(tf):
    """The chapter V design stabilizes the discrete nominal model (eqs 6.6/6.7 loop poles)."""
    model = control.tf(*tf)
    d = discretize(StateSpace.from_control(control.ss(model)), DT)
    assert np.max(np.abs(np.linalg.eigvals(d.A))) >= 1.0
    ctl = AdaptiveController.for_model(model, DT, y_amp=1.0)
    assert np.max(np.abs(ctl.compensator.closed_loop_poles((d.A, d.B, d.H)))) < 1.0
    assert np.all(np.isfinite(ctl.limits))


def test_an_uncontrollable_unstable_mode_is_refused_by_name():
    model = StateSpace([[-1.0, 0.0], [0.0, 0.5]], [[1.0], [0.0]], [[1.0, 1.0]])
    with pytest.raises(ValueError, match=r"^design: \(Phi, Gamma\) is not stabilizable"):
        AdaptiveController.for_model(model, DT, y_amp=1.0)


def test_a_controller_for_a_model_saves_and_resumes_bit_for_bit(tmp_path):
    ctl = AdaptiveController.for_model(control.tf(NUM, DEN), DT, y_amp=1.0)
    rng = np.random.default_rng(3)
    for k in range(100):
        ctl.step([0.01 * rng.standard_normal()], [1.0 if k > 10 else 0.0])
    ctl.save_state(tmp_path / "c")
    other = AdaptiveController.load_state(tmp_path / "c")
    for _ in range(50):
        y, yc = [0.01 * rng.standard_normal()], [1.0]
        np.testing.assert_array_equal(ctl.step(y, yc), other.step(y, yc))


# -- the oscillator of the tutorial (docs/tutorials/03_controller_for_your_model.py) ------------

def oscillator_ratio(seed: int, adapt: bool = True) -> float:
    """RMS(y_com - y) over the last 25 % of the run over that of the 25 % before the failure."""
    from equivsys.scenarios import load_scenario, run_scenario, validate

    sc = load_scenario("oscillator-gain-loss")
    if not adapt:
        sc = validate(sc.data | {"supervisor": {"logic": "none"}}, "no-adaptation")
    res = run_scenario(sc, seed=seed)
    e = (res.y_com - res.y)[:, 0]
    n = e.size
    assert res.t[n // 2] == 200.0  # the failure is midway
    return float(np.sqrt(np.mean(e[3 * n // 4:] ** 2)) / np.sqrt(np.mean(e[n // 4: n // 2] ** 2)))


@pytest.mark.parametrize("seed", [1, 2, 3, 4, 5])
def test_oscillator_tracks_as_well_after_the_actuator_failure(seed):
    from equivsys.scenarios import load_scenario

    assert load_scenario("oscillator-gain-loss").data["sensor"]["noise_std"] == 0.004
    assert oscillator_ratio(seed) <= 1.5


def test_without_adaptation_the_oscillator_does_not():
    assert oscillator_ratio(1, adapt=False) > 1.5


def test_an_unknown_design_key_is_refused():
    """Found by a new user: ``design={'rho_c': 10}`` (a typo of rho_regulator) was accepted and
    ignored, while a typo in ``supervisor=`` is refused; the design keys are checked too."""
    G = control.tf([4.0], [1.0, 0.08, 4.0])
    with pytest.raises(ValueError, match=r"design: unknown keys \['rho_c'\]; expected some of "
                                         r"\['rho_filter', 'rho_regulator'"):
        AdaptiveController.for_model(G, 0.05, y_amp=1.0, design={"rho_c": 10})
    ctl = AdaptiveController.for_model(G, 0.05, y_amp=1.0, design={"rho_regulator": 10.0})
    assert ctl.design["rho_regulator"] == 10.0


def _first_action_after(ctl_events, t0):
    acts = [e["t"] for e in ctl_events
            if e["kind"] in ("update-model", "add-mode", "redesign-regulator", "rejected")]
    before = [t for t in acts if t < t0]
    after = [t for t in acts if t >= t0]
    return before, (after[0] if after else None)


def test_a_sliding_merit_window_sees_a_fault_after_a_long_good_stretch_sooner():
    """Found by a new user: sigma_c (eq 5.34) is measured since the last change, so a fault
    after a long good stretch shows slowly. With merit_window_s (opt-in; here 8 T_ref, the
    calibration command's period, 25 s) the supervisor acts on the oscillator's actuator loss
    at 200 s sooner than without, and not before it (the goal is calibrated on the same
    window)."""
    import copy

    from equivsys.scenarios import load_scenario, run_scenario, validate

    base = load_scenario("oscillator-gain-loss")
    plain = run_scenario(base, seed=1)
    d = copy.deepcopy(base.data)
    d["model"]["merit_window_s"] = 25.0
    windowed = run_scenario(validate(d, "windowed"), seed=1)
    b0, t_plain = _first_action_after(plain.events, 200.0)
    b1, t_win = _first_action_after(windowed.events, 200.0)
    assert b0 == [] and b1 == []
    assert t_plain is not None and t_win is not None and t_win < t_plain - 20.0, (t_plain,
                                                                                 t_win)


@pytest.mark.parametrize("bad", [0.0, -1.0, float("nan"), float("inf"), "25", True, 1e12])
def test_merit_window_s_is_checked(bad):
    G = control.tf([4.0], [1.0, 0.08, 4.0])
    with pytest.raises(ValueError, match=r"merit_window_s: expected a positive span"):
        AdaptiveController.for_model(G, 0.05, y_amp=1.0, merit_window_s=bad)


def test_a_controller_with_a_merit_window_checkpoints_it():
    """state_dict / from_state_dict keep the sliding window (the tracker carries it)."""
    G = control.tf([4.0], [1.0, 0.08, 4.0])
    ctl = AdaptiveController.for_model(G, 0.05, y_amp=1.0, merit_window_s=25.0)
    for k in range(300):
        ctl.step([0.01 * np.sin(0.1 * k)], [1.0 if (k // 100) % 2 else -1.0])
    back = AdaptiveController.from_state_dict(ctl.state_dict())
    assert back.merit.state_dict()["window"] == ctl.merit.state_dict()["window"] == 500
    for k in range(300, 400):
        y, c = [0.01 * np.sin(0.1 * k)], [1.0]
        np.testing.assert_array_equal(ctl.step(y, c), back.step(y, c))
