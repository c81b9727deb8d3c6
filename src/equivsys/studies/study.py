"""Study definitions, resumable execution and the result table (eqs 3.6-3.8, chapter III).

A :class:`Study` is a named :class:`~equivsys.studies.sweep.Sweep` (full and ``--quick``
grids), the thesis's findings as :class:`Finding` objects (each either ``"asserted"`` -- the test
suite checks it on the quick grid -- or ``"reported"`` -- shown beside the thesis's statement
only), and a :class:`PlotSpec` for the figure.

:func:`run_study` evaluates the cases that have no result yet in ``out/cases/`` (a small JSON
file per finished batch of cases -- each case's key, parameters and metrics -- written atomically
as soon as the batch returns), so an interrupted run rerun with the same output folder computes
only the missing cases; ``results.csv`` is then rebuilt from the stored cases in sweep order and
is identical to that of an uninterrupted run (floats are written with ``repr``, which JSON
round-trips exactly).
"""

from __future__ import annotations

import json
import math
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from equivsys.io import atomic_write_json, atomic_write_text
from equivsys.reproduce.verdicts import finding_verdict
from equivsys.studies.backends import default_workers, make_batches, run_batches
from equivsys.studies.sweep import Sweep

__all__ = ["Study", "Finding", "PlotSpec", "StudyResult", "execute", "format_value"]

KINDS = ("asserted", "reported")
_HOLDS = {True: "holds", False: "does not hold", None: "the grid cannot tell"}


@dataclass(frozen=True)
class Finding:
    """One of the thesis's reported features and how ours is measured.

    Parameters
    ----------
    thesis : str
        The thesis's finding (figure and statement).
    kind : {"asserted", "reported"}
        ``"asserted"``: checked by the test suite on the quick grid under the study's setup;
        ``"reported"``: ours is shown beside the thesis's, not checked.
    check : callable
        ``check(rows) -> (ours, holds)``: ``ours`` a one-line description computed from the
        result rows, ``holds`` True/False (or None when the grid cannot tell).
    setting : str
        The setting under which ours is measured (e.g. the variant).
    """

    thesis: str
    kind: str
    check: Callable
    setting: str = ""

    def __post_init__(self):
        if self.kind not in KINDS:
            raise ValueError(f"kind: expected one of {KINDS}, got {self.kind!r}")


@dataclass(frozen=True)
class PlotSpec:
    """How a study's figure is drawn (x axis, curves, the thesis's features marked).

    Parameters
    ----------
    x : str
        Column on the x axis.
    panels : tuple of (str, tuple of str)
        ``(y label, metric columns)`` per panel; the label ends with its unit in parentheses
        (``"e_p (%)"``, ``"(–)"`` for a pure number).
    group : str, optional
        Column whose values give separate curves (e.g. the variant).
    logx, logy : bool
        Logarithmic axes.
    marks : tuple of (str, float, str)
        ``("x" | "y", value, label)``: vertical or horizontal lines at the thesis's features.
    bands : tuple of (str, float, float, str)
        ``("x" | "y", low, high, label)``: shaded ranges.
    summary : bool
        Plot the study's summary rows instead of the case rows.
    xlabel : str
        x-axis label with its unit in parentheses (default ``x``).
    """

    x: str
    panels: tuple
    group: str | None = None
    logx: bool = False
    logy: bool = False
    marks: tuple = ()
    bands: tuple = ()
    summary: bool = False
    xlabel: str = ""


@dataclass(frozen=True)
class Study:
    """A chapter III study: setup, full and quick sweeps, findings and figure.

    Parameters
    ----------
    name : str
        CLI name (``equivsys study NAME``).
    figure : str
        Thesis figure(s), e.g. ``"III-5"``.
    title : str
        One-line description.
    section : str
        Thesis section of the setup, e.g. ``"III-A-2"``.
    sweep : Sweep
        Full grid; ``sweep.base`` is the base setup printed with the results.
    quick : Sweep
        Reduced grid (``--quick``, the tests).
    findings : tuple of Finding
        The thesis's findings with ours.
    plot : PlotSpec
        Figure.
    columns : tuple of str
        Metric columns shown in the text table.
    summarize : callable, optional
        ``summarize(rows) -> rows``: derived rows (e.g. one per sample rate) shown instead of
        the case rows in the text table.
    notes : str
        Setup choices not stated by the thesis, printed with the results.
    """

    name: str
    figure: str
    title: str
    section: str
    sweep: Sweep
    quick: Sweep
    findings: tuple
    plot: PlotSpec
    columns: tuple
    summarize: Callable | None = None
    notes: str = ""

    def grid(self, quick: bool = False) -> Sweep:
        """The sweep to run.

        Parameters
        ----------
        quick : bool
            The reduced grid.

        Returns
        -------
        Sweep
            ``self.quick`` or ``self.sweep``.
        """
        return self.quick if quick else self.sweep


@dataclass
class StudyResult:
    """Outcome of :func:`~equivsys.studies.run_study`.

    Parameters
    ----------
    study : Study
        The study that ran.
    quick : bool
        Whether the reduced grid ran.
    rows : list of dict
        One per case, in sweep order: ``index``, ``key``, the axis values, ``seed`` and the
        metrics.
    summary : list of dict
        Derived rows (empty when the study has none).
    findings : list of dict
        ``kind``, ``thesis``, ``ours``, ``holds``, ``setting`` per finding.
    computed : int
        Cases evaluated in this run.
    reused : int
        Cases read back from an earlier (interrupted) run.
    out : Path, optional
        Output folder.
    table_text : str
        Setup, results and findings as printed by ``equivsys study``.
    figure_path : Path, optional
        The PNG written.
    extra : dict
        Free-form additions (e.g. timings from a caller); not written.
    """

    study: Study
    quick: bool
    rows: list
    summary: list
    findings: list
    computed: int
    reused: int
    out: Path | None = None
    table_text: str = ""
    figure_path: Path | None = None
    extra: dict = field(default_factory=dict)

    def column(self, name: str, **where: Any) -> list:
        """Values of one column, optionally filtered by equality on other columns.

        Parameters
        ----------
        name : str
            Column.
        **where
            Column -> required value.

        Returns
        -------
        list
            In row order.
        """
        return [r[name] for r in self.rows if all(r.get(k) == v for k, v in where.items())]


def format_value(v: object) -> str:
    """A cell of ``results.csv``: ``repr`` of floats (exact round trip), ``str`` otherwise.

    Parameters
    ----------
    v : object
        Value.

    Returns
    -------
    str
        Text without commas or quotes needing escapes for the values used here.

    Examples
    --------
    >>> format_value(0.1), format_value(float("inf")), format_value(3)
    ('0.1', 'inf', '3')
    """
    if isinstance(v, float):
        return repr(v)
    s = str(v)
    if any(c in s for c in ',"\n'):
        return '"' + s.replace('"', '""') + '"'
    return s


def _load_store(out: Path) -> dict:
    """key -> (params, metrics) of every result file under ``out/cases`` (unreadable: skipped)."""
    found: dict[str, tuple[dict, dict]] = {}
    folder = out / "cases"
    if not folder.is_dir():
        return found
    for path in sorted(folder.glob("*.json")):
        try:
            recs = json.loads(path.read_text())["cases"]
            for rec in recs:
                found[rec["key"]] = (rec["params"], rec["metrics"])
        except (OSError, ValueError, KeyError, TypeError):
            continue  # unreadable or foreign: its cases are recomputed
    return found


def execute(study: Study, *, quick: bool = False, workers: int | None = None,
            scheduler: str | None = None, out: Path | None = None,
            progress: Callable | None = None) -> StudyResult:
    """Run a study's missing cases and collect all of them (no figure, no files but cases).

    Parameters
    ----------
    study : Study
        What to run.
    quick : bool
        The reduced grid.
    workers : int, optional
        Local processes (default: the usable cores; 1 runs in this process).
    scheduler : str, optional
        Dask scheduler address; overrides ``workers``.
    out : Path, optional
        Output folder holding ``cases/``; without it nothing is stored (not resumable).
    progress : callable, optional
        ``progress(k, n)`` after each finished case (k counts cases read back too).

    Returns
    -------
    StudyResult
        Rows, summary and findings (``table_text`` is filled by ``run_study``).
    """
    if not isinstance(study, Study):
        raise ValueError(f"study: expected a Study, got {type(study).__name__}")
    if workers is None:
        workers = default_workers()
    if isinstance(workers, bool) or not isinstance(workers, int) or workers < 1:
        raise ValueError(f"workers: expected an integer >= 1, got {workers!r}")
    cases = study.grid(quick).cases()
    out = None if out is None else Path(out)
    metrics: dict = {}
    if out is not None:
        stored = _load_store(out)
        for c in cases:
            if c.key in stored and stored[c.key][0] == c.params:
                metrics[c.key] = stored[c.key][1]
    reused = len(metrics)
    pending = [(c.key, c.params) for c in cases if c.key not in metrics]
    by_key = {c.key: c for c in cases}
    n_total, n_done = len(cases), [reused]
    if progress is not None:
        progress(reused, n_total)

    def on_result(pairs):
        metrics.update(pairs)
        if out is not None:  # one atomic file per finished batch, named by its first case
            atomic_write_json(out / "cases" / f"{pairs[0][0]}.json", {
                "study": study.name,
                "cases": [{"key": k, "params": by_key[k].params, "metrics": m}
                          for k, m in pairs]})
        n_done[0] += len(pairs)
        if progress is not None:
            progress(n_done[0], n_total)

    n_workers = workers if scheduler is None else 2
    run_batches(make_batches(pending, n_workers), workers=workers, scheduler=scheduler,
                on_result=on_result)
    rows = []
    for c in cases:
        row = {"index": c.index, "key": c.key, **c.values}
        row.update(metrics[c.key])
        rows.append(row)
    summary = study.summarize(rows) if study.summarize is not None else []
    findings = []
    for f in study.findings:
        ours, holds = f.check(rows if not summary else (rows, summary))
        findings.append({"kind": f.kind, "thesis": f.thesis, "ours": ours, "holds": holds,
                         "setting": f.setting})
    return StudyResult(study, quick, rows, summary, findings, len(pending), reused, out)


def csv_text(rows: list) -> str:
    """``results.csv`` content: one header line, one line per row, fixed column order.

    Parameters
    ----------
    rows : list of dict
        Rows with identical keys.

    Returns
    -------
    str
        CSV text.
    """
    if not rows:
        return ""
    cols = list(rows[0])
    lines = [",".join(cols)]
    lines += [",".join(format_value(r[c]) for c in cols) for r in rows]
    return "\n".join(lines) + "\n"


def _cell(v) -> str:
    if isinstance(v, float):
        if not math.isfinite(v):
            return str(v)
        return f"{v:.4g}"
    return str(v)


def table_text(res: StudyResult) -> str:
    """The text printed by ``equivsys study``: setup, results, ours vs the thesis.

    Parameters
    ----------
    res : StudyResult
        A finished study.

    Returns
    -------
    str
        Multi-line text.
    """
    st = res.study
    sw = st.grid(res.quick)
    lines = [f"study {st.name} (Fig {st.figure}, section {st.section}): {st.title}",
             f"grid: {'quick' if res.quick else 'full'}, {sw.size} cases "
             f"({res.computed} computed, {res.reused} reused), axes: "
             + ", ".join(f"{k} x{len(v)}" for k, v in sw.axes.items())
             + (f", seeds x{sw.seeds}" if sw.seeds > 1 else ""),
             "base setup:"]
    for k, v in sw.base.items():
        lines.append(f"  {k:14s} = {v}")
    for name, vals in sw.axes.items():
        for v in vals:
            if isinstance(v, dict):
                sets = ", ".join(f"{k}={x}" for k, x in v.items() if k != "label")
                lines.append(f"  {name} {v['label']!r}: {sets}")
    if st.notes:
        lines.append(f"notes: {st.notes}")
    axis_names = list(sw.axes)
    if res.summary:
        cols = list(res.summary[0])
        table = res.summary
    else:
        cols = [c for c in axis_names] + (["seed"] if sw.seeds > 1 else []) + list(st.columns)
        table = res.rows
    widths = [max(len(c), *(len(_cell(r[c])) for r in table)) for c in cols]
    lines.append("results:")
    lines.append("  " + "  ".join(c.rjust(w) for c, w in zip(cols, widths, strict=False)))
    for r in table:
        cells = (_cell(r[c]).rjust(w) for c, w in zip(cols, widths, strict=False))
        lines.append("  " + "  ".join(cells))
    lines.append("findings (ours beside the thesis's):")
    for f in res.findings:
        verdict = finding_verdict(f["holds"])
        lines.append(f"  [{f['kind']}] thesis: {f['thesis']}")
        if f["setting"]:
            lines.append(f"      setting: {f['setting']}")
        lines.append(f"      ours: {f['ours']} -> {verdict} ({_HOLDS[f['holds']]})")
    return "\n".join(lines)


def write_outputs(res: StudyResult, out: Path) -> None:
    """Write ``results.csv``, ``summary.csv`` (if any), ``study.json``, ``summary.txt`` and the
    figure, each atomically.

    Parameters
    ----------
    res : StudyResult
        A finished study (``table_text`` filled).
    out : Path
        Output folder.
    """
    from equivsys.report.figures import save_figure
    from equivsys.report.studies import plot_study

    out = Path(out)
    atomic_write_text(out / "results.csv", csv_text(res.rows))
    if res.summary:
        atomic_write_text(out / "summary.csv", csv_text(res.summary))
    st = res.study
    atomic_write_json(out / "study.json", {
        "name": st.name, "figure": st.figure, "title": st.title, "section": st.section,
        "quick": res.quick, "base": st.grid(res.quick).base, "notes": st.notes,
        "axes": {k: list(vals) for k, vals in st.grid(res.quick).axes.items()},
        "seeds": st.grid(res.quick).seeds,
        "findings": [{k: f[k] for k in ("kind", "thesis", "ours", "holds", "setting")}
                     for f in res.findings]})
    atomic_write_text(out / "summary.txt", res.table_text + "\n")
    res.figure_path = save_figure(plot_study(res), out / f"{st.name}.png")
