"""Section III-D IMLMS demonstration study; regenerates docs/imlms-demo.md.

Runs variants of the built-in ``imlms-demo`` scenario through ``run_scenario`` (only the
``[identifier]`` table and the run length change) and prints e_p of the incremental alphas
(alpha_f1, alpha_f2) against the exact ZOH values of mode 2 at 5, 10, 20 and 60 s, plus the
mean and the maximum of e_p over 15..25 s (how much of the 20 s figure is a lucky crossing).

    .venv/bin/python research/study_imlms_demo.py            # the table of docs/imlms-demo.md
    .venv/bin/python research/study_imlms_demo.py --grid     # the step-size / window sweep

Not run by the tests.
"""

from __future__ import annotations

import argparse
import copy
import itertools
import math
import warnings

import numpy as np

from equivsys.identify.numerator import InsufficientExcitation
from equivsys.models import parameter_error
from equivsys.scenarios import load_scenario, run_scenario
from equivsys.scenarios.loader import validate

TIMES = (5.0, 10.0, 20.0, 60.0)
UNDAMPED = [2.0, -1.0]  # "undamped, zero-frequency" guess suggested by the figure axes
GUESS = [1.8, -0.9]  # a round guess inside the figure axes (not derived from the truth)


def variant(duration_s: float = 60.0, **identifier):
    """The imlms-demo scenario with ``[identifier]`` keys replaced (None removes a key)."""
    data = copy.deepcopy(load_scenario("imlms-demo").data)
    data["sampling"]["duration_s"] = duration_s
    data["evaluation"]["at_s"] = [t for t in TIMES if t <= duration_s]
    for key, value in identifier.items():
        if value is None:
            data["identifier"].pop(key, None)
        else:
            data["identifier"][key] = value
    return validate(data, "study-imlms-demo")


def ep_series(scenario) -> np.ndarray:
    """e_p (%) of the incremental alphas after every sample (NaN once diverged)."""
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", InsufficientExcitation)
        warnings.simplefilter("ignore", RuntimeWarning)
        try:
            res = run_scenario(scenario)
        except ValueError:  # non-finite estimates: the filter diverged before the end
            return None
    inc = res.truth_increment
    out = np.array([parameter_error(a, inc) if np.all(np.isfinite(a)) else np.nan
                    for a in res.history.alpha])
    out[~np.isfinite(out)] = np.nan
    return out


def summary(scenario, rate_hz: float = 10.0) -> list[float]:
    """e_p at TIMES, then mean and max over 15..25 s (NaN = diverged before that time)."""
    ep = ep_series(scenario)
    if ep is None:  # diverged: score each time on a run that ends there
        data = scenario.data
        at = []
        for t in TIMES:
            d = copy.deepcopy(data)
            d["sampling"]["duration_s"] = t
            d["evaluation"]["at_s"] = [t]
            e = ep_series(validate(d, scenario.source))
            at.append(math.nan if e is None else float(e[-1]))
        return at + [math.nan, math.nan]
    at = [ep[int(round(t * rate_hz)) - 1] if t * rate_hz <= ep.size else math.nan for t in TIMES]
    win = ep[int(15 * rate_hz) - 1: int(25 * rate_hz)]
    return at + [float(np.mean(win)), float(np.max(win))]


def batch(every, lo, hi=1000):
    return dict(numerator="batch-ls", numerator_every=every, numerator_min_samples=lo,
                numerator_max_samples=hi)


ADAPTIVE = dict(numerator=None, numerator_every=None, numerator_min_samples=None,
                numerator_max_samples=None)

#: (label, [identifier] overrides); the first row is the shipped imlms-demo.toml.
VARIANTS = [
    ("imlms-demo.toml as shipped", {}),
    ("draft: EE, (2,-1), mu_a 1, mu_b .005, adaptive numerator",
     dict(ADAPTIVE, regressor="equation-error", alpha0=UNDAMPED, mu_alpha=1.0, mu_beta=0.005)),
    ("EE, (2,-1), mu_a 100, mu_b .1, adaptive numerator",
     dict(ADAPTIVE, regressor="equation-error", alpha0=UNDAMPED, mu_alpha=100.0, mu_beta=0.1)),
    ("EE, (2,-1), mu_a 100, batch-LS every 10 / min 40",
     dict(batch(10, 40), regressor="equation-error", alpha0=UNDAMPED, mu_alpha=100.0,
          mu_beta=0.0)),
    ("EE, (2,-1), mu_a 100, batch-LS every 2 / min 20",
     dict(batch(2, 20), regressor="equation-error", alpha0=UNDAMPED, mu_alpha=100.0,
          mu_beta=0.0)),
    ("EE, (2,-1), mu_a 150, batch-LS every 2 / min 20 (lucky 20 s crossing)",
     dict(batch(2, 20), regressor="equation-error", alpha0=UNDAMPED, mu_alpha=150.0,
          mu_beta=0.0)),
    ("EE, (2,-1), mu_a 135, batch-LS every 2 / min 20",
     dict(batch(2, 20), regressor="equation-error", alpha0=UNDAMPED, mu_alpha=135.0,
          mu_beta=0.0)),
    ("EE, (2,-1), mu_a 150, batch-LS every 2 / min 30",
     dict(batch(2, 30), regressor="equation-error", alpha0=UNDAMPED, mu_alpha=150.0,
          mu_beta=0.0)),
    ("EE, (1.8,-.9), mu_a 10, batch-LS every 1 / min 40",
     dict(batch(1, 40), regressor="equation-error", alpha0=GUESS, mu_alpha=10.0, mu_beta=0.0)),
    ("EE, (1.8,-.9), mu_a 3, adaptive numerator mu_b .005",
     dict(ADAPTIVE, regressor="equation-error", alpha0=GUESS, mu_alpha=3.0, mu_beta=0.005)),
    ("OE, (1.8,-.9), mu_a .3, batch-LS every 10 / min 40",
     dict(batch(10, 40), regressor="output-error", alpha0=GUESS, mu_alpha=0.3, mu_beta=0.0)),
    ("OE, (2,-1), mu_a 1, batch-LS every 10 / min 40",
     dict(batch(10, 40), regressor="output-error", alpha0=UNDAMPED, mu_alpha=1.0, mu_beta=0.0)),
    ("OE, (1.8,-.9), mu_a .3, adaptive numerator mu_b .005",
     dict(ADAPTIVE, regressor="output-error", alpha0=GUESS, mu_alpha=0.3, mu_beta=0.005)),
    ("OE, (1.8,-.9), mu_a 10, numerator frozen at 0 (never starts)",
     dict(ADAPTIVE, regressor="output-error", alpha0=GUESS, mu_alpha=10.0, mu_beta=0.0)),
]


def fmt(v: float) -> str:
    return "DIV" if not math.isfinite(v) or v > 1e3 else f"{v:.2f}"


def table() -> None:
    print("| variant | 5 s | 10 s | 20 s | 60 s | mean 15-25 s | max 15-25 s |")
    print("|---|---|---|---|---|---|---|")
    for label, over in VARIANTS:
        s = summary(variant(60.0, **over))
        print(f"| {label} | " + " | ".join(fmt(v) for v in s) + " |")


def grid() -> None:
    rows = []
    for a0, mua, mub, every, lo in itertools.product(
            (UNDAMPED, GUESS), (10, 30, 50, 100, 150, 200, 300), (0.0, 0.05, 0.2),
            (1, 2, 5, 10), (10, 20, 30, 40, 60)):
        over = dict(batch(every, lo), regressor="equation-error", alpha0=a0,
                    mu_alpha=float(mua), mu_beta=mub)
        s = summary(variant(60.0, **over))
        rows.append((s, a0, mua, mub, every, lo))
    for a0 in (UNDAMPED, GUESS):
        sel = [r for r in rows if r[1] == a0 and math.isfinite(r[0][2])]
        for key, name in ((2, "e_p(20 s)"), (5, "max e_p over 15-25 s")):
            print(f"alpha0 = {a0}: best 8 by {name}")
            print("  5s    10s   20s   60s   mean  max   mu_a  mu_b  every  min")
            for s, _, mua, mub, every, lo in sorted(sel, key=lambda r: r[0][key])[:8]:
                print("  " + " ".join(f"{v:5.2f}" for v in s) + f"  {mua:5g} {mub:5g} {every:5d}"
                      f" {lo:5d}")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--grid", action="store_true", help="run the tuning sweep instead")
    args = ap.parse_args()
    grid() if args.grid else table()


if __name__ == "__main__":
    main()
