"""``equivsys identify``: a model identified and validated from a CSV record."""

from __future__ import annotations

import argparse
from pathlib import Path
from typing import Any

from equivsys.cli.args import UsageError, _int_at_least, _positive_seconds
from equivsys.cli.console import _Console
from equivsys.cli.output import _check_out, _clear


def _add_identify(sub: Any, common: argparse.ArgumentParser) -> None:
    p = sub.add_parser("identify", parents=[common],
                       help="identify and validate a model from a CSV record")
    p.add_argument("data", metavar="DATA.csv",
                   help="the record: a header row of column names, one row per sample")
    p.add_argument("--input", required=True, metavar="COL[,COL]", help="input column(s)")
    p.add_argument("--output", required=True, metavar="COL[,COL]", help="output column(s)")
    p.add_argument("--dt", required=True, type=_positive_seconds, metavar="SECONDS",
                   help="sample period")
    p.add_argument("--order", default="auto", metavar="N|auto",
                   help="denominator order, or auto (default: chosen by held-out free run)")
    p.add_argument("--method", default="arx", choices=["arx", "rls", "lms", "nlms", "imlms"],
                   help="identifier (default arx, batch least squares)")
    p.add_argument("--split", type=float, default=0.7, metavar="FRACTION",
                   help="estimation fraction, the rest is held out (default 0.7)")
    p.add_argument("--out", required=True, metavar="DIR", help="output folder")
    p.add_argument("--overwrite", action="store_true",
                   help="replace the run or identify result already in the output folder "
                        "(its files are removed; a folder with a checkpoint is never "
                        "replaced)")
    p.add_argument("--known-model", metavar="FILE",
                   help="imlms: a model.json whose modes are held fixed")
    p.add_argument("--mu", type=float,
                   help="lms/imlms step size (default 0.005), on the record scaled to unit "
                        "RMS (each column divided by its RMS over the estimation part, so mu "
                        "does not depend on the units): stable only well below about "
                        "1/(n r (1 + m)) for order n, r outputs, m inputs; nlms: the fraction "
                        "of the normalized step, 0 < mu <= 1 (default 0.1), stable at any "
                        "scale")
    p.add_argument("--max-order", type=_int_at_least(1), default=10, metavar="N",
                   help="largest order tried by --order auto (default 10)")
    p.add_argument("--criterion", default="validation",
                   choices=["validation", "aic", "one-step"],
                   help="order criterion of --order auto (default validation)")
    p.add_argument("--delay", type=_int_at_least(1), default=1, metavar="N",
                   help="arx: input delay in samples (default 1)")
    p.add_argument("--direct", action="store_true", help="arx: fit a direct (lag-0) term")
    p.set_defaults(func=_cmd_identify)


#: Python argument of :func:`equivsys.fit_file.identify_file` -> the option of ``identify``.
_IDENTIFY_OPTIONS = {"inputs": "--input", "outputs": "--output", "dt": "--dt",
                     "order": "--order", "method": "--method", "split": "--split",
                     "known_model": "--known-model", "mu": "--mu", "mu_alpha": "--mu",
                     "mu_beta": "--mu", "max_order": "--max-order", "orders": "--max-order",
                     "criterion": "--criterion", "direct": "--direct", "delay": "--delay"}


def _as_option(message: str, options: dict[str, str]) -> str:
    """``"split: ..."`` -> ``"--split: ..."``: a library message's leading argument names
    (``"a, b: ..."``) as the command's options."""
    head, sep, rest = message.partition(": ")
    names = [n.strip() for n in head.split(",")]
    if not sep or not all(n in options for n in names):
        return message
    return f"{', '.join(dict.fromkeys(options[n] for n in names))}: {rest}"


def _cmd_identify(args: argparse.Namespace, console: _Console) -> int:
    from equivsys.fit_file import DivergedError, identify_file
    from equivsys.report.identify_summary import metric_lines, summary_lines

    def columns(text: str) -> list[str]:
        return [c.strip() for c in text.split(",") if c.strip()]

    order: int | str = args.order
    if order != "auto":
        try:
            order = int(order)
        except ValueError:
            raise UsageError(f"--order {order}: expected a positive integer or 'auto'") \
                from None
    # the same folder rules as 'run --out'; the old files go only once the new ones are
    # written, so that a bad input leaves the folder as it was
    stale = _check_out(Path(args.out), args.overwrite)
    try:
        res = identify_file(args.data, columns(args.input), columns(args.output), args.dt,
                            order, args.method, out=args.out, split=args.split,
                            known_model=args.known_model, mu=args.mu,
                            max_order=args.max_order, criterion=args.criterion,
                            direct=args.direct, delay=args.delay)
    except DivergedError as exc:
        raise UsageError(f"{exc.detail}: reduce --mu (or use --method nlms)") from None
    except ValueError as exc:
        raise UsageError(_as_option(str(exc), _IDENTIFY_OPTIONS)) from None
    _clear([p for p in stale if p.name not in {Path(f).name for f in res.files}])
    for note in res.notes:
        console.warn(_as_option(note, _IDENTIFY_OPTIONS))
    sel = res.summary["order_selection"]
    if sel is not None and sel["at_upper_bound"]:
        console.warn(f"--order auto: the {sel['criterion']} criterion chose {res.order}, the "
                     f"upper bound of the orders tried; raise --max-order (now "
                     f"{args.max_order}) to look further")
    console.info(f"{args.method} model of order {res.order} from {args.data}")
    for line in summary_lines(res.summary):
        console.info(line)
    if console.verbosity >= 2:
        for line in metric_lines(res.summary, res.timings):
            console.detail(line)
    else:
        console.info("  (every metric is in fit.json; --verbose prints them)")
    console.info(f"wrote {args.out}: {', '.join(sorted(p.name for p in res.files))}")
    return 0
