"""Load and validate scenario files (TOML); data only, never executed.

Errors name the file, the key (as a dotted path) and what was expected.
"""

from __future__ import annotations

import copy
import math
import tomllib
from dataclasses import dataclass
from importlib import resources
from pathlib import Path
from typing import Any

from equivsys.scenarios.schema import (
    MAX_COEFFICIENT,
    MAX_NAME,
    MAX_SAMPLES,
    MAX_STATES,
    MAX_STEPS,
    SCHEMA,
    Key,
    Table,
)

__all__ = ["Scenario", "ScenarioError", "load_scenario", "builtin_scenarios", "validate",
           "option"]


class ScenarioError(ValueError):
    """A scenario file or table is invalid; the message names the file and the key."""


@dataclass(frozen=True)
class Scenario:
    """A validated scenario.

    Parameters
    ----------
    name : str
        The scenario's name.
    data : dict
        The validated TOML content (a deep copy; nested dicts and lists).
    source : str
        Where it came from (file path or ``builtin:NAME``).
    """

    name: str
    data: dict
    source: str

    def get(self, table: str, key: str, default: Any = None) -> Any:
        """Value of ``[table] key`` or ``default``.

        Parameters
        ----------
        table : str
            Top-level table name.
        key : str
            Key inside the table.
        default : object
            Returned when missing.

        Returns
        -------
        object
            The value.
        """
        return self.data.get(table, {}).get(key, default)


def option(scenario: Scenario, table: str, key: str | None = None) -> Any:
    """Value of ``[table] key`` (or of the top-level key ``table``), else the schema's default.

    The one way the builders read a scenario: a key absent from the file gets the
    :attr:`~equivsys.scenarios.schema.Key.default` declared in
    :data:`~equivsys.scenarios.schema.SCHEMA` (None for a key without a default).

    Parameters
    ----------
    scenario : Scenario
        Validated scenario.
    table : str
        Top-level table, or a top-level key when ``key`` is not given.
    key : str, optional
        Key inside ``table``.

    Returns
    -------
    object
        The scenario's value or the default.

    Raises
    ------
    KeyError
        ``table`` or ``key`` is not in the schema (a programming error, not a file error).

    Examples
    --------
    >>> sc = load_scenario("first-order-demo")
    >>> option(sc, "identifier", "n"), option(sc, "seed")  # given in the file
    (1, 1)
    >>> option(sc, "identifier", "y_scale"), option(sc, "integration", "method")  # defaults
    (1.0, 'zoh')
    """
    spec = SCHEMA[table]
    if key is None:
        if isinstance(spec, Table):
            raise KeyError(f"{table}: a table; name one of its keys")
        return scenario.data.get(table, spec.default)
    if not isinstance(spec, Table) or key not in spec.keys:
        raise KeyError(f"{table}.{key}: not in the scenario schema")
    return scenario.data.get(table, {}).get(key, spec.keys[key].default)


def _is_number(v) -> bool:
    return isinstance(v, int | float) and not isinstance(v, bool)


def _shown(v) -> str:
    """``repr(v)``, short: an integer beyond the float range is named by its size (its digits
    could be thousands long)."""
    if isinstance(v, int) and not isinstance(v, bool) and abs(v) > 2 ** 1023:
        return f"an integer of {len(str(abs(v))) if v.bit_length() < 14000 else 'over 4300'} digits"
    text = repr(v)
    return text if len(text) <= 80 else text[:77] + "..."


def _check_number(v, path, src, spec: Key):
    try:
        finite = _is_number(v) and math.isfinite(v)
    except OverflowError:  # an integer literal beyond the float range
        finite = False
    if not finite:
        raise ScenarioError(f"{src}: {path}: expected a finite number, got {_shown(v)}")
    if spec.positive and v <= 0:
        raise ScenarioError(f"{src}: {path}: expected a number > 0, got {v!r}")
    if spec.nonneg and v < 0:
        raise ScenarioError(f"{src}: {path}: expected a number >= 0, got {v!r}")
    if spec.max_abs is not None and abs(v) > spec.max_abs:
        raise ScenarioError(f"{src}: {path}: expected a magnitude <= {spec.max_abs:g}, "
                            f"got {v!r}")


def _check_array(v, path, src, spec: Key, depth=0):
    if depth > 4:
        raise ScenarioError(f"{src}: {path}: arrays nest at most 4 deep")
    if isinstance(v, list):
        if len(v) > MAX_STATES * MAX_STATES:
            raise ScenarioError(f"{src}: {path}: array too large ({len(v)} entries)")
        for i, e in enumerate(v):
            _check_array(e, f"{path}[{i}]", src, spec, depth + 1)
    else:
        _check_number(v, path, src, spec)


def _validate_key(v, spec: Key, path: str, src: str):
    k = spec.kind
    if k == "str":
        if not isinstance(v, str):
            raise ScenarioError(f"{src}: {path}: expected a string, got {v!r}")
        if spec.choices and v not in spec.choices:
            raise ScenarioError(f"{src}: {path}: expected one of {list(spec.choices)}, got {v!r}")
    elif k == "bool":
        if not isinstance(v, bool):
            raise ScenarioError(f"{src}: {path}: expected true or false, got {v!r}")
    elif k == "int":
        if not isinstance(v, int) or isinstance(v, bool):
            raise ScenarioError(f"{src}: {path}: expected an integer, got {v!r}")
        _check_number(v, path, src, spec)
    elif k == "float":
        _check_number(v, path, src, spec)
    elif k in ("vector", "int-list"):
        if not isinstance(v, list) or len(v) == 0:
            raise ScenarioError(f"{src}: {path}: expected a non-empty list of numbers, got {v!r}")
        if len(v) > MAX_STATES * MAX_STATES:
            raise ScenarioError(f"{src}: {path}: list too long ({len(v)})")
        for i, e in enumerate(v):
            if k == "int-list" and (not isinstance(e, int) or isinstance(e, bool) or e < 1):
                raise ScenarioError(f"{src}: {path}[{i}]: expected an integer >= 1, got {e!r}")
            _check_number(e, f"{path}[{i}]", src, spec)
    elif k == "number-or-vector":
        if isinstance(v, list):
            _validate_key(v, Key("vector", positive=spec.positive, nonneg=spec.nonneg,
                                 max_abs=spec.max_abs), path, src)
        else:
            _check_number(v, path, src, spec)
    elif k == "matrix":
        if not isinstance(v, list) or not v or not all(isinstance(row, list) for row in v):
            raise ScenarioError(f"{src}: {path}: expected a matrix (list of lists), got {v!r}")
        width = len(v[0])
        if len(v) > MAX_STATES or width > MAX_STATES or width == 0:
            raise ScenarioError(
                f"{src}: {path}: matrix dimensions must be 1..{MAX_STATES}, "
                f"got {len(v)} x {width}"
            )
        for i, row in enumerate(v):
            if len(row) != width:
                raise ScenarioError(
                    f"{src}: {path}: row {i} has {len(row)} entries, expected {width}"
                )
            for j, e in enumerate(row):
                _check_number(e, f"{path}[{i}][{j}]", src, spec)
    elif k == "array":
        _check_array(v, path, src, spec)
    elif k == "table-list":
        if not isinstance(v, list) or not v or not all(isinstance(t, dict) for t in v):
            raise ScenarioError(f"{src}: {path}: expected an array of tables, got {v!r}")
        if len(v) > MAX_STATES:
            raise ScenarioError(f"{src}: {path}: at most {MAX_STATES} entries")
        assert spec.item is not None, f"schema: {path} has no item table"
        for i, t in enumerate(v):
            _validate_table(t, spec.item, f"{path}[{i}]", src)
    elif k == "table":
        if not isinstance(v, dict):
            raise ScenarioError(f"{src}: {path}: expected a table, got {v!r}")
        for kk, vv in v.items():
            if isinstance(vv, str):
                continue
            _check_array(vv, f"{path}.{kk}", src, Key("array"))
    elif k == "any-number":
        _check_number(v, path, src, spec)
    else:  # pragma: no cover - schema error
        raise AssertionError(f"unknown key kind {k}")


def _validate_table(d, table: Table, path: str, src: str):
    if not isinstance(d, dict):
        raise ScenarioError(f"{src}: {path}: expected a table, got {d!r}")
    for key in d:
        if key not in table.keys:
            raise ScenarioError(
                f"{src}: {path}.{key}: unknown key (expected one of {sorted(table.keys)})"
            )
    for key, spec in table.keys.items():
        if key in d:
            _validate_key(d[key], spec, f"{path}.{key}", src)
        elif spec.required:
            raise ScenarioError(f"{src}: {path}.{key}: required key is missing")


def _check_name(name: str, src: str) -> None:
    """A scenario's name names its output folder: one path component, never a way out."""
    bad = next((c for c in name if c in "/\\:" or ord(c) < 32 or ord(c) == 127), None)
    if not name or len(name) > MAX_NAME or bad is not None or ".." in name \
            or name.startswith(".") or name != name.strip():
        why = (f"contains {bad!r}" if bad is not None else "contains '..'" if ".." in name
               else f"longer than {MAX_NAME} characters" if len(name) > MAX_NAME
               else "is empty, starts with '.' or with a space, or ends with one")
        raise ScenarioError(f"{src}: name: {name[:40]!r} {why}; a name is one folder name "
                            "(no path separators, no '..')")


def _numbers(v, path: str, src: str, *, positive=False, nonneg=False, length=None,
             max_abs=MAX_COEFFICIENT) -> list:
    """A list of finite numbers (with a sign and a magnitude bound), or an error."""
    if not isinstance(v, list) or not v:
        raise ScenarioError(f"{src}: {path}: expected a non-empty list of numbers, got {v!r}")
    if length is not None and len(v) != length:
        raise ScenarioError(f"{src}: {path}: expected {length} entries, got {len(v)}")
    spec = Key("float", positive=positive, nonneg=nonneg, max_abs=max_abs)
    for i, e in enumerate(v):
        _check_number(e, f"{path}[{i}]", src, spec)
    return v


def _check_chain(ch: dict, table: str, src: str) -> int:
    """The physical ranges of a mass-spring chain; its number of masses."""
    masses = _numbers(ch["masses"], f"{table}.chain.masses", src, positive=True)
    nm = len(masses)
    if nm < 2:
        raise ScenarioError(f"{src}: {table}.chain.masses: expected N >= 2 masses, got {nm}")
    _numbers(ch["springs"], f"{table}.chain.springs", src, positive=True, length=nm - 1)
    _check_number(ch["zeta"], f"{table}.chain.zeta", src, Key("float", nonneg=True, max_abs=100.0))
    for key in ("actuators", "sensors"):
        v = ch[key]
        if not isinstance(v, list) or not v or len(v) > MAX_STATES or any(
                not isinstance(i, int) or isinstance(i, bool) or not 1 <= i <= nm for i in v):
            raise ScenarioError(f"{src}: {table}.chain.{key}: expected a list of mass indices "
                                f"1..{nm}, got {v!r}")
    return nm


def _check_faults(d: dict, src: str) -> None:
    for i, f in enumerate(d.get("faults", [])):
        lo, hi = f.get("u_min"), f.get("u_max")
        if lo is None or hi is None:
            continue
        los = lo if isinstance(lo, list) else [lo]
        his = hi if isinstance(hi, list) else [hi]
        if len(los) != len(his) and len(los) > 1 and len(his) > 1:
            raise ScenarioError(f"{src}: faults[{i}].u_max: expected as many entries as u_min")
        pairs = zip(los * (len(his) if len(los) == 1 else 1),
                    his * (len(los) if len(his) == 1 else 1), strict=False)
        if any(a >= b for a, b in pairs):
            raise ScenarioError(f"{src}: faults[{i}].u_max: expected above u_min, got "
                                f"u_min = {lo!r}, u_max = {hi!r}")


def _check_identifier_order(d: dict, n: int, src: str) -> None:
    """An identification scenario scores its estimates against the exact ZOH model: the
    identifier must have that model's size."""
    ident = d["identifier"]
    modes = d["plant"].get("modes")
    truth = d.get("evaluation", {}).get("truth_modes")
    n_truth = 2 * len(truth) if truth else n
    if ident["type"] == "imlms":
        known = ident.get("known_modes", [])
        new = [i for i in (truth or range(1, len(modes or []) + 1)) if i not in known]
        p = ident.get("p", 2)
        if known and p != 2 * len(new):
            raise ScenarioError(f"{src}: identifier.p: {p} differs from the order of the modes "
                                f"it identifies ({2 * len(new)}: modes {new})")
        return
    na = ident.get("n", n)
    if na != n_truth:
        what = "the plant's order" if not truth else f"the order of truth_modes {truth}"
        raise ScenarioError(f"{src}: identifier.n: {na} differs from {what} ({n_truth}); the "
                            "estimates are scored against the exact model of that order")


def _check_system(plant: dict, table: str, src: str) -> int:
    """Check one system table (``[plant]`` or ``[model]``): its order."""
    has_abh = all(k in plant for k in ("A", "B", "H"))
    if "chain" in plant:
        ch = plant["chain"]
        need = ("masses", "springs", "zeta", "actuators", "sensors")
        for key in need:
            if key not in ch:
                raise ScenarioError(f"{src}: {table}.chain.{key}: required key is missing")
        for key in ch:
            if key not in need:
                raise ScenarioError(f"{src}: {table}.chain.{key}: unknown key (expected {need})")
        if any(k in plant for k in ("A", "B", "H", "modes")):
            raise ScenarioError(f"{src}: {table}: give one of A/B/H, modes or chain")
        return 2 * _check_chain(ch, table, src)
    if "modes" in plant:
        if any(k in plant for k in ("A", "B", "H")):
            raise ScenarioError(f"{src}: {table}: give either A, B, H or modes, not both")
        return 2 * len(plant["modes"])
    if has_abh:
        A, B, H = plant["A"], plant["B"], plant["H"]
        n = len(A)
        if len(A[0]) != n:
            raise ScenarioError(f"{src}: {table}.A: expected a square matrix, got {n} x "
                                f"{len(A[0])}")
        if len(B) != n:
            raise ScenarioError(f"{src}: {table}.B: expected {n} rows (like A), got {len(B)}")
        if len(H[0]) != n:
            raise ScenarioError(
                f"{src}: {table}.H: expected {n} columns (like A), got {len(H[0])}"
            )
        return n
    raise ScenarioError(f"{src}: {table}: expected A, B and H, or modes")


def _io_sizes(sys: dict) -> tuple[int, int] | None:
    """``(m, r)`` of a checked A/B/H or modes table (modes are SISO); None for a chain."""
    if "B" in sys and "H" in sys:
        return len(sys["B"][0]), len(sys["H"])
    return (1, 1) if "modes" in sys else None


def _cross_checks(d: dict, src: str) -> None:
    _check_name(d["name"], src)
    plant = d.get("plant", {})
    n = _check_system(plant, "plant", src) if "plant" in d else 0
    for tname, spec in SCHEMA.items():  # keys required unless another table is there
        if not isinstance(spec, Table) or tname not in d:
            continue
        for key, k in spec.keys.items():
            if k.required_unless and key not in d[tname] and k.required_unless not in d:
                raise ScenarioError(f"{src}: {tname}.{key}: required key is missing (without "
                                    f"a [{k.required_unless}])")
    if "model" in d:
        _check_system(d["model"], "model", src)
        if d["kind"] != "closed-loop":
            raise ScenarioError(f"{src}: model: the nominal model of an adaptive controller; "
                                f"only in a closed-loop scenario")
        for t in ("adaptive", "compensator", "identifier"):
            if t in d:
                raise ScenarioError(f"{src}: {t}: not used with [model] (the controller is "
                                    f"built by AdaptiveController.for_model; set its "
                                    f"identifier and step size in [model])")
        m_mr, p_mr = _io_sizes(d["model"]), _io_sizes(plant)
        if m_mr is not None and p_mr is not None and m_mr != p_mr:
            raise ScenarioError(f"{src}: model: has {m_mr[0]} inputs and {m_mr[1]} outputs, "
                                f"the plant {p_mr[0]} and {p_mr[1]}")
    if "x0" in plant and len(plant["x0"]) != n:
        raise ScenarioError(f"{src}: plant.x0: expected {n} entries, got {len(plant['x0'])}")
    s = d["sampling"]
    duration = s.get("duration_s", math.inf)
    n_samples = s["rate_hz"] * s.get("duration_s", 0.0)
    if n_samples > MAX_SAMPLES:
        raise ScenarioError(
            f"{src}: sampling: run of {n_samples:.0f} samples exceeds the limit {MAX_SAMPLES}"
        )
    if "duration_s" in s and n_samples < 1:
        raise ScenarioError(f"{src}: sampling: rate_hz * duration_s = {n_samples:g} is less "
                            "than one sample")
    steps = n_samples * d.get("integration", {}).get("substeps", 1)
    if steps > MAX_STEPS:
        raise ScenarioError(f"{src}: integration.substeps: {steps:.3g} integration steps in "
                            f"the run exceed the limit {MAX_STEPS:.3g}")
    _check_faults(d, src)
    ev = d.get("evaluation", {})
    for t in ev.get("at_s", []):
        if t > duration:
            raise ScenarioError(
                f"{src}: evaluation.at_s: time {t} is beyond the run (duration_s = "
                f"{s['duration_s']})"
            )
    n_modes = len(plant.get("modes", []))
    for key in ("truth_modes",):
        for i in ev.get(key, []):
            if i > n_modes:
                raise ScenarioError(f"{src}: evaluation.{key}: plant has no mode {i}")
    for i in d.get("identifier", {}).get("known_modes", []):
        if i > n_modes:
            raise ScenarioError(f"{src}: identifier.known_modes: plant has no mode {i}")
    for i, f in enumerate(d.get("faults", [])):
        if f["t"] > duration:
            raise ScenarioError(
                f"{src}: faults[{i}].t: time {f['t']} is beyond the run (duration_s = "
                f"{s['duration_s']})"
            )
    if "command" in d:
        cmd = d["command"]
        if cmd["type"] == "pulse" and not {"y_amp", "omega"} <= set(cmd):
            raise ScenarioError(f"{src}: command: a pulse command needs y_amp and omega")
    if d["kind"] == "identification":
        for t in ("input", "identifier"):
            if t not in d:
                raise ScenarioError(f"{src}: {t}: an identification scenario needs this table")
        _check_identifier_order(d, n, src)


def validate(data: dict, source: str = "<scenario>") -> Scenario:
    """Validate a scenario dictionary against :data:`~equivsys.scenarios.schema.SCHEMA`.

    Parameters
    ----------
    data : dict
        Parsed TOML content.
    source : str
        Name used in error messages (the file path).

    Returns
    -------
    Scenario
        The validated scenario (deep copy of ``data``).

    Examples
    --------
    >>> validate({"name": "x", "kind": "identification"})
    Traceback (most recent call last):
    ...
    equivsys.scenarios.loader.ScenarioError: <scenario>: plant: required table is missing
    """
    if not isinstance(data, dict):
        raise ScenarioError(f"{source}: expected a TOML table at the top level")
    for key in data:
        if key not in SCHEMA:
            raise ScenarioError(f"{source}: {key}: unknown key (expected one of {sorted(SCHEMA)})")
    for key, spec in SCHEMA.items():
        if key not in data:
            unless = getattr(spec, "required_unless", "")
            if spec.required or (unless and unless not in data):
                what = "table" if isinstance(spec, Table) else "key"
                raise ScenarioError(f"{source}: {key}: required {what} is missing")
            continue
        if isinstance(spec, Table):
            _validate_table(data[key], spec, key, source)
        else:
            _validate_key(data[key], spec, key, source)
    _cross_checks(data, source)
    return Scenario(name=data["name"], data=copy.deepcopy(data), source=source)


def builtin_scenarios() -> list[str]:
    """Names of the scenarios shipped inside the package.

    Returns
    -------
    list of str
        Sorted scenario names (file stems).

    Examples
    --------
    >>> "first-order-demo" in builtin_scenarios()
    True
    """
    folder = resources.files("equivsys.scenarios")
    return sorted(p.name[:-5] for p in folder.iterdir() if p.name.endswith(".toml"))


def load_scenario(name_or_path: str | Path) -> Scenario:
    """Load a built-in scenario by name, or a scenario file by path, and validate it.

    Parameters
    ----------
    name_or_path : str or Path
        A built-in name (see :func:`builtin_scenarios`) or the path of a ``.toml`` file.

    Returns
    -------
    Scenario
        The validated scenario.

    Examples
    --------
    >>> load_scenario("first-order-demo").get("sampling", "rate_hz")
    5.0
    """
    p = Path(name_or_path)
    if p.suffix == ".toml" or p.exists():
        if not p.is_file():
            raise ScenarioError(f"{p}: no such scenario file")
        src = str(p)
        text = p.read_bytes()
    else:
        name = str(name_or_path)
        if name not in builtin_scenarios():
            raise ScenarioError(
                f"{name}: unknown scenario (built-in: {', '.join(builtin_scenarios())})"
            )
        src = f"builtin:{name}"
        text = (resources.files("equivsys.scenarios") / f"{name}.toml").read_bytes()
    if len(text) > 1_000_000:
        raise ScenarioError(f"{src}: file larger than 1 MB")
    try:
        doc = text.decode("utf-8")
        _check_key_depth(doc, src)
        data = tomllib.loads(doc)
    except (tomllib.TOMLDecodeError, UnicodeDecodeError) as exc:
        raise ScenarioError(f"{src}: not valid TOML: {exc}") from exc
    except ValueError as exc:  # e.g. an integer literal of more than 4300 digits
        raise ScenarioError(f"{src}: not a scenario: {exc}") from None
    except (RecursionError, MemoryError):  # arrays or inline tables nested thousands deep
        raise ScenarioError(f"{src}: not a scenario: values nested too deep") from None
    return validate(data, src)


#: Dotted keys and table headers of a scenario have a few parts; the TOML parser's cost grows
#: with the square of their number, so a file of one 50,000-part key would take gigabytes.
MAX_KEY_PARTS = 32


def _check_key_depth(doc: str, src: str) -> None:
    """ScenarioError when a line's key (before ``=``, or a ``[table]`` header) has more than
    :data:`MAX_KEY_PARTS` dotted parts (quoted dots counted too: a conservative test)."""
    for i, line in enumerate(doc.splitlines(), 1):
        head = line.split("=", 1)[0] if "=" in line else line
        if head.count(".") >= MAX_KEY_PARTS:
            raise ScenarioError(f"{src}: line {i}: a key of more than {MAX_KEY_PARTS} dotted "
                                "parts")
