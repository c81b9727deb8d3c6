"""Generate ``docs/scenarios.md`` from the schema (a test keeps the two in step)."""

from __future__ import annotations

from equivsys.scenarios.loader import builtin_scenarios, load_scenario
from equivsys.scenarios.schema import SCHEMA, Key, Table

__all__ = ["schema_markdown"]


def _key_line(name: str, k: Key) -> str:
    req = "required" if k.required else "optional"
    extra = f"; one of {', '.join(repr(c) for c in k.choices)}" if k.choices else ""
    cons = "; > 0" if k.positive else ("; >= 0" if k.nonneg else "")
    return f"| `{name}` | {k.kind} | {req}{extra}{cons} | {k.doc} |"


def schema_markdown() -> str:
    """The scenario file reference as Markdown.

    Returns
    -------
    str
        One table per TOML table of :data:`~equivsys.scenarios.schema.SCHEMA`, then the list of
        built-in scenarios.

    Examples
    --------
    >>> schema_markdown().startswith("# Scenario files")
    True
    """
    out = ["# Scenario files", "",
           "Generated from `equivsys/scenarios/schema.py` by "
           "`python -c \"from equivsys.scenarios.docs import schema_markdown as s; "
           "print(s())\" > docs/scenarios.md`; `tests/scenarios/test_docs.py` checks it is "
           "current.", "",
           "A scenario is a TOML file, data only (loading never executes code). Unknown keys "
           "are errors; every error names the file, the key and what was expected. Matrices "
           "are lists of rows.", "", "## Top-level keys", "",
           "| key | kind | | meaning |", "|---|---|---|---|"]
    tables = []
    for name, spec in SCHEMA.items():
        if isinstance(spec, Table):
            tables.append((name, spec))
        else:
            out.append(_key_line(name, spec))
    for name, spec in tables:
        out += ["", f"## [{name}]", "", spec.doc + (" (required)" if spec.required else ""), "",
                "| key | kind | | meaning |", "|---|---|---|---|"]
        out += [_key_line(k, v) for k, v in spec.keys.items()]
    out += ["", "## Built-in scenarios", "", "| name | description |", "|---|---|"]
    for n in builtin_scenarios():
        out.append(f"| `{n}` | {load_scenario(n).data.get('description', '')} |")
    return "\n".join(out) + "\n"
