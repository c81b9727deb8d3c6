"""The suboptimal LQG compensator (thesis fig. V-1, eqs 5.5, 5.29, 6.6, 6.7).

Per sample k (eq 6.7, then eq 6.6 with the ``+K`` sign of eq 5.5; see docs/errata.md)::

    u(k)    = -C xh(k) + F y_com(k)                                (6.7)
    xh(k+1) = Phi xh(k) + Gamma u(k) + K [ y(k) - H xh(k) ]        (6.6 with +K)

``xh(k)`` was formed from measurements up to k-1, so ``u(k)`` needs no computation delay.
:meth:`Compensator.step` does both; :meth:`Compensator.control` and
:meth:`Compensator.update` split them so that a caller can clip or add pulses to ``u`` and feed
the applied input to the estimator. The arithmetic of one sample is, in this order::

    u     = F @ y_com - C @ xh
    innov = y - H @ xh
    xh    = Phi @ xh + Gamma @ u + K @ innov

(explicit left-to-right sums in :mod:`equivsys.design._arith`, no fused or precombined
matrices). The compensator's matrices and estimate live in :attr:`Compensator.compiled_state`;
the simulator's compiled loop drives it through :mod:`equivsys.protocol` with the same
formulas, so both paths agree to the last bit.

The design step that produces a compensator, :func:`~equivsys.design.synthesis.design_compensator`,
is in :mod:`equivsys.design.synthesis`.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np
from numpy.typing import ArrayLike

from equivsys import protocol, systems
from equivsys.design import _arith
from equivsys.design._arith import comp_advance, comp_control, mat_vec
from equivsys.design._validate import (
    as_indices,
    as_matrix,
    as_positive,
    as_vector,
    system_matrices,
)
from equivsys.design.partitioned import partitioned_regulator
from equivsys.design.stability import closed_loop_matrix
from equivsys.state import Reader, plain, register

__all__ = ["Compensator", "CompensatorState"]


class CompensatorState(NamedTuple):
    """The arrays of a :class:`Compensator` (its compiled state).

    Parameters
    ----------
    Phi, Gamma, H, K, C, F : ndarray
        The model and the gains (read-only).
    xh : ndarray, shape (n,)
        The estimate ``xh(k)``.
    innov : ndarray, shape (r,)
        Scratch: the innovation.
    xnew : ndarray, shape (n,)
        Scratch: the next estimate.

    Examples
    --------
    >>> comp = Compensator([[0.5]], [[1.0]], [[1.0]], [[0.2]], [[0.1]], [[0.6]])
    >>> comp.compiled_state.xh.tolist()
    [0.0]
    """

    Phi: np.ndarray
    Gamma: np.ndarray
    H: np.ndarray
    K: np.ndarray
    C: np.ndarray
    F: np.ndarray
    xh: np.ndarray
    innov: np.ndarray
    xnew: np.ndarray


def _cs_predict(state, y_model):
    Phi, Gamma, H, K, C, F, xh, innov, xnew = state
    mat_vec(H, xh, y_model)


def _cs_control(state, y, y_com, u):
    Phi, Gamma, H, K, C, F, xh, innov, xnew = state
    comp_control(F, C, xh, y_com, u)
    return 0


def _cs_applied(state, y, u_applied):
    Phi, Gamma, H, K, C, F, xh, innov, xnew = state
    comp_advance(Phi, Gamma, H, K, xh, y, u_applied, innov, xnew)


def _cs_prediction(state, out):
    return False


protocol.implement(CompensatorState, predict=_cs_predict, control=_cs_control,
                   applied=_cs_applied, prediction=_cs_prediction)


def _readonly(a) -> np.ndarray:
    a = np.ascontiguousarray(a, dtype=float).copy()
    a.flags.writeable = False
    return a


@register("compensator")
class Compensator:
    """Steady-state estimator + regulator + set-point feedforward (eqs 6.6/6.7, ``+K``).

    Normally built by :func:`~equivsys.design.synthesis.design_compensator`.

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
        self._cs = CompensatorState(self._Phi, self._Gamma, self._H, self._K, self._C,
                                    self._F, np.zeros(n), np.zeros(r), np.zeros(n))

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
        return self._cs.xh.copy()

    @property
    def y_pred(self) -> np.ndarray:
        """The filter's prediction ``H xh(k)`` of the next measurement, shape (r,) (for sigma_I)."""
        return _arith.predict(self._H, self._cs.xh)

    @property
    def compiled_state(self) -> CompensatorState:
        """The compensator's arrays, driven by the compiled loop (:mod:`equivsys.protocol`)."""
        return self._cs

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
        u = np.empty(self.m)
        _arith._control(self._F, self._C, self._cs.xh, self._vec(y_com, self.r, "y_com"), u)
        return u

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
        cs = self._cs
        _arith._advance(cs.Phi, cs.Gamma, cs.H, cs.K, cs.xh, y, u, cs.innov, cs.xnew)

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
        self._cs.xh[:] = 0.0 if xh0 is None else as_vector(xh0, "xh0", self.n)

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
            Discrete plant ``(Phi_p, Gamma_p, H_p)``: a discrete state space (equivsys,
            python-control or scipy; a feed-through ``L_p`` enters the innovation, as if the
            model's ``H`` were ``H + L_p C``) or a 3-tuple; default the compensator's own
            model, for which the result is the union of :meth:`regulator_poles` and
            :meth:`estimator_poles`.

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
        kw, H = {}, self._H
        if plant is not None:
            Pp, Gp, Hp, Lp = systems.plant_matrices(plant, "plant")
            kw = dict(Phi_plant=Pp, Gamma_plant=Gp, H_plant=Hp)
            if Lp.shape == (Hp.shape[0], self.m) and np.any(Lp != 0.0):
                H = self._H + Lp @ self._C  # y = H_p x + L_p u with u = -C xh (command 0)
        M = closed_loop_matrix(self._Phi, self._Gamma, H, self._K, self._C, **kw)
        return np.linalg.eigvals(M).astype(complex)

    def is_stable(self, margin: float = 0.0) -> bool:
        """Design stability check (chapter V does not say how it checks; an implementation choice).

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
        >>> from equivsys.design import design_compensator
        >>> comp = design_compensator([[0.5]], [[1.0]], [[1.0]], 1.0, 1.0)
        >>> new = comp.with_regulator(100.0)
        >>> bool(new.C[0, 0] > comp.C[0, 0]), bool(np.all(new.K == comp.K))
        (True, True)
        """
        rho = as_positive(rho_regulator, "rho_regulator")
        setpoint = self.info.get("setpoint", "pinv")
        C, F, S, solver, _ = partitioned_regulator(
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
        new.reset(self._cs.xh)
        return new

    # -- state files -------------------------------------------------------------------------
    def state_dict(self) -> dict:
        """Model, gains, estimate and design record (see :mod:`equivsys.state`).

        Returns
        -------
        dict
            Plain data; design-record entries that are not plain data are left out.

        Examples
        --------
        >>> comp = Compensator([[0.5]], [[1.0]], [[1.0]], [[0.2]], [[0.1]], [[0.6]])
        >>> sorted(comp.state_dict())[:3]
        ['C', 'F', 'Gamma']
        """
        return {"Phi": np.array(self._Phi), "Gamma": np.array(self._Gamma),
                "H": np.array(self._H), "K": np.array(self._K), "C": np.array(self._C),
                "F": np.array(self._F), "xh": self._cs.xh.copy(),
                "noise_states": list(self.noise_states),
                "disturbance_states": list(self.disturbance_states),
                "info": plain(self.info)}

    @classmethod
    def from_state_dict(cls, d) -> Compensator:
        """Rebuild from :meth:`state_dict`; every matrix checked for shape and finiteness.

        Parameters
        ----------
        d : dict
            The state dict.

        Returns
        -------
        Compensator
            The compensator, with its estimate.

        Examples
        --------
        >>> comp = Compensator([[0.5]], [[1.0]], [[1.0]], [[0.2]], [[0.1]], [[0.6]])
        >>> comp.reset([2.0])
        >>> Compensator.from_state_dict(comp.state_dict()).xh.tolist()
        [2.0]
        """
        r = Reader(d, "compensator")
        Phi = r.array("Phi", ndim=2)
        n = Phi.shape[0]
        if Phi.shape != (n, n) or n < 1:
            raise ValueError(f"Phi: expected a square matrix, got shape {Phi.shape}")
        Gamma = r.array("Gamma", (n, None))
        H = r.array("H", (None, n))
        m, rr = Gamma.shape[1], H.shape[0]
        comp = cls(Phi, Gamma, H, r.array("K", (n, rr)), r.array("C", (m, n)),
                   r.array("F", (m, rr)), noise_states=r.list("noise_states", n),
                   disturbance_states=r.list("disturbance_states", n),
                   info=r.raw("info") if isinstance(r.raw("info"), dict) else {})
        comp._cs.xh[:] = r.array("xh", (n,), finite=False)  # a diverging loop's estimate
        return comp

    # -- python-control and scipy (equivsys.systems) -----------------------------------------
    def to_control(self, dt: float | None = None):
        """The compensator as a python-control ``StateSpace`` from ``[y, y_com]`` to ``u``.

        Parameters
        ----------
        dt : float, optional
            Sample period in seconds (default unspecified, ``dt=True``).

        Returns
        -------
        control.StateSpace
            ``xh(k+1) = (Phi - Gamma C - K H) xh + [K, Gamma F][y; y_com]``,
            ``u = -C xh + [0, F][y; y_com]`` (eqs 6.6/6.7).

        Examples
        --------
        >>> comp = Compensator([[0.5]], [[1.0]], [[1.0]], [[0.2]], [[0.1]], [[0.6]])
        >>> comp.to_control(0.05).D.tolist()
        [[0.0, 0.6]]
        """
        return systems.compensator_state_space(self, dt, "control")

    def to_scipy(self, dt: float | None = None):
        """The compensator as a ``scipy.signal`` discrete ``StateSpace`` (see :meth:`to_control`).

        Parameters
        ----------
        dt : float, optional
            Sample period in seconds (default unspecified, ``dt=True``).

        Returns
        -------
        scipy.signal.StateSpace
            From ``[y, y_com]`` (2r inputs) to ``u`` (m outputs).

        Examples
        --------
        >>> comp = Compensator([[0.5]], [[1.0]], [[1.0]], [[0.2]], [[0.1]], [[0.6]])
        >>> comp.to_scipy(0.05).A.tolist()
        [[0.2]]
        """
        return systems.compensator_state_space(self, dt, "scipy")

    @classmethod
    def from_control(cls, sys, model) -> Compensator:
        """A compensator from its state space (as :meth:`to_control` writes it) and its model.

        Parameters
        ----------
        sys : control.StateSpace, scipy.signal.dlti or StateSpace
            From ``[y, y_com]`` to ``u``.
        model : StateSpace or tuple
            The compensator's discrete model (any kind of state space, or ``(Phi, Gamma,
            H)``): the state space alone only gives ``Phi - Gamma C - K H``.

        Returns
        -------
        Compensator
            ``K``, ``C`` and ``F`` read back, checked against the model.

        Examples
        --------
        >>> comp = Compensator([[0.5]], [[1.0]], [[1.0]], [[0.2]], [[0.1]], [[0.6]])
        >>> back = Compensator.from_control(comp.to_control(0.05), ([[0.5]], [[1.0]], [[1.0]]))
        >>> back.K.tolist(), back.C.tolist(), back.F.tolist()
        ([[0.2]], [[0.1]], [[0.6]])
        """
        return cls(*systems.compensator_from_state_space(sys, model))

    def __repr__(self) -> str:
        return f"Compensator(n={self.n}, m={self.m}, r={self.r})"
