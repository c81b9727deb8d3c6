"""The shared body of the LMS and IMLMS filters (:mod:`equivsys.identify.lms`,
:mod:`equivsys.identify.imlms`): an LMS on the output prefiltered by a fixed denominator.

The options are checked by :mod:`equivsys.identify._lms_options`, the compiled state and the
state dicts are those of :mod:`equivsys.identify._lms_state`, and every sample runs the one
formula :func:`equivsys.identify._kernels.lms_sample`.
"""

from __future__ import annotations

import math

import numpy as np

from equivsys.identify import _kernel_choice as _choice
from equivsys.identify import _kernels, _lms_generated
from equivsys.identify import _lms_state as _state
from equivsys.identify._lms_options import (
    DIVERGENCE_BOUND,
    EPS,
    GUARDS,
    bound_from_stored,
    check_options,
    history_every,
    history_index,
    stored_bound,
)
from equivsys.identify._lms_state import LmsSnapshot, LmsState
from equivsys.identify.regressor import (
    History,
    RecursiveFilter,
    as_real_array,
    sample_period,
    step_vector,
    step_vectors,
)
from equivsys.state import Reader


class _LmsCore(RecursiveFilter):
    """Shared body of LMS and IMLMS: an LMS on the output prefiltered by a fixed denominator."""

    def _setup(self, alpha_fixed, p, m, r, n_beta, mu_alpha, mu_beta, regressor, normalization,
               y_scale, u_scale, alpha0, beta0, guard, dt, warm_start=False, normalized=False,
               eps=EPS, divergence_bound=DIVERGENCE_BOUND):
        # every argument is checked before anything is built
        guard, normalized, eps, bound = check_options(guard, warm_start, normalized, eps,
                                                      divergence_bound)
        dt = sample_period(dt)
        nf = alpha_fixed.size
        self._cnt = np.array([0, 0, -1], dtype=np.int64)
        self._init_common(m, r, regressor, normalization, y_scale, u_scale, nf + p, n_beta)
        mua = step_vector(mu_alpha, p, "mu_alpha")
        mub = step_vector(mu_beta, n_beta, "mu_beta")
        ratio = float(self._yst[0] / self._ysr[0])
        if alpha0 is None:
            ai = np.zeros(p)
        else:
            ai = as_real_array(alpha0, "alpha0")
            if ai.shape != (p,):
                raise ValueError(f"alpha0: expected shape ({p},), got {ai.shape}")
            ai = ai / ratio
        beta = self._initial_beta(beta0)
        self.guard = None if guard in (None, "none") else guard
        self.dt = dt
        # one packed buffer holds the state, the constants and the scratch (a streaming
        # update() passes one array to the compiled step); the named arrays are views into it
        lay = _kernels.lms_layout(nf, p, n_beta, self._m, self._r)
        self._buf = np.zeros(lay["size"])
        values = dict(ai=ai, beta=beta, XS=self._XS, US=self._US, af=alpha_fixed, mua=mua,
                      mub=mub, ysr=self._ysr, yst=self._yst, us=self._us,
                      par=[eps, stored_bound(bound)], ratio=0.0)
        views = {}
        for name in _kernels._PACKED:
            off, shape = lay[name]
            view = self._buf[off:off + math.prod(shape)].reshape(shape)
            view[...] = values[name]
            views[name] = view
        for name in ("w", "yp", "err", "out", "keep"):  # scratch of one sample, not packed
            views[name] = np.zeros(lay[name][1])
        self._oe = regressor == "output-error"
        self._guard = GUARDS[guard]
        self._opt = np.array([int(self._oe), self._guard, int(normalized), int(bound is not None)],
                             dtype=np.int64)
        self._st = LmsState(**views, cnt=self._cnt, opt=self._opt)
        # the base class's arrays become the views
        self._XS, self._US = views["XS"], views["US"]
        self._ysr, self._yst, self._us = views["ysr"], views["yst"], views["us"]
        self._init = (views["ai"].copy(), views["beta"].copy())
        self._set_ratio()
        self._sizes: tuple[int, int, int, int, int] = (nf, p, n_beta, self._m, self._r)
        self._use_kernels("auto")

    def _use_kernels(self, kind: str = "auto", step_min: int = _choice.LMS_STEP_MIN) -> None:
        """Bind the compiled forms: ``"auto"`` (the rule of
        :mod:`equivsys.identify._kernel_choice`, the streaming step specialized after
        ``step_min`` updates), or forced ``"specialized"`` or ``"generic"``; all give the same
        numbers."""
        sizes = self._sizes
        self._bind_choice(_choice.KernelChoice(
            lambda spec: _lms_generated.lms_kernels(*sizes, specialize=spec),
            _lms_generated.lms_specializable(*sizes),
            lambda func: _lms_generated.lms_ready(*sizes, func),
            _choice.LMS_RUN_MIN, step_min, kind))

    def _set_ratio(self) -> None:
        st = self._st
        st.ratio[0] = st.yst[0] / st.ysr[0]
        st.ratio[1:] = (st.yst[:, None] / st.us[None, :]).ravel()
        # x * 1.0 == x bit for bit: run() skips the unit conversion when every factor is 1
        self._unit_alpha = bool(st.ratio[0] == 1.0)
        self._unit_beta = bool(np.all(st.ratio[1:] == 1.0))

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

    # -- options ------------------------------------------------------------------------------
    @property
    def warm_start(self) -> bool:
        """Whether updates wait until the regressor stores hold real samples (the ``"count"``
        guard)."""
        return self.guard == "count"

    @property
    def normalized(self) -> bool:
        """Whether the step is divided by ``eps + |phi|^2`` (NLMS)."""
        return bool(self._opt[_kernels.OPT_NORM])

    @property
    def eps(self) -> float:
        """Regularization of the normalized step, squared internal units."""
        return float(self._st.par[_kernels.PAR_EPS])

    @property
    def divergence_bound(self) -> float | None:
        """Bound of the divergence check (physical units), None when the check is off."""
        if not self._opt[_kernels.OPT_CHECK]:
            return None
        return bound_from_stored(float(self._st.par[_kernels.PAR_BOUND]))

    @property
    def diverged_at(self) -> int | None:
        """The sample (counted from the start or the last :meth:`reset`) at which divergence
        was flagged, or None."""
        k = int(self._cnt[_kernels.CNT_DIVERGED])
        return None if k < 0 else k

    # -- streaming and batch --------------------------------------------------------------
    def update(self, y, u) -> tuple[np.ndarray, np.ndarray]:
        """Process one sample: predict ``y(k)`` from the past, update, then store y(k), u(k).

        Parameters
        ----------
        y : array_like, shape (r,)
            Measurement at sample k (physical units); a number when r = 1.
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
        ValueError, TypeError
            On a wrong shape or a non-finite, complex or non-numeric entry (naming ``y`` or
            ``u``); the filter's state is then unchanged.

        Notes
        -----
        An update the divergence check refuses is not an error: the prediction and error are
        returned, the weights are kept and :attr:`diverged_at` is set.

        Examples
        --------
        >>> from equivsys.identify import LMS
        >>> f = LMS(1, mu=0.1)
        >>> y_pred, err = f.update(1.0, 0.5)
        >>> y_pred.tolist(), err.tolist(), f.samples
        ([0.0], [1.0], 1)
        """
        # float64 vectors go straight to the fixed-signature step kernel, numbers and lists
        # after one conversion (step_vectors, shared with RLS); the kernel checks shapes and
        # finiteness before touching the state (-1 on failure)
        ya, ua = step_vectors(y, u, self._sample)
        out = np.empty(2 * self._r)
        code = self._step_k(self._buf, ya, ua, out, self._cnt, self._opt)
        if self._step_left:
            self._count_down()
        if code < 0:  # wrong shape or non-finite: nothing changed; raise the validator's error
            self._sample(y, u)
            raise ValueError("y, u: entries must be finite")  # pragma: no cover
        return out[: self._r], out[self._r:]

    def run(self, Y, U, history: str | int = "all") -> History:
        """Process a whole record in one compiled call; identical to N calls of :meth:`update`.

        Parameters
        ----------
        Y : array_like, shape (N, r)
            Measurements (a 1-d array when r = 1).
        U : array_like, shape (N, m)
            Controls (a 1-d array when m = 1).
        history : {"all", "final", "none"} or int
            Which weights to keep: after every sample (``"all"``, the default), after every
            k-th sample of the record (an int k >= 1: samples k-1, 2k-1, ...), only the final
            ones (``"final"``, one row) or none (``"none"``; :attr:`alpha` and :attr:`beta`
            hold the final weights). Predictions and errors are kept for every sample.

        Returns
        -------
        History
            Coefficients (rows listed in ``History.index``), predictions and errors, the number
            of updates and the divergence flag.

        Examples
        --------
        >>> import numpy as np
        >>> from equivsys.identify import LMS
        >>> rng = np.random.default_rng(0)
        >>> u = rng.standard_normal(500); y = np.zeros(500)
        >>> for k in range(1, 500): y[k] = 0.9 * y[k - 1] + 0.4 * u[k - 1]
        >>> f = LMS(1, mu=0.02)
        >>> h = f.run(y, u, history="final")
        >>> h.alpha.shape, h.index.tolist(), bool(np.array_equal(h.alpha[0], f.alpha))
        ((1, 1), [499], True)
        >>> LMS(1, mu=50.0).run(y, u, history="none").diverged_at  # mu far too large
        57
        """
        every = history_every(history)
        Y, U = self._record(Y, U)
        N = Y.shape[0]
        st = self._st
        rows = N // every if every else 0
        H_ai = np.empty((rows, st.ai.shape[0]))
        H_beta = np.empty((rows,) + st.beta.shape)
        H_yp = np.empty((N, self._r))
        H_err = np.empty((N, self._r))
        k0 = int(st.cnt[0])
        run_k = self._choice.run_kernel(N)
        ups = run_k(Y, U, st.af, st.ai, st.beta, st.XS, st.US, st.mua, st.mub, st.ysr, st.yst,
                    st.us, st.ratio, self._opt, st.par, st.cnt, every, H_ai, H_beta, H_yp, H_err)
        if history == "final":
            H_ai, H_beta = st.ai[None].copy(), st.beta[None].copy()
            if N == 0:
                H_ai, H_beta = H_ai[:0], H_beta[:0]
        index = history_index(history, every, N)
        # x * 1.0 == x bit for bit: skip the unit conversion when every factor is 1
        alpha = H_ai if self._unit_alpha else H_ai * self._alpha_ratio()
        beta = H_beta if self._unit_beta else self._beta_to_phys(H_beta)
        div = int(st.cnt[_kernels.CNT_DIVERGED])
        diverged_at = None if div < 0 else div - k0
        return History(alpha=alpha, beta=beta, y_pred=H_yp, error=H_err, updates=int(ups),
                       diverged_at=diverged_at, index=index)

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
        """Restore the initial coefficients, empty the stores, zero the counters and clear the
        divergence flag."""
        st = self._st
        st.ai[:] = self._init[0]
        st.beta[...] = self._init[1]
        st.XS[...] = 0.0
        st.US[...] = 0.0
        st.cnt[:] = (0, 0, -1)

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
        return _state.take_snapshot(self._st)

    def restore(self, snap: LmsSnapshot) -> None:
        """Restore a :meth:`snapshot` of this filter (the same sizes).

        Parameters
        ----------
        snap : LmsSnapshot
            From :meth:`snapshot`.
        """
        _state.put_snapshot(self._st, snap)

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
        return {"m": self._m, "r": self._r, "n_beta": self._n_beta, **_state.config_part(self)}

    def _state_part(self) -> dict:
        return _state.state_part(self._st, self._init, self.diverged_at)

    def _load_state_part(self, r: Reader) -> None:
        self._init = _state.load_state_part(r, self._st)

    _read_config = staticmethod(_state.read_config)
