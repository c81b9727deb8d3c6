"""Every public function, class and method of equivsys.design has a numpydoc docstring whose
Parameters section names every parameter, with Returns (unless it returns None) and Examples."""

from __future__ import annotations

import importlib
import inspect
import re

import pytest

MODULES = [
    "kalman",
    "regulator",
    "setpoint",
    "compensator",
    "synthesis",
    "checks",
    "stability",
    "errors",
    "riccati",
]


def public_objects():
    for name in MODULES:
        mod = importlib.import_module(f"equivsys.design.{name}")
        assert mod.__doc__ and "eq" in mod.__doc__.lower() + "spec", name
        for attr in mod.__all__:
            obj = getattr(mod, attr)
            if inspect.isfunction(obj) or inspect.isclass(obj):
                if obj.__module__ != mod.__name__:
                    continue
                yield f"{name}.{attr}", obj
                if inspect.isclass(obj):
                    for meth_name, meth in vars(obj).items():
                        if inspect.isfunction(meth) and not meth_name.startswith("_"):
                            yield f"{name}.{attr}.{meth_name}", meth


def sections(doc: str) -> dict[str, str]:
    out, current = {}, None
    lines = inspect.cleandoc(doc).splitlines()
    for i, line in enumerate(lines):
        if i + 1 < len(lines) and re.fullmatch(r"-{3,}", lines[i + 1].strip()):
            current = line.strip()
            out[current] = ""
        elif current is not None:
            out[current] += line + "\n"
    return out


@pytest.mark.parametrize(("qualname", "obj"), list(public_objects()))
def test_numpydoc(qualname, obj):
    doc = obj.__doc__
    assert doc, f"{qualname}: no docstring"
    sec = sections(doc)
    if inspect.isclass(obj) and getattr(obj, "_fields", None):  # NamedTuple: fields documented
        params = list(obj._fields)
    elif inspect.isclass(obj) and not inspect.isfunction(obj.__init__):
        params = []  # inherited builtin constructor (exception classes)
    else:
        target = obj.__init__ if inspect.isclass(obj) else obj
        params = [p for p in inspect.signature(target).parameters if p not in ("self", "cls")]
    if params:
        assert "Parameters" in sec, f"{qualname}: no Parameters section"
        documented = set()
        for line in sec["Parameters"].splitlines():
            m = re.match(r"^(\S[^:]*?)\s*:", line)
            if m:
                documented.update(p.strip() for p in m.group(1).split(","))
        missing = [p for p in params if p not in documented]
        assert not missing, f"{qualname}: parameters not documented: {missing}"
    if inspect.isfunction(obj):
        ret = inspect.signature(obj).return_annotation
        if ret not in (None, "None"):
            assert "Returns" in sec, f"{qualname}: no Returns section"
    assert "Examples" in sec, f"{qualname}: no Examples section"
