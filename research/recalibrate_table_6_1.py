"""Joint Table 6.1 recalibration: one design / merit / identifier setting for every column
(docs/chapter6.md, "Joint recalibration").

The thesis states neither the design weights, the sigma_c window and normalization, nor the
identifier step sizes of section VI-B. This script searches them together and scores every
setting by the sum of squared deviations from Table 6.1 (.182 / .126 / .083 exact, .131 / .101
IMLMS, .169 / .157 LMS; acceptance band +/- .03 per column). Loops must stay stable: a setting
whose record diverges or whose final loop has a pole outside the unit circle scores infinity.

Stages (coarse first, then refined; every table is printed):

A. exact columns: rho_C (geometric grid 30-3000, then a fine linear grid around the best),
   rho_K in {1e2, 1e3, 1e4}, the sigma_c window (from the change, or from 5, 10 or 25 units
   after it; 25 units is one period of the eq 6.13 pulse) and the divisor (2 y_amp, y_amp,
   RMS of y_com). Qu is checked to be redundant with rho_C (scalar input: the regulator
   depends on rho_C / Qu only).
B. the IMLMS model-building run (IMLMS-2, IMLMS-3) at the best exact settings: a grid over the
   two stages' step sizes (mu_alpha and mu_beta per stage), ranked by stability, both modes
   within 5 % of 1.0 and 2.52 rad/unit, then the squared deviation.
B2. along rho_C (100-600), where the IMLMS-built loops stop being stable: the stage-step grid at
   each rho_C, beside the exact columns there (the conflict between exact-2 and IMLMS-3).
B3. alpha_2 adapted as well (eq 6.25 freezes it) at rho_C 300 / 450 / 600.
C. the plain-LMS columns at the same settings: scalar step grid x the Appendix II
   normalizations ("consistent", "listing") x YNORM / UNORM, and the initial guesses chapter
   VI implies (from zero; the previous model, i.e. the exact rigid body, as chapter V
   prescribes for a restart).
C2. the kept LMS setting: from the rigid body at the kept weights, one scalar step pair for both
   orders, chosen on the +/-10 % plateau by the squared deviation.
E. why the IMLMS-built loop fails at high rho_C (research/_table_6_1_accuracy.py): the
   sensitivity of the exact design to modal errors, the install checks, rho_C scheduled, a
   finer stage-step grid with the modal errors measured, the batch-LS numerator.
F. a regulator weight per model size (research/_table_6_1_per_size.py): rho_C(k) for a design
   model of k modes, as section V-C suggests the adaptive processor might choose it.
D. the joint score of every column for the candidates, and the conflict table: for the
   columns outside .03, how far each setting is from the band of the other columns.

Usage::

    .venv/bin/python research/recalibrate_table_6_1.py [--workers 2] [--quick]
    .venv/bin/python research/recalibrate_table_6_1.py --stage B2        # stage B2 only
    .venv/bin/python research/recalibrate_table_6_1.py --stage C --cand 300,1000,25
    .venv/bin/python research/recalibrate_table_6_1.py --stage B3       # alpha_2 adapted
    .venv/bin/python research/recalibrate_table_6_1.py --stage C2       # the kept LMS setting
    .venv/bin/python research/recalibrate_table_6_1.py --stage E        # high rho_C diagnosis
    .venv/bin/python research/recalibrate_table_6_1.py --stage F        # rho_C per model size

(about 15 minutes with two workers; ``--quick`` uses the coarse grids only). Not run by the
tests.
"""

from __future__ import annotations

import argparse
import copy
import itertools
import multiprocessing as mp
import warnings

import numpy as np
from _before_stage_f import before_stage_f
from _markdown import f3, table
from _table_6_1_accuracy import stage_e
from _table_6_1_per_size import stage_f

from equivsys.scenarios import load_scenario, run_scenario
from equivsys.scenarios.loader import validate

THESIS = {"exact-1": 0.182, "exact-2": 0.126, "exact-3": 0.083, "IMLMS-2": 0.131,
          "IMLMS-3": 0.101, "LMS-2": 0.169, "LMS-3": 0.157}
TOL = 0.03
OFFSETS = (0.0, 5.0, 10.0, 25.0)  # window start after the last compensator change, units
NORMS = ("2y_amp", "y_amp", "rms")
DT = 0.05


def run(name: str, over: dict):
    """Run a scenario with ``{table: {key: value}}`` replaced (value None removes a key)."""
    data = before_stage_f(name, copy.deepcopy(load_scenario(name).data))
    for tab, keys in over.items():
        data.setdefault(tab, {})
        for key, value in keys.items():
            if value is None:
                data[tab].pop(key, None)
            else:
                data[tab][key] = value
    with warnings.catch_warnings(), np.errstate(all="ignore"):
        warnings.simplefilter("ignore")
        return run_scenario(validate(data, f"recalibrate-{name}"))


def sigma(res, t0: float, t1: float, norm: str) -> float:
    """sigma_c over [t0, t1) with the given divisor (the closed-loop metric's formula)."""
    rec = res.record
    w = (rec.t >= t0) & (rec.t < t1)
    e = rec.y_com[w] - rec.y[w]
    rms = float(np.sqrt(np.mean(np.sum(e**2, axis=1))))
    y_amp = float(res.scenario.data["command"]["y_amp"])
    div = {"2y_amp": 2 * y_amp, "y_amp": y_amp}.get(norm)
    if div is None:
        div = float(np.sqrt(np.mean(np.sum(rec.y_com[w] ** 2, axis=1))))
    return rms / div if np.isfinite(rms) else float("inf")


def stable(res) -> bool:
    m = res.metrics
    return bool(m.get("closed_loop_stable")) and bool(m.get("final_loop_stable")) and \
        not any(e["kind"] == "loss-of-control" for e in res.events)


def design(rho_c: float, rho_k: float, qu: float = 1.0) -> dict:
    return {"design": {"rho_regulator": float(rho_c), "rho_filter": float(rho_k),
                       "Qu": float(qu)}}


def exact_point(args):
    """Stage A: the three exact columns for every window / divisor at one (rho_C, rho_K)."""
    rho_c, rho_k = args
    runs = [run(f"spacecraft-exact-{k}", design(rho_c, rho_k)) for k in (1, 2, 3)]
    ok = all(stable(r) for r in runs)
    out = []
    for off, norm in itertools.product(OFFSETS, NORMS):
        s = [sigma(r, off, 50.0, norm) if ok else float("inf") for r in runs]
        out.append((rho_c, rho_k, off, norm, s))
    return out


def score(vals: dict) -> float:
    return float(sum((vals[c] - THESIS[c]) ** 2 for c in vals))


def imlms_point(args):
    """Stage B: one model-building run; sigma_c of both IMLMS windows and the modes."""
    rho_c, rho_k, off, norm, ma1, ma2, mb1, mb2 = args
    over = design(rho_c, rho_k)
    over["identifier"] = {"mu_alpha": [ma1, 0.0, ma2, 0.0], "mu_beta": [mb1, mb2]}
    r = run("spacecraft-model-building", over)
    adds = [e for e in r.events if e["kind"] == "add-mode"]
    freqs = [float(abs(np.log(complex(*e["identified_poles"][0])) / DT)) for e in adds]
    ok = stable(r) and len(adds) == 2
    modes_ok = ok and abs(freqs[0] - 1.0) < 0.05 and abs(freqs[1] - 2.52) < 0.05 * 2.52
    s2 = sigma(r, 50.0 + off, 100.0, norm) if ok else float("inf")
    s3 = sigma(r, 100.0 + off, 150.0, norm) if ok else float("inf")
    return (args, ok, modes_ok, freqs, s2, s3, r.metrics.get("closed_loop_max_abs_z"))


def lms_point(args):
    """Stage C: one plain-LMS run (order 2k) with a step / normalization / start variant."""
    rho_c, rho_k, off, norm, k, ma, mb, nrm, ys, us, start = args
    idf = {"mu_alpha": ma, "mu_beta": mb, "normalization": nrm, "y_scale": ys,
           "u_scale": us}
    over = design(rho_c, rho_k)
    if start == "rigid":  # the previous (rigid-body) model as the initial guess (chapter V)
        n = 2 * k
        a0 = np.zeros(n)
        a0[:2] = (2.0, -1.0)
        idf["alpha0"] = a0.tolist()
    over["identifier"] = idf
    r = run(f"spacecraft-lms-{k}", over)
    ok = stable(r) and any(e["kind"] == "update-model" for e in r.events)
    s = sigma(r, 50.0 + off, 100.0, norm) if ok else float("inf")
    ups = [e for e in r.events if e["kind"] == "update-model"]
    roots = [complex(np.log(complex(*p)) / DT) for p in ups[0]["identified_poles"]] \
        if ups else []
    return (args, ok, s, r.metrics.get("closed_loop_max_abs_z"), roots)


BOUNDARY_RHO = (100.0, 150.0, 200.0, 250.0, 300.0, 350.0, 400.0, 450.0, 500.0, 550.0, 600.0)


def boundary(pool, quick: bool, rho_k: float = 1e3, rhos=BOUNDARY_RHO):
    """B2: along rho_C (rho_K 1e3, 2 y_amp), the IMLMS model building over a stage-step grid:
    how many runs stay stable with both modes within 5 %, the best IMLMS-2/-3 (window from the
    change and from 25 units), beside the exact columns at the same rho_C."""
    grid = list(itertools.product((0.1, 0.25, 0.5), (0.5, 1.0, 2.0), (1e-3,),
                                  (1.25e-3, 5e-3)))
    if quick:
        grid = [(0.5, 2.0, 1e-3, 5e-3)]
    rhos = rhos[::3] if quick else rhos
    jobs = [(rc, rho_k, 0.0, "2y_amp") + g for rc in rhos for g in grid]
    res = pool.map(imlms_point, jobs)
    exact = pool.map(exact_point, [(rc, rho_k) for rc in rhos])
    print(f"## B2. IMLMS model building along rho_C (rho_K {rho_k:g}, 2 y_amp; {len(grid)} "
          "stage-step settings each: mu_alpha .1/.25/.5 and .5/1/2, mu_beta 1e-3 and "
          "1.25e-3/5e-3)\n")
    rows = []
    for rc, ex in zip(rhos, exact, strict=True):
        pts = [p for p in res if p[0][0] == rc]
        good = [p for p in pts if p[2]]
        b = min(good, key=lambda p: (p[4] - THESIS["IMLMS-2"]) ** 2
                + (p[5] - THESIS["IMLMS-3"]) ** 2, default=None)
        e0 = next(r[4] for r in ex if r[2] == 0.0 and r[3] == "2y_amp")
        e25 = next(r[4] for r in ex if r[2] == 25.0 and r[3] == "2y_amp")
        zs = [p[6] for p in pts if p[6] is not None and len(p[3]) == 2]
        rows.append((f"{rc:g}", f"{sum(p[1] for p in pts)} of {len(pts)}",
                     f"{len(good)} of {len(pts)}",
                     "-" if b is None else f"{b[0][4]:g}, {b[0][5]:g}; {b[0][6]:g}, {b[0][7]:g}",
                     "-" if b is None else f"{b[3][0]:.3f}, {b[3][1]:.3f}",
                     "-" if b is None else f3(b[4]), "-" if b is None else f3(b[5]),
                     f"{min(zs):.5f}" if zs else "-",
                     " / ".join(map(f3, e0)), " / ".join(map(f3, e25))))
    table(("rho_C", "stable", "stable, modes within 5 %", "best mu_alpha; mu_beta",
           "modes", "IMLMS-2", "IMLMS-3", "lowest max abs z (2 modes added)",
           "exact-1/2/3 from the change", "exact-1/2/3 from 25 units"), rows)


def lms_stage(pool, cands, quick: bool) -> dict:
    """Stage C at the given (rho_C, rho_K, window offset, divisor) candidates."""
    mas = (0.03, 0.1, 0.25, 0.5, 1.0)
    mbs = (2.4e-4, 1e-3, 4e-3)
    variants = [("consistent", 1.0, 1.0), ("listing", 1.0, 1.0), ("consistent", 0.5, 0.5),
                ("listing", 0.5, 0.5)]
    if quick:
        mas, mbs, variants = (0.1, 0.25, 1.0), (2.4e-4, 1e-3), variants[:2]
    jobs = [c + (k, ma, mb, nrm, ys, us, start) for c in cands for k in (2, 3)
            for ma, mb in itertools.product(mas, mbs) for nrm, ys, us in variants
            for start in ("zero", "rigid")]
    lms = pool.map(lms_point, jobs)
    # the kept settings of the scenario files, at every candidate
    kept = [run(f"spacecraft-lms-{k}", design(c[0], c[1])) for c in cands for k in (2, 3)]
    print(f"## C. Plain LMS: {len(jobs)} runs (mu_alpha {len(mas)} x mu_beta {len(mbs)} x "
          f"{len(variants)} normalization / YNORM / UNORM variants x start zero / rigid "
          "body, orders 4 and 6)\n")
    rowsc = []
    bestc = {}
    for i, c in enumerate(cands):
        for j, k in enumerate((2, 3)):
            pts = [p for p in lms if p[0][:5] == c + (k,)]
            st = [p for p in pts if p[1]]
            bp = min(st, key=lambda p: abs(p[2] - THESIS[f"LMS-{k}"]), default=None)
            kr = kept[2 * i + j]
            ks = sigma(kr, 50 + c[2], 100, c[3]) if stable(kr) else float("inf")
            bestc[(c, k)] = min(ks, bp[2] if bp else np.inf,
                                key=lambda v: abs(v - THESIS[f"LMS-{k}"]))
            rowsc.append((f"{c[0]:.4g}", f"{c[1]:g}", f"{c[2]:g}", c[3], f"LMS-{k}",
                          f"{len(st)} of {len(pts)}", f3(ks),
                          "-" if bp is None else f"{bp[0][5]:.3g}, {bp[0][6]:.3g}, {bp[0][7]}, "
                          f"YNORM {bp[0][8]:g}, UNORM {bp[0][9]:g}, from {bp[0][10]}",
                          "-" if bp is None else f3(bp[2]),
                          "-" if bp is None else ", ".join(
                              f"{x.real:.3f}{x.imag:+.3f}j" for x in bp[4] if x.imag >= 0)))
    table(("rho_C", "rho_K", "window from", "divisor", "column", "stable", "kept steps",
           "closest grid point (mu_alpha, mu_beta, normalization, start)", "sigma_c",
           "its identified roots (s)"), rowsc)

    return bestc


def alpha2_free(pool):
    """B3: alpha_2 adapted too (eq 6.25 presets it to -1 with a zero step; the thesis's roots
    have real parts -.006 / -.013): does identified damping make the IMLMS-built loop stable
    at the rho_C the exact columns want?"""
    jobs = [(rc, 1e3, 0.0, "2y_amp", ma1, ma2, m2)
            for rc in (300.0, 450.0, 600.0) for ma1 in (0.25, 0.5) for ma2 in (1.0, 2.0)
            for m2 in (1e-3, 1e-2, 0.1, 0.5)]
    res = pool.map(_alpha2_point, jobs)
    print("## B3. IMLMS with alpha_2 adapted (step m2 on both stages; mu_beta 1e-3 / 5e-3)\n")
    table(("rho_C", "mu_alpha_1 (stage 1, 2)", "m2", "stable", "max abs z",
           "IMLMS-2", "IMLMS-3", "identified roots (s)"),
          [(f"{a[0]:g}", f"{a[4]:g}, {a[5]:g}", f"{a[6]:g}", str(ok), f"{z:.5f}", f3(s2), f3(s3),
            ", ".join(f"{x.real:.3f}{x.imag:+.3f}j" for x in roots))
           for a, ok, z, s2, s3, roots in res])


def _alpha2_point(args):
    rc, rk, off, norm, ma1, ma2, m2 = args
    over = design(rc, rk)
    over["identifier"] = {"mu_alpha": [ma1, m2, ma2, m2], "mu_beta": [1e-3, 5e-3]}
    r = run("spacecraft-model-building", over)
    adds = [e for e in r.events if e["kind"] == "add-mode"]
    roots = [complex(np.log(complex(*e["identified_poles"][0])) / DT) for e in adds]
    return (args, stable(r), float(r.metrics.get("closed_loop_max_abs_z") or np.nan),
            sigma(r, 50 + off, 100, norm), sigma(r, 100 + off, 150, norm), roots)


PLATEAU_MA = (0.01, 0.02, 0.03, 0.05, 0.1)
PLATEAU_MB = (1e-3, 2e-3, 4e-3, 8e-3)


def _lms_rigid(k: int, ma: float, mb: float):
    n = 2 * k
    r = run(f"spacecraft-lms-{k}", {"identifier": {
        "mu_alpha": ma, "mu_beta": mb, "alpha0": [2.0, -1.0] + [0.0] * (n - 2)}})
    ok = stable(r) and any(e["kind"] == "update-model" for e in r.events)
    return r.metrics["sigma_c_50_100s"] if ok else float("inf")


def lms_plateau():
    """C2: the plain LMS from the rigid body at the shipped weights: one scalar (mu_alpha,
    mu_beta) for both orders; the plateau (+/-10 % on either step keeps the loop stable and
    sigma_c within .002) and, on it, the lowest summed squared deviation from .169 / .157."""
    print("## C2. Plain LMS from the rigid-body model (rho_C 100, rho_K 1e3; sigma_c over "
          "50-100), one step setting for both orders\n")
    rows = []
    for ma, mb in itertools.product(PLATEAU_MA, PLATEAU_MB):
        s2, s3 = _lms_rigid(2, ma, mb), _lms_rigid(3, ma, mb)
        spread = 0.0
        for k, s0 in ((2, s2), (3, s3)):
            for f, g in ((0.9, 1.0), (1.1, 1.0), (1.0, 0.9), (1.0, 1.1)):
                spread = max(spread, abs(_lms_rigid(k, ma * f, mb * g) - s0))
        dev = (s2 - THESIS["LMS-2"]) ** 2 + (s3 - THESIS["LMS-3"]) ** 2
        rows.append((dev, ma, mb, s2, s3, spread))
    plateau = [r for r in rows if r[5] <= 0.002]
    best = min(plateau, key=lambda r: r[0]) if plateau else None
    table(("mu_alpha", "mu_beta", "LMS-2", "LMS-3", "squared deviation",
           "largest sigma_c change under +/-10 %", "kept"),
          [(f"{ma:g}", f"{mb:g}", f3(s2), f3(s3), f"{dev:.2e}", f"{sp:.4f}",
            "yes" if r is best else "") for r in rows for dev, ma, mb, s2, s3, sp in [r]])


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--quick", action="store_true", help="coarse grids only")
    ap.add_argument("--top", type=int, default=4, help="exact settings carried to stage B")
    ap.add_argument("--stage", choices=("all", "B2", "B3", "C", "C2", "E", "F"), default="all",
                    help="all stages, or only B2 / C (at the --cand settings) / C2")
    ap.add_argument("--rho", type=float, nargs="*", help="rho_C values for --stage B2")
    ap.add_argument("--rho-k", type=float, nargs="*", help="rho_K values for --stage B2")
    ap.add_argument("--cand", action="append", default=[],
                    help="rho_C,rho_K,window offset for --stage C (repeatable)")
    args = ap.parse_args()
    pool = mp.Pool(args.workers)
    if args.stage == "B2":
        for rk in args.rho_k or [1e3]:
            boundary(pool, args.quick, rk, tuple(args.rho) if args.rho else BOUNDARY_RHO)
        return
    if args.stage == "B3":
        alpha2_free(pool)
        return
    if args.stage == "C2":
        lms_plateau()
        return
    if args.stage == "E":
        stage_e(pool, args.quick)
        return
    if args.stage == "F":
        stage_f(pool, args.quick)
        return
    if args.stage == "C":
        cands = [tuple(float(v) for v in c.split(",")) + ("2y_amp",) for c in args.cand]
        lms_stage(pool, cands, args.quick)
        return

    # ---- A. exact columns ------------------------------------------------------------
    coarse = [(float(rc), rk) for rc in np.geomspace(30.0, 3000.0, 21)
              for rk in (1e2, 1e3, 1e4)]
    rows = [row for out in pool.map(exact_point, coarse) for row in out]
    ex = ("exact-1", "exact-2", "exact-3")

    def exscore(r):
        return score(dict(zip(ex, r[4], strict=True)))

    def ranked(rs):
        return sorted(rs, key=exscore)

    best = ranked(rows)
    print("## A. Exact columns, coarse grid (rho_C 30-3000, 21 geometric steps; rho_K "
          "1e2/1e3/1e4; window offset 0/5/10/25; divisor 2 y_amp / y_amp / RMS y_com)\n")
    print(f"{len(rows)} settings; best 15 by the squared deviation from .182/.126/.083:\n")
    table(("score", "rho_C", "rho_K", "window from", "divisor", *ex),
          [(f"{exscore(r):.2e}", f"{r[0]:.4g}", f"{r[1]:g}", f"{r[2]:g}",
            r[3], *map(f3, r[4])) for r in best[:15]])
    if not args.quick:
        seeds = []
        for r in best:
            if all(abs(np.log(r[0] / s[0])) > 0.15 or r[1] != s[1] for s in seeds):
                seeds.append(r)
            if len(seeds) == 3:
                break
        fine = sorted({(float(rc), s[1]) for s in seeds
                       for rc in np.linspace(s[0] * 0.75, s[0] * 1.3, 23)})
        rows += [row for out in pool.map(exact_point, fine) for row in out]
        best = ranked(rows)
        print("## A'. Fine rho_C grid (23 linear steps, x.75 to x1.3, around the three best "
              "distinct coarse points)\n")
        table(("score", "rho_C", "rho_K", "window from", "divisor", *ex),
              [(f"{exscore(r):.2e}", f"{r[0]:.4g}", f"{r[1]:g}", f"{r[2]:g}",
                r[3], *map(f3, r[4])) for r in best[:15]])
        # how erratic exact-1 is along rho_C at the best (rho_K, window, divisor)
        b = best[0]
        line = sorted((r for r in rows if r[1:4] == b[1:4]), key=lambda r: r[0])
        print(f"Along rho_C at rho_K {b[1]:g}, window from {b[2]:g}, {b[3]}:\n")
        table(("rho_C", *ex), [(f"{r[0]:.4g}", *map(f3, r[4])) for r in line])
    b = best[0]
    r1 = run("spacecraft-exact-2", design(b[0], b[1]))
    r2 = run("spacecraft-exact-2", design(2 * b[0], b[1], 2.0))
    print(f"Qu redundancy: exact-2 at (rho_C, Qu) = ({b[0]:.4g}, 1) and ({2 * b[0]:.4g}, 2): "
          f"sigma_c differ by {abs(sigma(r1, 0, 50, '2y_amp') - sigma(r2, 0, 50, '2y_amp')):.1e}"
          " (the scalar-input regulator depends on rho_C / Qu only)\n")

    # ---- B. IMLMS stage step sizes at the best exact settings ------------------------------
    cands = []
    for r in best:
        key = (round(r[0], 6), r[1], r[2], r[3])
        if key not in {c[:4] for c in cands}:
            cands.append(key)
        if len(cands) == args.top:
            break
    cands.append((100.0, 1000.0, 0.0, "2y_amp"))  # the shipped setting, for reference
    ma1s, ma2s = (0.1, 0.25, 0.5), (0.5, 1.0, 2.0)
    mb1s, mb2s = (2.5e-4, 1e-3), (1.25e-3, 5e-3)
    if args.quick:
        ma1s, ma2s, mb1s, mb2s = (0.5,), (1.0, 2.0), (1e-3,), (5e-3,)
    jobs = [c + g for c in cands for g in itertools.product(ma1s, ma2s, mb1s, mb2s)]
    imlms = pool.map(imlms_point, jobs)
    print(f"## B. IMLMS model building: {len(jobs)} runs (stage step sizes mu_alpha "
          f"{ma1s} / {ma2s}, mu_beta {mb1s} / {mb2s} at each candidate)\n")
    bestb = {}
    for a, ok, mok, fr, s2, s3, z in imlms:
        c = a[:4]
        sc = (s2 - THESIS["IMLMS-2"]) ** 2 + (s3 - THESIS["IMLMS-3"]) ** 2 if mok else np.inf
        n_ok = bestb.get(c, (None, 0, 0))
        if n_ok[0] is None or sc < n_ok[0][0]:
            bestb[c] = ((sc, a, fr, s2, s3, z), n_ok[1] + ok, n_ok[2] + mok)
        else:
            bestb[c] = (n_ok[0], n_ok[1] + ok, n_ok[2] + mok)
    n_grid = len(jobs) // len(cands)
    table(("rho_C", "rho_K", "window from", "divisor", "stable runs", "modes within 5 %",
           "best mu_alpha (stage 1, 2)", "best mu_beta", "modes", "IMLMS-2", "IMLMS-3",
           "max abs z"),
          [(f"{c[0]:.4g}", f"{c[1]:g}", f"{c[2]:g}", c[3], f"{v[1]} of {n_grid}",
            f"{v[2]} of {n_grid}", f"{v[0][1][4]:g}, {v[0][1][5]:g}",
            f"{v[0][1][6]:g}, {v[0][1][7]:g}", ", ".join(f"{x:.3f}" for x in v[0][2]),
            f3(v[0][3]), f3(v[0][4]), f"{v[0][5]:.5f}" if v[0][5] is not None else "-")
           for c, v in bestb.items()])

    # ---- B2. where the IMLMS-built loops stop being stable along rho_C ----------------------
    boundary(pool, args.quick)
    boundary(pool, args.quick, 1e3, (160.0, 170.0, 180.0, 190.0))
    for rk in (10.0, 100.0, 1e4):
        boundary(pool, args.quick, rk, (150.0, 200.0, 300.0, 600.0))
    alpha2_free(pool)

    # ---- C. plain-LMS columns -------------------------------------------------------------
    bestc = lms_stage(pool, cands, args.quick)
    lms_plateau()

    # ---- D. joint score and conflicts ----------------------------------------------------
    print("## D. Joint score per candidate (best IMLMS steps of B, closest LMS of C)\n")
    rowsd = []
    for c in cands:
        ex_vals = next(r[4] for r in rows if (round(r[0], 6), r[1], r[2], r[3]) == c) \
            if c[:2] != (100.0, 1000.0) else [sigma(run(f"spacecraft-exact-{k}", design(
                100.0, 1000.0)), c[2], 50, c[3]) for k in (1, 2, 3)]
        v = dict(zip(ex, ex_vals, strict=True))
        b = bestb[c][0]
        v["IMLMS-2"], v["IMLMS-3"] = b[3], b[4]
        v["LMS-2"], v["LMS-3"] = bestc[(c, 2)], bestc[(c, 3)]
        miss = [k for k in THESIS if not abs(v[k] - THESIS[k]) <= TOL]
        rowsd.append((f"{score(v):.4f}", f"{c[0]:.4g}", f"{c[1]:g}", f"{c[2]:g}", c[3],
                      *(f3(v[k]) for k in THESIS), ", ".join(miss) or "none"))
    table(("score", "rho_C", "rho_K", "window from", "divisor", *THESIS, "outside .03"),
          rowsd)
    pool.close()


if __name__ == "__main__":
    main()
