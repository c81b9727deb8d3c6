"""The noise sweep of the fault matrix, and which install check does the work (ablation).

Every adaptive built-in scenario with white sensor noise at 0.04 %, 0.4 % and 4 % of its
command amplitude, seeds 1 to 5, over the whole scenario (tests/faults/matrix.py). Run from
the repository root:

* ``python research/noise_sweep.py`` -- the sweep with the defaults; pins sigma_c of every cell
  in ``NOISE_SIGMA_C`` of tests/faults/matrix.py, the diverged cells (the summary's verdict)
  in ``NOISE_DIVERGED``, and regenerates docs/faults.md.
* ``python research/noise_sweep.py --ablation`` -- also the sweep with each check off in turn
  (and the thesis's supervisor alone), plus the noise-free reproductions under each setting;
  pins ``ABLATION`` and regenerates docs/faults.md.
* ``python research/noise_sweep.py --initial`` -- also spacecraft-mimo's initial-design
  search (``[compensator] rho_regulator`` x the probation's ``fallback_u_ratio``), which chose
  that scenario's low-authority start; pins ``INITIAL``.

Two worker processes (the machine is shared). A full sweep is 120 runs, about a minute.
"""

from __future__ import annotations

import argparse
import itertools
import pprint
import re
import sys
import time
from multiprocessing import Pool
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from tests.faults import matrix  # noqa: E402

from equivsys.supervise.config import INSTALL_CHECKS_OFF  # noqa: E402

#: name -> ([supervisor] overrides, what it shows). Each row switches one check off (or one
#: optional check on) relative to the defaults.
CONFIGS = {
    "defaults (every check)": ({}, "the install checks and the probation as shipped"),
    "thesis only (section V-E)": (dict(INSTALL_CHECKS_OFF),
                                  "pole/zero and convergence tests as the scenario sets them"),
    "thesis only + pole/zero reject + convergence": (
        dict(INSTALL_CHECKS_OFF, pole_zero="reject", use_convergence=True),
        "the thesis's own tools, all switched on"),
    "without validation": ({"validate_ratio": 1e9}, "output-error validation off"),
    "looser validation (0.95)": ({"validate_ratio": 0.95},
                                 "new model's output error below 0.95 x the current's"),
    "without current-model test": ({"current_tol": 1e9}, "current-model loop test off"),
    "without data test": ({"min_updates_per_parameter": 0.0}, "identifier-data test off"),
    "without stability margin": ({"stability_margin": 0.0}, "margin 0 (plain < 1)"),
    "without probation (no fallback)": ({"probation_s": 0.0}, "no fallback after installs"),
    "+ identified-model test (reject)": ({"identified_check": "reject"},
                                         "loop with the identified model must be stable"),
    "+ gain margin 2.5": ({"gain_margin": 2.5}, "input gain x [0.4, 2.5] must stay stable"),
}


def _cell(args):
    name, fraction, seed, sup = args
    out = matrix.noise_run(name, fraction, seed, sup)
    return (name, fraction, seed), out


def sweep(sup=None, fractions=matrix.NOISE_FRACTIONS, seeds=matrix.NOISE_SEEDS) -> dict:
    jobs = [(n, f, s, sup) for n in matrix.SCENARIOS for f in fractions for s in seeds]
    with Pool(2) as pool:
        return dict(pool.map(_cell, jobs, chunksize=1))


#: The --initial search: spacecraft-mimo's initial design weight rho_C ([compensator]
#: rho_regulator; the shipped [design] value is 100) and the probation's |u| ratio (3 is the
#: default; 1e9: off).
INITIAL_RHO = (0.01, 0.1, 0.5, 0.7, 1.0, 1.5, 2.0, 3.0, 10.0, 30.0, 100.0)
INITIAL_FU = (3.0, 1e9)


def _initial_radius(rho: float) -> float:
    """Spectral radius of spacecraft-mimo's initial loop (compensator designed at
    ``rho_regulator = rho``) with the true discretized plant."""
    from equivsys.models import discretize
    from equivsys.scenarios import build_controller, validate
    from equivsys.scenarios._build_plant import continuous_plant, sample_period
    from equivsys.scenarios.closed_loop import closed_loop_poles

    d = matrix.noise_data("spacecraft-mimo", 0.0, None,
                          {"compensator": {"rho_regulator": rho}})
    sc = validate(d, "spacecraft-mimo --initial")
    plant = discretize(continuous_plant(sc), sample_period(sc))
    poles = closed_loop_poles(plant.A, plant.B, plant.H, build_controller(sc).compensator)
    return float(np.max(np.abs(poles)))


#: The stage step sizes the start was searched with (those of the rho_C = 100 calibration,
#: research/calibrate_mimo.py); STEP_GRID then re-places the modes at the chosen start.
CALIBRATION_MU_ALPHA = [3.0, 0.0, 7.0, 0.0]
#: The mu_beta of that calibration.
CALIBRATION_MU_BETA = [0.0015, 0.003]
#: Factors (a1, a2, b1, b2) on the stage-1 / stage-2 mu_alpha of CALIBRATION_MU_ALPHA and the
#: stage-1 / stage-2 mu_beta of CALIBRATION_MU_BETA.
STEP_GRID = tuple(itertools.product((1.0, 16.0, 20.0, 26.0, 32.0), (0.3, 0.5, 0.7, 1.0),
                                    (0.5, 1.0, 2.0), (0.5, 1.0, 2.0)))


def _initial_cell(args):
    rho, fu, fraction, seed = args
    over = {"compensator": {"rho_regulator": rho}, "supervisor": {"fallback_u_ratio": fu},
            "identifier": {"mu_alpha": CALIBRATION_MU_ALPHA, "mu_beta": CALIBRATION_MU_BETA}}
    return args, matrix.noise_run("spacecraft-mimo", fraction, seed, None, over)


def _step_cell(args):
    a1, a2, b1, b2 = args
    mu = [CALIBRATION_MU_ALPHA[0] * a1, 0.0, CALIBRATION_MU_ALPHA[2] * a2, 0.0]
    mub = [CALIBRATION_MU_BETA[0] * b1, CALIBRATION_MU_BETA[1] * b2]
    return args, matrix.noise_run("spacecraft-mimo", 0.0, 1, None,
                                  {"identifier": {"mu_alpha": mu, "mu_beta": mub}})


def _long_cell(args):
    fraction, seed = args
    return args, matrix.noise_run("spacecraft-mimo", fraction, seed, None,
                                  {"sampling": {"duration_s": LONG_S}})


#: The long runs of --initial: spacecraft-mimo over this many units (10 x its own).
LONG_S = 1500.0


def long_runs() -> dict:
    """spacecraft-mimo over :data:`LONG_S` with each sweep noise level, seed 1: ``fraction ->
    (max |y|, the verdict's reason or None, modes installed)``."""
    with Pool(2) as pool:
        res = dict(pool.map(_long_cell, [(f, 1) for f in matrix.NOISE_FRACTIONS]))
    return {f: (round(r["max_y"], 3), r["diverged"], r["events"].get("add-mode", 0))
            for (f, _), r in res.items()}


def step_search() -> dict:
    """Stage step sizes at the shipped start (:data:`STEP_GRID`): ``(a1, a2, b1, b2) ->
    (frequencies of the modes installed rad/unit, noise-free sigma_c per output over 100-150,
    the final loop's largest pole modulus with the true plant)``."""
    with Pool(2) as pool:
        res = dict(pool.map(_step_cell, STEP_GRID, chunksize=4))
    out = {}
    for key, r in res.items():
        freqs = [round(float(w), 3) for w in r["mode_frequencies"]]
        out[key] = (freqs, round(float(r["windows"]["sigma_c_100_150s"] / np.sqrt(2)), 4),
                    round(float(r["final_max_abs_z"]), 6))
    return out


def initial_search() -> dict:
    """The --initial search (see :data:`INITIAL_RHO`): ``(rho, fu) -> (radius, noise-free
    sigma_c per output over 100-150, installs, fallbacks, noise cells diverged of 15)``."""
    jobs = [(rho, fu, f, s) for rho in INITIAL_RHO for fu in INITIAL_FU
            for f, s in [(0.0, 1)] + [(f, s) for f in matrix.NOISE_FRACTIONS
                                      for s in matrix.NOISE_SEEDS]]
    with Pool(2) as pool:
        res = dict(pool.map(_initial_cell, jobs, chunksize=4))
    out = {}
    r_out = 2  # spacecraft-mimo's outputs: sigma_c per output = sigma_c / sqrt(2)
    for rho in INITIAL_RHO:
        rad = round(_initial_radius(rho), 6)
        for fu in INITIAL_FU:
            free = res[(rho, fu, 0.0, 1)]
            noisy = [res[(rho, fu, f, s)] for f in matrix.NOISE_FRACTIONS
                     for s in matrix.NOISE_SEEDS]
            sig = free["windows"]["sigma_c_100_150s"] / np.sqrt(r_out)
            out[(rho, fu)] = (rad, round(float(sig), 4), free["events"].get("add-mode", 0),
                              free["events"].get("fallback", 0),
                              sum(bool(v["diverged"]) for v in noisy))
    return out


def biased_modes(cutoff_rad_s: float = 3.0) -> dict:
    """The equation-error bias behind spacecraft-mimo's refusals: the IMLMS of its first stage
    run offline over the noise-free loop's first 50 s (measurements plus white noise of each
    sweep level, seed 0), with and without the same second-order Butterworth low-pass on y
    and u; returns ``fraction -> (identified frequency, rad/s, raw; the same prefiltered)``."""
    from scipy import signal

    from equivsys.scenarios import validate
    from equivsys.scenarios.build import build_adaptive_identifier, build_simulation
    from equivsys.scenarios.closed_loop import finish_closed_loop

    sc = validate(matrix.noise_data("spacecraft-mimo", 0.0), "spacecraft-mimo")
    sim = build_simulation(sc, 1)
    sim.run()
    rec, ctl, _ = finish_closed_loop(sc, sim)
    dt = ctl.dt
    k_end = int(round(50.0 / dt))
    b, a = signal.butter(2, cutoff_rad_s * dt / np.pi)
    rng = np.random.default_rng(0)
    out = {}
    for f in (0.0,) + tuple(matrix.NOISE_FRACTIONS):
        Y = rec.y + rng.standard_normal(rec.y.shape) * f * sc.data["command"]["y_amp"]
        row = []
        for Yi, Ui in ((Y, rec.u), (signal.lfilter(b, a, Y, axis=0),
                                    signal.lfilter(b, a, rec.u, axis=0))):
            flt = build_adaptive_identifier(sc)
            for k in range(k_end):
                flt.update(Yi[k], Ui[k])
            z = np.roots(np.r_[1.0, -np.asarray(flt.model.alpha)]).astype(complex)
            row.append(round(float(np.max(np.abs(np.log(z)))) / dt, 3))
        out[f] = tuple(row)
    return out


def _pin(name: str, text: str) -> None:
    """Replace the block between ``# <name>:begin`` and ``# <name>:end`` in matrix.py."""
    path = ROOT / "tests" / "faults" / "matrix.py"
    src = path.read_text()
    pat = re.compile(rf"(# {name}:begin\n).*?(# {name}:end\n)", re.S)
    if not pat.search(src):
        raise SystemExit(f"tests/faults/matrix.py: no '# {name}:begin/end' block")
    path.write_text(pat.sub(lambda m: m.group(1) + text + m.group(2), src))


def ablation_text(rows) -> str:
    """The ``ABLATION = [...]`` block, lines within 100 characters."""
    body = pprint.pformat(list(rows), width=92, compact=True)
    lines = ("ABLATION = " + body.replace("\n", "\n" + " " * 11)).split("\n")
    return "".join(line + ("  # noqa: E501" if len(line) > 100 else "") + "\n"
                   for line in lines)


def main(argv=None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--ablation", action="store_true", help="also run the ablation")
    ap.add_argument("--initial", action="store_true",
                    help="also run spacecraft-mimo's initial-design search")
    args = ap.parse_args(argv)
    t0 = time.time()
    if args.initial:
        found = initial_search()
        body = "".join(f"    {k!r}: {v!r},\n" for k, v in found.items())
        _pin("INITIAL", "INITIAL: dict = {\n" + body + "}\n")
        for k, v in found.items():
            print("initial", k, v)
        steps = step_search()
        _pin("STEPS", "STEPS: dict = {\n" + "".join(f"    {k!r}: {v!r},\n"
                                                     for k, v in steps.items()) + "}\n")
        for k, v in steps.items():
            print("steps", k, v)
        long = long_runs()
        _pin("LONG", "LONG: dict = {\n" + "".join(f"    {k!r}: {v!r},\n"
                                                   for k, v in long.items()) + "}\n")
        print("long", long)
        bias = biased_modes()
        _pin("BIAS", "BIAS: dict = {\n" + "".join(f"    {k!r}: {v!r},\n"
                                                   for k, v in bias.items()) + "}\n")
        print("bias", bias)
    res = sweep()
    lines = ["NOISE_SIGMA_C = {\n"]
    for (name, f, s), r in res.items():
        lines.append(f"    ({name!r}, {f!r}, {s}): {r['sigma_c']!r},\n")
    lines.append("}\n")
    _pin("NOISE_SIGMA_C", "".join(lines))
    bad = {k: r["diverged"] for k, r in res.items() if r["diverged"]}
    lines = ["NOISE_DIVERGED: dict = {\n"]
    for k, why in bad.items():
        lines.append(f"    {k!r}: {matrix.verdict_kind(why)!r},\n")
    lines.append("}\n")
    _pin("NOISE_DIVERGED", "".join(lines))
    print(f"sweep: {len(res)} cells, {len(bad)} diverged, {time.time() - t0:.0f} s")
    for k, why in bad.items():
        print("  diverged", k, why)
    if args.ablation:
        rows = []
        base_free = sweep(None, fractions=(0.0,), seeds=(1,))
        for label, (sup, what) in CONFIGS.items():
            r = res if not sup else sweep(sup)
            n_div = sum(bool(v["diverged"]) for v in r.values())
            per = {f: sum(bool(v["diverged"]) for (_, ff, _), v in r.items() if ff == f)
                   for f in matrix.NOISE_FRACTIONS}
            free = sweep(sup, fractions=(0.0,), seeds=(1,)) if sup else base_free
            changed = sum(1 for k in free if free[k]["event_times"] != base_free[k]
                          ["event_times"] or not (free[k]["u"] == base_free[k]["u"]).all())
            acts: dict = {}
            for v in r.values():
                for key, n in v["events"].items():
                    if key.startswith("rejected by ") or key == "fallback":
                        acts[key] = acts.get(key, 0) + n
            rows.append((label, what, n_div, per, changed, acts))
            print(f"{label}: {n_div} diverged {per}, noise-free changed {changed}, {acts}")
        _pin("ABLATION", ablation_text(rows))
    import importlib

    importlib.reload(matrix)
    (ROOT / "docs" / "faults.md").write_text(matrix.markdown())
    print(f"wrote docs/faults.md ({time.time() - t0:.0f} s)")


if __name__ == "__main__":
    main()
