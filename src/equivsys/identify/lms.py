"""MIMO LMS adaptive filter with one shared denominator (spec 01 section 3, eqs 2.25-2.40).

For each output ``l`` (sums over lags ``i`` and inputs ``j``)::

    y^_l(k)        = sum_i alpha_i y_l(k-i) + sum_i sum_j beta[i-1, l, j] u_j(k-i)   (2.28)
    e_l(k)         = y_l(k) - y^_l(k)                                               (2.30)
    alpha_i(k+1)   = alpha_i(k) + 2 mu_alpha_i sum_l e_l(k) y_l(k-i)                 (2.38)
    beta_ilj(k+1)  = beta_ilj(k) + 2 mu_beta_i e_l(k) u_j(k-i)                       (2.40)

with the regressor ``y_l(k-i)`` measured (``"equation-error"``) or predicted
(``"output-error"``), and the scalings of spec 01 section 4.3.
"""

from __future__ import annotations

import numpy as np

from equivsys.identify import _kernels
from equivsys.identify.regressor import (
    History,
    RecursiveFilter,
    as_real_array,
    positive_int,
    step_vector,
)
from equivsys.models import ArmaModel

__all__ = ["LMS"]

_GUARDS = {None: _kernels.GUARD_NONE, "none": _kernels.GUARD_NONE,
           "listing": _kernels.GUARD_LISTING, "count": _kernels.GUARD_COUNT}


class _LmsCore(RecursiveFilter):
    """Shared body of LMS and IMLMS: an LMS on the output prefiltered by a fixed denominator."""

    def _setup(self, alpha_fixed, p, m, r, n_beta, mu_alpha, mu_beta, regressor, normalization,
               y_scale, u_scale, alpha0, beta0, guard, dt):
        if guard not in _GUARDS:
            raise ValueError(f"guard: expected None, 'listing' or 'count', got {guard!r}")
        nf = alpha_fixed.size
        self._init_common(m, r, regressor, normalization, y_scale, u_scale, nf + p, n_beta)
        self._af = alpha_fixed
        self._p = p
        self._mua = step_vector(mu_alpha, p, "mu_alpha")
        self._mub = step_vector(mu_beta, n_beta, "mu_beta")
        self._guard = _GUARDS[guard]
        self.guard = None if guard == "none" else guard
        self.dt = dt
        ratio = self._alpha_ratio()
        if alpha0 is None:
            ai = np.zeros(p)
        else:
            ai = as_real_array(alpha0, "alpha0")
            if ai.shape != (p,):
                raise ValueError(f"alpha0: expected shape ({p},), got {ai.shape}")
            ai = ai / ratio
        beta = self._initial_beta(beta0)
        # One packed buffer holds the state and the constants (issue 8: a streaming update()
        # passes one array to the compiled step); the named arrays are views into it.
        lay = _kernels.lms_layout(nf, p, n_beta, self._m, self._r)
        self._buf = np.zeros(lay["size"])
        values = dict(ai=ai, beta=beta, XS=self._XS, US=self._US, af=alpha_fixed,
                      mua=self._mua, mub=self._mub, ysr=self._ysr, yst=self._yst, us=self._us)
        for name, val in values.items():
            off, shape = lay[name]
            view = self._buf[off:off + int(np.prod(shape))].reshape(shape)
            view[...] = val
            setattr(self, "_" + name, view)
        self._init = (self._ai.copy(), self._beta.copy())
        self._run_k, self._step_k = _kernels.lms_kernels(nf, p, n_beta, self._m, self._r)
        self._oe = regressor == "output-error"
        self._phys_alpha = self._alpha_ratio() != 1.0
        self._phys_beta = bool(np.any(self._yst[:, None] / self._us[None, :] != 1.0))
        self._updates = 0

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
        # dispatcher and is validated and converted by _sample, as before.
        out = np.empty(2 * self._r)
        try:
            ups = self._step_k(self._buf, y, u, out, self._count, self._oe, self._guard)
        except TypeError:
            y, u = self._sample(y, u)
            ups = self._step_k(self._buf, y, u, out, self._count, self._oe, self._guard)
        if ups < 0:  # wrong shape or non-finite: nothing changed; raise the validator's error
            self._sample(y, u)
            raise ValueError("y, u: entries must be finite")  # pragma: no cover
        self._updates += ups
        self._count += 1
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
        H_ai = np.empty((N, self._p))
        H_beta = np.empty((N,) + self._beta.shape)
        H_yp = np.empty((N, self._r))
        H_err = np.empty((N, self._r))
        ups = self._run_k(Y, U, self._af, self._ai, self._beta, self._XS, self._US,
                          self._mua, self._mub, self._ysr, self._yst, self._us, self._oe,
                          self._guard, self._count, H_ai, H_beta, H_yp, H_err)
        self._count += N
        self._updates += ups
        # x * 1.0 == x bit for bit: skip the unit conversion when every factor is 1
        alpha = H_ai * self._alpha_ratio() if self._phys_alpha else H_ai
        beta = self._beta_to_phys(H_beta) if self._phys_beta else H_beta
        return History(alpha=alpha, beta=beta, y_pred=H_yp, error=H_err, updates=int(ups))

    def rescale(self, y_scale, u_scale) -> None:
        """Change YNORM and UNORM in place, keeping the physical estimates (spec 01 section
        4.3; the on-line renormalization of section V-E.3). The initial estimates and the
        stored regressors are converted too.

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
        alpha, beta = self.alpha, self.beta
        ratio0 = self._alpha_ratio()
        init_alpha, init_beta = self._init[0] * ratio0, self._beta_to_phys(self._init[1])
        self._XS *= self._ysr / ys
        self._US *= self._us / us
        self._ysr[:] = ys
        if self.normalization != "listing":
            self._yst[:] = ys
        self._us[:] = us
        ratio = self._alpha_ratio()
        self._ai[:] = alpha / ratio
        self._beta[:] = self._beta_to_int(beta)
        self._init = (init_alpha / ratio, self._beta_to_int(init_beta))
        self._phys_alpha = ratio != 1.0
        self._phys_beta = bool(np.any(self._yst[:, None] / self._us[None, :] != 1.0))

    def reset(self) -> None:
        """Restore the initial coefficients and empty the stores."""
        self._ai[:] = self._init[0]
        self._beta[:] = self._init[1]
        self._XS[:] = 0.0
        self._US[:] = 0.0
        self._count = 0
        self._updates = 0

    # -- estimates ----------------------------------------------------------------------------
    @property
    def alpha(self) -> np.ndarray:
        """Adapted denominator coefficients (LMS: all n; IMLMS: the incremental p), a copy."""
        return self._ai * self._alpha_ratio()

    @alpha.setter
    def alpha(self, value) -> None:
        a = as_real_array(value, "alpha")
        if a.shape != (self._p,):
            raise ValueError(f"alpha: expected shape ({self._p},), got {a.shape}")
        self._ai[:] = a / self._alpha_ratio()

    @property
    def beta(self) -> np.ndarray:
        """Current numerator estimate, shape (n_beta, r, m), physical units (a copy)."""
        return self._beta_to_phys(self._beta)

    @beta.setter
    def beta(self, value) -> None:
        b = as_real_array(value, "beta")
        if b.ndim == 1 and self._r == 1 and self._m == 1:
            b = b.reshape(-1, 1, 1)
        if b.shape != self._beta.shape:
            raise ValueError(f"beta: expected shape {self._beta.shape}, got {b.shape}")
        self._beta[:] = self._beta_to_int(b)

    @property
    def updates(self) -> int:
        """Number of samples whose weights were updated."""
        return self._updates

    def state_dict(self) -> dict[str, np.ndarray]:
        """Complete mutable state as named arrays (for checkpoints; JSON/npz friendly).

        Returns
        -------
        dict
            Copies of the coefficients, stores and counters.
        """
        return {"alpha_int": self._ai.copy(), "beta_int": self._beta.copy(),
                "XS": self._XS.copy(), "US": self._US.copy(),
                "count": np.array(self._count), "updates": np.array(self._updates)}

    def load_state_dict(self, state: dict) -> None:
        """Restore a state produced by :meth:`state_dict` of a filter of the same sizes.

        Parameters
        ----------
        state : dict
            Arrays as returned by :meth:`state_dict`.
        """
        new = {k: np.asarray(state[k], dtype=float) for k in ("alpha_int", "beta_int", "XS", "US")}
        for k, cur in (("alpha_int", self._ai), ("beta_int", self._beta), ("XS", self._XS),
                       ("US", self._US)):
            if new[k].shape != cur.shape or not np.all(np.isfinite(new[k])):
                raise ValueError(f"state: {k} must be finite with shape {cur.shape}")
        self._ai[:] = new["alpha_int"]
        self._beta[:] = new["beta_int"]
        self._XS[:] = new["XS"]
        self._US[:] = new["US"]
        self._count = int(state["count"])
        self._updates = int(state["updates"])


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
        Stored past outputs: measured (spec 01 "measured") or predicted ("predicted").
    normalization : {"consistent", "listing"}
        Scaling mode of spec 01 section 4.3.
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
                 n_beta: int | None = None, mu_alpha=None, mu_beta=None,
                 regressor: str = "equation-error", normalization: str = "consistent",
                 y_scale=1.0, u_scale=1.0, alpha0=None, beta0=None, dt: float | None = None):
        n = positive_int(n, "n")
        n_beta = n if n_beta is None else positive_int(n_beta, "n_beta", 1, n)
        mu = as_real_array(mu, "mu")
        if mu.ndim != 0 or mu < 0:
            raise ValueError(f"mu: expected a scalar >= 0, got {mu.tolist()}")
        self._n = n
        self._setup(np.zeros(0), n, m, r, n_beta,
                    mu if mu_alpha is None else mu_alpha, mu if mu_beta is None else mu_beta,
                    regressor, normalization, y_scale, u_scale, alpha0, beta0, None, dt)

    @property
    def n(self) -> int:
        """Denominator order."""
        return self._n

    @property
    def model(self) -> ArmaModel:
        """Current estimate as an :class:`~equivsys.ArmaModel`."""
        return ArmaModel(self.alpha, self.beta, dt=self.dt)
