"""The modes of a nominal model, in the coordinates an adaptive controller is built in.

:func:`nominal_modes` lists the modes of a nominal model -- an equivsys, python-control or
``scipy.signal`` system, continuous (discretized with a zero-order hold at ``dt``, the PHIGEN
of Table I-2) or discrete at ``dt`` -- as :mod:`equivsys.controller.for_model` numbers them for
``known_modes``; :func:`modal_form` gives the blocks of its design model.

**Modes.** The discrete model is put in real modal coordinates (:func:`~equivsys.realize.modal.
modal_coordinates`): one block per real pole, per complex pair, and per cluster of repeated
poles (a rigid body's double pole at z = 1 is one block). The blocks are numbered 1, 2, ... by
natural frequency ``|s|``, ``s = ln(z) / dt`` (a rigid body first), as :func:`nominal_modes`
lists them; ``known_modes`` picks among these numbers.

**Coordinates.** Each block is scaled (and a complex pair's block rotated, which keeps its
real Jordan form ``[[a, b], [-b, a]]``) so that its output matrix has orthogonal columns and
largest singular value 1: the block's states are in output units. The Kalman predictor of
eqs 5.1-5.9 puts its process noise ``rho_K I`` on the states and its measurement noise ``I``
on the outputs, so with states in output units its gain does not depend on the units of ``y``
(nor, for a real pole or a complex pair, on the coordinates the model came in).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from equivsys import systems
from equivsys.models import ArmaModel, StateSpace, discretize
from equivsys.realize import realize
from equivsys.realize.modal import modal_coordinates
from equivsys.supervise.assembly import Block

__all__ = ["NominalMode", "nominal_modes", "discrete_model", "modal_form", "positive_number",
           "named_error"]


@dataclass(frozen=True)
class NominalMode:
    """One mode of a nominal model in real modal coordinates.

    Parameters
    ----------
    number : int
        1-based number (the order of :func:`nominal_modes`: by natural frequency).
    z : ndarray of complex, shape (k,)
        The mode's discrete poles (k = 1: a real pole; 2: a complex pair or a double pole).
    omega : float
        Natural frequency ``|s|``, ``s = ln(z) / dt``, rad/s (0 for a rigid body).
    zeta : float
        Damping ratio ``-Re(s) / |s|`` (1 for a pole at s = 0).
    label : str
        ``"rigid body"``, ``"real pole"`` or ``"mode at W rad/s"``.
    """

    number: int
    z: np.ndarray
    omega: float
    zeta: float
    label: str



def positive_number(value: Any, name: str) -> float:
    """``value`` as a positive finite float, or a named error.

    Parameters
    ----------
    value : float
        The value given.
    name : str
        The argument's name, which starts the error message.

    Returns
    -------
    float

    Raises
    ------
    TypeError, ValueError
        Not a number (a bool is not one), or not positive and finite.

    Examples
    --------
    >>> positive_number(2, "dt")
    2.0
    """
    if isinstance(value, bool) or not isinstance(value, int | float | np.integer | np.floating):
        raise TypeError(f"{name}: expected a positive number, got {type(value).__name__}")
    v = float(value)
    if not (math.isfinite(v) and v > 0):
        raise ValueError(f"{name}: expected a positive finite number, got {value!r}")
    return v


def named_error(exc: Exception, name: str) -> Exception:
    """``exc`` as a TypeError or ValueError whose message starts with the argument's name.

    Parameters
    ----------
    exc : Exception
        The error raised below.
    name : str
        The argument it concerns.

    Returns
    -------
    TypeError or ValueError

    Examples
    --------
    >>> str(named_error(ValueError("expected > 0"), "mu"))
    'mu: expected > 0'
    """
    msg = str(exc)
    if not msg.startswith(name):
        msg = f"{name}: {msg}"
    return TypeError(msg) if isinstance(exc, TypeError) else ValueError(msg)


def discrete_model(model: Any, dt: float) -> StateSpace:
    """The nominal model at ``dt``: converted, checked and (when continuous) discretized.

    Parameters
    ----------
    model : StateSpace, ArmaModel, or a python-control or scipy.signal system
        The nominal model, strictly proper: continuous (discretized with a zero-order hold at
        ``dt``; every mode below the Nyquist frequency ``pi / dt``) or discrete with sample
        period ``dt`` (an ArmaModel is realized, chapter IV).
    dt : float
        Sample period, s.

    Returns
    -------
    StateSpace
        Discrete, sample period ``dt``.

    Raises
    ------
    TypeError, ValueError
        Not a system, a feed-through (D != 0), or a discrete model at another sample period;
        the message starts with ``model:`` or ``dt:``.

    Examples
    --------
    >>> from equivsys.systems import modal_plant
    >>> d = discrete_model(modal_plant([{"omega": 2.0, "zeta": 0.02, "b": 4.0, "h": 1.0}]), 0.05)
    >>> d.dt, d.n
    (0.05, 2)
    """
    if isinstance(model, ArmaModel):
        model = _arma_state_space(model)
    try:
        ss = systems.as_state_space(model, "model")
    except (TypeError, ValueError) as exc:
        raise named_error(exc, "model") from None
    if np.any(ss.L != 0.0):
        raise ValueError("model: has a direct feed-through (D != 0); the compensator of "
                         "eqs 6.6/6.7 and the sampled-data loop need a strictly proper model")
    if ss.dt is not None:
        if abs(float(ss.dt) - dt) > 1e-9 * dt:
            raise ValueError(f"dt: {dt:g} s, but the discrete model's sample period is "
                             f"{ss.dt:g} s; give the model's own period, or a continuous "
                             f"model to be discretized at dt")
        return ss
    s = ss.poles()
    fast = s[np.abs(s.imag) >= math.pi / dt]
    if fast.size:  # aliased by the sampling: the discrete model would misplace the mode
        w = float(np.max(np.abs(fast.imag)))
        raise ValueError(f"dt: {dt:g} s samples the model's mode at {w:.4g} rad/s at or above "
                         f"the Nyquist frequency pi / dt = {math.pi / dt:.4g} rad/s; sample "
                         f"faster than dt = {math.pi / w:.4g} s")
    try:
        return discretize(ss, dt)
    except ValueError as exc:
        raise ValueError(f"model: {exc}") from None


def _arma_state_space(model: ArmaModel) -> StateSpace:
    """A shared-denominator model's minimal realization (chapter IV, eqs 4.41-4.53)."""
    if model.domain == "z" and model.dt is None:
        raise ValueError("model: an ArmaModel with no sample period (dt=None); give it the "
                         "sample period dt")
    try:
        return realize(model).to_state_space()
    except (TypeError, ValueError, np.linalg.LinAlgError) as exc:
        raise ValueError(f"model: cannot realize the ArmaModel ({exc})") from None


def _blocks(Phi: np.ndarray) -> list[list[int]]:
    """The diagonal blocks of a block-diagonal matrix (connected, contiguous index runs)."""
    n = Phi.shape[0]
    tol = 1e-9 * max(1.0, float(np.max(np.abs(Phi))))
    out, start, reach = [], 0, 0
    for i in range(n):
        nz = np.flatnonzero((np.abs(Phi[i]) > tol) | (np.abs(Phi[:, i]) > tol))
        reach = max(reach, i, int(nz.max()) if nz.size else i)
        if reach == i:
            out.append(list(range(start, i + 1)))
            start = i + 1
    return out


def _orient(Phi_i: np.ndarray, H_i: np.ndarray) -> np.ndarray:
    """The similarity ``T`` that puts a block's states in output units (module docstring):
    ``H_i T`` has orthogonal columns, the largest of norm 1, and a positive sum; a complex
    pair's block ``[[a, b], [-b, a]]`` is only rotated and scaled, which keeps its form."""
    k = Phi_i.shape[0]
    smax = float(np.linalg.norm(H_i, 2))
    _, V = np.linalg.eigh(H_i.T @ H_i)
    V = V[:, ::-1]  # the principal direction first
    if k == 2 and np.linalg.det(V) < 0:
        V[:, 1] = -V[:, 1]
    pair = (k == 2 and Phi_i[0, 1] != 0.0
            and abs(Phi_i[0, 0] - Phi_i[1, 1]) <= 1e-12 * max(1.0, abs(Phi_i[0, 0]))
            and abs(Phi_i[0, 1] + Phi_i[1, 0]) <= 1e-12 * abs(Phi_i[0, 1]))
    if pair:  # exactly a rotation (det +1), which commutes with the block
        c, sn = V[0, 0], V[1, 0]
        V = np.array([[c, -sn], [sn, c]])
    if float(np.sum(H_i @ V[:, 0])) < 0:
        V = -V
    return V / smax


def modal_form(d: StateSpace) -> tuple[list[Block], list[NominalMode]]:
    """The discrete model as output-unit modal blocks, numbered by natural frequency.

    Parameters
    ----------
    d : StateSpace
        Discrete model (:func:`discrete_model`), ``n`` states.

    Returns
    -------
    blocks : list of Block
        One per mode (module docstring), states in output units, all ``known``.
    modes : list of NominalMode
        The same modes, numbered 1, 2, ... by natural frequency.

    Raises
    ------
    ValueError
        A mode does not reach the outputs (``model:`` ...).

    Examples
    --------
    >>> from equivsys.systems import modal_plant
    >>> osc = modal_plant([{"omega": 2.0, "zeta": 0.02, "b": 4.0, "h": 1.0}])
    >>> blocks, modes = modal_form(discrete_model(osc, 0.05))
    >>> round(float(np.linalg.norm(blocks[0].H, 2)), 12), modes[0].label
    (1.0, 'mode at 2 rad/s')
    """
    if d.dt is None:
        raise ValueError("d: expected a discrete model (discrete_model)")
    dt = float(d.dt)
    A, B, H, ok = modal_coordinates(d.A, d.B, d.H)
    groups = _blocks(A) if ok else [list(range(d.n))]
    raw = []
    for g in groups:
        Phi_i, G_i, H_i = A[np.ix_(g, g)], B[g], H[:, g]
        z = np.linalg.eigvals(Phi_i).astype(complex)
        s = np.log(z) / dt
        w = float(np.max(np.abs(s))) if ok else 0.0
        raw.append((w, g, Phi_i, G_i, H_i, z, s))
    if ok:
        raw.sort(key=lambda item: (item[0], item[1][0]))
    scale = max(1e-300, float(np.max(np.abs(H))))
    blocks, modes = [], []
    for number, (_, _, Phi_i, G_i, H_i, z, s) in enumerate(raw, 1):
        if float(np.max(np.abs(H_i))) <= 1e-12 * scale:
            raise ValueError(f"model: mode {number} (poles z = "
                             f"{np.round(z, 6).tolist()}) does not reach the outputs "
                             f"(unobservable); remove it from the model")
        T = _orient(Phi_i, H_i)
        Ti = np.linalg.inv(T)
        Phi_n, G_n, H_n = Ti @ Phi_i @ T, Ti @ G_i, H_i @ T
        zero = np.abs(s) * dt < 1e-6
        if not ok:  # no modal form: one block, its time scale from the slowest pole
            slow = np.abs(s)[np.abs(s) * dt >= 1e-6]
            label, zeta = "nominal model", float("nan")
            omega = float(np.min(slow)) if slow.size else 0.0
        elif np.all(zero):
            label, zeta, omega = "rigid body", 1.0, 0.0
        else:
            sm = s[np.argmax(np.abs(s))]
            omega = float(abs(sm))
            zeta = float(-sm.real / omega)
            label = "real pole" if np.all(np.abs(z.imag) == 0) and z.size == 1 else \
                f"mode at {omega:.4g} rad/s"
        modes.append(NominalMode(number, z, omega, zeta, label))
        blocks.append(Block(Phi_n, G_n, H_n, label, known=True))
    return blocks, modes


def nominal_modes(model: Any, dt: float) -> list[NominalMode]:
    """The modes of a nominal model, numbered as ``known_modes`` counts them.

    Parameters
    ----------
    model : StateSpace, ArmaModel, or a python-control or scipy.signal system
        The nominal model, continuous (discretized with a zero-order hold at ``dt``) or
        discrete with sample period ``dt``.
    dt : float
        Sample period, s.

    Returns
    -------
    list of NominalMode
        By natural frequency, a rigid body first.

    Examples
    --------
    >>> from equivsys.systems import modal_plant
    >>> sys = modal_plant([{"omega": 3.0, "zeta": 0.1, "b": 1.0, "h": 1.0},
    ...                    {"omega": 0.0, "zeta": 0.0, "b": 1.0, "h": 1.0}])
    >>> [(m.number, m.label, round(m.omega, 3)) for m in nominal_modes(sys, 0.05)]
    [(1, 'rigid body', 0.0), (2, 'mode at 3 rad/s', 3.0)]
    """
    dt = positive_number(dt, "dt")
    return modal_form(discrete_model(model, dt))[1]
