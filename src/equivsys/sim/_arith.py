"""Per-sample plant and sensor arithmetic: the one source of these formulas (Appendix I).

:class:`~equivsys.sim.plants.Plant`, :class:`~equivsys.sim.sensors.Sensor` and the compiled
closed loop (:mod:`equivsys.sim.compiled`) evaluate a sample through these functions, so the
per-sample Python loop and the compiled loop agree to the last bit (explicit loops, fixed
summation order, no fast-math).
"""

from __future__ import annotations

import math

import numba as nb
import numpy as np
from numpy.typing import ArrayLike

from equivsys._codegen import formula

__all__: list[str] = []


@formula
@nb.njit(cache=True, nogil=True, inline="always")
def zoh_step(Phi, Gam, x, drive, xnew):
    """``x = Phi x + Gam drive`` (exact discretization of the held input); ``xnew`` scratch."""
    for i in range(Phi.shape[0]):
        a = 0.0
        for j in range(Phi.shape[1]):
            a += Phi[i, j] * x[j]
        b = 0.0
        for j in range(Gam.shape[1]):
            b += Gam[i, j] * drive[j]
        xnew[i] = a + b
    for i in range(x.shape[0]):
        x[i] = xnew[i]


@formula
@nb.njit(cache=True, nogil=True, inline="always")
def rk2_step(A, B, x, drive, h, substeps, Bu, k1, xt, k2):
    """Heun's method in place, ``substeps`` steps of ``h``: ``x += (h/2) (k1 + k2)``."""
    n = A.shape[0]
    for i in range(n):
        acc = 0.0
        for j in range(B.shape[1]):
            acc += B[i, j] * drive[j]
        Bu[i] = acc
    c = 0.5 * h
    for _ in range(substeps):
        for i in range(n):
            acc = 0.0
            for j in range(n):
                acc += A[i, j] * x[j]
            k1[i] = acc + Bu[i]
        for i in range(n):
            xt[i] = x[i] + h * k1[i]
        for i in range(n):
            acc = 0.0
            for j in range(n):
                acc += A[i, j] * xt[j]
            k2[i] = acc + Bu[i]
        for i in range(n):
            x[i] = x[i] + c * (k1[i] + k2[i])


@formula
@nb.njit(cache=True, nogil=True, inline="always")
def sensor_error(bias, amplitude, omega, t, out):
    """``out = bias + amplitude sin(omega t)`` (libm sine, as :func:`math.sin`)."""
    s = math.sin(omega * t)
    for l in range(bias.shape[0]):
        out[l] = bias[l] + amplitude[l] * s


@formula
@nb.njit(cache=True, nogil=True, inline="always")
def clip(v, lo, hi, has_lo, has_hi):
    """``Plant.saturate`` for one scalar (``np.maximum`` / ``np.minimum``; NaN passes)."""
    if has_lo and not (v != v) and not (lo != lo):
        if v < lo:
            v = lo
    if has_hi and not (v != v) and not (hi != hi):
        if v > hi:
            v = hi
    return v


@nb.njit(cache=True, nogil=True)
def _zoh(Phi, Gam, x, drive, xnew):
    zoh_step(Phi, Gam, x, drive, xnew)


@nb.njit(cache=True, nogil=True)
def _rk2(A, B, x, drive, h, substeps, Bu, k1, xt, k2):
    rk2_step(A, B, x, drive, h, substeps, Bu, k1, xt, k2)


@nb.njit(cache=True, nogil=True)
def _sensor_error(bias, amplitude, omega, t, out):
    sensor_error(bias, amplitude, omega, t, out)


def zoh(Phi: np.ndarray, Gam: np.ndarray, x: ArrayLike, drive: ArrayLike) -> np.ndarray:
    """``Phi x + Gam drive`` as a new array (``x`` unchanged)."""
    out = np.array(x, dtype=float)
    _zoh(Phi, Gam, out, np.ascontiguousarray(drive, dtype=float), np.empty(out.size))
    return out
