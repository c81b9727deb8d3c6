"""Section VI-B MIMO: diagnosis and IMLMS step-size calibration.

Prints the numbers quoted in docs/chapter6.md (VI-B MIMO) and pinned in
tests/reproduction/test_spacecraft_exact.py:

1. the rigid-only MIMO loop (the compensator of stage 1) on the full plant: it is unstable by
   spillover into the third mode, unlike the SISO one;
2. the input records of the model-building run: the two actuators move in the fixed ratio
   m2 : m3 (the rigid-body input direction v) in every window, so every identified block has
   its input matrix along v and every redesign keeps u along v;
3. the stage-1 equation-error least-squares cost over the incremental frequency (alpha_2 = -1,
   numerator by least squares) on the 0-50 record: it has a single minimum, at the third mode;
4. the ceiling of a loop whose inputs stay along v: the exact 2- and 3-mode designs with the input
   matrix projected on v, run 150 units;
5. a grid over the per-stage IMLMS step sizes of ``spacecraft-mimo`` without the probe, ranked
   by stability, identified frequencies within 5 % of the exact ones and the per-output
   sigma_c over 100-150 (the Table 6.1 IMLMS-3 window);
6. the known probe input (``[probe]``, the controller's doublets on one input at a time): a grid
   over amplitude, pulse length and period, the switch-off time, a re-tune of the stage step
   sizes with the probe on, the robustness of the shipped setting (+/- 20 %), and why the goal
   (below SISO) is not reached: the identified blocks' input gain orthogonal to the rigid-body
   direction, against the exact model's.

Items 1-5 are the diagnosis without the probe (the scenario with its ``[probe]`` table removed);
item 6 ships. Usage::

    python research/calibrate_mimo.py            # everything (about 30 s)
    python research/calibrate_mimo.py --no-grid  # items 1-4, the scenario with and without
                                                   # the probe, item 6 without its grids
"""

from __future__ import annotations

import copy
import itertools
import sys

import numpy as np
from _before_stage_f import before_stage_f

from equivsys.design import design_compensator
from equivsys.models import discretize
from equivsys.probe import probe_schedule, probe_value
from equivsys.scenarios import load_scenario, run_scenario
from equivsys.scenarios.build import (
    build_compensator,
    build_simulation,
    continuous_plant,
    design_model,
    initial_model,
    plant_modes,
)
from equivsys.scenarios.closed_loop import closed_loop_poles
from equivsys.scenarios.loader import validate

#: (mu_alpha stage 1, mu_beta stage 1, mu_alpha stage 2, mu_beta stage 2): grid point with both
#: modes within 5 % and the thesis's 1.04 / 2.52 rad/unit; robust to +/- 20 % on each value
CALIBRATED = (3.0, 0.0015, 7.0, 0.003)
#: the shipped probe (spacecraft-mimo.toml [probe]); item 6 ranks it best of its grid
PROBE = {"amplitude": 0.07, "shape": "doublet", "pulse_s": 1.0, "period_s": 20.0,
         "start_s": 0.0, "until_s": 95.0}
WINDOWS = ("0_50s", "50_100s", "100_150s")
LONG = {"sampling": {"duration_s": 150.0}, "merit": {"windows": [[0, 50], [50, 100], [100, 150]]}}


#: The start this calibration was made with: the rigid-body design at [design]'s rho_C = 100,
#: the probation's default |u| test and the stage step sizes calibrated here. The shipped
#: scenario has since started on a low-authority design (research/noise_sweep.py --initial,
#: docs/faults.md); every run here applies this start first, so that the numbers of
#: docs/chapter6.md stay reproducible.
CALIBRATION_START = {"compensator": {"rho_regulator": None},
                     "supervisor": {"fallback_u_ratio": None},
                     "identifier": {"mu_alpha": [3.0, 0.0, 7.0, 0.0],
                                    "mu_beta": [0.0015, 0.003]}}


def variant(name: str, overrides: dict):
    """The scenario ``name`` with ``{table: {key: value}}`` overrides (None deletes a key, a
    table given as None is removed); spacecraft-mimo with :data:`CALIBRATION_START` first."""
    # spacecraft-mimo-exact as it was calibrated with: rho_C 100 (the Table 6.1 stage F weight
    # per model size, 550 for its 3-mode design, came later)
    d = before_stage_f(name, copy.deepcopy(load_scenario(name).data))
    if name == "spacecraft-mimo":
        overrides = {**CALIBRATION_START, **{k: {**CALIBRATION_START.get(k, {}), **(v or {})}
                                             if v is not None else None
                                             for k, v in overrides.items()}}
    for table, kv in overrides.items():
        if kv is None:
            d.pop(table, None)
            continue
        for key, value in kv.items():
            if value is None:
                d.get(table, {}).pop(key, None)
            else:
                d.setdefault(table, {})[key] = value
    return validate(d, f"{name} (variant)")


def summary(result) -> dict:
    """Identified frequencies (rad/unit) and per-output sigma_c per 50-unit window."""
    dt = 1.0 / result.scenario.data["sampling"]["rate_hz"]
    r = result.y.shape[1]
    freqs = [float(np.max(np.abs(np.angle(np.array([complex(*z) for z in e["identified_poles"]])))
                     / dt)) for e in result.events if e.get("identified_poles")
             and e["kind"] == "add-mode"]
    m = result.metrics
    return {"freqs": freqs,
            "sigma_c": [m.get(f"sigma_c_{w}", float("nan")) / np.sqrt(r) for w in WINDOWS],
            "sigma_c_run": m["sigma_c_per_output"], "stable": m["closed_loop_stable"],
            "max_abs_z": m["closed_loop_max_abs_z"],
            "reinit": sum(e["kind"] == "reinit-identifier" for e in result.events)}


def rigid_only_loops() -> dict:
    """Max |z| (and its frequency) of the rigid-only compensators on the full plant."""
    out = {}
    for name, over in (("spacecraft-exact-1", {}),
                       ("spacecraft-mimo-exact", {"compensator": {"model_modes": [1]},
                                                  "design": {"setpoint": "pinv-always"}})):
        sc = variant(name, over)
        dt = 1.0 / sc.data["sampling"]["rate_hz"]
        d = discretize(continuous_plant(sc), dt)
        p = closed_loop_poles(d.A, d.B, d.H, build_compensator(sc))
        z = p[np.argmax(np.abs(p))]
        out[name] = (float(abs(z)), float(abs(np.angle(z)) / dt),
                     float(dt / np.log(abs(z))) if abs(z) > 1 else float("inf"))
    return out


def input_collinearity(result) -> list:
    """Per 50-unit window: correlation of u1, u2, their singular values and the ratio u1/u2."""
    U = np.asarray(result.u)
    out = []
    for k in range(0, U.shape[0], 1000):
        u = U[k:k + 1000]
        s = np.linalg.svd(u, compute_uv=False)
        big = np.abs(u[:, 1]) > 1e-6
        out.append((float(np.corrcoef(u.T)[0, 1]), s.tolist(),
                    float(np.median(u[big, 0] / u[big, 1]))))
    return out


def stage1_cost_profile(result, omegas) -> np.ndarray:
    """Equation-error LS cost of stage 1 (rigid body known, alpha_2 = -1) over the frequency."""
    dt = 1.0 / result.scenario.data["sampling"]["rate_hz"]
    Y, U = np.asarray(result.y)[:1000], np.asarray(result.u)[:1000]
    W = Y.copy()
    W[1:] -= 2 * Y[:-1]
    W[2:] += Y[:-2]                      # prefiltered by the known (z - 1)^2
    Phi = np.column_stack([U[4 - i:U.shape[0] - i, j] for j in range(U.shape[1])
                           for i in range(1, 5)])
    J = []
    for om in omegas:
        a1 = 2 * np.cos(om * dt)
        tot = 0.0
        for lo in range(Y.shape[1]):
            z = W[4:, lo] - a1 * W[3:-1, lo] + W[2:-2, lo]
            th = np.linalg.lstsq(Phi, z, rcond=None)[0]
            tot += float(np.sum((z - Phi @ th) ** 2))
        J.append(tot)
    return np.array(J)


def ceiling() -> dict:
    """Exact 2- and 3-mode MIMO designs, full input matrix and projected on v (150 units)."""
    out = {}
    v = np.asarray(plant_modes(load_scenario("spacecraft-mimo"))[0]["b"], float)
    v /= np.linalg.norm(v)
    for modes in ([1, 2], [1, 2, 3]):
        mdl = design_model(variant("spacecraft-mimo-exact",
                                   {"compensator": {"model_modes": modes}}))
        for tag, P in (("full", np.eye(2)), ("along v", np.outer(v, v))):
            c = design_compensator(np.array(mdl.A), np.array(mdl.B) @ P, np.array(mdl.H), 1000.0,
                                   100.0, setpoint="pinv-always")
            sc = variant("spacecraft-mimo-exact", {
                **LONG, "compensator": {"model_modes": modes, "source": "published",
                                        "K": np.asarray(c.K).tolist(),
                                        "C": np.asarray(c.C).tolist(),
                                        "F": np.asarray(c.F).tolist()}})
            out[(len(modes), tag)] = summary(run_scenario(sc))
    return out


def grid():
    """Per-stage step sizes of spacecraft-mimo, ranked (stable, freqs within 5 %, sigma_c)."""
    rows = []
    for a1, b1, a2, b2 in itertools.product((1.0, 2.0, 3.0), (0.001, 0.0015),
                                            (3.0, 5.0, 7.0), (0.002, 0.003, 0.005)):
        s = summary(run_scenario(variant("spacecraft-mimo", {"probe": None, "identifier": {
            "mu_alpha": [a1, 0.0, a2, 0.0], "mu_beta": [b1, b2]}})))
        rows.append((rank(s), (a1, b1, a2, b2), s))
    rows.sort(key=lambda r: r[0])
    return rows


def modes_ok(s: dict) -> bool:
    """Both identified modes within 5 % of 1.0 and 2.52 rad/unit."""
    return (len(s["freqs"]) == 2 and abs(s["freqs"][0] - 1.0) < 0.05
            and abs(s["freqs"][1] / 2.52 - 1) < 0.05)


def rank(s: dict) -> tuple:
    """Sort key: stable first, then both modes within 5 %, then sigma_c over 100-150."""
    return (not s["stable"], not modes_ok(s), s["sigma_c"][2])


def with_probe(probe: dict, identifier: dict | None = None):
    """spacecraft-mimo with ``[probe]`` replaced by ``probe`` (and identifier overrides)."""
    sc = variant("spacecraft-mimo", {"probe": None, "identifier": identifier or {}})
    d = copy.deepcopy(sc.data)
    d["probe"] = dict(probe)
    return validate(d, "spacecraft-mimo (probe variant)")


def probe_grid():
    """Amplitude x pulse length x period of the doublet probe (until 95 s, shipped steps)."""
    rows = []
    for a, w, per in itertools.product((0.02, 0.03, 0.05, 0.07, 0.1, 0.15), (0.5, 1.0, 1.5),
                                       (5.0, 10.0, 20.0)):
        if per < 2 * w:
            continue
        p = dict(PROBE, amplitude=a, pulse_s=w, period_s=per)
        rows.append((rank(s := summary(run_scenario(with_probe(p)))), (a, w, per), s))
    rows.sort(key=lambda r: r[0])
    return rows


def probe_step_grid():
    """The stage step sizes re-tuned with the shipped probe on (scale factors on CALIBRATED)."""
    rows = []
    a1, b1, a2, b2 = CALIBRATED
    for fa, fb1, fb2 in itertools.product((0.7, 1.0, 1.4), (0.5, 1.0, 2.0), (0.5, 1.0, 2.0)):
        idf = {"mu_alpha": [fa * a1, 0.0, fa * a2, 0.0], "mu_beta": [fb1 * b1, fb2 * b2]}
        s = summary(run_scenario(with_probe(PROBE, idf)))
        rows.append((rank(s), (fa, fb1, fb2), s))
    rows.sort(key=lambda r: r[0])
    return rows


def orthogonal_gain(model, v) -> list:
    """Per flexible block: |M1 w| / |M1 v| of its first Markov parameter M1 = H Gamma, w the
    input direction orthogonal to the rigid-body one v (0 when the block sees u along v only)."""
    w = np.array([v[1], -v[0]])
    out = []
    for b in model.blocks[1:]:
        M1 = np.asarray(b.H) @ np.asarray(b.Gamma)
        out.append(float(np.linalg.norm(M1 @ w) / np.linalg.norm(M1 @ v)))
    return out


def fmt(s: dict) -> str:
    f = ", ".join(f"{v:.3f}" for v in s["freqs"])
    sc = " / ".join(f"{v:.3f}" for v in s["sigma_c"])
    return (f"modes [{f}] rad/unit; sigma_c per output {sc} (0-50 / 50-100 / 100-150), "
            f"whole run {s['sigma_c_run']:.3f}; final loop max|z| {s['max_abs_z']:.5f}"
            f"{'' if s['stable'] else ' UNSTABLE'}; reinit {s['reinit']}")


def main(argv) -> None:
    print("1. rigid-only compensator on the full plant: max|z|, its frequency, e-folding time")
    for k, (z, w, tau) in rigid_only_loops().items():
        print(f"   {k:24s} |z| = {z:.5f} at {w:.3f} rad/unit, e-folding {tau:.1f} units")
    shipped = run_scenario(variant("spacecraft-mimo", {"probe": None}))
    probed = run_scenario(variant("spacecraft-mimo", {}))
    print("2. inputs of spacecraft-mimo without the probe per 50-unit window: corr(u1, u2), "
          "singular values, u1/u2")
    m = plant_modes(load_scenario("spacecraft-mimo"))
    print(f"   rigid-body input direction b = {np.round(m[0]['b'], 4).tolist()}, "
          f"b1/b2 = {m[0]['b'][0] / m[0]['b'][1]:.4f}")
    for i, (c, s, q) in enumerate(input_collinearity(shipped)):
        print(f"   {50 * i:3d}-{50 * i + 50:3d}: corr {c:.6f}, sv {s[0]:.3g} / {s[1]:.2g}, "
              f"u1/u2 {q:.4f}")
    om = np.linspace(0.6, 3.0, 49)
    print("3. stage-1 equation-error LS cost (0-50 record), argmin over 0.6-3.0 rad/unit:")
    siso = run_scenario(load_scenario("spacecraft-model-building"))
    for tag, res in (("SISO", siso), ("MIMO", shipped)):
        J = stage1_cost_profile(res, om)
        print(f"   {tag}: argmin {om[np.argmin(J)]:.2f} rad/unit; J(1.0)/J_min "
              f"{np.interp(1.0, om, J) / J.min():.1f}")
    print("4. ceiling (exact models, 150 units; sigma_c per output):")
    for (k, tag), s in ceiling().items():
        sc = " / ".join(f"{v:.3f}" for v in s["sigma_c"])
        print(f"   exact {k} modes, input {tag:7s}: {sc}, max|z| {s['max_abs_z']:.5f}")
    e3 = run_scenario(load_scenario("spacecraft-exact-3")).metrics["sigma_c"]
    print(f"   SISO exact-3: {e3:.3f}; SISO IMLMS-3 (100-150): "
          f"{siso.metrics['sigma_c_100_150s']:.3f}")
    print("5. spacecraft-mimo without the probe:", fmt(summary(shipped)))
    a1, b1, a2, b2 = CALIBRATED
    cal = variant("spacecraft-mimo", {"probe": None, "identifier": {
        "mu_alpha": [a1, 0.0, a2, 0.0], "mu_beta": [b1, b2]}})
    print(f"   calibrated {CALIBRATED}:", fmt(summary(run_scenario(cal))))
    if "--no-grid" not in argv:
        print("   grid (mu_alpha, mu_beta of stage 1, mu_alpha, mu_beta of stage 2), best 10:")
        for _, p, s in grid()[:10]:
            print(f"   {p}: {fmt(s)}")
    probe_section(argv, probed, shipped, e3, siso.metrics["sigma_c_100_150s"])


def probe_section(argv, probed, plain, siso_exact, siso_imlms) -> None:
    """Item 6: the known probe input."""
    print(f"6. known probe input, as shipped {PROBE}:")
    print("   ", fmt(summary(probed)))
    print("   events:", [(e["t"], e["kind"]) for e in probed.events])
    exact = run_scenario(load_scenario("spacecraft-mimo-exact")).metrics["sigma_c_per_output"]
    print(f"   MIMO exact {exact:.3f} < IMLMS-built (100-150) "
          f"{summary(probed)['sigma_c'][2]:.3f}; SISO exact-3 {siso_exact:.3f}, "
          f"IMLMS-3 {siso_imlms:.3f}")
    U = np.asarray(probed.u)
    for k in range(0, U.shape[0], 1000):
        s = np.linalg.svd(U[k:k + 1000], compute_uv=False)
        print(f"   inputs {k // 20:3d}-{k // 20 + 50:3d}: corr(u1, u2) "
              f"{np.corrcoef(U[k:k + 1000].T)[0, 1]:.4f}, sv {s[0]:.3g} / {s[1]:.3g}")
    v = np.asarray(plant_modes(load_scenario("spacecraft-mimo"))[0]["b"], float)
    v /= np.linalg.norm(v)
    w = np.array([v[1], -v[0]])
    pr = np.zeros_like(U)
    sch = probe_schedule(PROBE, 2, 0.05)
    for k in range(U.shape[0]):
        pk = probe_value(sch, k)
        if pk is not None:
            pr[k] = pk
    act = slice(0, sch["until_k"])
    uc = U[act] - pr[act]
    pw, pv = np.mean((pr[act] @ w) ** 2), np.mean((uc @ v) ** 2)
    print(f"   0-{PROBE['until_s']:g} s: RMS of the probe along w {np.sqrt(pw):.4f}, of the "
          f"compensator's u along v {np.sqrt(pv):.3f} (power ratio {pw / pv:.2e})")
    ex = initial_model(variant("spacecraft-mimo-exact",
                               {"compensator": {"model_modes": [1, 2, 3]}}))
    for tag, sc in (("no probe", variant("spacecraft-mimo", {"probe": None})),
                    ("probe", variant("spacecraft-mimo", {}))):
        sim = build_simulation(sc, 1)
        sim.run()
        g = orthogonal_gain(sim.controller.model, v)
        print(f"   |M1 w| / |M1 v| of the identified blocks ({tag}): "
              + ", ".join(f"{x:.3f}" for x in g))
    print("   exact blocks (modes 2, 3): "
          + ", ".join(f"{x:.3f}" for x in orthogonal_gain(ex, v)))
    mub = CALIBRATED[1]
    print(f"   LMS time constant of the numerator along w, 1 / (2 mu_beta P_w) (stage 1, "
          f"mu_beta = {mub}): {1.0 / (2 * mub * pw) * 0.05:.0f} units; P_w for 50 units: "
          f"{1.0 / (2 * mub * 1000):.2f} (probe RMS along w {np.sqrt(1.0 / (2 * mub * 1000)):.2f})")
    print("   large probes (doublets of 1 s, period 2 s = back to back, or 20 s):")
    for a, per in itertools.product((0.2, 0.3, 0.5), (2.0, 20.0)):
        s = summary(run_scenario(with_probe(dict(PROBE, amplitude=a, period_s=per))))
        print(f"   amplitude {a}, period {per:g}: {fmt(s)}")
    if "--no-grid" in argv:
        return
    print("   grid (amplitude, pulse_s, period_s; until 95 s, shipped step sizes), best 10:")
    for _, p, s in probe_grid()[:10]:
        print(f"   {p}: {fmt(s)}")
    print("   switch-off time until_s:")
    for until in (85.0, 90.0, 95.0, 100.0):
        s = summary(run_scenario(with_probe(dict(PROBE, until_s=until))))
        print(f"   {until:5.1f}: {fmt(s)}")
    print("   stage step sizes re-tuned with the probe (factor on mu_alpha both stages, mu_beta "
          "stage 1, mu_beta stage 2), best 5:")
    for _, p, s in probe_step_grid()[:5]:
        print(f"   {p}: {fmt(s)}")
    print("   robustness of the shipped probe, +/- 20 % on amplitude and period:")
    for fa, fp in itertools.product((0.8, 1.0, 1.2), (0.8, 1.0, 1.2)):
        p = dict(PROBE, amplitude=fa * PROBE["amplitude"], period_s=fp * PROBE["period_s"])
        s = summary(run_scenario(with_probe(p)))
        print(f"   x{fa:.1f} amplitude, x{fp:.1f} period: {fmt(s)}")
    print("   without the probe, as item 5:", fmt(summary(plain)))


if __name__ == "__main__":
    main(sys.argv[1:])
