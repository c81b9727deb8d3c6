"""One tolerance of the reproduction: its entry type, the rounding of our value on the pages,
and the tolerance in words. The table of entries and the judging are
:mod:`equivsys.reproduce.verdicts`.

Rounding (:func:`step`): our value is printed on a grid one decade finer than the
tolerance (``10 ** floor(log10(tol / 10))``: ±.03 -> .001, ±.002 -> .0001), and judged as
printed, so the verdict always agrees with the digits shown.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from equivsys.report.tables import cell_numbers as _numbers

__all__ = ["Tolerance", "step", "format_ours", "tolerance_text"]


@dataclass(frozen=True)
class Tolerance:
    """How one row of one reproduction is judged.

    Parameters
    ----------
    target : str
        Reproduction target (``equivsys reproduce TARGET``), e.g. ``"table-3.2"``.
    row : str
        First cell of the row.
    ours : str
        Header of the column with equivsys's value.
    thesis : str
        Header of the column with the thesis's value.
    rule : {"abs", "at-most", "band", "rel", "abs-or-below", "below-ref", "explained"}
        The comparison (module docstring).
    tol : float
        Absolute tolerance (``"abs"``, ``"abs-or-below"``), relative margin (``"at-most"``,
        ``"rel"``); unused otherwise.
    erratum : str
        Title of the ``docs/errata.md`` entry that explains the row (empty when none).
    value : float, optional
        The thesis's value, for rows whose thesis cell equivsys writes (chapter VI).
    shown : str
        The thesis cell when it is not a number (a band in words).
    lo, hi : float, optional
        Ends of a ``"band"`` (None: open).
    exact : float, optional
        The exact value a ``"rel"`` row is compared with.
    ref : str
        First cell of the reference row (``"abs-or-below"``, ``"below-ref"``).
    otherwise : {"open", "explained"}
        The verdict outside the tolerance.
    where : str
        The page that explains the row (e.g. ``"docs/chapter6.md"``).

    Examples
    --------
    >>> Tolerance("table-3.2", "alpha", "equivsys", "thesis", "abs", 0.002).rule
    'abs'
    """

    target: str
    row: str
    ours: str
    thesis: str
    rule: str
    tol: float = 0.0
    erratum: str = ""
    value: float | None = None
    shown: str = ""
    lo: float | None = None
    hi: float | None = None
    exact: float | None = None
    ref: str = ""
    otherwise: str = "open"
    where: str = ""


def step(tol: Tolerance) -> float:
    """The rounding step of our value on the page: one decade finer than the tolerance.

    Parameters
    ----------
    tol : Tolerance
        The entry.

    Returns
    -------
    float
        ``10 ** floor(log10(scale / 10))``, the scale being the tolerance (``"abs"``), the
        relative tolerance times the exact value (``"rel"``), the half-width of a closed band
        or a tenth of its one end (.1 for an end at 0, or with no end: ``"below-ref"``); 1 for
        an exact count (tolerance 0).

    Examples
    --------
    >>> step(Tolerance("table-6.1", "exact-1", "equivsys", "thesis", "abs", 0.03))
    0.001
    """
    if tol.rule == "rel":
        scale = tol.tol * abs(tol.exact or 1.0)
    elif tol.rule == "band":
        ends = [e for e in (tol.lo, tol.hi) if e is not None]
        scale = (abs(ends[1] - ends[0]) / 2 if len(ends) == 2 else abs(ends[0]) / 10) or 0.1
    elif tol.rule in ("abs", "abs-or-below"):
        scale = tol.tol if tol.tol > 0 else 10.0
    else:
        scale = 0.1
    return float(10.0 ** math.floor(math.log10(scale / 10.0) + 1e-9))


def _decimals(s: float) -> int:
    return max(0, -int(round(math.log10(s))))


def _on_grid(x: float, s: float) -> str:
    text = f"{x:.{_decimals(s)}f}"
    return text[1:] if text.startswith("-") and float(text) == 0.0 else text


def format_ours(tol: Tolerance, cell: str, thesis: str = "") -> str:
    """Our value of one row as the reproduction page prints it.

    On the grid of :func:`step` for the compared rules; a residual (``"at-most"``) to three
    significant digits, or as the bound ``< thesis / 1000`` when it lies below it (the
    rounding floor of the optimizers, machine-dependent); a count not compared (calls) to
    one significant digit; other explained values to three.

    Parameters
    ----------
    tol : Tolerance
        The entry.
    cell : str
        Our cell as the target's page prints it.
    thesis : str
        The thesis's cell (the bound of an ``"at-most"`` row).

    Returns
    -------
    str
        The printed value (the cell unchanged when it holds no number).

    Examples
    --------
    >>> format_ours(Tolerance("table-6.1", "exact-1", "equivsys", "thesis", "abs", 0.03), "0.18412")
    '0.184'
    """
    nums = _numbers(cell)
    if nums is None:
        return cell
    if tol.rule == "at-most":
        th = (_numbers(thesis) or [math.inf])[0]
        return ", ".join(f"{x:.2e}" if x >= th / 1000 else f"< {th / 1000:.0e}" for x in nums)
    if tol.rule == "explained":
        if "calls" in tol.ours:  # a count that is not compared: its order of magnitude
            return ", ".join(f"~{float(f'{x:.1g}'):g}" for x in nums)
        return ", ".join(f"{float(f'{x:.3g}'):g}" for x in nums)
    s = step(tol)
    if len(nums) == 1:
        return _on_grid(round(nums[0] / s) * s, s)
    trimmed = (_on_grid(round(x / s) * s, s) for x in nums)  # a matrix: trailing zeros off
    return ", ".join(t.rstrip("0").rstrip(".") if "." in t else t for t in trimmed)


def tolerance_text(tol: Tolerance) -> str:
    """The tolerance of one row in words (the page's tolerance column).

    Parameters
    ----------
    tol : Tolerance
        The entry.

    Returns
    -------
    str
        E.g. ``"±0.03"``, ``"0.15 to 0.35"``, ``"<= thesis x 1.01"``.

    Examples
    --------
    >>> tolerance_text(Tolerance("table-6.1", "exact-1", "equivsys", "thesis", "abs", 0.03))
    '±0.03'
    """
    if tol.rule == "abs":
        return f"±{tol.tol:g}" if tol.tol else "equal"
    if tol.rule == "at-most":
        return f"<= thesis x {1 + tol.tol:g}" if tol.tol else "<= thesis"
    if tol.rule == "rel":
        return f"±{100 * tol.tol:g} % of the exact {tol.exact:g}"
    if tol.rule == "abs-or-below":
        return f"±{tol.tol:g}, or below {tol.ref.split(', ')[-1]} (explained)"
    if tol.rule == "below-ref":
        return f"abs(ours) < abs({tol.ref.removeprefix('VI-C ')})"
    if tol.rule == "band":
        if tol.lo is not None and tol.hi is not None:
            return f"{tol.lo:g} to {tol.hi:g}"
        return f">= {tol.lo:g}" if tol.lo is not None else f"<= {tol.hi:g}"
    return "not compared"


def _sig_decimals(x: float) -> int:
    text = f"{x:g}"
    return len(text.split(".")[1]) if "." in text else 0
