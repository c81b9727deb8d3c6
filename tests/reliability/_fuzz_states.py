"""Fuzz the state files (run as a script by test_state_fuzz.py, in a subprocess, so that an
interpreter crash -- a segfault in compiled code, an abort -- fails the test instead of
killing the test runner).

Saved checkpoints of several closed-loop runs (adaptive LMS, IMLMS, batch-LS numerator, fixed
compensator, sensor and plant noise) and state files of the identifiers are mutated by
hypothesis:

* damage (the digest is not recomputed): byte flips, truncation, an older format, a file of
  another run or another kind in its place. Every load must either raise StateFileError or
  give a loop that runs exactly as the original does.
* edits (the digest recomputed, as a determined editor would): any scalar of the header
  replaced (counters, sizes, flags, names, ranges), any array's dtype, shape or values
  changed, two arrays swapped, a sub-tree taken from another run's checkpoint. Every load must
  either raise StateFileError or give a loop that runs to its end (a different run, since the
  edit is accepted as a state) without any other exception.

Prints one line per example before it runs it (so a crash names it), then a summary line
``fuzz: N examples, R refused, I identical, E edited-and-ran``.
"""

from __future__ import annotations

import copy
import json
import sys
import tempfile
import zipfile
from pathlib import Path

import numpy as np
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

sys.path.insert(0, str(Path(__file__).resolve().parent))

from _statefile import read_entries, write_entries  # noqa: E402

from equivsys.identify import IMLMS, LMS, RLS  # noqa: E402
from equivsys.scenarios import RunInterrupted, load_scenario, run_scenario, validate  # noqa: E402
from equivsys.scenarios.runner import CHECKPOINT, load_checkpoint  # noqa: E402
from equivsys.state import StateFileError, load_state, save_state  # noqa: E402

WORK = Path(tempfile.mkdtemp(prefix="equivsys-fuzz-"))
COUNTS = {"examples": 0, "refused": 0, "identical": 0, "edited": 0}
VERBOSE = "-v" in sys.argv

#: (built-in scenario, horizon s, stop sample)
RUNS = [("helicopter-failure", 30.0, 401), ("dutch-roll-oscillation-classified", 30.0, 333),
        ("helicopter-failure-batch-ls", 40.0, 560), ("helicopter-failure-fixed", 20.0, 150),
        ("spacecraft-model-building", 60.0, 280)]


def _short(name: str, horizon: float):
    d = copy.deepcopy(load_scenario(name).data)
    d["sampling"]["duration_s"] = horizon
    if "faults" in d:
        d["faults"] = [{**f, "t": min(f["t"], horizon / 2)} for f in d["faults"]]
    d.get("merit", {}).pop("windows", None)
    if "supervisor" in d:
        d["supervisor"] = {**d["supervisor"], "wait_s": min(d["supervisor"].get("wait_s", 50),
                                                              horizon / 3)}
    return validate(d, name)


def _record(sim) -> list[np.ndarray]:
    rec = sim.record
    return [rec.t, rec.y, rec.y_plant, rec.u, rec.y_model, rec.y_lms,
            *(rec.merit[k] for k in sorted(rec.merit))]


def _prepare():
    ckpts = {}
    for name, horizon, stop in RUNS:
        folder = WORK / name
        try:
            run_scenario(_short(name, horizon), checkpoint_dir=folder, stop_at=stop)
        except RunInterrupted:
            pass
        scenario, seed, sim = load_checkpoint(folder)
        sim.run()
        ckpts[name] = (folder / CHECKPOINT, _record(sim))
    states = {}
    rng = np.random.default_rng(3)
    y, u = rng.standard_normal((60, 2)), rng.standard_normal((60, 1))
    for kind, f in (("lms", LMS(3, 1, 2, mu=0.01, n_beta=2)),
                    ("imlms", IMLMS([1.2, -0.5], 2, 1, 2, mu_alpha=0.01, mu_beta=0.01)),
                    ("rls", RLS(2, 1, 2, 0.99))):
        for k in range(30):
            f.update(y[k], u[k])
        path = WORK / f"{kind}.state"
        save_state(f, path)
        g = load_state(path)
        preds = [g.update(y[k], u[k])[0] for k in range(30, 60)]
        states[kind] = (path, np.array(preds))
    return ckpts, states


CKPTS, STATES = _prepare()
NAMES = sorted(CKPTS)


def _run_checkpoint(data: bytes, original: list[np.ndarray] | None, label: str) -> str:
    """Load mutated checkpoint bytes and run the loop to its end; the outcome."""
    COUNTS["examples"] += 1
    print(label, flush=True)
    folder = WORK / "case"
    folder.mkdir(exist_ok=True)
    (folder / CHECKPOINT).write_bytes(data)
    try:
        _, _, sim = load_checkpoint(folder)
    except StateFileError as exc:
        msg = str(exc)
        assert "\n" not in msg and msg, (label, msg)
        COUNTS["refused"] += 1
        return "refused"
    sim.run()
    got = _record(sim)
    same = original is not None and len(got) == len(original) and all(
        a.shape == b.shape and np.array_equal(a, b, equal_nan=True)
        for a, b in zip(got, original, strict=True))
    if same:
        COUNTS["identical"] += 1
        return "identical"
    assert original is None, f"{label}: a damaged file loaded and ran differently"
    COUNTS["edited"] += 1
    if VERBOSE:
        print("  -> loaded and ran", flush=True)
    return "edited"


def _run_state(kind: str, data: bytes, damaged: bool, label: str) -> None:
    COUNTS["examples"] += 1
    print(label, flush=True)
    path, preds = STATES[kind]
    case = WORK / f"case-{kind}.state"
    case.write_bytes(data)
    try:
        f = load_state(case)
    except StateFileError as exc:
        assert "\n" not in str(exc), (label, str(exc))
        COUNTS["refused"] += 1
        return
    rng = np.random.default_rng(3)
    y, u = rng.standard_normal((60, 2)), rng.standard_normal((60, 1))
    got = np.array([f.update(y[k], u[k])[0] for k in range(30, 60)])
    if got.shape == preds.shape and np.array_equal(got, preds, equal_nan=True):
        COUNTS["identical"] += 1
        return
    assert not damaged, f"{label}: a damaged file loaded and ran differently"
    COUNTS["edited"] += 1
    if VERBOSE:
        print("  -> loaded and ran", flush=True)


# --------------------------------------------------------------------------------- damage

FUZZ = settings(max_examples=45, derandomize=True, database=None, deadline=None,
                suppress_health_check=list(HealthCheck), print_blob=True)


@FUZZ
@given(name=st.sampled_from(NAMES), where=st.floats(0, 1), mask=st.integers(1, 255))
def fuzz_byte_flips(name, where, mask):
    path, ref = CKPTS[name]
    data = bytearray(path.read_bytes())
    i = min(int(where * len(data)), len(data) - 1)
    data[i] ^= mask
    _run_checkpoint(bytes(data), ref, f"flip {name} byte {i} ^ {mask}")


@FUZZ
@given(name=st.sampled_from(NAMES), where=st.floats(0, 1))
def fuzz_truncation(name, where):
    path, ref = CKPTS[name]
    data = path.read_bytes()
    _run_checkpoint(data[:int(where * len(data))], ref, f"truncate {name} at {where:.4f}")


@FUZZ
@given(kind=st.sampled_from(sorted(STATES)), where=st.floats(0, 1), mask=st.integers(1, 255),
       cut=st.booleans())
def fuzz_state_damage(kind, where, mask, cut):
    data = bytearray(STATES[kind][0].read_bytes())
    i = min(int(where * len(data)), len(data) - 1)
    if cut:
        data = data[:i]
    else:
        data[i] ^= mask
    _run_state(kind, bytes(data), True, f"{'cut' if cut else 'flip'} {kind} at {i}")


def fuzz_other_files():
    """Another run's checkpoint, a file of another kind, an older format, not a zip."""
    for a in NAMES:
        for b in NAMES:
            if a != b:
                assert _run_checkpoint(CKPTS[b][0].read_bytes(), None,
                                       f"{b} in place of {a}") != "identical"
    for kind in STATES:
        assert _run_checkpoint(STATES[kind][0].read_bytes(), None, f"{kind} as checkpoint") \
            == "refused"
    header, arrays = read_entries(CKPTS[NAMES[0]][0])
    old = WORK / "old.state"
    write_entries(old, {**header, "version": 2}, arrays)
    assert _run_checkpoint(old.read_bytes(), None, "format 2") == "refused"
    for junk in (b"", b"PK\x05\x06" + bytes(18), b"{}", json.dumps({"k": 1}).encode()):
        assert _run_checkpoint(junk, None, f"junk {junk[:8]!r}") == "refused"
    buf = WORK / "deflated.zip"  # a compressed (zip-bomb shaped) entry
    with zipfile.ZipFile(buf, "w", zipfile.ZIP_DEFLATED) as z:
        z.writestr("__header__.npy", CKPTS[NAMES[0]][0].read_bytes())
    assert _run_checkpoint(buf.read_bytes(), None, "deflated entry") == "refused"


# --------------------------------------------------------------------------------- edits

def _paths(tree, where=()):
    """Paths to the scalar leaves and the array references of a header body."""
    if isinstance(tree, dict):
        if "__array__" in tree or "__float__" in tree or "__complex__" in tree:
            yield where, tree
            return
        for k, v in tree.items():
            yield from _paths(v, (*where, k))
    elif isinstance(tree, list):
        for i, v in enumerate(tree):
            yield from _paths(v, (*where, i))
    else:
        yield where, tree


def _set(tree, path, value):
    for k in path[:-1]:
        tree = tree[k]
    tree[path[-1]] = value


def _get(tree, path):
    for k in path:
        tree = tree[k]
    return tree


LEAVES = {}
for _name in NAMES:
    _h, _a = read_entries(CKPTS[_name][0])
    LEAVES[_name] = [p for p, v in _paths(_h["body"]) if not isinstance(v, dict)]
    LEAVES[_name + ":arrays"] = [p for p, v in _paths(_h["body"]) if isinstance(v, dict)
                                 and "__array__" in v]

REPLACEMENTS = st.one_of(
    st.sampled_from([0, 1, -1, 2, 3, 7, 40, -100, 10 ** 9, 2 ** 31, 2 ** 63 - 1, -2 ** 63,
                     10 ** 30, 0.5, -0.0, 1e308, -1e308, True, False, None, "", "x",
                     "adaptive", "gamma", "zoh", "rk2", [], {}, [1, 2], {"a": 1},
                     {"__float__": "nan"}, {"__float__": "inf"}, {"__float__": "-inf"}]),
    st.integers(-5, 5).map(lambda d: ("delta", d)))


@settings(max_examples=150, derandomize=True, database=None, deadline=None,
          suppress_health_check=list(HealthCheck), print_blob=True)
@given(name=st.sampled_from(NAMES), data=st.data(), new=REPLACEMENTS)
def fuzz_header_edits(name, data, new):
    path, ref = CKPTS[name]
    header, arrays = read_entries(path)
    leaf = data.draw(st.sampled_from(LEAVES[name]))
    old = _get(header["body"], leaf)
    if isinstance(new, tuple):
        if not isinstance(old, int | float) or isinstance(old, bool):
            return
        new = old + new[1]
    _set(header["body"], leaf, new)
    out = WORK / "edit.state"
    write_entries(out, header, arrays)
    _run_checkpoint(out.read_bytes(), ref if new == old and type(new) is type(old) else None,
                    f"edit {name} {'.'.join(map(str, leaf))}: {old!r} -> {new!r}")


ARRAY_EDITS = ["float32", "int64", "float64", "bool", "complex128", "object", ">f8", "drop",
               "grow", "2d", "empty", "nan", "inf", "huge", "negative", "transpose", "swap"]


@settings(max_examples=140, derandomize=True, database=None, deadline=None,
          suppress_health_check=list(HealthCheck), print_blob=True)
@given(name=st.sampled_from(NAMES), data=st.data(), how=st.sampled_from(ARRAY_EDITS))
def fuzz_array_edits(name, data, how):
    path, ref = CKPTS[name]
    header, arrays = read_entries(path)
    leaf = data.draw(st.sampled_from(LEAVES[name + ":arrays"]))
    key = _get(header["body"], leaf)["__array__"]
    a = arrays[key]
    if how in ("float32", "int64", "float64", "bool", "complex128", ">f8"):
        b = a.astype(how)
    elif how == "object":
        b = a.astype(object)
    elif how == "drop":
        b = a.reshape(-1)[:-1] if a.size else np.zeros(1)
    elif how == "grow":
        b = np.concatenate([a.reshape(-1), np.ones(1, a.dtype)])
    elif how == "2d":
        b = a.reshape(1, -1)
    elif how == "empty":
        b = np.zeros((0,) + a.shape[1:], a.dtype)
    elif how == "transpose":
        b = a.T.copy() if a.ndim > 1 else a[::-1].copy()
    elif how == "swap":
        other = data.draw(st.sampled_from(sorted(arrays)))
        arrays[key], arrays[other] = arrays[other], a
        b = arrays[key]
    else:
        b = a.copy()
        if b.size:
            flat = b.reshape(-1)
            i = data.draw(st.integers(0, flat.size - 1))
            if b.dtype.kind == "f":
                flat[i] = {"nan": np.nan, "inf": np.inf, "huge": 1e300, "negative": -1.0}[how]
            elif b.dtype.kind == "i":
                flat[i] = {"nan": -1, "inf": 2 ** 62, "huge": 10 ** 12, "negative": -1}[how]
            elif b.dtype.kind == "b":
                flat[i] = not flat[i]
    arrays[key] = b
    out = WORK / "edit.state"
    write_entries(out, header, arrays)
    unchanged = b.dtype == a.dtype and b.shape == a.shape and np.array_equal(b, a,
                                                                            equal_nan=True)
    _run_checkpoint(out.read_bytes(), ref if unchanged else None,
                    f"array {name} {'.'.join(map(str, leaf))} {a.dtype}{a.shape}: {how}")


@settings(max_examples=40, derandomize=True, database=None, deadline=None,
          suppress_health_check=list(HealthCheck), print_blob=True)
@given(a=st.sampled_from(NAMES), b=st.sampled_from(NAMES), data=st.data())
def fuzz_mixed_trees(a, b, data):
    """A sub-tree of another run's checkpoint in place of this one's (a mixed file)."""
    ha, aa = read_entries(CKPTS[a][0])
    hb, ab = read_entries(CKPTS[b][0])
    tables = [p for p, _ in _subtables(ha["body"]) if p and _has(hb["body"], p)]
    if not tables:
        return
    p = data.draw(st.sampled_from(tables))
    sub = copy.deepcopy(_get(hb["body"], p))
    for _, ref in _paths(sub):  # move the other file's arrays in under new names
        if isinstance(ref, dict) and "__array__" in ref:
            new = f"m{len(aa)}"
            aa[new] = ab[ref["__array__"]]
            ref["__array__"] = new
    old = _get(ha["body"], p)
    _set(ha["body"], p, sub)
    used = {r["__array__"] for _, r in _paths(ha["body"]) if isinstance(r, dict)
            and "__array__" in r}
    aa = {k: v for k, v in aa.items() if k in used}
    out = WORK / "mixed.state"
    write_entries(out, ha, aa)
    same = a == b or old == sub
    _run_checkpoint(out.read_bytes(), CKPTS[a][1] if same else None,
                    f"mixed {a} <- {b} at {'.'.join(map(str, p))}")


def _subtables(tree, where=()):
    if isinstance(tree, dict) and not any(k.startswith("__") for k in tree):
        yield where, tree
        for k, v in tree.items():
            yield from _subtables(v, (*where, k))
    elif isinstance(tree, list):
        for i, v in enumerate(tree):
            yield from _subtables(v, (*where, i))


def _has(tree, path) -> bool:
    try:
        _get(tree, path)
    except (KeyError, IndexError, TypeError):
        return False
    return True


@settings(max_examples=70, derandomize=True, database=None, deadline=None,
          suppress_health_check=list(HealthCheck), print_blob=True)
@given(kind=st.sampled_from(sorted(STATES)), data=st.data(), new=REPLACEMENTS)
def fuzz_state_edits(kind, data, new):
    header, arrays = read_entries(STATES[kind][0])
    leaves = list(_paths(header["body"]))
    leaf, old = data.draw(st.sampled_from(leaves))
    if isinstance(old, dict) and "__array__" in old and data.draw(st.booleans()):
        key = old["__array__"]
        a = arrays[key]
        arrays[key] = data.draw(st.sampled_from([
            a.reshape(-1)[:-1], np.concatenate([a.reshape(-1), a.reshape(-1)]),
            a.astype(np.int64), np.full_like(a, np.nan) if a.dtype.kind == "f" else -a,
            a.reshape(1, -1)]))
        label = f"state {kind} array {'.'.join(map(str, leaf))}"
    else:
        if isinstance(new, tuple):
            if not isinstance(old, int | float) or isinstance(old, bool):
                return
            new = old + new[1]
        _set(header["body"], leaf, new)
        label = f"state {kind} {'.'.join(map(str, leaf))}: {old!r} -> {new!r}"
    out = WORK / f"edit-{kind}.state"
    write_entries(out, header, arrays)
    _run_state(kind, out.read_bytes(), False, label)


def fuzz_counters():
    """Every sample counter of two checkpoints set out of step (and all of them together)."""
    for name in ("helicopter-failure", "helicopter-failure-fixed"):
        header, arrays = read_entries(CKPTS[name][0])
        sim = header["body"]["sim"]
        k, n = sim["k"], sim["N"]
        ctl = sim["controller"]
        edits = {"k": ("k",), "N": ("N",), "plant.k": ("plant", "k"),
                 "plant.next_fault": ("plant", "next_fault")}
        if "identifier" in ctl:
            edits["identifier.count"] = ("controller", "identifier", "count")
        for label, path in edits.items():
            for v in (-100, -1, k - 1, k + 1, n, n + 1, 10 ** 9):
                h = copy.deepcopy(header)
                _set(h["body"]["sim"], path, v)
                out = WORK / "counter.state"
                write_entries(out, h, arrays)
                _run_checkpoint(out.read_bytes(), None if v != _get(sim, path) else
                                CKPTS[name][1], f"counter {name} {label} = {v}")
        for key in [("controller", "ci")] if "ci" in ctl else [("merit", "c")]:
            ref = _get(sim, key)["__array__"]
            for v in (-100, k - 1, k + 1, 10 ** 9):
                a = dict(arrays)
                a[ref] = a[ref].copy()
                a[ref][0] = v
                out = WORK / "counter.state"
                write_entries(out, header, a)
                _run_checkpoint(out.read_bytes(), None, f"counter {name} {key}[0] = {v}")
        h = copy.deepcopy(header)  # all together one sample back: consistent but for the
        for path in (("k",), ("plant", "k")):  # figures of merit and the controller
            _set(h["body"]["sim"], path, k - 1)
        out = WORK / "counter.state"
        write_entries(out, h, arrays)
        _run_checkpoint(out.read_bytes(), None, f"counter {name} k, plant.k = {k - 1}")


def main() -> int:
    fuzz_other_files()
    fuzz_counters()
    for fn in (fuzz_byte_flips, fuzz_truncation, fuzz_state_damage, fuzz_header_edits,
               fuzz_array_edits, fuzz_mixed_trees, fuzz_state_edits):
        fn()
    print("fuzz: {examples} examples, {refused} refused, {identical} identical, "
          "{edited} edited-and-ran".format(**COUNTS), flush=True)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
