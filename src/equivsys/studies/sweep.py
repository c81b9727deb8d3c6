"""Parameter sweeps for the chapter III studies: a base setup, axes, seeds.

A :class:`Sweep` expands into :class:`Case` objects. Each case's ``params`` is a plain,
JSON-serialisable dict (the base setup merged with the axis values and the seed), so that the
case evaluation is a pure function of it (:func:`equivsys.studies.cases.evaluate_case`) and can
run in any process, on any machine. ``Case.key`` is a digest of ``params``: it names the case's
result file, which is what makes a study resumable.
"""

from __future__ import annotations

import hashlib
import itertools
import json
from dataclasses import dataclass, field
from typing import Any

__all__ = ["Sweep", "Case", "case_key"]


def case_key(params: dict) -> str:
    """Stable digest of a case's parameters (16 hex digits).

    Parameters
    ----------
    params : dict
        JSON-serialisable case parameters.

    Returns
    -------
    str
        First 16 hex digits of the SHA-256 of the canonical JSON of ``params``.

    Examples
    --------
    >>> case_key({"mu": 0.005, "seed": 0}) == case_key({"seed": 0, "mu": 0.005})
    True
    """
    if not isinstance(params, dict):
        raise ValueError(f"params: expected a dict, got {type(params).__name__}")
    text = json.dumps(params, sort_keys=True, separators=(",", ":"))
    return hashlib.sha256(text.encode("utf-8")).hexdigest()[:16]


@dataclass(frozen=True)
class Case:
    """One point of a sweep.

    Parameters
    ----------
    index : int
        Position in the sweep's deterministic order (the row order of ``results.csv``).
    values : dict
        Axis name -> the value shown in the results (a label for dict-valued axes), plus
        ``seed``.
    params : dict
        Complete parameters of the evaluation (base setup + axis values + seed).
    key : str
        :func:`case_key` of ``params``.
    """

    index: int
    values: dict
    params: dict
    key: str


def _axis_value(name: str, value: Any) -> tuple[Any, dict]:
    """(shown value, parameters merged into the case) of one axis value."""
    if isinstance(value, dict):
        if "label" not in value:
            raise ValueError(f"axes[{name!r}]: a dict value needs a 'label' key, got {value!r}")
        merged = {k: v for k, v in value.items() if k != "label"}
        merged[name] = value["label"]
        return value["label"], merged
    if isinstance(value, bool) or not isinstance(value, (int, float, str)):
        raise ValueError(f"axes[{name!r}]: values must be numbers, strings or dicts with a "
                         f"'label', got {value!r}")
    return value, {name: value}


@dataclass(frozen=True)
class Sweep:
    """A base setup swept over parameter axes, as a full grid or as a list, times seeds.

    Parameters
    ----------
    base : dict
        Base setup: every parameter the evaluator needs (JSON-serialisable values).
    axes : dict
        Axis name -> sequence of values. A value is a number or a string (it replaces
        ``base[name]``) or a dict with a ``"label"`` (its other keys are merged into the case,
        e.g. a named variant that sets the regressor form and the scales at once).
    mode : {"grid", "list"}
        ``"grid"``: the Cartesian product of the axes (the last axis varies fastest);
        ``"list"``: the axes are zipped (all of equal length).
    seeds : int
        Number of noise seeds per point, >= 1; seed ``s`` is ``base_seed + s``.
    base_seed : int
        First seed.

    Examples
    --------
    >>> sw = Sweep({"model": "first-order", "mu": 0.005}, {"mu": [0.001, 0.01]}, seeds=2)
    >>> [(c.values["mu"], c.values["seed"]) for c in sw.cases()]
    [(0.001, 0), (0.001, 1), (0.01, 0), (0.01, 1)]
    """

    base: dict
    axes: dict
    mode: str = "grid"
    seeds: int = 1
    base_seed: int = 0
    _cache: list = field(default_factory=list, init=False, repr=False, compare=False)

    def __post_init__(self):
        if not isinstance(self.base, dict):
            raise ValueError(f"base: expected a dict, got {type(self.base).__name__}")
        if not isinstance(self.axes, dict) or not self.axes:
            raise ValueError("axes: expected a non-empty dict of axis name -> values")
        for name, values in self.axes.items():
            if isinstance(values, (str, bytes, dict)) or len(values) == 0:
                raise ValueError(f"axes[{name!r}]: expected a non-empty sequence of values")
        if self.mode not in ("grid", "list"):
            raise ValueError(f"mode: expected 'grid' or 'list', got {self.mode!r}")
        if self.mode == "list" and len({len(v) for v in self.axes.values()}) != 1:
            raise ValueError("axes: with mode='list' every axis must have the same length")
        if isinstance(self.seeds, bool) or not isinstance(self.seeds, int) or self.seeds < 1:
            raise ValueError(f"seeds: expected an integer >= 1, got {self.seeds!r}")
        if isinstance(self.base_seed, bool) or not isinstance(self.base_seed, int):
            raise ValueError(f"base_seed: expected an integer, got {self.base_seed!r}")

    @property
    def size(self) -> int:
        """Number of cases."""
        return len(self.cases())

    def cases(self) -> list[Case]:
        """All cases, in a deterministic order.

        Returns
        -------
        list of Case
            Points in grid (or list) order, seeds innermost.
        """
        if self._cache:
            return list(self._cache)
        names = list(self.axes)
        lists = [list(self.axes[n]) for n in names]
        points = itertools.product(*lists) if self.mode == "grid" else zip(*lists, strict=False)
        out: list[Case] = []
        for point in points:
            for s in range(self.seeds):
                values, params = {}, dict(self.base)
                for name, v in zip(names, point, strict=False):
                    shown, merged = _axis_value(name, v)
                    values[name] = shown
                    params.update(merged)
                seed = self.base_seed + s
                values["seed"] = seed
                params["seed"] = seed
                out.append(Case(len(out), values, params, case_key(params)))
        keys = [c.key for c in out]
        if len(set(keys)) != len(keys):
            raise ValueError("axes: two cases have identical parameters (repeated axis value?)")
        self._cache.extend(out)
        return list(out)
