"""Tables 4.1 and 4.2 of the thesis recomputed (section IV-F; eqs 4.54-4.66).

Each table lists, per realization method, our function calls and residual J beside the printed
ones, then the partitioned-linear B and H beside eqs 4.61/4.62 (exact case) or 4.64/4.65
(inexact case, plus the refit of eq 4.66 and the dropped-s-term variant). Function calls follow
the counting rule of ``docs/realization.md``; the random restarts of SDFP use seed 0 and the
partitioned methods start from the thesis's h21 = 1, h22 = 0.25.
"""

from __future__ import annotations

import pathlib
from typing import Any

import numpy as np

from equivsys.io import atomic_write_text
from equivsys.realize import realize
from equivsys.realize.examples import SEED_H0, THESIS, iv_f_exact, iv_f_inexact

__all__ = ["table_4_1", "table_4_2", "METHOD_OPTIONS"]

#: Options used for each method in both tables.
METHOD_OPTIONS: dict[str, dict[str, Any]] = {
    "sdfp": {"start": "random", "seed": 0},
    "partitioned-sdfp": {"h0": SEED_H0},
    "partitioned-newton": {"h0": SEED_H0},
    "partitioned-linear": {},
}

_LABEL = {
    "sdfp": "SDFP",
    "partitioned-sdfp": "partitioned SDFP",
    "partitioned-newton": "partitioned Newton, analytical gradients",
    "partitioned-linear": "partitioned linear least squares",
}


def _fmt(x) -> str:
    if x is None:
        return "(illegible)"
    x = float(x) + 0.0  # no "-0"
    return f"{x:.4g}" if abs(x) >= 1e-3 or x == 0 else f"{x:.3e}"


def _matrix(X) -> str:
    return "[" + "; ".join(", ".join(_fmt(v) for v in row) for row in np.asarray(X, object)) + "]"


def _method_rows(model, thesis) -> tuple[list[str], dict]:
    rows = ["| method | calls (ours) | calls (thesis) | residual J (ours) | J (thesis) |",
            "|---|---|---|---|---|"]
    results = {}
    for method, opts in METHOD_OPTIONS.items():
        res = realize(model, method, **opts)
        results[method] = res
        calls, j = thesis[method]
        rows.append(f"| {_LABEL[method]} | {res.function_calls} | {calls} | "
                    f"{res.residual:.3e} | {j:.2e} |")
    return rows, results


def table_4_1(out: pathlib.Path) -> str:
    """Recompute Table 4.1 (exact 2x2x2 case, eqs 4.54-4.62) and write ``out/table-4.1.md``.

    Parameters
    ----------
    out : pathlib.Path
        Output folder (created if missing).

    Returns
    -------
    str
        The Markdown text that was written.

    Examples
    --------
    >>> import tempfile, pathlib
    >>> text = table_4_1(pathlib.Path(tempfile.mkdtemp()))
    >>> text.splitlines()[0]
    '# Table 4.1 -- exact coefficients, 2x2x2 (eq 4.54)'
    """
    out = pathlib.Path(out)
    rows, res = _method_rows(iv_f_exact(), THESIS["table-4.1"])
    lin = res["partitioned-linear"]
    lines = ["# Table 4.1 -- exact coefficients, 2x2x2 (eq 4.54)", "",
             "P(s) = [[s+6, s+3], [4, s+3]] / (s^2 + 5s + 6); function calls = cost evaluations "
             "(docs/realization.md); SDFP random starts with seed 0, partitioned methods from "
             "h21 = 1, h22 = 0.25.", "", *rows, "",
             "## Partitioned linear solution", "",
             "| matrix | ours | thesis |", "|---|---|---|",
             f"| B (eq 4.61) | {_matrix(lin.B)} | {_matrix(THESIS['B-4.61'])} |",
             f"| H (eq 4.62) | {_matrix(lin.H)} | {_matrix(THESIS['H-4.62'])} |",
             "", "Exact solution eqs 4.59/4.60: B = [0, 0.25; 1, 0.75], H = [1, 1; 4, 0].", ""]
    text = "\n".join(lines)
    atomic_write_text(out / "table-4.1.md", text)
    return text


def table_4_2(out: pathlib.Path) -> str:
    """Recompute Table 4.2 (inexact 2x2x2 case, eqs 4.63-4.66) and write ``out/table-4.2.md``.

    Parameters
    ----------
    out : pathlib.Path
        Output folder (created if missing).

    Returns
    -------
    str
        The Markdown text that was written.

    Examples
    --------
    >>> import tempfile, pathlib
    >>> text = table_4_2(pathlib.Path(tempfile.mkdtemp()))
    >>> "4.442e-06" in text
    True
    """
    out = pathlib.Path(out)
    rows, res = _method_rows(iv_f_inexact(), THESIS["table-4.2"])
    lin = res["partitioned-linear"]
    drop = realize(iv_f_inexact(drop_s_term=True))
    refit = THESIS["refit-4.66"][1]

    def refit_cells(r):
        row = r.M_fit[:, 1, :]
        return f"[{_fmt(row[0, 0])} s + {_fmt(row[1, 0])}, {_fmt(row[0, 1])} s + {_fmt(row[1, 1])}]"

    lines = ["# Table 4.2 -- inexact coefficients, 2x2x2 (eq 4.63 as reconstructed)", "",
             "P(s) = [[1.11s+6.19, 1.02s+3.25], [0.10s+4.11, 0.90s+3.12]] / (s^2 + 5.03s + 6.62)."
             " The thesis's partitioned Newton value 7.36e-7 lies below the partitioned cost's "
             "global minimum (docs/errata.md).", "", *rows, "",
             "## Partitioned linear solution", "",
             "| quantity | ours (eq 4.63) | ours, 0.1 s term dropped | thesis |",
             "|---|---|---|---|",
             f"| B (eq 4.64) | {_matrix(lin.B)} | {_matrix(drop.B)} | "
             f"{_matrix(THESIS['B-4.64'])} |",
             f"| H (eq 4.65) | {_matrix(lin.H)} | {_matrix(drop.H)} | [1, 1; .32.., -.?0] |",
             f"| refit row 2 (eq 4.66) | {refit_cells(lin)} | {refit_cells(drop)} | "
             f"[{refit[0][0]} s + {refit[0][1]}, {refit[1][0]} s + {refit[1][1]}] |",
             f"| residual J | {lin.residual:.3e} | {drop.residual:.3e} | 3.51e-04 |", ""]
    text = "\n".join(lines)
    atomic_write_text(out / "table-4.2.md", text)
    return text
