"""Supervisor checks (thesis section V-E.3).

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
* :func:`simulation_error` -- how well a design model explains recorded measurements: its
  output driven by the recorded inputs, with the initial state fitted by least squares per
  segment (output error, so white measurement noise does not bias it the way it biases the
  equation-error identifiers of eqs 2.38/2.69).
* :func:`block_issues` -- the modal blocks of a design model that are unobservable, or
  uncontrollable without being classified as sensor noise or disturbance (PBH test).
"""

from __future__ import annotations

from typing import NamedTuple

import numba as nb
import numpy as np

from equivsys._codegen import formula
from equivsys.design.checks import PBH_TOL, mode_controllability, pbh_measure
from equivsys.models import ArmaModel

__all__ = ["ConvergenceMonitor", "DivergenceMonitor", "ConvState", "DivState", "conv_push",
           "conv_rate", "div_update", "pole_zero_issues", "classify_uncontrollable",
           "SimulationFit", "simulation_error", "block_issues"]


class ConvState(NamedTuple):
    """Arrays of a :class:`ConvergenceMonitor` (its compiled state).

    Parameters
    ----------
    buf : ndarray, shape (window + 1, width)
        Ring of the parameter vectors of the last ``window + 1`` decision ticks.
    ci : ndarray of int64, shape (3,)
        ``[head, length, width]`` of the ring.
    cf : ndarray, shape (2,)
        ``[tol, eps]``.

    Examples
    --------
    >>> ConvergenceMonitor(window=2).compiled_state.buf.shape[0]
    3
    """

    buf: np.ndarray
    ci: np.ndarray
    cf: np.ndarray




@formula
@nb.njit(cache=True, nogil=True, inline="always")
def conv_push(buf, ci, th):
    """Store ``th`` as the newest vector of the ring (the oldest drops out when full)."""
    cap = buf.shape[0]
    head = ci[0]
    ln = ci[1]
    if ln < cap:
        slot = (head + ln) % cap
        ci[1] = ln + 1
    else:
        slot = head
        ci[0] = (head + 1) % cap
    for q in range(th.shape[0]):
        buf[slot, q] = th[q]


@formula
@nb.njit(cache=True, nogil=True, inline="always")
def conv_rate(buf, ci, cf):
    """``max_q |new_q - old_q| / (|new_q| + eps)`` over the window; inf until it is full."""
    cap = buf.shape[0]
    rate = np.inf
    if ci[1] == cap:
        head = ci[0]
        newest = (head + cap - 1) % cap
        ok = True
        for q in range(ci[2]):
            if not (np.isfinite(buf[newest, q]) and np.isfinite(buf[head, q])):
                ok = False
        if ok:
            rate = -np.inf
            for q in range(ci[2]):
                v = abs(buf[newest, q] - buf[head, q]) / (abs(buf[newest, q]) + cf[1])
                if v > rate:
                    rate = v
    return rate


@nb.njit(cache=True, nogil=True)
def _push(buf, ci, th):
    conv_push(buf, ci, th)


@nb.njit(cache=True, nogil=True)
def _rate(buf, ci, cf):
    return conv_rate(buf, ci, cf)


class ConvergenceMonitor:
    """Parameter rate-of-change convergence test (section V-E.3).

    Parameters
    ----------
    window : int
        ``T_c`` in decision ticks: the parameters are compared with those ``window`` ticks ago.
    tol : float
        Relative change below which the filter counts as converged.
    eps : float
        Added to ``|theta|`` so that near-zero parameters do not dominate.
    width : int
        Length of the parameter vectors (the ring is resized, and emptied, when vectors of
        another length arrive).

    Examples
    --------
    >>> c = ConvergenceMonitor(window=2, tol=1e-3)
    >>> for th in ([1.0], [1.0], [1.0]): c.push(th)
    >>> c.converged()
    True
    """

    def __init__(self, window: int, tol: float = 1e-3, eps: float = 1e-6, width: int = 1):
        if isinstance(window, bool) or int(window) < 1:
            raise ValueError(f"window: expected >= 1 ticks, got {window!r}")
        if not tol > 0:
            raise ValueError(f"tol: expected > 0, got {tol!r}")
        self.window = int(window)
        self.tol = float(tol)
        self.eps = float(eps)
        self._make(int(width))

    def _make(self, width: int) -> None:
        self._st = ConvState(np.zeros((self.window + 1, max(width, 1))),
                             np.array([0, 0, width], dtype=np.int64),
                             np.array([self.tol, self.eps]))

    @property
    def compiled_state(self) -> ConvState:
        """The monitor's arrays (shared, not copies), for compiled code."""
        return self._st

    @property
    def width(self) -> int:
        """Length of the stored parameter vectors."""
        return int(self._st.ci[2])

    def __len__(self) -> int:
        return int(self._st.ci[1])

    def reset(self, width: int | None = None) -> None:
        """Forget the stored parameters (after a model change or a restart).

        Parameters
        ----------
        width : int, optional
            New length of the parameter vectors (default: unchanged).
        """
        if width is not None and int(width) != self.width:
            self._make(int(width))
            return
        self._st.ci[:2] = 0

    def push(self, theta) -> None:
        """Store the parameter vector of the current decision tick.

        Parameters
        ----------
        theta : array_like
            Current parameters (any shape; flattened).
        """
        th = np.array(theta, dtype=float).ravel()
        if th.size != self.width:
            self._make(th.size)
        _push(self._st.buf, self._st.ci, th)

    def rows(self) -> np.ndarray:
        """The stored vectors, oldest first, shape (len, width) (a copy)."""
        st = self._st
        cap, head, ln = st.buf.shape[0], int(st.ci[0]), int(st.ci[1])
        idx = [(head + i) % cap for i in range(ln)]
        return st.buf[idx, : self.width].copy()

    def rate(self) -> float:
        """The relative change over the window (inf until the window is full)."""
        st = self._st
        return float(_rate(st.buf, st.ci, st.cf))

    def converged(self) -> bool:
        """True when :meth:`rate` is below ``tol``."""
        return self.rate() < self.tol


class DivState(NamedTuple):
    """Arrays of a :class:`DivergenceMonitor` (its compiled state).

    Parameters
    ----------
    di : ndarray of int64, shape (2,)
        ``[ticks above sigma_max, duration]``.
    df : ndarray, shape (2,)
        ``[sigma_max, theta_max]``.

    Examples
    --------
    >>> DivergenceMonitor(duration=3).compiled_state.di.tolist()
    [0, 3]
    """

    di: np.ndarray
    df: np.ndarray




@formula
@nb.njit(cache=True, nogil=True, inline="always")
def div_update(di, df, sigma_lms, th):
    """One decision tick of :meth:`DivergenceMonitor.update`; True when diverging."""
    blown = False
    for q in range(th.shape[0]):
        if not np.isfinite(th[q]):
            blown = True
        elif abs(th[q]) > df[1]:
            blown = True
    diverging = blown
    if not blown:
        if not np.isfinite(sigma_lms) or sigma_lms > df[0]:
            di[0] += 1
        else:
            di[0] = 0
        diverging = di[0] >= di[1]
    return diverging


@nb.njit(cache=True, nogil=True)
def _div(di, df, sigma_lms, th):
    return div_update(di, df, sigma_lms, th)


class DivergenceMonitor:
    """Divergence of the identifier (section V-E.3).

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
        self._st = DivState(np.array([0, int(duration)], dtype=np.int64),
                            np.array([float(sigma_max), float(theta_max)]))

    sigma_max = property(lambda self: float(self._st.df[0]), doc="sigma_LMS threshold.")
    theta_max = property(lambda self: float(self._st.df[1]), doc="Parameter bound.")
    duration = property(lambda self: int(self._st.di[1]), doc="``T_div`` in ticks.")

    @property
    def above(self) -> int:
        """Consecutive ticks with sigma_LMS above ``sigma_max``."""
        return int(self._st.di[0])

    @property
    def compiled_state(self) -> DivState:
        """The monitor's arrays (shared, not copies), for compiled code."""
        return self._st

    def reset(self) -> None:
        """Restart the timer (after re-initializing the identifier)."""
        self._st.di[0] = 0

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
        th = np.ascontiguousarray(np.asarray(theta, dtype=float).ravel())
        return bool(_div(self._st.di, self._st.df, float(sigma_lms), th))


def pole_zero_issues(model: ArmaModel, *, imag_tol: float = 1e-3, zero_max: float = 3.0,
                     check_zeros: bool = True) -> list[str]:
    """POLZER checks of a z-domain model before it is accepted (section V-E.3).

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


class SimulationFit(NamedTuple):
    """Result of :func:`simulation_error`.

    Parameters
    ----------
    rms : float
        RMS over the fitted samples of ``|y - y_model|`` (summed over the outputs, like
        sigma_I of eq 5.32).
    state : ndarray, shape (n,)
        The model state after the last record (the state the model predicts for the next
        sample), from the last segment's fitted initial state.
    samples : int
        Records used (a whole number of segments, the most recent ones).

    Examples
    --------
    >>> fit = simulation_error([[1.0]], [[1.0]], [[1.0]], np.ones((4, 1)), np.zeros((4, 1)), 2)
    >>> round(fit.rms, 12), np.round(fit.state, 12).tolist(), fit.samples
    (0.0, [1.0], 4)
    """

    rms: float
    state: np.ndarray
    samples: int


def simulation_error(Phi, Gamma, H, Y, U, segment: int) -> SimulationFit:
    """Simulation (output) error of ``x(k+1) = Phi x + Gamma u, y = H x`` on recorded data.

    The records are cut into segments of ``segment`` samples (the most recent whole
    segments); on each the model is driven by the recorded inputs from an initial state
    fitted by least squares to the recorded outputs. Unlike the one-step prediction of the
    estimator, the fit is not dominated by the measurement feedback, and unlike the equation
    error of the identifiers, white measurement noise adds to it without biasing it.

    Parameters
    ----------
    Phi, Gamma, H : array_like
        Discrete model, shapes (n, n), (n, m), (r, n).
    Y : array_like, shape (N, r)
        Recorded measurements ``y(k)``.
    U : array_like, shape (N, m)
        Recorded inputs ``u(k)`` (applied at the same samples).
    segment : int
        Samples per segment (>= 1).

    Returns
    -------
    SimulationFit

    Raises
    ------
    ValueError
        Shapes that do not agree, non-finite records, or fewer records than one segment.

    Examples
    --------
    >>> Y = np.array([[1.0], [0.5], [0.25], [0.125]])
    >>> fit = simulation_error([[0.5]], [[1.0]], [[1.0]], Y, np.zeros((4, 1)), 4)
    >>> round(fit.rms, 12), np.round(fit.state, 12).tolist()
    (0.0, [0.0625])
    """
    Phi = np.asarray(Phi, dtype=float)
    Gamma = np.asarray(Gamma, dtype=float)
    H = np.asarray(H, dtype=float)
    Y = np.asarray(Y, dtype=float)
    U = np.asarray(U, dtype=float)
    n, m, r = Phi.shape[0], Gamma.shape[1], H.shape[0]
    if Phi.shape != (n, n) or Gamma.shape != (n, m) or H.shape != (r, n):
        raise ValueError(f"Phi, Gamma, H: inconsistent shapes {Phi.shape}, {Gamma.shape}, "
                         f"{H.shape}")
    if Y.ndim != 2 or U.ndim != 2 or Y.shape[0] != U.shape[0] or Y.shape[1] != r or \
            U.shape[1] != m:
        raise ValueError(f"Y, U: expected shapes (N, {r}) and (N, {m}), got {Y.shape} and "
                         f"{U.shape}")
    if isinstance(segment, bool) or int(segment) < 1:
        raise ValueError(f"segment: expected >= 1 samples, got {segment!r}")
    seg = int(segment)
    S = Y.shape[0] // seg
    if S < 1:
        raise ValueError(f"Y: {Y.shape[0]} records, fewer than one segment of {seg}")
    if not (np.all(np.isfinite(Y)) and np.all(np.isfinite(U))):
        raise ValueError("Y, U: records must be finite")
    Ys = Y[Y.shape[0] - S * seg:].reshape(S, seg, r)
    Us = U[U.shape[0] - S * seg:].reshape(S, seg, m)
    Xf = np.zeros((S, n))           # forced response of every segment, from x0 = 0
    Pk = np.eye(n)                  # Phi^k
    O = np.empty((seg, r, n))       # H Phi^k: the free response of x0
    B = np.empty((seg, r, S))
    for k in range(seg):
        O[k] = H @ Pk
        B[k] = (Ys[:, k, :] - Xf @ H.T).T
        Xf = Xf @ Phi.T + Us[:, k, :] @ Gamma.T
        Pk = Phi @ Pk
    A = O.reshape(seg * r, n)
    b = B.reshape(seg * r, S)
    x0 = np.linalg.lstsq(A, b, rcond=None)[0]   # (n, S)
    e = b - A @ x0
    rms = float(np.sqrt(np.sum(e * e) / (S * seg)))
    state = Pk @ x0[:, -1] + Xf[-1]
    return SimulationFit(rms, state, S * seg)


def block_issues(Phi, Gamma, H, blocks, exempt=(), tol: float = PBH_TOL) -> list[str]:
    """PBH tests of the given modal blocks inside the whole design model.

    A block is reported when one of its eigenvalues is unobservable from ``H`` (its estimate
    would run open loop), or uncontrollable from ``Gamma`` unless the block is ``exempt``
    (classified as sensor noise or disturbance, section VI-C). The tests are on the whole
    model, so a block that repeats an eigenvalue of another block also fails them.

    Parameters
    ----------
    Phi, Gamma, H : array_like
        The design model, shapes (n, n), (n, m), (r, n).
    blocks : sequence of sequences of int
        0-based state indices of the blocks to test (e.g. the new mode's).
    exempt : sequence of int
        Positions in ``blocks`` whose controllability is not required.
    tol : float
        Relative PBH tolerance (as :func:`equivsys.design.checks.uncontrollable_modes`).

    Returns
    -------
    list of str
        One finding per failing block; empty when all pass.

    Examples
    --------
    >>> Phi = np.diag([0.5, 0.9]); G = np.array([[1.0], [0.0]]); H = np.array([[1.0, 1.0]])
    >>> block_issues(Phi, G, H, [[1]])
    ['block 1 (z = 0.9+0j): uncontrollable']
    >>> block_issues(Phi, G, H, [[1]], exempt=[0])
    []
    """
    Phi = np.asarray(Phi, dtype=float)
    Gamma = np.asarray(Gamma, dtype=float)
    H = np.asarray(H, dtype=float)
    c_scale = max(1.0, float(np.linalg.norm(np.hstack([Phi, Gamma]), 2)))
    o_scale = max(1.0, float(np.linalg.norm(np.hstack([Phi.T, H.T]), 2)))
    out = []
    for i, idx in enumerate(blocks):
        sl = np.asarray(list(idx), dtype=int)
        what = []
        for z in np.linalg.eigvals(Phi[np.ix_(sl, sl)]):
            if pbh_measure(Phi.T, H.T, z) <= tol * o_scale and "unobservable" not in what:
                what.append("unobservable")
            if i not in exempt and pbh_measure(Phi, Gamma, z) <= tol * c_scale and \
                    "uncontrollable" not in what:
                what.append("uncontrollable")
        if what:
            z0 = complex(np.linalg.eigvals(Phi[np.ix_(sl, sl)])[0])
            out.append(f"block {i + 1} (z = {z0.real:.4g}{z0.imag:+.4g}j): " + ", ".join(what))
    return out
