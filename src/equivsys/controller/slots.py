"""The compiled step's named slots: their first values, and attributes over them.

The adaptive controller's per-sample numbers live in two arrays the compiled step reads and
writes, ``cf`` (floats, :data:`~equivsys.controller.step.CF`) and ``ci`` (integers and flags,
:data:`~equivsys.controller.step.CI`). :func:`initial_slots` fills them from the supervisor's
settings (the decision logic of figures V-3/V-4, the protective rules of section V-E.3);
:func:`flag_slot`, :func:`int_slot` and :func:`float_slot` make attributes that read and write
one slot, so that a counter has one home, the array the compiled step uses.
"""

from __future__ import annotations

import numpy as np

from equivsys.controller import step as _k
from equivsys.controller.limits import EXTREME_FACTOR, Limits
from equivsys.supervise.config import SupervisorConfig

__all__ = ["initial_slots", "flag_slot", "int_slot", "float_slot"]

_CF, _CI = _k.CF, _k.CI


def initial_slots(cfg: SupervisorConfig, limits: Limits, dt: float,
                  ticks: int) -> tuple[np.ndarray, np.ndarray]:
    """The arrays ``cf`` and ``ci`` of a controller before its first sample.

    Parameters
    ----------
    cfg : SupervisorConfig
        The supervisor's settings.
    limits : Limits
        ``u_limit``, ``y_limit`` and ``loss_limit`` in force (given or derived,
        :func:`~equivsys.controller.limits.default_limits`).
    dt : float
        Sample period, s.
    ticks : int
        Samples per decision interval (``decision_interval_s / dt``, at least 1).

    Returns
    -------
    cf : ndarray, shape (len(CF),)
        Float slots (:data:`~equivsys.controller.step.CF`).
    ci : ndarray of int64, shape (len(CI),)
        Integer slots (:data:`~equivsys.controller.step.CI`).

    Examples
    --------
    >>> from equivsys.controller.step import CF, CI
    >>> cfg = SupervisorConfig(decision_interval_s=1.0)
    >>> cf, ci = initial_slots(cfg, Limits(np.inf, np.inf, 10.0), 0.05, 20)
    >>> float(cf[CF["loss_limit"]]), float(cf[CF["y_extreme"]]), int(ci[CI["every"]])
    (10.0, 100.0, 20)
    """
    cf = np.zeros(len(_CF))
    for key, val in (("dt", dt), ("t_mod", cfg.start_s), ("sigma_i_prev", np.inf),
                     ("failure_at", cfg.failure_at_s), ("wait_s", cfg.wait_s),
                     ("rewait_s", cfg.rewait_s), ("goal", cfg.sigma_c_goal),
                     ("max_changes", cfg.max_changes), ("sigma_i_max", cfg.sigma_i_max),
                     ("sigma_lms_conv", cfg.sigma_lms_conv), ("g_i", cfg.g_i),
                     ("n_max", cfg.n_max), ("u_limit", limits.u_limit),
                     ("y_limit", limits.y_limit), ("loss_limit", limits.loss_limit),
                     ("y_extreme", min(EXTREME_FACTOR * limits.loss_limit, _k.Y_CEILING)),
                     ("e_prev", np.inf)):
        cf[_CF[key]] = val
    ci = np.zeros(len(_CI), dtype=np.int64)
    ci[_CI["armed"]] = int(cfg.failure_at_s < 0)
    ci[_CI["every"]] = ticks
    ci[_CI["logic"]] = {"restructure": 0, "model-building": 1, "none": -1}[cfg.logic]
    ci[_CI["use_convergence"]] = int(bool(cfg.use_convergence))
    ci[_CI["protect"]] = int(bool(cfg.protect))
    ci[_CI["loss_ticks"]] = max(1, round(cfg.loss_duration_s / dt))
    ci[_CI["grow_windows"]] = cfg.growth_windows
    return cf, ci


def flag_slot(name: str) -> property:
    """An attribute over the flag ``ci[name]`` of an object whose ``_ci`` holds the slots.

    Parameters
    ----------
    name : str
        A key of :data:`~equivsys.controller.step.CI`.

    Returns
    -------
    property
        Reads a bool, writes 0 or 1.

    Examples
    --------
    >>> class Slots:
    ...     stopped = flag_slot("stopped")
    ...     def __init__(self):
    ...         self._ci = np.zeros(len(_CI), dtype=np.int64)
    >>> s = Slots(); s.stopped = True; s.stopped, int(s._ci[_CI["stopped"]])
    (True, 1)
    """
    i = _CI[name]
    return property(lambda self: bool(self._ci[i]),
                    lambda self, v: self._ci.__setitem__(i, int(bool(v))))


def int_slot(name: str) -> property:
    """An attribute over the integer ``ci[name]`` of an object whose ``_ci`` holds the slots.

    Parameters
    ----------
    name : str
        A key of :data:`~equivsys.controller.step.CI`.

    Returns
    -------
    property
        Reads and writes an int.

    Examples
    --------
    >>> class Slots:
    ...     k = int_slot("k")
    ...     def __init__(self):
    ...         self._ci = np.zeros(len(_CI), dtype=np.int64)
    >>> s = Slots(); s.k = 7; s.k
    7
    """
    i = _CI[name]
    return property(lambda self: int(self._ci[i]), lambda self, v: self._ci.__setitem__(i, v))


def float_slot(name: str) -> property:
    """An attribute over the float ``cf[name]`` of an object whose ``_cf`` holds the slots.

    Parameters
    ----------
    name : str
        A key of :data:`~equivsys.controller.step.CF`.

    Returns
    -------
    property
        Reads and writes a float.

    Examples
    --------
    >>> class Slots:
    ...     t_mod = float_slot("t_mod")
    ...     def __init__(self):
    ...         self._cf = np.zeros(len(_CF))
    >>> s = Slots(); s.t_mod = 2.5; s.t_mod
    2.5
    """
    i = _CF[name]
    return property(lambda self: float(self._cf[i]), lambda self, v: self._cf.__setitem__(i, v))
