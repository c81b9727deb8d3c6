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

Two worker processes (the machine is shared). A full sweep is 120 runs, about a minute.
"""

from __future__ import annotations

import argparse
import pprint
import re
import sys
import time
from multiprocessing import Pool
from pathlib import Path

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
    args = ap.parse_args(argv)
    t0 = time.time()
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
