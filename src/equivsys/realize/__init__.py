"""Minimal MIMO state-space realization from shared-denominator transfer functions (chapter IV).

Implements thesis chapter IV (sections IV-A..IV-F, eqs 4.1-4.66). Entry point::

    realize(model, method="partitioned-linear" | "sdfp" | "partitioned-sdfp"
            | "partitioned-newton", **options) -> Realization

The model is an :class:`equivsys.ArmaModel` in the z domain (identified ARMA form) or the
s domain (the IV-F examples); the mapping to the polynomial-matrix form is ``a_i = -alpha_i``,
``M_k = B_k`` (eq 4.2 times z^n), ``L = 0`` (the numerator has degree n - 1). A model with a
direct term or a longer input delay is first written as ``D + M'(x)/d'(x)``
(:meth:`~equivsys.models.ArmaModel.proper_form`, order ``N = max(n, delay + n_beta - 1)``): the
strictly proper part is realized and ``L = D``. The realization
has ``A`` in observer canonical form (section IV-B), so ``x(k+1) = A x + B u, y = H x`` is directly
the discrete model (Phi = A, Gamma = B) in the z domain.

Modules: :mod:`.faddeeva` (eqs 4.41/4.42, cost 4.25), :mod:`.linear` (eqs 4.43-4.53),
:mod:`.dfp` (DFP and sine transform, eqs 4.26/4.27/4.40), :mod:`.nonlinear` (eqs 4.21-4.31),
:mod:`.newton` (eqs 4.32-4.40), :mod:`.examples` (IV-F, eqs 4.54-4.66).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np

from equivsys.models import ArmaModel, StateSpace
from equivsys.realize.faddeeva import (
    numerator_matrices,
    observer_canonical,
    resolvent_numerators,
)
from equivsys.realize.linear import partitioned_linear
from equivsys.realize.newton import partitioned_newton
from equivsys.realize.nonlinear import partitioned_sdfp, sdfp

__all__ = ["Realization", "realize", "METHODS"]

METHODS = ("partitioned-linear", "sdfp", "partitioned-sdfp", "partitioned-newton")

_OPTIONS = {
    "partitioned-linear": {"normalization", "cond_limit"},
    "sdfp": {"bounds", "start", "h0", "b0", "seed", "max_restarts", "max_calls", "accept",
             "ftol", "xtol", "scheme", "allow_unstable"},
    "partitioned-sdfp": {"partition", "bounds", "start", "h0", "b0", "seed", "max_restarts",
                         "max_calls", "accept", "ftol", "xtol", "scheme", "allow_unstable"},
    "partitioned-newton": {"bounds", "start", "h0", "seed", "hessian", "max_calls", "ftol",
                           "xtol", "gtol", "allow_unstable"},
}


@dataclass(frozen=True)
class Realization:
    """An order-n realization ``P(x) ~ H (xI - A)^-1 B + L`` of an :class:`ArmaModel`.

    Parameters
    ----------
    A : ndarray, shape (n, n)
        Observer canonical dynamics matrix (Phi in the z domain).
    B : ndarray, shape (n, m)
        Input matrix (Gamma in the z domain).
    H : ndarray, shape (r, n)
        Output matrix.
    L : ndarray, shape (r, m)
        Direct feed-through: the model's direct term ``D`` (zero for the thesis's structure,
        whose numerator has degree n - 1).
    residual : float
        Normalized cost J of eq 4.25 (the "residual" of Tables 4.1/4.2), dimensionless.
    function_calls : int
        Cost evaluations under the counting rule of ``docs/realization.md`` (1 for
        partitioned linear).
    method : str
        Algorithm used.
    fixed : str
        Normalization: ``"ones"`` (first row of H = 1, the thesis's), ``"first-state"``
        (first row of H = e_1', the fallback for an ill-conditioned T_H) or ``"dual"`` (first
        column of B = 1).
    cond : float
        Condition number of the square matrix of the linear step that was used (``T_H`` or its
        dual); for the iterative methods that of ``T_H`` with the fixed row of ones.
    M_fit : ndarray, shape (n, r, m)
        Numerator matrices of the realization, ``H C_k B``.
    iterations : int
        Iterations of the search (0 for partitioned linear).
    restarts : int
        Random restarts used (SDFP methods).
    converged : bool
        Whether the search stopped on a convergence test (always True for partitioned linear).
    message : str
        Stopping reason.
    domain : str
        ``"z"`` or ``"s"``, copied from the model.
    dt : float or None
        Sample period copied from the model.

    Examples
    --------
    >>> from equivsys.realize.examples import iv_f_exact
    >>> res = realize(iv_f_exact())
    >>> res.method, res.function_calls, res.fixed, res.residual < 1e-20
    ('partitioned-linear', 1, 'ones', True)
    """

    A: np.ndarray
    B: np.ndarray
    H: np.ndarray
    L: np.ndarray
    residual: float
    function_calls: int
    method: str
    fixed: str
    cond: float
    M_fit: np.ndarray
    iterations: int = 0
    restarts: int = 0
    converged: bool = True
    message: str = ""
    domain: str = "z"
    dt: float | None = None

    @property
    def n(self) -> int:
        """Order of the realization."""
        return self.A.shape[0]

    def to_state_space(self) -> StateSpace:
        """The realization as a :class:`equivsys.StateSpace` (discrete unless s domain).

        Returns
        -------
        StateSpace
            ``StateSpace(A, B, H, L, dt)`` with ``dt = None`` for an s-domain model and the
            model's ``dt`` (default 1) for a z-domain one.

        Examples
        --------
        >>> from equivsys.realize.examples import iv_f_exact
        >>> realize(iv_f_exact()).to_state_space().is_discrete
        False
        """
        dt = None if self.domain == "s" else (self.dt if self.dt is not None else 1.0)
        return StateSpace(self.A, self.B, self.H, self.L, dt=dt)

    def to_control(self) -> Any:
        """The realization as a python-control ``StateSpace`` (see :meth:`to_state_space`).

        Returns
        -------
        control.StateSpace
            ``(A, B, H, L)``, discrete with the model's ``dt`` (continuous for domain "s").

        Examples
        --------
        >>> from equivsys.realize.examples import iv_f_exact
        >>> realize(iv_f_exact()).to_control().nstates
        2
        """
        return self.to_state_space().to_control()

    def to_scipy(self) -> Any:
        """The realization as a ``scipy.signal.StateSpace`` (see :meth:`to_state_space`).

        Returns
        -------
        scipy.signal.StateSpace
            ``(A, B, H, L)``; ``lti`` for domain "s", ``dlti`` otherwise.

        Examples
        --------
        >>> from equivsys.realize.examples import iv_f_exact
        >>> realize(iv_f_exact()).to_scipy().dt is None
        True
        """
        return self.to_state_space().to_scipy()

    @classmethod
    def from_control(cls, sys: Any, method: str = "partitioned-linear",
                     **options: Any) -> Realization:
        """Realize a python-control or scipy system (chapter IV) in observer canonical form.

        Parameters
        ----------
        sys : control.TransferFunction, control.StateSpace, scipy.signal.lti/dlti
            The system, first written with one shared denominator
            (:meth:`ArmaModel.from_control`).
        method : str
            Realization algorithm (see :func:`realize`).
        **options
            Passed to :func:`realize`.

        Returns
        -------
        Realization
            Same transfer matrix, A in observer canonical form.

        Examples
        --------
        >>> import control
        >>> res = Realization.from_control(control.tf([1.0], [1.0, -1.5, 0.7], 0.1))
        >>> res.A.tolist(), res.dt
        ([[1.5, 1.0], [-0.7, 0.0]], 0.1)
        """
        return realize(ArmaModel.from_control(sys), method, **options)


def _cond_ones(a) -> float:
    C = resolvent_numerators(a)
    T_H = np.stack([np.ones(a.size) @ C[k] for k in range(a.size)])
    s = np.linalg.svd(T_H, compute_uv=False)
    return float(s[0] / s[-1]) if s[-1] > 0 else float("inf")


def realize(model: ArmaModel, method: str = "partitioned-linear", **options: Any) -> Realization:
    """Minimal order-n state-space realization of a shared-denominator MIMO model (chapter IV).

    Parameters
    ----------
    model : ArmaModel
        z-domain ARMA model (``a = -alpha``, ``M_k = B_k``, numerator padded to order n) or an
        s-domain model built with ``ArmaModel.from_polynomial(a, M, domain="s")``.
    method : {"partitioned-linear", "sdfp", "partitioned-sdfp", "partitioned-newton"}
        Algorithm: eqs 4.41-4.53 (no iteration, default), 4.21-4.27, 4.28-4.31 or 4.32-4.40.
    **options
        Passed to the algorithm: :func:`equivsys.realize.linear.partitioned_linear`
        (``normalization``, ``cond_limit``), :func:`equivsys.realize.nonlinear.sdfp`,
        :func:`equivsys.realize.nonlinear.partitioned_sdfp` or
        :func:`equivsys.realize.newton.partitioned_newton`. The iterative methods also accept
        ``allow_unstable`` (default False): the thesis states they converge only for stable
        systems, so an unstable model (poles outside the model domain's stability region, or on
        its boundary) raises ``ValueError`` unless this is True.

    Returns
    -------
    Realization
        ``A`` (n, n), ``B`` (n, m), ``H`` (r, n), ``L`` (r, m) and the diagnostics.

    Raises
    ------
    TypeError
        ``model`` is not an ArmaModel, or an option is unknown for the method.
    ValueError
        Unknown ``method``, bad option values, or an unstable model for an iterative method.

    Examples
    --------
    >>> import numpy as np
    >>> B1 = [[0.06, 0.07], [0.13, -0.015]]; B2 = [[-0.027, -0.0215], [-0.046, 0.093]]
    >>> res = realize(ArmaModel([1.2, -0.35], [B1, B2]))           # poles .5 and .7
    >>> res.A.tolist(), np.round(res.B, 12).tolist(), np.round(res.H, 12).tolist()
    ([[1.2, 1.0], [-0.35, 0.0]], [[0.1, 0.05], [-0.04, 0.02]], [[1.0, 1.0], [0.5, -2.0]])
    """
    if not isinstance(model, ArmaModel):
        raise TypeError(f"model: expected an ArmaModel, got {type(model).__name__}")
    if method not in METHODS:
        raise ValueError(f"method: expected one of {METHODS}, got {method!r}")
    unknown = set(options) - _OPTIONS[method]
    if unknown:
        raise TypeError(f"options: unknown for method {method!r}: {sorted(unknown)}; "
                        f"allowed: {sorted(_OPTIONS[method])}")
    alpha, M, D = model.proper_form()
    a = -alpha
    common: dict[str, Any] = dict(L=D, method=method, domain=model.domain, dt=model.dt)
    if method == "partitioned-linear":
        sol = partitioned_linear(a, M, **options)
        return Realization(A=sol.A, B=sol.B, H=sol.H, residual=sol.residual, function_calls=1,
                           fixed=sol.fixed, cond=sol.cond, M_fit=sol.M_fit,
                           message="direct solution", **common)
    if not options.pop("allow_unstable", False) and not model.is_stable():
        region = "inside the unit circle" if model.domain == "z" else "in the left half-plane"
        raise ValueError(f"model: method {method!r} needs a stable model (all poles {region}); "
                         f"poles are {np.round(model.poles(), 6).tolist()}. Use "
                         "'partitioned-linear' or pass allow_unstable=True")
    solvers: dict[str, Callable[..., Any]] = {"sdfp": sdfp, "partitioned-sdfp": partitioned_sdfp,
                                              "partitioned-newton": partitioned_newton}
    solver = solvers[method]
    sol = solver(a, M, **options)
    C = resolvent_numerators(a)
    return Realization(A=observer_canonical(a), B=sol.B, H=sol.H, residual=sol.residual,
                       function_calls=sol.function_calls, fixed=sol.fixed, cond=_cond_ones(a),
                       M_fit=numerator_matrices(sol.H, C, sol.B), iterations=sol.iterations,
                       restarts=sol.restarts, converged=sol.converged, message=sol.message,
                       **common)
