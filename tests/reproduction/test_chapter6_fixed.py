"""Chapter VI plants with fixed (published) compensators (sections VI-A and VI-C).

VI-A: damping .78 at 6.68 rad/s before the actuator failure, from the closed-loop eigenvalues
and from a fit of the simulated response; after it, what the model gives (about .12; the thesis
says about .05, docs/errata.md) and the degraded tracking. VI-C cases a and d against independent
reference runs (published gains, 5-50 s windows).
"""

import copy

import numpy as np
import pytest

from equivsys.models import discretize
from equivsys.scenarios import load_scenario, run_scenario, validate
from equivsys.scenarios.build import continuous_plant
from equivsys.scenarios.closed_loop import closed_loop_poles, damping


def prony_roots(e, order):
    rows = [[e[k - i] for i in range(1, order + 1)] + [1.0] for k in range(order, len(e))]
    c = np.linalg.lstsq(np.array(rows), np.asarray(e[order:]), rcond=None)[0]
    return np.roots(np.concatenate(([1.0], -c[:order])))


@pytest.fixture(scope="module")
def heli():
    return run_scenario(load_scenario("helicopter-failure-fixed"))


def segments(rec):
    yc = rec.y_com[:, 0]
    edges = np.where(np.diff(yc) != 0)[0] + 1
    return list(zip(edges[:-1], edges[1:], strict=True))


def dominant_fit(rec, k0, k1, order):
    dt = rec.t[1] - rec.t[0]
    z = [q for q in prony_roots(rec.y[k0:k1, 0], order) if q.imag > 1e-6]
    return min((damping(q, dt) for q in z), key=lambda zw: zw[0] * zw[1])


def test_vi_a_nominal_damping_from_eigenvalues_and_fit(heli):
    sc = heli.scenario
    dt = 0.05
    d = discretize(continuous_plant(sc), dt)
    from equivsys.scenarios.build import build_compensator

    poles = closed_loop_poles(d.A, d.B, d.H, build_compensator(sc))
    pair = poles[np.argmax(np.abs(poles.imag))]
    zeta, wn = damping(pair, dt)
    assert zeta == pytest.approx(0.78, abs=0.01) and wn == pytest.approx(6.68, abs=0.02)
    for k0, k1 in segments(heli.record):
        if heli.t[k1] < 25.0:
            zf, wf = dominant_fit(heli.record, k0, k1, 2)
            assert zf == pytest.approx(0.78, abs=0.01) and wf == pytest.approx(6.68, abs=0.02)


def test_vi_a_after_failure_damping_and_degraded_tracking(heli):
    """After B halves: dominant pair zeta .117 (the thesis's 'about .05' is an
    eyeball estimate), still stable; tracking error more than doubles."""
    fits = [dominant_fit(heli.record, k0, k1, 4) for k0, k1 in segments(heli.record)
            if 26.0 < heli.t[k0] and heli.t[k1] < 100.0]
    assert fits
    for zf, wf in fits:
        assert zf == pytest.approx(0.117, abs=0.01) and wf == pytest.approx(2.08, abs=0.03)
        assert 0.03 <= zf <= 0.15
    m = heli.metrics
    assert m["sigma_c_25_75s"] > 2 * m["sigma_c_0_25s"]
    assert m["sigma_c_0_25s"] == pytest.approx(0.175, abs=0.002)  # nominal window, sigma_c / y_amp
    assert m["sigma_c_25_75s"] == pytest.approx(0.387, abs=0.002)


def test_vi_a_zoh_and_rk2_agree(heli):
    """Exact-ZOH and RK2 (10 substeps) trajectories of the helicopter scenario agree to 1e-3."""
    d = copy.deepcopy(heli.scenario.data)
    d["integration"] = {"method": "rk2", "substeps": 10}
    rk = run_scenario(validate(d, "rk2"))
    assert np.max(np.abs(rk.record.y_plant - heli.record.y_plant)) < 1e-3


@pytest.mark.parametrize(
    "name, plant_rms, sensor_rms, plant_off, sensor_off",
    [("dutch-roll-oscillation", 0.0472, 0.0305, -0.0004, -0.0005),
     ("dutch-roll-bias", 0.0482, 0.0292, -0.0404, 0.0096)],
)
def test_vi_c_cases_a_and_d(name, plant_rms, sensor_rms, plant_off, sensor_off):
    """VI-C reference runs (published gains, 5-50 s): RMS and pulse offsets."""
    m = run_scenario(load_scenario(name)).metrics
    assert m["rms_plant_error_5_50s"] == pytest.approx(plant_rms, abs=5e-4)
    assert m["rms_sensor_error_5_50s"] == pytest.approx(sensor_rms, abs=5e-4)
    assert m["offset_plant_5_50s"] == pytest.approx(plant_off, abs=5e-4)
    assert m["offset_sensor_5_50s"] == pytest.approx(sensor_off, abs=5e-4)
    if name == "dutch-roll-bias":  # case d: plant offset between -.5 s_b and -1.0 s_b
        assert -0.05 <= m["offset_plant_5_50s"] <= -0.025
        assert abs(m["offset_sensor_5_50s"]) < abs(m["offset_plant_5_50s"])
