"""Continuous LTI plants simulated through a zero-order hold (Appendix I).

* :class:`Fault` and :class:`Plant` -- a plant whose matrices, actuator effectiveness and
  saturation change at scheduled times (at sample boundaries), integrated exactly through the
  hold (default) or by second-order Runge-Kutta (Heun) with substeps (the thesis's ACSL
  method, for fidelity checks), with process noise entering like the input.
* :func:`simulate_open_loop` -- exact-ZOH propagation of an input record.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any, NamedTuple

import numba as nb
import numpy as np
from numpy.typing import ArrayLike

from equivsys import systems
from equivsys._codegen import fixed_size, formula
from equivsys.design._arith import mat_vec
from equivsys.models import StateSpace, discretize
from equivsys.sim._arith import clip, rk2_step, zoh_step
from equivsys.state import Reader, register

__all__ = ["Fault", "Plant", "PlantState", "plant_output", "plant_saturate", "plant_advance",
           "generator_state", "generator_from", "simulate_open_loop"]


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


class PlantState(NamedTuple):
    """The arrays of a :class:`Plant` (its compiled state).

    Parameters
    ----------
    x : ndarray, shape (n,)
        The state ``x(t_k)``.
    P1 : ndarray, shape (n, n)
        ZOH transition matrix of the current (A, B) (RK2: ``A``).
    P2 : ndarray, shape (n, m)
        ZOH input matrix (RK2: ``B``).
    H : ndarray, shape (r, n)
        Output matrix.
    lo, hi : ndarray, shape (m,)
        Saturation limits (used where ``flags`` say so).
    noise : ndarray, shape (m,)
        Standard deviation of the process noise added to the held input.
    flags : ndarray of int64, shape (5,)
        ``[has_lo, has_hi, rk2, substeps, has_noise]``.
    h : ndarray, shape (1,)
        RK2 step ``dt / substeps``.
    scratch : ndarray, shape (5, n)
        ``xnew`` and the RK2 stages.

    Examples
    --------
    >>> Plant(StateSpace([[-0.5]], [[2.0]], [[1.0]]), 0.2).compiled_state.x.tolist()
    [0.0]
    """

    x: np.ndarray
    P1: np.ndarray
    P2: np.ndarray
    H: np.ndarray
    lo: np.ndarray
    hi: np.ndarray
    noise: np.ndarray
    flags: np.ndarray
    h: np.ndarray
    scratch: np.ndarray




fixed_size(PlantState, "flags", "h")
@formula
@nb.njit(cache=True, nogil=True, inline="always")
def plant_output(ps, yp):
    """``yp = H x`` (the plant output at the sample instant)."""
    x, P1, P2, H, lo, hi, noise, flags, h, scratch = ps
    mat_vec(H, x, yp)


@formula
@nb.njit(cache=True, nogil=True, inline="always")
def plant_saturate(ps, u, ua):
    """``ua`` = the input the actuator delivers (clipped to the current limits)."""
    x, P1, P2, H, lo, hi, noise, flags, h, scratch = ps
    has_lo = flags[0] != 0
    has_hi = flags[1] != 0
    for j in range(u.shape[0]):
        ua[j] = clip(u[j], lo[j], hi[j], has_lo, has_hi)


@formula
@nb.njit(cache=True, nogil=True, inline="always")
def plant_advance(ps, ua, Z, i, drive):
    """Hold the applied input ``ua`` (+ process noise ``noise * Z[i]``, the row of this
    sample's unit draws; ``Z`` is not read without process noise) over one sample."""
    x, P1, P2, H, lo, hi, noise, flags, h, scratch = ps
    m = ua.shape[0]
    has_lo = flags[0] != 0
    has_hi = flags[1] != 0
    for j in range(m):  # saturation is idempotent: the plant clips what it is given
        drive[j] = clip(ua[j], lo[j], hi[j], has_lo, has_hi)
    if flags[4] != 0:
        for j in range(m):
            drive[j] = drive[j] + noise[j] * Z[i, j]
    if flags[2] != 0:
        rk2_step(P1, P2, x, drive, h[0], flags[3], scratch[1], scratch[2], scratch[3],
                 scratch[4])
    else:
        zoh_step(P1, P2, x, drive, scratch[0])


@nb.njit(cache=True, nogil=True)
def _advance(ps, ua, Z, i, drive):
    plant_advance(ps, ua, Z, i, drive)


@nb.njit(cache=True, nogil=True)
def _output(ps, yp):
    plant_output(ps, yp)


@register("plant")
class Plant:
    """A continuous LTI plant advanced one sample at a time through a zero-order hold.

    Parameters
    ----------
    ss : StateSpace
        Continuous plant (A, B, H); a continuous python-control or scipy state space is
        accepted too. The feed-through must be zero: with ``y(k) = H x(k) + L u(k)`` the
        sampled-data loop, where u(k) is computed from y(k), would be an algebraic loop.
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
        Standard deviation of white noise added to the held input (section III-B).
    rng : numpy.random.Generator, optional
        Source of the process noise (required when ``process_noise_std`` > 0).

    Examples
    --------
    >>> p = Plant(StateSpace([[-0.5]], [[2.0]], [[1.0]]), 0.2)
    >>> _ = p.step([1.0]); round(float(p.output()[0]), 4)
    0.3807
    """

    def __init__(self, ss: StateSpace, dt: float, *, x0: ArrayLike | None = None,
                 method: str = "zoh", substeps: int = 1, faults: Sequence[Fault] = (),
                 u_min: ArrayLike | None = None, u_max: ArrayLike | None = None,
                 process_noise_std: ArrayLike = 0.0,
                 rng: np.random.Generator | None = None) -> None:
        if not isinstance(ss, StateSpace):
            ss = systems.as_state_space(ss, "ss", discrete=False)
        if ss.is_discrete:
            raise TypeError("ss: expected a continuous StateSpace")
        if np.any(ss.L != 0.0):
            raise ValueError("ss: the closed-loop Plant cannot carry a feed-through (L != 0): "
                             "y(k) would depend on the u(k) computed from it (an algebraic "
                             "loop); use simulate_open_loop for open-loop runs")
        if method not in ("zoh", "rk2"):
            raise ValueError(f"method: expected 'zoh' or 'rk2', got {method!r}")
        if int(substeps) < 1:
            raise ValueError(f"substeps: expected an integer >= 1, got {substeps!r}")
        if not (np.isfinite(dt) and dt > 0):
            raise ValueError(f"dt: expected a positive sample period, got {dt!r}")
        self.dt = float(dt)
        self.method = method
        self.substeps = int(substeps)
        self._A = np.array(ss.A, dtype=float)
        self._B = np.array(ss.B, dtype=float)
        self.H = np.array(ss.H, dtype=float)
        self.n, self.m, self.r = ss.n, ss.m, ss.r
        x = np.zeros(self.n) if x0 is None else np.array(x0, dtype=float).reshape(self.n)
        self.k = 0
        self._faults = sorted(faults, key=lambda f: f.t)
        self._next_fault = 0
        noise = np.broadcast_to(np.asarray(process_noise_std, float), (self.m,)).copy()
        if np.any(noise > 0) and rng is None:
            raise ValueError("rng: a Generator is needed when process_noise_std > 0")
        self._rng = rng
        self._st = PlantState(x, np.zeros((self.n, self.n)), np.zeros((self.n, self.m)),
                              self.H, np.zeros(self.m), np.zeros(self.m), noise,
                              np.array([0, 0, int(method == "rk2"), self.substeps,
                                        int(np.any(noise > 0))], dtype=np.int64),
                              np.array([self.dt / self.substeps]), np.zeros((5, self.n)))
        self._set_limits(u_min, u_max)
        self._set_matrices()
        self._drive = np.zeros(self.m)
        self.events: list[dict] = []

    def _set_limits(self, u_min, u_max) -> None:
        st = self._st
        for i, v, dst in ((0, u_min, st.lo), (1, u_max, st.hi)):
            if v is None:
                st.flags[i] = 0
            else:
                dst[:] = np.broadcast_to(np.asarray(v, float), (self.m,))
                st.flags[i] = 1

    def _set_matrices(self) -> None:
        st = self._st
        if self.method == "zoh":
            d = discretize(StateSpace(self._A, self._B, self.H), self.dt)
            st.P1[...] = d.A
            st.P2[...] = d.B
        else:
            st.P1[...] = self._A
            st.P2[...] = self._B

    @property
    def compiled_state(self) -> PlantState:
        """The plant's arrays (shared, not copies), for compiled code."""
        return self._st

    @property
    def x(self) -> np.ndarray:
        """The state ``x(t_k)`` (the array itself: assigning to it sets the state)."""
        return self._st.x

    @x.setter
    def x(self, value: ArrayLike) -> None:
        self._st.x[:] = np.asarray(value, dtype=float).reshape(self.n)

    @property
    def u_min(self) -> np.ndarray | None:
        """Lower saturation limits (None when unlimited)."""
        return self._st.lo.copy() if self._st.flags[0] else None

    @property
    def u_max(self) -> np.ndarray | None:
        """Upper saturation limits (None when unlimited)."""
        return self._st.hi.copy() if self._st.flags[1] else None

    @property
    def process_noise_std(self) -> np.ndarray:
        """Standard deviation of the process noise, shape (m,) (a copy)."""
        return self._st.noise.copy()

    @property
    def rng(self) -> np.random.Generator | None:
        """The process-noise generator (None without process noise)."""
        return self._rng

    def _noise_rng(self) -> np.random.Generator:
        """The generator of the process noise (``__init__`` requires one when there is noise)."""
        if self._rng is None:
            raise ValueError("rng: a Generator is needed when process_noise_std > 0")
        return self._rng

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
        out = np.empty(self.r)
        _output(self._st, out)
        return out

    def saturate(self, u: ArrayLike) -> np.ndarray:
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
        ua = np.asarray(u, dtype=float).reshape(self.m)
        st = self._st
        if st.flags[0]:
            ua = np.maximum(ua, st.lo)
        if st.flags[1]:
            ua = np.minimum(ua, st.hi)
        return ua

    def next_fault_sample(self) -> int:
        """First sample index ``k >= self.k`` whose step applies a scheduled fault.

        Returns
        -------
        int
            The index (a very large number when no fault is left).
        """
        if self._next_fault >= len(self._faults):
            return 1 << 62
        f = self._faults[self._next_fault]
        dt = self.dt
        k = max(self.k, int(math.floor(f.t / dt)) - 1)
        while not (f.t <= k * dt + 1e-9 * dt):
            k += 1
        return k

    def _apply_faults(self) -> None:
        changed = False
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
                self._set_limits(f.u_min, self.u_max)
            if f.u_max is not None:
                self._set_limits(self.u_min, f.u_max)
            changed = True
            self.events.append({"t": self.t, "k": self.k, "kind": "fault"})
            self._next_fault += 1
        if changed:
            self._set_matrices()

    def noise_block(self, n: int) -> tuple[Any, np.ndarray]:
        """Draw the process noise of the next ``n`` samples in advance (compiled loop).

        Parameters
        ----------
        n : int
            Samples.

        Returns
        -------
        token : object
            Give it to :meth:`consumed` with the number of samples actually run.
        Z : ndarray, shape (n, m)
            Standard normal draws (zeros without process noise).
        """
        if not self._st.flags[4] or n == 0:
            return None, np.zeros((max(n, 1), self.m))
        rng = self._noise_rng()
        state = rng.bit_generator.state
        return state, rng.standard_normal((n, self.m))

    def consumed(self, token: Any, used: int) -> None:
        """Rewind the generator to just after the ``used`` samples of a :meth:`noise_block`.

        Parameters
        ----------
        token : object
            From :meth:`noise_block`.
        used : int
            Samples whose draws were used.
        """
        _rewind(self._rng, token, used, self.m)

    def step(self, u: ArrayLike) -> np.ndarray:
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
        st = self._st
        z = self._noise_rng().standard_normal(self.m) if st.flags[4] else self._drive
        _advance(st, np.ascontiguousarray(ua), z.reshape(1, self.m), 0, self._drive)
        self.k += 1
        return ua

    # -- state files -------------------------------------------------------------------------
    def state_dict(self) -> dict:
        """Configuration and state, faults and the noise generator (see :mod:`equivsys.state`).

        Returns
        -------
        dict
            Plain data.
        """
        return {"A0": self._A.copy(), "B0": self._B.copy(), "H": self.H.copy(), "dt": self.dt,
                "method": self.method, "substeps": self.substeps, "x": self.x.copy(),
                "k": self.k, "u_min": self.u_min, "u_max": self.u_max,
                "noise": self.process_noise_std, "next_fault": self._next_fault,
                "faults": [_fault_dict(f) for f in self._faults],
                "rng": generator_state(self._rng), "events": list(self.events)}

    @classmethod
    def from_state_dict(cls, d: dict[str, Any] | Reader) -> Plant:
        """Rebuild from :meth:`state_dict` (every entry checked).

        Parameters
        ----------
        d : dict
            The state dict.

        Returns
        -------
        Plant
            The plant at its saved sample.
        """
        r = Reader(d, "plant")
        A = r.array("A0", ndim=2)
        n = A.shape[0]
        if A.shape != (n, n) or n < 1:
            raise ValueError(f"A0: expected a square matrix, got {A.shape}")
        B = r.array("B0", (n, None))
        H = r.array("H", (None, n))
        m = B.shape[1]
        faults = [_fault_from(Reader(f, f"plant.faults[{i}]"), n, m)
                  for i, f in enumerate(r.list("faults", 10_000))]
        rng = generator_from(r.raw("rng"), "plant.rng")
        noise = r.array("noise", (m,))
        limits = {key: (None if not r.has(key) else r.array(key, (m,)))
                  for key in ("u_min", "u_max")}
        p = cls(StateSpace(A, B, H), r.float("dt", 0.0), method=r.str("method", ("zoh", "rk2")),
                substeps=r.int("substeps", 1, MAX_SUBSTEPS), faults=faults,
                process_noise_std=noise, rng=rng, **limits)
        p.x = r.array("x", (n,), finite=False)  # a diverging plant's state
        p.k = r.int("k", 0, 1 << 62)
        p._next_fault = r.int("next_fault", 0, len(faults))
        # the faults applied are exactly those due before sample k (they apply in order)
        due = sum(1 for f in p._faults if p.k and f.t <= (p.k - 1) * p.dt + 1e-9 * p.dt)
        if p._next_fault != due:
            raise ValueError(f"next_fault: {p._next_fault} faults applied, but {due} are due "
                             f"before sample {p.k}")
        p.events = [e for e in r.list("events") if isinstance(e, dict)]
        return p


#: Largest number of RK2 substeps per sample a plant accepts.
MAX_SUBSTEPS = 10_000


def _fault_dict(f: Fault) -> dict:
    return {"t": f.t, "A": f.A, "B": f.B, "B_scale": f.B_scale, "u_min": f.u_min,
            "u_max": f.u_max}


def _fault_from(r: Reader, n: int, m: int) -> Fault:
    def opt(key, shape):
        if not r.has(key):
            return None
        v = r.raw(key)
        if isinstance(v, int | float) and not isinstance(v, bool):
            return r.float(key)
        return r.array(key, shape)

    return Fault(r.float("t"), A=opt("A", (n, n)), B=opt("B", (n, m)),
                 B_scale=opt("B_scale", (m,)), u_min=opt("u_min", (m,)),
                 u_max=opt("u_max", (m,)))


def generator_state(rng: np.random.Generator | None) -> dict[str, Any] | None:
    """The state of a numpy ``Generator`` as plain data (None for None).

    Parameters
    ----------
    rng : numpy.random.Generator or None
        The generator.

    Returns
    -------
    dict or None
        ``bit_generator.state`` (its integers as decimal strings).
    """
    if rng is None:
        return None
    st = rng.bit_generator.state

    def conv(v):
        if isinstance(v, dict):
            return {k: conv(x) for k, x in v.items()}
        if isinstance(v, int) and not isinstance(v, bool):
            return str(v)
        return v

    return conv(st)


def generator_from(state: dict[str, Any] | None, where: str) -> np.random.Generator | None:
    """A ``Generator`` from :func:`generator_state` (checked; PCG64 only).

    Parameters
    ----------
    state : dict or None
        The saved state.
    where : str
        Its path in the file, for messages.

    Returns
    -------
    numpy.random.Generator or None
        The generator.
    """
    if state is None:
        return None
    if not isinstance(state, dict) or state.get("bit_generator") != "PCG64":
        raise ValueError(f"{where}: expected the state of a PCG64 generator")
    try:
        inner = state["state"]
        s_state, s_inc = int(inner["state"]), int(inner["inc"])
        has_uint32, uinteger = int(state["has_uint32"]), int(state["uinteger"])
        if not (0 <= s_state < 1 << 128 and 0 <= s_inc < 1 << 128
                and has_uint32 in (0, 1) and 0 <= uinteger < 1 << 32):
            raise ValueError("an entry is out of range")
        st = {"bit_generator": "PCG64", "state": {"state": s_state, "inc": s_inc},
              "has_uint32": has_uint32, "uinteger": uinteger}
        g = np.random.Generator(np.random.PCG64())
        g.bit_generator.state = st
    except (KeyError, TypeError, ValueError) as exc:
        raise ValueError(f"{where}: damaged generator state ({exc})") from None
    return g


def _rewind(rng, token, used: int, width: int) -> None:
    if token is None:
        return
    rng.bit_generator.state = token
    if used:
        rng.standard_normal((used, width))


def simulate_open_loop(plant: StateSpace, dt: float, U: ArrayLike, W: ArrayLike | None = None,
                       x0: ArrayLike | None = None) -> tuple[np.ndarray, np.ndarray]:
    """Open-loop exact-ZOH simulation of a continuous plant.

    Parameters
    ----------
    plant : StateSpace
        Continuous plant (A, B, H, L) (a continuous python-control or scipy state space is
        accepted too); the feed-through ``L`` is carried: ``y(k) = H x(k) + L (u(k) + w(k))``.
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
        Outputs ``y(k) = H x(k) + L (u(k) + w(k))`` at the sample instants.
    X : ndarray, shape (N, n)
        States at the sample instants.

    Examples
    --------
    >>> import numpy as np
    >>> Y, X = simulate_open_loop(StateSpace([[-0.5]], [[2.0]], [[1.0]]), 0.2, np.ones(3))
    >>> np.round(Y.ravel(), 4).tolist()
    [0.0, 0.3807, 0.7251]
    """
    plant = systems.as_state_space(plant, "plant", discrete=False)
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
    L = np.zeros((plant.r, plant.m)) if plant.L is None else plant.L  # StateSpace fills L in
    return X @ plant.H.T + drive @ L.T, X
