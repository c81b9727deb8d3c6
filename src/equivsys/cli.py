"""Command line: ``equivsys list | run | reproduce | study | identify`` (``python -m equivsys``).

One sub-parser per command (``_add_NAME``) and one function that carries it out
(``_cmd_NAME(args, console)``). Every user error is one line on stderr, ``equivsys: error:
...``, with exit status 2 (130 after Ctrl-C, 143 after SIGTERM); the library below never
prints.
"""

from __future__ import annotations

import argparse
import difflib
import importlib
import math
import os
import signal
import sys
import tempfile
import time
import traceback
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import IO, Any, NoReturn

__all__ = ["main", "build_parser", "Progress"]

#: reproduction target -> (module, function); each function takes the output folder and
#: returns the Markdown text it wrote.
REPRODUCTIONS = {
    "table-3.2": ("equivsys.reproduce.table_3_2", "table_3_2"),
    "table-4.1": ("equivsys.reproduce.tables_4", "table_4_1"),
    "table-4.2": ("equivsys.reproduce.tables_4", "table_4_2"),
    "table-6.1": ("equivsys.reproduce.table_6_1", "table_6_1"),
    "chapter-6": ("equivsys.reproduce.chapter6", "chapter_6"),
}


class UsageError(Exception):
    """A user error: reported as one line on stderr, exit status 2."""


# --------------------------------------------------------------------------- console output


class _Console:
    """Where the commands write: results on stdout, errors and progress on stderr.

    ``verbosity`` is 0 with ``--quiet`` (errors only), 1 by default, 2 with ``--verbose``.
    """

    def __init__(self, verbosity: int = 1, out: IO[str] | None = None,
                 err: IO[str] | None = None) -> None:
        self.verbosity = verbosity
        self.out = out if out is not None else sys.stdout
        self.err = err if err is not None else sys.stderr

    def info(self, text: str = "") -> None:
        if self.verbosity >= 1:
            print(text, file=self.out)

    def detail(self, text: str = "") -> None:
        if self.verbosity >= 2:
            print(text, file=self.out)

    def warn(self, text: str) -> None:
        """One line on stderr, ``equivsys: warning: ...`` (not with ``--quiet``)."""
        if self.verbosity >= 1:
            print(f"equivsys: warning: {' '.join(text.split())}", file=self.err)

    def progress(self, unit: str) -> Progress | None:
        return Progress(unit, stream=self.err) if self.verbosity >= 1 else None


def _fmt_duration(seconds: float) -> str:
    seconds = max(0, int(round(seconds)))
    h, rem = divmod(seconds, 3600)
    m, s = divmod(rem, 60)
    return f"{h}:{m:02d}:{s:02d}" if h else f"{m}:{s:02d}"


class Progress:
    """A one-line progress bar with rate and remaining time, for ``progress(k, n)`` hooks.

    Draws on a terminal only (nothing when ``stream`` is not a TTY, so logs and pipes stay
    clean), at most every ``min_interval`` seconds and always at the end.

    Parameters
    ----------
    unit : str
        What is counted (``"samples"``, ``"cases"``).
    stream : file, optional
        Where to draw (default ``sys.stderr``).
    clock : callable, optional
        Monotonic clock in seconds (default :func:`time.monotonic`).
    min_interval : float
        Seconds between redraws.
    force : bool
        Draw even when ``stream`` is not a terminal.

    Examples
    --------
    >>> import io
    >>> ticks = iter([0.0, 2.0])
    >>> buf = io.StringIO()
    >>> bar = Progress("samples", stream=buf, clock=lambda: next(ticks), force=True)
    >>> bar(0, 100); bar(50, 100)
    >>> buf.getvalue().split("\\r")[-1].split("] ")[1].rstrip()
    ' 50%  50/100 samples  25 samples/s  ETA 0:02'
    """

    def __init__(self, unit: str, stream: IO[str] | None = None,
                 clock: Callable[[], float] = time.monotonic, min_interval: float = 0.2,
                 force: bool = False) -> None:
        self.unit = unit
        self.stream = stream if stream is not None else sys.stderr
        self.clock = clock
        self.min_interval = min_interval
        isatty = getattr(self.stream, "isatty", None)
        self.enabled = force or bool(isatty and isatty())
        self._start: tuple[float, int] | None = None
        self._last = -math.inf

    def __call__(self, k: int, n: int) -> None:
        """Report ``k`` of ``n`` done.

        Parameters
        ----------
        k : int
            Units done.
        n : int
            Units in all.
        """
        if not self.enabled or n <= 0:
            return
        now = self.clock()
        if self._start is None:
            self._start = (now, k)
        if k < n and now - self._last < self.min_interval:
            return
        self._last = now
        t0, k0 = self._start
        width = 30
        done = int(width * k / n)
        line = f"\r[{'#' * done}{'.' * (width - done)}] {100 * k // n:3d}%  {k}/{n} {self.unit}"
        if now > t0 and k > k0:
            rate = (k - k0) / (now - t0)
            line += f"  {rate:,.0f} {self.unit}/s  ETA {_fmt_duration((n - k) / rate)}"
        self.stream.write(line.ljust(90))
        if k >= n:
            self.stream.write("\n")
        self.stream.flush()


# --------------------------------------------------------------------------- argument checks


class _Parser(argparse.ArgumentParser):
    """argparse with one-line errors (no usage block) and a pointer to ``--help``."""

    def error(self, message: str) -> NoReturn:
        self.exit(2, f"{self.prog}: error: {message} (see '{self.prog} --help')\n")


#: ``equivsys.scenarios.schema.MAX_SEED``, written out so that the command line starts without
#: importing the scenarios package (and numba); tests/reliability/test_seed_range.py checks both.
MAX_SEED = (1 << 63) - 1


def _int_at_least(low: int, high: int | None = None) -> Callable[[str], int]:
    def parse(text: str) -> int:
        want = f">= {low}" if high is None else \
            f"from {low} to {'2**63 - 1' if high == MAX_SEED else high}"
        try:
            value = int(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"expected an integer {want}, got {text!r}") \
                from None
        if value < low or (high is not None and value > high):
            raise argparse.ArgumentTypeError(f"expected an integer {want}, got {value}")
        return value

    return parse


def _positive_seconds(text: str) -> float:
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(
            f"expected a number of seconds > 0, got {text!r}") from None
    if not (math.isfinite(value) and value > 0):
        raise argparse.ArgumentTypeError(f"expected a number of seconds > 0, got {text}")
    return value


def _suggest(name: str, choices: Sequence[str]) -> str:
    """`` (did you mean 'x'?)`` for a misspelt name, or an empty string."""
    close = [repr(c) for c in difflib.get_close_matches(name, list(choices), n=3, cutoff=0.6)]
    if not close:
        return ""
    return "; did you mean " + (" or ".join(close) if len(close) < 3 else
                                f"{', '.join(close[:-1])} or {close[-1]}") + "?"


def _check_name(kind: str, name: str, choices: Sequence[str]) -> None:
    if name not in choices:
        raise UsageError(f"unknown {kind} {name!r}{_suggest(name, choices)} "
                         f"('equivsys list' shows them all)")


def _writable_folder(option: str, path: Path) -> Path:
    """Create ``path`` (a folder) if needed and check that files can be written in it; a
    folder holding a run's checkpoint is refused (only ``run --resume`` writes there)."""
    if option != "--resume" and (path / "checkpoint.state").exists():
        raise UsageError(f"{option} {path}: holds the checkpoint of an interrupted run; "
                         f"continue it with 'equivsys run --resume {path}' or choose another "
                         "folder")
    existing = path
    while not existing.exists() and existing != existing.parent:
        existing = existing.parent
    if existing.exists() and not existing.is_dir():
        what = "is a file," if existing == path else f"is inside {existing}, a file,"
        raise UsageError(f"{option} {path}: {what} not a folder")
    try:
        path.mkdir(parents=True, exist_ok=True)
        with tempfile.TemporaryFile(dir=path):
            pass
    except OSError as exc:
        reason = exc.strerror or type(exc).__name__
        raise UsageError(f"{option} {path}: cannot write files there ({reason})") from None
    return path


# --------------------------------------------------------------------------- list


def _add_list(sub: Any, common: argparse.ArgumentParser) -> None:
    p = sub.add_parser("list", parents=[common], help="built-in scenarios, reproductions and "
                       "studies")
    p.set_defaults(func=_cmd_list)


def _cmd_list(args: argparse.Namespace, console: _Console) -> int:
    from equivsys.scenarios import builtin_scenarios, load_scenario
    from equivsys.studies import get_study, list_studies

    console.info("scenarios (equivsys run NAME):")
    for name in builtin_scenarios():
        sc = load_scenario(name)
        console.info(f"  {name:36s} {sc.data.get('description', '')}")
    console.info("reproductions (equivsys reproduce TARGET):")
    for target in [*REPRODUCTIONS, "all"]:
        console.info(f"  {target}")
    console.info("studies (equivsys study NAME):")
    for name in list_studies():
        st = get_study(name)
        console.info(f"  {name:36s} Fig {st.figure}: {st.title}")
    return 0


# --------------------------------------------------------------------------- run

#: Metrics the run summary explains, in order: key -> (short name, what it means).
_EXPLAINED = {
    "alpha": ("alpha", "final denominator estimate"),
    "beta": ("beta", "final numerator estimate"),
    "ep": ("e_p [%]", "parameter error against the exact ZOH model (eq 3.7); 0 is exact"),
    "sigma_c": ("sigma_c [–]", "command-following error RMS(y_com - y) / "
                "{sigma_c_normalization} (eq 5.34); 0 is perfect"),
    "closed_loop_stable": ("loop stable", "the record did not diverge (no loss of control, |y| "
                           "within y_limit, no growing tracking error at the end)"),
    "final_loop_stable": ("final loop stable", "the last compensator with the plant: all "
                          "closed-loop poles inside the unit circle (largest |z| = "
                          "{closed_loop_max_abs_z:.4f})"),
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


_UNITS = {"": 1, "K": 1024, "M": 1024 ** 2, "G": 1024 ** 3, "T": 1024 ** 4}


def _size(text: str) -> int:
    t = text.strip().upper().removesuffix("B").removesuffix("I")
    unit = t[-1:] if t[-1:] in _UNITS and t[-1:] else ""
    try:
        value = float(t[:-1] if unit else t) * _UNITS[unit]
    except ValueError:
        raise argparse.ArgumentTypeError(
            f"expected a size such as 4G, 500M or 100000 (bytes), got {text!r}") from None
    if not (math.isfinite(value) and value > 0):
        raise argparse.ArgumentTypeError(f"expected a size > 0, got {text!r}")
    return int(value)


def _fmt_size(n: float) -> str:
    for unit in ("T", "G", "M", "K"):
        if n >= _UNITS[unit]:
            return f"{n / _UNITS[unit]:.3g}{unit}"
    return f"{int(n)}B"


#: Names of a run folder's own files (besides the figures listed in summary.json).
_RUN_FILES = ("summary.json", "timeseries.csv", "parameters.csv")


def _own_files(out: Path) -> dict[str, list[str]]:
    """The files equivsys wrote in ``out``, by what wrote them: ``"another run"`` (the names
    ``summary.json`` lists, or the known names) and ``"an identify result"`` (those
    ``fit.json`` lists, or the names :data:`equivsys.fit_file.FILES`), each list starting
    with the file that lists the others; kinds with no file there are left out."""
    import json

    from equivsys.fit_file import FILES

    found = {}
    for what, index, known in (("another run", "summary.json", _RUN_FILES),
                               ("an identify result", "fit.json", FILES)):
        names = {n for n in known if (out / n).is_file()}
        try:
            listed = json.loads((out / index).read_text(encoding="utf-8"))
        except (OSError, ValueError):
            listed = None
        if isinstance(listed, dict):
            for key in ("files", "figures"):
                for n in listed.get(key) or ():
                    if (isinstance(n, str) and n and "/" not in n and os.sep not in n
                            and n not in (".", "..") and (out / n).is_file()):
                        names.add(n)
        if names:  # the file that lists the others first: it says what the folder holds
            found[what] = sorted(names, key=lambda n: (n != index, n))
    return found


def _leftovers(out: Path) -> list[Path]:
    """Temporary files and staging folders that a killed equivsys left in ``out``."""
    from equivsys.io import STAGING_PREFIX, is_leftover

    found = []
    for p in out.iterdir() if out.is_dir() else ():
        if not is_leftover(p.name) or p.is_symlink():
            continue
        if p.is_dir() if p.name.startswith(STAGING_PREFIX) else p.is_file():
            found.append(p)
    return found


def _clear(paths: list[Path]) -> None:
    import shutil

    for p in paths:
        if p.is_dir():
            shutil.rmtree(p, ignore_errors=True)
        else:
            p.unlink(missing_ok=True)


def _check_out(out: Path, overwrite: bool) -> list[Path]:
    """Refuse an output folder (``run --out``, ``identify --out``) that holds a checkpoint,
    or another run's or identify's files unless ``overwrite``; the files to remove (those
    equivsys wrote there, and a killed equivsys's leftovers)."""
    from equivsys.scenarios.runner import CHECKPOINT

    if (out / CHECKPOINT).exists():
        raise UsageError(f"--out {out}: holds the checkpoint of an interrupted run; continue "
                         f"it with 'equivsys run --resume {out}' (a folder with a checkpoint "
                         f"is never replaced: delete {CHECKPOINT} to discard it)")
    found = _own_files(out) if out.is_dir() else {}
    files = list(dict.fromkeys(n for names in found.values() for n in names))
    if files and not overwrite:
        raise UsageError(f"--out {out}: holds {' and '.join(found)} ({', '.join(files[:3])}"
                         f"{', ...' if len(files) > 3 else ''}); pass --overwrite to replace "
                         "it, or choose another folder")
    return [out / n for n in files] + _leftovers(out)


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
    for key, (short, what) in _EXPLAINED.items():
        if key not in m or m[key] is None:
            continue
        v = m[key]
        text = ("yes" if v else "NO") if isinstance(v, bool) else (
            f"{v:.4g}" if isinstance(v, float) else str(v))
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
    if res.events:
        kinds = ", ".join(f"{e.get('kind', 'event')} at {e['t']:.4g}" for e in res.events[:6])
        more = f" and {len(res.events) - 6} more" if len(res.events) > 6 else ""
        console.info(f"  {'events':{w}s} {len(res.events):>9d}   {kinds}{more} ({tu})")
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


# --------------------------------------------------------------------------- reproduce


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


def _stamps(folder: Path) -> dict[Path, int]:
    """Modification time (ns) of every file under ``folder``."""
    return {p: p.stat().st_mtime_ns for p in folder.rglob("*") if p.is_file()}


def _wrote(folder: Path, before: dict[Path, int]) -> str:
    """``wrote DIR: a, b, sub/c``: the files under ``folder`` new or changed since ``before``."""
    now = _stamps(folder)
    names = sorted(str(p.relative_to(folder)) for p, t in now.items()
                   if before.get(p) != t and not p.name.startswith("."))
    return f"wrote {folder}: {', '.join(names) if names else 'no new files'}"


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


# --------------------------------------------------------------------------- identify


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


# --------------------------------------------------------------------------- parser, main

_COMMANDS = (_add_list, _add_run, _add_reproduce, _add_study, _add_identify)
#: The sub-commands, as typed.
COMMAND_NAMES = ("list", "run", "reproduce", "study", "identify")


def build_parser() -> argparse.ArgumentParser:
    """The argument parser of the ``equivsys`` command.

    Returns
    -------
    argparse.ArgumentParser
        Parser with the ``list``, ``run``, ``reproduce`` and ``study`` sub-commands and the
        ``--version``, ``--quiet`` and ``--verbose`` options (accepted before or after the
        command).

    Examples
    --------
    >>> build_parser().parse_args(["run", "first-order-demo", "-q"]).quiet
    True
    """
    import equivsys

    # -q / -v after the command too; SUPPRESS keeps a sub-parser from resetting the value
    # given before the command
    common = argparse.ArgumentParser(add_help=False)
    verbosity = common.add_mutually_exclusive_group()
    verbosity.add_argument("-q", "--quiet", action="store_true", default=argparse.SUPPRESS,
                           help="print errors only")
    verbosity.add_argument("-v", "--verbose", action="store_true", default=argparse.SUPPRESS,
                           help="run, identify: print every metric and the timings; "
                                "reproduce: the time of each target")
    p = _Parser(prog="equivsys", parents=[common],
                description="On-line equivalent system identification for adaptive control "
                            "(S. M. Sliwa, 1984): run the thesis's scenarios, reproduce its "
                            "tables and figures, run its parameter studies.")
    p.add_argument("--version", action="version",
                   version=f"equivsys {equivsys.__version__}")
    sub = p.add_subparsers(dest="command", metavar="COMMAND", parser_class=_Parser)
    for add in _COMMANDS:
        add(sub, common)
    return p


def _reader_gone() -> int:
    """Point stdout at /dev/null (so the interpreter's final flush cannot fail) and return
    141, the status of a process ended by SIGPIPE."""
    try:
        devnull = os.open(os.devnull, os.O_WRONLY)
        os.dup2(devnull, sys.stdout.fileno())
    except (OSError, ValueError):
        pass
    return 141


def main(argv: list[str] | None = None) -> int:
    """Entry point of the ``equivsys`` command.

    Parameters
    ----------
    argv : list of str, optional
        Arguments (default ``sys.argv[1:]``).

    Returns
    -------
    int
        Exit status: 0 on success, 2 for a user error (one line on stderr), 130 after Ctrl-C
        (SIGINT) and 143 after SIGTERM (a closed-loop run then leaves a checkpoint).
    """
    from equivsys.scenarios import ScenarioError
    from equivsys.state import StateFileError

    parser = build_parser()
    argv = sys.argv[1:] if argv is None else list(argv)
    word = next((a for a in argv if not a.startswith("-")), None)
    commands = list(COMMAND_NAMES)
    if word is not None and word not in commands:  # the options before a command take no value
        print(f"equivsys: error: unknown command {word!r}{_suggest(word, commands)} "
              f"(commands: {', '.join(commands)}; see 'equivsys --help')", file=sys.stderr)
        return 2
    args = parser.parse_args(argv)
    quiet, verbose = getattr(args, "quiet", False), getattr(args, "verbose", False)
    console = _Console(0 if quiet else 2 if verbose else 1)
    if args.command is None:
        print("equivsys: error: expected a command: list, run, reproduce, study or identify "
              "(see 'equivsys --help')", file=console.err)
        return 2
    try:
        status = int(args.func(args, console))
        sys.stdout.flush()  # a closed pipe shows here, not at the interpreter's exit
        return status
    except BrokenPipeError:  # `equivsys ... | head`: the reader has gone; stop quietly
        return _reader_gone()
    except (UsageError, ScenarioError, StateFileError) as exc:
        message = str(exc)
    except (ValueError, OSError) as exc:  # a documented check of the library; a file error
        if verbose:
            traceback.print_exc(file=console.err)
        filename = getattr(exc, "filename", None)
        where = f"{filename}: " if filename else ""
        message = f"{where}{getattr(exc, 'strerror', None) or exc}"
    except KeyboardInterrupt:
        print("equivsys: interrupted", file=console.err)
        return 130
    print(f"equivsys: error: {' '.join(message.split())}", file=console.err)
    return 2


if __name__ == "__main__":  # pragma: no cover
    raise SystemExit(main())
