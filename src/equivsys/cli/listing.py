"""``equivsys list``: the built-in scenarios, reproductions and studies."""

from __future__ import annotations

import argparse
from typing import Any

from equivsys.cli.console import _Console
from equivsys.cli.reproduce import REPRODUCTIONS


def _add_list(sub: Any, common: argparse.ArgumentParser) -> None:
    p = sub.add_parser("list", parents=[common], help="built-in scenarios, reproductions and "
                       "studies")
    p.set_defaults(func=_cmd_list)


def _cmd_list(args: argparse.Namespace, console: _Console) -> int:
    from importlib import resources

    from equivsys.scenarios import builtin_scenarios, load_scenario
    from equivsys.studies import get_study, list_studies

    folder = resources.files("equivsys.scenarios")
    console.info(f"scenarios (equivsys run NAME; the files NAME.toml are in {folder}, copy one "
                 "to make your own):")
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
