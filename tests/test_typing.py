"""The public API carries type hints (``make test`` runs mypy on them, configured in
pyproject.toml).

Public means what tests/test_docstrings.py walks: the functions and classes in a module's
``__all__`` and their public methods. Every parameter and every return is annotated, except in
the modules listed in ``INCOMPLETE`` (also excluded from mypy's error report in
pyproject.toml), whose annotations are not complete yet.
"""

import inspect
from pathlib import Path

import pytest

from test_docstrings import OBJECTS

ROOT = Path(__file__).resolve().parents[1]

INCOMPLETE = ("equivsys.controller", "equivsys.protocol", "equivsys.state", "equivsys.sim",
              "equivsys.scenarios", "equivsys.identify", "equivsys.design.compensator",
              "equivsys.supervise.merit", "equivsys.supervise.checks")


def missing_annotations(obj) -> list[str]:
    target = obj.__init__ if inspect.isclass(obj) else obj
    sig = inspect.signature(target)
    missing = [p.name for p in sig.parameters.values()
               if p.name not in ("self", "cls") and p.annotation is p.empty]
    if not inspect.isclass(obj) and sig.return_annotation is sig.empty:
        missing.append("return")
    return missing


CHECKED = [(q, o) for q, o in OBJECTS if not o.__module__.startswith(INCOMPLETE)
           and not (inspect.isclass(o) and (o.__init__ is object.__init__
                                           or hasattr(o, "__dataclass_fields__")
                                           or "__init__" not in vars(o)))]


@pytest.mark.parametrize("qualname, obj", CHECKED, ids=[q for q, _ in CHECKED])
def test_public_signature_is_annotated(qualname, obj):
    assert not missing_annotations(obj), f"{qualname}: no annotation for " \
                                         f"{missing_annotations(obj)}"


def test_the_check_covers_the_public_modules():
    modules = {o.__module__ for _, o in CHECKED}
    for m in ("equivsys.models", "equivsys.realize", "equivsys.design.synthesis",
              "equivsys.report.figures", "equivsys.cli.entry", "equivsys.cli.console",
              "equivsys.io", "equivsys.systems", "equivsys.studies", "equivsys.supervise.updates"):
        assert m in modules, m
    assert len(CHECKED) > 150


def test_package_is_marked_typed():
    assert (ROOT / "src" / "equivsys" / "py.typed").is_file()
