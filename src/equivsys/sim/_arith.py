"""Per-sample plant and sensor arithmetic as compiled primitives (spec 03 section 5.2).

:class:`~equivsys.sim.plants.Plant`, :class:`~equivsys.sim.sensors.Sensor` and the compiled
closed loop (:mod:`equivsys.sim.compiled`) call these same functions, so the per-sample Python
loop and the compiled loop agree to the last bit (explicit loops, fixed summation order, no
fast-math).
"""

from __future__ import annotations

import math

import numba as nb
import numpy as np

__all__: list[str] = []


@nb.njit(cache=True, nogil=True, inline="always")
def zoh_step(Phi, Gam, x, drive, xnew):
    """``xnew = Phi x + Gam drive`` (exact discretization of the held input)."""
    for i in range(Phi.shape[0]):
        a = 0.0
        for j in range(Phi.shape[1]):
            a += Phi[i, j] * x[j]
        b = 0.0
        for j in range(Gam.shape[1]):
            b += Gam[i, j] * drive[j]
        xnew[i] = a + b


@nb.njit(cache=True, nogil=True, inline="always")
def rk2_step(A, B, x, drive, h, substeps, xnew):
    """Heun's method, ``substeps`` steps of ``h``: ``x += (h/2) (k1 + k2)``."""
    n = A.shape[0]
    Bu = np.empty(n)
    k1 = np.empty(n)
    xt = np.empty(n)
    k2 = np.empty(n)
    for i in range(n):
        acc = 0.0
        for j in range(B.shape[1]):
            acc += B[i, j] * drive[j]
        Bu[i] = acc
        xnew[i] = x[i]
    c = 0.5 * h
    for _ in range(substeps):
        for i in range(n):
            acc = 0.0
            for j in range(n):
                acc += A[i, j] * xnew[j]
            k1[i] = acc + Bu[i]
        for i in range(n):
            xt[i] = xnew[i] + h * k1[i]
        for i in range(n):
            acc = 0.0
            for j in range(n):
                acc += A[i, j] * xt[j]
            k2[i] = acc + Bu[i]
        for i in range(n):
            xnew[i] = xnew[i] + c * (k1[i] + k2[i])


@nb.njit(cache=True, nogil=True, inline="always")
def sensor_error(bias, amplitude, omega, t, out):
    """``out = bias + amplitude sin(omega t)`` (libm sine, as :func:`math.sin`)."""
    s = math.sin(omega * t)
    for l in range(bias.shape[0]):
        out[l] = bias[l] + amplitude[l] * s


def zoh(Phi, Gam, x, drive) -> np.ndarray:
    out = np.empty(Phi.shape[0])
    zoh_step(Phi, Gam, x, drive, out)
    return out


def rk2(A, B, x, drive, h, substeps) -> np.ndarray:
    out = np.empty(A.shape[0])
    rk2_step(A, B, x, drive, h, substeps, out)
    return out
