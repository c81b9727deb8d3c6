"""Straight-line kernels generated from the per-sample formulas' own source.

Each per-sample formula of equivsys (the compensator's eqs 6.6/6.7, the LMS update of eqs
2.38/2.40 and 2.69/2.73, the plant's hold, the sensor, the running RMS of eqs 5.31-5.34) is
written once, as an ordinary numba function with explicit loops over the small dimensions
(states, inputs, outputs, lags). The generic kernels call those functions. For small sizes,
:func:`generate` produces a *specialized* kernel from the same source: every loop over a
dimension known at generation time is unrolled, every element of a small array becomes a local
scalar (so the compiler keeps the state in registers), calls to other formulas are inlined, and
whatever is known (sizes, constant flags) is folded. The statements are those of the formula, in
its order and with its parenthesization, and numba compiles without fast-math, so a specialized
kernel is bit-identical to the generic one -- there is one source of each formula, and the
specialized code is derived from it.

The generator understands a small, explicit subset of Python: assignments to names and to
array elements, augmented assignments, ``for`` loops over ``range``, ``if``/``else``,
conditional expressions, arithmetic, comparisons, ``math``/``numpy`` scalar functions, calls to
other formulas and to the compiled-step protocol (:mod:`equivsys.protocol`). Anything else is a
:class:`CodegenError`, never silently different code.

:func:`load_module` turns generated source into an importable module: it is written to a
private per-user cache directory (the rules of :mod:`equivsys._cachedir`: created 0700; a
directory or file that is group- or world-writable or owned by another user is refused), and
the module is compiled from the generated source itself, after the file's bytes were found
equal to it (numba's cache keys on the file), so a planted file is never executed. When no
safe directory is available the module is compiled in memory (without numba's disk cache);
there is no shared fallback directory.
"""

from __future__ import annotations

import ast
import hashlib
import inspect
import math
import os
import sys
import tempfile
import textwrap
import threading
import types
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any, NamedTuple, TypeGuard, TypeVar

import numpy as np

from equivsys._cachedir import kernel_dir, private_dir, safe_file

__all__ = ["CodegenError", "Scalars", "ArrayRef", "Elem", "Expr", "Const", "Fields", "Binding",
           "formula", "outlined", "generate", "generate_body", "load_module", "kernel_dir",
           "fixed_size", "scratch_fields", "scratch_spec", "state_binding", "signature", "protocol"]


class CodegenError(Exception):
    """A formula uses a construct the generator does not handle."""


# ---------------------------------------------------------------------------------------------
# bindings: what a parameter (or a free name) of a formula stands for
# ---------------------------------------------------------------------------------------------

@dataclass
class Scalars:
    """An array whose elements become local scalars ``{name}{i}_{j}``.

    ``load``/``store``: expression templates to load the elements at entry and store them
    before each return, with ``{idx}`` for the index tuple text, ``{flat}`` for the C-order
    flat index and ``{pos}`` for ``offset + flat`` (a packed buffer); ``const``: known element
    values (folded).
    """

    name: str
    shape: tuple
    load: str | None = None
    store: str | None = None
    const: np.ndarray | None = None
    offset: int = 0

    def local(self, idx: tuple) -> str:
        return self.name + "_".join(str(i) for i in idx)


@dataclass
class ArrayRef:
    """An array kept as an array: element access is emitted as ``expr[idx]``.

    ``prefix``: index expressions put in front (``ArrayRef("Y", prefix=("k",))`` makes the
    row ``Y[k]`` of a record: element ``l`` is ``Y[k, l]``, with no view created).
    """

    expr: str
    shape: tuple = ()
    prefix: tuple = ()


@dataclass
class Elem:
    """An array whose element ``idx`` is the expression ``fn(*idx)``."""

    fn: Callable
    shape: tuple


@dataclass
class Expr:
    """A scalar bound to a run-time expression."""

    expr: str


@dataclass
class Const:
    """A value known at generation time."""

    value: object


@dataclass
class Fields:
    """A NamedTuple (a compiled state): its fields, in order, each with a binding.

    ``root``: when set, the kernel's prologue unpacks the tuple ``root`` into the locals
    ``locals`` (one per field, in order) once, so that the compiled code indexes local arrays
    (reading ``state.field`` inside a loop costs numba a reference-count pair per access).
    ``fresh``: locals replaced by new arrays of the same shape after unpacking (scratch the
    kernel allocates itself, so that the compiler knows they alias nothing).
    """

    cls: type
    fields: dict = field(default_factory=dict)
    root: str | None = None
    locals: tuple = ()
    fresh: tuple = ()
    value: Any = None


#: What a name of a formula may be bound to (the values of ``generate``'s ``bindings``).
Binding = Scalars | ArrayRef | Elem | Expr | Const | Fields
_F = TypeVar("_F")

_FIXED: dict[type, tuple] = {}
_SCRATCH: dict[type, dict] = {}


def fixed_size(cls: type[NamedTuple], *fields: str) -> None:
    """Declare fields of the compiled-state class ``cls`` whose size the class fixes.

    Generated code binds them to local scalars (read at the top, stored before each return).

    Parameters
    ----------
    cls : type
        A NamedTuple class.
    *fields : str
        Field names.
    """
    bad = set(fields) - set(cls._fields)
    if bad:
        raise ValueError(f"fields: {sorted(bad)} are not fields of {cls.__name__}")
    _FIXED[cls] = tuple(fields)


def scratch_fields(cls: type, spec: dict) -> None:
    """Declare the scratch arrays of ``cls`` that a compiled loop may allocate itself.

    Parameters
    ----------
    cls : type
        A NamedTuple class.
    spec : dict
        As the ``scalars`` argument of :func:`state_binding` (``field -> "fresh"``, or a
        dict for a nested state).
    """
    _SCRATCH[cls] = dict(spec)


def scratch_spec(cls: type) -> dict | None:
    """The scratch declaration of ``cls`` (:func:`scratch_fields`), or None.

    Parameters
    ----------
    cls : type
        A NamedTuple class.

    Returns
    -------
    dict or None
        The declaration.
    """
    return _SCRATCH.get(cls)


def state_binding(value: Any, root: str, scalars: dict[str, Any] | None = None,
                  memo: dict[int, Any] | None = None) -> Fields:
    """Bindings for the compiled state ``value`` (a NamedTuple of arrays, nested allowed).

    Every array becomes a local unpacked once at the kernel's top (:class:`Fields`); the fields
    named in ``scalars``, and those declared with :func:`fixed_size` (arrays whose size the
    class fixes, such as counters), become local scalars instead. An array that
    appears twice (in ``memo``, shared by the calls of one kernel) gets one binding.

    Parameters
    ----------
    value : NamedTuple
        An instance (its arrays' shapes size the scalars; other shapes stay run-time).
    root : str
        The expression of the tuple in the kernel (a parameter's name).
    scalars : dict, optional
        ``field -> (prefix, mode)`` for the arrays whose elements become locals named
        ``prefix{i}_{j}``: ``mode`` ``"load"`` (read at the top), ``"state"`` (read at the top
        and stored back before each return) or ``"scratch"`` (neither); ``field -> dict`` for
        a nested state; ``field -> binding`` (any binding object) to use as given;
        ``field -> "fresh"`` for a scratch array the kernel allocates itself.
    memo : dict, optional
        ``id(array) -> binding`` of the arrays bound so far (filled in).

    Returns
    -------
    Fields
        The binding.
    """
    scalars = dict(scalars or {})
    memo = {} if memo is None else memo
    cls = type(value)
    for name in _FIXED.get(cls, ()):
        scalars.setdefault(name, (f"{root.replace('.', '_')}_{name}_", "state"))
    safe = root.replace(".", "_")
    fields, names, fresh = {}, [], []
    for name in cls._fields:
        v = getattr(value, name)
        local = f"{safe}_{name}"
        names.append(local)
        spec = scalars.get(name)
        if isinstance(v, np.ndarray) and id(v) in memo:
            fields[name] = memo[id(v)]  # the same array as another field: the same binding
            continue
        if spec == "fresh":
            fresh.append(local)
            spec = None
        if isinstance(v, tuple) and hasattr(v, "_fields"):
            fields[name] = state_binding(v, local, spec if isinstance(spec, dict) else None,
                                         memo)
            continue
        elif isinstance(spec, Scalars | ArrayRef | Elem | Expr | Const):
            fields[name] = spec
        elif spec is not None:
            prefix, mode = spec
            ld = local + "[{idx}]"
            fields[name] = Scalars(prefix, tuple(v.shape), load=ld if mode != "scratch" else None,
                                   store=ld if mode == "state" else None)
        else:
            fields[name] = ArrayRef(local, (None,) * np.ndim(v))
        memo[id(v)] = fields[name]
    return Fields(cls, fields, root, tuple(names), tuple(fresh), value)


def signature(*values: Any) -> tuple:
    """What a kernel generated for ``values`` (compiled states) depends on: the NamedTuple
    classes, every array's dimensions, dtype and writability, the shapes of the fields declared
    with :func:`fixed_size`, and which arrays are the same object.

    Parameters
    ----------
    *values : NamedTuple or ndarray
        The states.

    Returns
    -------
    tuple
        A hashable key.
    """
    seen: dict = {}

    def sig(v, fixed=False):
        if isinstance(v, tuple) and hasattr(v, "_fields"):
            fx = set(_FIXED.get(type(v), ()))
            return (type(v),) + tuple(sig(getattr(v, f), f in fx) for f in type(v)._fields)
        first = seen.setdefault(id(v), len(seen))
        return (np.ndim(v), v.dtype.str, bool(v.flags.writeable), first,
                tuple(v.shape) if fixed else None)

    return tuple(sig(v) for v in values)


def formula(fn: _F) -> _F:
    """Mark a (numba-compiled) function as a formula the generator may inline.

    Parameters
    ----------
    fn : callable
        A numba dispatcher or a plain function written in the generator's subset.

    Returns
    -------
    callable
        ``fn`` itself.
    """
    target: Any = getattr(fn, "py_func", fn)
    target._equivsys_formula = True
    return fn


def outlined(fn: _F) -> _F:
    """Mark a formula as one the generator calls instead of inlining.

    A kernel that uses it calls one compiled function, generated from the formula for the
    argument types and shared by every kernel that calls it: its statements are compiled
    once, not once per caller. Meant for a rarely taken part of a sample (a decision instant),
    where a call's cost -- a reference-count pair per array the callee touches -- is paid
    rarely. A state's fields that the caller holds as local scalars are stored before the call
    and read back after it.

    Parameters
    ----------
    fn : callable
        A formula (see :func:`formula`).

    Returns
    -------
    callable
        ``fn`` itself.
    """
    formula(fn)
    target: Any = getattr(fn, "py_func", fn)
    target._equivsys_outline = True
    return fn


def _py(fn):
    return getattr(fn, "py_func", fn)


_OUTLINED: dict = {}


def _outlined_module(py: Callable, params: list, binds: list) -> tuple[str, str]:
    """The module (name, function name) of the outlined formula ``py`` for these argument
    bindings, generated (once per process and argument types) and loaded."""
    key: list = [py.__module__, py.__qualname__]
    callee: dict = {}
    for p, b in zip(params, binds, strict=True):
        if isinstance(b, Fields):
            if b.value is None:
                raise CodegenError(f"{py.__name__}: outlined call with a state of unknown "
                                   f"arrays")
            key.append(("F", signature(b.value)))
            callee[p] = state_binding(b.value, p)
        elif isinstance(b, ArrayRef):
            key.append(("A", len(b.shape)))
            callee[p] = ArrayRef(p, b.shape)
        elif isinstance(b, Expr | Const):
            key.append(("S",))
            callee[p] = Expr(p)
        else:
            raise CodegenError(f"{py.__name__}: outlined call: unsupported argument {p!r}")
    k = tuple(key)
    with _LOCK:
        hit = _OUTLINED.get(k)
    if hit is not None:
        return hit
    fname = py.__name__.lstrip("_")
    src = ('"""Generated by equivsys._codegen: the outlined formula '
           f'{py.__module__}.{py.__qualname__}."""\nimport math\n\nimport numba as nb\n'
           'import numpy as np\n\n\n' + generate(py, callee, name=fname))
    mod = load_module(f"outline_{fname}", src)
    out = (mod.__name__, fname)
    with _LOCK:
        _OUTLINED[k] = out
    return out


def _scalars_of(b) -> list:
    """Every :class:`Scalars` of a binding (nested states included)."""
    if isinstance(b, Scalars):
        return [b]
    if isinstance(b, Fields):
        return [x for f in b.fields.values() for x in _scalars_of(f)]
    return []


def _scalar_moves(b: Scalars, which: str) -> list[str]:
    """The statements that store (``which="store"``) or load the locals of ``b``."""
    tmpl = b.store if which == "store" else b.load
    if tmpl is None:
        return []
    out = []
    for idx in np.ndindex(*b.shape):
        flat = int(np.ravel_multi_index(idx, b.shape)) if b.shape else 0
        text = tmpl.format(idx=", ".join(str(i) for i in idx), flat=flat, pos=b.offset + flat)
        out.append(f"{text} = {b.local(idx)}" if which == "store" else f"{b.local(idx)} = {text}")
    return out


def _function_def(py: Callable) -> ast.FunctionDef:
    """The syntax tree of the (plain Python) function ``py``, from its source."""
    node = ast.parse(textwrap.dedent(inspect.getsource(py))).body[0]
    if not isinstance(node, ast.FunctionDef):
        raise CodegenError(f"{py.__name__}: not a plain function")
    return node


def _is_formula(obj) -> bool:
    return getattr(_py(obj), "_equivsys_formula", False)


_EMIT_MODULES = {"math": math, "np": np}
_EMIT_BUILTINS = {"abs", "min", "max", "float", "int", "bool"}


def _const_node(v) -> ast.expr:
    if isinstance(v, bool | np.bool_):
        return ast.Constant(bool(v))
    if isinstance(v, int | np.integer):
        return ast.Constant(int(v))
    if isinstance(v, float | np.floating):
        f = float(v)
        if math.isnan(f):
            return ast.parse("math.nan", mode="eval").body
        if math.isinf(f):
            return ast.parse("math.inf" if f > 0 else "-math.inf", mode="eval").body
        return ast.Constant(f)
    raise CodegenError(f"cannot emit the constant {v!r}")


def _is_const(node: object) -> TypeGuard[ast.Constant]:
    return isinstance(node, ast.Constant)


class _Scope:
    """Names of one function being unrolled."""

    def __init__(self, gen, fn, bindings: dict, tag: str):
        self.gen = gen
        self.fn = _py(fn)
        self.globals = self.fn.__globals__
        self.bind = dict(bindings)
        self.consts: dict[str, object] = {}
        self.tag = tag
        self.local_names: dict[str, str] = {}
        self.result: str | None = None
        self.returned = False

    def local(self, name: str) -> str:
        if name not in self.local_names:
            self.local_names[name] = f"{name}{self.tag}"
        return self.local_names[name]


class _Generator:
    def __init__(self):
        self.counter = 0
        self.used_scalars: dict[str, Scalars] = {}
        self.imports: list[str] = []

    # -- expressions ---------------------------------------------------------------------------
    def expr(self, node, sc: _Scope) -> ast.expr:
        m = getattr(self, "_e_" + type(node).__name__, None)
        if m is None:
            raise CodegenError(f"{sc.fn.__name__}: unsupported expression "
                               f"{ast.unparse(node)!r}")
        return m(node, sc)

    def _e_Constant(self, node, sc):
        return node

    def _e_Name(self, node, sc):
        name = node.id
        if name in sc.consts:
            return _const_node(sc.consts[name])
        if name in sc.bind:
            b = sc.bind[name]
            if isinstance(b, Const):
                return _const_node(b.value)
            if isinstance(b, Expr):
                return ast.parse(b.expr, mode="eval").body
            raise CodegenError(f"{sc.fn.__name__}: array {name!r} used as a value")
        if name in sc.local_names:
            return ast.Name(sc.local_names[name], ast.Load())
        if name in ("True", "False", "None"):
            return node
        g = sc.globals.get(name, None)
        if isinstance(g, bool | int | float):
            return _const_node(g)
        raise CodegenError(f"{sc.fn.__name__}: unknown name {name!r}")

    def _index(self, node, sc) -> tuple | None:
        """Constant integer index tuple of a subscript, or None if run-time."""
        sl = node.slice
        parts = sl.elts if isinstance(sl, ast.Tuple) else [sl]
        out = []
        for p in parts:
            e = self.expr(p, sc)
            if not _is_const(e) or not isinstance(e.value, int) or isinstance(e.value, bool):
                return None
            out.append(e.value)
        return tuple(out)

    def _array_binding(self, node, sc):
        base = node.value
        if isinstance(base, ast.Attribute) and isinstance(base.value, ast.Name):
            b = sc.bind.get(base.value.id)
            if isinstance(b, Fields):
                if base.attr not in b.fields:
                    raise CodegenError(f"{sc.fn.__name__}: {b.cls.__name__} has no field "
                                       f"{base.attr!r}")
                return b.fields[base.attr], f"{base.value.id}.{base.attr}"
        if isinstance(base, ast.Name) and base.id in sc.bind:
            return sc.bind[base.id], base.id
        return None, None

    def _e_Subscript(self, node, sc):
        # X.shape[d]
        if isinstance(node.value, ast.Attribute) and node.value.attr == "shape":
            b, _ = self._array_binding(ast.Subscript(node.value.value, ast.Constant(0)), sc)
            inner = node.value.value
            if b is None and isinstance(inner, ast.Name) and inner.id in sc.bind:
                b = sc.bind[inner.id]
            d = self.expr(node.slice, sc)
            if b is not None and _is_const(d) and hasattr(b, "shape"):
                shp = b.shape
                if d.value < len(shp) and shp[d.value] is not None:
                    return ast.Constant(int(shp[d.value]))
            if isinstance(b, ArrayRef) and _is_const(d):
                return ast.parse(f"{b.expr}.shape[{len(b.prefix) + d.value}]",
                                 mode="eval").body
            raise CodegenError(f"{sc.fn.__name__}: shape of {ast.unparse(inner)!r} unknown")
        b, label = self._array_binding(node, sc)
        if b is None:
            raise CodegenError(f"{sc.fn.__name__}: unknown array in {ast.unparse(node)!r}")
        idx = self._index(node, sc)
        if isinstance(b, Scalars):
            if idx is None:
                raise CodegenError(f"{sc.fn.__name__}: run-time index into {label!r} "
                                   f"({ast.unparse(node)!r})")
            self._check(b.shape, idx, label, sc)
            if b.const is not None:
                return _const_node(b.const[idx])
            self.used_scalars[b.name] = b
            return ast.Name(b.local(idx), ast.Load())
        if isinstance(b, Elem):
            if idx is None:
                raise CodegenError(f"{sc.fn.__name__}: run-time index into {label!r}")
            return ast.parse(b.fn(*idx), mode="eval").body
        if isinstance(b, ArrayRef):
            sl = node.slice
            parts = sl.elts if isinstance(sl, ast.Tuple) else [sl]
            new = [ast.parse(p, mode="eval").body for p in b.prefix]
            new += [self.expr(p, sc) for p in parts]
            base = ast.parse(b.expr, mode="eval").body
            s = new[0] if len(new) == 1 else ast.Tuple(new, ast.Load())
            return ast.Subscript(base, s, ast.Load())
        raise CodegenError(f"{sc.fn.__name__}: {label!r} is not an array")

    @staticmethod
    def _check(shape, idx, label, sc):
        if len(idx) != len(shape) or any(not 0 <= i < s for i, s in zip(idx, shape,
                                                                        strict=True)):
            raise CodegenError(f"{sc.fn.__name__}: index {idx} out of range for {label!r} "
                               f"of shape {shape}")

    def _e_BinOp(self, node, sc):
        a, b = self.expr(node.left, sc), self.expr(node.right, sc)
        if _is_const(a) and _is_const(b):
            v = _fold_bin(node.op, a.value, b.value)
            if v is not None:
                return _const_node(v)
        # exact identities: x / 1.0, x * 1.0, 1.0 * x (IEEE: the same bits, NaN and -0.0 too)
        if isinstance(node.op, ast.Div | ast.Mult) and _is_const(b) and \
                isinstance(b.value, float) and b.value == 1.0:
            return a
        if isinstance(node.op, ast.Mult) and _is_const(a) and isinstance(a.value, float) and \
                a.value == 1.0:
            return b
        return ast.BinOp(a, node.op, b)

    def _e_UnaryOp(self, node, sc):
        a = self.expr(node.operand, sc)
        if _is_const(a):
            if isinstance(node.op, ast.USub):
                return _const_node(-a.value)
            if isinstance(node.op, ast.Not):
                return _const_node(not a.value)
            if isinstance(node.op, ast.UAdd):
                return a
        return ast.UnaryOp(node.op, a)

    def _e_Compare(self, node, sc):
        left = self.expr(node.left, sc)
        comps = [self.expr(c, sc) for c in node.comparators]
        if _is_const(left) and all(_is_const(c) for c in comps):
            vals = [left.value] + [c.value for c in comps]
            ok = True
            for op, x, y in zip(node.ops, vals[:-1], vals[1:], strict=True):
                ok = ok and _fold_cmp(op, x, y)
            return _const_node(bool(ok))
        return ast.Compare(left, node.ops, comps)

    def _e_BoolOp(self, node, sc):
        vals = []
        is_and = isinstance(node.op, ast.And)
        for v in node.values:
            e = self.expr(v, sc)
            if _is_const(e):
                if bool(e.value) != is_and:  # False in an and, True in an or: decides
                    return _const_node(not is_and)
                continue  # neutral
            vals.append(e)
        if not vals:
            return _const_node(is_and)
        if len(vals) == 1:
            return vals[0]
        return ast.BoolOp(node.op, vals)

    def _e_IfExp(self, node, sc):
        t = self.expr(node.test, sc)
        if _is_const(t):
            return self.expr(node.body if t.value else node.orelse, sc)
        return ast.IfExp(t, self.expr(node.body, sc), self.expr(node.orelse, sc))

    def _e_Tuple(self, node, sc):
        return ast.Tuple([self.expr(e, sc) for e in node.elts], ast.Load())

    def _e_Attribute(self, node, sc):
        if isinstance(node.value, ast.Name) and node.value.id in _EMIT_MODULES and \
                node.value.id not in sc.bind:
            v = getattr(_EMIT_MODULES[node.value.id], node.attr)
            if isinstance(v, float):
                return _const_node(v)
            return node
        raise CodegenError(f"{sc.fn.__name__}: unsupported attribute {ast.unparse(node)!r}")

    def _e_Call(self, node, sc):
        f = node.func
        if isinstance(f, ast.Attribute) and isinstance(f.value, ast.Name) and \
                f.value.id in _EMIT_MODULES and f.value.id not in sc.bind:
            return ast.Call(f, [self.expr(a, sc) for a in node.args], [])
        if isinstance(f, ast.Name) and f.id in _EMIT_BUILTINS and f.id not in sc.bind:
            args = [self.expr(a, sc) for a in node.args]
            if all(_is_const(a) for a in args) and f.id in ("abs", "min", "max"):
                return _const_node({"abs": abs, "min": min, "max": max}[f.id](
                    *[a.value for a in args]))
            return ast.Call(ast.Name(f.id, ast.Load()), args, [])
        raise CodegenError(f"{sc.fn.__name__}: call {ast.unparse(node)!r} must be a statement "
                           "or an assignment (formula calls are inlined)")

    # -- statements ------------------------------------------------------------------------------
    def block(self, stmts, sc: _Scope, out: list) -> None:
        for s in stmts:
            m = getattr(self, "_s_" + type(s).__name__, None)
            if m is None:
                raise CodegenError(f"{sc.fn.__name__}: unsupported statement "
                                   f"{ast.unparse(s)!r}")
            m(s, sc, out)

    def _s_Expr(self, node, sc, out):
        if isinstance(node.value, ast.Constant):  # docstring
            return
        if isinstance(node.value, ast.Call):
            if self._inline_call(node.value, sc, out, None):
                return
        out.append(ast.Expr(self.expr(node.value, sc)))

    def _s_Pass(self, node, sc, out):
        return

    def _s_Break(self, node, sc, out):
        out.append(node)

    def _s_Continue(self, node, sc, out):
        out.append(node)

    def _target(self, t, sc):
        """(kind, value): ("name", local) / ("const", name) / ("node", ast target)."""
        if isinstance(t, ast.Name):
            return t.id
        if isinstance(t, ast.Subscript):
            e = self._e_Subscript(t, sc)
            if isinstance(e, ast.Name):
                return ast.Name(e.id, ast.Store())
            if isinstance(e, ast.Subscript):
                return ast.Subscript(e.value, e.slice, ast.Store())
            raise CodegenError(f"{sc.fn.__name__}: cannot assign to a constant element "
                               f"{ast.unparse(t)!r}")
        raise CodegenError(f"{sc.fn.__name__}: unsupported target {ast.unparse(t)!r}")

    def _compile_time(self, node, sc) -> bool:
        """Whether an expression involves sizes or generation-time names (not literals only)."""
        for sub in ast.walk(node):
            if isinstance(sub, ast.Attribute) and sub.attr == "shape":
                return True
            if isinstance(sub, ast.Name) and (sub.id in sc.consts or
                                              isinstance(sc.bind.get(sub.id), Const)):
                return True
        return False

    def _s_Assign(self, node, sc, out):
        if len(node.targets) != 1:
            raise CodegenError(f"{sc.fn.__name__}: chained assignment")
        t = node.targets[0]
        if isinstance(t, ast.Tuple):
            return self._unpack(t, node.value, sc)
        v0 = node.value
        if isinstance(t, ast.Name) and isinstance(v0, ast.Attribute) and \
                isinstance(v0.value, ast.Name) and isinstance(sc.bind.get(v0.value.id), Fields):
            sc.bind[t.id] = sc.bind[v0.value.id].fields[v0.attr]  # an alias of a field
            return
        if isinstance(t, ast.Name) and isinstance(v0, ast.Name) and \
                isinstance(sc.bind.get(v0.id), Scalars | ArrayRef | Elem | Fields):
            sc.bind[t.id] = sc.bind[v0.id]  # an alias of an array
            return
        if isinstance(t, ast.Name) and isinstance(sc.bind.get(t.id), Scalars | Elem):
            # scratch of the generic code (``w = np.empty(...)``): its elements are locals here
            if isinstance(node.value, ast.Call) and ast.unparse(node.value.func) in (
                    "np.empty", "np.zeros"):
                return
            raise CodegenError(f"{sc.fn.__name__}: {t.id!r} is bound to scalars")
        if isinstance(node.value, ast.Call) and not isinstance(t, ast.Name) and \
                self._resolve(node.value.func, sc, node.value.args) is not None:
            self.counter += 1
            tmp = f"_r{self.counter}"
            sc.local_names[tmp] = tmp
            self._inline_call(node.value, sc, out, ast.Name(tmp, ast.Store()))
            out.append(ast.Assign([self._target(t, sc)], ast.Name(tmp, ast.Load())))
            return
        if isinstance(node.value, ast.Call) and self._inline_call(node.value, sc, out, t):
            return
        v = self.expr(node.value, sc)
        if isinstance(t, ast.Name):
            if _is_const(v) and self._compile_time(node.value, sc) and \
                    t.id not in sc.local_names:
                sc.consts[t.id] = v.value
                return
            if t.id in sc.consts:
                raise CodegenError(f"{sc.fn.__name__}: {t.id!r} is a generation-time value "
                                   "and cannot be reassigned at run time")
            out.append(ast.Assign([ast.Name(sc.local(t.id), ast.Store())], v))
            return
        out.append(ast.Assign([self._target(t, sc)], v))

    def _unpack(self, t, value, sc):
        fb = None
        if isinstance(value, ast.Name):
            fb = sc.bind.get(value.id)
        elif isinstance(value, ast.Attribute) and isinstance(value.value, ast.Name) and \
                isinstance(sc.bind.get(value.value.id), Fields):
            fb = sc.bind[value.value.id].fields.get(value.attr)
        if not isinstance(fb, Fields):
            raise CodegenError(f"{sc.fn.__name__}: tuple assignment only unpacks a compiled "
                               "state")
        names = list(fb.fields)
        if len(t.elts) != len(names):
            raise CodegenError(f"{sc.fn.__name__}: {fb.cls.__name__} has {len(names)} fields")
        for e, key in zip(t.elts, names, strict=True):
            if not isinstance(e, ast.Name):
                raise CodegenError(f"{sc.fn.__name__}: unpack into names only")
            if e.id != "_":
                sc.bind[e.id] = fb.fields[key]

    def _s_AugAssign(self, node, sc, out):
        t = node.target
        if isinstance(node.value, ast.Call) and self._resolve(node.value.func, sc,
                                                               node.value.args) is not None:
            self.counter += 1
            tmp = f"_r{self.counter}"
            sc.local_names[tmp] = tmp
            self._inline_call(node.value, sc, out, ast.Name(tmp, ast.Store()))
            node = ast.AugAssign(t, node.op, ast.Name(tmp, ast.Load()))
        if isinstance(t, ast.Name) and t.id in sc.consts:
            v = self.expr(node.value, sc)
            if not _is_const(v):
                raise CodegenError(f"{sc.fn.__name__}: {t.id!r} mixes generation-time and "
                                   "run-time values")
            sc.consts[t.id] = _fold_bin(node.op, sc.consts[t.id], v.value)
            return
        v = self.expr(node.value, sc)
        if isinstance(t, ast.Name):
            out.append(ast.AugAssign(ast.Name(sc.local(t.id), ast.Store()), node.op, v))
        else:
            out.append(ast.AugAssign(self._target(t, sc), node.op, v))

    def _s_For(self, node, sc, out):
        it = node.iter
        if not (isinstance(it, ast.Call) and isinstance(it.func, ast.Name) and
                it.func.id == "range" and not node.orelse and isinstance(node.target, ast.Name)):
            raise CodegenError(f"{sc.fn.__name__}: only 'for name in range(...)' loops")
        args = [self.expr(a, sc) for a in it.args]
        var = node.target.id
        if all(_is_const(a) for a in args):
            saved = sc.consts.get(var, None)
            for v in range(*[a.value for a in args]):
                sc.consts[var] = v
                self.block(node.body, sc, out)
            if saved is None:
                sc.consts.pop(var, None)
            else:  # pragma: no cover - loop variable reused
                sc.consts[var] = saved
            return
        body: list = []
        before = dict(sc.consts)
        loop_var = sc.local(var)
        self.block(node.body, sc, body)
        if any(sc.consts.get(k, object()) != v for k, v in before.items()):
            raise CodegenError(f"{sc.fn.__name__}: generation-time values change inside a "
                               "run-time loop")
        for k in list(sc.consts):  # values known inside one iteration only
            if k not in before:
                del sc.consts[k]
        out.append(ast.For(ast.Name(loop_var, ast.Store()),
                           ast.Call(ast.Name("range", ast.Load()), args, []), body or
                           [ast.Pass()], [], None))

    def _s_If(self, node, sc, out):
        t = self.expr(node.test, sc)
        if _is_const(t):
            self.block(node.body if t.value else node.orelse, sc, out)
            return
        before = dict(sc.consts)
        body: list = []
        self.block(node.body, sc, body)
        orelse: list = []
        self.block(node.orelse, sc, orelse)
        if any(sc.consts.get(k, object()) != v for k, v in before.items()):
            raise CodegenError(f"{sc.fn.__name__}: generation-time values assigned under a "
                               "run-time condition")
        for k in list(sc.consts):  # known in one branch only
            if k not in before:
                del sc.consts[k]
        out.append(ast.If(t, body or [ast.Pass()], orelse))

    def _s_Return(self, node, sc, out):
        if sc.result is None:
            raise CodegenError(f"{sc.fn.__name__}: return outside the kernel")
        if sc.result == "<top>":
            out.append(_ReturnMarker(None if node.value is None else self.expr(node.value, sc)))
            return
        if node.value is not None and sc.result:
            out.append(ast.Assign([ast.Name(sc.result, ast.Store())],
                                  self.expr(node.value, sc)))
        sc.returned = True

    # -- inlining ------------------------------------------------------------------------------
    def _resolve(self, func, sc, args):
        if isinstance(func, ast.Name):
            obj = sc.globals.get(func.id)
        elif isinstance(func, ast.Attribute) and isinstance(func.value, ast.Name):
            mod = sc.globals.get(func.value.id)
            obj = getattr(mod, func.attr, None) if isinstance(mod, types.ModuleType) else None
        else:
            return None
        if obj is None:
            return None
        impl = getattr(_py(obj), "_equivsys_protocol", None)
        if impl is not None:
            first = args[0] if args else None
            b = sc.bind.get(first.id) if isinstance(first, ast.Name) else None
            if not isinstance(b, Fields):
                raise CodegenError(f"{sc.fn.__name__}: protocol call on an unknown state")
            fn = impl(b.cls)
            if fn is None:
                what = func.attr if isinstance(func, ast.Attribute) else func.id
                raise CodegenError(f"{sc.fn.__name__}: no {what} for {b.cls.__name__}")
            return fn
        return obj if _is_formula(obj) else None

    def _inline_call(self, call, sc, out, target) -> bool:
        fn = self._resolve(call.func, sc, call.args)
        if fn is None:
            return False
        if call.keywords:
            raise CodegenError(f"{sc.fn.__name__}: keyword arguments in formula calls")
        py = _py(fn)
        fdef = _function_def(py)
        params = [a.arg for a in fdef.args.args]
        if len(params) != len(call.args):
            raise CodegenError(f"{sc.fn.__name__}: {py.__name__} takes {len(params)} arguments")
        self.counter += 1
        sub = _Scope(self, py, {}, f"_q{self.counter}")
        for p, a in zip(params, call.args, strict=True):
            if isinstance(a, ast.Name) and a.id in sc.bind and \
                    not isinstance(sc.bind[a.id], Expr | Const):
                sub.bind[p] = sc.bind[a.id]
                continue
            if isinstance(a, ast.Attribute) and isinstance(a.value, ast.Name) and \
                    isinstance(sc.bind.get(a.value.id), Fields):
                sub.bind[p] = sc.bind[a.value.id].fields[a.attr]
                continue
            if isinstance(a, ast.Subscript):
                ab, label = self._array_binding(a, sc)
                idx = self._index(a, sc) if isinstance(ab, Scalars) else None
                if isinstance(ab, Scalars) and (idx is None or len(idx) < len(ab.shape)):
                    # a row of a small array: its elements' locals
                    if idx is None:
                        raise CodegenError(f"{sc.fn.__name__}: run-time row of {label!r}")
                    self._check(ab.shape[:len(idx)], idx, label, sc)
                    sub.bind[p] = Scalars(ab.local(idx) + "_", ab.shape[len(idx):],
                                          const=None if ab.const is None else ab.const[idx])
                    self.used_scalars[ab.name] = ab
                    continue
            parts = ((a.slice.elts if isinstance(a.slice, ast.Tuple) else [a.slice])
                     if isinstance(a, ast.Subscript) else [])
            if isinstance(a, ast.Subscript) and isinstance(a.value, ast.Name) and \
                    isinstance(sc.bind.get(a.value.id), ArrayRef) and \
                    len(parts) < len(sc.bind[a.value.id].shape):
                ref = sc.bind[a.value.id]
                pre = ref.prefix + tuple(ast.unparse(self.expr(q, sc)) for q in parts)
                sub.bind[p] = ArrayRef(ref.expr, ref.shape[len(parts):], pre)
                continue
            e = self.expr(a, sc)
            if _is_const(e):
                sub.bind[p] = Const(e.value)
            elif isinstance(e, ast.Name):
                sub.bind[p] = Expr(e.id)
            else:  # evaluate once, as a call would
                tmp = f"{p}{sub.tag}a"
                out.append(ast.Assign([ast.Name(tmp, ast.Store())], e))
                sub.bind[p] = Expr(tmp)
        if getattr(py, "_equivsys_outline", False):
            self._outline_call(py, params, sub, sc, out, target)
            return True
        was_local = isinstance(target, ast.Name) and target.id in sc.local_names
        if target is None:
            sub.result = ""
        elif isinstance(target, ast.Name):
            sub.result = sc.local(target.id)
        else:
            raise CodegenError(f"{sc.fn.__name__}: assign a formula's result to a name")
        sub.returned = False
        _materialize(sub, fdef, params, out)
        body = fdef.body
        last = body[-1] if body else None
        for node in ast.walk(fdef):
            if isinstance(node, ast.Return) and node is not last:
                raise CodegenError(f"{py.__name__}: a formula returns only at its end")
        start = len(out)
        self.block(body, sub, out)
        # a result known at generation time (e.g. a controller whose step never reports
        # anything) is a constant of the caller, so that its tests fold
        if isinstance(target, ast.Name) and len(out) > start and \
                isinstance(out[-1], ast.Assign) and _is_const(out[-1].value) and \
                isinstance(out[-1].targets[0], ast.Name) and \
                out[-1].targets[0].id == sub.result and target.id not in sc.consts and \
                not was_local:
            value = out.pop().value.value
            sc.local_names.pop(target.id, None)
            sc.consts[target.id] = value
        return True

    def _outline_call(self, py, params, sub, sc, out, target) -> None:
        """A call of the outlined formula ``py`` (:func:`outlined`) in place of its body."""
        binds = [sub.bind[p] for p in params]
        mod, fname = _outlined_module(py, params, binds)
        alias = f"_o_{fname}_{mod.rsplit('_', 1)[-1]}"
        line = f"from {mod} import {fname} as {alias}"
        if line not in self.imports:
            self.imports.append(line)
        args, moved = [], []
        for b in binds:
            if isinstance(b, Fields):
                if b.root is None:
                    raise CodegenError(f"{py.__name__}: outlined call on a state without a "
                                       f"tuple in the kernel")
                args.append(b.root)
                moved.extend(_scalars_of(b))
            elif isinstance(b, ArrayRef):
                args.append(b.expr + (f"[{', '.join(b.prefix)}]" if b.prefix else ""))
            elif isinstance(b, Const):
                args.append(ast.unparse(_const_node(b.value)))
            else:
                args.append(b.expr)
        for b in moved:
            self.used_scalars[b.name] = b
            out.extend(ast.parse(x).body[0] for x in _scalar_moves(b, "store"))
        call = f"{alias}({', '.join(args)})"
        if target is None:
            out.append(ast.parse(call).body[0])
        elif isinstance(target, ast.Name):
            out.append(ast.parse(f"{sc.local(target.id)} = {call}").body[0])
        else:
            raise CodegenError(f"{sc.fn.__name__}: assign a formula's result to a name")
        for b in moved:
            out.extend(ast.parse(x).body[0] for x in _scalar_moves(b, "load"))

    # -- a whole kernel ------------------------------------------------------------------------
    def kernel(self, fn, bindings: dict, name: str, decorator: str) -> str:
        py = _py(fn)
        fdef = _function_def(py)
        params = [a.arg for a in fdef.args.args]
        sc = _Scope(self, py, bindings, "")
        sc.result = "<top>"
        body: list = []
        _materialize(sc, fdef, params, body)
        self.block(fdef.body, sc, body)
        loads, stores = [], []
        for b in self._all_scalars(bindings):
            for idx in np.ndindex(*b.shape):
                flat = int(np.ravel_multi_index(idx, b.shape)) if b.shape else 0
                ix = ", ".join(str(i) for i in idx)
                pos = b.offset + flat
                if b.load is not None:
                    loads.append(f"{b.local(idx)} = {b.load.format(idx=ix, flat=flat, pos=pos)}")
                if b.store is not None:
                    stores.append(f"{b.store.format(idx=ix, flat=flat, pos=pos)} = "
                                  f"{b.local(idx)}")
        store_nodes = [ast.parse(s).body[0] for s in stores]
        body = _place_stores(body, store_nodes)
        head = [ast.parse(s).body[0] for s in _unpacks(bindings)] + \
            [ast.parse(s).body[0] for s in loads]
        fn_node = ast.FunctionDef(name=name, args=ast.arguments(
            posonlyargs=[], args=[ast.arg(p) for p in params], kwonlyargs=[], kw_defaults=[],
            defaults=[]), body=head + body + ([] if _ends_in_return(body) else store_nodes)
            or [ast.Pass()], decorator_list=[], returns=None)
        ast.fix_missing_locations(fn_node)
        imports = "".join(line + "\n" for line in self.imports)
        return f"{imports}{decorator}\n{ast.unparse(fn_node)}\n"

    @staticmethod
    def _all_scalars(bindings):
        for b in bindings.values():
            if isinstance(b, Scalars):
                yield b
            elif isinstance(b, Fields):
                yield from _Generator._all_scalars(b.fields)


def _unpacks(bindings) -> list[str]:
    """The prologue's tuple unpacking of every :class:`Fields` with a root, outer first."""
    out = []
    for b in bindings.values():
        if isinstance(b, Fields) and b.root is not None:
            out.append(f"({', '.join(b.locals)},) = {b.root}")
            out.extend(f"{x} = np.empty_like({x})" for x in b.fresh)
            out.extend(_unpacks(b.fields))
    return out


class _ReturnMarker(ast.Return):
    """A top-level return: the state stores go before it."""

    def __init__(self, value):
        super().__init__(value)


def _assigned_names(fdef) -> set:
    """Names assigned anywhere in a function body (targets of =, +=, for)."""
    out = set()
    for node in ast.walk(fdef):
        if isinstance(node, ast.Assign):
            for t in node.targets:
                if isinstance(t, ast.Name):
                    out.add(t.id)
        elif isinstance(node, ast.AugAssign | ast.For) and isinstance(node.target, ast.Name):
            out.add(node.target.id)
    return out


def _materialize(sc, fdef, params, out) -> None:
    """Parameters bound to values that the body reassigns become locals (pass by value)."""
    assigned = _assigned_names(fdef)
    for p in params:  # in order: the generated source must not depend on hash seeds
        if p not in assigned:
            continue
        b = sc.bind.get(p)
        if isinstance(b, Expr | Const):
            local = sc.local(p)
            value = (_const_node(b.value) if isinstance(b, Const)
                     else ast.parse(b.expr, mode="eval").body)
            out.append(ast.Assign([ast.Name(local, ast.Store())], value))
            del sc.bind[p]


def _ends_in_return(body) -> bool:
    return bool(body) and isinstance(body[-1], ast.Return)


def _place_stores(body, stores):
    out = []
    for s in body:
        if isinstance(s, _ReturnMarker):
            out.extend(stores)
            out.append(ast.Return(s.value))
            continue
        for attr in ("body", "orelse"):
            if isinstance(s, ast.If | ast.For | ast.While) and getattr(s, attr, None):
                setattr(s, attr, _place_stores(getattr(s, attr), stores))
        out.append(s)
    return out


def _fold_bin(op, a, b):
    import operator as o
    table = {ast.Add: o.add, ast.Sub: o.sub, ast.Mult: o.mul, ast.Div: o.truediv,
             ast.FloorDiv: o.floordiv, ast.Mod: o.mod, ast.Pow: o.pow, ast.BitAnd: o.and_,
             ast.BitOr: o.or_, ast.BitXor: o.xor, ast.LShift: o.lshift, ast.RShift: o.rshift}
    f = table.get(type(op))
    if f is None:
        return None
    try:
        return f(a, b)
    except ZeroDivisionError:
        return None


def _fold_cmp(op, a, b) -> bool:
    import operator as o
    table = {ast.Eq: o.eq, ast.NotEq: o.ne, ast.Lt: o.lt, ast.LtE: o.le, ast.Gt: o.gt,
             ast.GtE: o.ge}
    f = table.get(type(op))
    if f is None:
        raise CodegenError(f"cannot fold {ast.dump(op)}")
    return bool(f(a, b))


def generate(fn: Callable[..., Any], bindings: dict[str, Any], *, name: str = "run",
             decorator: str = "@nb.njit(cache=True, nogil=True)") -> str:
    """Source of a specialized kernel: ``fn``'s statements with the sizes known.

    Parameters
    ----------
    fn : callable
        The generic kernel (a numba dispatcher or plain function in the generator's subset);
        its parameters are the generated function's parameters.
    bindings : dict
        What each parameter (or free name) stands for: :class:`Scalars`, :class:`ArrayRef`,
        :class:`Elem`, :class:`Expr`, :class:`Const` or :class:`Fields`.
    name : str
        Name of the generated function.
    decorator : str
        Its decorator line.

    Returns
    -------
    str
        Python source of one function (without imports).

    Examples
    --------
    >>> import numba as nb
    >>> @formula
    ... @nb.njit
    ... def axpy(a, x, y):
    ...     for i in range(x.shape[0]):
    ...         y[i] = a * x[i] + y[i]
    >>> def kern(a, x, y):
    ...     axpy(a, x, y)
    >>> print(generate(kern, {"a": Expr("a"), "x": Scalars("x", (2,), load="x[{idx}]"),
    ...                       "y": Scalars("y", (2,), load="y[{idx}]", store="y[{idx}]")},
    ...                decorator="@nb.njit"))
    @nb.njit
    def run(a, x, y):
        x0 = x[0]
        x1 = x[1]
        y0 = y[0]
        y1 = y[1]
        y0 = a * x0 + y0
        y1 = a * x1 + y1
        y[0] = y0
        y[1] = y1
    <BLANKLINE>
    """
    return _Generator().kernel(fn, bindings, name, decorator)


def generate_body(fn: Callable[..., Any], bindings: dict[str, Any], indent: str = "",
                  result: str = "") -> list[str]:
    """The unrolled statements of one call of ``fn`` (no loads, no stores, no ``def``).

    Parameters
    ----------
    fn : callable
        A formula.
    bindings : dict
        As for :func:`generate`.
    indent : str
        Prefix of every line.
    result : str
        Name that receives the formula's return value (none when empty).

    Returns
    -------
    list of str
        Source lines.
    """
    g = _Generator()
    py = _py(fn)
    fdef = _function_def(py)
    sc = _Scope(g, py, bindings, "")
    sc.result = result
    sc.returned = False
    out: list = []
    g.block(fdef.body, sc, out)
    mod = ast.Module(body=_place_stores(out, []) or [ast.Pass()], type_ignores=[])
    ast.fix_missing_locations(mod)
    text = ast.unparse(mod)
    return [indent + ln for ln in text.splitlines()]


def protocol(resolver: Callable[[type], Callable | None]) -> Callable[[_F], _F]:
    """Mark a protocol stub: the generator inlines ``resolver(state_class)`` for its calls.

    Parameters
    ----------
    resolver : callable
        Maps the compiled state's NamedTuple class to the implementing function.

    Returns
    -------
    callable
        The decorator.
    """

    def deco(fn: _F) -> _F:
        _py(fn)._equivsys_protocol = resolver
        return fn

    return deco


# ---------------------------------------------------------------------------------------------
# importing generated source safely
# ---------------------------------------------------------------------------------------------


def _same_bytes(path: str, data: bytes) -> bool:
    """``path`` is a safe file (:func:`~equivsys._cachedir.safe_file`) holding ``data``."""
    if not safe_file(path):
        return False
    try:
        with open(path, "rb") as fh:
            return fh.read(len(data) + 1) == data
    except OSError:
        return False

_LOCK = threading.Lock()
_MODULES: dict[str, types.ModuleType] = {}


def load_module(stem: str, src: str) -> types.ModuleType:
    """Import generated ``src`` as a module (see the module docstring for the safety rules).

    Parameters
    ----------
    stem : str
        Short name; the module name adds a digest of ``src``.
    src : str
        Python source.

    Returns
    -------
    module
        The imported module (cached per process).
    """
    digest = hashlib.sha256(src.encode()).hexdigest()[:16]
    name = f"_equivsys_gen_{stem}_{digest}"
    with _LOCK:
        mod = _MODULES.get(name)
        if mod is not None:
            return mod
        d = private_dir(kernel_dir())
        data = src.encode()
        if d is not None:
            path = os.path.join(d, name + ".py")
            ok = _same_bytes(path, data)
            if not ok:  # missing, doubtful or different: write it anew (0600)
                try:
                    fd, tmp = tempfile.mkstemp(dir=d, suffix=".tmp")
                    with os.fdopen(fd, "wb") as fh:
                        fh.write(data)
                    os.chmod(tmp, 0o600)
                    os.replace(tmp, path)
                    ok = _same_bytes(path, data)
                except OSError:
                    ok = False
            if ok:
                mod = types.ModuleType(name)
                mod.__file__ = path
                sys.modules[name] = mod  # numba's disk cache finds the module by name
                exec(compile(data, path, "exec"), mod.__dict__)  # the bytes just checked
                _MODULES[name] = mod
                return mod
        # no safe directory: compile in memory, without numba's disk cache
        mod = types.ModuleType(name)
        sys.modules[name] = mod
        exec(compile(src.replace("cache=True", "cache=False"), f"<{name}>", "exec"),
             mod.__dict__)
        _MODULES[name] = mod
        return mod
