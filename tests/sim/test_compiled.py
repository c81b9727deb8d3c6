"""The compiled sampled-data loop equals the per-sample Python loop bit for bit: records,
figures of merit, events and final states, for every closed-loop scenario, with noise, faults,
saturation and RK2, and when stopped at arbitrary samples. Both run the controller's own
compiled step (``AdaptiveController.step`` per sample, or the simulator's generated kernel with
the same formulas inlined)."""

import numpy as np
import pytest

from equivsys import AdaptiveController, StateSpace
from equivsys.design import design_compensator
from equivsys.models import discretize
from equivsys.scenarios import build_controller, load_scenario
from equivsys.scenarios.build import build_plant_and_sensor, build_simulation
from equivsys.scenarios.loader import builtin_scenarios
from equivsys.sim import compiled
from equivsys.sim.loop import Simulation
from equivsys.sim.plants import Fault, Plant
from equivsys.sim.sensors import Sensor

FIELDS = ("t", "y", "y_plant", "y_com", "u", "y_model", "y_lms")
CLOSED = [n for n in builtin_scenarios() if load_scenario(n).data.get("kind") == "closed-loop"]


def assert_same_record(a, b, n=None):
    for f in FIELDS:
        np.testing.assert_array_equal(getattr(a, f)[:n], getattr(b, f)[:n], err_msg=f,
                                      strict=True)
    for k in a.merit:
        np.testing.assert_array_equal(a.merit[k][:n], b.merit[k][:n], err_msg=k, strict=True)


def _strip(events):
    """The events, a NaN entry (b11 without a continuous model, fig VI-2) as the string 'nan'
    so that two equal records compare equal (NaN != NaN)."""
    return [{k: "nan" if isinstance(v, float) and v != v else v for k, v in e.items()}
            for e in events]


def run_both(make, stops=None):
    recs, sims = [], []
    for flag in (False, True):
        sim = make()
        sim.compiled = flag
        for s in stops or [None]:
            sim.run(until=s)
        recs.append(sim.record)
        sims.append(sim)
    return recs, sims


@pytest.mark.parametrize("name", CLOSED)
def test_scenario_compiled_equals_python(name):
    sc = load_scenario(name)
    seed = int(sc.data.get("seed", 0))
    (a, b), (sa, sb) = run_both(lambda: build_simulation(sc, seed))
    assert_same_record(a, b)
    np.testing.assert_array_equal(sa.plant.x, sb.plant.x, strict=True)
    ca, cb = sa.controller, sb.controller
    if isinstance(ca, AdaptiveController):
        assert _strip(ca.events) == _strip(cb.events)
        assert ca.k == cb.k and ca.skipped == cb.skipped
        np.testing.assert_array_equal(ca.compensator.xh, cb.compensator.xh, strict=True)
        np.testing.assert_array_equal(theta(ca), theta(cb), strict=True)


def theta(ctl):
    f = ctl.identifier
    return np.concatenate([np.ravel(f.alpha), np.ravel(f.beta)])


def test_compiled_path_is_taken_for_the_model_building_run(monkeypatch):
    sc = load_scenario("spacecraft-model-building")
    sim = build_simulation(sc, 1)
    assert compiled.supported(sim)
    calls, after = [], []
    orig = compiled.kernel_for

    def spy_kernel(*a, **kw):
        kern = orig(*a, **kw)

        def run(*args):
            out = kern(*args)
            calls.append(out[0] - args[0])
            return out

        return run

    ctl = sim.controller
    orig_after = ctl.after_step
    monkeypatch.setattr(ctl, "after_step", lambda *a: (after.append(a[0]), orig_after(*a))[1])
    monkeypatch.setattr(compiled, "kernel_for", spy_kernel)
    sim.run()
    # decisions every 1 s = 20 samples: the kernel runs through the quiet ones (the 1 %
    # slices of Simulation.run are 30 samples) and hands back only where an action fires
    assert sum(calls) == sim.N
    assert max(calls) == 30
    assert len(after) == len(ctl.events) > 0
    assert len(ctl.trace["t"]) == sim.N // 20


def assert_same_supervisor(ca, cb):
    """Events, decision-tick trace, monitors and timers of two controllers agree bit for bit."""
    assert _strip(ca.events) == _strip(cb.events)
    assert ca.trace.keys() == cb.trace.keys()
    for key in ca.trace:
        a, b = list(ca.trace[key]), list(cb.trace[key])
        assert len(a) == len(b), key
        if key == "theta":
            for x, y in zip(a, b, strict=True):
                np.testing.assert_array_equal(x, y, strict=True)
        else:
            np.testing.assert_array_equal(np.array(a, dtype=float), np.array(b, dtype=float),
                                          err_msg=key, strict=True)
            assert [type(v) for v in a] == [type(v) for v in b], key
    np.testing.assert_array_equal(ca._conv.rows(), cb._conv.rows(), strict=True)
    assert ca._div.above == cb._div.above
    assert (ca._t_mod, ca.changes, ca._modes_added, ca._armed, ca.k) == (
        cb._t_mod, cb.changes, cb._modes_added, cb._armed, cb.k)
    assert ca._sigma_i_prev == cb._sigma_i_prev or (ca._sigma_i_prev != ca._sigma_i_prev
                                                    and cb._sigma_i_prev != cb._sigma_i_prev)
    np.testing.assert_array_equal(theta(ca), theta(cb), strict=True)
    np.testing.assert_array_equal(ca.compensator.xh, cb.compensator.xh, strict=True)
    for x, y in zip(ca.identifier.snapshot(), cb.identifier.snapshot(), strict=True):
        np.testing.assert_array_equal(x, y, strict=True)


ADAPTIVE = [n for n in CLOSED if load_scenario(n).data.get("supervisor", {}).get("logic")]


@pytest.mark.parametrize("name", ADAPTIVE)
def test_supervisor_bookkeeping_compiled_equals_python(name):
    """The gated decision instants leave the same trace, monitors and timers as step()."""
    sc = load_scenario(name)
    seed = int(sc.data.get("seed", 0))
    (a, b), (sa, sb) = run_both(lambda: build_simulation(sc, seed))
    assert_same_record(a, b)
    assert_same_supervisor(sa.controller, sb.controller)


def _variant(name, duration=None, **supervisor):
    import copy

    from equivsys.scenarios.loader import validate

    data = copy.deepcopy(load_scenario(name).data)
    data.setdefault("supervisor", {}).update(supervisor)
    if duration is not None:
        data["sampling"]["duration_s"] = duration
        data.pop("merit", None)
    return validate(data, f"test:{name}-variant")


GATE_VARIANTS = {
    # the rate-of-change convergence test decides (restructure and model building)
    "restructure-convergence": ("helicopter-failure",
                                dict(use_convergence=True, convergence_tol=0.05,
                                     convergence_window_s=5.0, sigma_lms_conv=1e9)),
    "model-building-convergence": ("spacecraft-model-building",
                                   dict(use_convergence=True, convergence_tol=0.2,
                                        convergence_window_s=3.0)),
    # the divergence timer runs, fires and restarts the identifier
    "divergence": ("spacecraft-lms-2", dict(sigma_lms_div=1e-3, t_div_s=3.0)),
    # regulator-only redesigns, re-waits and the change limit
    "redesign-rewait": ("spacecraft-model-building",
                        dict(sigma_i_max=1e9, rewait_s=7.0, max_changes=3, g_rho=1.5)),
    # decisions at every sample, and a late start
    "every-sample": ("spacecraft-model-building",
                     dict(decision_interval_s=0.0, start_s=20.0, wait_s=30.0)),
    "batch-ls-gamma": ("helicopter-failure-batch-ls", dict(decision_interval_s=0.5)),
}


@pytest.mark.parametrize("case", sorted(GATE_VARIANTS))
def test_gate_variants_compiled_equal_python(case):
    """Every branch of the in-kernel gate: same records, events, trace and monitors."""
    name, sup = GATE_VARIANTS[case]
    sc = _variant(name, **sup)
    seed = int(sc.data.get("seed", 0))
    rng = np.random.default_rng(len(case))
    N = build_simulation(sc, seed).N
    stops = sorted(set(rng.integers(1, N, 5).tolist())) + [None]
    (a, b), (sa, sb) = run_both(lambda: build_simulation(sc, seed), stops=stops)
    assert_same_record(a, b)
    assert_same_supervisor(sa.controller, sb.controller)


def test_long_model_building_run_compiled_equals_python():
    """The stretched benchmark configuration (bench_sim._adaptive_rate), 20,000 samples."""
    sc = _variant("spacecraft-model-building", duration=1000.0)
    (a, b), (sa, sb) = run_both(lambda: build_simulation(sc, 1))
    assert a.t.size == 20_000
    assert_same_record(a, b)
    assert_same_supervisor(sa.controller, sb.controller)
    np.testing.assert_array_equal(sa.plant.x, sb.plant.x, strict=True)


def _fixed_loop(N=600, *, method="zoh", faults=(), sensor=None, noise=0.0, u_lim=None):
    A = np.array([[0.0, 1.0, 0.0], [-4.0, -0.4, 1.0], [0.0, 0.0, -2.0]])
    B = np.array([[0.0], [0.5], [1.0]])
    H = np.array([[1.0, 0.0, 0.0]])
    ss = StateSpace(A, B, H)
    d = discretize(ss, 0.05)
    comp = design_compensator(d.A, d.B, d.H, 1e3, 30.0)
    cmd = np.where((np.arange(N) // 100) % 2, 0.5, -0.5)[:, None]
    exc = 0.01 * np.sin(0.3 * np.arange(N))[:, None]

    def make():
        rng = np.random.default_rng(3)
        plant = Plant(ss, 0.05, method=method, substeps=4, faults=faults,
                      process_noise_std=noise, rng=rng if noise else None,
                      u_min=None if u_lim is None else -u_lim,
                      u_max=None if u_lim is None else u_lim)
        sen = None if sensor is None else sensor()
        comp.reset()
        from copy import deepcopy

        return Simulation(plant, deepcopy(comp), cmd, sensor=sen, excitation=exc)

    return make


@pytest.mark.parametrize("case", ["zoh", "rk2", "noise+sensor", "faults+saturation",
                                  "sensor-faults"])
def test_fixed_compensator_loop_compiled_equals_python(case):
    kw = {}
    if case == "rk2":
        kw = dict(method="rk2")
    elif case == "noise+sensor":
        kw = dict(noise=0.05, sensor=lambda: Sensor(1, bias=0.01, amplitude=0.02, omega=3.0,
                                                   noise_std=0.01,
                                                   rng=np.random.default_rng(9)))
    elif case == "faults+saturation":
        kw = dict(faults=[Fault(t=7.0, B_scale=0.5), Fault(t=12.3, u_max=0.4)], u_lim=2.0)
    elif case == "sensor-faults":
        kw = dict(sensor=lambda: Sensor(1, noise_std=0.01, rng=np.random.default_rng(4),
                                        faults=[{"kind": "spike", "t0": 5.0, "t1": 5.2,
                                                 "value": 3.0},
                                                {"kind": "bias", "t0": 25.0, "value": 0.1}]))
    (a, b), (sa, sb) = run_both(_fixed_loop(**kw))
    assert_same_record(a, b)
    np.testing.assert_array_equal(sa.controller.xh, sb.controller.xh, strict=True)
    if sa.sensor is not None and sa.sensor.rng is not None:  # the streams end in one place
        assert sa.sensor.rng.standard_normal() == sb.sensor.rng.standard_normal()


def test_stops_at_any_sample_are_bit_identical():
    """run(until=k) at arbitrary samples, compiled, equals one uninterrupted Python run."""
    sc = load_scenario("spacecraft-model-building")
    ref = build_simulation(sc, 1)
    ref.compiled = False
    ref.run()
    rng = np.random.default_rng(0)
    stops = sorted(set(rng.integers(1, ref.N, 25).tolist())) + [None]
    sim = build_simulation(sc, 1)
    for s in stops:
        sim.run(until=s)
    assert_same_record(ref.record, sim.record)
    assert _strip(ref.controller.events) == _strip(sim.controller.events)


def test_simulator_equals_step_driven_from_a_plain_loop():
    """The simulator's compiled run (stopped once at an arbitrary sample) equals the
    controller's step() driven from a plain Python loop: both run the same compiled step."""
    sc = load_scenario("spacecraft-model-building")
    seed = int(sc.data.get("seed", 0))
    N = 1200
    cmd = build_simulation(sc, seed).record.y_com[:N]
    ctl = build_controller(sc)
    plant, sensor = build_plant_and_sensor(sc, seed)
    U = np.empty((N, plant.m))
    for k in range(N):
        y = sensor.measure(plant.output(), plant.t) if sensor is not None else plant.output()
        U[k] = plant.step(plant.saturate(ctl.step(y, cmd[k])))
    ctl2 = build_controller(sc)
    plant2, sensor2 = build_plant_and_sensor(sc, seed)
    sim = Simulation(plant2, ctl2, cmd, sensor=sensor2)
    sim.run(until=437)
    rec = sim.run()
    np.testing.assert_array_equal(rec.u, U, strict=True)
    np.testing.assert_array_equal(plant2.x, plant.x, strict=True)
    assert _strip(ctl.events) == _strip(ctl2.events)


def test_controller_step_is_the_compiled_step():
    """AdaptiveController.step advances compiled_state with compiled_step: calling
    compiled_step on the state directly gives the same control and the same state."""
    sc = load_scenario("spacecraft-model-building")
    a, b = build_controller(sc), build_controller(sc)
    y, yc = np.array([0.02]), np.array([0.5])
    for _ in range(7):
        ua = a.step(y, yc)
        ub = np.empty(1)
        assert b.compiled_step(b.compiled_state, y, yc, ub) == 0
        np.testing.assert_array_equal(ua, ub, strict=True)
    assert a.k == b.k == 7
    for x, z in zip(a.identifier.snapshot(), b.identifier.snapshot(), strict=True):
        np.testing.assert_array_equal(x, z, strict=True)
    np.testing.assert_array_equal(a.compensator.xh, b.compensator.xh, strict=True)


def test_nonfinite_measurement_goes_to_the_python_path():
    """A dropout (NaN readings) is skipped exactly as step() does, in both paths."""
    sc = load_scenario("spacecraft-model-building")

    def make():
        sim = build_simulation(sc, 1)
        sim.sensor.faults.append({"kind": "dropout", "t0": 30.0, "t1": 30.5})
        return sim

    (a, b), (sa, sb) = run_both(make)
    assert_same_record(a, b)
    assert sa.controller.skipped == sb.controller.skipped > 0


def test_diverging_identifier_restart_inside_the_kernel():
    """Non-finite parameters restart the filter in the kernel as in step() (event recorded)."""
    sc = load_scenario("spacecraft-model-building")

    def make():
        sim = build_simulation(sc, 1)
        f = sim.controller.identifier
        f.compiled_state.mua[:] = 1e150  # blows up to inf within a few samples
        f.compiled_state.mub[:] = 1e150
        return sim

    (a, b), (sa, sb) = run_both(make, stops=[300])
    assert_same_record(a, b, 300)
    ev = [e for e in sa.controller.events if e["kind"] == "reinit-identifier"]
    assert ev and _strip(ev) == _strip([e for e in sb.controller.events
                                        if e["kind"] == "reinit-identifier"])


def test_fixed_loop_size_specialized_kernel_equals_generic(monkeypatch):
    """The size-specialized fixed-compensator kernel (generated from loop_chunk with the sizes
    known) is the one used for a fixed compensator with a ZOH plant, and equals the generic
    kernel (generated from the same source with run-time sizes) bit for bit."""
    used = []
    orig = compiled.kernel_for

    def spy(*a, specialize=True):
        used.append(specialize)
        return orig(*a, specialize=specialize)

    monkeypatch.setattr(compiled, "kernel_for", spy)
    kw = dict(noise=0.05, sensor=lambda: Sensor(1, bias=0.01, amplitude=0.02, omega=3.0,
                                               noise_std=0.01, rng=np.random.default_rng(9)),
              faults=[Fault(t=7.0, B_scale=0.5)], u_lim=0.8)
    make = _fixed_loop(**kw)
    gen = make()
    gen.run()
    assert used and all(used)
    monkeypatch.setattr(compiled, "MAX_ENTRIES", 0)  # force the generic kernel
    ref = make()
    ref.run()
    assert_same_record(gen.record, ref.record)
    np.testing.assert_array_equal(gen.controller.xh, ref.controller.xh, strict=True)
    src_fixed = compiled._source(*_states(make()), True)
    src_generic = compiled._source(*_states(make()), False)
    assert "for j_" not in src_fixed.split("for k in range")[1].split("for i in range")[0]
    assert "range(" in src_generic.split("for k in range")[1]


def _states(sim):
    from equivsys.sim.compiled import LoopScratch

    return (sim.plant.compiled_state, sim.sensor.compiled_state,
            sim.controller.compiled_state, sim.merit.compiled_state,
            LoopScratch.make(sim.plant.r, sim.plant.m))
