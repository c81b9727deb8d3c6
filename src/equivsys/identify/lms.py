"""MIMO LMS adaptive filter with one shared denominator (eqs 2.25-2.40).

For each output ``l`` (sums over lags ``i`` and inputs ``j``)::

    y^_l(k)        = sum_i alpha_i y_l(k-i) + sum_i sum_j beta[i-1, l, j] u_j(k-i)   (2.28)
    e_l(k)         = y_l(k) - y^_l(k)                                               (2.30)
    alpha_i(k+1)   = alpha_i(k) + 2 mu_alpha_i sum_l e_l(k) y_l(k-i)                 (2.38)
    beta_ilj(k+1)  = beta_ilj(k) + 2 mu_beta_i e_l(k) u_j(k-i)                       (2.40)

with the regressor ``y_l(k-i)`` measured (``"equation-error"``) or predicted
(``"output-error"``), and the scalings YNORM/UNORM of Appendix II.

The filter's numbers live in one packed buffer (:func:`~equivsys.identify._kernels.
lms_layout`); :attr:`~_LmsCore.compiled_state` names its parts, and every compiled path (the
streaming step, the record loop, the adaptive controller's compiled step) runs the one formula
:func:`~equivsys.identify._kernels.lms_sample` on them.
"""

from __future__ import annotations

from typing import Any, NamedTuple

import numpy as np
from numpy.typing import ArrayLike

from equivsys._codegen import fixed_size
from equivsys.identify import _kernels
from equivsys.identify.regressor import (
    History,
    RecursiveFilter,
    as_real_array,
    positive_int,
    step_vector,
)
from equivsys.models import ArmaModel
from equivsys.state import Reader, register

__all__ = ["LMS", "LmsState", "LmsSnapshot"]

_GUARDS = {None: _kernels.GUARD_NONE, "none": _kernels.GUARD_NONE,
           "listing": _kernels.GUARD_LISTING, "count": _kernels.GUARD_COUNT}


class LmsState(NamedTuple):
    """The arrays of an LMS/IMLMS filter (its compiled state; views of one packed buffer,
    and the scratch of one sample).

    Parameters
    ----------
    ai : ndarray, shape (p,)
        Adapted denominator coefficients, internal units.
    beta : ndarray, shape (n_beta, r, m)
        Numerator, internal units.
    XS : ndarray, shape (nf + p, r)
        Stored past outputs (scaled), newest first.
    US : ndarray, shape (n_beta, m)
        Stored past inputs (scaled), newest first.
    af : ndarray, shape (nf,)
        Fixed (known) denominator (IMLMS; empty for LMS).
    mua : ndarray, shape (p,)
        Denominator step sizes.
    mub : ndarray, shape (n_beta,)
        Numerator step sizes.
    ysr, yst : ndarray, shape (r,)
        Output scale of the regressors and of the target.
    us : ndarray, shape (m,)
        Input scale.
    w, yp, err, out : ndarray
        Scratch of one sample (``out``: the physical prediction and error).
    cnt : ndarray of int64, shape (2,)
        ``[samples seen, samples whose weights were updated]``.
    opt : ndarray of int64, shape (2,)
        ``[output_error (0/1), guard code]``.
    ratio : ndarray, shape (1 + r m,)
        Internal to physical units: ``yst[0] / ysr[0]`` for alpha, then ``yst[l] / us[j]``
        for beta entry ``(l, j)``.

    Examples
    --------
    >>> from equivsys.identify import LMS
    >>> LMS(2).compiled_state.XS.shape
    (2, 1)
    """

    ai: np.ndarray
    beta: np.ndarray
    XS: np.ndarray
    US: np.ndarray
    af: np.ndarray
    mua: np.ndarray
    mub: np.ndarray
    ysr: np.ndarray
    yst: np.ndarray
    us: np.ndarray
    w: np.ndarray
    yp: np.ndarray
    err: np.ndarray
    out: np.ndarray
    cnt: np.ndarray
    opt: np.ndarray
    ratio: np.ndarray




fixed_size(LmsState, "cnt", "opt")
class LmsSnapshot(NamedTuple):
    """A copy of an LMS/IMLMS filter's mutable state, to restart it (:meth:`_LmsCore.restore`).

    Parameters
    ----------
    ai, beta, XS, US : ndarray
        As in :class:`LmsState`.
    cnt : ndarray of int64, shape (2,)
        Counters.

    Examples
    --------
    >>> from equivsys.identify import LMS
    >>> LMS(1).snapshot().ai.tolist()
    [0.0]
    """

    ai: np.ndarray
    beta: np.ndarray
    XS: np.ndarray
    US: np.ndarray
    cnt: np.ndarray



class _LmsCore(RecursiveFilter):
    """Shared body of LMS and IMLMS: an LMS on the output prefiltered by a fixed denominator."""

    def _setup(self, alpha_fixed, p, m, r, n_beta, mu_alpha, mu_beta, regressor, normalization,
               y_scale, u_scale, alpha0, beta0, guard, dt):
        if guard not in _GUARDS:
            raise ValueError(f"guard: expected None, 'listing' or 'count', got {guard!r}")
        if dt is not None:
            dt = float(as_real_array(dt, "dt"))
            if not dt > 0:
                raise ValueError(f"dt: expected a positive sample period in seconds, got {dt}")
        nf = alpha_fixed.size
        self._cnt = np.zeros(2, dtype=np.int64)
        self._init_common(m, r, regressor, normalization, y_scale, u_scale, nf + p, n_beta)
        mua = step_vector(mu_alpha, p, "mu_alpha")
        mub = step_vector(mu_beta, n_beta, "mu_beta")
        self.guard = None if guard == "none" else guard
        self.dt = dt
        ratio = float(self._yst[0] / self._ysr[0])
        if alpha0 is None:
            ai = np.zeros(p)
        else:
            ai = as_real_array(alpha0, "alpha0")
            if ai.shape != (p,):
                raise ValueError(f"alpha0: expected shape ({p},), got {ai.shape}")
            ai = ai / ratio
        beta = self._initial_beta(beta0)
        # one packed buffer holds the state, the constants and the scratch (a streaming
        # update() passes one array to the compiled step); the named arrays are views into it
        lay = _kernels.lms_layout(nf, p, n_beta, self._m, self._r)
        self._buf = np.zeros(lay["size"])
        values = dict(ai=ai, beta=beta, XS=self._XS, US=self._US, af=alpha_fixed, mua=mua,
                      mub=mub, ysr=self._ysr, yst=self._yst, us=self._us)
        views = {}
        for name in ("ai", "beta", "XS", "US", "af", "mua", "mub", "ysr", "yst", "us"):
            off, shape = lay[name]
            view = self._buf[off:off + int(np.prod(shape))].reshape(shape)
            view[...] = values[name]
            views[name] = view
        for name in ("w", "yp", "err", "out"):  # scratch of one sample, outside the buffer
            views[name] = np.zeros(lay[name][1])
        self._oe = regressor == "output-error"
        self._guard = _GUARDS[guard]
        self._opt = np.array([int(self._oe), self._guard], dtype=np.int64)
        self._st = LmsState(**views, cnt=self._cnt, opt=self._opt,
                            ratio=np.zeros(1 + self._r * self._m))
        # the base class's arrays become the views
        self._XS, self._US = views["XS"], views["US"]
        self._ysr, self._yst, self._us = views["ysr"], views["yst"], views["us"]
        self._init = (views["ai"].copy(), views["beta"].copy())
        self._set_ratio()
        self._run_k, self._step_k = _kernels.lms_kernels(nf, p, n_beta, self._m, self._r)

    def _set_ratio(self) -> None:
        st = self._st
        st.ratio[0] = st.yst[0] / st.ysr[0]
        st.ratio[1:] = (st.yst[:, None] / st.us[None, :]).ravel()

    # counters live in the compiled state
    @property
    def _count(self) -> int:
        return int(self._cnt[0])

    @_count.setter
    def _count(self, value: int) -> None:
        self._cnt[0] = value

    @property
    def compiled_state(self) -> LmsState:
        """The filter's arrays (shared, not copies), for compiled code."""
        return self._st

    def __deepcopy__(self, memo):
        # the named arrays are views of one buffer: a copy is rebuilt from the state dict
        return type(self).from_state_dict(self.state_dict())

    # -- streaming and batch --------------------------------------------------------------
    def update(self, y, u) -> tuple[np.ndarray, np.ndarray]:
        """Process one sample: predict ``y(k)`` from the past, update, then store y(k), u(k).

        Parameters
        ----------
        y : array_like, shape (r,)
            Measurement at sample k (physical units).
        u : array_like, shape (m,)
            Control applied at sample k (held until k+1); first used at step k+1.

        Returns
        -------
        y_pred : ndarray, shape (r,)
            Prediction of ``y`` made from data up to k-1.
        error : ndarray, shape (r,)
            ``y - y_pred``.

        Raises
        ------
        ValueError
            On a wrong shape or a non-finite entry; the filter's state is then unchanged.
        """
        # Fast path: contiguous float64 vectors go straight to the fixed-signature step kernel,
        # which checks shapes and finiteness before touching the state (-1 on failure);
        # anything else (lists, scalars, other dtypes, strided views) raises TypeError in the
        # dispatcher and is validated and converted by _sample.
        out = np.empty(2 * self._r)
        try:
            ups = self._step_k(self._buf, y, u, out, self._cnt, self._oe, self._guard)
        except TypeError:
            y, u = self._sample(y, u)
            ups = self._step_k(self._buf, y, u, out, self._cnt, self._oe, self._guard)
        if ups < 0:  # wrong shape or non-finite: nothing changed; raise the validator's error
            self._sample(y, u)
            raise ValueError("y, u: entries must be finite")  # pragma: no cover
        return out[: self._r], out[self._r:]

    def run(self, Y, U) -> History:
        """Process a whole record in one compiled call; identical to N calls of :meth:`update`.

        Parameters
        ----------
        Y : array_like, shape (N, r)
            Measurements (a 1-d array when r = 1).
        U : array_like, shape (N, m)
            Controls (a 1-d array when m = 1).

        Returns
        -------
        History
            Coefficients after every sample, predictions and errors.
        """
        Y, U = self._record(Y, U)
        N = Y.shape[0]
        st = self._st
        H_ai = np.empty((N, st.ai.shape[0]))
        H_beta = np.empty((N,) + st.beta.shape)
        H_yp = np.empty((N, self._r))
        H_err = np.empty((N, self._r))
        ups = self._run_k(Y, U, st.af, st.ai, st.beta, st.XS, st.US, st.mua, st.mub, st.ysr,
                          st.yst, st.us, self._oe, self._guard, int(st.cnt[0]),
                          H_ai, H_beta, H_yp, H_err)
        st.cnt[0] += N
        st.cnt[1] += ups
        ratio = self._alpha_ratio()
        # x * 1.0 == x bit for bit: skip the unit conversion when every factor is 1
        alpha = H_ai * ratio if ratio != 1.0 else H_ai
        phys = bool(np.any(st.yst[:, None] / st.us[None, :] != 1.0))
        beta = self._beta_to_phys(H_beta) if phys else H_beta
        return History(alpha=alpha, beta=beta, y_pred=H_yp, error=H_err, updates=int(ups))

    def rescale(self, y_scale, u_scale) -> None:
        """Change YNORM and UNORM in place, keeping the physical estimates (Appendix II; the
        on-line renormalization of section V-E.3). The initial estimates and the stored
        regressors are converted too.

        Parameters
        ----------
        y_scale : float or array_like of shape (r,)
            New output scale (one value for ``normalization="listing"``).
        u_scale : float or array_like of shape (m,)
            New input scale.
        """
        from equivsys.identify.regressor import scale_vector

        ys = scale_vector(y_scale, self._r, "y_scale")
        us = scale_vector(u_scale, self._m, "u_scale")
        if self.normalization == "listing" and np.ptp(ys) != 0.0:
            raise ValueError("y_scale: normalization='listing' uses one YNORM for all outputs")
        st = self._st
        alpha, beta = self.alpha, self.beta
        ratio0 = self._alpha_ratio()
        init_alpha, init_beta = self._init[0] * ratio0, self._beta_to_phys(self._init[1])
        st.XS[...] *= st.ysr / ys
        st.US[...] *= st.us / us
        st.ysr[:] = ys
        if self.normalization != "listing":
            st.yst[:] = ys
        st.us[:] = us
        ratio = self._alpha_ratio()
        st.ai[:] = alpha / ratio
        st.beta[...] = self._beta_to_int(beta)
        self._init = (init_alpha / ratio, self._beta_to_int(init_beta))
        self._set_ratio()

    def reset(self) -> None:
        """Restore the initial coefficients and empty the stores."""
        st = self._st
        st.ai[:] = self._init[0]
        st.beta[...] = self._init[1]
        st.XS[...] = 0.0
        st.US[...] = 0.0
        st.cnt[:] = 0

    def snapshot(self) -> LmsSnapshot:
        """A copy of the mutable state (coefficients, stores, counters).

        Returns
        -------
        LmsSnapshot
            Arrays to give to :meth:`restore`.

        Examples
        --------
        >>> from equivsys.identify import LMS
        >>> f = LMS(1, mu=0.1)
        >>> s = f.snapshot(); _ = f.update([1.0], [1.0]); f.restore(s); f.samples
        0
        """
        st = self._st
        return LmsSnapshot(st.ai.copy(), st.beta.copy(), st.XS.copy(), st.US.copy(),
                           st.cnt.copy())

    def restore(self, snap: LmsSnapshot) -> None:
        """Restore a :meth:`snapshot` of this filter (the same sizes).

        Parameters
        ----------
        snap : LmsSnapshot
            From :meth:`snapshot`.
        """
        st = self._st
        for name in ("ai", "beta", "XS", "US"):
            new = np.asarray(getattr(snap, name), dtype=float)
            cur = getattr(st, name)
            if new.shape != cur.shape or not np.all(np.isfinite(new)):
                raise ValueError(f"snap.{name}: expected finite values of shape {cur.shape}")
        for name in ("ai", "beta", "XS", "US"):
            getattr(st, name)[...] = getattr(snap, name)
        st.cnt[:] = snap.cnt

    # -- estimates ----------------------------------------------------------------------------
    @property
    def alpha(self) -> np.ndarray:
        """Adapted denominator coefficients (LMS: all n; IMLMS: the incremental p), a copy."""
        return self._st.ai * self._alpha_ratio()

    @alpha.setter
    def alpha(self, value) -> None:
        a = as_real_array(value, "alpha")
        p = self._st.ai.shape[0]
        if a.shape != (p,):
            raise ValueError(f"alpha: expected shape ({p},), got {a.shape}")
        self._st.ai[:] = a / self._alpha_ratio()

    @property
    def beta(self) -> np.ndarray:
        """Current numerator estimate, shape (n_beta, r, m), physical units (a copy)."""
        return self._beta_to_phys(self._st.beta)

    @beta.setter
    def beta(self, value) -> None:
        b = as_real_array(value, "beta")
        if b.ndim == 1 and self._r == 1 and self._m == 1:
            b = b.reshape(-1, 1, 1)
        if b.shape != self._st.beta.shape:
            raise ValueError(f"beta: expected shape {self._st.beta.shape}, got {b.shape}")
        self._st.beta[...] = self._beta_to_int(b)

    @property
    def updates(self) -> int:
        """Number of samples whose weights were updated."""
        return int(self._cnt[1])

    @property
    def p(self) -> int:
        """Number of adapted denominator coefficients (LMS: n)."""
        return int(self._st.ai.shape[0])

    @property
    def y_scale(self) -> np.ndarray:
        """Output scale YNORM of the regressors, shape (r,) (a copy)."""
        return self._st.ysr.copy()

    @property
    def u_scale(self) -> np.ndarray:
        """Input scale UNORM, shape (m,) (a copy)."""
        return self._st.us.copy()

    @property
    def mu_alpha(self) -> np.ndarray:
        """Denominator step sizes (a copy)."""
        return self._st.mua.copy()

    @property
    def mu_beta(self) -> np.ndarray:
        """Numerator step sizes (a copy)."""
        return self._st.mub.copy()

    # -- state files -------------------------------------------------------------------------
    def _config(self) -> dict:
        return {"m": self._m, "r": self._r, "n_beta": self._n_beta,
                "mu_alpha": self.mu_alpha, "mu_beta": self.mu_beta,
                "regressor": self.regressor, "normalization": self.normalization,
                "y_scale": self.y_scale, "u_scale": self.u_scale, "guard": self.guard,
                "dt": self.dt}

    def _state_part(self) -> dict:
        st = self._st
        return {"ai": st.ai.copy(), "beta": st.beta.copy(), "XS": st.XS.copy(),
                "US": st.US.copy(), "count": int(st.cnt[0]), "updates": int(st.cnt[1]),
                "init_ai": self._init[0].copy(), "init_beta": self._init[1].copy()}

    def _load_state_part(self, r: Reader) -> None:
        st = self._st
        vals = {name: r.array(name, getattr(st, name).shape, finite=name in ("ai", "beta"))
                for name in ("ai", "beta", "XS", "US")}
        count = r.int("count", 0)
        updates = r.int("updates", 0, count)
        init_ai = r.array("init_ai", st.ai.shape)
        init_beta = r.array("init_beta", st.beta.shape)
        for name, v in vals.items():
            getattr(st, name)[...] = v
        st.cnt[:] = (count, updates)
        self._init = (init_ai, init_beta)

    @staticmethod
    def _read_config(r: Reader) -> dict:
        m = r.int("m", 1, 10_000)
        rr = r.int("r", 1, 10_000)
        dt = None if not r.has("dt") else r.float("dt", 0.0)
        guard = None if not r.has("guard") else r.str("guard", ("listing", "count"))
        return dict(m=m, r=rr, n_beta=r.int("n_beta", 1, 100_000),
                    mu_alpha=r.array("mu_alpha", ndim=1), mu_beta=r.array("mu_beta", ndim=1),
                    regressor=r.str("regressor"), normalization=r.str("normalization"),
                    y_scale=r.array("y_scale", (rr,)), u_scale=r.array("u_scale", (m,)),
                    guard=guard, dt=dt)


@register("lms")
class LMS(_LmsCore):
    """MIMO LMS adaptive filter on an ARMA model with one shared denominator (eqs 2.38/2.40).

    Parameters
    ----------
    n : int
        Denominator order, >= 1.
    m : int
        Number of inputs.
    r : int
        Number of outputs.
    mu : float
        Step size (the 2 mu convention of eq 2.13), used where ``mu_alpha``/``mu_beta`` are
        not given.
    n_beta : int, optional
        Numerator order, 1 <= n_beta <= n (default n).
    mu_alpha : float or array_like of shape (n,), optional
        Step sizes of the denominator coefficients; 0 freezes one (eq 6.25).
    mu_beta : float or array_like of shape (n_beta,), optional
        Step sizes of the numerator, one per lag, shared by inputs and outputs.
    regressor : {"equation-error", "output-error"}
        Stored past outputs: measured (the thesis's "measured") or predicted ("predicted").
    normalization : {"consistent", "listing"}
        Scaling mode: YNORM/UNORM on target and regressors, or on the regressors only as the
        Appendix II listing does.
    y_scale : float or array_like of shape (r,)
        Output scale YNORM (per channel allowed with ``"consistent"``).
    u_scale : float or array_like of shape (m,)
        Input scale UNORM.
    alpha0 : array_like of shape (n,), optional
        Initial denominator, physical units (default zeros).
    beta0 : array_like of shape (n_beta, r, m), optional
        Initial numerator, physical units (default zeros).
    dt : float, optional
        Sample period in seconds, carried into :attr:`model`.

    Examples
    --------
    >>> import numpy as np
    >>> f = LMS(1, mu=0.005, alpha0=[0.9], beta0=[0.4])
    >>> y_pred, err = f.update([0.0], [1.0])
    >>> y_pred, err = f.update([0.38], [1.0])
    >>> round(float(f.beta[0, 0, 0]), 6)
    0.3998
    """

    def __init__(self, n: int, m: int = 1, r: int = 1, mu: float = 0.005, *,
                 n_beta: int | None = None, mu_alpha: ArrayLike | None = None,
                 mu_beta: ArrayLike | None = None, regressor: str = "equation-error",
                 normalization: str = "consistent", y_scale: ArrayLike = 1.0,
                 u_scale: ArrayLike = 1.0, alpha0: ArrayLike | None = None,
                 beta0: ArrayLike | None = None, dt: float | None = None) -> None:
        n = positive_int(n, "n")
        n_beta = n if n_beta is None else positive_int(n_beta, "n_beta", 1, n)
        mu_ = as_real_array(mu, "mu")
        if mu_.ndim != 0 or mu_ < 0:
            raise ValueError(f"mu: expected a scalar >= 0, got {mu_.tolist()}")
        self._n = n
        self._setup(np.zeros(0), n, m, r, n_beta,
                    mu_ if mu_alpha is None else mu_alpha, mu_ if mu_beta is None else mu_beta,
                    regressor, normalization, y_scale, u_scale, alpha0, beta0, None, dt)

    @property
    def n(self) -> int:
        """Denominator order."""
        return self._n

    @property
    def model(self) -> ArmaModel:
        """Current estimate as an :class:`~equivsys.ArmaModel`."""
        return ArmaModel(self.alpha, self.beta, dt=self.dt)

    def state_dict(self) -> dict:
        """Configuration and state (see :mod:`equivsys.state`).

        Returns
        -------
        dict
            Plain data.

        Examples
        --------
        >>> from equivsys.state import dump, restore
        >>> f = LMS(2, mu=0.01); _ = f.update([1.0], [0.5])
        >>> restore(dump(f)).samples
        1
        """
        return {"n": self._n, **self._config(), **self._state_part()}

    @classmethod
    def from_state_dict(cls, d: dict[str, Any] | Reader) -> LMS:
        """Rebuild from :meth:`state_dict` (every entry checked).

        Parameters
        ----------
        d : dict
            The state dict.

        Returns
        -------
        LMS
            The filter, ready to continue.

        Examples
        --------
        >>> f = LMS(1, mu=0.01)
        >>> LMS.from_state_dict(f.state_dict()).n
        1
        """
        r = Reader(d, "lms")
        cfg = cls._read_config(r)
        n = r.int("n", 1, 100_000)
        f = cls(n, cfg.pop("m"), cfg.pop("r"), n_beta=cfg.pop("n_beta"),
                **{k: v for k, v in cfg.items() if k != "guard"})
        f._load_state_part(r)
        return f
