"""Continuous LTI plants simulated through a zero-order hold (spec 01 section 9, spec 03 5.2).

* :func:`modal_plant` -- block-diagonal second-order modes (eqs 3.26-3.28; the FORM routine of
  table I-1), SISO or with per-mode input/output gain vectors.
* :func:`mass_spring_chain` and :func:`chain_modes` -- the three-mass spacecraft of section VI-B
  (spec 03 section 3.1) with modal damping, and its modal data for truncated models.
* :func:`from_control` -- a python-control ``StateSpace`` as an equivsys plant.
* :class:`Fault` and :class:`Plant` -- a plant whose matrices, actuator effectiveness and
  saturation change at scheduled times (at sample boundaries), integrated exactly through the
  hold (default) or by second-order Runge-Kutta (Heun) with substeps (the thesis's ACSL
  method, for fidelity checks), with process noise entering like the input.
* :func:`simulate_open_loop` -- exact-ZOH propagation of an input record.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.linalg

from equivsys.design import _arith as _arith_d
from equivsys.models import StateSpace, discretize
from equivsys.sim import _arith

__all__ = ["modal_plant", "mass_spring_chain", "chain_modes", "from_control", "Fault", "Plant",
           "simulate_open_loop"]


def modal_plant(modes) -> StateSpace:
    """Continuous plant from second-order modes (eqs 3.26-3.28).

    Each mode ``(omega, zeta, b, h)`` gives ``A_i = [[0, 1], [-omega^2, -2 zeta omega]]``,
    ``B_i = [0, b]`` and ``H_i = [h, 0]``; blocks are stacked diagonally. ``b`` and ``h`` may
    be numbers (one input, one output) or vectors of length m and r.

    Parameters
    ----------
    modes : sequence of mapping
        Each with keys ``omega`` (rad/s; 0 for a rigid body), ``zeta``, ``b``, ``h``.

    Returns
    -------
    StateSpace
        Continuous, order ``2 * len(modes)``.

    Examples
    --------
    >>> modal_plant([{"omega": 1.0, "zeta": 0.1, "b": 1.0, "h": 1.0}]).A.tolist()
    [[0.0, 1.0], [-1.0, -0.2]]
    """
    modes = list(modes)
    if not modes:
        raise ValueError("modes: expected at least one mode")
    b0 = np.atleast_1d(np.asarray(modes[0]["b"], dtype=float))
    h0 = np.atleast_1d(np.asarray(modes[0]["h"], dtype=float))
    m, r = b0.size, h0.size
    n = 2 * len(modes)
    A = np.zeros((n, n))
    B = np.zeros((n, m))
    H = np.zeros((r, n))
    for q, md in enumerate(modes):
        w, z = float(md["omega"]), float(md["zeta"])
        b = np.atleast_1d(np.asarray(md["b"], dtype=float))
        h = np.atleast_1d(np.asarray(md["h"], dtype=float))
        if b.size != m or h.size != r:
            raise ValueError(f"modes[{q}]: b and h must have sizes {m} and {r} like mode 0")
        i = 2 * q
        A[i, i + 1] = 1.0
        A[i + 1, i] = -w * w
        A[i + 1, i + 1] = -2.0 * z * w
        B[i + 1] = b
        H[:, i] = h
    return StateSpace(A, B, H)


def _chain_matrices(masses, springs):
    masses = np.asarray(masses, dtype=float)
    springs = np.asarray(springs, dtype=float)
    nm = masses.size
    if springs.size != nm - 1 or np.any(masses <= 0) or np.any(springs <= 0):
        raise ValueError("masses, springs: expected N > 0 masses and N - 1 > 0 springs")
    K = np.zeros((nm, nm))
    for i, k in enumerate(springs):
        K[i, i] += k
        K[i + 1, i + 1] += k
        K[i, i + 1] -= k
        K[i + 1, i] -= k
    return np.diag(masses), K


def chain_modes(masses, springs, zeta: float, actuators, sensors):
    """Modal data of a free mass-spring chain (spec 03 section 3.1).

    Mass-normalized mode shapes ``V`` (``V' M V = I``) of ``M x'' + K x = M E u`` where input
    j is an acceleration of mass ``actuators[j]`` and output l the position of mass
    ``sensors[l]`` (1-based). Mode i has input gains ``b_i = V[:, i]' M E`` and output gains
    ``h_i = V[sensors, i]``; flexible modes get modal damping ``zeta``, the rigid body none.

    Parameters
    ----------
    masses : sequence of float
        Masses (units of m1).
    springs : sequence of float
        Spring constants between neighbours.
    zeta : float
        Modal damping ratio of every flexible mode.
    actuators : sequence of int
        1-based masses driven by the inputs (as accelerations).
    sensors : sequence of int
        1-based masses whose positions are measured.

    Returns
    -------
    list of dict
        One ``{"omega", "zeta", "b", "h"}`` per mode, ascending frequency (for
        :func:`modal_plant`).

    Examples
    --------
    >>> md = chain_modes([1, .716, 2.817], [2.0686, 1.3659], .005, [2], [2])
    >>> [round(d["omega"], 3) for d in md]
    [0.0, 1.0, 2.52]
    """
    M, K = _chain_matrices(masses, springs)
    w2, V = scipy.linalg.eigh(K, M)
    w2 = np.clip(w2, 0.0, None)
    E = np.zeros((M.shape[0], len(actuators)))
    for j, a in enumerate(actuators):
        E[a - 1, j] = 1.0
    out = []
    for i in range(V.shape[1]):
        v = V[:, i]
        if abs(v[0]) > 0 and v[0] < 0:
            v = -v  # sign convention: first mass positive
        w = float(np.sqrt(w2[i])) if w2[i] > 1e-12 else 0.0
        out.append({"omega": w, "zeta": 0.0 if w == 0.0 else float(zeta),
                    "b": (v @ M @ E).tolist(), "h": [float(v[s - 1]) for s in sensors]})
    return out


def mass_spring_chain(masses, springs, zeta: float, actuators, sensors) -> StateSpace:
    """Physical state-space model of the spacecraft chain, ``x = [x1, v1, x2, v2, ...]``.

    Modal damping ``D = M V diag(2 zeta omega_i) V' M`` (none on the rigid body) enters the
    velocity rows as ``-M^-1 D`` (spec 03 section 3.1).

    Parameters
    ----------
    masses : sequence of float
        Masses.
    springs : sequence of float
        Spring constants.
    zeta : float
        Modal damping of the flexible modes.
    actuators : sequence of int
        1-based masses driven by the inputs (accelerations).
    sensors : sequence of int
        1-based masses whose positions are measured.

    Returns
    -------
    StateSpace
        Continuous, order ``2 * len(masses)``.

    Examples
    --------
    >>> ss = mass_spring_chain([1, .716, 2.817], [2.0686, 1.3659], .005, [2], [2])
    >>> sorted(round(float(abs(p.imag)), 3) for p in ss.poles())[::2]
    [0.0, 1.0, 2.52]
    """
    M, K = _chain_matrices(masses, springs)
    w2, V = scipy.linalg.eigh(K, M)
    w = np.sqrt(np.clip(w2, 0.0, None))
    c = np.where(w > 1e-6, 2.0 * zeta * w, 0.0)
    D = M @ V @ np.diag(c) @ V.T @ M
    nm = M.shape[0]
    Minv = np.diag(1.0 / np.diag(M))
    A = np.zeros((2 * nm, 2 * nm))
    for i in range(nm):
        A[2 * i, 2 * i + 1] = 1.0
    A[1::2, 0::2] = -Minv @ K
    A[1::2, 1::2] = -Minv @ D
    B = np.zeros((2 * nm, len(actuators)))
    for j, a in enumerate(actuators):
        B[2 * (a - 1) + 1, j] = 1.0
    H = np.zeros((len(sensors), 2 * nm))
    for i, s in enumerate(sensors):
        H[i, 2 * (s - 1)] = 1.0
    return StateSpace(A, B, H)


def from_control(sys) -> StateSpace:
    """A python-control ``StateSpace`` (continuous, no feed-through) as an equivsys model.

    Parameters
    ----------
    sys : control.StateSpace
        Continuous system.

    Returns
    -------
    StateSpace
        The same (A, B, C -> H, D -> L) matrices.

    Examples
    --------
    >>> import control  # doctest: +SKIP
    >>> from_control(control.ss([[-1.0]], [[1.0]], [[1.0]], [[0.0]])).A.tolist()  # doctest: +SKIP
    [[-1.0]]
    """
    for attr in ("A", "B", "C", "D"):
        if not hasattr(sys, attr):
            raise TypeError(f"sys: expected a python-control StateSpace, got {type(sys).__name__}")
    dt = getattr(sys, "dt", 0)
    if dt not in (0, None):
        raise ValueError(f"sys: expected a continuous system, got dt = {dt}")
    return StateSpace(np.asarray(sys.A), np.asarray(sys.B), np.asarray(sys.C), np.asarray(sys.D))


@dataclass(frozen=True)
class Fault:
    """A change of the plant at time ``t`` (taken at the first sample boundary >= t).

    Parameters
    ----------
    t : float
        Time, s.
    A : array_like, optional
        New dynamics matrix (a plant parameter change).
    B : array_like, optional
        New input matrix.
    B_scale : float or array_like of shape (m,), optional
        Actuator effectiveness: the columns of the current B are multiplied by it (VI-A: .5).
    u_min, u_max : float or array_like of shape (m,), optional
        Actuator saturation limits from then on.
    """

    t: float
    A: np.ndarray | None = None
    B: np.ndarray | None = None
    B_scale: float | np.ndarray | None = None
    u_min: float | np.ndarray | None = None
    u_max: float | np.ndarray | None = None


class Plant:
    """A continuous LTI plant advanced one sample at a time through a zero-order hold.

    Parameters
    ----------
    ss : StateSpace
        Continuous plant (A, B, H).
    dt : float
        Sample period, s.
    x0 : array_like of shape (n,), optional
        Initial state (default zero).
    method : {"zoh", "rk2"}
        Exact discretization of the current matrices (default) or Heun's second-order
        Runge-Kutta with ``substeps`` steps per sample.
    substeps : int
        RK2 steps per sample.
    faults : sequence of Fault
        Scheduled changes.
    u_min, u_max : float or array_like of shape (m,), optional
        Initial saturation limits (default none).
    process_noise_std : float or array_like of shape (m,)
        Standard deviation of white noise added to the held input (spec 01 section 9).
    rng : numpy.random.Generator, optional
        Source of the process noise (required when ``process_noise_std`` > 0).

    Examples
    --------
    >>> p = Plant(StateSpace([[-0.5]], [[2.0]], [[1.0]]), 0.2)
    >>> _ = p.step([1.0]); round(float(p.output()[0]), 4)
    0.3807
    """

    def __init__(self, ss: StateSpace, dt: float, *, x0=None, method: str = "zoh",
                 substeps: int = 1, faults=(), u_min=None, u_max=None, process_noise_std=0.0,
                 rng: np.random.Generator | None = None):
        if not isinstance(ss, StateSpace) or ss.is_discrete:
            raise TypeError("ss: expected a continuous StateSpace")
        if method not in ("zoh", "rk2"):
            raise ValueError(f"method: expected 'zoh' or 'rk2', got {method!r}")
        if int(substeps) < 1:
            raise ValueError(f"substeps: expected an integer >= 1, got {substeps!r}")
        if not (np.isfinite(dt) and dt > 0):
            raise ValueError(f"dt: expected a positive sample period, got {dt!r}")
        self.dt = float(dt)
        self.method = method
        self.substeps = int(substeps)
        self._A = np.array(ss.A)
        self._B = np.array(ss.B)
        self.H = np.array(ss.H)
        self.n, self.m, self.r = ss.n, ss.m, ss.r
        self.x = np.zeros(self.n) if x0 is None else np.array(x0, dtype=float).reshape(self.n)
        self.k = 0
        self._faults = sorted(faults, key=lambda f: f.t)
        self._next_fault = 0
        self.u_min = None if u_min is None else np.broadcast_to(u_min, (self.m,)).astype(float)
        self.u_max = None if u_max is None else np.broadcast_to(u_max, (self.m,)).astype(float)
        self._noise = np.broadcast_to(np.asarray(process_noise_std, float), (self.m,)).copy()
        if np.any(self._noise > 0) and rng is None:
            raise ValueError("rng: a Generator is needed when process_noise_std > 0")
        self._rng = rng
        self._discrete = None
        self.events: list[dict] = []

    @property
    def t(self) -> float:
        """Current time ``k dt``, s."""
        return self.k * self.dt

    @property
    def A(self) -> np.ndarray:
        """Current dynamics matrix (n, n)."""
        return self._A.copy()

    @property
    def B(self) -> np.ndarray:
        """Current input matrix (n, m)."""
        return self._B.copy()

    def output(self) -> np.ndarray:
        """Plant output ``y(k) = H x(k)``, shape (r,)."""
        return _arith_d.predict(self.H, self.x)

    def saturate(self, u) -> np.ndarray:
        """The input the actuator actually delivers (clipped to the current limits).

        Parameters
        ----------
        u : array_like, shape (m,)
            Commanded input.

        Returns
        -------
        ndarray, shape (m,)
            Applied input.
        """
        u = np.asarray(u, dtype=float).reshape(self.m)
        if self.u_min is not None:
            u = np.maximum(u, self.u_min)
        if self.u_max is not None:
            u = np.minimum(u, self.u_max)
        return u

    def _apply_faults(self) -> None:
        while self._next_fault < len(self._faults):
            f = self._faults[self._next_fault]
            if f.t > self.t + 1e-9 * self.dt:
                break
            if f.A is not None:
                self._A = np.array(f.A, dtype=float).reshape(self.n, self.n)
            if f.B is not None:
                self._B = np.array(f.B, dtype=float).reshape(self.n, self.m)
            if f.B_scale is not None:
                self._B = self._B * np.broadcast_to(np.asarray(f.B_scale, float), (self.m,))
            if f.u_min is not None:
                self.u_min = np.broadcast_to(f.u_min, (self.m,)).astype(float)
            if f.u_max is not None:
                self.u_max = np.broadcast_to(f.u_max, (self.m,)).astype(float)
            self._discrete = None
            self.events.append({"t": self.t, "k": self.k, "kind": "fault"})
            self._next_fault += 1

    def step(self, u) -> np.ndarray:
        """Hold ``u`` over one sample and advance the state to ``t + dt``.

        Faults scheduled at or before the current time take effect first.

        Parameters
        ----------
        u : array_like, shape (m,)
            Commanded input.

        Returns
        -------
        ndarray, shape (m,)
            The input applied (after saturation, before process noise).
        """
        self._apply_faults()
        ua = self.saturate(u)
        drive = ua
        if np.any(self._noise > 0):
            drive = ua + self._noise * self._rng.standard_normal(self.m)
        if self.method == "zoh":
            if self._discrete is None:
                d = discretize(StateSpace(self._A, self._B, self.H), self.dt)
                self._discrete = (np.array(d.A), np.array(d.B))
            Phi, Gam = self._discrete
            self.x = _arith.zoh(Phi, Gam, self.x, drive)
        else:
            self.x = _arith.rk2(self._A, self._B, self.x, drive, self.dt / self.substeps,
                                self.substeps)
        self.k += 1
        return ua


def simulate_open_loop(plant: StateSpace, dt: float, U, W=None, x0=None):
    """Open-loop exact-ZOH simulation of a continuous plant.

    Parameters
    ----------
    plant : StateSpace
        Continuous plant (A, B, H), no feed-through.
    dt : float
        Sample period in seconds.
    U : array_like, shape (N, m)
        Inputs held over each sample (1-d for m = 1).
    W : array_like, shape (N, m), optional
        Process noise entering like the input (held over the sample).
    x0 : array_like, shape (n,), optional
        Initial state (default zero).

    Returns
    -------
    Y : ndarray, shape (N, r)
        Outputs ``y(k) = H x(k)`` at the sample instants.
    X : ndarray, shape (N, n)
        States at the sample instants.

    Examples
    --------
    >>> import numpy as np
    >>> Y, X = simulate_open_loop(StateSpace([[-0.5]], [[2.0]], [[1.0]]), 0.2, np.ones(3))
    >>> np.round(Y.ravel(), 4).tolist()
    [0.0, 0.3807, 0.7251]
    """
    d = discretize(plant, dt)
    U = np.asarray(U, dtype=float)
    if U.ndim == 1:
        U = U[:, None]
    if U.ndim != 2 or U.shape[1] != plant.m:
        raise ValueError(f"U: expected shape (N, {plant.m}), got {U.shape}")
    drive = U if W is None else U + np.asarray(W, dtype=float).reshape(U.shape)
    N = U.shape[0]
    X = np.empty((N, plant.n))
    x = np.zeros(plant.n) if x0 is None else np.asarray(x0, dtype=float).reshape(plant.n)
    Phi, Gam = d.A, d.B
    for k in range(N):
        X[k] = x
        x = Phi @ x + Gam @ drive[k]
    return X @ plant.H.T, X
