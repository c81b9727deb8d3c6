"""Figures of the chapter III studies, drawn like Figs III-5...III-16 (sections III-A to III-C).

One figure per study: the swept parameter on the x axis, one curve per variant (or per h'),
one panel per quantity, with the thesis's reported features marked (vertical/horizontal lines
and shaded bands, labelled "thesis: ..."), and diverged cases drawn as red crosses at the top.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
from matplotlib.figure import Figure

__all__ = ["plot_study"]


def plot_study(result: Any, *, fig: Figure | None = None) -> Figure:
    """Draw a study's figure (write it with :func:`equivsys.report.figures.save_figure`).

    Parameters
    ----------
    result : equivsys.studies.StudyResult
        A finished study (its ``study.plot`` says what to draw).
    fig : matplotlib.figure.Figure, optional
        Figure to draw on (one axes per panel are added); a new one by default.

    Returns
    -------
    matplotlib.figure.Figure
        The figure; every axis label carries its unit.

    Examples
    --------
    >>> from equivsys.studies import run_study
    >>> res = run_study("phase-gain", quick=True, workers=1)
    >>> plot_study(res).axes[-1].get_xlabel()
    'omega (rad/s)'
    """
    spec = result.study.plot
    rows = result.summary if spec.summary else result.rows
    if not rows:
        raise ValueError("result: no rows to plot")
    groups = sorted({r.get(spec.group) for r in rows}, key=str) if spec.group else [None]
    n = len(spec.panels)
    fig = Figure(figsize=(7.0, 3.0 + 2.2 * n)) if fig is None else fig
    axes = fig.subplots(n, 1, sharex=True, squeeze=False)
    styles = ["-o", "--s", ":^", "-.v"]
    for ax, (ylabel, metrics) in zip(axes[:, 0], spec.panels, strict=False):
        for gi, g in enumerate(groups):
            sel = [r for r in rows if spec.group is None or r.get(spec.group) == g]
            sel = sorted(sel, key=lambda r: r[spec.x])
            # mean over seeds at equal x
            xs = sorted({r[spec.x] for r in sel})
            for mi, metric in enumerate(metrics):
                ys = []
                for x in xs:
                    v = [float(r[metric]) for r in sel if r[spec.x] == x]
                    v = [q for q in v if math.isfinite(q)]
                    ys.append(float(np.mean(v)) if v else np.nan)
                label = " ".join(str(p) for p in (g if spec.group else None, metric)
                                 if p is not None)
                ax.plot(xs, ys, styles[(gi * len(metrics) + mi) % len(styles)], ms=3,
                        label=label)
            div = [r[spec.x] for r in sel if r.get("diverged")]
            if div:
                top = ax.get_ylim()[1]
                ax.plot(div, [top] * len(div), "rx", ms=6,
                        label="diverged" if gi == 0 else None)
        for axis, value, text in spec.marks:
            if axis == "x":
                ax.axvline(value, color="k", ls="--", lw=0.8)
                ax.annotate(text, (value, 0.97), xycoords=("data", "axes fraction"),
                            rotation=90, va="top", ha="right", fontsize=7)
            else:
                ax.axhline(value, color="k", ls="--", lw=0.8)
                ax.annotate(text, (0.01, value), xycoords=("axes fraction", "data"),
                            va="bottom", fontsize=7)
        for axis, lo, hi, text in spec.bands:
            span = ax.axvspan if axis == "x" else ax.axhspan
            span(lo, hi, color="0.85", alpha=0.6, label=text)
        if spec.logx:
            ax.set_xscale("log")
        if spec.logy:
            ax.set_yscale("log")
        ax.set_ylabel(ylabel)
        ax.set_xlabel(spec.xlabel or spec.x)
        ax.grid(True, alpha=0.3)
        ax.legend(fontsize=7, loc="best")
    st = result.study
    axes[0, 0].set_title(f"{st.name} (Fig {st.figure}{', quick grid' if result.quick else ''})"
                         f"\n{st.title}", fontsize=9)
    fig.tight_layout()
    return fig
