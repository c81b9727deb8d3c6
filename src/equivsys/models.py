"""Models: shared-denominator MIMO transfer functions, state-space systems, ZOH discretization.

Implements the ARMA conventions of chapter II, the polynomial product of eq 2.65, the error
measure of eqs 3.6-3.8, the theoretical coefficients of chapter III and the polynomial-matrix
form of chapter IV:

* :class:`ArmaModel` -- the identifiers' MIMO ARMA model with one denominator shared by all
  outputs (eqs 2.25/2.28, 2.64)::

      y_l(k) = sum_i alpha[i-1] y_l(k-i) + sum_i sum_j beta[i-1, l, j] u_j(k-i)
      H(z)   = (B_1 z^-1 + ... + B_nb z^-nb) / (1 - alpha_1 z^-1 - ... - alpha_n z^-n)

  and the polynomial-matrix form of chapter IV, ``M(x) / d(x)`` with
  ``d(x) = x^n + a_1 x^(n-1) + ... + a_n`` and ``M(x) = M_1 x^(n-1) + ... + M_n``; the mapping
  is ``a_i = -alpha_i`` and ``M_i = B_i`` (eq 4.2 with both sides multiplied by z^n). Beyond
  the thesis's structure (one sample of delay, no feed-through) a model may carry a direct
  (lag-0) term ``D`` and a longer input delay ``d``:
  ``H(z) = (D + B_1 z^-d + ... + B_nb z^-(d+nb-1)) / (1 - alpha_1 z^-1 - ... - alpha_n z^-n)``;
  :meth:`ArmaModel.proper_form` turns that into ``D + M(z)/d(z)`` for chapter IV.
* :class:`StateSpace` -- ``x' = A x + B u`` (continuous, ``dt is None``) or
  ``x(k+1) = A x(k) + B u(k)`` (discrete), ``y = H x + L u``.
* :func:`discretize` -- exact zero-order hold (PHIGEN of Table I-2).
* :func:`theoretical_arma` -- the exact ARMA coefficients of a discrete plant (the theory
  columns of chapter III, e.g. Table 3.2).
* :func:`combine_denominators` -- the polynomial product of eq 2.65.
* :func:`parameter_error` -- the normalized total parameter error e_p of eqs 3.6/3.7.

This module imports nothing else from equivsys. A model's minimal state-space realization
(chapter IV) is :func:`equivsys.realize.realize`; the conversions to and from python-control and
scipy behind the ``to_control``/``from_control``/``to_scipy`` methods live in
:mod:`equivsys.systems`, which registers them here (``_INTEROP``) when imported.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any, Literal

import numpy as np
import scipy.linalg
from numpy.typing import ArrayLike

__all__ = [
    "ArmaModel",
    "StateSpace",
    "discretize",
    "theoretical_arma",
    "combine_denominators",
    "parameter_error",
    "MAX_DELAY",
]

#: Largest input delay of an :class:`ArmaModel`, in samples (its proper form stores
#: ``delay + n_beta - 1`` numerator matrices, so a model file cannot ask for terabytes).
MAX_DELAY = 1_000_000


#: The conversions to and from python-control and scipy used by the ``to_control`` /
#: ``from_control`` / ``to_scipy`` methods and by :func:`discretize` and
#: :func:`theoretical_arma` for foreign state spaces. They live in :mod:`equivsys.systems`,
#: which installs them here when it is imported (``import equivsys`` imports it): this module
#: imports nothing else from equivsys.
_INTEROP: dict[str, Callable[..., Any]] = {}


def _interop(name: str) -> Callable[..., Any]:
    try:
        return _INTEROP[name]
    except KeyError:  # pragma: no cover - equivsys/__init__ imports equivsys.systems
        raise RuntimeError(f"{name}: import equivsys.systems for the python-control and "
                           "scipy conversions") from None


def _is_scalar(x: object) -> bool:
    """``np.isscalar`` without narrowing the type of ``x`` (for the type checker)."""
    return bool(np.isscalar(x))


def _finite_array(value, name: str, ndim: int | None = None, dtype=float) -> np.ndarray:
    """Return ``value`` as a new finite float array, or raise naming ``name``."""
    if np.iscomplexobj(value):
        raise TypeError(f"{name}: expected real numbers, got complex values")
    try:
        arr = np.array(value, dtype=dtype, copy=True)
    except (TypeError, ValueError) as exc:
        got = type(value).__name__
        raise TypeError(f"{name}: expected a real numeric array, got {got}") from exc
    if ndim is not None and arr.ndim != ndim:
        raise ValueError(f"{name}: expected a {ndim}-d array, got shape {arr.shape}")
    if not np.all(np.isfinite(arr)):
        raise ValueError(f"{name}: entries must be finite")
    return arr


#: The nested lists of a model file (:meth:`ArmaModel.to_dict`): entry to its axes.
_FILE_LAYOUT = {"alpha": ("n",), "beta": ("n_beta", "r", "m"), "direct": ("r", "m")}


def _json_type(v: object) -> str:
    """What a JSON value is, for a message (``a string ('0.5')``, ``null``)."""
    if v is None:
        return "null"
    if isinstance(v, bool):
        return f"a boolean ({str(v).lower()})"
    if isinstance(v, str):
        return f"a string ({v[:20]!r})"
    if isinstance(v, int | float):
        return "a number"
    if isinstance(v, list | tuple):
        return "a list"
    if isinstance(v, dict):
        return "a table"
    return type(v).__name__


def _as_float(v: int | float) -> float:
    """``float(v)``; an integer beyond the doubles is inf."""
    try:
        return float(v)
    except OverflowError:
        return math.inf if v > 0 else -math.inf


def _nested_numbers(value: object, name: str, axes: tuple[str, ...]) -> np.ndarray:
    """``value`` as a float array of ``len(axes)`` dimensions: exactly that many levels of
    lists, finite JSON numbers at the bottom, rectangular; else one ValueError naming the entry
    by its index and the type expected."""
    depth = len(axes)
    want = f"{depth} levels of lists of numbers ({' x '.join(axes)})" if depth > 1 else \
        f"a list of numbers ({axes[0]})"
    stack: list[tuple[object, str, int]] = [(value, "", 0)]
    while stack:
        v, where, level = stack.pop()
        if level == depth:
            if isinstance(v, bool) or not isinstance(v, int | float):
                raise ValueError(f"{name}{where}: expected a number, got {_json_type(v)}")
            x = _as_float(v)
            if not math.isfinite(x):
                raise ValueError(f"{name}{where}: expected a finite number, got {x}")
            continue
        if not isinstance(v, list | tuple):
            raise ValueError(f"{name}{where}: expected {want}, got {_json_type(v)}")
        stack.extend((x, f"{where}[{i}]", level + 1) for i, x in reversed(list(enumerate(v))))
    try:
        return np.array(value, dtype=float)
    except ValueError:
        raise ValueError(f"{name}: expected {want} of equal lengths, got lists of different "
                         "lengths") from None


class ArmaModel:
    """MIMO discrete transfer function with one shared denominator (eq 2.64).

    ``y_l(k) = sum_i alpha_i y_l(k-i) + sum_j D[l, j] u_j(k)
    + sum_i sum_j beta[i-1, l, j] u_j(k - delay - i + 1)``: the thesis's structure is
    ``delay = 1`` without a direct term (eqs 2.25/2.28).

    Parameters
    ----------
    alpha : array_like, shape (n,)
        Denominator coefficients in the thesis's sign convention: ``alpha[i-1]`` multiplies
        ``y(k-i)`` in the predictor, so ``d(z) = z^n - alpha_1 z^(n-1) - ... - alpha_n``.
    beta : array_like, shape (n_beta, r, m)
        Numerator matrices, ``beta[i-1] = B_i`` (r x m, row = output, column = input),
        ``1 <= n_beta <= n``. A 1-d array of length n_beta is read as a SISO numerator.
    dt : float, optional
        Sample period in seconds (informational; propagated to realizations).
    domain : {"z", "s"}
        ``"z"`` (default) for the identifiers' discrete models; ``"s"`` for the continuous
        polynomial form of the chapter IV examples (the algebra is identical, only the
        stability region differs).
    direct : array_like, shape (r, m), optional
        Direct (lag-0) numerator matrix ``D`` (default none: zero). In the s domain it is the
        feed-through ``D`` of ``D + M(s)/d(s)``.
    delay : int
        Input delay of ``B_1`` in samples, 1 to :data:`MAX_DELAY` (default 1, the thesis's
        unit delay); ``B_i`` multiplies ``u(k - delay - i + 1)``. z domain only.

    Examples
    --------
    >>> m = ArmaModel([0.9048], [0.3807], dt=0.2)
    >>> (m.n, m.r, m.m)
    (1, 1, 1)
    >>> float(m.poles()[0].real)
    0.9048
    >>> g = ArmaModel([0.5], [1.0], direct=[[2.0]], delay=2)   # (2 + z^-2) / (1 - .5 z^-1)
    >>> complex(g.evaluate(1.0)[0, 0])
    (6+0j)
    """

    def __init__(self, alpha: ArrayLike, beta: ArrayLike, dt: float | None = None,
                 domain: Literal["z", "s"] = "z", *, direct: ArrayLike | None = None,
                 delay: int = 1) -> None:
        alpha = _finite_array(alpha, "alpha", ndim=1)
        if alpha.size < 1:
            raise ValueError("alpha: expected at least one coefficient (order n >= 1)")
        beta = _finite_array(beta, "beta")
        if beta.ndim == 1:
            beta = beta.reshape(-1, 1, 1)
        if beta.ndim != 3:
            raise ValueError(f"beta: expected shape (n_beta, r, m), got {beta.shape}")
        if not 1 <= beta.shape[0] <= alpha.size:
            raise ValueError(
                f"beta: numerator order {beta.shape[0]} must be between 1 and n = {alpha.size}"
            )
        if beta.shape[1] < 1 or beta.shape[2] < 1:
            raise ValueError(f"beta: r and m must be >= 1, got shape {beta.shape}")
        if domain not in ("z", "s"):
            raise ValueError(f"domain: expected 'z' or 's', got {domain!r}")
        if dt is not None and not (np.isfinite(dt) and dt > 0):
            raise ValueError(f"dt: expected a positive sample period, got {dt!r}")
        if isinstance(delay, bool) or not isinstance(delay, int | np.integer) or \
                not 1 <= delay <= MAX_DELAY:
            raise ValueError(f"delay: expected an integer number of samples from 1 to "
                             f"{MAX_DELAY}, got {delay!r}")
        if delay != 1 and domain == "s":
            raise ValueError("delay: an input delay is a z-domain notion; use delay=1 with "
                             "domain='s'")
        if direct is None:
            D: np.ndarray = np.zeros(beta.shape[1:])
        else:
            D = _finite_array(direct, "direct")
            if D.ndim == 0 and beta.shape[1:] == (1, 1):
                D = D.reshape(1, 1)
            if D.shape != beta.shape[1:]:
                raise ValueError(f"direct: expected shape {beta.shape[1:]} (r, m) like beta, "
                                 f"got {D.shape}")
        self._alpha = alpha
        self._beta = beta
        self._direct = D
        for a in (self._alpha, self._beta, self._direct):
            a.flags.writeable = False
        self.dt = None if dt is None else float(dt)
        self.domain = domain
        self.delay = int(delay)

    # -- construction ------------------------------------------------------------------------
    @classmethod
    def from_polynomial(cls, a, M, domain: Literal["z", "s"] = "z", dt: float | None = None):
        """Build from the polynomial-matrix form ``M(x)/d(x)`` of chapter IV (eq 4.2).

        Parameters
        ----------
        a : array_like, shape (n,)
            Monic denominator coefficients a_1..a_n of ``d(x) = x^n + a_1 x^(n-1) + ... + a_n``.
        M : array_like, shape (n, r, m)
            Numerator matrices, ``M[k-1]`` multiplies ``x^(n-k)``.
        domain : {"z", "s"}
            Polynomial variable.
        dt : float, optional
            Sample period for a z-domain model.

        Returns
        -------
        ArmaModel
            ``alpha = -a``, ``beta = M``.

        Examples
        --------
        >>> m = ArmaModel.from_polynomial([5.0, 6.0], [[[1.0]], [[2.0]]], domain="s")
        >>> m.alpha.tolist(), m.domain
        ([-5.0, -6.0], 's')
        """
        a = _finite_array(a, "a", ndim=1)
        return cls(-a, M, dt=dt, domain=domain)

    # -- properties --------------------------------------------------------------------------
    @property
    def alpha(self) -> np.ndarray:
        """Denominator coefficients, shape (n,) (read-only view)."""
        return self._alpha

    @property
    def beta(self) -> np.ndarray:
        """Numerator matrices, shape (n_beta, r, m) (read-only view)."""
        return self._beta

    @property
    def direct(self) -> np.ndarray:
        """Direct (lag-0) numerator matrix ``D``, shape (r, m) (read-only view; zero if none)."""
        return self._direct

    @property
    def has_direct(self) -> bool:
        """True when the direct term ``D`` is not zero."""
        return bool(np.any(self._direct != 0.0))

    @property
    def n(self) -> int:
        """Denominator order."""
        return self._alpha.size

    @property
    def n_beta(self) -> int:
        """Numerator order."""
        return self._beta.shape[0]

    @property
    def r(self) -> int:
        """Number of outputs."""
        return self._beta.shape[1]

    @property
    def m(self) -> int:
        """Number of inputs."""
        return self._beta.shape[2]

    @property
    def a(self) -> np.ndarray:
        """Monic denominator coefficients a_1..a_n (``a = -alpha``), shape (n,)."""
        return -self._alpha

    @property
    def M(self) -> np.ndarray:
        """Numerator matrices padded to order n, shape (n, r, m) (``M_k = B_k``).

        Defined for the thesis's structure (unit delay, no direct term); a model with a direct
        term or a longer delay raises ``ValueError`` here: use :meth:`proper_form`.
        """
        if self.delay != 1 or self.has_direct:
            raise ValueError("model: M is the numerator of the unit-delay form without a "
                             f"direct term; this model has delay {self.delay}"
                             f"{' and a direct term' if self.has_direct else ''}: use "
                             "proper_form()")
        out = np.zeros((self.n, self.r, self.m))
        out[: self.n_beta] = self._beta
        return out

    @property
    def lags(self) -> int:
        """Number of past samples a prediction needs, ``max(n, delay + n_beta - 1)``."""
        return max(self.n, self.delay + self.n_beta - 1)

    def proper_form(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """The model as ``D + M'(x)/d'(x)`` with a strictly proper part of order N.

        ``N = max(n, delay + n_beta - 1)``; ``d'(x) = x^(N-n) d(x)`` (the delay adds poles at
        the origin) and ``M'_k = B'_k + alpha'_k D`` where ``B'`` is ``beta`` shifted by
        ``delay - 1`` lags and ``alpha'`` is ``alpha`` padded with zeros to N.

        Returns
        -------
        alpha : ndarray, shape (N,)
            Denominator of order N, thesis sign convention.
        M : ndarray, shape (N, r, m)
            Numerator matrices of the strictly proper part, ``M[k-1]`` multiplies x^(N-k).
        D : ndarray, shape (r, m)
            Feed-through.

        Examples
        --------
        >>> alpha, M, D = ArmaModel([0.5], [1.0], direct=[[2.0]]).proper_form()
        >>> alpha.tolist(), M.ravel().tolist(), D.tolist()   # 2 + 2 / (z - .5)
        ([0.5], [2.0], [[2.0]])
        """
        N = self.lags
        alpha = np.zeros(N)
        alpha[: self.n] = self._alpha
        B = np.zeros((N, self.r, self.m))
        B[self.delay - 1: self.delay - 1 + self.n_beta] = self._beta
        D = np.array(self._direct)
        return alpha, B + alpha[:, None, None] * D, D

    def denominator(self) -> np.ndarray:
        """Coefficients ``[1, a_1, ..., a_n]`` of d(x), highest power first."""
        return np.concatenate(([1.0], -self._alpha))

    def poles(self) -> np.ndarray:
        """Roots of the shared denominator d(x), shape (n,), complex.

        The origin poles a delay > 1 adds (see :meth:`proper_form`) are not included.
        """
        return np.roots(self.denominator()).astype(complex)

    def is_stable(self) -> bool:
        """True when every pole lies in the stability region of the model's domain."""
        p = self.poles()
        if self.domain == "z":
            return bool(np.all(np.abs(p) < 1.0))
        return bool(np.all(p.real < 0.0))

    def evaluate(self, x: ArrayLike) -> np.ndarray:
        """Transfer matrix ``D + M'(x)/d'(x)`` at complex points ``x``.

        Parameters
        ----------
        x : array_like of complex
            Points of the model's domain (z or s).

        Returns
        -------
        ndarray, shape ``x.shape + (r, m)``
            Complex response.

        Examples
        --------
        >>> m = ArmaModel([0.5], [1.0])
        >>> complex(m.evaluate(1.0)[0, 0])
        (2+0j)
        """
        x = np.asarray(x, dtype=complex)
        alpha, M, D = self.proper_form()
        N = alpha.size
        d = np.polyval(np.concatenate(([1.0], -alpha)), x)
        num = np.zeros(x.shape + (self.r, self.m), dtype=complex)
        for k in range(N):
            if np.any(M[k] != 0.0):
                num += M[k] * (x ** (N - 1 - k))[..., None, None]
        return num / d[..., None, None] + D

    def frequency_response(self, omega: ArrayLike) -> np.ndarray:
        """Response at ``z = exp(j omega dt)`` (z domain, ``dt`` default 1) or ``s = j omega``.

        Parameters
        ----------
        omega : array_like
            Frequencies in rad/s (rad/sample when ``dt`` is None).

        Returns
        -------
        ndarray, shape (len(omega), r, m)
            Complex response.
        """
        omega = np.asarray(omega, dtype=float)
        if self.domain == "s":
            return self.evaluate(1j * omega)
        return self.evaluate(np.exp(1j * omega * (self.dt or 1.0)))

    def parameters(self) -> np.ndarray:
        """Flat parameter vector ``[alpha, beta.ravel()]`` (then ``direct.ravel()`` if any).

        Returns
        -------
        ndarray, shape (n + n_beta r m,) or (n + n_beta r m + r m,)
            The coefficients.
        """
        parts = [self._alpha, self._beta.ravel()]
        if self.has_direct:
            parts.append(self._direct.ravel())
        return np.concatenate(parts)

    # -- plain-data form (model files) -------------------------------------------------------
    def to_dict(self) -> dict:
        """The model as JSON-ready plain data (read back by :meth:`from_dict`).

        Returns
        -------
        dict
            ``format``, ``version``, ``alpha`` (n), ``beta`` (n_beta x r x m nested lists),
            ``direct`` (r x m, or None), ``delay``, ``dt`` (s, or None), ``domain``.

        Examples
        --------
        >>> d = ArmaModel([0.9], [0.4], dt=0.2).to_dict()
        >>> d["alpha"], d["beta"], d["delay"]
        ([0.9], [[[0.4]]], 1)
        """
        return {"format": "equivsys-arma", "version": 1, "domain": self.domain,
                "dt": self.dt, "delay": self.delay, "alpha": self._alpha.tolist(),
                "beta": self._beta.tolist(),
                "direct": self._direct.tolist() if self.has_direct else None}

    @classmethod
    def from_dict(cls, d: Any) -> ArmaModel:
        """Rebuild a model from :meth:`to_dict` data, every entry checked.

        Parameters
        ----------
        d : dict
            Plain data as written by :meth:`to_dict` (e.g. read from a ``model.json``).

        Returns
        -------
        ArmaModel
            The model.

        Raises
        ------
        ValueError
            A missing or malformed entry; the message names it and the type expected, down
            to the index of a coefficient (``model.beta[0][1][0]: expected a number, got a
            string``). ``alpha`` is a list of n numbers, ``beta`` three levels of lists
            (n_beta x r x m), ``direct`` two (r x m) or null, ``dt`` a positive number or
            null, ``delay`` and ``version`` integers: a string, a boolean, NaN, an infinity or
            a list of the wrong depth is refused.

        Examples
        --------
        >>> m = ArmaModel.from_dict(ArmaModel([0.9], [0.4], dt=0.2).to_dict())
        >>> m.alpha.tolist(), m.dt
        ([0.9], 0.2)
        """
        if not isinstance(d, dict):
            raise ValueError(f"model: expected a table (dict), got {type(d).__name__}")
        if d.get("format") != "equivsys-arma":
            raise ValueError(f"model.format: expected 'equivsys-arma', got {d.get('format')!r}")
        version = d.get("version")
        if isinstance(version, bool) or not isinstance(version, int) or version != 1:
            raise ValueError(f"model.version: expected the integer 1, got {version!r}")
        for key in ("alpha", "beta"):
            if key not in d:
                raise ValueError(f"model.{key}: missing")
        kw = {}
        for key, layout in _FILE_LAYOUT.items():
            value = d.get(key)
            if value is None and key == "direct":
                continue
            kw[key] = _nested_numbers(value, f"model.{key}", layout)
        dt = d.get("dt")
        if dt is not None and (isinstance(dt, bool) or not isinstance(dt, int | float)):
            raise ValueError(f"model.dt: expected a number or null, got {_json_type(dt)}")
        if dt is not None and not math.isfinite(_as_float(dt)):
            raise ValueError(f"model.dt: expected a positive sample period, got "
                             f"{_as_float(dt)}")
        delay = d.get("delay", 1)
        if isinstance(delay, bool) or not isinstance(delay, int):
            raise ValueError(f"model.delay: expected an integer, got {delay!r}")
        try:
            return cls(kw["alpha"], kw["beta"], dt=dt, domain=d.get("domain", "z"),
                       direct=kw.get("direct"), delay=delay)
        except (TypeError, ValueError) as exc:
            raise ValueError(f"model.{exc}") from None

    # -- python-control and scipy (equivsys.systems) -----------------------------------------
    def to_control(self) -> Any:
        """The model as a python-control ``TransferFunction`` (discrete, with ``dt``).

        Returns
        -------
        control.TransferFunction
            r x m, ``dt = model.dt`` (``True`` when unknown; continuous for domain "s").

        Examples
        --------
        >>> tf = ArmaModel([0.5], [1.0], dt=0.1).to_control()
        >>> tf.dt
        0.1
        """
        return _interop("arma_to_control")(self)

    @classmethod
    def from_control(cls, sys: Any, n_beta: int | None = None) -> ArmaModel:
        """A python-control or scipy system as a shared-denominator model.

        Parameters
        ----------
        sys : control.TransferFunction, control.StateSpace, scipy.signal.dlti or StateSpace
            A transfer function (the denominators are combined into one shared denominator)
            or a discrete state space (its exact ARMA form, :func:`theoretical_arma`).
        n_beta : int, optional
            Numerator order for a state space (default its order).

        Returns
        -------
        ArmaModel
            Same transfer matrix; a non-zero feed-through becomes the direct term.

        Examples
        --------
        >>> import control
        >>> ArmaModel.from_control(control.tf([1.0], [1.0, -0.5], 0.1)).alpha.tolist()
        [0.5]
        """
        return _interop("arma_from_control")(sys, n_beta=n_beta)

    def to_scipy(self) -> Any:
        """The model as a ``scipy.signal`` discrete system.

        Returns
        -------
        scipy.signal.dlti
            A ``TransferFunction`` when SISO (``StateSpace`` for MIMO: the block canonical form
            of the shared denominator, order ``N min(r, m)``); ``dt = model.dt`` (1 when
            unknown). Continuous (``lti``) for domain "s".

        Examples
        --------
        >>> ArmaModel([0.5], [1.0], dt=0.1).to_scipy().den.tolist()
        [1.0, -0.5]
        """
        return _interop("arma_to_scipy")(self)

    def __repr__(self) -> str:
        extra = ""
        if self.delay != 1:
            extra += f", delay={self.delay}"
        if self.has_direct:
            extra += ", direct"
        return (
            f"ArmaModel(n={self.n}, n_beta={self.n_beta}, r={self.r}, m={self.m}, "
            f"domain={self.domain!r}, dt={self.dt}{extra})"
        )


@dataclass(frozen=True)
class StateSpace:
    """Linear time-invariant system ``x' = A x + B u, y = H x + L u``.

    Parameters
    ----------
    A : array_like, shape (n, n)
        Dynamics matrix (``Phi`` when discrete).
    B : array_like, shape (n, m)
        Input matrix (``Gamma`` when discrete).
    H : array_like, shape (r, n)
        Output matrix.
    L : array_like, shape (r, m), optional
        Direct feed-through, zero by default.
    dt : float, optional
        Sample period in seconds; ``None`` means continuous time.

    Examples
    --------
    >>> ss = StateSpace([[-0.5]], [[2.0]], [[1.0]])
    >>> (ss.n, ss.m, ss.r, ss.is_discrete)
    (1, 1, 1, False)
    """

    A: np.ndarray
    B: np.ndarray
    H: np.ndarray
    L: np.ndarray | None = None
    dt: float | None = None

    def __post_init__(self):
        A = _finite_array(self.A, "A", ndim=2)
        if A.shape[0] != A.shape[1] or A.shape[0] < 1:
            raise ValueError(f"A: expected a square (n, n) matrix with n >= 1, got {A.shape}")
        n = A.shape[0]
        B = _finite_array(self.B, "B")
        if B.ndim == 1:
            B = B.reshape(n, -1) if B.size % n == 0 and B.size else B
        if B.ndim != 2 or B.shape[0] != n:
            raise ValueError(f"B: expected shape ({n}, m), got {np.shape(self.B)}")
        H = _finite_array(self.H, "H")
        if H.ndim == 1:
            H = H.reshape(1, -1)
        if H.ndim != 2 or H.shape[1] != n:
            raise ValueError(f"H: expected shape (r, {n}), got {np.shape(self.H)}")
        if self.L is None:
            L = np.zeros((H.shape[0], B.shape[1]))
        else:
            L = _finite_array(self.L, "L")
            if L.shape != (H.shape[0], B.shape[1]):
                raise ValueError(f"L: expected shape {(H.shape[0], B.shape[1])}, got {L.shape}")
        if self.dt is not None and not (np.isfinite(self.dt) and self.dt > 0):
            raise ValueError(f"dt: expected a positive sample period or None, got {self.dt!r}")
        for name, val in (("A", A), ("B", B), ("H", H), ("L", L)):
            val.flags.writeable = False
            object.__setattr__(self, name, val)
        if self.dt is not None:
            object.__setattr__(self, "dt", float(self.dt))

    @property
    def n(self) -> int:
        """Number of states."""
        return self.A.shape[0]

    @property
    def m(self) -> int:
        """Number of inputs."""
        return self.B.shape[1]

    @property
    def r(self) -> int:
        """Number of outputs."""
        return self.H.shape[0]

    @property
    def is_discrete(self) -> bool:
        """True for a sampled-data model (``dt`` set)."""
        return self.dt is not None

    def poles(self) -> np.ndarray:
        """Eigenvalues of A, shape (n,), complex."""
        return np.linalg.eigvals(self.A).astype(complex)

    def evaluate(self, x: ArrayLike) -> np.ndarray:
        """Transfer matrix ``H (xI - A)^-1 B + L`` at complex points.

        Parameters
        ----------
        x : array_like of complex
            Points (s or z).

        Returns
        -------
        ndarray, shape ``x.shape + (r, m)``
            Complex response.
        """
        x = np.atleast_1d(np.asarray(x, dtype=complex))
        out = np.empty(x.shape + (self.r, self.m), dtype=complex)
        eye = np.eye(self.n)
        for idx, xv in np.ndenumerate(x):
            out[idx] = self.H @ np.linalg.solve(xv * eye - self.A, self.B) + self.L
        return out

    def frequency_response(self, omega: ArrayLike) -> np.ndarray:
        """Response at ``s = j omega`` (continuous) or ``z = exp(j omega dt)``.

        Parameters
        ----------
        omega : array_like
            Frequencies in rad/s.

        Returns
        -------
        ndarray, shape (len(omega), r, m)
            Complex response.
        """
        omega = np.asarray(omega, dtype=float)
        if self.dt is None:
            return self.evaluate(1j * omega)
        return self.evaluate(np.exp(1j * omega * self.dt))

    # -- python-control and scipy (equivsys.systems) -----------------------------------------
    def to_control(self) -> Any:
        """The system as a python-control ``StateSpace`` (``dt`` 0 when continuous).

        Returns
        -------
        control.StateSpace
            ``(A, B, H, L)`` with the same sample period.

        Examples
        --------
        >>> StateSpace([[-1.0]], [[1.0]], [[1.0]]).to_control().dt
        0
        """
        return _interop("state_space_to_control")(self)

    @classmethod
    def from_control(cls, sys: Any) -> StateSpace:
        """A python-control or scipy state space (continuous or discrete) as a StateSpace.

        Parameters
        ----------
        sys : control.StateSpace or scipy.signal.StateSpace (lti or dlti)
            The system; ``C`` becomes ``H`` and ``D`` becomes ``L``.

        Returns
        -------
        StateSpace
            Same matrices; ``dt`` None for a continuous system.

        Examples
        --------
        >>> import scipy.signal
        >>> StateSpace.from_control(scipy.signal.dlti([[0.5]], [[1.0]], [[1.0]], [[2.0]],
        ...                                           dt=0.1)).L.tolist()
        [[2.0]]
        """
        return _interop("as_state_space")(sys, "sys")

    def to_scipy(self) -> Any:
        """The system as a ``scipy.signal.StateSpace`` (``lti``, or ``dlti`` when discrete).

        Returns
        -------
        scipy.signal.StateSpace
            ``(A, B, H, L)``, with ``dt`` when discrete.

        Examples
        --------
        >>> StateSpace([[0.5]], [[1.0]], [[1.0]], dt=0.1).to_scipy().dt
        0.1
        """
        return _interop("state_space_to_scipy")(self)


def discretize(ss: StateSpace, dt: float) -> StateSpace:
    """Exact zero-order-hold discretization (PHIGEN of Table I-2; Appendix I).

    ``Phi = e^(A dt)`` and ``Gamma = int_0^dt e^(A s) ds B``, both from one matrix exponential
    of ``[[A, B], [0, 0]] dt``.

    Parameters
    ----------
    ss : StateSpace
        Continuous system (``ss.dt is None``); a continuous python-control or scipy state
        space is accepted too (its feed-through carried as ``L``).
    dt : float
        Sample period in seconds, > 0.

    Returns
    -------
    StateSpace
        ``StateSpace(Phi, Gamma, H, L, dt=dt)``.

    Examples
    --------
    >>> d = discretize(StateSpace([[-0.5]], [[2.0]], [[1.0]]), 0.2)
    >>> round(float(d.A[0, 0]), 6), round(float(d.B[0, 0]), 6)
    (0.904837, 0.38065)
    """
    if not isinstance(ss, StateSpace):
        ss = _interop("as_state_space")(ss, "ss")
    if ss.is_discrete:
        raise ValueError("ss: expected a continuous system (dt is None)")
    if not (_is_scalar(dt) and np.isfinite(dt) and dt > 0):
        raise ValueError(f"dt: expected a positive finite sample period, got {dt!r}")
    n, m = ss.n, ss.m
    aug = np.zeros((n + m, n + m))
    aug[:n, :n] = ss.A
    aug[:n, n:] = ss.B
    with np.errstate(over="ignore", invalid="ignore"):
        E = scipy.linalg.expm(aug * dt)
    if not np.all(np.isfinite(E)):
        raise ValueError(f"ss: the matrix exponential of [[A, B], [0, 0]] dt overflowed "
                         f"(dt = {dt}, max |A| = {np.max(np.abs(ss.A)):.3g})")
    return StateSpace(E[:n, :n], E[:n, n:], ss.H, ss.L, dt=float(dt))


def theoretical_arma(ss_discrete: StateSpace, n_beta: int | None = None) -> ArmaModel:
    """Exact ARMA coefficients of a discrete plant (the theory columns of chapter III).

    Denominator from ``det(zI - Phi)``; numerator from the Markov parameters ``M_i = H
    Phi^(i-1) Gamma``: ``B_i = M_i - sum_{j<i} alpha_j M_(i-j) - alpha_i L``, i = 1..n, and a
    feed-through ``L`` becomes the direct term (``D = L``).

    Parameters
    ----------
    ss_discrete : StateSpace
        Discrete system (a discrete python-control or scipy state space is accepted too).
    n_beta : int, optional
        Numerator order to return (default n). Coefficients beyond n_beta are dropped.

    Returns
    -------
    ArmaModel
        Order n = ``ss_discrete.n``, shared denominator, ``beta`` of shape (n_beta, r, m),
        ``direct = L`` when the plant has a feed-through.

    Examples
    --------
    >>> d = discretize(StateSpace([[-0.5]], [[2.0]], [[1.0]]), 0.2)
    >>> m = theoretical_arma(d)
    >>> round(float(m.alpha[0]), 4), round(float(m.beta[0, 0, 0]), 4)
    (0.9048, 0.3807)
    """
    if not isinstance(ss_discrete, StateSpace):
        ss_discrete = _interop("as_state_space")(ss_discrete, "ss_discrete")
    if not ss_discrete.is_discrete:
        raise ValueError("ss_discrete: expected a discrete system (dt set); use discretize()")
    Phi, Gam, H, L = ss_discrete.A, ss_discrete.B, ss_discrete.H, ss_discrete.L
    n = ss_discrete.n
    n_beta = n if n_beta is None else int(n_beta)
    if not 1 <= n_beta <= n:
        raise ValueError(f"n_beta: expected 1 <= n_beta <= {n}, got {n_beta}")
    c = np.real(np.poly(Phi))  # [1, c1, ..., cn], d(z) = z^n + c1 z^(n-1) + ...
    alpha = -c[1:]
    markov = np.empty((n, ss_discrete.r, ss_discrete.m))
    P = Gam.copy()
    for i in range(n):
        markov[i] = H @ P
        P = Phi @ P
    beta = np.empty_like(markov)
    for i in range(n):
        acc = markov[i].copy()
        for j in range(i):
            acc -= alpha[j] * markov[i - 1 - j]
        beta[i] = acc - alpha[i] * L
    direct = L if np.any(L != 0.0) else None
    return ArmaModel(alpha, beta[:n_beta], dt=ss_discrete.dt, direct=direct)


def combine_denominators(alpha_fixed: ArrayLike, alpha_inc: ArrayLike) -> np.ndarray:
    """Combined denominator of eq 2.65: ``(1 - sum a*_i z^-i)(1 - sum a_f z^-f)``.

    Parameters
    ----------
    alpha_fixed : array_like, shape (n,)
        Known (fixed) coefficients.
    alpha_inc : array_like, shape (p,)
        Incremental coefficients.

    Returns
    -------
    ndarray, shape (n + p,)
        The combined ``alpha'`` in the thesis's sign convention.

    Examples
    --------
    >>> combine_denominators([0.5], [0.25]).tolist()
    [0.75, -0.125]
    """
    af = _finite_array(alpha_fixed, "alpha_fixed", ndim=1)
    ai = _finite_array(alpha_inc, "alpha_inc", ndim=1)
    prod = np.polymul(np.concatenate(([1.0], -af)), np.concatenate(([1.0], -ai)))
    return -np.asarray(prod[1:], dtype=float)


def parameter_error(estimate: ArrayLike, truth: ArrayLike, *,
                    method: Literal["rss", "sum_abs"] = "rss") -> float:
    """Normalized total parameter error e_p in percent (eqs 3.6/3.7).

    ``p~_i = (p^_i - p_i) / p_i * 100`` and ``e_p = sqrt(sum p~_i^2)`` (root-sum-square, our
    reading of the garbled eq 3.7; it reproduces Table 3.2) or ``sum |p~_i|`` with
    ``method="sum_abs"``.

    Parameters
    ----------
    estimate, truth : array_like or ArmaModel
        Parameter vectors of equal length (or two models of equal sizes, compared on
        :meth:`ArmaModel.parameters`). True coefficients that are exactly zero have no
        relative error and are left out (documented choice).
    method : {"rss", "sum_abs"}
        Outer operator of eq 3.7.

    Returns
    -------
    float
        e_p in percent.

    Examples
    --------
    >>> round(parameter_error([0.9040, 0.3857], [0.904837, 0.380650]), 2)
    1.33
    """
    if isinstance(estimate, ArmaModel):
        estimate = estimate.parameters()
    if isinstance(truth, ArmaModel):
        truth = truth.parameters()
    est = _finite_array(estimate, "estimate").ravel()
    tru = _finite_array(truth, "truth").ravel()
    if est.shape != tru.shape:
        raise ValueError(f"estimate: expected {tru.size} parameters like truth, got {est.size}")
    keep = tru != 0.0
    if not np.any(keep):
        raise ValueError("truth: every true parameter is zero; e_p is undefined")
    rel = (est[keep] - tru[keep]) / tru[keep] * 100.0
    if method == "rss":
        return float(np.sqrt(np.sum(rel**2)))
    if method == "sum_abs":
        return float(np.sum(np.abs(rel)))
    raise ValueError(f"method: expected 'rss' or 'sum_abs', got {method!r}")
