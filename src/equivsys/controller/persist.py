"""The adaptive controller's state dict: everything it needs to continue, bit for bit.

:func:`controller_state` describes an :class:`~equivsys.controller.AdaptiveController` as plain
data (its components through their own ``state_dict``); :func:`controller_from_state` rebuilds
one, checking every entry against the configuration it describes (sizes, counters, ranges), so
that an edited or damaged file is a :class:`~equivsys.state.StateFileError`, never a crash.
"""

from __future__ import annotations

from collections import deque
from typing import Any

import numpy as np

from equivsys.controller import step as _k
from equivsys.controller.probation import ProbationRecord
from equivsys.controller.trace import TRACE_KEYS
from equivsys.identify import IMLMS, LMS, NumeratorWindow
from equivsys.identify.lms import LmsSnapshot
from equivsys.probe import probe_schedule
from equivsys.state import Reader, dump, plain, restore
from equivsys.supervise.checks import ConvergenceMonitor, DivergenceMonitor

__all__ = ["controller_state", "controller_from_state"]

#: Events a state file may hold at most.
MAX_EVENTS = 1_000_000


def controller_state(ctl: Any) -> dict[str, Any]:
    """The state dict of ``ctl`` (see :meth:`AdaptiveController.state_dict`).

    Parameters
    ----------
    ctl : AdaptiveController
        The controller.

    Returns
    -------
    dict
        Plain data.
    """
    tr = ctl.trace  # drained, with its b11 column
    snap = ctl._ident0
    conv, div = ctl._conv.compiled_state, ctl._div.compiled_state
    win = ctl._window
    probe, probe_on, probe_done = ctl._probe.saved()
    return {
        "model": dump(ctl.model), "compensator": dump(ctl.compensator),
        "last_good": None if ctl._last_good is ctl.compensator else dump(ctl._last_good),
        "last_good_model": None if ctl._last_good_model is ctl.model
        else dump(ctl._last_good_model),
        "identifier": dump(ctl.identifier),
        "ident0": {"ai": snap.ai, "beta": snap.beta, "XS": snap.XS, "US": snap.US,
                   "cnt": snap.cnt},
        "supervisor": dump(ctl.cfg), "design": plain(ctl.design), "dt": ctl.dt,
        "update": ctl.update_kind, "numerator": ctl.numerator,
        "imlms_options": plain(ctl.imlms_options), "rho": ctl.rho,
        "Q": None if ctl.Q is None else ctl.Q, "merit": dump(ctl.merit),
        "conv": {"window": ctl._conv.window, "tol": ctl._conv.tol, "eps": ctl._conv.eps,
                 "buf": conv.buf, "ci": conv.ci},
        "div": {"di": div.di, "df": div.df},
        "window_size": list(ctl._window_size),
        "window": None if win is None else {
            "history": win.history, "min_samples": win.min_samples,
            "max_samples": win.max_samples, "Y": win.compiled_state.Y,
            "U": win.compiled_state.U, "cnt": int(win.compiled_state.cnt[0])},
        "cf": ctl._cf, "ci": ctl._ci, "last_pred": ctl._last_pred, "probe_u": ctl._probe_u,
        "probe": None if probe is None else plain(probe),
        "probe_on": bool(probe_on), "probe_done": bool(probe_done),
        "events": [plain(e) for e in ctl.events], "last_info": plain(ctl._last_info),
        "probation": ctl._probation.saved(),
        "y_ref": None if ctl._y_ref is None else np.array(ctl._y_ref, dtype=float),
        "episodes": ctl._episodes.saved(ctl.events),
        "trace_limit": tr["t"].maxlen,
        "trace": _packed_trace(tr),
    }


#: The trace's scalar columns, each stored as one 1-D array.
_TRACE_FLOATS = ("t", "sigma_c", "sigma_i", "sigma_lms", "b11")


def _packed_trace(tr: dict) -> dict[str, np.ndarray]:
    """The trace as a few arrays, however many rows it holds: each scalar column as a 1-D
    array, the per-row parameter vectors ``theta`` concatenated, with their lengths."""
    out = {key: np.array(list(tr[key]), dtype=float) for key in _TRACE_FLOATS}
    out["n_alpha"] = np.array(list(tr["n_alpha"]), dtype=np.int64)
    rows = list(tr["theta"])
    out["theta_len"] = np.array([np.size(v) for v in rows], dtype=np.int64)
    out["theta"] = (np.concatenate([np.ravel(v) for v in rows]).astype(float) if rows
                    else np.zeros(0))
    return out


def _trace_rows(tr: Reader, limit: int) -> dict[str, deque]:
    """The trace's deques from their saved form (see :func:`_packed_trace`), every array
    checked: the row count at most ``limit``, every column as long, the lengths of the
    parameter vectors non-negative and summing to the concatenation's length, ``n_alpha``
    within each row; files of the earlier layout (one list per column) are read too."""
    keys = TRACE_KEYS
    if isinstance(tr.raw("theta"), list):  # the earlier layout: a list per column
        rows = {key: deque(tr.list(key, limit), maxlen=limit) for key in keys}
        if len({len(v) for v in rows.values()}) > 1:
            raise ValueError("trace: its columns have different lengths")
        return rows
    cols = {key: tr.array(key, (None,), finite=key == "t") for key in _TRACE_FLOATS}
    n = cols["t"].shape[0]
    if n > limit:
        raise ValueError(f"trace: {n} rows, more than its limit {limit}")
    lens = _int_array(tr, "theta_len", (n,))
    n_alpha = _int_array(tr, "n_alpha", (n,))
    flat = tr.array("theta", (int(lens.sum()),), finite=False)
    for key in _TRACE_FLOATS:
        if cols[key].shape != (n,):
            raise ValueError(f"trace.{key}: {cols[key].shape[0]} rows, trace.t has {n}")
    if np.any(n_alpha > lens):
        raise ValueError("trace.n_alpha: more denominator entries than a row's parameters")
    theta = np.split(flat, np.cumsum(lens)[:-1]) if n else []
    out = {key: deque(cols[key].tolist(), maxlen=limit) for key in _TRACE_FLOATS}
    out["theta"] = deque(theta, maxlen=limit)
    out["n_alpha"] = deque(n_alpha.tolist(), maxlen=limit)
    return {key: out[key] for key in keys}


def _int_array(r: Reader, key: str, shape, lo: int | None = 0) -> np.ndarray:
    a = r.array(key, shape, np.int64)
    if lo is not None and np.any(a < lo):
        raise ValueError(f"{r.where}.{key}: entries must be >= {lo}")
    return a


def _ident0_counters(r: Reader) -> np.ndarray:
    """The restart point's counters: ``[samples, updates, diverged_at]``; files written before
    the divergence flag hold the first two (the flag is then clear)."""
    a = r.array("cnt", None, np.int64)
    if a.shape == (2,):
        a = np.append(a, -1)
    if a.shape != (3,) or np.any(a[:2] < 0) or a[2] < -1:
        raise ValueError(f"{r.where}.cnt: expected [samples, updates, diverged_at] (>= 0, "
                         f">= 0, >= -1), got {a.tolist()}")
    return a


def controller_from_state(cls: type[Any], d: dict[str, Any] | Reader) -> Any:
    """Rebuild an AdaptiveController from :func:`controller_state` (every entry checked).

    Parameters
    ----------
    cls : type
        :class:`~equivsys.controller.AdaptiveController`.
    d : dict or Reader
        The state dict.

    Returns
    -------
    AdaptiveController
        Ready to continue.
    """
    r = Reader(d, "controller")
    model = r.obj("model", "modal-model")
    comp = r.obj("compensator", "compensator")
    ident = restore(r.raw("identifier"), None, f"{r.where}.identifier")
    if not isinstance(ident, LMS | IMLMS):
        raise ValueError("identifier: expected an LMS or IMLMS filter")
    cfg = r.obj("supervisor", "supervisor-config")
    dt = r.float("dt", 0.0)
    if not dt > 0:
        raise ValueError(f"dt: expected a positive sample period, got {dt}")
    if model.n != comp.n:
        raise ValueError(f"model: has {model.n} states, the compensator {comp.n}")
    if model.dt != dt:
        raise ValueError(f"model.dt: {model.dt} differs from the controller's dt {dt}")
    design = r.raw("design")
    if not isinstance(design, dict):
        raise ValueError("design: expected a table")
    merit = r.obj("merit", "merit-tracker")
    ws = r.list("window_size", 2)
    if len(ws) != 2 or not all(isinstance(v, int) and v >= 1 for v in ws):
        raise ValueError("window_size: expected two positive integers")
    ctl = cls(model, comp, ident, cfg, design, dt, merit.y_amp,
              update=r.str("update", ("gamma", "increment", "realize")),
              merit_normalization=merit.normalization,
              numerator=r.str("numerator", ("adaptive", "batch-ls")), window=tuple(ws),
              imlms_options=r.raw("imlms_options") if isinstance(r.raw("imlms_options"), dict)
              else None, probe=None)
    ctl.merit = merit
    ctl.rho = r.float("rho", 0.0)
    ctl.Q = None if not r.has("Q") else r.array("Q", (model.n, model.n))
    if r.has("last_good"):
        ctl._last_good = r.obj("last_good", "compensator")
    if r.has("last_good_model"):
        ctl._last_good_model = r.obj("last_good_model", "modal-model")
    if ctl._last_good_model.n != ctl._last_good.n:
        raise ValueError("last_good_model: does not match the last good compensator")
    if ctl._last_good_model.dt != dt:
        raise ValueError(f"last_good_model.dt: {ctl._last_good_model.dt} differs from the "
                         f"controller's dt {dt}")
    if (ctl._last_good.m, ctl._last_good.r) != (comp.m, comp.r):
        raise ValueError("last_good: its inputs and outputs differ from the compensator's")
    # the identifier's restart point: the same sizes as the identifier
    s0 = r.sub("ident0")
    st = ident.compiled_state
    ctl._ident0 = LmsSnapshot(s0.array("ai", st.ai.shape), s0.array("beta", st.beta.shape),
                              s0.array("XS", st.XS.shape, finite=False),
                              s0.array("US", st.US.shape, finite=False),
                              _ident0_counters(s0))
    # supervisor monitors
    cr = r.sub("conv")
    conv = ConvergenceMonitor(cr.int("window", 1, 10 ** 7), cr.float("tol", 0.0),
                              cr.float("eps", 0.0), width=st.ai.size + st.beta.size)
    cst = conv.compiled_state
    cst.buf[...] = cr.array("buf", cst.buf.shape, finite=False)
    ci = _int_array(cr, "ci", (3,))
    if ci[0] >= cst.buf.shape[0] or ci[1] > cst.buf.shape[0] or ci[2] != cst.buf.shape[1]:
        raise ValueError("conv.ci: inconsistent with the ring")
    cst.ci[:] = ci
    ctl._conv = conv
    dr = r.sub("div")
    di = _int_array(dr, "di", (2,))
    df = dr.array("df", (2,), finite=False)
    ctl._div = DivergenceMonitor(float(df[0]), int(di[1]), float(df[1]))
    ctl._div.compiled_state.di[0] = di[0]
    if r.has("window"):
        wr = r.sub("window")
        win = NumeratorWindow(ident.r, ident.m, history=wr.int("history", 1, 10 ** 6),
                              min_samples=wr.int("min_samples", 1, 10 ** 8),
                              max_samples=wr.int("max_samples", 1, 10 ** 8))
        wst = win.compiled_state
        wst.Y[...] = wr.array("Y", wst.Y.shape, finite=False)
        wst.U[...] = wr.array("U", wst.U.shape, finite=False)
        wst.cnt[0] = wr.int("cnt", 0)
        ctl._window = win
    elif ctl.numerator == "batch-ls":
        raise ValueError("window: a batch-LS controller needs its window")
    else:
        ctl._window = None
    # the per-sample numbers
    ctl._cf[:] = r.array("cf", ctl._cf.shape, finite=False)
    cin = _int_array(r, "ci", ctl._ci.shape, lo=None)
    for name in ("k", "skipped", "changes", "trace_n", "every", "loss_ticks", "skip_gap",
                 "win_n", "grow", "grow_windows"):
        if cin[_k.CI[name]] < 0:
            raise ValueError(f"ci: {name} must be >= 0")
    if cin[_k.CI["every"]] != ctl._ci[_k.CI["every"]]:
        raise ValueError("ci: the decision interval does not match the supervisor settings")
    cin[_k.CI["trace_n"]] = 0  # drained when saved
    if ident.samples > cin[_k.CI["k"]]:
        raise ValueError(f"identifier.count: {ident.samples} samples, more than the "
                         f"controller's {int(cin[_k.CI['k']])}")
    ctl._ci[:] = cin
    ctl._last_pred[:] = r.array("last_pred", ctl._last_pred.shape, finite=False)
    ctl._probe_u[:] = r.array("probe_u", ctl._probe_u.shape)
    ctl._probe.restore(_probe(r.raw("probe"), comp.m, dt) if r.has("probe") else None,
                       r.bool("probe_on"), r.bool("probe_done"))
    ctl.events = [e for e in r.list("events", MAX_EVENTS) if isinstance(e, dict)]
    ctl._episodes.restore(ctl.events, r.list("episodes", 3))
    info = r.raw("last_info")
    ctl._last_info = info if isinstance(info, dict) else {}
    limit = r.int("trace_limit", 1, 10 ** 9)
    ctl._trace.restore(_trace_rows(r.sub("trace"), limit))
    ctl._probation.restore(_probation(r))
    if r.has("y_ref"):
        ref = r.array("y_ref", (2,))
        ctl._y_ref = (float(ref[0]), float(ref[1]))
    ctl._sync()
    return ctl


def _probation(r: Reader):
    """The install on probation, from its saved form (None when there is none)."""
    if not r.has("probation"):
        return None
    p = r.sub("probation")
    action = p.str("action", ("redesign-regulator", "update-model", "add-mode",
                              "remove-mode"))
    t0, y_ref, u_ref, rho = (p.float(key, 0.0) for key in ("t0", "y_ref", "u_ref", "rho"))
    return ProbationRecord(action, t0, y_ref, u_ref, rho, p.float("sigma_i_prev", finite=False))


def _probe(raw, m: int, dt: float):
    """A probe schedule from its saved form, rebuilt through :func:`probe_schedule`."""
    if not isinstance(raw, dict):
        raise ValueError("probe: expected a table")
    keys = ("amplitude", "shape", "pulse_s", "period_s", "start_s", "until_s")
    cfg = {k: raw[k] for k in keys if k in raw}
    if cfg.get("until_s") is not None and not np.isfinite(cfg["until_s"]):
        cfg.pop("until_s")
    return probe_schedule(cfg, m, dt)
