"""Recursive least squares on the shared-denominator model (eqs 2.15/2.16).

Stacked form of the MIMO model of eqs 2.25-2.28: ``theta = [alpha (n); beta.ravel()]`` (beta
in the API layout (n_beta, r, m), C order) and, for output l,
``phi_l = [y_l(k-1..k-n); vec(B_l)]`` with only output l's numerator entries non-zero. The r
scalar equations of one sample are processed sequentially, with the forgetting factor applied
once per sample::

    P <- P / lambda
    e_l   = y_l - phi_l' theta
    theta = theta + P phi_l e_l / (1 + phi_l' P phi_l)
    P     = P - P phi_l phi_l' P / (1 + phi_l' P phi_l)          (2.16)

Two things make it start and stay right (:mod:`equivsys.identify._rls_kernels`):

* ``warm_start=True`` (default): no equation is used until the regressor store holds real
  samples (``k >= max(n, n_beta)``), instead of treating the samples before the record as
  zeros;
* ``p0=None`` (default): an exact start -- the estimate is the least-squares solution of the
  equations seen so far as soon as they determine every parameter (square-root information
  form, no prior), so that with ``lambda = 1`` the estimate after ``run(Y, U)`` is the batch
  least-squares answer of :func:`equivsys.identify.fit_arx`. Give ``p0`` for the classic start
  ``P(0) = p0 I``. P is kept in U-D factored form (Bierman), positive definite by construction.
"""

from __future__ import annotations

import numpy as np

from equivsys.identify import _kernel_choice as _choice
from equivsys.identify import _rls_kernels
from equivsys.identify.regressor import (
    History,
    RecursiveFilter,
    as_real_array,
    positive_int,
    step_vectors,
)
from equivsys.models import ArmaModel
from equivsys.state import Reader, register

__all__ = ["RLS"]


@register("rls")
class RLS(RecursiveFilter):
    """Recursive least squares on the shared-denominator MIMO ARMA model (eqs 2.15/2.16).

    Parameters
    ----------
    n : int
        Denominator order, >= 1.
    m : int
        Number of inputs.
    r : int
        Number of outputs.
    forgetting : float
        Forgetting factor lambda, 0 < lambda <= 1 (1: no forgetting; not in the thesis).
    p0 : float, optional
        Initial covariance ``P(0) = p0 I`` (> 0) with the prior ``alpha0``/``beta0``. Default
        None: the exact start (the least-squares solution of the first equations that
        determine every parameter; no estimate before that).
    n_beta : int, optional
        Numerator order, 1 <= n_beta <= n (default n).
    regressor : {"equation-error", "output-error"}
        Stored past outputs: measured or predicted.
    normalization : {"consistent", "listing"}
        Scaling mode (the YNORM/UNORM of the Appendix II listings, or consistent scaling).
    y_scale : float or array_like of shape (r,)
        Output scale.
    u_scale : float or array_like of shape (m,)
        Input scale.
    alpha0 : array_like of shape (n,), optional
        Initial denominator (default zeros); used until the exact start, or as the prior.
    beta0 : array_like of shape (n_beta, r, m), optional
        Initial numerator (default zeros).
    dt : float, optional
        Sample period in seconds, carried into :attr:`model`.
    warm_start : bool
        Use no equation until the regressor store holds real samples (default True).
    windup_factor : float
        Forgetting is suspended while the largest U-D factor of P exceeds this multiple of its
        value at the start (covariance windup under poor excitation), > 1.

    Examples
    --------
    >>> import numpy as np
    >>> rng = np.random.default_rng(0)
    >>> u = rng.standard_normal(200); y = np.zeros(200)
    >>> for k in range(1, 200): y[k] = 0.9 * y[k-1] + 0.4 * u[k-1]
    >>> f = RLS(1)
    >>> h = f.run(y, u)
    >>> round(float(f.alpha[0]), 12), round(float(f.beta[0, 0, 0]), 12)
    (0.9, 0.4)
    """

    def __init__(self, n: int, m: int = 1, r: int = 1, forgetting: float = 1.0,
                 p0: float | None = None, *, n_beta: int | None = None,
                 regressor: str = "equation-error", normalization: str = "consistent",
                 y_scale=1.0, u_scale=1.0, alpha0=None, beta0=None, dt: float | None = None,
                 warm_start: bool = True, windup_factor: float = 1e8):
        n = positive_int(n, "n")
        n_beta = n if n_beta is None else positive_int(n_beta, "n_beta", 1, n)
        lam_arr = as_real_array(forgetting, "forgetting")
        if lam_arr.ndim != 0 or not 0.0 < float(lam_arr) <= 1.0:
            raise ValueError(f"forgetting: expected 0 < forgetting <= 1, got {lam_arr.tolist()}")
        lam = float(lam_arr)
        if p0 is not None:
            p0_arr = as_real_array(p0, "p0")
            if p0_arr.ndim != 0 or float(p0_arr) <= 0:
                raise ValueError(f"p0: expected a positive initial covariance scale or None, "
                                 f"got {p0_arr.tolist()}")
            p0 = float(p0_arr)
        if not isinstance(warm_start, bool | np.bool_):
            raise TypeError(f"warm_start: expected True or False, got {warm_start!r}")
        wf = as_real_array(windup_factor, "windup_factor")
        if wf.ndim != 0 or not float(wf) > 1.0:
            raise ValueError(f"windup_factor: expected a number > 1, got {wf.tolist()}")
        if dt is not None and not (isinstance(dt, int | float) and np.isfinite(dt) and dt > 0):
            raise ValueError(f"dt: expected a positive sample period in seconds, got {dt!r}")
        self._init_common(m, r, regressor, normalization, y_scale, u_scale, n, n_beta)
        self._n = n
        self.forgetting = lam
        self.p0 = p0
        self.warm_start = bool(warm_start)
        self._warm = int(self.warm_start)
        self.windup_factor = float(wf)
        self.dt = dt
        ratio = self._alpha_ratio()
        a0 = np.zeros(n)
        if alpha0 is not None:
            a0 = as_real_array(alpha0, "alpha0")
            if a0.shape != (n,):
                raise ValueError(f"alpha0: expected shape ({n},), got {a0.shape}")
            a0 = a0 / ratio
        b0 = self._initial_beta(beta0)
        lay = _rls_kernels.rls_layout(n, n_beta, self._m, self._r)
        self._lay = lay
        self._buf = np.zeros(lay["size"])
        self._view("theta")[:] = np.concatenate((a0, b0.ravel()))
        for name, value in (("ysr", self._ysr), ("yst", self._yst), ("us", self._us)):
            self._view(name)[:] = value
        scalars = dict(lam=lam, ilam=1.0 / lam, slam=np.sqrt(lam), pfac=self.windup_factor)
        if p0 is not None:
            self._view("D")[:] = p0
            scalars.update(init=1.0, plim=self.windup_factor * p0)
        for name, value in scalars.items():
            self._buf[lay[name][0]] = value
        for name in ("XS", "US", "ysr", "yst", "us"):
            setattr(self, "_" + name, self._view(name))
        self._initial = self._buf.copy()
        self._oe = regressor == "output-error"
        self._updates = 0
        self._use_kernels()

    def _view(self, name: str) -> np.ndarray:
        off, shape = self._lay[name]
        return self._buf[off:off + int(np.prod(shape))].reshape(shape)

    def _use_kernels(self, kind: str = "auto", step_min: int = _choice.RLS_STEP_MIN) -> None:
        """Bind the compiled forms: ``"auto"`` (the rule of
        :mod:`equivsys.identify._kernel_choice`: the loop form, straight-line code for long
        records, once ready, or after ``step_min`` streaming updates), or forced
        ``"specialized"`` (straight-line) or ``"generic"`` (loops); all give the same
        numbers."""
        sizes = (self._n, self._n_beta, self._m, self._r)
        self._bind_choice(_choice.KernelChoice(
            lambda spec: _rls_kernels.rls_kernels(*sizes, specialize=spec),
            _rls_kernels.straight_line(*sizes), lambda func: _rls_kernels.rls_ready(*sizes, func),
            _choice.RLS_RUN_MIN, step_min, kind))

    # -- streaming and batch --------------------------------------------------------------
    def update(self, y, u) -> tuple[np.ndarray, np.ndarray]:
        """Process one sample: predict ``y(k)`` from the past, update, then store y(k), u(k).

        Parameters
        ----------
        y : array_like, shape (r,)
            Measurement at sample k.
        u : array_like, shape (m,)
            Control applied at sample k (first used at step k+1).

        Returns
        -------
        y_pred, error : ndarray, shape (r,)
            Prediction from past data and ``y - y_pred``.

        Raises
        ------
        ValueError, TypeError
            On a wrong shape or a non-finite entry (naming ``y`` or ``u``); the state is then
            unchanged.

        Examples
        --------
        >>> f = RLS(1, p0=100.0, alpha0=[0.9], beta0=[0.4])
        >>> y_pred, err = f.update([0.0], [1.0])
        >>> y_pred, err = f.update([0.4], [1.0])
        >>> round(float(y_pred[0]), 6)
        0.4
        """
        # float64 vectors go straight to the fixed-signature step, numbers and lists
        # after one conversion (step_vectors, shared with LMS); the step checks the rest
        ya, ua = step_vectors(y, u, self._sample)
        out = np.empty(2 * self._r)
        used = self._step_k(self._buf, ya, ua, out, self._count, self._oe, self._warm)
        if self._step_left:
            self._count_down()
        if used < 0:  # wrong shape or non-finite: nothing changed; raise the validator's error
            self._sample(y, u)
            raise ValueError("y, u: entries must be finite")  # pragma: no cover
        self._updates += used
        self._count += 1
        return out[: self._r], out[self._r:]

    def run(self, Y, U) -> History:
        """Process a whole record in one compiled call; identical to repeated :meth:`update`.

        Parameters
        ----------
        Y : array_like, shape (N, r)
            Measurements (1-d when r = 1).
        U : array_like, shape (N, m)
            Controls (1-d when m = 1).

        Returns
        -------
        History
            Coefficients after every sample, predictions and errors; ``updates`` counts the
            samples whose equations entered the estimate.

        Examples
        --------
        >>> import numpy as np
        >>> h = RLS(1).run(np.ones(5), np.ones(5))
        >>> h.alpha.shape, h.updates
        ((5, 1), 4)
        """
        Y, U = self._record(Y, U)
        N = Y.shape[0]
        H_alpha = np.empty((N, self._n))
        H_beta = np.empty((N, self._n_beta * self._r * self._m))
        H_yp = np.empty((N, self._r))
        H_err = np.empty((N, self._r))
        run_k = self._choice.run_kernel(N)
        ups = run_k(Y, U, self._buf, self._count, self._oe, self._warm, H_alpha, H_beta, H_yp,
                    H_err)
        self._count += N
        self._updates += ups
        beta = H_beta.reshape((N, self._n_beta, self._r, self._m))
        # x * 1.0 == x bit for bit: skip the unit conversion when every factor is 1
        ratio = self._alpha_ratio()
        factors = self._yst[:, None] / self._us[None, :]
        return History(alpha=H_alpha * ratio if ratio != 1.0 else H_alpha,
                       beta=beta * factors if np.any(factors != 1.0) else beta,
                       y_pred=H_yp, error=H_err, updates=int(ups))

    def reset(self) -> None:
        """Restore the initial estimate (and prior), empty the stores and forget the data."""
        self._buf[:] = self._initial
        self._count = 0
        self._updates = 0

    # -- estimates ----------------------------------------------------------------------------
    @property
    def n(self) -> int:
        """Denominator order."""
        return self._n

    @property
    def initialized(self) -> bool:
        """Whether the estimate has started (always True with ``p0``)."""
        return bool(self._buf[self._lay["init"][0]] != 0.0)

    @property
    def updates(self) -> int:
        """Number of samples whose equations entered the estimate."""
        return self._updates

    @property
    def P(self) -> np.ndarray | None:
        """Current covariance ``U diag(D) U'``, shape (nt, nt), internal units (a copy); None
        before the exact start."""
        if not self.initialized:
            return None
        nt = self._lay["nt"]
        Uf = np.eye(nt)
        packed = self._view("U")
        for j in range(nt):
            o = j * (j - 1) // 2
            Uf[:j, j] = packed[o:o + j]
        return (Uf * self._view("D")) @ Uf.T

    @property
    def alpha(self) -> np.ndarray:
        """Current denominator estimate, shape (n,)."""
        return self._view("theta")[: self._n] * self._alpha_ratio()

    @property
    def beta(self) -> np.ndarray:
        """Current numerator estimate, shape (n_beta, r, m), physical units."""
        b = self._view("theta")[self._n:].reshape((self._n_beta, self._r, self._m))
        return self._beta_to_phys(b)

    @property
    def model(self) -> ArmaModel:
        """Current estimate as an :class:`~equivsys.ArmaModel`."""
        return ArmaModel(self.alpha, self.beta, dt=self.dt)

    # -- state dicts (equivsys.state) -----------------------------------------------------------
    def state_dict(self) -> dict:
        """Configuration and complete state as plain data (see :mod:`equivsys.state`).

        Returns
        -------
        dict
            The constructor's settings and the packed state (estimate, U-D factors, the
            square-root information form of the exact start, stores, counters).

        Examples
        --------
        >>> from equivsys.state import dump, restore
        >>> f = RLS(2)
        >>> g = restore(dump(f))
        >>> (g.n, g.initialized, g.samples)
        (2, False, 0)
        """
        lay = self._lay
        init_theta = self._initial[lay["theta"][0]:lay["theta"][0] + lay["nt"]]
        a0 = init_theta[: self._n] * self._alpha_ratio()
        b0 = self._beta_to_phys(init_theta[self._n:].reshape(self._n_beta, self._r, self._m))
        state = {name: np.array(self._view(name)) for name in ("theta", "U", "D", "R", "z",
                                                                "XS", "US")}
        return {"n": self._n, "m": self._m, "r": self._r, "n_beta": self._n_beta,
                "forgetting": self.forgetting, "p0": self.p0, "regressor": self.regressor,
                "normalization": self.normalization, "y_scale": self._ysr.copy(),
                "u_scale": self._us.copy(), "alpha0": a0, "beta0": b0, "dt": self.dt,
                "warm_start": self.warm_start, "windup_factor": self.windup_factor,
                "initialized": self.initialized,
                "equations": int(self._buf[lay["neq"][0]]),
                "windup_limit": float(self._buf[lay["plim"][0]]),
                "count": self._count, "updates": self._updates, **state}

    @classmethod
    def from_state_dict(cls, d) -> RLS:
        """A filter from :meth:`state_dict` data, every entry checked.

        Parameters
        ----------
        d : dict or equivsys.state.Reader
            The state dict.

        Returns
        -------
        RLS
            A filter that continues exactly where the saved one stopped.

        Raises
        ------
        equivsys.state.StateFileError
            A missing, mistyped or inconsistent entry (the message names the key).

        Examples
        --------
        >>> f = RLS(1)
        >>> RLS.from_state_dict(f.state_dict()).n
        1
        """
        rd = Reader(d, "rls")
        n, m, r = rd.int("n", 1), rd.int("m", 1), rd.int("r", 1)
        nb_ = rd.int("n_beta", 1, n)
        p0 = rd.float("p0", 0.0) if rd.has("p0") else None
        dt = rd.float("dt", 0.0) if rd.has("dt") else None
        f = cls(n, m, r, rd.float("forgetting", 0.0, 1.0), p0, n_beta=nb_,
                regressor=rd.str("regressor", ("equation-error", "output-error")),
                normalization=rd.str("normalization", ("consistent", "listing")),
                y_scale=rd.array("y_scale", shape=(r,)), u_scale=rd.array("u_scale", shape=(m,)),
                alpha0=rd.array("alpha0", shape=(n,)), beta0=rd.array("beta0", shape=(nb_, r, m)),
                dt=dt, warm_start=rd.bool("warm_start"),
                windup_factor=rd.float("windup_factor", 1.0))
        lay = f._lay
        nt = lay["nt"]
        shapes = dict(theta=(nt,), U=(nt * (nt - 1) // 2,), D=(nt,), R=(nt, nt), z=(nt,),
                      XS=(n, r), US=(nb_, m))
        values = {name: rd.array(name, shape=shape) for name, shape in shapes.items()}
        if np.any(values["D"] < 0):
            raise rd._fail("D", "non-negative covariance factors", values["D"])
        count, updates = rd.int("count", 0), rd.int("updates", 0)
        if updates > count:
            raise rd._fail("updates", f"at most count = {count}", updates)
        scalars = {"init": 1.0 if rd.bool("initialized") else 0.0,
                   "neq": float(rd.int("equations", 0)),
                   "plim": rd.float("windup_limit", 0.0)}
        for name, arr in values.items():
            f._view(name)[...] = arr
        for name, value in scalars.items():
            f._buf[lay[name][0]] = value
        f._count, f._updates = count, updates
        return f
