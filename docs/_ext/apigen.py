"""Generate the API reference pages from the package's ``__all__`` lists.

Every module under ``equivsys`` (private ``_name`` modules and ``__main__`` left out) that has
an ``__all__`` gets one page, ``api/<module>.rst``, with an autosummary table of its names and
one autodoc entry per name. A name re-exported by several modules (``equivsys.ArmaModel`` is
``equivsys.models.ArmaModel``) is described once, on the page of the module that defines it
when that module lists it, and referenced from the others, so Sphinx sees no duplicate
object descriptions.

Run by Sphinx at ``builder-inited`` (see ``docs/conf.py``); :func:`api_entries` is what
``tests/test_docs_api.py`` checks against the ``__all__`` lists.
"""

from __future__ import annotations

import importlib
import inspect
import pkgutil
from dataclasses import dataclass
from pathlib import Path

PACKAGE = "equivsys"


@dataclass(frozen=True)
class Entry:
    """One public name of one module: where it is described and with which directive."""

    module: str
    name: str
    directive: str  # autoclass, autofunction, autodata, automodule
    home: str  # the module whose page describes it


def public_modules(package: str = PACKAGE) -> list[str]:
    """Every importable non-private module of ``package`` that declares ``__all__``."""
    root = importlib.import_module(package)
    names = [package]
    for info in pkgutil.walk_packages(root.__path__, package + "."):
        parts = info.name.split(".")
        if any(p.startswith("_") for p in parts[1:]):
            continue
        names.append(info.name)
    out = []
    for name in sorted(names):
        try:
            mod = importlib.import_module(name)
        except ImportError:  # an optional dependency is missing
            continue
        if getattr(mod, "__all__", None):
            out.append(name)
    return out


def _directive(obj: object) -> str:
    if inspect.isclass(obj):
        return "autoclass"
    if inspect.isfunction(obj) or inspect.isbuiltin(obj):
        return "autofunction"
    if inspect.ismodule(obj):
        return "automodule"
    return "autodata"


def api_entries(package: str = PACKAGE) -> list[Entry]:
    """One :class:`Entry` per (module, name in its ``__all__``)."""
    modules = public_modules(package)
    listed = {m: list(importlib.import_module(m).__all__) for m in modules}
    entries = []
    homes: dict[int, str] = {}
    for m in modules:  # first pass: the defining module is the home when it lists the name
        mod = importlib.import_module(m)
        for name in listed[m]:
            obj = getattr(mod, name)
            if inspect.isclass(obj) or inspect.isfunction(obj):
                own = getattr(obj, "__module__", "")
                if own in listed and obj.__name__ in listed[own]:
                    homes.setdefault(id(obj), own)
    for m in modules:
        mod = importlib.import_module(m)
        for name in listed[m]:
            obj = getattr(mod, name)
            kind = _directive(obj)
            if kind in ("autoclass", "autofunction"):
                home = homes.setdefault(id(obj), m)
            else:
                home = m
            entries.append(Entry(m, name, kind, home))
    return entries


def _target(e: Entry) -> str:
    obj = getattr(importlib.import_module(e.module), e.name)
    if e.home != e.module and e.directive in ("autoclass", "autofunction"):
        return f"{e.home}.{obj.__name__}"
    return f"{e.module}.{e.name}"


def render(module: str, entries: list[Entry]) -> str:
    """The reST text of one module's page."""
    title = f"``{module}``"
    lines = [title, "=" * len(title), "", f".. automodule:: {module}", "   :no-members:", "",
             f".. currentmodule:: {module}", ""]
    own = [e for e in entries if e.home == module]
    other = [e for e in entries if e.home != module]
    if any(e.directive in ("autoclass", "autofunction") for e in own):
        lines += [".. autosummary::", ""]
        lines += [f"   {e.name}" for e in own if e.directive in ("autoclass", "autofunction")]
        lines.append("")
    if other:
        lines += ["Also available here (described where they are defined):", ""]
        for e in other:
            role = "class" if e.directive == "autoclass" else "func"
            lines.append(f"* :{role}:`{e.name} <{_target(e)}>`")
        lines.append("")
    data = [e for e in own if e.directive == "autodata"]
    code = [e for e in own if e.directive != "autodata"]
    for e in code + data:
        if e is (data[0] if data else None):
            lines += ["Constants", "---------", ""]
        if e.directive == "automodule":
            lines += [f"* :mod:`{e.module}.{e.name}`", ""]
            continue
        lines += [f".. {e.directive}:: {e.name}"]
        if e.directive == "autoclass":
            lines += ["   :members:", "   :show-inheritance:"]
        elif e.directive == "autodata":
            lines += ["   :no-value:"]
        lines.append("")
    return "\n".join(lines)


def write_pages(out: Path, package: str = PACKAGE) -> list[Path]:
    """Write ``out/<module>.rst`` for every public module and ``out/index.rst``; returns paths.

    Files whose text is unchanged are left alone, so Sphinx rebuilds only what changed.
    """
    out.mkdir(parents=True, exist_ok=True)
    entries = api_entries(package)
    modules = public_modules(package)
    written = []

    def put(path: Path, text: str) -> None:
        if not path.exists() or path.read_text() != text:
            path.write_text(text)
        written.append(path)

    for m in modules:
        put(out / f"{m}.rst", render(m, [e for e in entries if e.module == m]))
    index = ["API reference", "=============", "",
             "Every name in every public module's ``__all__``, one page per module.", "",
             ".. toctree::", "   :maxdepth: 1", ""]
    index += [f"   {m}" for m in modules]
    put(out / "index.rst", "\n".join(index) + "\n")
    for stale in out.glob("*.rst"):
        if stale not in written:
            stale.unlink()
    return written


def setup(app):  # pragma: no cover - exercised by the Sphinx build
    def generate(app):
        write_pages(Path(app.srcdir) / "api")

    app.connect("builder-inited", generate)
    return {"parallel_read_safe": True, "parallel_write_safe": True}
