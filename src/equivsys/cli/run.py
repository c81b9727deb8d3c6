"""``equivsys run``: a scenario (or ``--resume`` of an interrupted one) into its output folder,
and the summary it prints."""

from __future__ import annotations

import argparse
import os
import signal
import time
from pathlib import Path
from typing import Any

from equivsys.cli.args import (
    MAX_SEED,
    UsageError,
    _check_name,
    _fmt_size,
    _int_at_least,
    _positive_seconds,
    _size,
    _writable_folder,
)
from equivsys.cli.console import _Console
from equivsys.cli.explain import refusal_lines, window_line
from equivsys.cli.output import _check_out, _clear, _leftovers

#: Metrics the run summary explains, in order: key -> (short name, what it means).
_EXPLAINED: dict[str, tuple[str, str | tuple[str, str]]] = {
    "alpha": ("alpha", "final denominator estimate"),
    "beta": ("beta", "final numerator estimate"),
    "ep": ("e_p [%]", "parameter error against the exact ZOH model (eq 3.7); 0 is exact"),
    "sigma_c": ("sigma_c [–]", "command-following error RMS(y_com - y) / "
                "{sigma_c_normalization} (eq 5.34); 0 is perfect"),
    "closed_loop_stable": ("loop stable", ("the record did not diverge (no loss of control, "
                                           "|y| within y_limit, no growing tracking error at "
                                           "the end)",
                                           "the record diverged: {divergence}")),
    "final_loop_stable": ("final loop stable", ("the last compensator with the plant before "
                                                "any scheduled fault: all closed-loop poles "
                                                "inside the unit circle (largest |z| = "
                                                "{closed_loop_max_abs_z:.4f})",
                                                "the last compensator with the plant before "
                                                "any scheduled fault: a closed-loop pole on or "
                                                "outside the unit circle (largest |z| = "
                                                "{closed_loop_max_abs_z:.4f})")),
    "changes": ("changes", "compensators the supervisor installed (figs V-3, V-4)"),
    "final_order": ("final order", "states of the model the last compensator was designed on"),
}



def _add_run(sub: Any, common: argparse.ArgumentParser) -> None:
    p = sub.add_parser("run", parents=[common],
                       help="run a scenario (built-in name or FILE.toml)",
                       description="Run a scenario and write its folder: summary.json, "
                                   "timeseries.csv, parameters.csv and PNG figures.")
    p.add_argument("scenario", nargs="?", metavar="SCENARIO",
                   help="a built-in scenario (see 'equivsys list') or a FILE.toml")
    p.add_argument("--resume", metavar="DIR", help="continue an interrupted run from DIR")
    p.add_argument("--checkpoint-every", type=_positive_seconds, metavar="SECONDS",
                   help="checkpoint a closed-loop run every SECONDS of wall-clock time "
                        "(and on Ctrl-C) into its output folder")
    p.add_argument("--out", metavar="DIR", help="output folder (default results/NAME)")
    p.add_argument("--overwrite", action="store_true",
                   help="replace the run already in the output folder (its files are removed "
                        "first; a folder with a checkpoint is never replaced)")
    p.add_argument("--seed", type=_int_at_least(0, MAX_SEED), metavar="N",
                   help="override the scenario's seed (an integer from 0 to 2**63 - 1)")
    p.add_argument("--max-memory", type=_size, metavar="SIZE",
                   help="refuse a run whose estimated memory exceeds SIZE (default "
                        f"{_fmt_size(_default_limit('memory'))}; e.g. 8G, 500M)")
    p.add_argument("--max-output", type=_size, metavar="SIZE",
                   help="refuse a run whose estimated output exceeds SIZE (default "
                        f"{_fmt_size(_default_limit('output'))})")
    p.set_defaults(func=_cmd_run)


def _default_limit(which: str) -> int:
    from equivsys.scenarios.bounds import MAX_MEMORY_BYTES, MAX_OUTPUT_BYTES

    return MAX_MEMORY_BYTES if which == "memory" else MAX_OUTPUT_BYTES



def _load_scenario_arg(name: str) -> Any:
    from equivsys.scenarios import builtin_scenarios, load_scenario

    looks_like_file = name.endswith(".toml") or os.sep in name or Path(name).exists()
    if not looks_like_file:
        _check_name("scenario", name, builtin_scenarios())
    return load_scenario(name)


#: Width of the name column of the run summary: the longest name it prints.
_NAME_WIDTH = max(len(short) for short, _ in [*_EXPLAINED.values(), ("events", "")])


def _run_summary(res: Any, out: Path, elapsed: float, console: _Console,
                 write_s: float = 0.0) -> None:
    from equivsys.report.units import time_unit

    sc = res.scenario
    m = res.metrics
    tu = time_unit(sc)
    rate = sc.data["sampling"]["rate_hz"]
    n = int(m.get("samples", len(res.t)))
    span = f"{n / rate:g} {tu}"
    per = "Hz" if tu == "s" else f"samples per {tu[:-1]}"
    console.info(f"{sc.name}: {sc.data['kind']} run, {n} samples ({span} at {rate:g} {per}), "
                 f"seed {res.seed}")
    console.detail(f"  timings: ran in {elapsed:.1f} s, wrote the folder in {write_s:.1f} s")
    w = _NAME_WIDTH
    for key, (short, explained) in _EXPLAINED.items():
        if key not in m or m[key] is None:
            continue
        v = m[key]
        text = ("yes" if v else "NO") if isinstance(v, bool) else (
            f"{v:.4g}" if isinstance(v, float) else str(v))
        # a verdict's explanation depends on its answer
        what = explained if isinstance(explained, str) else explained[0 if v else 1]
        try:
            norm = {"2y_amp": "(2 y_amp)"}.get(str(m.get("sigma_c_normalization")),
                                               m.get("sigma_c_normalization"))
            what = what.format(**{**m, "sigma_c_normalization": norm})
        except (KeyError, TypeError, ValueError):  # a metric the text needs is missing
            what = what.split(" (largest")[0]
        console.info(f"  {short:{w}s} {text:>9s}   {what}")
    eps = {k: v for k, v in m.items() if k.startswith("ep_") and v is not None}
    if "ep" not in m and eps:
        worst = max(eps, key=lambda k: eps[k])
        console.info(f"  {'e_p [%]':{w}s} {eps[worst]:>9.4g}   largest parameter error against "
                     f"the exact ZOH model (eq 3.7), {worst}")
    if m.get("diverged_at_s") is not None:
        console.info(f"  diverged at {m['diverged_at_s']:g} {tu}: the estimates stopped being "
                     f"finite")
    windows = window_line(m, sc.data.get("reference", {}).get("thesis_sigma_c"))
    if windows is not None:
        console.info(f"  {'windows':{w}s} {'':>9s}   sigma_c per [merit] window ({tu}): "
                     f"{windows}")
    if res.events:
        kinds = ", ".join(f"{e.get('kind', 'event')} at {e['t']:.4g}" for e in res.events[:6])
        more = f" and {len(res.events) - 6} more" if len(res.events) > 6 else ""
        console.info(f"  {'events':{w}s} {len(res.events):>9d}   {kinds}{more} ({tu})")
        for line in refusal_lines(res.events, tu):
            console.info(line)
    if console.verbosity >= 2:
        console.detail("  every metric:")
        for k, v in m.items():
            console.detail(f"    {k:28s} {v:.6g}" if isinstance(v, float) else f"    {k:28s} {v}")
    else:
        console.info("  (every metric is in summary.json; --verbose prints them)")
    files = sorted(p.name for p in out.iterdir() if not p.name.startswith("."))
    console.info(f"wrote {out}: {', '.join(files)}")


def _cmd_run(args: argparse.Namespace, console: _Console) -> int:
    from equivsys.report.run_output import write_run
    from equivsys.scenarios import RunInterrupted, resume_run, run_scenario
    from equivsys.scenarios.bounds import check_limits
    from equivsys.scenarios.runner import CHECKPOINT, _StopSignals

    if args.scenario is None and args.resume is None:
        raise UsageError("run: expected a SCENARIO (a built-in name from 'equivsys list', or "
                         "a FILE.toml) or --resume DIR")
    if args.scenario is not None and args.resume is not None:
        raise UsageError("run: give a SCENARIO or --resume DIR, not both")
    if args.resume is not None and (args.seed is not None or args.out is not None
                                    or args.overwrite):
        raise UsageError("run --resume: the checkpoint fixes the seed and the folder; "
                         "drop --seed, --out and --overwrite")
    limits = {"max_memory": args.max_memory, "max_output": args.max_output}
    bar = console.progress("samples")
    t0 = time.monotonic()
    try:
        if args.resume is not None:
            out = Path(args.resume)
            if not out.is_dir():
                raise UsageError(f"--resume {out}: no such folder")
            if not (out / CHECKPOINT).is_file():
                raise UsageError(f"--resume {out}: no {CHECKPOINT} there (the run is "
                                 "complete, or was never checkpointed)")
            _writable_folder("--resume", out)
            _clear(_leftovers(out))
            res = resume_run(out, progress=bar, checkpoint_every=args.checkpoint_every,
                             **limits)
        else:
            sc = _load_scenario_arg(args.scenario)
            check_limits(sc, **limits)
            out = Path(args.out) if args.out else Path("results") / sc.name
            stale = _check_out(out, args.overwrite)
            _writable_folder("--out", out)
            _clear(stale)
            # a closed-loop run can always be checkpointed (on SIGINT and SIGTERM); only
            # --checkpoint-every adds periodic checkpoints
            ck = out if sc.data["kind"] == "closed-loop" else None
            res = run_scenario(sc, seed=args.seed, progress=bar, checkpoint_dir=ck,
                               checkpoint_every=args.checkpoint_every, **limits)
    except RunInterrupted as exc:
        print(f"equivsys: {exc}", file=console.err)
        return 143 if exc.signal == signal.SIGTERM else 130
    elapsed = time.monotonic() - t0
    with _StopSignals() as late:  # a stop while the files are written waits for them
        write_run(res, out)
        (out / CHECKPOINT).unlink(missing_ok=True)  # the run is complete
    _run_summary(res, out, elapsed, console, time.monotonic() - t0 - elapsed)
    if late.signum is not None:
        print(f"equivsys: stopped ({signal.Signals(late.signum).name}) after the run was "
              "complete and written", file=console.err)
        return 143 if late.signum == signal.SIGTERM else 130
    return 0
