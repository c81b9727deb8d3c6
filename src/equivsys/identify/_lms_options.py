"""Option checking of the LMS/IMLMS filters (:mod:`equivsys.identify.lms`, "Options").

The warm-up guard (and the warm start, which is its ``"count"`` code), the normalized step's
``eps`` and the divergence bound are checked here, before a filter builds anything, each with
one error naming the argument; and the ``history`` argument of ``run()`` becomes the record
loop's row interval.
"""

from __future__ import annotations

import math

import numpy as np

from equivsys.identify import _kernels
from equivsys.identify.regressor import flag

#: Guard names to the kernels' codes.
GUARDS = {None: _kernels.GUARD_NONE, "none": _kernels.GUARD_NONE,
          "listing": _kernels.GUARD_LISTING, "count": _kernels.GUARD_COUNT}
#: Default of ``eps`` (normalized step), squared internal units.
EPS = 1e-6
#: Default of ``divergence_bound``, physical units.
DIVERGENCE_BOUND = 1e100
#: The largest double: how an infinite bound is stored ("<= bound" then fails for inf too).
DBL_MAX = float(np.finfo(np.float64).max)


def positive(value, name: str, what: str, allow_inf: bool = False) -> float:
    """``value`` as a float > 0 (finite unless ``allow_inf``), else a named error."""
    if isinstance(value, bool | np.bool_) or not isinstance(value, int | float | np.integer |
                                                             np.floating):
        raise TypeError(f"{name}: expected a positive number ({what}), got {value!r}")
    v = float(value)
    if not (v > 0 and (allow_inf or math.isfinite(v))):
        raise ValueError(f"{name}: expected a positive number ({what}), got {value!r}")
    return v


def check_options(guard, warm_start, normalized, eps, divergence_bound
                  ) -> tuple[str | None, bool, float, float | None]:
    """The checked ``(guard, normalized, eps, bound)``: ``warm_start=True`` becomes the
    ``"count"`` guard, ``bound`` is None when the check is off."""
    if guard not in GUARDS:
        raise ValueError(f"guard: expected None, 'listing' or 'count', got {guard!r}")
    warm_start = flag(warm_start, "warm_start")
    normalized = flag(normalized, "normalized")
    if warm_start:
        if guard == "listing":
            raise ValueError("warm_start: True is the 'count' guard and cannot be combined "
                             "with guard='listing'")
        guard = "count"
    eps = positive(eps, "eps", "the normalized step's regularization, squared internal units")
    bound = (None if divergence_bound is None else
             positive(divergence_bound, "divergence_bound",
                      "a bound on the predictions and the weights' 1-norm, inf or None",
                      allow_inf=True))
    return guard, normalized, eps, bound


def stored_bound(bound: float | None) -> float:
    """The bound as the compiled state's ``par`` holds it (0 when off, inf as DBL_MAX)."""
    return 0.0 if bound is None else min(bound, DBL_MAX)


def bound_from_stored(value: float) -> float:
    """The inverse of :func:`stored_bound` for a check that is on."""
    return math.inf if value == DBL_MAX else value


def history_every(history: object) -> int:
    """The kernel's row interval for ``history``: k >= 1, or 0 for "final"/"none"."""
    if isinstance(history, str):
        if history == "all":
            return 1
        if history in ("final", "none"):
            return 0
    elif isinstance(history, int | np.integer) and not isinstance(history, bool | np.bool_):
        if history >= 1:
            return int(history)
    raise ValueError(f"history: expected 'all', 'final', 'none' or a positive integer k "
                     f"(every k-th sample), got {history!r}")


def history_index(history: object, every: int, N: int) -> np.ndarray | None:
    """``History.index`` of a record of N samples: the samples after which the weights were
    kept (None: every sample)."""
    if every == 1:
        return None
    if every:
        return np.arange(every - 1, (N // every) * every, every)
    return np.arange(N - 1 if history == "final" and N else N, N)
