"""The ``equivsys`` command itself: its parser (one sub-parser per command) and :func:`main`,
which turns every user error into one line on stderr and an exit status."""

from __future__ import annotations

import argparse
import os
import sys
import traceback

from equivsys.cli.args import UsageError, _Parser, _suggest
from equivsys.cli.console import _Console
from equivsys.cli.identify import _add_identify
from equivsys.cli.listing import _add_list
from equivsys.cli.reproduce import _add_reproduce, _add_study
from equivsys.cli.run import _add_run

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
