"""Chapter III parameter studies as resumable sweeps (eqs 3.6-3.8; Figs III-5...III-16).

``run_study(name, quick=..., workers=..., scheduler=..., out=..., progress=...)`` runs one of the
built-in studies (:func:`list_studies`) on local processes (default), in this process
(``workers=1``) or on a Dask distributed cluster (``scheduler="tcp://HOST:PORT"``), with
identical results; it writes ``results.csv``, the figure and a text summary into ``out``, and
reuses the per-case results an interrupted run left there.
"""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path

from equivsys.studies.builtin import STUDIES
from equivsys.studies.cases import evaluate_batch, evaluate_case
from equivsys.studies.study import Finding, PlotSpec, Study, StudyResult, execute, table_text
from equivsys.studies.sweep import Case, Sweep

__all__ = ["list_studies", "get_study", "run_study", "Study", "StudyResult", "Sweep", "Case",
           "Finding", "PlotSpec", "evaluate_case", "evaluate_batch"]


def list_studies() -> list[str]:
    """Names of the built-in studies, in thesis figure order.

    Returns
    -------
    list of str
        E.g. ``"step-size"`` (Fig III-5) ... ``"n-parameters"`` (Fig III-15).

    Examples
    --------
    >>> list_studies()[:3]
    ['step-size', 'amplitude', 'frequency']
    """
    return list(STUDIES)


def get_study(name: str) -> Study:
    """The definition of a built-in study.

    Parameters
    ----------
    name : str
        One of :func:`list_studies`.

    Returns
    -------
    Study
        Its setup, grids, findings and figure.

    Examples
    --------
    >>> get_study("step-size").sweep.base["regressor"]
    'equation-error'
    """
    if name not in STUDIES:
        raise ValueError(f"name: unknown study {name!r} (available: {', '.join(STUDIES)})")
    return STUDIES[name]


def run_study(name: str | Study, *, quick: bool = False, workers: int | None = None,
              scheduler: str | None = None, out: str | Path | None = None,
              progress: Callable[[int, int], None] | None = None) -> StudyResult:
    """Run a study (only its missing cases), then write ``results.csv``, the figure and a summary.

    Parameters
    ----------
    name : str or Study
        A built-in study name (:func:`list_studies`) or a :class:`Study`.
    quick : bool
        Run the reduced grid (seconds; used by the tests).
    workers : int, optional
        Local worker processes (default: the usable cores); 1 evaluates in this process.
    scheduler : str, optional
        Address of a Dask distributed scheduler (``tcp://HOST:PORT``); cases are submitted there
        (its workers need equivsys installed). Results are identical to the local backend.
    out : path-like, optional
        Output folder. Case results go to ``out/cases/`` as each batch finishes (one small
        JSON file per batch, written atomically); a rerun with the same folder computes only
        the missing cases. Without ``out`` nothing is
        written.
    progress : callable, optional
        ``progress(k, n)``: k of n cases done.

    Returns
    -------
    StudyResult
        Rows, findings (ours vs the thesis's, asserted or reported), ``table_text`` and
        ``figure_path``.

    Examples
    --------
    >>> res = run_study("phase-gain", quick=True, workers=1)
    >>> [f["kind"] for f in res.findings][0], res.findings[0]["holds"]
    ('asserted', True)
    """
    study = name if isinstance(name, Study) else get_study(name)
    if not isinstance(quick, bool):
        raise ValueError(f"quick: expected a bool, got {quick!r}")
    res = execute(study, quick=quick, workers=workers, scheduler=scheduler,
                  out=None if out is None else Path(out), progress=progress)
    res.table_text = table_text(res)
    if out is not None:
        from equivsys.studies.study import write_outputs

        write_outputs(res, Path(out))
    return res
