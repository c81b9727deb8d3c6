"""Identify a model from a measured record and validate it: the ``equivsys identify`` workflow.

:func:`identify_file` reads a CSV record (:mod:`equivsys.datafile`), fits a shared-denominator
model on the first part of it with one of the identifiers (batch least squares, or the
recursive RLS, LMS, normalized LMS or IMLMS of chapter II), validates the model on the held-out
part (:mod:`equivsys.validate`) and writes, atomically, into one folder:

* ``model.json`` -- the model (:meth:`~equivsys.models.ArmaModel.to_dict`; read back with
  :meth:`~equivsys.models.ArmaModel.from_dict`);
* ``fit.json`` -- the held-out one-step and free-run fit per output, the order selection table
  (``--order auto``), the residual test verdicts, the modes and the settings;
* ``modes.md`` -- the modes table (natural frequency, damping, residues);
* ``compare.png`` (measured against predicted and simulated), ``residuals.png`` (residual
  correlations with their bounds), ``poles.png`` (the pole map).
"""

from __future__ import annotations

import io
import json
import math
import os
import stat
import time
import warnings
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from equivsys.datafile import DataFileError, read_csv, resolve_column
from equivsys.fit_methods import (
    METHODS,
    NLMS_MU,
    DivergedError,
    FitError,
    divergence_bound,
    fit_model,
)
from equivsys.identify import InsufficientExcitation
from equivsys.io import atomic_write_bytes, atomic_write_json, atomic_write_text
from equivsys.models import ArmaModel
from equivsys.report import validation as figures
from equivsys.validate import compare, modes, residual_test, select_order

__all__ = ["METHODS", "NLMS_MU", "FitError", "DivergedError", "FitResult", "identify_file",
           "fit_model", "divergence_bound"]

FILES = ("model.json", "fit.json", "modes.md", "compare.png", "residuals.png", "poles.png")


@dataclass
class FitResult:
    """What :func:`identify_file` computed and wrote.

    Attributes
    ----------
    model : ArmaModel
        The identified model.
    order : int
        Its denominator order.
    one_step : dict
        Output name to the held-out one-step fit, percent.
    free_run : dict
        Output name to the held-out free-run fit, percent.
    summary : dict
        The content of ``fit.json``.
    files : list of Path
        Files written.
    timings : dict
        Wall-clock seconds of each stage (``"read"``, ``"fit"``, ``"validate"``, ``"write"``);
        not written to ``fit.json``, which depends on the record and the settings only.
    notes : list of str
        Warnings about the settings that did not stop the fit (one line each, starting with
        the argument: ``"dt: ..."``).
    """

    model: ArmaModel
    order: int
    one_step: dict[str, float]
    free_run: dict[str, float]
    summary: dict[str, Any]
    files: list[Path]
    timings: dict[str, float]
    notes: list[str]


def _finite(x: Any) -> Any:
    """JSON-safe: non-finite numbers become None, arrays lists."""
    if isinstance(x, dict):
        return {k: _finite(v) for k, v in x.items()}
    if isinstance(x, list | tuple | np.ndarray):
        return [_finite(v) for v in x]
    if isinstance(x, np.bool_ | bool):
        return bool(x)
    if isinstance(x, np.integer):
        return int(x)
    if isinstance(x, float | np.floating):
        return float(x) if math.isfinite(x) else None
    return x


def _png(fig: Any) -> bytes:
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=110)
    return buf.getvalue()


def identify_file(path: str | os.PathLike, inputs: Sequence[str], outputs: Sequence[str],
                  dt: float, order: int | str = "auto", method: str = "arx", *,
                  out: str | os.PathLike, split: float = 0.7,
                  known_model: str | os.PathLike | ArmaModel | None = None,
                  mu: float | None = None,
                  max_order: int = 10, criterion: str = "validation", direct: bool = False,
                  delay: int = 1) -> FitResult:
    """Identify, validate and write a model from a CSV record (``equivsys identify``).

    Parameters
    ----------
    path : path-like
        The record (see :func:`equivsys.datafile.read_csv`).
    inputs : sequence of str
        Input column names (m).
    outputs : sequence of str
        Output column names (r).
    dt : float
        Sample period, s.
    order : int or "auto"
        Denominator order, or chosen by :func:`~equivsys.validate.select_order` over
        ``1..max_order`` with ``criterion``.
    method : {"arx", "rls", "lms", "nlms", "imlms"}
        Identifier (see :func:`fit_model`).
    out : path-like
        Output folder (created).
    split : float
        Fraction of the record used for estimation; the rest is held out, in (0, 1).
    known_model : path-like or ArmaModel, optional
        imlms: a ``model.json`` (or model) whose denominator is held fixed.
    mu : float, optional
        LMS/IMLMS/NLMS step size (defaults as in :func:`fit_model`).
    max_order : int
        Largest order tried by ``order="auto"``.
    criterion : {"validation", "aic", "one-step"}
        Order criterion for ``order="auto"``.
    direct : bool
        arx: fit a direct term.
    delay : int
        arx: input delay in samples.

    Returns
    -------
    FitResult
        Model, fits and the files written.

    Raises
    ------
    equivsys.datafile.DataFileError, FitError
        Bad file or settings, with a one-line message (an input that is zero throughout:
        ``"U: ..."``). An input that does not excite every lag of the model fitted is not an
        error: its :class:`~equivsys.identify.InsufficientExcitation` warning is one of the
        result's ``notes``.

    Examples
    --------
    >>> import numpy as np, tempfile, pathlib
    >>> from equivsys.datafile import write_csv
    >>> d = pathlib.Path(tempfile.mkdtemp())
    >>> rng = np.random.default_rng(0); u = rng.standard_normal(400); y = np.zeros(400)
    >>> for k in range(1, 400): y[k] = 0.9 * y[k-1] + 0.4 * u[k-1]
    >>> _ = write_csv(d / "rec.csv", ["u", "y"], np.column_stack((u, y)))
    >>> res = identify_file(d / "rec.csv", ["u"], ["y"], 0.1, order=1, out=d / "fit")
    >>> round(res.free_run["y"], 6), sorted(p.name for p in res.files)[:2]
    (100.0, ['compare.png', 'fit.json'])
    """
    inputs, outputs = list(inputs), list(outputs)
    if not inputs or not outputs:
        raise FitError("inputs, outputs: give at least one input and one output column")
    overlap = set(inputs) & set(outputs)
    if overlap:
        raise FitError(f"inputs, outputs: column {sorted(overlap)[0]!r} is given as both")
    if isinstance(dt, bool) or not isinstance(dt, int | float) or not (math.isfinite(dt)
                                                                      and dt > 0):
        raise FitError(f"dt: expected a positive sample period in seconds, got {dt!r}")
    if not (isinstance(split, int | float) and 0.0 < split < 1.0):
        raise FitError(f"split: expected a fraction between 0 and 1, got {split!r}")
    if method not in METHODS:
        raise FitError(f"method: expected one of {', '.join(METHODS)}, got {method!r}")
    if order != "auto" and (isinstance(order, bool) or not isinstance(order, int | np.integer)
                            or order < 1):
        raise FitError(f"order: expected a positive integer or 'auto', got {order!r}")
    known = None
    if known_model is not None:
        known = known_model if isinstance(known_model, ArmaModel) else _read_model(known_model)
    t0 = time.perf_counter()
    table = read_csv(path, columns=inputs + outputs)
    U, Y = table.columns(inputs), table.columns(outputs)
    notes = _check_time_column(path, table.names, inputs + outputs, float(dt))
    N = len(table)
    ne = int(round(split * N))
    if ne < 10 or N - ne < 10:
        raise FitError(f"split: {split} of {N} samples leaves {ne} for estimation and "
                       f"{N - ne} held out; at least 10 each are needed")
    timings = {"read": time.perf_counter() - t0}
    # a poor model (an unstable one, a recursive filter stopped near its bound) overflows in
    # its free run and its modes: those numbers are reported as such (-inf fit, None in
    # fit.json), so numpy's RuntimeWarnings about them are not passed on
    with np.errstate(all="ignore"), warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)
        t0 = time.perf_counter()
        selection = None
        try:
            if order == "auto":
                with warnings.catch_warnings():  # the orders tried: only the fit's is noted
                    warnings.simplefilter("ignore", InsufficientExcitation)
                    selection = select_order(Y, U, range(1, int(max_order) + 1), criterion,
                                             split=split, direct=direct, delay=delay,
                                             dt=float(dt))
                order = selection.order
            with warnings.catch_warnings(record=True) as caught:
                warnings.simplefilter("always", InsufficientExcitation)
                model = fit_model(method, Y[:ne], U[:ne], int(order), dt=float(dt), mu=mu,
                                  known_model=known, direct=direct, delay=delay)
            for w in caught:
                if issubclass(w.category, InsufficientExcitation):
                    notes.append(str(w.message).splitlines()[0])
                else:  # not ours to keep: passed on as it came
                    warnings.warn_explicit(w.message, w.category, w.filename, w.lineno)
        except FitError:
            raise
        except (ValueError, TypeError) as exc:
            raise FitError(str(exc).splitlines()[0]) from None
        timings["fit"] = time.perf_counter() - t0
        t0 = time.perf_counter()
        comp = compare({method: model}, Y, U, start=ne, dt=float(dt), output_names=outputs)
        one = dict(zip(outputs, comp.one_step[0].tolist(), strict=True))
        free = dict(zip(outputs, comp.free_run[0].tolist(), strict=True))
        max_lag = max(1, min(25, (N - ne) // 4))
        res = residual_test(model, Y, U, max_lag=max_lag, start=max(ne, model.lags))
        mds = modes(model)
        pngs = {"compare.png": _png(comp.figure),
                "residuals.png": _png(figures.residual_figure(res, output_names=outputs,
                                                              input_names=inputs)),
                "poles.png": _png(figures.pole_map({method: model.poles()}))}
        largest_pole = float(np.max(np.abs(model.poles()), initial=0.0))
        timings["validate"] = time.perf_counter() - t0
    summary = {
        "equivsys_identify": 1,
        "data": {"file": str(path), "samples": N, "inputs": inputs, "outputs": outputs,
                 "dt_s": float(dt)},
        "split": {"fraction": split, "estimation_samples": ne, "held_out_samples": N - ne},
        "method": method, "order": int(order),
        "structure": {"n": model.n, "n_beta": model.n_beta, "delay": model.delay,
                      "direct": bool(direct)},
        "held_out": {"one_step_fit_percent": one, "free_run_fit_percent": free,
                     "note": "fit % = 100 (1 - |y - yh| / |y - mean y|) on the held-out "
                             "samples; the free run starts from rest at the start of the "
                             "record"},
        "stability": {"largest_pole_magnitude": largest_pole, "stable": largest_pole < 1.0},
        "order_selection": None if selection is None else {
            "criterion": selection.criterion, "orders": selection.orders,
            "at_upper_bound": selection.order == max(selection.orders),
            "aic": selection.aic, "one_step_fit_percent": selection.one_step,
            "free_run_fit_percent": selection.free_run},
        "residuals": {"max_lag": max_lag, "confidence": res.confidence,
                      "white": dict(zip(outputs, res.white.tolist(), strict=True)),
                      "independent_of_inputs": {
                          y: dict(zip(inputs, res.independent[i].tolist(), strict=True))
                          for i, y in enumerate(outputs)}},
        "modes": [md.to_dict() for md in mds],
        "files": list(FILES),
    }
    t0 = time.perf_counter()
    out = Path(out)
    written = [atomic_write_json(out / "model.json", model.to_dict()),
               atomic_write_json(out / "fit.json", _finite(summary)),
               atomic_write_text(out / "modes.md", figures.modes_table(
                   mds, input_names=inputs, output_names=outputs) + "\n")]
    written += [atomic_write_bytes(out / name, data) for name, data in pngs.items()]
    timings["write"] = time.perf_counter() - t0
    return FitResult(model, int(order), one, free, summary, written, timings, notes)


#: Relative difference of ``dt`` from the step of a ``t`` column: below the first silently
#: accepted, below the second a note (the column's rounding), beyond an error.
DT_AGREES, DT_ROUNDING = 1e-6, 1e-2


def _check_time_column(path: str | os.PathLike, names: Sequence[str], used: list[str],
                       dt: float) -> list[str]:
    """Compare ``dt`` with the mean step of a ``t`` (or ``t [s]``) column, if the file has one."""
    try:
        tname = resolve_column(str(path), "t", names)
    except DataFileError:
        return []
    if tname not in ("t", "t [s]") or tname in used:
        return []
    try:
        t = read_csv(path, columns=[tname]).columns([tname])[:, 0]
    except DataFileError:  # not a numeric column: nothing to compare
        return []
    if len(t) < 2 or not np.all(np.diff(t) > 0):
        return []
    step = float((t[-1] - t[0]) / (len(t) - 1))
    rel = abs(dt - step) / step
    if rel <= DT_AGREES:
        return []
    text = (f"dt: {dt:g} s given, but the {tname!r} column of {path} steps by {step:.6g} s "
            f"({100 * rel:.2g} % apart)")
    if rel > DT_ROUNDING:
        raise FitError(text)
    return [f"{text}; within the column's rounding, using {dt:g} s"]


#: The largest model file read (a model of a few hundred coefficients is a few kB).
MAX_MODEL_BYTES = 16 << 20


def _read_model(path: str | os.PathLike) -> ArmaModel:
    p = Path(path)
    try:
        st = p.stat()
        if not stat.S_ISREG(st.st_mode):  # a FIFO or a device would block or never end
            raise FitError(f"known_model: {p}: not a regular file")
        if st.st_size > MAX_MODEL_BYTES:
            raise FitError(f"known_model: {p}: larger than {MAX_MODEL_BYTES >> 20} MiB")
        d = json.loads(p.read_text(encoding="utf-8"))
    except FitError:
        raise
    except FileNotFoundError:
        raise FitError(f"known_model: {p}: no such file") from None
    except (RecursionError, MemoryError):
        raise FitError(f"known_model: {p}: not a model file (nested too deep)") from None
    except (OSError, UnicodeDecodeError, ValueError) as exc:  # JSONDecodeError, huge ints
        raise FitError(f"known_model: {p}: not a model file ({str(exc).splitlines()[0]})") \
            from None
    try:
        return ArmaModel.from_dict(d)
    except ValueError as exc:
        raise FitError(f"known_model: {p}: {exc}") from None
