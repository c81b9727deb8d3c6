"""Order selection for the batch least-squares model (:func:`~equivsys.identify.fit_arx`)."""

from __future__ import annotations

import warnings
from collections.abc import Iterable
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike

from equivsys.identify.arx import as_record, fit_arx
from equivsys.identify.numerator import InsufficientExcitation
from equivsys.models import ArmaModel  # noqa: F401  (used in the examples)
from equivsys.validate.simulation import fit_percent, predict, simulate

__all__ = ["select_order", "OrderSelection", "CRITERIA"]


@dataclass
class OrderSelection:
    """Result of :func:`select_order`.

    Attributes
    ----------
    order : int
        The order chosen.
    criterion : str
        The criterion used ("validation", "aic" or "one-step").
    orders : list of int
        Orders tried.
    aic : ndarray
        ``N ln det(Sigma) + 2 d`` on the estimation part, per order.
    one_step : ndarray
        Held-out one-step fit, percent (mean over outputs), per order.
    free_run : ndarray
        Held-out free-run fit, percent (mean over outputs), per order.
    models : dict
        Order to the fitted :class:`ArmaModel`.
    split : int
        First held-out sample.
    """

    order: int
    criterion: str
    orders: list[int]
    aic: np.ndarray
    one_step: np.ndarray
    free_run: np.ndarray
    models: dict[int, ArmaModel]
    split: int


CRITERIA = ("validation", "aic", "one-step")


def select_order(Y: ArrayLike, U: ArrayLike, orders: Iterable[int], criterion: str = "validation",
                 *, split: float = 0.7,
                 tolerance: float = 0.5, direct: bool = False, delay: int = 1,
                 dt: float | None = None) -> OrderSelection:
    """Choose the order of :func:`~equivsys.identify.fit_arx` for a record.

    Each order is fitted on the first ``split`` of the record and judged by

    * ``"validation"`` (default): the smallest order whose free-run fit on the held-out part
      is within ``tolerance`` points of the best (no finite free run: the one-step fit);
    * ``"aic"``: the smallest ``N ln det(Sigma) + 2 d`` on the estimation part (``Sigma`` the
      equation-error covariance on the rows every order can use, ``d`` the parameters);
    * ``"one-step"``: as "validation" with the held-out one-step fit (it saturates early on
      oversampled lightly damped plants; kept for comparison).

    Parameters
    ----------
    Y : array_like, shape (N, r)
        Measured outputs.
    U : array_like, shape (N, m)
        Inputs.
    orders : sequence of int
        Candidate orders, each >= 1.
    criterion : {"validation", "aic", "one-step"}
        How to choose.
    split : float
        Estimation fraction, in (0, 1).
    tolerance : float
        Points of fit within which a smaller order is preferred, >= 0.
    direct : bool
        Fit a direct term (see :func:`~equivsys.identify.fit_arx`).
    delay : int
        Input delay in samples.
    dt : float, optional
        Sample period carried into the models.

    Returns
    -------
    OrderSelection
        The choice and the table of every order.

    Warns
    -----
    InsufficientExcitation
        The fit of the order chosen is rank deficient (that of a larger order tried, which
        an exact record of a lower order makes so, is not warned about).

    Examples
    --------
    >>> import numpy as np
    >>> rng = np.random.default_rng(1)
    >>> u = rng.standard_normal(600)
    >>> y = simulate(ArmaModel([1.5, -0.7], [1.0, 0.5]), u)[:, 0]
    >>> select_order(y, u, [1, 2, 3, 4]).order
    2
    """
    if criterion not in CRITERIA:
        raise ValueError(f"criterion: expected one of {list(CRITERIA)}, got {criterion!r}")
    try:
        orders = [int(o) for o in orders]
    except (TypeError, ValueError):
        raise TypeError(f"orders: expected a sequence of integers, got {orders!r}") from None
    if not orders or min(orders) < 1:
        raise ValueError(f"orders: expected integers >= 1, got {orders}")
    if not 0.0 < float(split) < 1.0:
        raise ValueError(f"split: expected a fraction in (0, 1), got {split!r}")
    if not float(tolerance) >= 0.0:
        raise ValueError(f"tolerance: expected a number of points >= 0, got {tolerance!r}")
    Y, U = as_record(Y, U)
    N, r = Y.shape
    Ne = int(round(float(split) * N))
    if not 0 < Ne < N:
        raise ValueError(f"split: {split} leaves no estimation or no held-out samples of {N}")
    L = max(max(o, delay + o - 1) for o in orders)
    aic_l: list[float] = []
    one_l: list[float] = []
    free_l: list[float] = []
    models: dict[int, ArmaModel] = {}
    deficient: dict[int, list[warnings.WarningMessage]] = {}
    for o in orders:
        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always", InsufficientExcitation)
            mdl = fit_arx(Y[:Ne], U[:Ne], o, direct=direct, delay=delay, dt=dt)
        deficient[o] = [w for w in caught if issubclass(w.category, InsufficientExcitation)]
        for w in caught:
            if w not in deficient[o]:  # not about the rank: passed on at once
                warnings.warn_explicit(w.message, w.category, w.filename, w.lineno)
        models[o] = mdl
        pred = predict(mdl, Y, U)
        with np.errstate(all="ignore"):
            sim = simulate(mdl, U)
        one_l.append(float(np.mean(fit_percent(Y[Ne:], pred[Ne:]))))
        free_l.append(float(np.mean(fit_percent(Y[Ne:], sim[Ne:]))))
        E = Y[L:Ne] - pred[L:Ne]
        n_rows = E.shape[0]
        d = o + o * r * U.shape[1] + (r * U.shape[1] if direct else 0)
        sign, logdet = np.linalg.slogdet(E.T @ E / n_rows)
        aic_l.append(float(n_rows * logdet + 2 * d) if sign > 0 else -np.inf)
    aic, one, free = np.array(aic_l), np.array(one_l), np.array(free_l)
    if criterion == "aic":
        pick = orders[int(np.argmin(aic))]
    else:
        score = free if criterion == "validation" and np.any(np.isfinite(free)) else one
        score = np.where(np.isfinite(score), score, -np.inf)
        best = np.max(score)
        pick = min(o for o, s in zip(orders, score, strict=True) if s >= best - tolerance)
    for w in deficient[pick]:  # the chosen fit's warnings only, passed on as they came
        warnings.warn_explicit(w.message, w.category, w.filename, w.lineno)
    return OrderSelection(pick, criterion, orders, aic, one, free, models, Ne)
