"""docs/scenarios.md is generated from the schema and must be current."""

from pathlib import Path

from equivsys.scenarios.docs import schema_markdown


def test_docs_scenarios_md_is_current():
    path = Path(__file__).resolve().parents[2] / "docs" / "scenarios.md"
    assert path.read_text() == schema_markdown(), (
        "regenerate docs/scenarios.md (see its first lines)")
