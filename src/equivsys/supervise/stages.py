"""IMLMS stages: one incremental mode per stage over the model built so far (section II-F;
thesis V-E.2, fig V-4).

After a mode is added (or removed) the IMLMS restarts over the new known denominator.
Per-stage options come from the ``[identifier]`` table: ``alpha0`` and ``mu_alpha`` may hold one
``p``-vector per stage, concatenated, and ``mu_beta`` one value per stage (the thesis chose the
IMLMS step sizes with prior knowledge of the modes, section VI-B). Each stage starts at
the current model: ``beta0 = N_known d_mode`` (:func:`~equivsys.supervise.assembly.
prior_numerator`), so the restarted filter predicts what the installed model predicts.
"""

from __future__ import annotations

from typing import Any

import numpy as np
from numpy.typing import ArrayLike

from equivsys.identify import IMLMS
from equivsys.supervise.assembly import ModalModel, known_numerator, prior_numerator

__all__ = ["stage_value", "stage_option", "next_stage"]


def stage_value(value: ArrayLike, stage: int, p: int) -> float | np.ndarray:
    """The slice of a per-stage IMLMS option for one stage (see ``[identifier]`` docs).

    Parameters
    ----------
    value : float or array_like
        A scalar (every stage), a ``p``-vector (every stage) or ``k p`` values (k stages,
        concatenated).
    stage : int
        0-based stage (number of modes added so far).
    p : int
        Entries per stage.

    Returns
    -------
    float or ndarray
        The stage's value.

    Examples
    --------
    >>> stage_value([1.99, -1.0, 1.98, -1.0], 1, 2).tolist()
    [1.98, -1.0]
    >>> stage_value(0.5, 3, 2)
    0.5
    """
    a = np.asarray(value, dtype=float)
    if a.ndim == 0 or a.size == 1 and p == 1:
        return float(a.ravel()[0]) if a.ndim else float(a)
    a = a.ravel()
    if a.size % p:
        raise ValueError(f"identifier: per-stage option of length {a.size} is not a multiple "
                         f"of p = {p}")
    k = min(stage, a.size // p - 1)
    out = a[k * p:(k + 1) * p]
    return float(out[0]) if p == 1 else out


def stage_option(options: dict, key: str, stage: int, p: int, default: Any = None) -> Any:
    """Option ``key`` of the ``[identifier]`` table for IMLMS stage ``stage`` (0-based).

    Parameters
    ----------
    options : dict
        The IMLMS options (``p``, ``mu_alpha``, ``mu_beta``, ``alpha0``, ...).
    key : str
        Option name; ``mu_beta`` has one entry per stage, the others ``p``.
    stage : int
        0-based stage.
    p : int
        Incremental order.
    default : optional
        Returned when the option is absent or None.

    Returns
    -------
    float, ndarray or the default

    Examples
    --------
    >>> stage_option({"mu_beta": [0.001, 0.005]}, "mu_beta", 1, 2)
    0.005
    >>> stage_option({}, "alpha0", 0, 2) is None
    True
    """
    if key not in options or options[key] is None:
        return default
    return stage_value(options[key], stage, p if key != "mu_beta" else 1)


def next_stage(f: IMLMS, model: ModalModel, options: dict, stage: int, dt: float) -> IMLMS:
    """The IMLMS of stage ``stage`` over ``model``, with ``f``'s sizes and regressor.

    Parameters
    ----------
    f : IMLMS
        The filter of the previous stage (sizes ``m``, ``r``, ``p`` and its regressor).
    model : ModalModel
        The design model after the change: its denominator becomes the known part.
    options : dict
        The IMLMS options (see :func:`stage_option`; also ``normalization``, ``y_scale``,
        ``u_scale``, ``guard``, default ``"count"``: a restarted filter skips updates until its
        output store is full).
    stage : int
        0-based stage (modes added so far).
    dt : float
        Sample period.

    Returns
    -------
    IMLMS
        Starting at ``alpha0`` of the stage (zeros if not given) and at the current model's
        numerator.

    Examples
    --------
    >>> from equivsys.supervise.assembly import Block
    >>> m = ModalModel([Block(np.array([[0.5]]), np.array([[1.0]]), np.array([[1.0]]),
    ...                       "known", known=True)], 0.1)
    >>> f0 = IMLMS([0.5], 2, 1, 1, 0.0, 0.0)
    >>> g = next_stage(f0, m, {"p": 2, "alpha0": [1.9, -1.0, 1.8, -1.0]}, 1, 0.1)
    >>> g.alpha.tolist(), g.n_beta
    ([1.8, -1.0], 3)
    """
    o = options
    known = model.alpha()
    p = o.get("p", f.p)
    a0 = stage_option(o, "alpha0", stage, p)
    a0 = np.zeros(p) if a0 is None else np.asarray(a0, dtype=float).reshape(p)
    return IMLMS(known, p, f.m, f.r, stage_option(o, "mu_alpha", stage, p, 0.0),
                 stage_option(o, "mu_beta", stage, p, 0.0), n_beta=known.size + p,
                 regressor=f.regressor, normalization=o.get("normalization", "consistent"),
                 y_scale=o.get("y_scale", 1.0), u_scale=o.get("u_scale", 1.0),
                 guard=o.get("guard", "count"),
                 alpha0=a0, beta0=prior_numerator(known_numerator(model), a0), dt=dt)
