"""Model constructors: the plants of the thesis's examples as state-space models.

* :func:`modal_plant` -- block-diagonal second-order modes (eqs 3.26-3.28; the FORM routine of
  table I-1), SISO or with per-mode input/output gain vectors.
* :func:`mass_spring_chain` and :func:`chain_modes` -- the three-mass spacecraft of section VI-B
  (eqs 6.15-6.21) with modal damping, and its modal data for truncated models.
* :func:`from_control` -- a continuous python-control or scipy state space as an equivsys model.
* Conversions both ways between equivsys models and python-control / ``scipy.signal`` systems,
  behind the thin ``to_control``/``from_control``/``to_scipy`` methods of
  :class:`~equivsys.models.ArmaModel`, :class:`~equivsys.models.StateSpace`,
  :class:`~equivsys.realize.Realization` and :class:`~equivsys.design.Compensator`:
  :func:`as_state_space` (any of the three kinds of state space, duck-typed, feed-through
  carried as ``L``), :func:`arma_to_control`, :func:`arma_from_control`, :func:`arma_to_scipy`,
  :func:`state_space_to_control`, :func:`state_space_to_scipy`,
  :func:`compensator_state_space`, :func:`compensator_from_state_space`.

Everything here is a pure function; the simulator (:mod:`equivsys.sim`), the scenarios and the
studies build their plants from it. python-control is optional: it is imported only by the
functions that return its objects, never at module import time.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np
import scipy.linalg
from numpy.typing import ArrayLike

from equivsys import models as _models
from equivsys.models import ArmaModel, StateSpace, theoretical_arma

__all__ = ["modal_plant", "mass_spring_chain", "chain_modes", "from_control", "is_state_space",
           "as_state_space", "state_space_to_control", "state_space_to_scipy",
           "arma_to_control", "arma_from_control", "arma_to_scipy", "plant_matrices",
           "compensator_matrices", "compensator_state_space", "compensator_from_state_space"]


def modal_plant(modes: Sequence[Mapping[str, Any]]) -> StateSpace:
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


def chain_modes(masses: ArrayLike, springs: ArrayLike, zeta: float, actuators: Sequence[int],
                sensors: Sequence[int]) -> list[dict[str, Any]]:
    """Modal data of a free mass-spring chain (eqs 6.15-6.21, fig VI-5).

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


def mass_spring_chain(masses: ArrayLike, springs: ArrayLike, zeta: float,
                      actuators: Sequence[int], sensors: Sequence[int]) -> StateSpace:
    """Physical state-space model of the spacecraft chain, ``x = [x1, v1, x2, v2, ...]``.

    Modal damping ``D = M V diag(2 zeta omega_i) V' M`` (none on the rigid body) enters the
    velocity rows as ``-M^-1 D``.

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


# ---------------------------------------------------------------------------------------------
# python-control and scipy.signal, both ways
# ---------------------------------------------------------------------------------------------

def _type_name(obj: Any) -> str:
    t = type(obj)
    return t.__qualname__ if t.__module__ == "builtins" else f"{t.__module__}.{t.__qualname__}"


def _library(obj: Any) -> str | None:
    mod = type(obj).__module__ or ""
    if mod.startswith("control"):
        return "control"
    if mod.startswith("scipy.signal"):
        return "scipy"
    return None


def _sample_period(sys: Any, name: str) -> float | None:
    """``None`` for a continuous system, the period for a discrete one (python-control: dt 0
    is continuous; scipy: dt None is continuous); an unspecified period is refused."""
    dt = getattr(sys, "dt", None)
    lib = _library(sys)
    if dt is True:
        raise ValueError(f"{name}: discrete with an unspecified sample period (dt=True); "
                         "give the period in seconds")
    if dt is None:
        if lib == "control":
            raise ValueError(f"{name}: the time base is unspecified (dt=None); give dt=0 "
                             "(continuous) or the sample period")
        return None
    if isinstance(dt, bool) or not isinstance(dt, int | float | np.integer | np.floating):
        raise TypeError(f"{name}: expected a numeric sample period dt, got {dt!r}")
    if dt == 0:
        return None
    if not (np.isfinite(dt) and dt > 0):
        raise ValueError(f"{name}: expected a positive sample period, got dt = {dt!r}")
    return float(dt)


def is_state_space(obj: Any) -> bool:
    """Whether ``obj`` is a state space of equivsys, python-control or ``scipy.signal``.

    Parameters
    ----------
    obj : object
        Anything.

    Returns
    -------
    bool
        True for a :class:`~equivsys.models.StateSpace` or an object with ``A``, ``B``, ``C``
        and ``D`` matrices (duck typing; python-control is never imported).

    Examples
    --------
    >>> is_state_space(StateSpace([[0.5]], [[1.0]], [[1.0]], dt=0.1)), is_state_space([[0.5]])
    (True, False)
    """
    if isinstance(obj, StateSpace):
        return True
    return all(hasattr(obj, a) for a in ("A", "B", "C", "D"))


def as_state_space(sys: Any, name: str = "sys", *,
                   discrete: bool | None = None) -> StateSpace:
    """Any of the three kinds of state space as an equivsys :class:`StateSpace`.

    Parameters
    ----------
    sys : StateSpace, control.StateSpace or scipy.signal.StateSpace
        The system (a scipy ``lti``/``dlti`` transfer function or zero-pole-gain form is
        converted with its ``to_ss()``, a python-control ``TransferFunction`` with
        ``control.ss``). ``C`` becomes ``H`` and the feed-through ``D`` becomes ``L``, never
        dropped.
    name : str
        Argument name used in error messages.
    discrete : bool, optional
        Require a discrete (True) or a continuous (False) system.

    Returns
    -------
    StateSpace
        The same matrices and sample period (``dt`` None when continuous).

    Raises
    ------
    TypeError
        ``sys`` is not a state space.
    ValueError
        Wrong kind (continuous/discrete), an unspecified sample period, bad matrices.

    Examples
    --------
    >>> import scipy.signal
    >>> ss = as_state_space(scipy.signal.lti([[-1.0]], [[1.0]], [[1.0]], [[5.0]]))
    >>> ss.L.tolist(), ss.is_discrete
    ([[5.0]], False)
    """
    if isinstance(sys, StateSpace):
        ss = sys
    else:
        if _library(sys) == "scipy" and not hasattr(sys, "A") and hasattr(sys, "to_ss"):
            sys = sys.to_ss()
        if _library(sys) == "control" and not is_state_space(sys) and hasattr(sys, "den"):
            import control

            try:
                sys = control.ss(sys)
            except (TypeError, ValueError) as exc:
                raise ValueError(f"{name}: cannot realize the transfer function as a state "
                                 f"space ({exc})") from None
        if _library(sys) == "control" and getattr(sys, "nstates", None) == 0:
            # python-control gives a static gain no time base (dt None): name what it is
            raise ValueError(f"{name}: a static gain (no states); expected a dynamic system")
        if not is_state_space(sys):
            raise TypeError(f"{name}: expected a state space (equivsys, python-control or "
                            f"scipy.signal StateSpace), got {_type_name(sys)}")
        dt = _sample_period(sys, name)
        try:
            ss = StateSpace(np.asarray(sys.A, dtype=float), np.asarray(sys.B, dtype=float),
                            np.asarray(sys.C, dtype=float), np.asarray(sys.D, dtype=float),
                            dt=dt)
        except (TypeError, ValueError) as exc:
            raise type(exc)(f"{name}: {exc}") from None
    if discrete is True and not ss.is_discrete:
        raise ValueError(f"{name}: expected a discrete system (sample period set), got a "
                         "continuous one")
    if discrete is False and ss.is_discrete:
        raise ValueError(f"{name}: expected a continuous system, got a discrete one "
                         f"(dt = {ss.dt})")
    return ss


def from_control(sys: Any) -> StateSpace:
    """A continuous python-control or scipy state space as an equivsys model.

    Parameters
    ----------
    sys : control.StateSpace or scipy.signal.lti
        Continuous system.

    Returns
    -------
    StateSpace
        The same (A, B, C -> H, D -> L) matrices.

    Examples
    --------
    >>> import control
    >>> from_control(control.ss([[-1.0]], [[1.0]], [[1.0]], [[5.0]])).L.tolist()
    [[5.0]]
    """
    return as_state_space(sys, "sys", discrete=False)


def plant_matrices(plant: Any, name: str = "plant"
                   ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """``(Phi, Gamma, H, L)`` of a discrete plant given as a state space or a 3-tuple.

    Parameters
    ----------
    plant : StateSpace, control.StateSpace, scipy.signal.dlti or tuple
        A discrete state space (any of the three kinds), or ``(Phi, Gamma, H)``.
    name : str
        Argument name for messages.

    Returns
    -------
    tuple of ndarray
        ``Phi`` (q, q), ``Gamma`` (q, m), ``H`` (r, q), ``L`` (r, m).

    Examples
    --------
    >>> [a.tolist() for a in plant_matrices(([[0.5]], [[1.0]], [[1.0]]))]
    [[[0.5]], [[1.0]], [[1.0]], [[0.0]]]
    """
    if isinstance(plant, tuple | list):
        if len(plant) != 3:
            raise TypeError(f"{name}: expected a discrete state space or (Phi, Gamma, H), got "
                            f"a sequence of {len(plant)} items")
        plant = StateSpace(plant[0], plant[1], plant[2], dt=1.0)
    ss = as_state_space(plant, name, discrete=True)
    return ss.A, ss.B, ss.H, np.asarray(ss.L)


def state_space_to_control(ss: StateSpace) -> Any:
    """An equivsys state space as a python-control ``StateSpace``.

    Parameters
    ----------
    ss : StateSpace
        The system.

    Returns
    -------
    control.StateSpace
        ``(A, B, H, L)``; ``dt`` 0 when continuous.

    Examples
    --------
    >>> state_space_to_control(StateSpace([[0.5]], [[1.0]], [[1.0]], dt=0.1)).dt
    0.1
    """
    import control

    return control.ss(ss.A, ss.B, ss.H, ss.L, ss.dt if ss.is_discrete else 0)


def state_space_to_scipy(ss: StateSpace) -> Any:
    """An equivsys state space as a ``scipy.signal.StateSpace`` (``lti`` or ``dlti``).

    Parameters
    ----------
    ss : StateSpace
        The system.

    Returns
    -------
    scipy.signal.StateSpace
        ``(A, B, H, L)``, with ``dt`` when discrete.

    Examples
    --------
    >>> state_space_to_scipy(StateSpace([[-1.0]], [[1.0]], [[1.0]])).dt is None
    True
    """
    import scipy.signal

    if ss.is_discrete:
        return scipy.signal.StateSpace(ss.A, ss.B, ss.H, ss.L, dt=ss.dt)
    return scipy.signal.StateSpace(ss.A, ss.B, ss.H, ss.L)


def compensator_matrices(Phi: ArrayLike, Gamma: ArrayLike, H: ArrayLike, K: ArrayLike,
                         C: ArrayLike, F: ArrayLike
                         ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """State space of the compensator of eqs 6.6/6.7 from ``[y; y_com]`` to ``u``.

    ``xh(k+1) = (Phi - Gamma C - K H) xh + [K, Gamma F] [y; y_com]``,
    ``u = -C xh + [0, F] [y; y_com]``.

    Parameters
    ----------
    Phi, Gamma, H : ndarray
        The compensator's model, shapes (n, n), (n, m), (r, n).
    K : ndarray, shape (n, r)
        Predictor gain.
    C : ndarray, shape (m, n)
        Regulator gain.
    F : ndarray, shape (m, r)
        Feedforward gain.

    Returns
    -------
    tuple of ndarray
        ``A`` (n, n), ``B`` (n, 2r), ``C`` (m, n), ``D`` (m, 2r).

    Examples
    --------
    >>> A, B, C, D = compensator_matrices([[0.5]], [[1.0]], [[1.0]], [[0.2]], [[0.1]], [[0.6]])
    >>> A.tolist(), B.tolist(), D.tolist()
    ([[0.2]], [[0.2, 0.6]], [[0.0, 0.6]])
    """
    Phi, Gamma, H, K, C, F = (np.asarray(x, dtype=float) for x in (Phi, Gamma, H, K, C, F))
    r, m = H.shape[0], Gamma.shape[1]
    A = Phi - Gamma @ C - K @ H
    B = np.hstack((K, Gamma @ F))
    D = np.hstack((np.zeros((m, r)), F))
    return A, B, -C, D


def compensator_state_space(comp: Any, dt: float | None = None,
                            library: str = "control") -> Any:
    """A :class:`~equivsys.design.Compensator` as a python-control or scipy state space.

    Parameters
    ----------
    comp : Compensator
        The compensator (its ``Phi, Gamma, H, K, C, F``).
    dt : float, optional
        Sample period in seconds (default unspecified: ``True``).
    library : {"control", "scipy"}
        Which kind of object to return.

    Returns
    -------
    control.StateSpace or scipy.signal.StateSpace
        Inputs ``[y, y_com]`` (2r), output ``u`` (m), discrete.

    Examples
    --------
    >>> from equivsys.design import Compensator
    >>> comp = Compensator([[0.5]], [[1.0]], [[1.0]], [[0.2]], [[0.1]], [[0.6]])
    >>> compensator_state_space(comp, 0.05, "scipy").D.tolist()
    [[0.0, 0.6]]
    """
    mats = compensator_matrices(comp.Phi, comp.Gamma, comp.H, comp.K, comp.C, comp.F)
    period = True if dt is None else float(dt)
    if library == "control":
        import control

        return control.ss(*mats, period)
    if library == "scipy":
        import scipy.signal

        return scipy.signal.StateSpace(*mats, dt=period)
    raise ValueError(f"library: expected 'control' or 'scipy', got {library!r}")


def compensator_from_state_space(sys: Any, model: Any) -> tuple[np.ndarray, ...]:
    """``(Phi, Gamma, H, K, C, F)`` of a compensator given as a state space and its model.

    The compensator's state space alone does not determine ``Phi`` and ``H`` (only
    ``Phi - Gamma C - K H``); with the model it does: ``K`` and ``F`` are read from the input
    matrix and the feed-through, ``C`` from the output matrix, and the rest is checked.

    Parameters
    ----------
    sys : control.StateSpace, scipy.signal.dlti or StateSpace
        From ``[y, y_com]`` to ``u`` (as :func:`compensator_state_space` writes it).
    model : StateSpace or tuple
        The compensator's discrete model, a state space (any kind) or ``(Phi, Gamma, H)``.

    Returns
    -------
    tuple of ndarray
        ``Phi, Gamma, H, K, C, F``.

    Raises
    ------
    ValueError
        Sizes that do not fit, a feed-through from ``y``, or matrices inconsistent with the
        model; the message names the part.

    Examples
    --------
    >>> mats = compensator_matrices([[0.5]], [[1.0]], [[1.0]], [[0.2]], [[0.1]], [[0.6]])
    >>> import scipy.signal
    >>> parts = compensator_from_state_space(scipy.signal.dlti(*mats, dt=0.05),
    ...                                      ([[0.5]], [[1.0]], [[1.0]]))
    >>> [p.tolist() for p in parts[3:]]
    [[[0.2]], [[0.1]], [[0.6]]]
    """
    Phi, Gamma, H, L = plant_matrices(model, "model")
    if np.any(L != 0.0):
        raise ValueError("model: the compensator of eqs 6.6/6.7 has no feed-through; L must "
                         "be zero")
    if not is_state_space(sys):
        raise TypeError(f"sys: expected a state space, got {_type_name(sys)}")
    if isinstance(sys, StateSpace):
        A, B, Cc, D = sys.A, sys.B, sys.H, np.asarray(sys.L)
    else:
        A, B, Cc, D = (np.atleast_2d(np.asarray(getattr(sys, k), dtype=float)) for k in "ABCD")
    n, m, r = Phi.shape[0], Gamma.shape[1], H.shape[0]
    if A.shape != (n, n) or B.shape != (n, 2 * r) or Cc.shape != (m, n) or D.shape != (m, 2 * r):
        raise ValueError(f"sys: expected {n} states, {2 * r} inputs [y, y_com] and {m} "
                         f"outputs u like the model, got A {A.shape}, B {B.shape}, "
                         f"C {Cc.shape}, D {D.shape}")
    scale = max(1.0, float(np.max(np.abs(A))), float(np.max(np.abs(B))))
    tol = 1e-9 * scale
    if np.max(np.abs(D[:, :r])) > tol:
        raise ValueError("sys: D[:, :r] must be zero (u(k) does not depend on y(k), eq 6.7)")
    K, C, F = B[:, :r].copy(), -Cc, D[:, r:].copy()
    if np.max(np.abs(B[:, r:] - Gamma @ F)) > tol:
        raise ValueError("sys: B[:, r:] is not Gamma F for this model")
    if np.max(np.abs(A - (Phi - Gamma @ C - K @ H))) > tol:
        raise ValueError("sys: A is not Phi - Gamma C - K H for this model")
    return Phi, Gamma, H, K, C, F


# ---------------------------------------------------------------------------------------------
# shared-denominator models and transfer functions
# ---------------------------------------------------------------------------------------------

def _numerators(model: ArmaModel) -> tuple[np.ndarray, list[list[np.ndarray]]]:
    """``(den, num)``: d'(x) and each entry's numerator ``D x^N + sum_k B'_k x^(N-k)`` (the
    z^-1 form of the model multiplied by x^N), highest power first."""
    alpha, M, D = model.proper_form()
    B = M - alpha[:, None, None] * D  # beta shifted by the delay, padded to N
    den = np.concatenate(([1.0], -alpha)) + 0.0  # (+ 0.0: no negative zeros)
    num = [[np.concatenate(([D[l, j]], B[:, l, j])) for j in range(model.m)]
           for l in range(model.r)]
    return den, num


def arma_to_control(model: ArmaModel) -> Any:
    """A shared-denominator model as a python-control ``TransferFunction``.

    Parameters
    ----------
    model : ArmaModel
        z-domain (discrete, ``dt`` the model's or ``True`` when unknown) or s-domain
        (continuous) model, direct term and delay included.

    Returns
    -------
    control.TransferFunction
        r x m, each entry over the shared denominator.

    Examples
    --------
    >>> tf = arma_to_control(ArmaModel([0.5], [1.0], dt=0.1, direct=[[2.0]]))
    >>> tf.num[0][0].tolist(), tf.den[0][0].tolist()   # (2 z + 1) / (z - .5)
    ([2.0, 1.0], [1.0, -0.5])
    """
    import control

    den, num = _numerators(model)
    dt = 0 if model.domain == "s" else (model.dt if model.dt is not None else True)
    return control.tf(num, [[den] * model.m for _ in range(model.r)], dt)


def _tf_entries(sys: Any, name: str) -> tuple[list[list[np.ndarray]],
                                              list[list[np.ndarray]], float | None]:
    """``(num[l][j], den[l][j], dt)`` of a python-control or scipy transfer function."""
    dt = _sample_period(sys, name)
    if _library(sys) == "scipy":
        if not hasattr(sys, "num"):
            sys = sys.to_tf()
        nums = np.atleast_2d(np.asarray(sys.num, dtype=float))
        den1 = np.asarray(sys.den, dtype=float)
        return ([[nums[l]] for l in range(nums.shape[0])],
                [[den1] for _ in range(nums.shape[0])], dt)
    num = [[np.asarray(e, dtype=float).ravel() for e in row] for row in sys.num]
    den = [[np.asarray(e, dtype=float).ravel() for e in row] for row in sys.den]
    return num, den, dt


def arma_from_control(sys: Any, n_beta: int | None = None) -> ArmaModel:
    """A python-control or scipy system as an :class:`ArmaModel` (one shared denominator).

    Parameters
    ----------
    sys : control.TransferFunction, control.StateSpace, scipy.signal.lti/dlti, or StateSpace
        A transfer function: identical denominators are kept once and distinct ones multiplied
        (the least common denominator when they are coprime). A state space: its exact ARMA
        form (:func:`~equivsys.models.theoretical_arma`; continuous ones in the s domain).
    n_beta : int, optional
        Numerator order for a state space (default its order).

    Returns
    -------
    ArmaModel
        Same transfer matrix; a non-zero feed-through becomes the direct term.

    Raises
    ------
    ValueError
        An improper transfer function, a static gain, an unspecified sample period.

    Examples
    --------
    >>> import control
    >>> m = arma_from_control(control.tf([[[1.0], [2.0]]], [[[1.0, -0.5], [1.0, -0.5]]], 0.1))
    >>> m.alpha.tolist(), m.beta.ravel().tolist(), m.dt
    ([0.5], [1.0, 2.0], 0.1)
    """
    if is_state_space(sys):
        ss = as_state_space(sys, "sys")
        if ss.is_discrete:
            return theoretical_arma(ss, n_beta)
        z = theoretical_arma(StateSpace(ss.A, ss.B, ss.H, ss.L, dt=1.0), n_beta)
        return ArmaModel(z.alpha, z.beta, domain="s", direct=z.direct if z.has_direct else None)
    if not (hasattr(sys, "num") and hasattr(sys, "den")) and not hasattr(sys, "to_tf"):
        raise TypeError(f"sys: expected a transfer function or state space (python-control "
                        f"or scipy.signal), got {_type_name(sys)}")
    num, den, dt = _tf_entries(sys, "sys")
    distinct: list[np.ndarray] = []
    own: list[list[int]] = []
    for l, row in enumerate(den):
        own.append([])
        for j, d in enumerate(row):
            d = np.trim_zeros(d, "f")
            if d.size == 0:
                raise ValueError(f"sys: entry ({l}, {j}) has a zero denominator")
            num[l][j] = np.trim_zeros(num[l][j], "f") / d[0]
            d = d / d[0]
            for q, e in enumerate(distinct):
                if e.size == d.size and np.allclose(e, d, rtol=1e-10, atol=1e-14):
                    own[l].append(q)
                    break
            else:
                distinct.append(d)
                own[l].append(len(distinct) - 1)
    common = np.array([1.0])
    for e in distinct:
        common = np.polymul(common, e)
    N = common.size - 1
    if N < 1:
        raise ValueError("sys: a static gain has no dynamics to model (denominator order 0)")
    r, m = len(num), len(num[0])
    coef = np.zeros((N + 1, r, m))
    for l in range(r):
        for j in range(m):
            p = num[l][j] if num[l][j].size else np.zeros(1)
            for q, e in enumerate(distinct):
                if q != own[l][j]:
                    p = np.polymul(p, e)
            p = np.trim_zeros(p, "f")
            if p.size > N + 1:
                raise ValueError(f"sys: entry ({l}, {j}) is improper (numerator degree "
                                 f"{p.size - 1} > denominator degree {N})")
            if p.size:
                coef[N + 1 - p.size:, l, j] = p
    direct = coef[0] if np.any(coef[0] != 0.0) else None
    if dt is None:
        return ArmaModel(-common[1:], coef[1:], domain="s", direct=direct)
    return ArmaModel(-common[1:], coef[1:], dt=dt, direct=direct)


def _block_realization(model: ArmaModel) -> tuple[np.ndarray, ...]:
    """Block observer (r <= m) or controller (r > m) canonical form of ``D + M'(x)/d'(x)``."""
    alpha, M, D = model.proper_form()
    N, r, m = M.shape
    if r > m:  # realize the transpose and transpose back (the dual form)
        A, B, C = _block_observer(alpha, np.transpose(M, (0, 2, 1)))
        return A.T, C.T, B.T, D
    A, B, C = _block_observer(alpha, M)
    return A, B, C, D


def _block_observer(alpha: np.ndarray, M: np.ndarray) -> tuple[np.ndarray, ...]:
    N, r, m = M.shape
    A = np.zeros((N * r, N * r))
    eye = np.eye(r)
    for k in range(N):
        A[k * r:(k + 1) * r, :r] = alpha[k] * eye
        if k + 1 < N:
            A[k * r:(k + 1) * r, (k + 1) * r:(k + 2) * r] = eye
    B = M.reshape(N * r, m)
    C = np.zeros((r, N * r))
    C[:, :r] = eye
    return A, B, C


def arma_to_scipy(model: ArmaModel) -> Any:
    """A shared-denominator model as a ``scipy.signal`` system.

    Parameters
    ----------
    model : ArmaModel
        The model.

    Returns
    -------
    scipy.signal.TransferFunction or scipy.signal.StateSpace
        SISO: the transfer function ``(D + M'(x)/d'(x))``; MIMO: the block canonical state
        space of the shared denominator (order ``N min(r, m)``, not minimal in general; the
        chapter IV minimal realization is :func:`equivsys.realize.realize`). Discrete with
        the model's ``dt`` (``True`` when unknown), continuous for domain "s".

    Examples
    --------
    >>> g = arma_to_scipy(ArmaModel([0.5], [1.0], dt=0.1, delay=2))   # 1 / (z^2 - .5 z)
    >>> g.num.tolist(), g.den.tolist()
    ([1.0], [1.0, -0.5, 0.0])
    """
    import scipy.signal

    kw = {} if model.domain == "s" else {"dt": model.dt if model.dt is not None else True}
    if model.r == 1 and model.m == 1:
        den, num = _numerators(model)
        b = np.trim_zeros(num[0][0], "f")
        return scipy.signal.TransferFunction(b if b.size else [0.0], den, **kw)
    return scipy.signal.StateSpace(*_block_realization(model), **kw)


# The thin interop methods of ArmaModel and StateSpace (and discretize / theoretical_arma with a
# foreign state space) call these; equivsys.models imports nothing from equivsys.
_models._INTEROP.update(
    arma_to_control=arma_to_control, arma_from_control=arma_from_control,
    arma_to_scipy=arma_to_scipy, state_space_to_control=state_space_to_control,
    state_space_to_scipy=state_space_to_scipy, as_state_space=as_state_space)
