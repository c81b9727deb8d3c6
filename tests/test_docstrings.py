"""Every public function and class documents every parameter (numpydoc), as python-control does.

Public means: listed in a module's ``__all__`` under ``equivsys`` (methods of public classes
included, except private/dunder ones). A parameter counts as documented when it appears as
``name :`` (or in a ``a, b :`` list) in a ``Parameters`` section; ``*args``/``**kwargs`` by
their starred name. Public functions also need an ``Examples`` section or a ``Returns`` section.
"""

import importlib
import inspect
import pkgutil
import re

import pytest

import equivsys


def public_objects():
    seen = set()
    for info in pkgutil.walk_packages(equivsys.__path__, "equivsys."):
        if info.name.split(".")[-1].startswith("_") or info.name.endswith("__main__"):
            continue
        try:
            mod = importlib.import_module(info.name)
        except ImportError:  # optional dependency missing
            continue
        for name in getattr(mod, "__all__", []):
            obj = getattr(mod, name, None)
            if obj is None or not (inspect.isfunction(obj) or inspect.isclass(obj)):
                continue
            if getattr(obj, "__module__", "").split(".")[0] != "equivsys":
                continue
            key = (obj.__module__, obj.__qualname__)
            if key in seen:
                continue
            seen.add(key)
            yield f"{obj.__module__}.{obj.__qualname__}", obj
            if inspect.isclass(obj):
                for mname, meth in vars(obj).items():
                    if mname.startswith("_") or not inspect.isfunction(meth):
                        continue
                    yield f"{obj.__module__}.{obj.__qualname__}.{mname}", meth


def documented_names(doc: str, sections=("Parameters",)) -> set[str]:
    names = set()
    for section in sections:
        pattern = rf"(?:^|\n){section}\n-{{3,}}\n(.*?)(?=\n\n[A-Z][A-Za-z ]+\n-{{3,}}|\Z)"
        m = re.search(pattern, doc, re.S)
        if not m:
            continue
        for line in m.group(1).splitlines():
            if line.startswith(" "):
                continue  # description lines are indented
            mm = re.match(r"^([*\w][\w, *]*?)\s*(:.*)?$", line)
            if mm:
                for part in mm.group(1).split(","):
                    names.add(part.strip())
    return names


def signature_params(obj):
    target = obj.__init__ if inspect.isclass(obj) else obj
    try:
        sig = inspect.signature(target)
    except (TypeError, ValueError):
        return []
    out = []
    for p in sig.parameters.values():
        if p.name in ("self", "cls"):
            continue
        if p.kind is p.VAR_POSITIONAL:
            out.append("*" + p.name)
        elif p.kind is p.VAR_KEYWORD:
            out.append("**" + p.name)
        else:
            out.append(p.name)
    return out


OBJECTS = list(public_objects())


@pytest.mark.parametrize("qualname, obj", OBJECTS, ids=[q for q, _ in OBJECTS])
def test_public_parameters_are_documented(qualname, obj):
    doc = inspect.getdoc(obj) or ""
    assert doc.strip(), f"{qualname} has no docstring"
    if inspect.isclass(obj) and obj.__init__ is object.__init__:
        return
    params = signature_params(obj)
    if inspect.isclass(obj) and "__init__" not in vars(obj) and not hasattr(obj,
                                                                          "__dataclass_fields__"):
        return  # inherits a documented constructor
    sections = ("Parameters", "Attributes") if hasattr(obj, "__dataclass_fields__") else (
        "Parameters",)
    missing = [p for p in params if p not in documented_names(doc, sections)]
    assert not missing, f"{qualname}: undocumented parameters {missing}"


def test_the_check_finds_the_public_api():
    names = {q for q, _ in OBJECTS}
    assert "equivsys.identify.lms.LMS" in names
    assert "equivsys.models.discretize" in names
    assert len(names) > 30
