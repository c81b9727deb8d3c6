"""The suboptimal LQG compensator (seed fig. V-1, eqs 5.5, 5.29, 6.6, 6.7; spec 02 section 7.4).

Per sample k (spec 02 section 7.4 order; the ``+K`` sign of section 7.1)::

    u(k)    = -C xh(k) + F y_com(k)                                (6.7)
    xh(k+1) = Phi xh(k) + Gamma u(k) + K [ y(k) - H xh(k) ]        (6.6 with +K)

``xh(k)`` was formed from measurements up to k-1, so ``u(k)`` needs no computation delay.
:meth:`Compensator.step` does both; :meth:`Compensator.control` and
:meth:`Compensator.update` split them so that a caller can clip or add pulses to ``u`` and feed
the applied input to the estimator. The arithmetic of one sample is, in this order::

    u     = F @ y_com - C @ xh
    innov = y - H @ xh
    xh    = Phi @ xh + Gamma @ u + K @ innov

(plain matrix-vector products on float64 arrays, no fused or precombined matrices, so that a
compiled path can repeat it operation by operation).

Design (:func:`design_compensator`): K from :func:`~equivsys.design.kalman.kalman_gain` on the
full model; C from :func:`~equivsys.design.regulator.regulator_gain` and F from
:func:`~equivsys.design.setpoint.setpoint_gain`. Sensor-noise and disturbance modes (section
VI-C, spec 02 section 8.5, spec 03 section 4.4):

* ``noise_states`` (case c): C and F are computed on the reduced model without those states and
  padded with zeros; the estimator keeps them (it estimates and thereby subtracts the noise).
* ``disturbance_states`` (case b, the mode treated as part of the output): plant-part LQ gain
  ``C_p`` plus the exact disturbance-feedforward gain. With plant part ``x_p`` and autonomous
  disturbance ``x_d(k+1) = S x_d`` (``x_p(k+1) = Phi_p x_p + Phi_pd x_d + Gamma_p u``), the value
  function ``x_p' P x_p + 2 x_p' M x_d + ...`` gives the Stein (discrete Sylvester) equation
  ``M = Q_pd + (Phi_p - Gamma_p C_p)' (P Phi_pd + M S)`` and
  ``C_d = (Q_u + Gamma_p' P Gamma_p)^-1 Gamma_p' (P Phi_pd + M S)``; F from the plant part.

The states of both kinds must form autonomous blocks (no coupling from the regulated states into
them; noise states must not drive the other states either): the block form of spec 02 section
7.5. Their rows of Gamma are ignored by the regulator design (they are the uncontrollable part).
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike

from equivsys.design._validate import (
    as_indices,
    as_matrix,
    as_positive,
    as_vector,
    as_weight,
    system_matrices,
)
from equivsys.design.checks import DesignError, closed_loop_matrix
from equivsys.design.kalman import _kalman
from equivsys.design.regulator import _regulator, state_weight
from equivsys.design.setpoint import SETPOINT_METHODS, setpoint_gain

__all__ = ["Compensator", "design_compensator"]


def _readonly(a) -> np.ndarray:
    a = np.ascontiguousarray(a, dtype=float).copy()
    a.flags.writeable = False
    return a


def _block_check(Phi, rows, cols, what: str) -> None:
    if rows.size == 0 or cols.size == 0:
        return
    blk = Phi[np.ix_(rows, cols)]
    if np.max(np.abs(blk)) > 1e-10 * max(1.0, float(np.max(np.abs(Phi)))):
        raise ValueError(f"{what}: the model is not in block form (Phi couples these states)")


def _design_regulator(Phi, Gamma, H, rho, Q, Qu, noise, dist, setpoint):
    """C (m, n), F (m, r), S over the regulated states, solver, regulated indices."""
    n, m = Gamma.shape
    excl = np.union1d(noise, dist)
    if np.intersect1d(noise, dist).size:
        raise ValueError("noise_states, disturbance_states: a state cannot be in both")
    p = np.setdiff1d(np.arange(n), excl)
    if p.size == 0:
        raise ValueError("noise_states, disturbance_states: no regulated states are left")
    _block_check(Phi, excl, p, "noise_states/disturbance_states (plant into mode)")
    _block_check(Phi, p, noise, "noise_states (noise into plant)")
    _block_check(Phi, dist, noise, "noise_states (noise into disturbance)")
    Hc = H.copy()
    Hc[:, noise] = 0.0  # eq 5.11 modified: the cost output is the non-noise part
    Qx = state_weight(Hc, rho, Q)
    Pp, Gp, Hp = Phi[np.ix_(p, p)], Gamma[p], H[:, p]
    Qpp = None if Q is None else Qx[np.ix_(p, p)]
    Cp, Sp, solver = _regulator(Pp, Gp, Hp, rho, Qpp, Qu)
    C = np.zeros((m, n))
    C[:, p] = Cp
    if dist.size:
        R = np.eye(m) if Qu is None else as_weight(Qu, "Qu", m, definite=True)
        Sd = Phi[np.ix_(dist, dist)]
        Ppd = Phi[np.ix_(p, dist)]
        Acl = Pp - Gp @ Cp
        rhs = Qx[np.ix_(p, dist)] + Acl.T @ Sp @ Ppd
        # vec(A X B) = (B' kron A) vec(X), column-major vec
        lhs = np.eye(p.size * dist.size) - np.kron(Sd.T, Acl.T)
        if np.linalg.cond(lhs) > 1e12:
            raise DesignError(
                "disturbance_states: the Stein equation for the disturbance feedforward is "
                "singular (a disturbance eigenvalue times a regulator eigenvalue equals 1)"
            )
        Mx = np.linalg.solve(lhs, rhs.reshape(-1, order="F")).reshape(rhs.shape, order="F")
        C[:, dist] = np.linalg.solve(R + Gp.T @ Sp @ Gp, Gp.T @ (Sp @ Ppd + Mx @ Sd))
    F = setpoint_gain(Pp, Gp, Hp, Cp, method=setpoint)
    return C, F, Sp, solver, p


class Compensator:
    """Steady-state estimator + regulator + set-point feedforward (eqs 6.6/6.7, ``+K``).

    Normally built by :func:`design_compensator`.

    Parameters
    ----------
    Phi : array_like, shape (n, n)
        The compensator's discrete model dynamics.
    Gamma : array_like, shape (n, m)
        Model input matrix.
    H : array_like, shape (r, n)
        Model output matrix.
    K : array_like, shape (n, r)
        Predictor gain.
    C : array_like, shape (m, n)
        Regulator gain.
    F : array_like, shape (m, r)
        Feedforward gain.
    noise_states : sequence of int, optional
        0-based states classified as sensor noise (C is zero on them).
    disturbance_states : sequence of int, optional
        0-based states of a disturbance mode counteracted by feedforward.
    info : dict, optional
        Design record (weights, solvers, Riccati solutions); kept as :attr:`info`.

    Examples
    --------
    >>> comp = Compensator([[0.5]], [[1.0]], [[1.0]], [[0.2]], [[0.1]], [[0.6]])
    >>> comp.step(0.0, 1.0).tolist(), comp.xh.tolist()
    ([0.6], [0.6])
    """

    def __init__(
        self,
        Phi,
        Gamma,
        H,
        K,
        C,
        F,
        *,
        noise_states=None,
        disturbance_states=None,
        info: dict | None = None,
    ):
        Phi, Gamma, H = system_matrices(Phi, Gamma, H)
        n, m, r = Phi.shape[0], Gamma.shape[1], H.shape[0]
        self._Phi, self._Gamma, self._H = _readonly(Phi), _readonly(Gamma), _readonly(H)
        self._K = _readonly(as_matrix(K, "K", (n, r)))
        self._C = _readonly(as_matrix(C, "C", (m, n)))
        self._F = _readonly(as_matrix(F, "F", (m, r)))
        self.noise_states = tuple(int(i) for i in as_indices(noise_states, "noise_states", n))
        self.disturbance_states = tuple(
            int(i) for i in as_indices(disturbance_states, "disturbance_states", n)
        )
        if set(self.noise_states) & set(self.disturbance_states):
            raise ValueError("noise_states, disturbance_states: a state cannot be in both")
        excl = set(self.noise_states) | set(self.disturbance_states)
        self.regulated_states = tuple(i for i in range(n) if i not in excl)
        self.info = dict(info or {})
        self._xh = np.zeros(n)

    # -- matrices ----------------------------------------------------------------------------
    Phi = property(lambda self: self._Phi, doc="Model dynamics, (n, n), read-only.")
    Gamma = property(lambda self: self._Gamma, doc="Model input matrix, (n, m), read-only.")
    H = property(lambda self: self._H, doc="Model output matrix, (r, n), read-only.")
    K = property(lambda self: self._K, doc="Predictor gain, (n, r), read-only.")
    C = property(lambda self: self._C, doc="Regulator gain, (m, n), read-only.")
    F = property(lambda self: self._F, doc="Feedforward gain, (m, r), read-only.")
    n = property(lambda self: self._Phi.shape[0], doc="Number of model states.")
    m = property(lambda self: self._Gamma.shape[1], doc="Number of inputs.")
    r = property(lambda self: self._H.shape[0], doc="Number of outputs.")

    @property
    def xh(self) -> np.ndarray:
        """Current state estimate ``xh(k)``, shape (n,) (a copy)."""
        return self._xh.copy()

    @property
    def y_pred(self) -> np.ndarray:
        """The filter's prediction ``H xh(k)`` of the next measurement, shape (r,) (for sigma_I)."""
        return self._H @ self._xh

    # -- per-sample operation -----------------------------------------------------------------
    @staticmethod
    def _vec(value, size: int, name: str) -> np.ndarray:
        if isinstance(value, np.ndarray) and value.dtype == np.float64 and value.shape == (size,):
            if not np.isfinite(value).all():
                raise ValueError(f"{name}: entries must be finite (found NaN or inf)")
            return value
        return as_vector(value, name, size)

    def control(self, y_com: ArrayLike) -> np.ndarray:
        """Control law ``u(k) = -C xh(k) + F y_com(k)`` (eq 6.7); does not change the state.

        Parameters
        ----------
        y_com : array_like, shape (r,)
            Commanded output (a scalar when r = 1).

        Returns
        -------
        ndarray, shape (m,)
            The control ``u(k)``.

        Examples
        --------
        >>> comp = Compensator([[0.5]], [[1.0]], [[1.0]], [[0.2]], [[0.1]], [[0.6]])
        >>> comp.control(1.0).tolist()
        [0.6]
        """
        return self._F @ self._vec(y_com, self.r, "y_com") - self._C @ self._xh

    def update(self, y: ArrayLike, u: ArrayLike) -> None:
        """Estimator update ``xh(k+1) = Phi xh + Gamma u + K (y - H xh)`` (eq 6.6, +K).

        Parameters
        ----------
        y : array_like, shape (r,)
            Measured output ``y(k)`` (a scalar when r = 1).
        u : array_like, shape (m,)
            Input actually applied at sample k (after any clipping or added pulses).

        Examples
        --------
        >>> comp = Compensator([[0.5]], [[1.0]], [[1.0]], [[0.2]], [[0.1]], [[0.6]])
        >>> comp.update(1.0, 0.6)
        >>> comp.xh.tolist()
        [0.8]
        """
        y = self._vec(y, self.r, "y")
        u = self._vec(u, self.m, "u")
        innov = y - self._H @ self._xh
        self._xh = self._Phi @ self._xh + self._Gamma @ u + self._K @ innov

    def step(self, y: ArrayLike, y_com: ArrayLike) -> np.ndarray:
        """One sample: ``u = control(y_com)``, then ``update(y, u)``; returns ``u``.

        Parameters
        ----------
        y : array_like, shape (r,)
            Measured output ``y(k)``.
        y_com : array_like, shape (r,)
            Commanded output ``y_com(k)``.

        Returns
        -------
        ndarray, shape (m,)
            The control ``u(k)`` to hold over the next sample period.

        Examples
        --------
        >>> comp = Compensator([[0.5]], [[1.0]], [[1.0]], [[0.2]], [[0.1]], [[0.6]])
        >>> comp.step(0.0, 1.0).tolist(), comp.xh.tolist()
        ([0.6], [0.6])
        """
        u = self.control(y_com)
        self.update(y, u)
        return u

    def reset(self, xh0: ArrayLike | None = None) -> None:
        """Set the estimate to ``xh0`` (default zero, ``xh(0) = E[x(0)]`` of eq 5.6).

        Parameters
        ----------
        xh0 : array_like, shape (n,), optional
            New state estimate.

        Examples
        --------
        >>> comp = Compensator([[0.5]], [[1.0]], [[1.0]], [[0.2]], [[0.1]], [[0.6]])
        >>> comp.reset([2.0])
        >>> comp.xh.tolist()
        [2.0]
        """
        self._xh = np.zeros(self.n) if xh0 is None else as_vector(xh0, "xh0", self.n).copy()

    # -- analysis -----------------------------------------------------------------------------
    def regulator_poles(self) -> np.ndarray:
        """Regulator eigenvalues ``eig(Phi - Gamma C)`` (the closed-loop roots the thesis quotes).

        Returns
        -------
        ndarray, complex, shape (n,)
            Eigenvalues in the z plane.

        Examples
        --------
        >>> comp = Compensator([[0.5]], [[1.0]], [[1.0]], [[0.2]], [[0.1]], [[0.6]])
        >>> comp.regulator_poles().real.round(6).tolist()
        [0.4]
        """
        return np.linalg.eigvals(self._Phi - self._Gamma @ self._C).astype(complex)

    def estimator_poles(self) -> np.ndarray:
        """Estimator eigenvalues ``eig(Phi - K H)``.

        Returns
        -------
        ndarray, complex, shape (n,)
            Eigenvalues in the z plane.

        Examples
        --------
        >>> comp = Compensator([[0.5]], [[1.0]], [[1.0]], [[0.2]], [[0.1]], [[0.6]])
        >>> comp.estimator_poles().real.round(6).tolist()
        [0.3]
        """
        return np.linalg.eigvals(self._Phi - self._K @ self._H).astype(complex)

    def closed_loop_poles(self, plant=None) -> np.ndarray:
        """Eigenvalues of plant plus compensator, state ``[x; xh]`` (eqs 6.6/6.7).

        Parameters
        ----------
        plant : StateSpace or tuple, optional
            Discrete plant ``(Phi_p, Gamma_p, H_p)`` (a discrete ``StateSpace`` or a 3-tuple);
            default the compensator's own model, for which the result is the union of
            :meth:`regulator_poles` and :meth:`estimator_poles`.

        Returns
        -------
        ndarray, complex, shape (q + n,)
            Closed-loop eigenvalues.

        Examples
        --------
        >>> comp = Compensator([[0.5]], [[1.0]], [[1.0]], [[0.2]], [[0.1]], [[0.6]])
        >>> np.sort(comp.closed_loop_poles().real).round(6).tolist()
        [0.3, 0.4]
        """
        kw = {}
        if plant is not None:
            if hasattr(plant, "A") and hasattr(plant, "B") and hasattr(plant, "H"):
                if getattr(plant, "dt", 1.0) is None:
                    raise ValueError("plant: expected a discrete model (dt set)")
                plant = (plant.A, plant.B, plant.H)
            if len(plant) != 3:
                raise TypeError("plant: expected a StateSpace or (Phi, Gamma, H)")
            kw = dict(Phi_plant=plant[0], Gamma_plant=plant[1], H_plant=plant[2])
        M = closed_loop_matrix(self._Phi, self._Gamma, self._H, self._K, self._C, **kw)
        return np.linalg.eigvals(M).astype(complex)

    def is_stable(self, margin: float = 0.0) -> bool:
        """Design stability check (spec 02 section 7.4, implementation choice).

        Requires ``|eig(Phi - K H)| < 1 - margin`` and, on the regulated states (all except
        noise/disturbance states, which are autonomous and uncontrollable by construction),
        ``|eig(Phi_p - Gamma_p C_p)| < 1 - margin``.

        Parameters
        ----------
        margin : float
            Required distance inside the unit circle, ``0 <= margin < 1``.

        Returns
        -------
        bool
            True when the compensator may be brought on line.

        Examples
        --------
        >>> comp = Compensator([[0.5]], [[1.0]], [[1.0]], [[0.2]], [[0.1]], [[0.6]])
        >>> comp.is_stable()
        True
        """
        if not (np.isfinite(margin) and 0.0 <= margin < 1.0):
            raise ValueError(f"margin: expected 0 <= margin < 1, got {margin!r}")
        p = np.array(self.regulated_states)
        Acl = self._Phi[np.ix_(p, p)] - self._Gamma[p] @ self._C[:, p]
        rad = max(np.max(np.abs(self.estimator_poles())), np.max(np.abs(np.linalg.eigvals(Acl))))
        return bool(rad < 1.0 - margin)

    def with_regulator(
        self,
        rho_regulator: float,
        *,
        Q: ArrayLike | None = None,
        Qu: ArrayLike | float | None = None,
    ) -> Compensator:
        """ "Redesign regulator only" (figs V-3/V-4): new C and F, same model, K and estimate.

        Parameters
        ----------
        rho_regulator : float
            New output weight ``rho_C`` (> 0).
        Q : array_like, shape (n, n), optional
            State weight replacing ``rho H'H``.
        Qu : array_like or float, optional
            Input weight (default ``I``).

        Returns
        -------
        Compensator
            A new compensator; its estimate starts from this one's ``xh``.

        Examples
        --------
        >>> comp = design_compensator([[0.5]], [[1.0]], [[1.0]], 1.0, 1.0)
        >>> new = comp.with_regulator(100.0)
        >>> bool(new.C[0, 0] > comp.C[0, 0]), bool(np.all(new.K == comp.K))
        (True, True)
        """
        rho = as_positive(rho_regulator, "rho_regulator")
        setpoint = self.info.get("setpoint", "pinv")
        C, F, S, solver, _ = _design_regulator(
            np.array(self._Phi),
            np.array(self._Gamma),
            np.array(self._H),
            rho,
            Q,
            Qu,
            np.array(self.noise_states, dtype=int),
            np.array(self.disturbance_states, dtype=int),
            setpoint,
        )
        info = dict(self.info, rho_regulator=rho, Q=Q, Qu=Qu, S=S, regulator_solver=solver)
        new = Compensator(
            self._Phi,
            self._Gamma,
            self._H,
            self._K,
            C,
            F,
            noise_states=self.noise_states,
            disturbance_states=self.disturbance_states,
            info=info,
        )
        new._xh = self._xh.copy()
        return new

    def __repr__(self) -> str:
        return f"Compensator(n={self.n}, m={self.m}, r={self.r})"


def design_compensator(
    Phi: ArrayLike,
    Gamma: ArrayLike,
    H: ArrayLike,
    rho_filter: float,
    rho_regulator: float,
    *,
    Q: ArrayLike | None = None,
    Qu: ArrayLike | float | None = None,
    noise_states=None,
    disturbance_states=None,
    setpoint: str = "pinv",
) -> Compensator:
    """Design K, C and F for a discrete model (chapter V; spec 02 section 7).

    Parameters
    ----------
    Phi : array_like, shape (n, n)
        Discrete model dynamics.
    Gamma : array_like, shape (n, m)
        Discrete model input matrix.
    H : array_like, shape (r, n)
        Model output matrix.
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
    Dutch roll of section VI-C with ``rho = 2000``, ``rho_K = 1e3`` (spec 03 section 4.2):

    >>> from equivsys.models import StateSpace, discretize
    >>> d = discretize(StateSpace([[0.0, 1.0], [-1.0, -0.2]], [[0.0], [2.0]], [[2.0, 0.0]]), 0.05)
    >>> comp = design_compensator(d.A, d.B, d.H, 1e3, 2000.0)
    >>> np.round(comp.C.ravel(), 2).tolist(), round(float(comp.F[0, 0]), 2)
    ([55.84, 7.4], 28.17)
    """
    Phi, Gamma, H = system_matrices(Phi, Gamma, H)
    n = Phi.shape[0]
    rho_f = as_positive(rho_filter, "rho_filter")
    rho_c = as_positive(rho_regulator, "rho_regulator")
    if setpoint not in SETPOINT_METHODS:
        raise ValueError(f"setpoint: expected one of {SETPOINT_METHODS}, got {setpoint!r}")
    noise = as_indices(noise_states, "noise_states", n)
    dist = as_indices(disturbance_states, "disturbance_states", n)
    K, P, kf_solver = _kalman(Phi, H, rho_f, None, None)
    C, F, S, reg_solver, _ = _design_regulator(Phi, Gamma, H, rho_c, Q, Qu, noise, dist, setpoint)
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
