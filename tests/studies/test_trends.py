"""Asserted chapter III trends on the quick grids (sections III-A-2, III-A-4; Figs III-5..III-13).

Each test re-derives its criterion from the rows (not only the study's own verdict) under the
setup named with each finding.
"""

import math

import pytest

from equivsys.studies import get_study, run_study


@pytest.fixture(scope="module")
def quick():
    cache = {}

    def get(name):
        if name not in cache:
            cache[name] = run_study(name, quick=True, workers=1)
        return cache[name]

    return get


def curve(res, x, y, **where):
    return sorted((r[x], r[y]) for r in res.rows if all(r[k] == v for k, v in where.items()))


def test_step_size_diverges_near_08_and_error_falls_below(quick):
    res = quick("step-size")
    div = curve(res, "mu", "diverged", variant="eq-unit")
    first = min(mu for mu, d in div if d)
    assert 0.5 <= first <= 1.2
    assert all(d for mu, d in div if mu >= first)
    assert all(not d for mu, d in div if mu < first)
    below = [(mu, e) for mu, e in curve(res, "mu", "ep", variant="eq-unit") if mu < first / 2]
    assert len(below) >= 5
    for (_, e0), (_, e1) in zip(below, below[1:], strict=False):
        assert e1 <= e0 + 0.01
    assert below[0][1] - below[-1][1] > 1.0
    assert [f["holds"] for f in res.findings if f["kind"] == "asserted"] == [True, True]


def test_frequency_minimum_near_half_rad_per_s(quick):
    res = quick("frequency")
    pts = dict(curve(res, "omega", "ep", variant="out-unit"))
    best = min(pts, key=pts.get)
    assert 0.35 <= best <= 0.7
    assert pts[1.0] > 5 * pts[best] and pts[0.1] > 5 * pts[best]
    assert res.findings[0]["kind"] == "asserted" and res.findings[0]["holds"] is True


def test_plant_a_error_grows_beyond_minus_1_5_all_variants(quick):
    res = quick("plant-a")
    variants = {r["variant"] for r in res.rows}
    assert variants == {"eq-raw", "eq-unit", "out-raw", "out-unit"}
    for v in variants:
        e = dict(curve(res, "a", "ep", variant=v))
        assert e[-1.0] < e[-1.5] < e[-2.0], v
        assert e[-2.0] >= 2 * e[-1.0] and e[-2.0] >= 5.0, v


def test_plant_b_output_error_varies_little(quick):
    res = quick("plant-b")
    for v in ("out-unit", "out-raw"):
        es = [e for b, e in curve(res, "b", "ep", variant=v) if 1.0 <= b <= 4.0]
        assert len(es) == 4 and max(es) <= 2.5, v


def test_phase_gain_phase_within_15_deg_to_20_rad_s(quick):
    res = quick("phase-gain")
    assert res.study.sweep.base["mu"] == 0.05 and res.study.sweep.base["hold"] == "sampled"
    pts = [(o, p) for o, p in curve(res, "omega", "phase_deg") if o <= 20.0]
    assert max(o for o, _ in pts) == 20.0
    assert all(math.isfinite(p) and abs(p) <= 15.0 for _, p in pts)


def test_promoted_amplitude_and_sample_rate(quick):
    amp = quick("amplitude")
    d = dict(curve(amp, "u_amp", "diverged", variant="eq-raw"))
    assert not any(d[a] for a in d if a <= 3.0) and d[6.0] == 1
    e = dict(curve(amp, "u_amp", "ep", variant="eq-raw"))
    assert e[0.25] > 5 * min(v for v in e.values() if math.isfinite(v))
    fs = dict(curve(quick("sample-rate"), "rate_hz", "ep", variant="eq-raw"))
    assert fs[2.0] == max(fs.values())                     # too slow: the worst
    mid = [fs[f] for f in (5.0, 10.0, 15.0, 20.0)]
    assert mid[1] > mid[0] and mid[2] < mid[1]             # irregular between 5 and 30 Hz
    assert min(fs[20.0], fs[40.0]) < fs[80.0] < fs[2.0]    # too fast: a mild loss


@pytest.mark.parametrize("name", ["damping", "unmodelled-mode", "phase-margin", "n-parameters"])
def test_reported_studies_show_ours_beside_the_thesis(quick, name):
    res = quick(name)
    assert "reported" in {f["kind"] for f in res.findings}
    if name != "unmodelled-mode":
        assert {f["kind"] for f in res.findings} == {"reported"}
    text = res.table_text
    assert "[reported] thesis:" in text and "ours:" in text and "base setup:" in text
    for key in ("mu", "regressor", "normalization"):
        if key in res.study.sweep.base:
            assert f"{key:14s} = {res.study.sweep.base[key]}" in text


def test_every_study_states_its_base_setup():
    for name in ("step-size", "amplitude", "frequency", "sample-rate", "plant-a", "plant-b",
                 "damping", "unmodelled-mode", "n-parameters"):
        base = get_study(name).sweep.base
        for key in ("regressor", "normalization", "mu", "duration_s", "rate_hz", "u_amp"):
            assert key in base, (name, key)
        assert ("alpha0" in base) or ("init_error" in base) or ("prior_scale" in base), name


def _rows(curve_pts, variant="eq-raw-zero"):
    return [{"variant": variant, "u_amp": x, "ep": y} for x, y in curve_pts]


def test_amplitude_double_minimum_needs_two_visible_wells():
    """Fig III-6: a "double minimum" is two wells of e_p; ripples of 1e-3 % (invisible on the
    figure's 0-5 % axis) are not one. The old check counted any two local minima."""
    from equivsys.studies.builtin import WELL_DEPTH, _check_amp_double

    ripples = _rows([(0.25, 3.0), (0.5, 0.5), (1.0, 0.003), (1.5, 0.01), (2.0, 0.002),
                     (2.5, 0.03), (3.0, 0.001), (3.5, 0.5), (4.0, 3.0)])
    assert _check_amp_double(ripples)[1] is False
    wells = _rows([(0.25, 3.0), (0.5, 0.5), (1.0, 0.2), (1.5, 0.2 + 4 * WELL_DEPTH),
                   (2.0, 0.1), (2.5, 1.0), (3.0, 3.0)])
    assert _check_amp_double(wells)[1] is True
    shallow = _rows([(0.25, 3.0), (1.0, 0.2), (1.5, 0.2 + WELL_DEPTH / 2), (2.0, 0.1),
                     (3.0, 3.0)])
    assert _check_amp_double(shallow)[1] is False


def test_amplitude_double_minimum_then_divergence_from_zero_start(quick):
    """Fig III-6: started from alpha(0) = beta(0) = 0, e_p over u_amp has two wells (each
    rising >= .1 % on both sides) and then diverges; the study's computed verdict and
    docs/studies.md say the same. Re-derived from the rows."""
    res = quick("amplitude")
    e = curve(res, "u_amp", "ep", variant="eq-raw-zero")
    fin = [(a, v) for a, v in e if math.isfinite(v)]
    mins = [fin[i] for i in range(1, len(fin) - 1)
            if fin[i][1] < fin[i - 1][1] and fin[i][1] <= fin[i + 1][1]]
    assert len(mins) == 2
    (a1, e1), (a2, e2) = mins
    between = max(v for a, v in fin if a1 < a < a2)
    assert between - max(e1, e2) >= 0.1 and fin[0][1] - e1 >= 0.1
    assert max(v for a, v in fin if a > a2) - e2 >= 0.1
    d = dict(curve(res, "u_amp", "diverged", variant="eq-raw-zero"))
    assert d[6.0] == 1 and not any(d[a] for a in d if a <= a2)
    (f,) = [f for f in res.findings if "double minimum" in f["thesis"]]
    assert f["kind"] == "asserted" and f["holds"] is True
    from pathlib import Path

    doc = (Path(__file__).parents[2] / "docs" / "studies.md").read_text()
    row = next(line for line in doc.splitlines() if line.startswith("| amplitude | double"))
    assert "eq-raw-zero" in row and "not reproduced" not in row


def test_unmodelled_mode_error_small_and_falling_beyond_omega2_2(quick):
    """Fig III-16 (section III-C): started at mode 1's coefficients, the denominator e_p of the
    second-order LMS on the two-mode plant stays within the figure's 0-4 % axis and falls (never
    rises) as omega_2 grows past 2 rad/s, for every h' run. Re-derived from the rows."""
    res = quick("unmodelled-mode")
    assert res.study.sweep.base["init_error"] == 0.0 and res.study.sweep.base["mu"] == 0.008
    hbs = {r["hb2"] for r in res.rows}
    assert len(hbs) >= 2
    for hb in hbs:
        far = [e for w, e in curve(res, "omega2", "ep_den", hb2=hb) if w > 2.0]
        assert len(far) >= 3, hb
        assert all(math.isfinite(e) and e <= 4.0 for e in far), hb
        assert all(b <= a for a, b in zip(far, far[1:], strict=False)), hb
    assert res.findings[0]["kind"] == "asserted" and res.findings[0]["holds"] is True


def test_unmodelled_mode_start_error_in_slow_directions_survives_the_run():
    """Why fig III-16 needs the start at mode 1 (section III-C: mu = .008, 20 Hz, 200 s): the
    two slowest directions of the regressor covariance R = E[phi phi^T] have LMS time
    constants 1 / (2 mu lambda) longer than the run, and the LMS from truth -5 % / +5 % ends
    above the figure's 4 % at every omega_2 > 2 (the start's error, not the unmodelled mode's
    bias)."""
    import numpy as np

    from equivsys.sim.plants import simulate_open_loop
    from equivsys.sim.signals import pulsed_wave, sample_times
    from equivsys.studies.builtin import UNMODELLED_BASE
    from equivsys.studies.cases import evaluate_case
    from equivsys.systems import modal_plant

    base = dict(UNMODELLED_BASE, hb2=1.0, omega2=5.0, seed=0)
    fs, mu, dur = base["rate_hz"], base["mu"], base["duration_s"]
    t = sample_times(fs, dur)
    u = pulsed_wave(t, base["u_amp"], base["omega_in"])
    modes = [{"omega": 1.0, "zeta": 0.5, "b": 1.0, "h": 1.0},
             {"omega": 5.0, "zeta": 0.5, "b": 1.0, "h": 1.0}]
    y = simulate_open_loop(modal_plant(modes), 1.0 / fs, u)[0][:, 0]
    phi = np.stack([y[1:-1], y[:-2], u[1:-1], u[:-2]], axis=1)   # eq 2.28 regressor, n = 2
    lam = np.linalg.eigvalsh(phi.T @ phi / len(phi))
    tau_s = 1.0 / (2.0 * mu * lam) / fs
    assert tau_s[0] > dur and tau_s[1] > dur
    for w2 in (3.0, 5.0, 10.0):
        r = evaluate_case(dict(base, omega2=w2, init_error=0.05))
        assert r["ep_den"] > 4.0, w2
