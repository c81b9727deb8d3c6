"""Construction checks: the parts handed to an adaptive controller must belong together.

:func:`check_arguments` checks every argument of the constructor (types, sizes, the sample
period and the command amplitude), then :func:`check_parts` whether the parts fit.

The model update the supervisor makes (section V-E) fixes what the identifier may estimate:

* ``"gamma"`` (section VI-A) holds the design model's denominator and re-estimates Gamma
  from the numerator (eq 4.42): the identifier must be an ``LMS`` whose denominator is that of
  the model and is held (``mu_alpha = 0``). A free denominator drifts away from the model whose
  Phi and H the update keeps.
* ``"increment"`` (sections VI-B, VI-C) adds IMLMS modes over the model: the identifier must
  be an ``IMLMS`` whose known denominator is the model's.
* ``"realize"`` realizes the whole identified model: any ``LMS`` or ``IMLMS``.

The compensator must be one designed on the model: the same order and the same Phi, Gamma
and H (eqs 6.6, 6.7).
"""

from __future__ import annotations

import math

import numpy as np

from equivsys.design import Compensator
from equivsys.identify import IMLMS, LMS
from equivsys.supervise.config import SupervisorConfig

__all__ = ["check_arguments", "check_parts", "merit_window_samples"]


def _close(a, b) -> bool:
    a, b = np.asarray(a, float), np.asarray(b, float)
    scale = max(1.0, float(np.max(np.abs(a), initial=0.0)), float(np.max(np.abs(b),
                                                                        initial=0.0)))
    return a.shape == b.shape and bool(np.all(np.abs(a - b) <= 1e-8 * scale))


def check_parts(model, compensator, identifier, update: str) -> None:
    """Raise a ``ValueError`` naming the part that does not fit (module docstring).

    Parameters
    ----------
    model : ModalModel
        The design model.
    compensator : Compensator
        The initial compensator.
    identifier : LMS or IMLMS
        The recursive identifier.
    update : {"gamma", "increment", "realize"}
        The supervisor's model update.

    Raises
    ------
    ValueError
        With the argument's name and what was expected.

    Examples
    --------
    >>> from equivsys.scenarios import build_controller, load_scenario
    >>> ctl = build_controller(load_scenario("helicopter-failure"))
    >>> check_parts(ctl.model, ctl.compensator, ctl.identifier, "gamma")
    >>> check_parts(ctl.model, ctl.compensator, ctl.identifier, "increment")
    ... # doctest: +ELLIPSIS
    Traceback (most recent call last):
    ...
    ValueError: identifier: update 'increment' adds IMLMS modes ...; expected an IMLMS, got LMS
    """
    if compensator.n != model.n:
        raise ValueError(f"compensator: has {compensator.n} states, the model {model.n}; "
                         f"expected a compensator designed on the model")
    Phi, Gamma, H = model.assemble()
    for name, a, b in (("Phi", compensator.Phi, Phi), ("Gamma", compensator.Gamma, Gamma),
                       ("H", compensator.H, H)):
        if not _close(a, b):
            raise ValueError(f"compensator: its {name} is not the model's (expected a "
                             f"compensator designed on the model)")
    if update == "gamma":
        if type(identifier) is not LMS:
            raise ValueError(f"identifier: update 'gamma' holds the model's denominator; "
                             f"expected an LMS, got {type(identifier).__name__}")
        mu_a = np.asarray(identifier.mu_alpha, float)
        if np.any(mu_a != 0):
            raise ValueError(f"identifier: update 'gamma' holds the model's denominator; "
                             f"expected mu_alpha = 0, got {mu_a.tolist()}")
        if not _close(identifier.alpha, model.alpha()):
            raise ValueError("identifier: update 'gamma' holds the model's denominator; its "
                             "alpha must be the model's ARMA denominator")
    elif update == "increment":
        if not isinstance(identifier, IMLMS):
            raise ValueError(f"identifier: update 'increment' adds IMLMS modes over the "
                             f"model; expected an IMLMS, got {type(identifier).__name__}")
        if not _close(identifier.known_alpha, model.alpha()):
            raise ValueError("identifier: its known denominator is not the model's (update "
                             "'increment' adds modes over the design model)")


def check_arguments(model, compensator, identifier, supervisor, dt, y_amp, update: str,
                    numerator: str) -> float:
    """Check the constructor's arguments; raise naming the first that is wrong.

    Parameters
    ----------
    model : ModalModel
        The design model.
    compensator : Compensator
        The initial compensator.
    identifier : LMS or IMLMS
        The recursive identifier.
    supervisor : SupervisorConfig
        The supervisor's settings.
    dt : float
        Sample period, s (positive, finite).
    y_amp : float
        Command amplitude (a positive number).
    update : {"gamma", "increment", "realize"}
        The supervisor's model update.
    numerator : {"adaptive", "batch-ls"}
        Where the numerator comes from.

    Returns
    -------
    float
        ``dt`` as a float.

    Raises
    ------
    TypeError, ValueError
        With the argument's name and what was expected.

    Examples
    --------
    >>> from equivsys.scenarios import build_controller, load_scenario
    >>> ctl = build_controller(load_scenario("helicopter-failure"))
    >>> check_arguments(ctl.model, ctl.compensator, ctl.identifier, ctl.cfg, 0.05, 1.0,
    ...                 "gamma", "adaptive")
    0.05
    >>> check_arguments(ctl.model, ctl.compensator, ctl.identifier, ctl.cfg, -1, 1.0,
    ...                 "gamma", "adaptive")
    Traceback (most recent call last):
    ...
    ValueError: dt: expected a positive sample period in seconds, got -1.0
    """
    if update not in ("gamma", "increment", "realize"):
        raise ValueError(f"update: expected gamma, increment or realize, got {update!r}")
    if numerator not in ("adaptive", "batch-ls"):
        raise ValueError(f"numerator: expected adaptive or batch-ls, got {numerator!r}")
    if not isinstance(identifier, LMS | IMLMS):
        raise TypeError(f"identifier: expected an LMS or IMLMS filter, got "
                        f"{type(identifier).__name__}")
    if not isinstance(compensator, Compensator):
        raise TypeError(f"compensator: expected a Compensator, got "
                        f"{type(compensator).__name__}")
    if not isinstance(supervisor, SupervisorConfig):
        raise TypeError(f"supervisor: expected a SupervisorConfig, got "
                        f"{type(supervisor).__name__}")
    dt = float(dt)
    if not (np.isfinite(dt) and dt > 0):
        raise ValueError(f"dt: expected a positive sample period in seconds, got {dt!r}")
    m, r = compensator.m, compensator.r
    if (identifier.m, identifier.r) != (m, r):
        raise ValueError(f"identifier: has {identifier.m} inputs and {identifier.r} "
                         f"outputs, the compensator {m} and {r}")
    if isinstance(y_amp, bool) or not isinstance(y_amp, int | float | np.floating) or \
            not (np.isfinite(y_amp) and y_amp > 0):
        raise ValueError(f"y_amp: expected the command amplitude, a positive number, got "
                         f"{y_amp!r}")
    check_parts(model, compensator, identifier, update)
    return dt


def merit_window_samples(merit_window_s: float | None, dt: float) -> int | None:
    """The figures of merit's sliding window in samples (None: since the last change).

    Parameters
    ----------
    merit_window_s : float or None
        The window, s (positive and finite), or None.
    dt : float
        Sample period, s.

    Returns
    -------
    int or None
        ``round(merit_window_s / dt)``, at least 1; None for None.

    Raises
    ------
    ValueError
        Naming ``merit_window_s``.

    Examples
    --------
    >>> merit_window_samples(25.0, 0.05), merit_window_samples(None, 0.05)
    (500, None)
    """
    if merit_window_s is None:
        return None
    if isinstance(merit_window_s, bool) or not isinstance(merit_window_s, int | float) or \
            not (math.isfinite(merit_window_s) and merit_window_s > 0) or \
            merit_window_s / dt > 1e9:
        raise ValueError(f"merit_window_s: expected a positive span in seconds (at most 1e9 "
                         f"samples) or None, got {merit_window_s!r}")
    return max(1, int(round(merit_window_s / dt)))
