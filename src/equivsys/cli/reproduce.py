"""``equivsys reproduce``: the thesis's tables and figures beside its numbers; ``equivsys
study``: the chapter III parameter studies."""

from __future__ import annotations

import argparse
import importlib
import time
from pathlib import Path
from typing import Any

from equivsys.cli.args import UsageError, _check_name, _int_at_least, _writable_folder
from equivsys.cli.console import _Console
from equivsys.cli.output import _stamps, _wrote

#: reproduction target -> (module, function); each function takes the output folder and
#: returns the Markdown text it wrote.
REPRODUCTIONS = {
    "table-3.2": ("equivsys.reproduce.table_3_2", "table_3_2"),
    "table-4.1": ("equivsys.reproduce.tables_4", "table_4_1"),
    "table-4.2": ("equivsys.reproduce.tables_4", "table_4_2"),
    "table-6.1": ("equivsys.reproduce.table_6_1", "table_6_1"),
    "chapter-6": ("equivsys.reproduce.chapter6", "chapter_6"),
}



def _add_reproduce(sub: Any, common: argparse.ArgumentParser) -> None:
    p = sub.add_parser("reproduce", parents=[common],
                       help="reproduce the thesis's tables and figures side by side")
    p.add_argument("target", nargs="?", default="all", metavar="TARGET",
                   help=f"one of {', '.join(REPRODUCTIONS)} or all (default)")
    p.add_argument("--out", default="results", metavar="DIR",
                   help="output folder (default results)")
    p.add_argument("--calibrate", action="store_true",
                   help="rerun the Table 6.1 weight search first (table-6.1, chapter-6, all)")
    p.add_argument("--report", action="store_true",
                   help="write report.html for one target too (all always writes it)")
    p.set_defaults(func=_cmd_reproduce)


def _cmd_reproduce(args: argparse.Namespace, console: _Console) -> int:
    _check_name("reproduction", args.target, [*REPRODUCTIONS, "all"])
    if args.target == "all":  # chapter-6 writes table-6.1.md too: run Table 6.1 once
        targets = [t for t in REPRODUCTIONS if t != "table-6.1"]
    else:
        targets = [args.target]
    out = _writable_folder("--out", Path(args.out))
    before = set(out.rglob("*.png"))
    stamps = _stamps(out)
    pages = {}
    for target in targets:
        mod, fn = REPRODUCTIONS[target]
        module = importlib.import_module(mod)
        if args.calibrate and target in ("table-6.1", "chapter-6"):
            from equivsys.reproduce.table_6_1 import calibrate

            console.info(calibrate(out))
        t0 = time.monotonic()
        pages[target] = getattr(module, fn)(out)
        console.info(pages[target])
        console.detail(f"({target}: {time.monotonic() - t0:.1f} s)")
    if args.target == "all" or args.report:
        from equivsys.reproduce.report_page import write_report

        figures = sorted(set(out.rglob("*.png")) - before) or sorted(out.rglob("*.png"))
        console.info(f"wrote {write_report(out, pages, figures)}")
    if args.target == "all":
        from equivsys.reproduce.page import write_page

        console.info(f"wrote {write_page(out, pages)} (chapter III rows: the studies' "
                     "--quick grids)")
    console.info(_wrote(out, stamps))
    return 0



# --------------------------------------------------------------------------- study


def _add_study(sub: Any, common: argparse.ArgumentParser) -> None:
    p = sub.add_parser("study", parents=[common], help="run a chapter III parameter study")
    p.add_argument("name", metavar="NAME", help="a study from 'equivsys list'")
    p.add_argument("--quick", action="store_true", help="reduced grid (seconds)")
    p.add_argument("--workers", type=_int_at_least(1), metavar="N",
                   help="local worker processes (default: cores)")
    p.add_argument("--scheduler", metavar="ADDRESS",
                   help="Dask scheduler address tcp://HOST:PORT")
    p.add_argument("--out", metavar="DIR", help="output folder (default results/study-NAME)")
    p.set_defaults(func=_cmd_study)


def _cmd_study(args: argparse.Namespace, console: _Console) -> int:
    from equivsys import studies

    _check_name("study", args.name, studies.list_studies())
    if args.scheduler is not None and "://" not in args.scheduler:
        raise UsageError(f"--scheduler {args.scheduler}: expected an address like "
                         f"tcp://HOST:PORT")
    out = _writable_folder("--out", Path(args.out) if args.out
                           else Path("results") / f"study-{args.name}")
    res = studies.run_study(args.name, quick=args.quick, workers=args.workers,
                            scheduler=args.scheduler, out=out,
                            progress=console.progress("cases"))
    console.info(res.table_text)
    console.info(f"wrote {out}")
    return 0
