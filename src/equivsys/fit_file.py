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
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from equivsys.datafile import read_csv
from equivsys.identify import IMLMS, LMS, RLS, fit_arx
from equivsys.io import atomic_write_bytes, atomic_write_json, atomic_write_text
from equivsys.models import ArmaModel
from equivsys.report import validation as figures
from equivsys.validate import compare, modes, residual_test, select_order

__all__ = ["METHODS", "FitError", "FitResult", "identify_file", "fit_model"]

METHODS = ("arx", "rls", "lms", "nlms", "imlms")
FILES = ("model.json", "fit.json", "modes.md", "compare.png", "residuals.png", "poles.png")
#: Default step size of the normalized LMS (``--method nlms``): the step is divided by
#: ``eps + |phi|^2``, so mu is a fraction of the a-posteriori correction (0 < mu <= 1).
NLMS_MU = 0.1


class FitError(ValueError):
    """Settings that cannot be used with this record (one-line message)."""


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
    """

    model: ArmaModel
    order: int
    one_step: dict[str, float]
    free_run: dict[str, float]
    summary: dict[str, Any]
    files: list[Path]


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


def _scale(a: np.ndarray) -> np.ndarray:
    s = np.sqrt(np.mean(a ** 2, axis=0))
    return np.where(s > 0, s, 1.0)


def fit_model(method: str, Y: np.ndarray, U: np.ndarray, order: int, *,
              dt: float | None = None,
              mu: float | None = None, known_model: ArmaModel | None = None,
              direct: bool = False, delay: int = 1) -> ArmaModel:
    """Fit one model with the named identifier on an estimation record.

    Parameters
    ----------
    method : {"arx", "rls", "lms", "nlms", "imlms"}
        :func:`~equivsys.identify.fit_arx` (batch least squares); :class:`~equivsys.identify.RLS`
        (exact warm start); :class:`~equivsys.identify.LMS` (eqs 2.38/2.40, on outputs and
        inputs scaled to unit RMS, the YNORM/UNORM of Appendix II, with a warm start); its
        normalized variant ``LMS(normalized=True)``; or :class:`~equivsys.identify.IMLMS`
        (eqs 2.69/2.73, warm start) around the modes of ``known_model``. A recursive filter
        that diverges (its divergence check) is a :class:`FitError` naming ``mu``.
    Y : ndarray, shape (N, r)
        Outputs.
    U : ndarray, shape (N, m)
        Inputs.
    order : int
        Denominator order n (for imlms: the total, known plus incremental).
    dt : float, optional
        Sample period, s.
    mu : float, optional
        LMS/IMLMS step size (default .005, the chapter III value); nlms: the fraction of the
        normalized step, 0 < mu <= 1 (default :data:`NLMS_MU` = .1).
    known_model : ArmaModel, optional
        imlms: the model whose denominator is held fixed.
    direct : bool
        arx only: fit a direct term.
    delay : int
        arx only: input delay, samples.

    Returns
    -------
    ArmaModel
        The model at the end of the record.

    Raises
    ------
    FitError
        An option the method cannot use, or one missing.

    Examples
    --------
    >>> import numpy as np
    >>> rng = np.random.default_rng(0)
    >>> U = rng.standard_normal((300, 1)); Y = np.zeros((300, 1))
    >>> for k in range(1, 300): Y[k] = 0.9 * Y[k - 1] + 0.4 * U[k - 1]
    >>> round(float(fit_model("rls", Y, U, 1).alpha[0]), 9)
    0.9
    """
    if method not in METHODS:
        raise FitError(f"method: expected one of {', '.join(METHODS)}, got {method!r}")
    if (direct or delay != 1) and method != "arx":
        raise FitError(f"direct, delay: only the arx method fits a direct term or a delay, "
                       f"not {method}")
    if known_model is not None and method != "imlms":
        raise FitError(f"known_model: only used by the imlms method, not {method}")
    r, m = Y.shape[1], U.shape[1]
    if method == "arx":
        return fit_arx(Y, U, order, direct=direct, delay=delay, dt=dt)
    if method == "rls":
        f = RLS(order, m, r, dt=dt)
        f.run(Y, U)
        return f.model
    step = (NLMS_MU if method == "nlms" else 0.005) if mu is None else mu
    scales: dict[str, Any] = dict(y_scale=_scale(Y), u_scale=_scale(U), dt=dt)
    if method in ("lms", "nlms"):
        lms = LMS(order, m, r, mu=step, warm_start=True, normalized=method == "nlms",
                  **scales)
        lms.run(Y, U, history="none")
        _check_diverged(lms, method)
        return lms.model
    if known_model is None:
        raise FitError("known_model: the imlms method needs the model whose modes it holds "
                       "(--known-model FILE)")
    p = order - known_model.n
    if p < 1:
        raise FitError(f"order: {order} must exceed the known model's order {known_model.n} "
                       "for imlms (the incremental order is the difference)")
    if known_model.dt is not None and dt is not None and not math.isclose(known_model.dt, dt):
        raise FitError(f"known_model: sampled at dt = {known_model.dt} s, the record at {dt} s")
    im = IMLMS(known_model.alpha, p, m, r, step, step, warm_start=True, **scales)
    im.run(Y, U, history="none")
    _check_diverged(im, method)
    return im.model


def _check_diverged(f: LMS | IMLMS, method: str) -> None:
    if f.diverged_at is not None:
        raise FitError(f"mu: the {method} filter diverged at sample {f.diverged_at} of the "
                       f"estimation record (step size {f.mu_beta.max():g} too large); give a "
                       "smaller --mu")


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
        Bad file or settings, with a one-line message.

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
    table = read_csv(path, columns=inputs + outputs)
    U, Y = table.columns(inputs), table.columns(outputs)
    N = len(table)
    ne = int(round(split * N))
    if ne < 10 or N - ne < 10:
        raise FitError(f"split: {split} of {N} samples leaves {ne} for estimation and "
                       f"{N - ne} held out; at least 10 each are needed")
    selection = None
    try:
        if order == "auto":
            selection = select_order(Y, U, range(1, int(max_order) + 1), criterion,
                                     split=split, direct=direct, delay=delay, dt=float(dt))
            order = selection.order
        model = fit_model(method, Y[:ne], U[:ne], int(order), dt=float(dt), mu=mu,
                          known_model=known, direct=direct, delay=delay)
    except FitError:
        raise
    except (ValueError, TypeError) as exc:
        raise FitError(str(exc).splitlines()[0]) from None
    comp = compare({method: model}, Y, U, start=ne, dt=float(dt), output_names=outputs)
    one = dict(zip(outputs, comp.one_step[0].tolist(), strict=True))
    free = dict(zip(outputs, comp.free_run[0].tolist(), strict=True))
    max_lag = max(1, min(25, (N - ne) // 4))
    res = residual_test(model, Y, U, max_lag=max_lag, start=max(ne, model.lags))
    mds = modes(model)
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
        "order_selection": None if selection is None else {
            "criterion": selection.criterion, "orders": selection.orders,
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
    pngs = {"compare.png": _png(comp.figure),
            "residuals.png": _png(figures.residual_figure(res, output_names=outputs,
                                                          input_names=inputs)),
            "poles.png": _png(figures.pole_map({method: model.poles()}))}
    out = Path(out)
    written = [atomic_write_json(out / "model.json", model.to_dict()),
               atomic_write_json(out / "fit.json", _finite(summary)),
               atomic_write_text(out / "modes.md", figures.modes_table(
                   mds, input_names=inputs, output_names=outputs) + "\n")]
    written += [atomic_write_bytes(out / name, data) for name, data in pngs.items()]
    return FitResult(model, int(order), one, free, summary, written)


def _read_model(path: str | os.PathLike) -> ArmaModel:
    p = Path(path)
    try:
        d = json.loads(p.read_text(encoding="utf-8"))
    except FileNotFoundError:
        raise FitError(f"known_model: {p}: no such file") from None
    except (OSError, UnicodeDecodeError, json.JSONDecodeError) as exc:
        raise FitError(f"known_model: {p}: not a model file ({str(exc).splitlines()[0]})") \
            from None
    try:
        return ArmaModel.from_dict(d)
    except ValueError as exc:
        raise FitError(f"known_model: {p}: {exc}") from None
