"""Compensator synthesis: K, C and F for a discrete model (chapter V, section VI-C).

:func:`design_compensator` implements chapter V (fig. V-1): K from
:func:`~equivsys.design.kalman.kalman_gain` on the full model, C from
:func:`~equivsys.design.regulator.regulator_gain` and F = C F1 + F2 from
:func:`~equivsys.design.setpoint.setpoint_gain`, returned as a
:class:`~equivsys.design.compensator.Compensator` (eqs 6.6/6.7 with +K).

The sensor-noise and disturbance modes of section VI-C are handled by
:func:`~equivsys.design.partitioned.partitioned_regulator`.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np
from numpy.typing import ArrayLike

from equivsys import systems
from equivsys.design._validate import as_indices, as_positive, system_matrices
from equivsys.design.compensator import Compensator
from equivsys.design.kalman import _kalman
from equivsys.design.partitioned import partitioned_regulator
from equivsys.design.setpoint import SETPOINT_METHODS

__all__ = ["design_compensator"]


def design_compensator(
    Phi: Any,
    Gamma: ArrayLike | float | None = None,
    H: ArrayLike | float | None = None,
    rho_filter: float | None = None,
    rho_regulator: float | None = None,
    *,
    Q: ArrayLike | None = None,
    Qu: ArrayLike | float | None = None,
    noise_states: Sequence[int] | None = None,
    disturbance_states: Sequence[int] | None = None,
    setpoint: str = "pinv",
) -> Compensator:
    """Design K, C and F for a discrete model (chapter V).

    Called as ``design_compensator(Phi, Gamma, H, rho_filter, rho_regulator, ...)`` or, with a
    discrete state space in place of the three matrices,
    ``design_compensator(sys, rho_filter, rho_regulator, ...)``.

    Parameters
    ----------
    Phi : array_like, shape (n, n), or a discrete state space
        Discrete model dynamics; or a discrete ``StateSpace`` (equivsys, python-control or
        scipy) giving Phi, Gamma and H, whose feed-through must be zero (the compensator of
        eqs 6.6/6.7 has no ``L`` term).
    Gamma : array_like, shape (n, m)
        Discrete model input matrix (``rho_filter`` when ``Phi`` is a state space).
    H : array_like, shape (r, n)
        Model output matrix (``rho_regulator`` when ``Phi`` is a state space).
    rho_filter : float
        Kalman process-noise intensity ``rho_K`` (> 0; measurement noise ``I``).
    rho_regulator : float
        Regulator output weight ``rho_C`` (> 0; unused when ``Q`` is given).
    Q : array_like, shape (n, n), optional
        State weight replacing ``rho_C H'H`` (full-model coordinates; restricted to the
        regulated states when noise/disturbance states are given).
    Qu : array_like or float, optional
        Input weight, default ``I_m``.
    noise_states : sequence of int, optional
        0-based states of modes classified as sensor noise (VI-C case c).
    disturbance_states : sequence of int, optional
        0-based states of a mode the regulator counteracts by feedforward (VI-C case b).
    setpoint : {"pinv", "constrained"}
        Set-point generalization for more outputs than inputs (module :mod:`setpoint`).

    Returns
    -------
    Compensator
        With ``.K`` (n, r), ``.C`` (m, n), ``.F`` (m, r) and the estimate at zero.

    Raises
    ------
    UncontrollableModeError, UndetectableModeError
        The model (or its regulated part) is not stabilizable / detectable.
    SetpointError
        No set point exists (transmission zero at z = 1).
    ValueError, TypeError
        Bad shapes, non-finite entries, non-positive weights, overlapping or coupled
        noise/disturbance states; the message names the argument.

    Examples
    --------
    Dutch roll of section VI-C with ``rho = 2000``, ``rho_K = 1e3`` (printed gains: eqs 6.33-6.35):

    >>> import numpy as np
    >>> from equivsys.models import StateSpace, discretize
    >>> d = discretize(StateSpace([[0.0, 1.0], [-1.0, -0.2]], [[0.0], [2.0]], [[2.0, 0.0]]), 0.05)
    >>> comp = design_compensator(d.A, d.B, d.H, 1e3, 2000.0)
    >>> np.round(comp.C.ravel(), 2).tolist(), round(float(comp.F[0, 0]), 2)
    ([55.84, 7.4], 28.17)
    >>> bool(np.all(design_compensator(d.to_scipy(), 1e3, 2000.0).C == comp.C))
    True
    """
    Phi, Gamma, H, rho_filter, rho_regulator = _system_arguments(
        Phi, Gamma, H, rho_filter, rho_regulator)
    Phi, Gamma, H = system_matrices(Phi, Gamma, H)
    n = Phi.shape[0]
    rho_f = as_positive(rho_filter, "rho_filter")
    rho_c = as_positive(rho_regulator, "rho_regulator")
    if setpoint not in SETPOINT_METHODS:
        raise ValueError(f"setpoint: expected one of {SETPOINT_METHODS}, got {setpoint!r}")
    noise = as_indices(noise_states, "noise_states", n)
    dist = as_indices(disturbance_states, "disturbance_states", n)
    K, P, kf_solver = _kalman(Phi, H, rho_f, None, None)
    C, F, S, reg_solver, _ = partitioned_regulator(
        Phi, Gamma, H, rho_c, Q, Qu, noise, dist, setpoint
    )
    info = dict(
        rho_filter=rho_f,
        rho_regulator=rho_c,
        Q=Q,
        Qu=Qu,
        P=P,
        S=S,
        setpoint=setpoint,
        filter_solver=kf_solver,
        regulator_solver=reg_solver,
    )
    return Compensator(
        Phi, Gamma, H, K, C, F, noise_states=noise, disturbance_states=dist, info=info
    )


def _system_arguments(Phi: Any, Gamma: Any, H: Any, rho_filter: Any,
                      rho_regulator: Any) -> tuple[Any, Any, Any, Any, Any]:
    """The matrix form of :func:`design_compensator`'s arguments (a state space unpacked)."""
    if not systems.is_state_space(Phi):
        if rho_filter is None or rho_regulator is None:
            raise TypeError("design_compensator: give Phi, Gamma, H, rho_filter and "
                            "rho_regulator, or a discrete state space, rho_filter and "
                            "rho_regulator")
        return Phi, Gamma, H, rho_filter, rho_regulator
    if rho_filter is None and rho_regulator is None:
        rho_filter, rho_regulator = Gamma, H
    elif Gamma is not None or H is not None:
        raise TypeError("design_compensator: with a state space as first argument give "
                        "rho_filter and rho_regulator once (positionally or by name)")
    if rho_filter is None or rho_regulator is None:
        raise TypeError("design_compensator: rho_filter and rho_regulator are required")
    ss = systems.as_state_space(Phi, "Phi", discrete=True)
    if np.any(ss.L != 0.0):
        raise ValueError("Phi: the state space has a feed-through (D != 0), which the "
                         "compensator of eqs 6.6/6.7 cannot carry; give a model with D = 0")
    return ss.A, ss.B, ss.H, rho_filter, rho_regulator
