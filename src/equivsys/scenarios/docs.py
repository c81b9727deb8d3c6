"""Generate ``docs/scenarios.md`` from the schema (a test keeps the two in step)."""

from __future__ import annotations

import dataclasses
from typing import Any

from equivsys.scenarios.loader import builtin_scenarios, load_scenario
from equivsys.scenarios.schema import SCHEMA, Key, Table
from equivsys.supervise.config import SupervisorConfig

__all__ = ["schema_markdown"]

#: The objects named by ``Table.defaults_in`` whose defaults can be listed (dataclasses).
_DEFAULT_OWNERS: dict[str, Any] = {
    "equivsys.supervise.config.SupervisorConfig": SupervisorConfig,
}


def _toml(v: Any) -> str:
    """A default as it is written in a scenario file (empty: no default)."""
    if v is None:
        return ""
    if isinstance(v, bool):
        return f"`{str(v).lower()}`"
    return f"`{v!r}`"


def _key_line(name: str, k: Key, default: Any = None) -> str:
    req = ("required" if k.required else
           f"required unless [{k.required_unless}]" if k.required_unless else "optional")
    extra = f"; one of {', '.join(repr(c) for c in k.choices)}" if k.choices else ""
    cons = "; > 0" if k.positive else ("; >= 0" if k.nonneg else "")
    if k.max_abs is not None:
        cons += f"; magnitude <= {k.max_abs:g}"
    shown = "" if k.required or k.required_unless else _toml(default)
    return f"| `{name}` | {k.kind} | {req}{extra}{cons} | {shown} | {k.doc} |"


def _owner_defaults(table: Table) -> dict[str, Any]:
    owner = _DEFAULT_OWNERS.get(table.defaults_in)
    if owner is None:
        return {}
    return {f.name: f.default for f in dataclasses.fields(owner)
            if f.default is not dataclasses.MISSING}


def schema_markdown() -> str:
    """The scenario file reference as Markdown.

    Returns
    -------
    str
        One table per TOML table of :data:`~equivsys.scenarios.schema.SCHEMA` with each key's
        kind, constraints, default and meaning, then the list of built-in scenarios.

    Examples
    --------
    >>> schema_markdown().startswith("# Scenario files")
    True
    """
    header = ["| key | kind | | default | meaning |", "|---|---|---|---|---|"]
    out = ["# Scenario files", "",
           "Generated from `equivsys/scenarios/schema.py` by "
           "`python -c \"from equivsys.scenarios.docs import schema_markdown as s; "
           "print(s(), end='')\" > docs/scenarios.md`; `tests/scenarios/test_docs.py` checks it is "
           "current.", "",
           "A scenario is a TOML file, data only (loading never executes code). Unknown keys "
           "are errors; every error names the file, the key and what was expected. Matrices "
           "are lists of rows.", "",
           "An absent key takes the default shown (declared once, in the schema, and read by "
           "the builders of `equivsys.scenarios.build` through "
           "`equivsys.scenarios.loader.option`); an empty default means the key is off, or "
           "derived from other keys as its meaning says. The `[supervisor]` defaults are those "
           "of `equivsys.supervise.config.SupervisorConfig`, the `[probe]` defaults those of "
           "`equivsys.probe.probe_schedule`.", "", "## Top-level keys", "", *header]
    tables = []
    for name, spec in SCHEMA.items():
        if isinstance(spec, Table):
            tables.append((name, spec))
        else:
            out.append(_key_line(name, spec, spec.default))
    for name, spec in tables:
        need = (" (required)" if spec.required else
                f" (required unless [{spec.required_unless}])" if spec.required_unless else "")
        out += ["", f"## [{name}]", "", spec.doc + need, ""]
        if spec.defaults_in:
            out += [f"Defaults: those of `{spec.defaults_in}`.", ""]
        owner = _owner_defaults(spec)
        out += header
        out += [_key_line(k, v, owner.get(k, v.default)) for k, v in spec.keys.items()]
    out += ["", "## Built-in scenarios", "", "| name | description |", "|---|---|"]
    for n in builtin_scenarios():
        out.append(f"| `{n}` | {load_scenario(n).data.get('description', '')} |")
    return "\n".join(out) + "\n"
