"""Supervisor checks (spec 02 section 8.4; thesis section V-E.3).

* :class:`ConvergenceMonitor` -- convergence by the rate of change of the parameters over a
  window (the thesis's better test than sigma_LMS alone): converged when
  ``max_i |theta_i(t) - theta_i(t - T_c)| / (|theta_i(t)| + eps) < tol``.
* :class:`DivergenceMonitor` -- divergence by sigma_LMS above a maximum for longer than
  ``T_div``, or by parameters that are non-finite or larger than a bound.
* :func:`pole_zero_issues` -- the POLZER sanity checks before a model is accepted: z-plane
  poles on or near the negative real axis ("imaginary frequency") and numerator zeros far
  outside the unit circle.
* :func:`classify_uncontrollable` -- the controllability threshold that classifies a mode as
  sensor noise (section VI-C), using :func:`equivsys.design.checks.mode_controllability`.
"""

from __future__ import annotations

from collections import deque

import numpy as np

from equivsys.design.checks import mode_controllability
from equivsys.models import ArmaModel

__all__ = ["ConvergenceMonitor", "DivergenceMonitor", "pole_zero_issues",
           "classify_uncontrollable"]


class ConvergenceMonitor:
    """Parameter rate-of-change convergence test (spec 02 section 8.4 item 3).

    Parameters
    ----------
    window : int
        ``T_c`` in decision ticks: the parameters are compared with those ``window`` ticks ago.
    tol : float
        Relative change below which the filter counts as converged.
    eps : float
        Added to ``|theta|`` so that near-zero parameters do not dominate.

    Examples
    --------
    >>> c = ConvergenceMonitor(window=2, tol=1e-3)
    >>> for th in ([1.0], [1.0], [1.0]): c.push(th)
    >>> c.converged()
    True
    """

    def __init__(self, window: int, tol: float = 1e-3, eps: float = 1e-6):
        if int(window) < 1:
            raise ValueError(f"window: expected >= 1 ticks, got {window!r}")
        if not tol > 0:
            raise ValueError(f"tol: expected > 0, got {tol!r}")
        self.window = int(window)
        self.tol = float(tol)
        self.eps = float(eps)
        self._buf: deque = deque(maxlen=self.window + 1)

    def reset(self) -> None:
        """Forget the stored parameters (after a model change or a restart)."""
        self._buf.clear()

    def push(self, theta) -> None:
        """Store the parameter vector of the current decision tick.

        Parameters
        ----------
        theta : array_like
            Current parameters (any shape; flattened).
        """
        self._buf.append(np.array(theta, dtype=float).ravel())

    def rate(self) -> float:
        """The relative change over the window (inf until the window is full)."""
        if len(self._buf) <= self.window:
            return float("inf")
        new, old = self._buf[-1], self._buf[0]
        if not (np.all(np.isfinite(new)) and np.all(np.isfinite(old))):
            return float("inf")
        return float(np.max(np.abs(new - old) / (np.abs(new) + self.eps)))

    def converged(self) -> bool:
        """True when :meth:`rate` is below ``tol``."""
        return self.rate() < self.tol


class DivergenceMonitor:
    """Divergence of the identifier (spec 02 section 8.1 thresholds, 8.4 item 2).

    Parameters
    ----------
    sigma_max : float
        sigma_LMS above which the identifier may be diverging (normalized units).
    duration : int
        ``T_div`` in decision ticks for which sigma_LMS must stay above ``sigma_max``.
    theta_max : float
        Parameters larger than this (or non-finite) count as a blow-up at once.

    Examples
    --------
    >>> d = DivergenceMonitor(sigma_max=1.0, duration=2)
    >>> d.update(2.0, [0.1]), d.update(2.0, [0.1])
    (False, True)
    """

    def __init__(self, sigma_max: float = 10.0, duration: int = 20, theta_max: float = 1e6):
        self.sigma_max = float(sigma_max)
        self.duration = int(duration)
        self.theta_max = float(theta_max)
        self._above = 0

    def reset(self) -> None:
        """Restart the timer (after re-initializing the identifier)."""
        self._above = 0

    def update(self, sigma_lms: float, theta) -> bool:
        """Add one decision tick; return True when divergence is declared.

        Parameters
        ----------
        sigma_lms : float
            Current sigma_LMS.
        theta : array_like
            Current identifier parameters.

        Returns
        -------
        bool
            Whether the identifier is diverging.
        """
        th = np.asarray(theta, dtype=float)
        if not np.all(np.isfinite(th)) or np.max(np.abs(th), initial=0.0) > self.theta_max:
            return True
        if not np.isfinite(sigma_lms) or sigma_lms > self.sigma_max:
            self._above += 1
        else:
            self._above = 0
        return self._above >= self.duration


def pole_zero_issues(model: ArmaModel, *, imag_tol: float = 1e-3, zero_max: float = 3.0,
                     check_zeros: bool = True) -> list[str]:
    """POLZER checks of a z-domain model before it is accepted (spec 02 section 8.4 item 4).

    Parameters
    ----------
    model : ArmaModel
        Identified model.
    imag_tol : float
        A pole with ``Re z < 0`` and ``|Im z| < imag_tol`` is a negative-real pole.
    zero_max : float
        Numerator zeros with ``|z| > zero_max`` are "far outside the unit circle".
    check_zeros : bool
        Also test the zeros of every numerator entry.

    Returns
    -------
    list of str
        Human-readable findings; empty when the model passes.

    Examples
    --------
    >>> pole_zero_issues(ArmaModel([-0.5], [1.0]))
    ['negative-real pole z = -0.5']
    """
    out = []
    for p in model.poles():
        if p.real < 0 and abs(p.imag) < imag_tol:
            out.append(f"negative-real pole z = {p.real:.4g}")
    if check_zeros and model.n_beta > 1:
        for l in range(model.r):
            for j in range(model.m):
                num = model.beta[:, l, j]
                nz = np.flatnonzero(np.abs(num) > 0)
                if nz.size == 0:
                    continue
                zeros = np.roots(num[nz[0]:])
                for z in zeros:
                    if abs(z) > zero_max:
                        out.append(f"zero |z| = {abs(z):.3g} in entry ({l + 1}, {j + 1})")
    return out


def classify_uncontrollable(Phi, Gamma, blocks, tol: float = 1e-4,
                            measure: str = "max_gamma") -> list[int]:
    """Indices of mode blocks whose control influence is below ``tol`` (section VI-C).

    Parameters
    ----------
    Phi : array_like, shape (n, n)
        Block-diagonal model dynamics.
    Gamma : array_like, shape (n, m)
        Input matrix.
    blocks : sequence of sequences of int
        0-based state indices per block.
    tol : float
        Threshold (the thesis's 1e-4 in normalized units).
    measure : {"max_gamma", "pbh"}
        The thesis's ``max |Gamma_i|`` or the coordinate-free PBH distance.

    Returns
    -------
    list of int
        Positions in ``blocks`` classified as uncontrollable (sensor noise candidates).

    Examples
    --------
    >>> classify_uncontrollable([[0.9, 0.0], [0.0, 0.5]], [[1.0], [1e-6]], [[0], [1]])
    [1]
    """
    if measure not in ("max_gamma", "pbh"):
        raise ValueError(f"measure: expected 'max_gamma' or 'pbh', got {measure!r}")
    res = mode_controllability(Phi, Gamma, blocks=blocks)
    return [i for i, mc in enumerate(res) if getattr(mc, measure) < tol]
