"""Write a scenario run to its output folder, atomically.

``summary.json`` (metrics, events, versions, seed, the scenario as run), ``timeseries.csv``
(t, outputs, inputs, predictions, errors), ``parameters.csv`` (long format: t, name, value)
and one PNG per figure. CSV headers carry units (``t [s]``, ``y_1 [–]``; time in time units
for the normalized spacecraft, :mod:`equivsys.report.units`), and floats are written as the
shortest text that reads back to the same number (Python's ``repr``: ``0.2``, not
``0.20000000000000001``), so every value round-trips exactly.
"""

from __future__ import annotations

import io
import os
import platform
import shutil
import tempfile
from pathlib import Path
from typing import Any

import numpy as np

from equivsys.io import STAGING_PREFIX, atomic_write, atomic_write_json, atomic_write_text
from equivsys.report.units import PURE, label, time_unit

__all__ = ["write_run", "versions", "parameter_names"]


def versions() -> dict[str, str]:
    """Versions of equivsys, Python and the numerical stack (for ``summary.json``).

    Returns
    -------
    dict
        Package name to version string.

    Examples
    --------
    >>> "equivsys" in versions()
    True
    """
    import matplotlib
    import numba
    import scipy

    import equivsys

    return {"equivsys": equivsys.__version__, "python": platform.python_version(),
            "numpy": np.__version__, "scipy": scipy.__version__, "numba": numba.__version__,
            "matplotlib": matplotlib.__version__}


def parameter_names(n_alpha: int, n_beta: int, r: int, m: int,
                    prefix: str = "alpha") -> list[str]:
    """Names of the identified parameters: ``alpha_1.., beta_{i}_{l}{j}`` (1-based).

    Parameters
    ----------
    n_alpha : int
        Number of denominator coefficients.
    n_beta : int
        Numerator order.
    r, m : int
        Outputs and inputs.
    prefix : str
        Name of the denominator coefficients (``alpha_f`` for IMLMS increments).

    Returns
    -------
    list of str
        ``n_alpha + n_beta r m`` names in the order of ``[alpha, beta.ravel()]``.

    Examples
    --------
    >>> parameter_names(1, 1, 1, 1)
    ['alpha_1', 'beta_1_11']
    """
    names = [f"{prefix}_{i + 1}" for i in range(n_alpha)]
    names += [f"beta_{i + 1}_{l + 1}{j + 1}" for i in range(n_beta) for l in range(r)
              for j in range(m)]
    return names


def _csv(header: list[str], rows: np.ndarray) -> str:
    lines = [",".join(header)]
    lines += [",".join(map(repr, row)) for row in np.asarray(rows, dtype=float).tolist()]
    return "\n".join(lines) + "\n"


#: Rows formatted at a time when a CSV file is written (bounds the memory of the text).
_BLOCK = 8192


def _write_columns(path: Path, header: list[str], cols: list[np.ndarray]) -> None:
    """``_csv(header, np.hstack(cols))`` written block by block (the same bytes)."""
    n = cols[0].shape[0]

    def write(fh):
        fh.write((",".join(header) + "\n").encode("utf-8"))
        for k0 in range(0, n, _BLOCK):
            block = np.hstack([np.asarray(c[k0:k0 + _BLOCK], dtype=float) for c in cols])
            fh.write("".join(",".join(map(repr, row)) + "\n"
                             for row in block.tolist()).encode("utf-8"))

    atomic_write(path, write)


def _write_long(path: Path, header: str, times, names: list[str], rows) -> None:
    """The long format ``t,name,value``, one row per parameter and time, block by block
    (``rows(k0, k1)``: the values at times ``k0:k1``, one column per name)."""
    def write(fh):
        fh.write(header.encode("utf-8"))
        n = len(times)
        for k0 in range(0, n, _BLOCK):
            k1 = min(n, k0 + _BLOCK)
            vals = np.asarray(rows(k0, k1), dtype=float).tolist()
            tk = np.asarray(times[k0:k1], dtype=float).tolist()
            fh.write("".join(f"{t!r},{name},{v!r}\n" for t, row in zip(tk, vals, strict=True)
                             for name, v in zip(names, row, strict=True)).encode("utf-8"))

    atomic_write(path, write)


def write_run(result: Any, out: str | os.PathLike[str], figures: bool = True) -> Path:
    """Write a :class:`~equivsys.scenarios.Result` to ``out``.

    Parameters
    ----------
    result : Result
        From :func:`~equivsys.scenarios.run_scenario`.
    out : path-like
        Output folder (created).
    figures : bool
        Also draw the PNG figures.

    Returns
    -------
    Path
        The output folder.
    """
    folder = Path(out)
    folder.mkdir(parents=True, exist_ok=True)
    # every file is written into a staging folder first and moved in at the end (summary.json
    # last), so an interrupted run leaves the folder as it was: no half-written outputs
    stage = Path(tempfile.mkdtemp(prefix=STAGING_PREFIX, dir=folder))
    try:
        _write_all(result, stage, figures)
        names = sorted(p.name for p in stage.iterdir() if p.name != "summary.json")
        for name in names + ["summary.json"]:
            os.replace(stage / name, folder / name)
    finally:
        shutil.rmtree(stage, ignore_errors=True)
    return folder


def _write_all(result: Any, out: Path, figures: bool) -> None:
    r, m = result.y.shape[1], result.u.shape[1]
    rec = result.record
    tu = time_unit(result.scenario)

    def chans(name: str, k: int) -> list[str]:
        return [label(f"{name}_{i + 1}", PURE) for i in range(k)]

    if rec is not None:  # closed loop: the fixed columns, then the extras
        cols = [rec.t[:, None], rec.y, rec.y_com, rec.u, rec.y_plant, rec.y, rec.y_model,
                rec.y_lms] + [rec.merit[k][:, None] for k in ("sigma_lms", "sigma_i", "sigma_c")]
        header = ([label("t", tu)] + chans("y", r) + chans("y_com", r) + chans("u", m)
                  + chans("y_plant", r) + chans("y_sensor", r) + chans("y_model", r)
                  + chans("y_lms", r)
                  + [label(k, PURE) for k in ("sigma_lms", "sigma_i", "sigma_c")])
    else:
        cols = [result.t[:, None], result.y, result.u]
        header = [label("t", tu)] + chans("y", r) + chans("u", m)
    if result.history is not None:
        cols += [result.history.y_pred, result.history.error]
        header += chans("y_pred", r) + chans("error", r)
    _write_columns(out / "timeseries.csv", header, cols)
    long_header = f"{label('t', tu)},name,{label('value', PURE)}\n"
    if result.trace is not None and result.trace["t"]:
        tr = result.trace
        buf = io.StringIO()
        buf.write(long_header)
        for tk, th, na in zip(tr["t"], tr["theta"], tr["n_alpha"], strict=True):
            nb = (len(th) - na) // (r * m)
            for name, v in zip(parameter_names(na, nb, r, m, "alpha_f"), th, strict=True):
                buf.write(f"{float(tk)!r},{name},{float(v)!r}\n")
        atomic_write_text(out / "parameters.csv", buf.getvalue())
    if result.history is not None:
        h = result.history
        prefix = "alpha_f" if result.truth_increment is not None else "alpha"
        names = parameter_names(h.alpha.shape[1], h.beta.shape[1], r, m, prefix)
        _write_long(out / "parameters.csv", long_header, result.t, names,
                    lambda k0, k1: np.hstack([h.alpha[k0:k1],
                                              h.beta[k0:k1].reshape(k1 - k0, -1)]))
    summary = {
        "scenario": result.scenario.name if result.scenario else None,
        "source": result.scenario.source if result.scenario else None,
        "scenario_as_run": result.scenario.data if result.scenario else None,
        "seed": result.seed,
        "time_unit": tu,
        "metrics": result.metrics,
        "events": result.events,
        "versions": versions(),
    }
    if figures:
        from equivsys.report.figures import (
            closed_loop_figures,
            identification_figures,
            save_figure,
        )

        figs = closed_loop_figures(result) if rec is not None else identification_figures(result)
        for name, fig in figs.items():
            save_figure(fig, out / f"{name}.png")
            summary.setdefault("figures", []).append(f"{name}.png")
    # every file of the run, so that replacing the run (--overwrite) removes exactly these
    summary["files"] = sorted([p.name for p in out.iterdir()] + ["summary.json"])
    atomic_write_json(out / "summary.json", summary)
