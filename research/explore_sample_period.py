"""Table 6.1 at the sample period T = .486 (the "20 Hz in physical seconds" hypothesis).

An exploration, not a change of defaults (section VI-B's "20 Hz"; docs/chapter6.md,
"The plain-LMS columns"). With the recommended spring set the physical time unit is
w1 = 9.71 rad/s, so 20 Hz in seconds is T = 9.71 / 20 = .486 normalized units (rate_hz = 2.058
per unit). The script computes all seven Table 6.1 columns there and reprints the shipped T = .05
values (the scenario files, unchanged) for comparison.

What is changed, per scenario (deep copies of ``load_scenario(name).data``; no file is edited):

* ``[sampling] rate_hz = 1 / T``. Two time-window variants ("--windows"):
  - ``50``: the 50-unit figures are kept (each stage has only 103 samples);
  - ``1000``: each figure is 1000 samples (a stage is 1000 T = 486 units). The command
    (omega = .25 per unit, eq 6.13) is unchanged in both.
  ``duration_s``, ``[supervisor] wait_s`` and ``[merit] windows`` follow the stage length;
  the batch-LS numerator window (LMS-2) is 40 % .. 100 % of a stage (400 .. 1000 samples at
  T = .05, the shipped setting; 41 .. 103 samples in the 50-unit variant).
* IMLMS priors (spacecraft-model-building): ``alpha0 = [2 cos(.9 T), -1, 2 cos(2.3 T), -1]``
  (the same .9 / 2.3 rad/unit prior guesses as at T = .05; alpha_2 frozen at -1, eq 6.25).
* Design weights, one setting for all seven columns (the rule of docs/chapter6.md, Calibration).
  First the T = .05 setting rho_K = 1e3, rho_C = 100 is tried. At T = .486 it makes the
  rigid-body-only loop (exact-1, which is also the initial loop of the IMLMS and LMS runs) and the
  exact-2 loop unstable: the sample-and-hold delay (omega T = .49 and 1.22 rad at the flexible
  modes, against .05 / .126 at T = .05) turns the collocated spillover of the unmodelled modes
  destabilizing.
  So a small grid is searched: rho_C in {.1, 1, 3, 10, 30, 100} x rho_K in {1e-8, 1e-6,
  1e-4, 1e-2, 1, 1e3}; the setting kept is the one with the lowest sum of squared deviations of
  the three exact columns from .182 / .126 / .083 (summed over both window variants) among
  those where all three exact loops are stable (the rule of
  ``equivsys.reproduce.table_6_1.calibrate``): setting A. It has rho_K = 1e-8, a near-zero Kalman
  gain (rigid body: K = [.014, 1e-4], estimator |z| .9966, time constant ~140 units): the
  compensator runs its model almost open loop and hardly uses y, which works only because the
  simulation is noise-free and starts at rest. So the best setting with rho_K >= 1e-4 (an
  estimator that uses the measurement) is kept as well: setting B. Each setting is used for all
  seven columns (initial compensator and every redesign); the table has one column per
  (window variant, setting).
* Stability: closed-loop roots inside the unit circle AND sigma_c < 1 in every window (a loop
  whose error exceeds the whole command swing has diverged within the window, even if its final
  roots are at 1 - 1e-9, which happens with K ~ 0 and an integrating model).
* IMLMS step sizes (equation error, as shipped), searched stage by stage: stage 1 (first
  flexible mode) over mu_alpha1 in geomspace(1e-3, 10, 6) x mu_beta in geomspace(1e-4, .1, 4)
  with ``n_max = 1``; kept: the lowest sigma_c over stage 2 among stable loops whose identified
  frequency is within 5 % of 1.0 (if none, the stable one with the smallest frequency error,
  flagged). Then stage 2 over the same grid with stage 1 fixed and ``n_max = 2``: frequency
  within 5 % of 2.52, loop stable, lowest sigma_c over stage 3.
* Plain-LMS step sizes (scalar, equation error, from zero, as shipped): mu_alpha in
  geomspace(1e-3, 2, 8) x mu_beta in geomspace(1e-4, .3, 7) x numerator {adaptive, batch-LS}
  per order. Kept (the rule of research/calibrate_lms_columns.py): the lowest sigma_c among
  stable loops whose stability survives a common x.9 and x1.1 scaling of both step sizes;
  where none survives, the lowest stable one (flagged "fragile"). For LMS-2 the script reports
  whether the kept model has the thesis's negative-real z root, and the best stable setting that
  has it. The output-error regressor is left out (it was useless at T = .05).
* Diagnostic (not an admissible setting): the LMS frozen at the least-squares asymptote of the
  stage-1 record (``mu = 0``, ``alpha0/beta0 = theta_LS``), i.e. the loop a fully converged
  LMS would give (docs/chapter6.md: .237 / .168 at T = .05).
* Conditioning: the regressor covariance of ``[y(k-1..k-n), u(k-1..k-n)]`` over the first
  stage of the initial (exact-1) loop at the kept setting, its eigenvalue spread and the
  y-lag spread, against the same numbers at T = .05, and the best relative distance of an
  offline scalar-step LMS (the grid below) from the least-squares asymptote on that record.

Ordering test (as ``tests/reproduction/test_table_6_1.py::test_full_thesis_ordering``):
exact-3 < IMLMS-3 < min(exact-2, IMLMS-2), |exact-2 - IMLMS-2| <= .02,
max(exact-2, IMLMS-2) < LMS-3 < LMS-2 < exact-1.

Usage::

    .venv/bin/python research/explore_sample_period.py [--windows 50 1000]

(about 1 minute on one core with both variants; ``--windows 50`` alone about 20 s).
Not run by the tests. Edits no file.
"""

from __future__ import annotations

import argparse
import copy
import itertools
import math
import time
import warnings

import numpy as np
from _before_stage_f import before_stage_f

from equivsys.design import design_compensator
from equivsys.identify import LMS
from equivsys.models import discretize, theoretical_arma
from equivsys.reproduce.table_6_1 import THESIS_6_1, table_6_1_values
from equivsys.scenarios import load_scenario, run_scenario
from equivsys.scenarios.build import build_simulation, continuous_plant, plant_modes
from equivsys.scenarios.loader import validate
from equivsys.systems import modal_plant

T_NEW = 0.486
T_OLD = 0.05
STAGES = {"spacecraft-exact-1": 1, "spacecraft-exact-2": 1, "spacecraft-exact-3": 1,
          "spacecraft-model-building": 3, "spacecraft-lms-2": 2, "spacecraft-lms-3": 2}
DEFAULT_DESIGN = (1000.0, 100.0)  # rho_K, rho_C of the shipped scenarios
RHO_C = (0.1, 1.0, 3.0, 10.0, 30.0, 100.0)
RHO_K = (1e-8, 1e-6, 1e-4, 1e-2, 1.0, 1e3)
IM_MU_ALPHA = np.geomspace(1e-3, 10.0, 6)
IM_MU_BETA = np.geomspace(1e-4, 0.1, 4)
LMS_MU_ALPHA = np.geomspace(1e-3, 2.0, 8)
LMS_MU_BETA = np.geomspace(1e-4, 0.3, 7)
MODES = (1.0, 2.52)  # exact flexible-mode frequencies, rad/unit
COLUMNS = tuple(THESIS_6_1)
SIGMA_DIVERGED = 1.0  # sigma_c / (2 y_amp) above 1: the error exceeds the whole command swing
RHO_K_REAL = 1e-4  # below this the Kalman gain is ~0: the compensator ignores y (open loop)


def scenario_data(name: str, T: float, stage: float, design, identifier=None, adaptive=None,
                  supervisor=None) -> dict:
    """The shipped scenario at sample period T with stages of ``stage`` units."""
    d = before_stage_f(name, copy.deepcopy(load_scenario(name).data))
    n = STAGES[name]
    d["sampling"]["rate_hz"] = 1.0 / T
    d["sampling"]["duration_s"] = n * stage
    d["design"]["rho_filter"], d["design"]["rho_regulator"] = (float(v) for v in design)
    if "windows" in d.get("merit", {}):
        d["merit"]["windows"] = [[i * stage, (i + 1) * stage] for i in range(n)]
    if "supervisor" in d:
        d["supervisor"]["wait_s"] = stage
    if name == "spacecraft-model-building":
        d["identifier"]["alpha0"] = [2 * math.cos(0.9 * T), -1.0, 2 * math.cos(2.3 * T), -1.0]
    if d.get("adaptive", {}).get("numerator") == "batch-ls" or (
            adaptive or {}).get("numerator") == "batch-ls":
        N = int(round(stage / T))
        d["adaptive"]["window_min"] = max(1, int(round(0.4 * N)))
        d["adaptive"]["window_max"] = N
    for table, over in (("identifier", identifier), ("adaptive", adaptive),
                        ("supervisor", supervisor)):
        for key, value in (over or {}).items():
            if value is None:
                d[table].pop(key, None)
            else:
                d[table][key] = value
    return d


def run(data: dict, T: float) -> dict:
    """Run a modified scenario; sigma_c per stage, stability, identified roots (s plane)."""
    try:
        with warnings.catch_warnings(), np.errstate(all="ignore"):
            warnings.simplefilter("ignore")
            r = run_scenario(validate(data, data["name"] + "-explore"))
    except (ValueError, ArithmeticError, np.linalg.LinAlgError) as exc:
        return {"ok": False, "error": str(exc)[:80], "stable": False, "sigma": [], "adds": [],
                "update": [], "max_abs_z": float("inf"), "sigma_c": float("inf")}
    m = r.metrics
    sig = [m[k] for k in sorted((k for k in m if k.startswith("sigma_c_") and k.endswith("s")
                                 and k[8].isdigit()), key=lambda k: float(k[8:].split("_")[0]))]
    adds = [[complex(np.log(complex(*p)) / T) for p in e["identified_poles"]]
            for e in r.events if e["kind"] == "add-mode"]
    ups = [e for e in r.events if e["kind"] == "update-model"]
    upd = [complex(*p) for p in ups[0]["identified_poles"]] if ups else []
    # a loop counts as stable if its roots are inside the unit circle AND its error stays
    # below the command amplitude in every window (max |z| = 1 - 1e-9 is not stable in practice)
    stable = bool(m["closed_loop_stable"]) and all(np.isfinite(v) and v < SIGMA_DIVERGED
                                                   for v in (sig or [m["sigma_c"]]))
    return {"ok": True, "stable": stable, "max_abs_z": m["closed_loop_max_abs_z"],
            "sigma_c": m["sigma_c"], "sigma": sig, "adds": adds, "update": upd,
            "rejected": [e["rule"] for e in r.events if e["kind"] == "rejected"]}


def s_roots(z, T):
    return [complex(np.log(complex(p)) / T) for p in z]


def fmt_roots(roots) -> str:
    return ", ".join(f"{r.real:.3g}{r.imag:+.3g}j" for r in roots if r.imag >= 0) or "-"


def neg_real(z) -> bool:
    return any(abs(p.imag) < 1e-12 and p.real < 0 for p in z)


def _keep(cands):
    """Candidates ``(outside_5pct, sigma, freq_error, ...)``: those within 5 % and the one kept
    (lowest sigma within 5 %, else the smallest frequency error)."""
    ok = [c for c in cands if not c[0]]
    return ok, (min(ok, key=lambda c: c[1]) if ok else min(cands, key=lambda c: c[2]))


def mode_freq(add) -> float:
    return float(max(abs(r.imag) for r in add)) if add else float("nan")


def exact_columns(T, stage, design):
    out = {}
    for k in (1, 2, 3):
        r = run(scenario_data(f"spacecraft-exact-{k}", T, stage, design), T)
        out[f"exact-{k}"] = r
    return out


def design_grid(T, stages):
    """Exact columns over the design grid; the kept setting (calibrate rule)."""
    target = np.array([THESIS_6_1[f"exact-{k}"] for k in (1, 2, 3)])
    rows = []
    for rc, rk in itertools.product(RHO_C, RHO_K):
        vals, score = [], 0.0
        for stage in stages:
            ex = exact_columns(T, stage, (rk, rc))
            s = np.array([ex[f"exact-{k}"]["sigma_c"] if ex[f"exact-{k}"]["stable"]
                          else np.inf for k in (1, 2, 3)])
            vals.append(s)
            score += float(np.sum((s - target) ** 2)) if np.all(np.isfinite(s)) else np.inf
        rows.append((score, rk, rc, vals))
    rows.sort(key=lambda r: r[0])
    return rows


def search_imlms(T, stage, design):
    """Stage-by-stage IMLMS step-size search; returns (kept settings, run, notes)."""
    notes = []
    cands = []
    for ma, mb in itertools.product(IM_MU_ALPHA, IM_MU_BETA):
        r = run(scenario_data("spacecraft-model-building", T, stage, design,
                              identifier={"mu_alpha": [float(ma), 0.0, 2.0, 0.0],
                                          "mu_beta": [float(mb), 0.005]},
                              supervisor={"n_max": 1}), T)
        if r["stable"] and r["adds"] and len(r["sigma"]) > 1:
            f = mode_freq(r["adds"][0])
            cands.append((abs(f / MODES[0] - 1) > 0.05, r["sigma"][1], abs(f / MODES[0] - 1),
                          float(ma), float(mb), f))
    if not cands:
        return None, None, ["stage 1: no stable loop with an added mode in the grid"]
    ok, c1 = _keep(cands)
    notes.append(f"stage 1: {len(cands)} of {IM_MU_ALPHA.size * IM_MU_BETA.size} settings "
                 f"stable with an added mode, {len(ok)} within 5 % of 1.0; kept mu_alpha1 "
                 f"{c1[3]:.3g}, mu_beta {c1[4]:.3g}: omega {c1[5]:.3f}, sigma_c stage 2 "
                 f"{c1[1]:.3f}" + ("" if ok else " (FLAGGED: outside 5 %)"))
    cands = []
    for ma, mb in itertools.product(IM_MU_ALPHA, IM_MU_BETA):
        idf = {"mu_alpha": [c1[3], 0.0, float(ma), 0.0], "mu_beta": [c1[4], float(mb)]}
        r = run(scenario_data("spacecraft-model-building", T, stage, design, identifier=idf), T)
        if r["stable"] and len(r["adds"]) > 1 and len(r["sigma"]) > 2:
            f = mode_freq(r["adds"][1])
            cands.append((abs(f / MODES[1] - 1) > 0.05, r["sigma"][2], abs(f / MODES[1] - 1),
                          idf, r, f))
    if not cands:
        notes.append("stage 2: no stable loop with two added modes in the grid")
        idf = {"mu_alpha": [c1[3], 0.0, 2.0, 0.0], "mu_beta": [c1[4], 0.005]}
        return idf, run(scenario_data("spacecraft-model-building", T, stage, design,
                                      identifier=idf), T), notes
    ok, c2 = _keep(cands)
    notes.append(f"stage 2: {len(cands)} stable with two added modes, {len(ok)} within 5 % of "
                 f"2.52; kept mu_alpha [{', '.join(f'{v:.3g}' for v in c2[3]['mu_alpha'])}], "
                 f"mu_beta [{', '.join(f'{v:.3g}' for v in c2[3]['mu_beta'])}]: omega "
                 f"{c2[5]:.3f}" + ("" if ok else " (FLAGGED: outside 5 %)"))
    return c2[3], c2[4], notes


def search_lms(k, T, stage, design):
    """Scalar LMS step-size grid for spacecraft-lms-k; returns (kept, best-neg, counts)."""
    name = f"spacecraft-lms-{k}"

    def go(ma, mb, num):
        return run(scenario_data(name, T, stage, design,
                                 identifier={"mu_alpha": float(ma), "mu_beta": float(mb)},
                                 adaptive={"numerator": num}), T)

    rows = []
    tally = {"diverged or error": 0, "rejected at the update": 0, "roots outside": 0,
             "roots inside but sigma_c > 1": 0, "stable": 0, "negative-real z root": 0}
    for ma, mb, num in itertools.product(LMS_MU_ALPHA, LMS_MU_BETA, ("adaptive", "batch-ls")):
        r = go(ma, mb, num)
        tally["negative-real z root"] += neg_real(r["update"])
        if not r["ok"] or not r["update"]:
            tally["diverged or error"] += 1
        elif r["rejected"]:
            tally["rejected at the update"] += 1
        elif r["max_abs_z"] >= 1.0:
            tally["roots outside"] += 1
        elif not r["stable"]:
            tally["roots inside but sigma_c > 1"] += 1
        if r["stable"] and r["update"] and not r["rejected"] and len(r["sigma"]) > 1:
            tally["stable"] += 1
            rows.append((r["sigma"][1], float(ma), float(mb), num, r))
    rows.sort(key=lambda o: o[0])
    kept = None
    for s, ma, mb, num, r in rows:
        if all(go(ma * f, mb * f, num)["stable"] for f in (0.9, 1.1)):
            kept = (s, ma, mb, num, r, "robust")
            break
    if kept is None and rows:
        kept = rows[0] + ("fragile",)
    neg = next((o for o in rows if neg_real(o[4]["update"])), None)
    return kept, neg, tally, LMS_MU_ALPHA.size * LMS_MU_BETA.size * 2


def conditioning(T, stage, design):
    """Regressor conditioning over the first stage of the initial (exact-1) loop, and how close
    the best scalar-step LMS of the grid gets to the least-squares asymptote (offline)."""
    sc = validate(scenario_data("spacecraft-lms-3", T, stage, design), "explore-record")
    sim = build_simulation(sc, 1)
    N = int(round(stage / T)) + 1
    sim.run(until=N)
    Y, U = sim.record.y[:N, 0].copy(), sim.record.u[:N, 0].copy()
    truth = theoretical_arma(discretize(continuous_plant(sc), T))
    th_true = np.r_[truth.alpha, truth.beta.ravel()]
    out = {}
    for n in (4, 6):
        X = np.array([np.r_[Y[j - n:j][::-1], U[j - n:j][::-1]] for j in range(n, N)])
        R = X.T @ X / len(X)
        ev, yev = np.linalg.eigvalsh(R), np.linalg.eigvalsh(R[:n, :n])
        th = np.linalg.lstsq(X, Y[n:], rcond=None)[0]
        err = np.inf
        for ma, mb in itertools.product(LMS_MU_ALPHA, LMS_MU_BETA):
            f = LMS(n, 1, 1, 0.005, mu_alpha=float(ma), mu_beta=float(mb), dt=T)
            with np.errstate(all="ignore"), warnings.catch_warnings():
                warnings.simplefilter("ignore")
                f.run(Y, U)
                e = np.linalg.norm(np.r_[f.alpha, np.ravel(f.beta)] - th) / np.linalg.norm(th)
            if np.isfinite(e):
                err = min(err, float(e))
        ls_true = (float(np.linalg.norm(th - th_true) / np.linalg.norm(th_true))
                   if n == th_true.size // 2 else float("nan"))
        out[n] = {"spread": ev.max() / ev.min(), "y_spread": yev.max() / yev.min(),
                  "samples": N, "lms_err": err, "ls_vs_true": ls_true, "theta": th}
    return out


def identifier_columns(T, stage, design, cond) -> tuple[dict, dict]:
    """The four identified columns at one design setting: values and settings (printed)."""
    s = {}
    for k in (2, 3):  # diagnostic: the LMS frozen at the LS asymptote (a converged LMS)
        n, th = 2 * k, cond[2 * k]["theta"]
        r = run(scenario_data(f"spacecraft-lms-{k}", T, stage, design,
                              identifier={"mu_alpha": 0.0, "mu_beta": 0.0,
                                          "alpha0": th[:n].tolist(),
                                          "beta0": th[n:].reshape(n, 1, 1).tolist()},
                              adaptive={"numerator": "adaptive"}), T)
        sg = r["sigma"][1] if r["stable"] and len(r["sigma"]) > 1 else np.inf
        s[f"converged LMS-{k}"] = sg
        print(f"* diagnostic, LMS-{k} frozen at the least-squares asymptote of stage 1: sigma_c "
              f"{fmt(sg)}, max abs z {r['max_abs_z']:.5f}, negative-real z root "
              f"{neg_real(r['update'])}, roots {fmt_roots(s_roots(r['update'], T))}"
              + (f", rejected: {r['rejected'][0][:80]}" if r.get("rejected") else ""))
    ex = exact_columns(T, stage, design)
    for k in (1, 2, 3):
        r = ex[f"exact-{k}"]
        s[f"exact-{k}"] = r["sigma_c"] if r["stable"] else np.inf
    idf, r, notes = search_imlms(T, stage, design)
    for note in notes:
        print(f"* IMLMS {note}")
    if r is not None and r["stable"] and len(r["sigma"]) > 2:
        s["IMLMS-2"], s["IMLMS-3"] = r["sigma"][1], r["sigma"][2]
        print(f"* IMLMS kept run: sigma_c per stage {' / '.join(fmt(v) for v in r['sigma'])}, "
              f"max abs z {r['max_abs_z']:.5f}, identified modes "
              + "; ".join(fmt_roots(a) for a in r["adds"]))
    else:
        s["IMLMS-2"] = s["IMLMS-3"] = np.inf
        print("* IMLMS: no stable two-stage run")
    settings = {"IMLMS": idf}
    for k in (2, 3):
        kept, neg, tally, total = search_lms(k, T, stage, design)
        print(f"* LMS-{k}: {tally['stable']} of {total} settings give a stable loop ("
              + ", ".join(f"{key} {v}" for key, v in tally.items() if key != "stable") + ")")
        if kept is None:
            s[f"LMS-{k}"] = np.inf
            settings[f"LMS-{k}"] = None
            continue
        sg, ma, mb, num, rr, tag = kept
        s[f"LMS-{k}"] = sg
        settings[f"LMS-{k}"] = f"mu_alpha {ma:.3g}, mu_beta {mb:.3g}, numerator {num} ({tag})"
        print(f"  kept ({tag}): mu_alpha {ma:.3g}, mu_beta {mb:.3g}, numerator {num}: "
              f"sigma_c {sg:.3f}, max abs z {rr['max_abs_z']:.5f}, negative-real z root "
              f"{neg_real(rr['update'])}, roots {fmt_roots(s_roots(rr['update'], T))}")
        if k == 2:
            if neg is None:
                print("  no stable setting has the negative-real z root")
            else:
                print(f"  best with the negative-real z root: mu_alpha {neg[1]:.3g}, "
                      f"mu_beta {neg[2]:.3g}, {neg[3]}: sigma_c {neg[0]:.3f}, roots "
                      f"{fmt_roots(s_roots(neg[4]['update'], T))}")
    return s, settings


def ordering(s: dict) -> tuple[bool, bool]:
    """(full thesis ordering, LMS-3 < LMS-2 < exact-1)."""
    if not all(np.isfinite(s[c]) for c in COLUMNS):
        return False, False
    full = (s["exact-3"] < s["IMLMS-3"] < min(s["exact-2"], s["IMLMS-2"])
            and abs(s["exact-2"] - s["IMLMS-2"]) <= 0.02
            and max(s["exact-2"], s["IMLMS-2"]) < s["LMS-3"] < s["LMS-2"] < s["exact-1"])
    return full, s["LMS-3"] < s["LMS-2"] < s["exact-1"]


def fmt(v) -> str:
    return "unstable" if not np.isfinite(v) else f"{v:.3f}"


def main():
    t_start = time.time()
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--windows", nargs="+", choices=("50", "1000"), default=["50", "1000"],
                    help="stage length: 50 units, and/or 1000 samples (1000 T units)")
    args = ap.parse_args()
    T = T_NEW
    stages = {w: (50.0 if w == "50" else 1000 * T) for w in args.windows}

    print(f"# Table 6.1 at T = {T} (rate_hz {1 / T:.4f} per unit) vs the shipped T = .05\n")
    old = table_6_1_values()
    s_old = {c: (old[c]["sigma_c"] if old[c]["stable"] is not False else np.inf)
             for c in COLUMNS}

    print("## 1. The T = .05 design setting (rho_K 1e3, rho_C 100) at T = .486\n")
    print("| window | exact-1 | exact-2 | exact-3 | max abs z (1 / 2 / 3) |")
    print("|---|---|---|---|---|")
    for w, st in stages.items():
        ex = exact_columns(T, st, DEFAULT_DESIGN)
        print(f"| {w} | " + " | ".join(fmt(ex[f"exact-{k}"]["sigma_c"])
                                        if ex[f"exact-{k}"]["stable"] else "unstable"
                                        for k in (1, 2, 3))
              + " | " + " / ".join(f"{ex[f'exact-{k}']['max_abs_z']:.4f}" for k in (1, 2, 3))
              + " |")
    print("\nThe exact-1 loop is also the initial loop of the IMLMS and LMS runs, so with this "
          "setting none of the identified columns exists at T = .486 either.\n")

    print("## 2. Design grid (one setting for all columns; exact columns, both windows)\n")
    rows = design_grid(T, list(stages.values()))
    print("| score | rho_K | rho_C | " + " | ".join(
        f"exact-1/2/3 ({w})" for w in stages) + " |")
    print("|---|---|---|" + "---|" * len(stages))
    for score, rk, rc, vals in rows:
        if np.isfinite(score):
            print(f"| {score:.4g} | {rk:g} | {rc:g} | " + " | ".join(
                " / ".join(fmt(v) for v in s) for s in vals) + " |")
    print(f"\n{sum(not np.isfinite(r[0]) for r in rows)} of {len(rows)} settings have an "
          "unstable exact loop (not listed).")
    finite = [r for r in rows if np.isfinite(r[0])]
    if not finite:
        print("\nNo setting keeps all three exact loops stable; stopping.")
        return
    designs = {"A": (finite[0][1], finite[0][2])}
    real = [r for r in finite if r[1] >= RHO_K_REAL]
    if real and (real[0][1], real[0][2]) != designs["A"]:
        designs["B"] = (real[0][1], real[0][2])
    print("\nKept (zero control would give sigma_c = RMS(y_com) / (2 y_amp) = .354):")
    print(f"* setting A, best score: rho_K {designs['A'][0]:g}, rho_C {designs['A'][1]:g}")
    if "B" in designs:
        print(f"* setting B, best score with rho_K >= {RHO_K_REAL:g} (a Kalman gain that uses "
              f"y): rho_K {designs['B'][0]:g}, rho_C {designs['B'][1]:g}")
    for lab, (rk, rc) in designs.items():
        sc = load_scenario("spacecraft-exact-1")
        dm = discretize(modal_plant(plant_modes(sc)[:1]), T)
        comp = design_compensator(dm.A, dm.B, dm.H, rk, rc)
        print(f"  {lab}: rigid-body compensator K = {np.round(comp.K.ravel(), 5).tolist()}, "
              f"estimator |z| {np.round(np.abs(comp.estimator_poles()), 5).tolist()}")

    print("\n## 3. Conditioning of the LMS regressor over the first stage of the initial loop\n")
    print("(LMS error: best relative distance from the least-squares asymptote over the scalar "
          "LMS grid, offline on the same record; LS vs true: the order-6 LS fit against the true "
          "ARMA model of the plant)\n")
    print("| T, window, design | n | samples | spread of R | y-lag spread | LMS error | "
          "LS vs true |")
    print("|---|---|---|---|---|---|---|")
    cases = [(T_OLD, 50.0, DEFAULT_DESIGN, ".05, 50, shipped")]
    cases += [(T, st, d, f"{T}, {w}, {lab}") for w, st in stages.items()
              for lab, d in designs.items()]
    conds = {}
    for TT, st, d, label in cases:
        c = conditioning(TT, st, d)
        conds[label] = c
        for n in (4, 6):
            print(f"| {label} | {n} | {c[n]['samples']} | {c[n]['spread']:.2g} | "
                  f"{c[n]['y_spread']:.2g} | {c[n]['lms_err']:.3f} | {c[n]['ls_vs_true']:.2g} |")

    results, settings = {}, {}
    for w, st in stages.items():
        for lab, d in designs.items():
            key = f"{w}{lab}"
            print(f"\n## 4 ({w}, {lab}). Identifier searches, window {w} ({int(round(st / T))} "
                  f"samples per stage), design {lab} (rho_K {d[0]:g}, rho_C {d[1]:g})\n")
            results[key], settings[key] = identifier_columns(T, st, d,
                                                             conds[f"{T}, {w}, {lab}"])

    print("\n## 5. Table 6.1: thesis, T = .05 (shipped scenarios), T = .486\n")
    keys = list(results)
    head = " | ".join(f"T = .486, {k[:-1]}-{'unit' if k[:-1] == '50' else 'sample'} stages, "
                      f"design {k[-1]}" for k in keys)
    print(f"| column | thesis | T = .05 (shipped) | {head} |")
    print("|---|---|---|" + "---|" * len(keys))
    for c in COLUMNS:
        print(f"| {c} | {THESIS_6_1[c]:.3f} | {fmt(s_old[c])} | "
              + " | ".join(fmt(results[k][c]) for k in keys) + " |")
    o_old = ordering(s_old)
    o_new = {k: ordering(results[k]) for k in keys}
    yn = {True: "yes", False: "no"}
    print("| full thesis ordering holds | yes | " + yn[o_old[0]] + " | "
          + " | ".join(yn[o_new[k][0]] for k in keys) + " |")
    print("| LMS-3 < LMS-2 < exact-1 | yes | " + yn[o_old[1]] + " | "
          + " | ".join(yn[o_new[k][1]] for k in keys) + " |")
    within = {k: sum(abs(results[k][c] - THESIS_6_1[c]) <= 0.03 for c in COLUMNS) for k in keys}
    print("| columns within .03 of the thesis | 7 | "
          f"{sum(abs(s_old[c] - THESIS_6_1[c]) <= 0.03 for c in COLUMNS)} | "
          + " | ".join(str(within[k]) for k in keys) + " |")
    for k in (2, 3):
        print(f"| diagnostic: LMS-{k} frozen at the LS asymptote | - | "
              f"{'.237' if k == 2 else '.168'} (docs/chapter6.md) | "
              + " | ".join(fmt(results[key][f"converged LMS-{k}"]) for key in keys) + " |")
    print("\n(unstable: no stable loop for that column in the search)")

    print("\n## Settings used at T = .486\n")
    print("* rate_hz 1 / .486; command y_amp .5, omega .25 per unit; sigma_c / (2 y_amp) per "
          "stage window; Qu 1")
    for lab, (rk, rc) in designs.items():
        print(f"* design {lab} (all seven columns): rho_K {rk:g}, rho_C {rc:g}")
    print(f"* IMLMS alpha0: [{2 * math.cos(0.9 * T):.6f}, -1, {2 * math.cos(2.3 * T):.6f}, -1]"
          " (2 cos(.9 T), 2 cos(2.3 T))")
    for k in keys:
        im = settings[k]["IMLMS"]
        im_s = ("-" if im is None else "mu_alpha [" + ", ".join(f"{v:.3g}" for v in
                                                                 im["mu_alpha"])
                + "], mu_beta [" + ", ".join(f"{v:.3g}" for v in im["mu_beta"]) + "]")
        print(f"* {k[:-1]}-{'unit' if k[:-1] == '50' else 'sample'} stages, design {k[-1]}: "
              f"IMLMS {im_s}; LMS-2 {settings[k].get('LMS-2') or '-'}; "
              f"LMS-3 {settings[k].get('LMS-3') or '-'}")
    print(f"\nRuntime {time.time() - t_start:.0f} s")


if __name__ == "__main__":
    main()
