"""Suboptimal LQG compensator design (thesis chapter V and section VI-C).

* :func:`kalman_gain` -- steady-state Kalman predictor gain (eqs 5.1-5.9), module ``kalman``.
* :func:`regulator_gain` -- steady-state LQ output regulator (eqs 5.10-5.14), ``regulator``.
* :func:`setpoint_gain` -- non-zero set-point feedforward ``F = C F1 + F2`` (eqs 5.15-5.30),
  ``setpoint``.
* :class:`Compensator` -- the compensator of eqs 6.6/6.7 (with ``+K``), ``compensator``;
  :func:`design_compensator` designs one, including the sensor-noise and disturbance modes of
  section VI-C, ``synthesis``.
* ``checks`` -- stabilizability/detectability (PBH), per-mode controllability, and (re-exported
  from ``stability`` and ``errors``) closed-loop stability and the exceptions
  :class:`DesignError` and subclasses.
* ``riccati`` -- the DARE solver (scipy, with a documented doubling fallback).

See ``docs/design.md`` for the equations with the thesis's numbers.
"""

from equivsys.design.checks import (
    DesignError,
    ModeControllability,
    RiccatiError,
    SetpointError,
    UncontrollableModeError,
    UndetectableModeError,
    closed_loop_matrix,
    is_detectable,
    is_schur_stable,
    is_stabilizable,
    mode_controllability,
    uncontrollable_blocks,
    uncontrollable_modes,
    unobservable_modes,
)
from equivsys.design.compensator import Compensator
from equivsys.design.kalman import KalmanGain, kalman_gain
from equivsys.design.regulator import RegulatorGain, regulator_gain
from equivsys.design.riccati import DareSolution, solve_dare
from equivsys.design.setpoint import SetpointPartition, setpoint_gain, setpoint_partition
from equivsys.design.synthesis import design_compensator

__all__ = [
    "Compensator",
    "DareSolution",
    "DesignError",
    "KalmanGain",
    "ModeControllability",
    "RegulatorGain",
    "RiccatiError",
    "SetpointError",
    "SetpointPartition",
    "UncontrollableModeError",
    "UndetectableModeError",
    "closed_loop_matrix",
    "design_compensator",
    "is_detectable",
    "is_schur_stable",
    "is_stabilizable",
    "kalman_gain",
    "mode_controllability",
    "regulator_gain",
    "setpoint_gain",
    "setpoint_partition",
    "solve_dare",
    "uncontrollable_blocks",
    "uncontrollable_modes",
    "unobservable_modes",
]
