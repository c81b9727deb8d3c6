"""Section VI-B, Table 6.1 exact columns with the calibrated setting (rho_f = 1e3; rho = 100
for the rigid-only design, 550 for the designs with flexible modes).

Acceptance: the three closed loops (compensators on the exact 1-, 2-, 3-mode models,
run on the full sixth-order plant) are stable and sigma_c falls with the number of modes.
The Table 6.1 calibration (research/recalibrate_table_6_1.py, docs/chapter6.md) divides
sigma_c by 2 y_amp: at rho = 100 the RMS values are an independent reference's .368 / .352 /
.294, halved. At the calibrated weights all three are within .03 of the thesis's .182 / .126 /
.083 (docs/chapter6.md).
"""

import copy

import numpy as np
import pytest

from equivsys.design import design_compensator
from equivsys.scenarios import load_scenario, run_scenario
from equivsys.scenarios.build import design_model, plant_modes
from equivsys.scenarios.loader import validate


@pytest.fixture(scope="module")
def runs():
    return {k: run_scenario(load_scenario(f"spacecraft-exact-{k}")) for k in (1, 2, 3)}


def test_all_three_closed_loops_stable(runs):
    for k, r in runs.items():
        assert r.metrics["closed_loop_stable"], k
        assert r.metrics["closed_loop_max_abs_z"] < 1.0


def test_sigma_c_decreases_with_modes(runs, capsys):
    s = [runs[k].metrics["sigma_c"] for k in (1, 2, 3)]
    thesis = [runs[k].scenario.data["reference"]["thesis_sigma_c"] for k in (1, 2, 3)]
    with capsys.disabled():
        print("\nTable 6.1 exact columns: equivsys", [round(v, 3) for v in s], "thesis", thesis)
    assert s[0] > s[1] > s[2]
    # calibrated setting (research/recalibrate_table_6_1.py, stage F)
    assert s == pytest.approx([0.184, 0.152, 0.110], abs=0.003)
    # at rho = 100 for every column: the independent reference's .368 / .352 / .294, halved
    at_100 = []
    for k in (2, 3):
        d = copy.deepcopy(runs[k].scenario.data)
        d["design"]["rho_regulator"] = 100.0
        at_100.append(run_scenario(validate(d, f"exact-{k} at rho 100")).metrics["sigma_c"])
    assert at_100 == pytest.approx([0.176, 0.147], abs=0.003)


def test_vi_b_mimo_exact_below_siso(runs):
    """Section VI-B MIMO: the second collocated pair adds damping; the exact-model MIMO loop
    follows better (per output) than the SISO exact-3 loop (thesis .038 vs .083; here .102 vs
    .110, sigma_c per output = RMS over both outputs / sqrt 2, / 2 y_amp)."""
    mimo = run_scenario(load_scenario("spacecraft-mimo-exact")).metrics
    assert mimo["closed_loop_stable"]
    assert mimo["sigma_c_per_output"] < runs[3].metrics["sigma_c_per_output"]


def _mimo_summary(result):
    """Identified frequencies (rad/unit) and per-output sigma_c per 50-unit window."""
    dt = 1.0 / result.scenario.data["sampling"]["rate_hz"]
    freqs = [max(abs(np.angle(complex(*z))) for z in e["identified_poles"]) / dt
             for e in result.events if e.get("identified_poles")]
    r = result.y.shape[1]
    return freqs, [result.metrics[f"sigma_c_{w}"] / np.sqrt(r)
                   for w in ("0_50s", "50_100s", "100_150s")]


def _without_probe(calibration=True):
    """spacecraft-mimo with its [probe] table removed (the diagnosis of docs/chapter6.md), by
    default at the calibration's start (:func:`_calibration_start`)."""
    d = copy.deepcopy(_calibration_start().data if calibration
                      else load_scenario("spacecraft-mimo").data)
    d.pop("probe")
    return validate(d, "spacecraft-mimo without the probe")


def _calibration_start():
    """spacecraft-mimo as research/calibrate_mimo.py runs it: the initial compensator at
    [design]'s rho_C = 100, the probation's default |u| test and the stage step sizes
    mu_alpha = [3, 0, 7, 0], mu_beta = [.0015, .003] of that calibration (docs/chapter6.md);
    the shipped scenario starts on a low-authority design instead (docs/faults.md)."""
    d = copy.deepcopy(load_scenario("spacecraft-mimo").data)
    d["compensator"].pop("rho_regulator")
    d["supervisor"].pop("fallback_u_ratio")
    d["identifier"]["mu_alpha"] = [3.0, 0.0, 7.0, 0.0]
    d["identifier"]["mu_beta"] = [0.0015, 0.003]
    return validate(d, "spacecraft-mimo at the calibration's start")


def test_vi_b_mimo_imlms_built_pinned(runs):
    """Section VI-B MIMO (thesis: exact .038 < IMLMS-built .051, both below SISO), as shipped
    (the low-authority start and its stage step sizes, docs/faults.md): the modes land within
    2 % of the thesis's 1.04 and 2.52 rad/unit, exact < IMLMS holds, "below the SISO values"
    is not reached: per-output sigma_c over 100-150 .196 (research/noise_sweep.py --initial)
    against SISO IMLMS-3 .122. At this start the probe adds little (within .01)."""
    res = run_scenario(load_scenario("spacecraft-mimo"))
    imlms = res.metrics
    exact = run_scenario(load_scenario("spacecraft-mimo-exact")).metrics
    freqs, s = _mimo_summary(res)
    assert imlms["closed_loop_stable"]
    assert exact["sigma_c_per_output"] < s[2]
    assert abs(freqs[0] / 1.04 - 1) < 0.02 and abs(freqs[1] / 2.52 - 1) < 0.02  # thesis
    assert abs(freqs[0] - 1.0) < 0.05 and abs(freqs[1] / 2.52 - 1) < 0.05  # exact 1, 2.52
    assert s[2] == pytest.approx(0.196, abs=0.005)  # thesis .051 (SISO IMLMS-3 here .122)
    assert imlms["final_loop_stable"]  # the installed loop with the true plant
    siso_imlms3 = run_scenario(load_scenario("spacecraft-model-building")).metrics[
        "sigma_c_100_150s"]
    assert s[2] > siso_imlms3 > runs[3].metrics["sigma_c_per_output"]  # not below SISO IMLMS-3
    plain = _mimo_summary(run_scenario(_without_probe(calibration=False)))
    assert abs(plain[1][2] - s[2]) < 0.01


def test_vi_b_mimo_calibration_start_pinned():
    """The calibration of docs/chapter6.md (research/calibrate_mimo.py item 6), at its own
    start (rho_C = 100 rigid-body compensator): modes 1.036 and 2.535 rad/unit (thesis 1.04,
    2.52), per-output sigma_c over 100-150 .189 with the probe and .265 without it, whole run
    .185."""
    res = run_scenario(_calibration_start())
    freqs, s = _mimo_summary(res)
    assert res.metrics["closed_loop_stable"]
    assert freqs == pytest.approx([1.036, 2.535], abs=0.005)
    assert s[2] == pytest.approx(0.189, abs=0.005)
    assert res.metrics["sigma_c_per_output"] == pytest.approx(0.185, abs=0.005)
    plain = _mimo_summary(run_scenario(_without_probe()))
    assert plain[0] == pytest.approx([1.036, 2.533], abs=0.005)
    assert plain[1][2] == pytest.approx(0.265, abs=0.01)  # the probe's gain: .265 -> .189


def test_vi_b_mimo_imlms_inputs_collinear():
    """Why the IMLMS-built MIMO loop cannot match the exact one (section VI-B MIMO): without
    the probe the rigid-only compensator drives both actuators in the ratio of the rigid-body
    input matrix (b1 / b2 = m2 / m3 = .254); the numerator updates lie along past inputs, so
    every identified block, and every redesign, keeps u along that direction for the whole
    run."""
    res = run_scenario(_without_probe())
    b = plant_modes(res.scenario)[0]["b"]
    U = np.asarray(res.u)
    for k in (0, 1000, 2000):
        s = np.linalg.svd(U[k:k + 1000], compute_uv=False)
        assert s[1] < 1e-9 * s[0]
        big = np.abs(U[k:k + 1000, 1]) > 1e-6
        assert np.median(U[k:k + 1000, 0][big] / U[k:k + 1000, 1][big]) == pytest.approx(
            b[0] / b[1], rel=1e-6)


def test_vi_b_mimo_probe_breaks_input_but_not_model_collinearity():
    """Section VI-B MIMO with the known probe (section VI-B, "pulsing of both controls"):
    the applied inputs leave the rigid-body direction v (second singular value .02 of the
    first over 0-50), but the probe's power orthogonal to v is 3e-4 of the compensator's along
    v, so the LMS numerator (eq 2.40) learns almost nothing orthogonal to v: the identified
    blocks' first Markov parameters have |M1 w| / |M1 v| < .01 (exact model: .563 and 15.2;
    research/calibrate_mimo.py item 6)."""
    from equivsys.scenarios.build import build_simulation, initial_model

    sc = _calibration_start()
    v = np.asarray(plant_modes(sc)[0]["b"], float)
    v /= np.linalg.norm(v)
    w = np.array([v[1], -v[0]])

    def ratios(model):
        out = []
        for blk in model.blocks[1:]:
            M1 = np.asarray(blk.H) @ np.asarray(blk.Gamma)
            out.append(np.linalg.norm(M1 @ w) / np.linalg.norm(M1 @ v))
        return out

    sim = build_simulation(sc, 1)
    sim.run()
    U = np.asarray(sim.record.u)
    s = np.linalg.svd(U[:1000], compute_uv=False)
    assert s[1] / s[0] == pytest.approx(0.0203, abs=0.002)
    assert max(ratios(sim.controller.model)) < 0.01
    ex = initial_model(load_scenario("spacecraft-mimo-exact"))  # modes 1, 2, 3 exact
    assert ratios(ex) == pytest.approx([0.563, 15.234], abs=0.002)


def test_vi_b_mimo_ceiling_along_rigid_direction(runs):
    """The best a loop with u along the rigid-body direction can do: the exact 3-mode MIMO
    design with its input matrix projected on that direction gives sigma_c per output .182
    (0-50) at rho_C 100 (the weight spacecraft-mimo designs with), above SISO exact-3 at the
    same weight (.147; .110 at the shipped 550; thesis .083), so no IMLMS step-size setting of
    spacecraft-mimo reaches "below the SISO values" (docs/chapter6.md)."""
    sc = load_scenario("spacecraft-mimo-exact")
    v = np.asarray(plant_modes(sc)[0]["b"], float)
    v /= np.linalg.norm(v)
    mdl = design_model(sc)
    c = design_compensator(np.array(mdl.A), np.array(mdl.B) @ np.outer(v, v), np.array(mdl.H),
                           1000.0, 100.0, setpoint="pinv-always")
    d = copy.deepcopy(sc.data)
    d["compensator"].update(source="published", K=np.asarray(c.K).tolist(),
                            C=np.asarray(c.C).tolist(), F=np.asarray(c.F).tolist())
    m = run_scenario(validate(d, "spacecraft-mimo-exact, input along v")).metrics
    assert m["closed_loop_stable"]
    d3 = copy.deepcopy(runs[3].scenario.data)
    d3["design"]["rho_regulator"] = 100.0  # like with like: spacecraft-mimo's design weight
    siso = run_scenario(validate(d3, "exact-3 at rho 100")).metrics["sigma_c_per_output"]
    assert m["sigma_c_per_output"] > siso > runs[3].metrics["sigma_c_per_output"]
    assert m["sigma_c_per_output"] == pytest.approx(0.182, abs=0.005)  # thesis exact MIMO .038
