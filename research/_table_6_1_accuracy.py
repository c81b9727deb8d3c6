"""Stage E of research/recalibrate_table_6_1.py: can the IMLMS-built loop hold a high rho_C?

Why the loop designed on the IMLMS-built 3-mode model at rho_C >= 180 destabilizes the true
plant, and what identification accuracy a high-rho_C design needs (docs/chapter6.md, "the
joint recalibration"). Every number is measured against the true plant's modal parameters
(``plant_modes``): the frequency of each identified pair and its discrete residue (the mode's
input-output gain) at the identified pole.

E1. sensitivity of the exact 3-mode design (the ``spacecraft-exact-3`` design model) at rho_C
    100-600: mode 2 or 3 (or both) given a frequency or a gain error of +/- .5, 1, 2, 5 %, or
    zero damping (the identified pairs lie on the unit circle, eq 6.25); the max abs z of the
    loop with the true plant and the frequency of its least stable root.
E2. the IMLMS-built model of the shipped run (rho_C 100): its modal errors, and the loop with
    the true plant when only the final design is redone at rho_C 200-600 (offline).
E3. rho_C scheduled (no scenario key does it: ``[compensator] rho_regulator`` sets only the
    initial compensator, the controller's designs keep ``[design]``'s): the run at rho_C 100
    up to t = 100, the final design at the high rho_C (research only: ``controller.rho`` set
    before sample 2000).
E4. a finer stage step-size grid, at rho_C 100 (the identification the schedule uses) and at
    rho_C 200 / 300 / 450 / 600 throughout: modal errors, stability, IMLMS-2 / IMLMS-3, and
    the offline redesign of each identified model at the high rho_C.
E5. the batch-LS numerator (``[adaptive] numerator = "batch-ls"``) over the same grid.
"""

from __future__ import annotations

import copy
import itertools
import warnings

import numpy as np
from _before_stage_f import before_stage_f
from _markdown import table as _table

from equivsys.models import discretize
from equivsys.scenarios import load_scenario, run_scenario
from equivsys.scenarios.build import build_simulation, continuous_plant, plant_modes
from equivsys.scenarios.closed_loop import closed_loop_poles, finish_closed_loop
from equivsys.scenarios.loader import validate
from equivsys.supervise.updates import design_checked, design_radius
from equivsys.systems import modal_plant

DT = 0.05
RHO_K = 1e3
RHOS = (200.0, 300.0, 450.0, 600.0)
THESIS = {"IMLMS-2": 0.131, "IMLMS-3": 0.101}
MB = "spacecraft-model-building"


def _scenario(over: dict):
    data = before_stage_f(MB, copy.deepcopy(load_scenario(MB).data))
    for table, keys in over.items():
        data.setdefault(table, {}).update(keys)
    return validate(data, "recalibrate-E")


def _true_plant(sc):
    d = discretize(continuous_plant(sc), DT)
    return d.A, d.B, d.H


def _mode_residue(Phi, G, H):
    """Upper pole z of a 2x2 discrete block and its residue of H (zI - Phi)^-1 G."""
    w, V = np.linalg.eig(np.asarray(Phi, float))
    i = int(np.argmax(w.imag))
    r = (np.asarray(H, float) @ V[:, i]) * (np.linalg.solve(V, np.asarray(G, float))[i])
    return complex(w[i]), complex(np.ravel(r)[0])


def true_modes(sc):
    """(z, residue, omega) of each flexible plant mode, discretized alone."""
    out = []
    for md in plant_modes(sc)[1:]:
        d = discretize(modal_plant([md]), DT)
        z, r = _mode_residue(d.A, d.B, d.H)
        out.append((z, r, md["omega"]))
    return out


def modal_errors(model, truth):
    """Per flexible block: relative frequency error, |residue| ratio - 1, phase error (deg)."""
    errs = []
    for blk, (zt, rt, _) in zip(model.blocks[1:], truth, strict=False):
        z, r = _mode_residue(blk.Phi, blk.Gamma, blk.H)
        f, ft = abs(np.log(z)) / DT, abs(np.log(zt)) / DT
        errs.append((f / ft - 1.0, abs(r) / abs(rt) - 1.0, float(np.degrees(np.angle(r / rt)))))
    return errs


def loop(Phi, G, H, rho, plant, current=None):
    """The design at rho on (Phi, G, H): max abs z with the true plant and its root's omega,
    and the two install checks it must pass (``screen_update``): its design-model radius
    (margin test, at most 1 - 1e-3) and its loop with the ``current`` design model (at most
    1 + 2e-4)."""
    try:
        comp = design_checked(Phi, G, H, {"rho_filter": RHO_K}, rho)
    except Exception:  # noqa: BLE001 - a refused design is reported, not raised
        return (float("nan"),) * 4
    z = closed_loop_poles(*plant, comp)
    k = int(np.argmax(np.abs(z)))
    rcur = float("nan") if current is None else \
        float(np.max(np.abs(closed_loop_poles(*current, comp))))
    return float(abs(z[k])), float(abs(np.log(z[k])) / DT), design_radius(comp), rcur


def sensitivity(rhos=(100.0,) + RHOS):
    """E1: the exact 3-mode design with mode 2/3 perturbed."""
    sc = _scenario({})
    plant = _true_plant(sc)
    md = plant_modes(sc)
    cases = [("exact", None, None, 0.0)]
    for which, kind in itertools.product(("2", "3", "2+3"), ("omega", "gain")):
        for d in (-0.05, -0.02, -0.01, -0.005, 0.005, 0.01, 0.02, 0.05):
            cases.append((f"mode {which}", which, kind, d))
    cases.append(("modes 2+3", "2+3", "zeta0", 0.0))
    rows = []
    for label, which, kind, d in cases:
        mm = [dict(m) for m in md]
        for i in (() if which is None else [int(c) - 1 for c in which.split("+")]):
            if kind == "omega":
                mm[i]["omega"] *= 1 + d
            elif kind == "gain":
                mm[i]["b"] = (np.asarray(mm[i]["b"], float) * (1 + d)).tolist()
            else:
                mm[i]["zeta"] = 0.0
        dm = discretize(modal_plant(mm), DT)
        res = [loop(dm.A, dm.B, dm.H, rc, plant) for rc in rhos]
        rows.append((label, kind or "-", f"{d:+.3f}" if kind in ("omega", "gain") else "-",
                     *(f"{z:.5f} ({w:.2f})" for z, w, *_ in res)))
    print("## E1. Exact 3-mode design, mode 2 / 3 perturbed: max abs z with the true plant "
          "(omega of that root, rad/unit)\n")
    _table(("model", "parameter", "relative error", *(f"rho_C {r:g}" for r in rhos)), rows)
    rows = []
    for k in (2, 3):
        dm = discretize(modal_plant(md[:k]), DT)
        cur = discretize(modal_plant(md[:k - 1]), DT)
        cur = (cur.A, cur.B, cur.H)
        res = [loop(dm.A, dm.B, dm.H, rc, plant, cur) for rc in rhos]
        rows.append((f"exact {k}-mode, current = exact {k - 1}-mode",
                     *(f"{r[0]:.5f} / {r[2]:.5f} / {r[3]:.5f}" for r in res)))
    print("Install checks of the exact designs (true-plant radius / design-model radius, "
          "refused above .999 / loop with the current model, refused above 1.0002):\n")
    _table(("design", *(f"rho_C {r:g}" for r in rhos)), rows)


def run_mb(over: dict, schedule: float | None = None):
    """One model-building run; with ``schedule``, rho_C switched before the final design."""
    sc = _scenario(over)
    with warnings.catch_warnings(), np.errstate(all="ignore"):
        warnings.simplefilter("ignore")
        sim = build_simulation(sc, 1)
        if schedule is not None:
            sim.run(until=2000)
            sim.controller.rho = float(schedule)
        sim.run()
        _, ctrl, met = finish_closed_loop(sc, sim)
    adds = [e for e in ctrl.events if e["kind"] == "add-mode"]
    ok = bool(met.get("closed_loop_stable")) and bool(met.get("final_loop_stable")) and \
        not any(e["kind"] == "loss-of-control" for e in ctrl.events) and len(adds) == 2
    return sc, ctrl, met, ok


def point(args):
    """E3-E5 worker: (rho during the run, scheduled final rho or None, steps, numerator)."""
    rho_run, sched, ma1, ma2, mb1, mb2, num, *tol = args
    over = {"design": {"rho_regulator": rho_run, "rho_filter": RHO_K},
            "identifier": {"mu_alpha": [ma1, 0.0, ma2, 0.0], "mu_beta": [mb1, mb2]},
            "adaptive": {"numerator": num}}
    if tol:  # the current-model install check relaxed (research only)
        over["supervisor"] = {"current_tol": float(tol[0])}
    sc, ctrl, met, ok = run_mb(over, sched)
    truth = true_modes(sc)
    plant = _true_plant(sc)
    errs = modal_errors(ctrl.model, truth) if ctrl.model.n_blocks == 3 else []
    redesign = {}
    if ctrl.model.n_blocks == 3:
        Phi, G, H = ctrl.model.assemble()
        cur = ctrl.model.copy()
        cur.blocks = cur.blocks[:2]
        redesign = {rc: loop(Phi, G, H, rc, plant, cur.assemble()) for rc in (100.0,) + RHOS}
    rej = "; ".join(f"t {e['t']:g}: {e['rule'].split(': ', 1)[1]}" for e in ctrl.events
                    if e["kind"] == "rejected")
    return (args, ok, errs, met.get("sigma_c_50_100s"), met.get("sigma_c_100_150s"),
            met.get("closed_loop_max_abs_z"), redesign, rej)


def columns(rc: float) -> list[float]:
    """The exact-1/2/3 and LMS-2/3 columns (shipped scenarios) at rho_C = rc."""
    out = []
    for name, t0 in [(f"spacecraft-exact-{k}", 0.0) for k in (1, 2, 3)] + \
            [(f"spacecraft-lms-{k}", 50.0) for k in (2, 3)]:
        data = before_stage_f(name, copy.deepcopy(load_scenario(name).data))
        data["design"]["rho_regulator"] = rc
        with warnings.catch_warnings(), np.errstate(all="ignore"):
            warnings.simplefilter("ignore")
            r = run_scenario(validate(data, "recalibrate-E"))
        ok = r.metrics.get("closed_loop_stable") and r.metrics.get("final_loop_stable")
        w = (r.record.t >= t0) & (r.record.t < t0 + 50.0)  # sigma_c / (2 y_amp), 50 units
        e = r.record.y_com[w] - r.record.y[w]
        rms = float(np.sqrt(np.mean(np.sum(e ** 2, axis=1))))
        out.append(rms / (2 * float(data["command"]["y_amp"])) if ok else float("inf"))
    return out


ALL = ("exact-1", "exact-2", "exact-3", "IMLMS-2", "IMLMS-3", "LMS-2", "LMS-3")
THESIS7 = (0.182, 0.126, 0.083, 0.131, 0.101, 0.169, 0.157)


def identified(pool):
    """E2 + E3: the shipped identification, redesigned offline and scheduled in the run."""
    base = (0.5, 2.0, 1e-3, 5e-3, "adaptive")
    res = pool.map(point, [(100.0, None) + base] + [(100.0, rc) + base for rc in RHOS]
                   + [(100.0, rc) + base + (1e9,) for rc in RHOS])
    a, ok, errs, s2, s3, z, red, _ = res[0]
    print("## E2. The shipped IMLMS-built model (rho_C 100): modal errors against the plant\n")
    _table(("mode", "frequency error", "|residue| error", "residue phase (deg)"),
           [(f"{i + 2}", f"{e[0]:+.4f}", f"{e[1]:+.4f}", f"{e[2]:+.2f}")
            for i, e in enumerate(errs)])
    print("Offline redesign of that model at rho_C (true-plant radius / design-model radius / "
          "loop with its 2-mode part): " + ", ".join(
              f"{rc:g}: {v[0]:.5f} / {v[2]:.5f} / {v[3]:.5f}" for rc, v in red.items()) + "\n")
    print("## E3. rho_C scheduled: 100 up to t = 100, the final design at rho_C (current_tol "
          "2e-4 as shipped, or 1e9: the current-model install check off)\n")
    _table(("final rho_C", "current_tol", "stable, both modes added", "IMLMS-2", "IMLMS-3",
            "max abs z", "rejections"),
           [(f"{r[0][1]:g}", f"{r[0][7] if len(r[0]) > 7 else 2e-4:g}", str(r[1]),
             f"{r[3]:.3f}", f"{r[4]:.3f}", f"{r[5]:.5f}", r[7]) for r in res[1:]])
    cols = pool.map(columns, list(RHOS))
    rows = []
    for rc, c in zip(RHOS, cols, strict=True):
        sched = next(r for r in res[1 + len(RHOS):] if r[0][1] == rc)
        v = [c[0], c[1], c[2], sched[3], sched[4], c[3], c[4]]
        sc = sum((a - b) ** 2 for a, b in zip(v, THESIS7, strict=True))
        miss = [n for n, a, b in zip(ALL, v, THESIS7, strict=True) if not abs(a - b) <= 0.03]
        rows.append((f"{rc:g}", *(f"{a:.3f}" for a in v), f"{sc:.4f}", ", ".join(miss) or
                     "none"))
    print("All seven columns with the schedule (exact and LMS scenarios at the final rho_C, "
          "shipped steps; IMLMS from the scheduled run with the current-model check off):\n")
    _table(("final rho_C", *ALL, "score", "outside .03"), rows)


def neighbourhood(pool, rhos=(500.0, 550.0, 580.0, 600.0, 620.0, 650.0)):
    """E3': the schedule with the current-model check off near its best final rho_C: all
    seven columns (is the joint fit at 600 robust?)."""
    base = (0.5, 2.0, 1e-3, 5e-3, "adaptive", 1e9)
    res = pool.map(point, [(100.0, rc) + base for rc in rhos])
    cols = pool.map(columns, list(rhos))
    rows = []
    for rc, r, c in zip(rhos, res, cols, strict=True):
        v = [c[0], c[1], c[2], r[3], r[4], c[3], c[4]]
        sc = sum((a - b) ** 2 for a, b in zip(v, THESIS7, strict=True))
        miss = [n for n, a, b in zip(ALL, v, THESIS7, strict=True) if not abs(a - b) <= 0.03]
        rows.append((f"{rc:g}", str(r[1]), f"{r[5]:.5f}", *(f"{a:.3f}" for a in v),
                     f"{sc:.4f}", ", ".join(miss) or "none"))
    print("## E3'. The schedule (current-model check off) around the final rho_C 600\n")
    _table(("final rho_C", "IMLMS loop stable", "its max abs z", *ALL, "score",
            "outside .03"), rows)


GRID_MA1 = (0.1, 0.25, 0.5, 1.0)
GRID_MA2 = (0.5, 1.0, 2.0, 4.0)
GRID_MB1 = (5e-4, 1e-3, 2e-3)
GRID_MB2 = (2.5e-3, 5e-3, 1e-2)


def grid(pool, rhos=(100.0,) + RHOS, num="adaptive", quick=False, tol=None):
    """E4 / E5: the stage step-size grid at each rho_C (the whole run at that rho_C); with
    ``tol``, the current-model install check relaxed to it (E6)."""
    fine = list(itertools.product(GRID_MA1, GRID_MA2, GRID_MB1, GRID_MB2))
    coarse = list(itertools.product(GRID_MA1[1:], GRID_MA2[1:], GRID_MB1[:2], GRID_MB2[:2]))
    if quick:
        fine, coarse = fine[::9], coarse[::9]
    extra = () if tol is None else (tol,)
    res = pool.map(point, [(rc, None, *s, num, *extra) for rc in rhos
                           for s in (fine if rc == 100.0 else coarse)])
    label = "E5. batch-LS numerator" if num == "batch-ls" else "E4. adaptive numerator"
    if tol is not None:
        label = f"E6. {'batch-LS' if num == 'batch-ls' else 'adaptive'} numerator, " \
            f"current_tol {tol:g}"
    print(f"## {label}: {len(fine)} stage-step settings at rho_C 100 (mu_alpha {GRID_MA1} / "
          f"{GRID_MA2}, mu_beta {GRID_MB1} / {GRID_MB2}), {len(coarse)} above (without the "
          "smallest mu_alpha and the largest mu_beta)\n")
    rows = []
    for rc in rhos:
        g = fine if rc == 100.0 else coarse
        pts = [p for p in res if p[0][0] == rc and len(p[2]) == 2]
        acc = [p for p in pts if abs(p[2][0][0]) < 0.005 and abs(p[2][1][0]) < 0.005]
        best = min(pts, key=lambda p: max(abs(p[2][0][0]), abs(p[2][1][0])), default=None)
        bestg = min(pts, key=lambda p: max(abs(p[2][0][1]), abs(p[2][1][1])), default=None)
        st = [p for p in res if p[0][0] == rc and p[1]]
        lowz = min((p[5] for p in pts if p[5] is not None), default=float("nan"))
        red = {r: (sum(1 for p in pts if p[6][r][0] < 1.0),
                   sum(1 for p in pts if p[6][r][0] < 1.0 and p[6][r][3] <= 1.0002),
                   min((p[6][r][3] for p in pts), default=float("nan"))) for r in RHOS}
        rows.append((f"{rc:g}", f"{len(pts)} of {len(g)}", f"{len(st)}", f"{len(acc)}",
                     _fmt(best), _fmt(bestg), f"{lowz:.5f}",
                     " / ".join(f"{red[r][0]}, {red[r][1]} ({red[r][2]:.5f})" for r in RHOS),
                     _sig(min(st, key=lambda p: (p[3] - THESIS["IMLMS-2"]) ** 2
                              + (p[4] - THESIS["IMLMS-3"]) ** 2, default=None))))
    _table(("rho_C", "both modes added", "stable", "both frequencies within .5 %",
            "most accurate frequencies: steps; errors (freq, |res|) mode 2, mode 3",
            "most accurate gains: steps; errors", "lowest max abs z",
            "offline redesign at 200 / 300 / 450 / 600: stable with the plant, and also "
            "passing the current-model check (lowest current-model radius)",
            "best stable IMLMS-2 / IMLMS-3"), rows)
    return res


def scheduled_grid(pool, finals=RHOS, tol=None):
    """E7: the schedule (identification at rho_C 100, the final design at ``finals``) over
    the fine stage-step grid, install checks as shipped (or the current-model check at
    ``tol``): the stable loops, their modal errors and IMLMS-2 / IMLMS-3."""
    g = list(itertools.product(GRID_MA1, GRID_MA2, GRID_MB1, GRID_MB2))
    extra = () if tol is None else (tol,)
    res = pool.map(point, [(100.0, rc, *s, "adaptive", *extra) for rc in finals for s in g])
    print(f"## E7. rho_C scheduled (100, then the final design at rho_C), {len(g)} stage-step "
          f"settings, current_tol {'2e-4 (shipped)' if tol is None else f'{tol:g}'}\n")
    rows = []
    for rc in finals:
        pts = [p for p in res if p[0][1] == rc]
        st = sorted((p for p in pts if p[1]), key=lambda p: (p[3] - THESIS["IMLMS-2"]) ** 2
                    + (p[4] - THESIS["IMLMS-3"]) ** 2)
        rej = sum(1 for p in pts if "t 100: current" in p[7])
        for p in st[:3]:
            e = p[2]
            rows.append((f"{rc:g}", f"{len(st)} of {len(pts)} ({rej} refused by the "
                         "current-model check at t 100)",
                         f"{p[0][2]:g}, {p[0][3]:g}; {p[0][4]:g}, {p[0][5]:g}",
                         f"{e[0][0]:+.4f}, {e[0][1]:+.3f}; {e[1][0]:+.4f}, {e[1][1]:+.3f}",
                         f"{p[3]:.3f}", f"{p[4]:.3f}", f"{p[5]:.5f}"))
        if not st:
            rows.append((f"{rc:g}", f"0 of {len(pts)} ({rej} refused by the current-model "
                         "check at t 100)", "-", "-", "-", "-", "-"))
    _table(("final rho_C", "stable, both modes added", "steps (mu_alpha 1, 2; mu_beta 1, 2)",
            "errors (freq, |res|) mode 2; mode 3", "IMLMS-2", "IMLMS-3", "max abs z"), rows)
    cols = dict(zip(finals, pool.map(columns, list(finals)), strict=True))
    print("Score of the seven columns (exact and LMS at the final rho_C) for each stable "
          "scheduled setting, best first:\n")
    scored = []
    for p in (p for p in res if p[1]):
        c = cols[p[0][1]]
        v = [c[0], c[1], c[2], p[3], p[4], c[3], c[4]]
        miss = [n for n, a, b in zip(ALL, v, THESIS7, strict=True) if not abs(a - b) <= 0.03]
        scored.append((sum((a - b) ** 2 for a, b in zip(v, THESIS7, strict=True)), p, v, miss))
    scored.sort(key=lambda t: t[0])
    _table(("final rho_C", "steps", *ALL, "score", "outside .03"),
           [(f"{p[0][1]:g}", f"{p[0][2]:g}, {p[0][3]:g}; {p[0][4]:g}, {p[0][5]:g}",
             *(f"{a:.3f}" for a in v), f"{sc:.4f}", ", ".join(miss) or "none")
            for sc, p, v, miss in scored[:8]])
    return res


def _fmt(p) -> str:
    if p is None:
        return "-"
    e = p[2]
    return (f"{p[0][2]:g}, {p[0][3]:g}; {p[0][4]:g}, {p[0][5]:g}; "
            f"{e[0][0]:+.4f}, {e[0][1]:+.3f}; {e[1][0]:+.4f}, {e[1][1]:+.3f}; "
            f"z {p[5]:.5f}")


def _sig(p) -> str:
    return "-" if p is None else f"{p[3]:.3f} / {p[4]:.3f} ({p[0][2]:g}, {p[0][3]:g}; " \
        f"{p[0][4]:g}, {p[0][5]:g})"


def stage_e(pool, quick: bool = False):
    """All of stage E."""
    sensitivity()
    identified(pool)
    neighbourhood(pool)
    grid(pool, quick=quick)
    grid(pool, num="batch-ls", quick=quick)
    grid(pool, rhos=RHOS, quick=quick, tol=1e9)
    grid(pool, rhos=(100.0, 600.0), num="batch-ls", quick=quick, tol=1e9)
    scheduled_grid(pool)
