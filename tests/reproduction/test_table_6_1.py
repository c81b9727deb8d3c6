"""Table 6.1 (section VI-B) under the calibrated setting.

Setting (one for every column, kept in the scenario files): rho_C = 550 on y for every design
model with a flexible mode, 100 for the rigid-only one (exact-1 and the initial compensator of
the model-building and LMS runs), rho_K = 1e3, Qu = 1, sigma_c = RMS / (2 y_amp) over the 50
units since the last change; the model-building run without the current-model install check
(research/recalibrate_table_6_1.py, stage F). Hard assertions:
every exact and IMLMS loop stable, the rigid-only design biased, the IMLMS mode frequencies
within 5 % of 1.0 and 2.52 with real parts in [-.02, 0] (alpha_2 is frozen at -1, so the
identified roots lie on the imaginary axis), the ordering of the exact and IMLMS columns
(exact-3 < IMLMS-3 < exact-2 ~ IMLMS-2 < exact-1), the 4th-order LMS fit's spurious
negative-real z root, both plain-LMS loops stable and IMLMS-3 < LMS-3 < LMS-2 < exact-1.
Pinned: the values reached (docs/chapter6.md explains the gaps; the settings come from
research/recalibrate_table_6_1.py).
"""

import numpy as np
import pytest

from equivsys.reproduce.table_6_1 import THESIS_6_1, table_6_1_values


@pytest.fixture(scope="module")
def vals():
    return table_6_1_values()


def test_report_side_by_side(vals, capsys):
    with capsys.disabled():
        print("\nTable 6.1 column: thesis / equivsys")
        for k, th in THESIS_6_1.items():
            print(f"  {k:8s} {th:.3f} / {vals[k]['sigma_c']:.3f}")


def test_exact_and_imlms_loops_stable(vals):
    for k in ("exact-1", "exact-2", "exact-3", "IMLMS-3"):
        assert vals[k]["stable"], k
        assert vals[k]["max_abs_z"] < 1.0


def test_ordering_exact_and_imlms(vals):
    s = {k: v["sigma_c"] for k, v in vals.items()}
    assert s["exact-3"] < s["IMLMS-3"] < s["exact-2"] < s["exact-1"]
    assert s["IMLMS-2"] < s["exact-1"]
    assert abs(s["exact-2"] - s["IMLMS-2"]) <= 0.02


def test_imlms_mode_frequencies(vals):
    (r2,) = [r for r in vals["IMLMS-2"]["roots"] if r.imag > 0]
    (r3,) = [r for r in vals["IMLMS-3"]["roots"] if r.imag > 0]
    assert r2.imag == pytest.approx(1.0, rel=0.05)
    assert r3.imag == pytest.approx(2.52, rel=0.05)
    for r in (r2, r3):
        assert -0.02 <= r.real <= 1e-9


def test_rigid_only_design_biased():
    from equivsys.scenarios import load_scenario, run_scenario

    r = run_scenario(load_scenario("spacecraft-exact-1"))
    yc, y = r.record.y_com[:, 0], r.record.y[:, 0]
    pulses = yc != 0
    # the rigid-only loop lags every pulse: on the pulses the output stays short of the command
    off = np.mean((y[pulses] - yc[pulses]) * np.sign(yc[pulses]))
    assert off < -0.05 * r.scenario.data["command"]["y_amp"]


def test_lms_order_4_shows_negative_real_z_root(vals):
    # ln z / T of a negative-real z root has imaginary part pi / T
    assert any(abs(abs(r.imag) - np.pi / 0.05) < 1e-6 for r in vals["LMS-2"]["roots"])


def test_lms_loops_stable(vals):
    # Table 6.1 LMS columns: stable loops (the LMS itself has not converged at t = 50)
    for k in ("LMS-2", "LMS-3"):
        assert vals[k]["stable"], k
        assert vals[k]["max_abs_z"] < 1.0


def test_lms_columns_ordering(vals):
    # Table 6.1: IMLMS-3 < LMS-3 < LMS-2 < exact-1 (.101 < .157 < .169 < .182). Re-pinned with
    # the LMS started at the rigid-body model (research/recalibrate_table_6_1.py, stage C2);
    # from zero the columns were .388 > .246 > .184 (the old "visibly worse" assertion).
    s = {k: v["sigma_c"] for k, v in vals.items()}
    assert s["IMLMS-3"] < s["LMS-3"] < s["LMS-2"] < s["exact-1"]


def test_lms_from_zero_is_far_from_the_thesis():
    """Fails without the rigid-body start: the same steps from a zero denominator give an
    LMS-3 loop far outside .03 of the thesis (or no stable loop at all).

    The supervisor is chapter V's own (INSTALL_CHECKS_OFF), as in the scenario's noise-free
    run, which none of the added install checks changes: with them on, the current-model test
    refuses the from-zero model (its compensator's loop with the current design model has
    radius 1.00075) and the rigid-body loop stays (sigma_c .176), which says nothing about what
    the thesis's from-zero LMS-3 column would install."""
    import copy
    import warnings

    from equivsys.scenarios import load_scenario, run_scenario
    from equivsys.scenarios.loader import validate
    from equivsys.supervise.config import INSTALL_CHECKS_OFF

    data = copy.deepcopy(load_scenario("spacecraft-lms-3").data)
    assert data["identifier"]["alpha0"][:2] == [2.0, -1.0]  # the rigid body (1 - z^-1)^2
    data["identifier"].pop("alpha0")
    data["supervisor"].update(INSTALL_CHECKS_OFF)  # the thesis's supervisor (docstring)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        r = run_scenario(validate(data, "lms-3-from-zero"))
    s = r.metrics["sigma_c_50_100s"]
    assert not (r.metrics["closed_loop_stable"] and abs(s - THESIS_6_1["LMS-3"]) <= 0.03)


def test_pinned_values(vals):
    s = {k: v["sigma_c"] for k, v in vals.items()}
    assert s["exact-1"] == pytest.approx(0.184, abs=0.002)  # thesis .182: within .03
    # re-pinned (deliberate, stage F): rho_C 550 for the designs with flexible modes; at the
    # earlier rho_C 100 throughout, exact-2 / exact-3 / IMLMS-3 were .176 / .147 / .151
    assert s["exact-2"] == pytest.approx(0.152, abs=0.002)  # thesis .126: within .03
    assert s["exact-3"] == pytest.approx(0.110, abs=0.002)  # thesis .083: within .03
    assert s["IMLMS-2"] == pytest.approx(0.134, abs=0.002)  # thesis .131: within .03
    assert s["IMLMS-3"] == pytest.approx(0.122, abs=0.002)  # thesis .101: within .03
    # LMS: started at the rigid-body model, mu_alpha .05, mu_beta .008 (stage C2); from zero
    # they were .246 / .388
    assert s["LMS-2"] == pytest.approx(0.156, abs=0.002)  # thesis .169: within .03
    assert s["LMS-3"] == pytest.approx(0.148, abs=0.002)  # thesis .157: within .03


@pytest.mark.xfail(strict=True, reason="blocked (docs/chapter6.md, 'Joint recalibration'): "
                   "exact-2 .152 stays above LMS-3 .148 (every column within .03 of the "
                   "thesis, but the two LMS columns sit below the thesis's and exact-2 above)")
def test_full_thesis_ordering(vals):
    """Table 6.1: exact-3 < IMLMS-3 < exact-2 ~ IMLMS-2 < LMS-3 < LMS-2 < exact-1.
    Strict: this test fails as soon as the ordering is reached, so the marker must go then."""
    s = {k: v["sigma_c"] for k, v in vals.items()}
    assert s["exact-3"] < s["IMLMS-3"] < min(s["exact-2"], s["IMLMS-2"])
    assert abs(s["exact-2"] - s["IMLMS-2"]) <= 0.02
    assert max(s["exact-2"], s["IMLMS-2"]) < s["LMS-3"] < s["LMS-2"] < s["exact-1"]


def test_converged_order_6_lms_is_a_diagnostic_only(vals):
    """Diagnostic for the LMS-3 column: the order-6 LMS frozen at the
    least-squares fit of the 0-50 record (the point the filter converges to; here the true
    ARMA model, whose double pole at z = 1 the modal coordinates keep controllable) follows
    the command better than the scenario's unconverged LMS (which the thesis's own LMS roots
    show it to be: one root has real part +.006), close to the exact 3-mode design at the same
    weight. At rho_C = 100 it gave .168; at the calibrated 550 it gives .116. The scenario's
    1000-sample LMS gets nowhere near this point.

    The supervisor here is chapter V's own (its install checks off, INSTALL_CHECKS_OFF): the
    stability margin added to the install refuses this model (the double pole at z = 1 gives
    a design-model loop of radius 0.9996, inside 1 but not 1 - 0.001 inside), and so does the
    check against the current design model, while the thesis installs exactly this kind of
    model to fill its LMS-3 slot (section VI-B). The reproduction asks what that install gives,
    not whether the added checks would allow it."""
    import copy
    import warnings

    from equivsys.scenarios import load_scenario, run_scenario
    from equivsys.scenarios.build import build_simulation
    from equivsys.scenarios.loader import validate
    from equivsys.supervise.config import INSTALL_CHECKS_OFF

    sc = load_scenario("spacecraft-lms-3")
    sim = build_simulation(sc, 1)
    sim.run(until=1001)  # samples 0..1000 precede the decision at t = 50
    Y, U = sim.record.y[:1001, 0], sim.record.u[:1001, 0]
    n = 6
    X = np.array([np.r_[Y[k - n:k][::-1], U[k - n:k][::-1]] for k in range(n, Y.size)])
    th = np.linalg.lstsq(X, Y[n:], rcond=None)[0]
    data = copy.deepcopy(sc.data)
    data["identifier"].update(mu_alpha=0.0, mu_beta=0.0, alpha0=th[:n].tolist(),
                              beta0=th[n:].reshape(n, 1, 1).tolist())
    data["supervisor"].update(INSTALL_CHECKS_OFF)  # the thesis's supervisor (docstring)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        r = run_scenario(validate(data, "lms-3-converged"))
    assert [e["kind"] for e in r.events if e["kind"] in ("update-model", "rejected")] == [
        "update-model"]
    s = r.metrics["sigma_c_50_100s"]
    assert r.metrics["closed_loop_stable"]
    assert vals["exact-3"]["sigma_c"] < s < vals["LMS-3"]["sigma_c"]
    assert s - vals["exact-3"]["sigma_c"] < 0.01  # the true model: close to the exact 3 modes
    assert s == pytest.approx(0.116, abs=0.002)  # thesis LMS-3 .157: not this column


def test_current_model_check_refuses_even_the_exact_mode_3():
    """Why ``spacecraft-model-building`` switches the current-model install check off
    (docs/chapter6.md, stage F): the check asks the new compensator to hold the current design
    model, which lacks the mode being added. The exact 3-mode design (Table 6.1 exact-3) in
    closed loop with the exact 2-mode model has a radius above the default 1 + current_tol at
    rho_C 100 and at the calibrated 550, so the check would refuse the thesis's own second
    add even with a perfectly identified mode."""
    from equivsys.design import design_compensator
    from equivsys.design.stability import closed_loop_matrix, spectral_radius
    from equivsys.scenarios import load_scenario
    from equivsys.scenarios.build import design_model
    from equivsys.supervise.config import SupervisorConfig

    m3 = design_model(load_scenario("spacecraft-exact-3"))
    m2 = design_model(load_scenario("spacecraft-exact-2"))
    radii = []
    for rho_c in (100.0, 550.0):
        comp = design_compensator(np.array(m3.A), np.array(m3.B), np.array(m3.H), 1000.0, rho_c)
        radii.append(spectral_radius(closed_loop_matrix(
            comp.Phi, comp.Gamma, comp.H, comp.K, comp.C, Phi_plant=np.array(m2.A),
            Gamma_plant=np.array(m2.B), H_plant=np.array(m2.H))))
        own = spectral_radius(closed_loop_matrix(comp.Phi, comp.Gamma, comp.H, comp.K, comp.C))
        assert own < 1.0  # the design holds its own (3-mode) model
    print("exact 3-mode design on the exact 2-mode model, rho_C 100 / 550:", radii)
    assert min(radii) > 1.0 + SupervisorConfig().current_tol
    sup = load_scenario("spacecraft-model-building").data["supervisor"]
    assert sup["current_tol"] >= 1e9
