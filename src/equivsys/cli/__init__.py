"""Command line: ``equivsys list | run | reproduce | study | identify`` (``python -m equivsys``).

One sub-parser per command (``_add_NAME``) and one function that carries it out
(``_cmd_NAME(args, console)``). Every user error is one line on stderr, ``equivsys: error:
...``, with exit status 2 (130 after Ctrl-C, 143 after SIGTERM); the library below never
prints.

One concern per module:

* ``cli.entry``: :func:`build_parser` and :func:`main` (exit statuses, a closed pipe);
* ``cli.console``: where the commands write, and :class:`Progress`;
* ``cli.args``: the parser with one-line errors, the option types, name and folder checks;
* ``cli.output``: the files of an output folder, a killed run's leftovers, ``--overwrite``;
* ``cli.listing``, ``cli.run``, ``cli.reproduce`` (``reproduce`` and ``study``),
  ``cli.identify``: one module per command.
"""

from equivsys.cli.args import MAX_SEED as MAX_SEED
from equivsys.cli.args import UsageError as UsageError
from equivsys.cli.console import Progress
from equivsys.cli.entry import COMMAND_NAMES as COMMAND_NAMES
from equivsys.cli.entry import build_parser, main
from equivsys.cli.reproduce import REPRODUCTIONS as REPRODUCTIONS
from equivsys.cli.run import _EXPLAINED as _EXPLAINED

__all__ = ["main", "build_parser", "Progress"]
