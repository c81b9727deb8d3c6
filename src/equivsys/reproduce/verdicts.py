"""The one table of reproduction tolerances, and the verdict of every reproduced row.

Each entry of :data:`TOLERANCES` names a reproduction target (``equivsys reproduce TARGET``),
the first cell of a row of its Markdown table, the columns holding equivsys's and the
thesis's values, and the rule:

* ``"abs"`` -- reproduced when ``|ours - thesis| <= tol`` (every number of a matrix cell);
* ``"at-most"`` -- reproduced when ``ours <= thesis * (1 + tol)`` (a residual the thesis's
  optimizer left larger);
* ``"band"`` -- reproduced when ``lo <= ours <= hi`` (either end may be open), for the
  thesis's qualitative statements (section VI-A's "about", section VI-C's cases);
* ``"rel"`` -- reproduced when ``|ours - exact| <= tol * |exact|`` (the IMLMS mode
  frequencies of section VI-B against the exact ones);
* ``"abs-or-below"`` -- reproduced when ``|ours - thesis| <= tol``; explained when not, but
  ours lies below the value of the reference row ``ref`` (section VI-B's MIMO ordering);
* ``"below-ref"`` -- reproduced when ``|ours| < |value of the row ref|``;
* ``"explained"`` -- not comparable, with the erratum of ``docs/errata.md`` that says why.

A value outside its tolerance is ``otherwise`` (``"open"``, or ``"explained"`` when an
erratum accounts for the gap). A row with no entry is shown for information only.

Rounding (:func:`step`): our value is printed on a grid one decade finer than the
tolerance (``10 ** floor(log10(tol / 10))``: ±.03 -> .001, ±.002 -> .0001), and judged as
printed, so the verdict always agrees with the digits shown. The runs are deterministic;
float noise between machines (BLAS, compilers: relative 1e-12 or less in these runs) can
change a printed digit only when a value lies that close to a rounding midpoint, and cannot
move a verdict unless the value sits on a tolerance edge. Residuals at the rounding floor
are printed as a bound (:func:`format_ours`).

:func:`verdicts` scores the tables of a reproduction's Markdown text; the chapter VI rows
(:func:`chapter6_row`), the study summaries (:func:`finding_verdict`),
:mod:`equivsys.report.html` and the reproduction page (:mod:`equivsys.reproduce.page`) all
take their verdicts from here.
"""

from __future__ import annotations

from dataclasses import dataclass

from equivsys.report.tables import cell_numbers as _numbers
from equivsys.report.tables import parse_tables
from equivsys.reproduce.tolerance import (
    Tolerance,
    _on_grid,
    _sig_decimals,
    format_ours,
    step,
    tolerance_text,
)

__all__ = ["Tolerance", "Verdict", "TOLERANCES", "VERDICTS", "TABLE_6_1", "verdicts",
           "parse_tables", "rule_for", "step", "format_ours", "tolerance_text", "judge",
           "chapter6_row", "finding_verdict", "STUDY_TOLERANCES", "study_tolerance"]

#: The verdicts, best first: reproduced, explained by an erratum, outside its tolerance, or
#: shown for information (no tolerance).
VERDICTS = ("reproduced", "explained", "open", "info")


_CALLS = "Table 4.1/4.2 function calls are not comparable counts"
_NEWTON = ("Table 4.2: the partitioned Newton residual 7.36e-7 lies below the partitioned "
           "cost's minimum")
_REFIT = ("Eqs 4.64-4.66: the printed partitioned-linear refit comes from data without the "
          "0.1 s term")
_NOISE_FREE = "b11 error at 75 s: LMS 25 % reproduced, batch least squares 5 % is 0 here"

#: Table 6.1's normalized command-following errors, by column; each within :data:`_T61_TOL`.
TABLE_6_1 = {"exact-1": 0.182, "exact-2": 0.126, "exact-3": 0.083, "IMLMS-2": 0.131,
             "IMLMS-3": 0.101, "LMS-2": 0.169, "LMS-3": 0.157}
_T61_TOL = 0.03
_MIMO_TOL = 0.02
_C6 = ("chapter-6", "equivsys", "thesis")


def _c6(row: str, rule: str, tol: float = 0.0, **kw) -> Tolerance:
    return Tolerance(_C6[0], row, _C6[1], _C6[2], rule, tol, **kw)


#: Every tolerance of the reproduction, one entry per judged row (section numbers of the
#: thesis in the row names; acceptance of Table 3.2 as in section III-A-1; chapter VI as in
#: docs/chapter6.md).
TOLERANCES: tuple[Tolerance, ...] = (
    Tolerance("table-3.2", "alpha", "equivsys", "thesis", "abs", 0.002),
    Tolerance("table-3.2", "beta", "equivsys", "thesis", "abs", 0.003),
    Tolerance("table-3.2", "e_p (eq 3.7, RSS), %", "equivsys", "thesis", "abs", 0.1),
    *(Tolerance(t, m, "calls (ours)", "calls (thesis)", "explained", erratum=_CALLS)
      for t in ("table-4.1", "table-4.2")
      for m in ("SDFP", "partitioned SDFP", "partitioned Newton, analytical gradients")),
    Tolerance("table-4.1", "partitioned linear least squares", "calls (ours)",
              "calls (thesis)", "abs", 0.0),
    *(Tolerance("table-4.1", m, "residual J (ours)", "J (thesis)", "at-most", 0.0)
      for m in ("SDFP", "partitioned SDFP", "partitioned Newton, analytical gradients",
                "partitioned linear least squares")),
    Tolerance("table-4.1", "B (eq 4.61)", "ours", "thesis", "abs", 1e-6),
    Tolerance("table-4.1", "H (eq 4.62)", "ours", "thesis", "abs", 1e-6),
    Tolerance("table-4.2", "partitioned linear least squares", "calls (ours)",
              "calls (thesis)", "abs", 0.0),
    Tolerance("table-4.2", "SDFP", "residual J (ours)", "J (thesis)", "at-most", 0.01),
    Tolerance("table-4.2", "partitioned SDFP", "residual J (ours)", "J (thesis)", "at-most",
              0.01),
    Tolerance("table-4.2", "partitioned Newton, analytical gradients", "residual J (ours)",
              "J (thesis)", "explained", erratum=_NEWTON),
    Tolerance("table-4.2", "partitioned linear least squares", "residual J (ours)",
              "J (thesis)", "at-most", 0.01),
    Tolerance("table-4.2", "B (eq 4.64)", "ours (eq 4.63)", "thesis", "abs", 0.01),
    Tolerance("table-4.2", "refit row 2 (eq 4.66)", "ours, 0.1 s term dropped", "thesis",
              "explained", erratum=_REFIT),
    # section VI-A (docs/chapter6.md#vi-a): the thesis's "about" values as bands
    _c6("VI-A b11 error at 75 s, LMS only", "band", value=0.25, lo=0.15, hi=0.35),
    _c6("VI-A b11 error at 75 s, batch LS", "band", value=0.05, lo=0.02, hi=0.10,
        otherwise="explained", erratum=_NOISE_FREE),
    _c6("VI-A damping after LMS-only redesign", "band", value=0.45, lo=0.35, hi=0.60),
    _c6("VI-A set-point bias after LMS-only redesign", "band", shown="a visible bias",
        lo=0.05),
    _c6("VI-A damping after batch-LS redesign", "band", value=0.78, lo=0.60),
    _c6("VI-A sigma_c goal reached, LMS only (s)", "band", value=120.0, lo=100.0, hi=150.0),
    # section VI-B: Table 6.1 within .03, the IMLMS frequencies within 5 % of the exact ones,
    # the MIMO values within .02 or below the like-with-like SISO column
    *(_c6(f"VI-B Table 6.1 sigma_c, {c}", "abs", _T61_TOL, value=v, where="docs/chapter6.md")
      for c, v in TABLE_6_1.items()),
    *(Tolerance("table-6.1", c, "equivsys", "thesis", "abs", _T61_TOL, value=v,
                where="docs/chapter6.md") for c, v in TABLE_6_1.items()),
    _c6("VI-B IMLMS-2 identified mode frequency (rad/unit)", "rel", 0.05, value=1.04,
        exact=1.0),
    _c6("VI-B IMLMS-3 identified mode frequency (rad/unit)", "rel", 0.05, value=2.52,
        exact=2.52),
    _c6("VI-B MIMO sigma_c per output, exact model", "abs-or-below", _MIMO_TOL, value=0.038,
        ref="VI-B Table 6.1 sigma_c, exact-3", where="docs/chapter6.md"),
    _c6("VI-B MIMO sigma_c per output, IMLMS-built, 100-150", "abs-or-below", _MIMO_TOL,
        value=0.051, ref="VI-B Table 6.1 sigma_c, IMLMS-3", where="docs/chapter6.md"),
    # section VI-C: qualitative results, the thesis column holds the band
    _c6("VI-C identified oscillation frequency (rad/s)", "band", shown="3 within 2 %",
        lo=2.94, hi=3.06),
    _c6("VI-C control influence of the identified mode", "band", shown="< 1e-4", hi=1e-4),
    _c6("VI-C case b sensor RMS / case a", "band", shown="< 1 (better)", hi=1.0),
    _c6("VI-C case b plant RMS change vs a", "band", shown="no better than about -10 %",
        lo=-0.10),
    _c6("VI-C case c plant RMS change vs a", "band", shown="at least 30 % better", hi=-0.30),
    _c6("VI-C case c sensor RMS / case a", "band", shown="> 1 (worse)", lo=1.0),
    _c6("VI-C case d plant offset / s_b", "band", shown="-1.0 to -0.5", lo=-1.0, hi=-0.5),
    _c6("VI-C case d sensor offset / s_b", "below-ref",
        shown="smaller in magnitude than the plant's", ref="VI-C case d plant offset / s_b"),
)

#: The criteria of the chapter III findings (docs/studies.md; the checks of
#: :mod:`equivsys.studies.builtin` compare with these numbers, and :func:`finding_verdict`
#: turns a check into a verdict). Keys: (study, quantity); e_p in %.
STUDY_TOLERANCES: dict[tuple[str, str], float | tuple[float, float]] = {
    ("step-size", "first divergent mu, band"): (0.5, 1.2),  # fig III-5: "above mu ~ .8"
    ("step-size", "rise that counts, % points"): 0.01,
    ("step-size", "e_p drop below half the divergence mu, % points"): 1.0,
    ("amplitude", "converges up to u_amp"): 1.5,  # fig III-6: the nominal amplitude
    ("amplitude", "first divergent u_amp at most"): 6.0,
    ("amplitude", "smallest u_amp e_p over the best, factor"): 5.0,
    ("amplitude", "well depth, % points"): 0.1,  # 2 % of fig III-6's 0-5 % e_p axis
    ("frequency", "optimum omega, band (rad/s)"): (0.35, 0.7),  # fig III-7: .5 rad/s
    ("frequency", "e_p at omega 1 and .1 over the optimum, factor"): 5.0,
    ("sample-rate", "irregular band (Hz)"): (5.0, 30.0),  # fig III-8
    ("sample-rate", "fast from (Hz)"): 20.0,
    ("plant-a", "e_p(-2) over e_p(-1), factor"): 2.0,  # fig III-9
    ("plant-a", "e_p(-2) at least"): 5.0,
    ("plant-b", "output-error e_p for b in [1, 4] at most"): 2.5,  # fig III-10's axis
    ("damping", "denominator minimum within of zeta .5"): 0.15,  # fig III-11
    ("damping", "numerator below the denominator from zeta above"): 1.0,
    ("phase-gain", "phase limit (deg)"): 15.0,  # figs III-12/III-13
    ("phase-gain", "phase limit holds up to (rad/s)"): 20.0,
    ("phase-gain", "gain flat within (dB)"): 1.0,
    ("phase-margin", "frequency ratio, band"): (0.1, 0.25),  # fig III-14: 1/10 to 1/4
    ("unmodelled-mode", "denominator e_p for omega_2 > 2 at most"): 4.0,  # fig III-16 axis
}


def study_tolerance(study: str, quantity: str) -> float | tuple[float, float]:
    """One criterion of :data:`STUDY_TOLERANCES`.

    Parameters
    ----------
    study : str
        Study name (``equivsys study NAME``).
    quantity : str
        The criterion's name.

    Returns
    -------
    float or (float, float)
        The number (or band) the study's check compares with.

    Examples
    --------
    >>> study_tolerance("phase-margin", "frequency ratio, band")
    (0.1, 0.25)
    """
    try:
        return STUDY_TOLERANCES[(study, quantity)]
    except KeyError:
        raise ValueError(f"quantity: no criterion {quantity!r} for study {study!r}") from None


#: Targets whose pages embed another target's table (chapter-6 embeds Table 6.1).
_EMBEDS = {"chapter-6": ("chapter-6", "table-6.1")}


def rule_for(target: str, row: str) -> Tolerance:
    """The entry of :data:`TOLERANCES` for one row with one rule (chapter VI rows).

    Parameters
    ----------
    target : str
        Reproduction target.
    row : str
        First cell of the row.

    Returns
    -------
    Tolerance
        The entry.

    Examples
    --------
    >>> rule_for("table-6.1", "exact-1").tol
    0.03
    """
    found = [t for t in TOLERANCES if t.target == target and t.row == row]
    if len(found) != 1:
        raise ValueError(f"row: expected one tolerance for {target!r} / {row!r}, got "
                         f"{len(found)}")
    return found[0]


@dataclass(frozen=True)
class Verdict:
    """The verdict of one table row: its cells, the verdict and the rule that gave it.

    Parameters
    ----------
    cells : tuple of str
        The row as printed.
    verdict : str
        One of :data:`VERDICTS`.
    reasons : tuple of str
        One line per judged column pair (the rule and, for an erratum, its title).
    errata : tuple of str
        Titles of the ``docs/errata.md`` entries that explain the row.
    parts : tuple of (Tolerance, str, str, str)
        Per judged entry: the entry, its verdict, our cell and the thesis's cell.

    Examples
    --------
    >>> Verdict(("alpha", "0.9"), "info", (), ()).verdict
    'info'
    """

    cells: tuple[str, ...]
    verdict: str
    reasons: tuple[str, ...]
    errata: tuple[str, ...]
    parts: tuple = ()


def judge(tol: Tolerance, ours: str, thesis: str, ref: str = "") -> tuple[str, str]:
    """The verdict of one row under one entry, from the cells as printed.

    Parameters
    ----------
    tol : Tolerance
        The entry.
    ours, thesis : str
        Our cell and the thesis's cell.
    ref : str
        Our cell of the reference row (``"abs-or-below"``, ``"below-ref"``).

    Returns
    -------
    (str, str)
        The verdict (one of :data:`VERDICTS`) and the rule in words.

    Examples
    --------
    >>> judge(rule_for("table-6.1", "exact-1"), "0.184", "0.182")[0]
    'reproduced'
    """
    if tol.rule == "explained":
        return "explained", f"{tol.ours} vs {tol.thesis}: explained ({tol.erratum})"
    a = _numbers(ours)
    why = f"{tol.ours} vs {tol.thesis}: {tolerance_text(tol)}"
    if a is None:
        return "open", f"{tol.ours} vs {tol.thesis}: no value"
    if tol.rule == "band":
        ok = all((tol.lo is None or x >= tol.lo) and (tol.hi is None or x <= tol.hi)
                 for x in a)
    elif tol.rule == "rel":
        ok = all(abs(x - (tol.exact or 0.0)) <= tol.tol * abs(tol.exact or 0.0) for x in a)
    elif tol.rule == "below-ref":
        r = _numbers(ref)
        ok = r is not None and abs(a[0]) < abs(r[0])
    else:
        b = _numbers(thesis)
        if b is None or len(a) != len(b):
            return "open", f"{tol.ours} vs {tol.thesis}: not comparable numbers"
        if tol.rule in ("abs", "abs-or-below"):
            ok = all(abs(x - y) <= tol.tol + 1e-12 for x, y in zip(a, b, strict=True))
            r = _numbers(ref)
            if not ok and tol.rule == "abs-or-below" and r is not None and a[0] < r[0]:
                return "explained", why
        elif tol.rule == "at-most":
            ok = all(x <= y * (1 + tol.tol) for x, y in zip(a, b, strict=True))
        else:
            raise ValueError(f"tol: unknown rule {tol.rule!r}")
    return ("reproduced" if ok else tol.otherwise), why


def chapter6_row(row: str, value: float | None, ref: float | None = None,
                 target: str = "chapter-6") -> list[str]:
    """One row ``[quantity, thesis, equivsys, difference, tolerance, verdict]`` of a
    chapter VI table, our value rounded by :func:`step` and judged by :func:`judge`.

    Parameters
    ----------
    row : str
        The quantity (first cell; an entry of :data:`TOLERANCES` for ``target``).
    value : float or None
        Our value (None: not reached, printed ``n/a``).
    ref : float, optional
        Our value of the entry's reference row.
    target : str
        ``"chapter-6"`` or ``"table-6.1"``.

    Returns
    -------
    list of str
        The cells.

    Examples
    --------
    >>> chapter6_row("exact-1", 0.18412, target="table-6.1")
    ['exact-1', '0.182', '0.184', '+0.002', '±0.03', 'reproduced']
    """
    tol = rule_for(target, row)
    s = step(tol)
    if tol.value is not None:
        thesis = _on_grid(tol.value, min(s, 10.0 ** -_sig_decimals(tol.value)))
    else:
        thesis = tol.shown
    ours = "n/a" if value is None else format_ours(tol, repr(float(value)))
    diff = ""
    if value is not None and tol.value is not None:
        diff = _on_grid(float(ours) - tol.value, s)
        diff = diff if diff.startswith("-") else "+" + diff
    ref_cell = "" if ref is None else format_ours(rule_for(target, tol.ref), repr(float(ref)))
    verdict, _ = judge(tol, ours, thesis, ref_cell)
    return [row, thesis, ours, diff, tolerance_text(tol), verdict]


def finding_verdict(holds: bool | None) -> str:
    """The verdict of a chapter III study finding (docs/studies.md): the trend the thesis
    reports holds on the grid (reproduced), does not (open), or the grid cannot tell (info).

    Parameters
    ----------
    holds : bool or None
        The finding's check.

    Returns
    -------
    str
        One of :data:`VERDICTS`.

    Examples
    --------
    >>> finding_verdict(True), finding_verdict(False), finding_verdict(None)
    ('reproduced', 'open', 'info')
    """
    return {True: "reproduced", False: "open", None: "info"}[holds]


def verdicts(target: str, text: str) -> list[tuple[list[str], list[Verdict]]]:
    """Every row of every table of one reproduction, with its verdict.

    A row judged by several entries gets the worst of their verdicts (order of
    :data:`VERDICTS`, ``info`` aside). The chapter VI page embeds Table 6.1, judged by the
    ``table-6.1`` entries.

    Parameters
    ----------
    target : str
        Reproduction target, e.g. ``"table-3.2"``.
    text : str
        Its Markdown page.

    Returns
    -------
    list of (list of str, list of Verdict)
        Per table: the header and the rows' verdicts.

    Examples
    --------
    >>> page = "| parameter | thesis | equivsys |\\n|---|---|---|\\n| alpha | 0.904 | 0.9039 |"
    >>> verdicts("table-3.2", page)[0][1][0].verdict
    'reproduced'
    """
    out = []
    covers = _EMBEDS.get(target, (target,))
    rules = [t for t in TOLERANCES if t.target in covers]
    tables = parse_tables(text)
    mine = {row[0]: row[header.index("equivsys")] for header, rows in tables
            if "equivsys" in header for row in rows if row}
    for header, rows in tables:
        judged = []
        for row in rows:
            found, reasons, errata, parts = [], [], [], []
            for tol in rules:
                if row and row[0] == tol.row and tol.ours in header and tol.thesis in header:
                    o, t = row[header.index(tol.ours)], row[header.index(tol.thesis)]
                    v, why = judge(tol, o, t, mine.get(tol.ref, ""))
                    found.append(v)
                    reasons.append(why)
                    parts.append((tol, v, o, t))
                    if tol.erratum:
                        errata.append(tol.erratum)
            verdict = max(found, key=VERDICTS.index) if found else "info"
            judged.append(Verdict(tuple(row), verdict, tuple(reasons), tuple(errata),
                                  tuple(parts)))
        out.append((header, judged))
    return out
