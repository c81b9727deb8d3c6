"""Stage F of research/recalibrate_table_6_1.py: a regulator weight per model size.

Section V-C leaves rho to the designer and adds that "it may be desirable to allow the adaptive
processor the opportunity to heuristically select the magnitude of rho". The exact columns of
Table 6.1 fall with rho_C (exact-2 / exact-3 need rho_C >= 450), but a rigid-only design at a
high weight excites the unmodelled flexible modes (exact-1 is erratic above 450 and unstable
between 754 and 800, table F1). A weight that grows with the design model's size -- rho_C(k)
for a model of k modes, the rigid body counted as one -- lets each column have its own
authority under one setting.

No scenario key does this: it is research only. The designs are intercepted where the
controller makes them (``updates.add_mode`` for an IMLMS mode, ``updates.update_realize`` for a
whole LMS model of order n, k = n / 2), the exact scenarios are designed at rho_C(k) of their
own model, and every install check stays as shipped.

F1. the exact-1/2/3, LMS-2/3 and MIMO-exact columns along (rho_C(2), rho_C(3)), rho_C(1) = 100;
F2. the IMLMS model-building run with the shipped stage steps, with the current-model install
    check at its default and off: which add is installed, which check refuses the other,
    IMLMS-2 / IMLMS-3;
F3. the 144 stage-step settings of stage E at each (rho_C(2), rho_C(3)), the current-model
    check on and off: how many add both modes and stay stable, with what mode frequencies,
    and the best seven-column score;
F4. the seven columns and the conflict for the best candidates;
F5. the MIMO IMLMS run (``spacecraft-mimo``, its own start and stage steps) with its designs at
    rho_C 100 (as shipped), 300 and 550;
F6. what the current-model check does under sensor noise below the noise sweep's lowest level
    (0.005-0.02 % of the command, seeds 1-10): the shipped model-building run with the check
    off and at its default.

Usage: ``.venv/bin/python research/recalibrate_table_6_1.py --stage F`` (about 6 minutes with
two workers).
"""

from __future__ import annotations

import contextlib
import copy
import itertools
import re
import warnings

import numpy as np
from _before_stage_f import before_stage_f
from _markdown import f3 as _f
from _markdown import table as _table

from equivsys.scenarios import load_scenario, run_scenario
from equivsys.scenarios.loader import validate
from equivsys.supervise import updates
from equivsys.supervise.config import SupervisorConfig

DT = 0.05
RHO_1 = 100.0  # the rigid-only weight: exact-1 .184 and the model-building run's first window
PAIRS = [(r2, r3) for r2 in (450.0, 500.0, 540.0, 550.0, 560.0, 600.0)
         for r3 in (500.0, 550.0, 600.0)]
SHIPPED_STEPS = (0.5, 2.0, 1e-3, 5e-3)
CURRENT_TOL_DEFAULT = SupervisorConfig().current_tol
CURRENT_TOL_OFF = 1e9
GRID = list(itertools.product((0.1, 0.25, 0.5, 1.0), (0.5, 1.0, 2.0, 4.0), (5e-4, 1e-3, 2e-3),
                              (2.5e-3, 5e-3, 1e-2)))
ALL = ("exact-1", "exact-2", "exact-3", "IMLMS-2", "IMLMS-3", "LMS-2", "LMS-3")
THESIS = dict(zip(ALL, (0.182, 0.126, 0.083, 0.131, 0.101, 0.169, 0.157), strict=True))
TOL = 0.03

_ADD, _REALIZE = updates.add_mode, updates.update_realize


@contextlib.contextmanager
def per_size(weights: tuple[float, ...]):
    """Inside the block, the controller's mode-add and realize designs use ``weights[k - 1]``
    for a design model of k modes (research only; restored on exit, so that no other stage of
    research/recalibrate_table_6_1.py sees it)."""
    def weight(k: int) -> float:
        return float(weights[min(max(k, 1), len(weights)) - 1])

    def add_mode(model, identifier, window, design, rho, cfg, **kw):
        return _ADD(model, identifier, window, design, weight(model.n_blocks + 1), cfg, **kw)

    def update_realize(alpha, beta, design, rho, cfg, dt):
        return _REALIZE(alpha, beta, design, weight(len(alpha) // 2), cfg, dt)

    updates.add_mode, updates.update_realize = add_mode, update_realize
    try:
        yield weight
    finally:
        updates.add_mode, updates.update_realize = _ADD, _REALIZE


def _run(name: str, over: dict):
    # from the single-weight data (rho_C 100 for every design, the default checks): the
    # patched designs above set the per-size weights, ``over`` the rest
    data = before_stage_f(name, copy.deepcopy(load_scenario(name).data))
    for table, keys in over.items():
        data.setdefault(table, {}).update(keys)
    with warnings.catch_warnings(), np.errstate(all="ignore"):
        warnings.simplefilter("ignore")
        return run_scenario(validate(data, "recalibrate-F"))


def _stable(m: dict) -> bool:
    return bool(m.get("closed_loop_stable")) and bool(m.get("final_loop_stable"))


def columns(pair) -> dict:
    """F1 worker: exact-1/2/3, LMS-2/3 and the MIMO-exact sigma_c per output at one pair."""
    from equivsys.reproduce.vi_b import mimo_sigma

    out = {}
    with per_size((RHO_1, *pair)) as weight:
        for k in (1, 2, 3):
            r = _run(f"spacecraft-exact-{k}", {"design": {"rho_regulator": weight(k)}})
            out[f"exact-{k}"] = r.metrics["sigma_c"] if _stable(r.metrics) else np.inf
        for k in (2, 3):
            r = _run(f"spacecraft-lms-{k}", {})
            out[f"LMS-{k}"] = r.metrics["sigma_c_50_100s"] if _stable(r.metrics) else np.inf
        r = _run("spacecraft-mimo-exact", {"design": {"rho_regulator": weight(3)}})
        out["MIMO-exact"] = mimo_sigma(r) if _stable(r.metrics) else np.inf
    return out


SPILLOVER_RHOS = (100.0, 450.0, 600.0, 754.0, 800.0, 949.0)


def exact_along(rc: float) -> list:
    """F1 worker: the max abs z of the exact-1/2/3 loops at one weight for every design."""
    out = []
    for k in (1, 2, 3):
        r = _run(f"spacecraft-exact-{k}", {"design": {"rho_regulator": rc}})
        out.append(r.metrics["closed_loop_max_abs_z"])
    return out


def model_building(args) -> dict:
    """F2 / F3 worker: the model-building run at one pair and one stage-step setting."""
    pair, (ma1, ma2, mb1, mb2), tol = args
    over = {"identifier": {"mu_alpha": [ma1, 0.0, ma2, 0.0], "mu_beta": [mb1, mb2]},
            "supervisor": {"current_tol": float(tol)}}
    with per_size((RHO_1, *pair)):
        r = _run("spacecraft-model-building", over)
    adds = [e for e in r.events if e["kind"] == "add-mode"]
    freqs = [max(abs(np.angle(complex(*z))) for z in e["identified_poles"]) / DT for e in adds]
    refused = [(float(e["t"]), [_check(p) for p in
                                re.sub(r"^[a-z-]+: ", "", e["rule"]).split("; ")])
               for e in r.events if e["kind"] == "rejected"]
    return {"ok": _stable(r.metrics) and len(adds) == 2, "adds": len(adds), "freqs": freqs,
            "IMLMS-2": r.metrics["sigma_c_50_100s"], "IMLMS-3": r.metrics["sigma_c_100_150s"],
            "max_abs_z": r.metrics["closed_loop_max_abs_z"], "refused": refused}


def _check(part: str) -> str:
    """``"current 1.00402"``: the check's name and the radius it measured (when it has one)."""
    name = part.split(":")[0]
    got = re.search(r"radius ([0-9.e+-]+)", part)
    return f"{name} {got.group(1)}" if got else name


def _refusals(m: dict) -> str:
    return "; ".join(f"t {t:g}: {', '.join(c)}" for t, c in m["refused"]) or "-"


def _score(cols: dict) -> float:
    return float(sum((cols[c] - THESIS[c]) ** 2 for c in ALL))


def _outside(cols: dict) -> str:
    return ", ".join(f"{c} ({cols[c] - THESIS[c]:+.3f})" for c in ALL
                     if not abs(cols[c] - THESIS[c]) <= TOL) or "none"


def _mb_table(runs: dict) -> None:
    _table(("rho_C(2)", "rho_C(3)", "modes added (rad/unit)", "IMLMS-2", "IMLMS-3",
            "final loop max abs z", "refused (check radius)"),
           [(f"{p[0]:g}", f"{p[1]:g}", " / ".join(f"{w:.3f}" for w in m["freqs"]) or "-",
             _f(m["IMLMS-2"]), _f(m["IMLMS-3"]), f"{m['max_abs_z']:.5f}", _refusals(m))
            for p, m in runs.items()])


def _grid(pool, cols: dict, tol: float) -> list:
    """F3 at one current-model tolerance: the table, and the best setting of every pair."""
    res = pool.map(model_building, [(p, s, tol) for p in PAIRS for s in GRID])
    best, rows = [], []
    for i, p in enumerate(PAIRS):
        runs = list(zip(GRID, res[i * len(GRID):(i + 1) * len(GRID)], strict=True))
        ok = [(s, m) for s, m in runs if m["ok"]]
        near = [(s, m) for s, m in ok
                if all(abs(w / t - 1) <= 0.05 for w, t in zip(m["freqs"], (1.0, 2.52),
                                                             strict=True))]
        scored = sorted(ok, key=lambda sm: _score({**cols[p], "IMLMS-2": sm[1]["IMLMS-2"],
                                                     "IMLMS-3": sm[1]["IMLMS-3"]}))
        first = _counts(f"{m['refused'][0][1][0].split()[0]} (t {m['refused'][0][0]:g})"
                        if m["refused"] else "none refused: unstable or one add"
                        for _, m in runs if not m["ok"])
        top = "-"
        if scored:
            s, m = scored[0]
            best.append((p, s, m))
            top = (f"{'/'.join(f'{v:g}' for v in s)}: {_f(m['IMLMS-2'])} / "
                   f"{_f(m['IMLMS-3'])}, modes {m['freqs'][0]:.3f} / {m['freqs'][1]:.3f}")
        rows.append((f"{p[0]:g}", f"{p[1]:g}", str(len(ok)), str(len(near)), first, top))
    _table(("rho_C(2)", "rho_C(3)", "both modes added, stable", "of them both modes within "
            "5 %", "first refusal of the others (check, t)", "best by the score: steps "
            "(mu_alpha 1, 2; mu_beta 1, 2): IMLMS-2 / IMLMS-3, modes"), rows)
    return best


def stage_f(pool, quick: bool = False) -> None:
    """All of stage F (``quick``: the shipped stage steps only, no F3 grid)."""
    cols = dict(zip(PAIRS, pool.map(columns, PAIRS), strict=True))
    print("## F1. Exact, LMS and MIMO-exact columns with rho_C(1) = 100 and rho_C(2), "
          "rho_C(3) along the grid\n")
    _table(("rho_C(2)", "rho_C(3)", "exact-1", "exact-2", "exact-3", "LMS-2", "LMS-3",
            "MIMO exact (per output)"),
           [(f"{p[0]:g}", f"{p[1]:g}", *(_f(c[k]) for k in
             ("exact-1", "exact-2", "exact-3", "LMS-2", "LMS-3", "MIMO-exact")))
            for p, c in cols.items()])
    print("The exact loops at one weight for every design (max abs z with the true plant):\n")
    _table(("rho_C", "exact-1", "exact-2", "exact-3"),
           [(f"{rc:g}", *(f"{z:.5f}" for z in zs))
            for rc, zs in zip(SPILLOVER_RHOS, pool.map(exact_along, SPILLOVER_RHOS),
                              strict=True)])
    mb = {tol: dict(zip(PAIRS, pool.map(model_building, [(p, SHIPPED_STEPS, tol)
                                                         for p in PAIRS]), strict=True))
          for tol in (CURRENT_TOL_DEFAULT, CURRENT_TOL_OFF)}
    print("## F2. The model-building run with the shipped stage steps (mu_alpha .5 / 2, "
          "mu_beta 1e-3 / 5e-3)\n")
    print(f"With the current-model install check at its default (radius at most "
          f"1 + {CURRENT_TOL_DEFAULT:g}):\n")
    _mb_table(mb[CURRENT_TOL_DEFAULT])
    print("With the current-model check off (current_tol = 1e9; every other check on):\n")
    _mb_table(mb[CURRENT_TOL_OFF])
    best: list = []
    if not quick:
        for tol, label in ((CURRENT_TOL_DEFAULT, "the current-model check at its default"),
                           (CURRENT_TOL_OFF, "the current-model check off")):
            print(f"## F3. {len(GRID)} stage-step settings at each pair, {label}, every "
                  f"other install check as shipped\n")
            best += [(p, s, m, tol) for p, s, m in _grid(pool, cols, tol)]
    print("## F4. The seven columns\n")
    cands = [(p, SHIPPED_STEPS, mb[tol][p], tol) for tol in mb
             for p in ((550.0, 550.0), (600.0, 600.0))]
    cands += sorted(best, key=lambda b: _score({**cols[b[0]], "IMLMS-2": b[2]["IMLMS-2"],
                                                 "IMLMS-3": b[2]["IMLMS-3"]}))[:4]
    rows = []
    for p, s, m, tol in cands:
        c = {**cols[p], "IMLMS-2": m["IMLMS-2"], "IMLMS-3": m["IMLMS-3"]}
        rows.append((f"100 / {p[0]:g} / {p[1]:g}", "/".join(f"{v:g}" for v in s),
                     "off" if tol == CURRENT_TOL_OFF else f"{tol:g}",
                     *(_f(c[k]) for k in ALL), f"{_score(c):.4f}", _outside(c),
                     " / ".join(f"{w:.3f}" for w in m["freqs"]) or "-"))
    _table(("rho_C(1/2/3)", "stage steps", "current_tol", *ALL, "score", "outside .03",
            "modes (rad/unit)"), rows)
    rcs = (100.0, 300.0, 550.0)
    print("## F5. spacecraft-mimo with its designs at rho_C (its start and steps as shipped)\n")
    _table(("rho_C", "modes added", "sigma_c per output, 100-150", "final loop stable",
            "max abs z", "refused"),
           [(f"{rc:g}", str(m["adds"]), _f(m["sigma"]), "yes" if m["stable"] else "no",
             f"{m['max_abs_z']:.5f}", "; ".join(m["refused"]) or "-")
            for rc, m in zip(rcs, pool.map(mimo, rcs), strict=True)])
    _low_noise_table(pool)


def mimo(rc: float) -> dict:
    """F5 worker: spacecraft-mimo with its designs at ``rc`` (its low-authority start kept)."""
    from equivsys.reproduce.vi_b import mimo_sigma

    with per_size((rc,)):
        r = _run("spacecraft-mimo", {"design": {"rho_regulator": rc}})
    adds = [e for e in r.events if e["kind"] == "add-mode"]
    refused = [f"t {e['t']:g}: {_check(re.sub(r'^[a-z-]+: ', '', e['rule']))}"
               for e in r.events if e["kind"] == "rejected"]
    return {"sigma": mimo_sigma(r, "100_150s"), "adds": len(adds),
            "stable": bool(r.metrics.get("final_loop_stable")),
            "max_abs_z": r.metrics["closed_loop_max_abs_z"], "refused": refused}


LOW_NOISE = (0.00005, 0.0001, 0.0002)
LOW_SEEDS = tuple(range(1, 11))


def low_noise(args) -> dict:
    """F6 worker: one noise cell of the shipped model-building run at a current-model tol."""
    import sys
    from pathlib import Path

    sys.path.insert(0, str(Path(__file__).resolve().parents[1]))
    from tests.faults import matrix

    fraction, seed, tol = args
    r = matrix.noise_run("spacecraft-model-building", fraction, seed, {"current_tol": tol})
    return {"modes": r["mode_frequencies"], "sigma": r["windows"]["sigma_c_100_150s"],
            "diverged": r["diverged"] is not None or r["recomputed"] is not None}


def _low_noise_table(pool) -> None:
    cells = [(f, s, tol) for f in LOW_NOISE for tol in (CURRENT_TOL_OFF, CURRENT_TOL_DEFAULT)
             for s in LOW_SEEDS]
    res = dict(zip(cells, pool.map(low_noise, cells), strict=True))
    rows = []
    for f in LOW_NOISE:
        for tol in (CURRENT_TOL_OFF, CURRENT_TOL_DEFAULT):
            runs = [res[(f, s, tol)] for s in LOW_SEEDS]
            third = [m["modes"][1] for m in runs if len(m["modes"]) == 2]
            off = [w for w in third if abs(w / 2.52 - 1) > 0.05]
            sig = [m["sigma"] for m in runs]
            rows.append((f"{100 * f:g} %", "off" if tol == CURRENT_TOL_OFF else f"{tol:g}",
                         f"{len(third)} of {len(runs)}",
                         f"{len(off)}" + (f" ({min(off):.3f}-{max(off):.3f})" if off else ""),
                         f"{min(sig):.3f}-{max(sig):.3f}",
                         str(sum(m["diverged"] for m in runs))))
    print("## F6. spacecraft-model-building under low sensor noise, seeds 1-10\n")
    _table(("noise", "current_tol", "mode 3 installed", "of them > 5 % off (rad/unit)",
            "sigma_c 100-150", "diverged"), rows)


def _counts(items) -> str:
    """``"check x count"`` of the refusals, most frequent first."""
    counts: dict = {}
    for it in items:
        counts[it] = counts.get(it, 0) + 1
    return ", ".join(f"{k} x {v}" for k, v in sorted(counts.items(), key=lambda kv: -kv[1]))
