"""MIMO LMS adaptive filter with one shared denominator (eqs 2.25-2.40).

For each output ``l`` (sums over lags ``i`` and inputs ``j``)::

    y^_l(k)        = sum_i alpha_i y_l(k-i) + sum_i sum_j beta[i-1, l, j] u_j(k-i)   (2.28)
    e_l(k)         = y_l(k) - y^_l(k)                                               (2.30)
    alpha_i(k+1)   = alpha_i(k) + 2 mu_alpha_i sum_l e_l(k) y_l(k-i)                 (2.38)
    beta_ilj(k+1)  = beta_ilj(k) + 2 mu_beta_i e_l(k) u_j(k-i)                       (2.40)

with the regressor ``y_l(k-i)`` measured (``"equation-error"``) or predicted
(``"output-error"``), and the scalings YNORM/UNORM of Appendix II. IMLMS
(:mod:`equivsys.identify.imlms`) is the same filter on the output prefiltered by a fixed
denominator: prediction 2.69, the incremental denominator by 2.73 on the prefiltered regressors
``w_l(k-f)`` of 2.72 (``w = y`` for LMS), the numerator by 2.40.

Options (the warm start and the normalized step are off by default, and the divergence check,
on by default, changes no number of a run that does not diverge: with the defaults every number
is bit for bit that of the thesis's algorithm as above):

* **Warm start** (``warm_start=True``): no update until the regressor stores hold real samples,
  i.e. for the samples ``k < n_store`` (counted from the start or :meth:`~_LmsCore.reset`), with
  ``n_store = n`` for LMS and ``n + p`` for IMLMS; ``n_beta <= n_store``, so both stores are
  full from sample ``n_store`` on. It is the ``"count"`` guard of the kernels (one mechanism):
  IMLMS's ``guard="count"`` and ``warm_start=True`` are the same thing. RLS's ``warm_start``
  has the same meaning (no equation before sample ``max(n, n_beta) = n``). The other guard,
  ``"listing"`` (IMLMS only), is the Appendix II listing's test: no update while the oldest
  stored output of output 1 is exactly zero; it depends on the data (a zero measurement stops
  an update, an output-error filter started with ``beta0 = 0`` never starts) and cannot be
  combined with ``warm_start``.
* **Normalized step** (``normalized=True``, NLMS): the steps of 2.73 (2.38) and 2.40 are divided
  by ``eps + |phi(k)|^2``::

      alpha_f(k+1)  = alpha_f(k) + 2 mu_alpha_f sum_l e_l(k) w_l(k-f) / (eps + |phi(k)|^2)
      beta_ilj(k+1) = beta_ilj(k) + 2 mu_beta_i e_l(k) u_j(k-i) / (eps + |phi(k)|^2)

  where ``phi(k)`` is the sample's regressor in the stacked form of RLS (eqs 2.15/2.16,
  :mod:`equivsys.identify.rls`): one regressor ``phi_l = [w_l(k-1..k-p); u(k-1..k-n_beta) in
  output l's numerator slots]`` per output, and ``|phi(k)|^2 = sum_l |phi_l|^2 = sum_l sum_f
  w_l(k-f)^2 + r sum_i sum_j u_j(k-i)^2``, the trace of the r x r Gram matrix of the ``phi_l``.
  Everything is in the filter's internal (YNORM/UNORM-scaled) units, so ``eps`` (> 0, default
  1e-6) is in squared scaled units; it only keeps the step finite when the regressor vanishes and
  should be small against ``|phi|^2`` of the data. With one step size mu for all weights, the
  a-posteriori error ``e+ = (I - 2 mu G / (eps + tr G)) e`` (G the Gram matrix) does not grow for
  any ``0 < mu <= 1``, whatever the signals' scale (plain LMS needs mu below a bound that scales
  with ``1 / |phi|^2``). For r = 1 this is the textbook NLMS ``w += mu' e x / (eps + x'x)`` with
  ``mu' = 2 mu`` (padasip's ``FilterNLMS``).
* **Divergence check** (``divergence_bound``, default 1e100; ``None`` turns it off): an update
  is refused when a prediction ``|y^_l(k)|``, or the 1-norm of the weights the update would
  give (the sum of the magnitudes of ``alpha`` and ``beta``, so that no single weight exceeds
  it either), is not finite or exceeds the bound, in physical units (those of :attr:`alpha`,
  :attr:`beta` and the predictions; the 1-norm is one sum per sample, cheaper than a test per
  weight). The first such sample is recorded
  (:attr:`~_LmsCore.diverged_at`, :attr:`History.diverged_at`) and from then on the filter
  does not adapt: its weights stay those before that sample (never inf or NaN), ``updates``
  stops counting, predictions and errors are still produced, :meth:`~_LmsCore.reset` or
  :meth:`~_LmsCore.restore` clears the flag. The default bound is far beyond any model a
  filter can hold usefully and far below overflow (products of two bounded values stay
  finite); give a tighter one to be told earlier. With the check off the arithmetic is IEEE as
  in the listings (weights may grow to inf and NaN). Inside an
  :class:`~equivsys.controller.AdaptiveController` the controller's own rule applies instead
  (non-finite weights restart the identifier, event ``reinit-identifier``): its compiled step
  runs the filter with the check off.
* **History** (``run(..., history=...)``): every sample (``"all"``), every k-th (an int k),
  the final weights only (``"final"``) or none (``"none"``; the filter's :attr:`alpha`,
  :attr:`beta` are the final ones). Predictions and errors are always kept for every sample.

The filter's numbers live in one packed buffer (:func:`~equivsys.identify._kernels.
lms_layout`); :attr:`~_LmsCore.compiled_state` names its parts, and every compiled path (the
streaming step, the record loop, the adaptive controller's compiled step) runs the one formula
:func:`~equivsys.identify._kernels.lms_sample` on them, with the options as run-time flags of
the compiled state (``opt``, ``par``).
"""

from __future__ import annotations

import math
from typing import Any, NamedTuple

import numpy as np
from numpy.typing import ArrayLike

from equivsys._codegen import fixed_size
from equivsys.identify import _kernels
from equivsys.identify.regressor import (
    History,
    RecursiveFilter,
    as_real_array,
    flag,
    positive_int,
    sample_period,
    step_vector,
    step_vectors,
)
from equivsys.models import ArmaModel
from equivsys.state import Reader, StateFileError, register

__all__ = ["LMS", "LmsState", "LmsSnapshot"]

_GUARDS = {None: _kernels.GUARD_NONE, "none": _kernels.GUARD_NONE,
           "listing": _kernels.GUARD_LISTING, "count": _kernels.GUARD_COUNT}
#: Default of ``eps`` (normalized step), squared internal units.
EPS = 1e-6
#: Default of ``divergence_bound``, physical units.
DIVERGENCE_BOUND = 1e100
_DBL_MAX = float(np.finfo(np.float64).max)
#: Version of the LMS/IMLMS state dicts (2: warm start, normalized step, divergence check).
STATE_VERSION = 2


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
    cnt : ndarray of int64, shape (3,)
        ``[samples seen, samples whose weights were updated, sample at which divergence was
        flagged (-1: none)]``.
    opt : ndarray of int64, shape (4,)
        Run-time options: ``[output_error (0/1), guard code (0 none, 1 listing, 2 count =
        warm start), normalized (0/1), divergence check (0/1)]``.
    ratio : ndarray, shape (1 + r m,)
        Internal to physical units: ``yst[0] / ysr[0]`` for alpha, then ``yst[l] / us[j]``
        for beta entry ``(l, j)``.
    par : ndarray, shape (2,)
        Float options: ``[eps of the normalized step, divergence bound]``.
    keep : ndarray, shape (p + n_beta r m,)
        Scratch of one sample: the weights before the update (the divergence check).

    Examples
    --------
    >>> from equivsys.identify import LMS
    >>> st = LMS(2, normalized=True).compiled_state
    >>> st.XS.shape, st.opt.tolist(), st.cnt.tolist()
    ((2, 1), [0, 0, 1, 1], [0, 0, -1])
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
    par: np.ndarray
    keep: np.ndarray


fixed_size(LmsState, "cnt", "opt", "par")


class LmsSnapshot(NamedTuple):
    """A copy of an LMS/IMLMS filter's mutable state, to restart it (:meth:`_LmsCore.restore`).

    Parameters
    ----------
    ai, beta, XS, US : ndarray
        As in :class:`LmsState`.
    cnt : ndarray of int64, shape (3,)
        Counters (as in :class:`LmsState`).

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


def _history_every(history: object) -> int:
    """The kernel's row interval for ``history``: k >= 1, or 0 for "final"/"none"."""
    if isinstance(history, str):
        if history == "all":
            return 1
        if history in ("final", "none"):
            return 0
    elif isinstance(history, int | np.integer) and not isinstance(history, bool | np.bool_):
        if history >= 1:
            return int(history)
    raise ValueError(f"history: expected 'all', 'final', 'none' or a positive integer k "
                     f"(every k-th sample), got {history!r}")


def _positive(value, name: str, what: str, allow_inf: bool = False) -> float:
    """``value`` as a float > 0 (finite unless ``allow_inf``), else a named error."""
    if isinstance(value, bool | np.bool_) or not isinstance(value, int | float | np.integer |
                                                             np.floating):
        raise TypeError(f"{name}: expected a positive number ({what}), got {value!r}")
    v = float(value)
    if not (v > 0 and (allow_inf or math.isfinite(v))):
        raise ValueError(f"{name}: expected a positive number ({what}), got {value!r}")
    return v


class _LmsCore(RecursiveFilter):
    """Shared body of LMS and IMLMS: an LMS on the output prefiltered by a fixed denominator."""

    def _setup(self, alpha_fixed, p, m, r, n_beta, mu_alpha, mu_beta, regressor, normalization,
               y_scale, u_scale, alpha0, beta0, guard, dt, warm_start=False, normalized=False,
               eps=EPS, divergence_bound=DIVERGENCE_BOUND):
        # every argument is checked before anything is built
        if guard not in _GUARDS:
            raise ValueError(f"guard: expected None, 'listing' or 'count', got {guard!r}")
        warm_start = flag(warm_start, "warm_start")
        normalized = flag(normalized, "normalized")
        if warm_start:
            if guard == "listing":
                raise ValueError("warm_start: True is the 'count' guard and cannot be combined "
                                 "with guard='listing'")
            guard = "count"
        eps = _positive(eps, "eps", "the normalized step's regularization, squared internal "
                        "units")
        bound = (None if divergence_bound is None else
                 _positive(divergence_bound, "divergence_bound",
                           "a bound on the predictions and the weights' 1-norm, inf or None",
                           allow_inf=True))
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
                      # inf is stored as the largest double: "<= bound" then fails for inf too
                      par=[eps, 0.0 if bound is None else min(bound, _DBL_MAX)], ratio=0.0)
        views = {}
        for name in _kernels._PACKED:
            off, shape = lay[name]
            view = self._buf[off:off + math.prod(shape)].reshape(shape)
            view[...] = values[name]
            views[name] = view
        for name in ("w", "yp", "err", "out", "keep"):  # scratch of one sample, not packed
            views[name] = np.zeros(lay[name][1])
        self._oe = regressor == "output-error"
        self._guard = _GUARDS[guard]
        self._opt = np.array([int(self._oe), self._guard, int(normalized), int(bound is not None)],
                             dtype=np.int64)
        self._st = LmsState(**views, cnt=self._cnt, opt=self._opt)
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
        b = float(self._st.par[_kernels.PAR_BOUND])
        return math.inf if b == _DBL_MAX else b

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
        every = _history_every(history)
        Y, U = self._record(Y, U)
        N = Y.shape[0]
        st = self._st
        rows = N // every if every else 0
        H_ai = np.empty((rows, st.ai.shape[0]))
        H_beta = np.empty((rows,) + st.beta.shape)
        H_yp = np.empty((N, self._r))
        H_err = np.empty((N, self._r))
        k0 = int(st.cnt[0])
        ups = self._run_k(Y, U, st.af, st.ai, st.beta, st.XS, st.US, st.mua, st.mub, st.ysr,
                          st.yst, st.us, st.ratio, self._opt, st.par, st.cnt, every,
                          H_ai, H_beta, H_yp, H_err)
        if history == "final":
            H_ai, H_beta = st.ai[None].copy(), st.beta[None].copy()
            if N == 0:
                H_ai, H_beta = H_ai[:0], H_beta[:0]
        if every == 1:
            index = None
        elif every:
            index = np.arange(every - 1, rows * every, every)
        else:
            index = np.arange(N - 1 if history == "final" and N else N, N)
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
        cnt = np.asarray(snap.cnt)
        if cnt.shape != st.cnt.shape:
            raise ValueError(f"snap.cnt: expected shape {st.cnt.shape}, got {cnt.shape}")
        for name in ("ai", "beta", "XS", "US"):
            getattr(st, name)[...] = getattr(snap, name)
        st.cnt[:] = cnt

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
                "dt": self.dt, "normalized": self.normalized, "eps": self.eps,
                "divergence_bound": self.divergence_bound}

    def _state_part(self) -> dict:
        st = self._st
        return {"ai": st.ai.copy(), "beta": st.beta.copy(), "XS": st.XS.copy(),
                "US": st.US.copy(), "count": int(st.cnt[0]), "updates": int(st.cnt[1]),
                "diverged_at": self.diverged_at,
                "init_ai": self._init[0].copy(), "init_beta": self._init[1].copy()}

    def _load_state_part(self, r: Reader) -> None:
        st = self._st
        vals = {name: r.array(name, getattr(st, name).shape, finite=name in ("ai", "beta"))
                for name in ("ai", "beta", "XS", "US")}
        count = r.int("count", 0)
        updates = r.int("updates", 0, count)
        # version 1 (before the divergence check) has no flag
        div = r.int("diverged_at", 0, count - 1) if r.has("diverged_at") else -1
        init_ai = r.array("init_ai", st.ai.shape)
        init_beta = r.array("init_beta", st.beta.shape)
        for name, v in vals.items():
            getattr(st, name)[...] = v
        st.cnt[:] = (count, updates, div)
        self._init = (init_ai, init_beta)

    @staticmethod
    def _read_config(r: Reader) -> dict:
        m = r.int("m", 1, 10_000)
        rr = r.int("r", 1, 10_000)
        dt = None if not r.has("dt") else r.float("dt", 0.0)
        guard = None if not r.has("guard") else r.str("guard", ("listing", "count"))
        # version 1 dicts (before these options) hold neither: the filter they describe had
        # no normalized step and no divergence check
        normalized = r.bool("normalized") if r.has("normalized") else False
        eps = r.float("eps", 0.0) if r.has("eps") else EPS
        bound = (r.float("divergence_bound", 0.0, finite=False) if r.has("divergence_bound")
                 else None)
        return dict(m=m, r=rr, n_beta=r.int("n_beta", 1, 100_000),
                    mu_alpha=r.array("mu_alpha", ndim=1), mu_beta=r.array("mu_beta", ndim=1),
                    regressor=r.str("regressor"), normalization=r.str("normalization"),
                    y_scale=r.array("y_scale", (rr,)), u_scale=r.array("u_scale", (m,)),
                    guard=guard, dt=dt, normalized=normalized, eps=eps, divergence_bound=bound)


@register("lms", STATE_VERSION)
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
    warm_start : bool
        No update until the regressor stores hold real samples (the first n samples); the
        meaning of RLS's ``warm_start`` (module docstring). Default False: the thesis's start
        from empty (zero) stores.
    normalized : bool
        Normalized LMS: the steps divided by ``eps + |phi(k)|^2`` (module docstring, "Normalized
        step"); 0 < mu <= 1 then keeps the a-posteriori error from growing at any signal
        scale. Default False.
    eps : float
        Regularization of the normalized step, > 0, squared internal (scaled) units (default
        1e-6).
    divergence_bound : float or None
        Divergence check: refuse, and flag in :attr:`diverged_at` and ``History.diverged_at``,
        the first update whose prediction magnitude or resulting weights' 1-norm (sum of
        magnitudes) is not finite or exceeds this bound (physical units); the filter then
        stops adapting. ``inf`` checks finiteness only, None turns the check off (IEEE
        arithmetic as in the listings). Default 1e100.

    Examples
    --------
    >>> import numpy as np
    >>> f = LMS(1, mu=0.005, alpha0=[0.9], beta0=[0.4])
    >>> y_pred, err = f.update([0.0], [1.0])
    >>> y_pred, err = f.update([0.38], [1.0])
    >>> round(float(f.beta[0, 0, 0]), 6)
    0.3998

    The normalized step (NLMS) on a signal 1000 times larger, with the same mu:

    >>> rng = np.random.default_rng(0)
    >>> u = 1000 * rng.standard_normal(3000); y = np.zeros(3000)
    >>> for k in range(1, 3000): y[k] = 0.9 * y[k - 1] + 0.4 * u[k - 1]
    >>> g = LMS(1, mu=0.2, normalized=True, warm_start=True)
    >>> h = g.run(y, u, history="none")
    >>> [round(float(v), 6) for v in (g.alpha[0], g.beta[0, 0, 0])], h.diverged_at
    ([0.9, 0.4], None)
    """

    def __init__(self, n: int, m: int = 1, r: int = 1, mu: float = 0.005, *,
                 n_beta: int | None = None, mu_alpha: ArrayLike | None = None,
                 mu_beta: ArrayLike | None = None, regressor: str = "equation-error",
                 normalization: str = "consistent", y_scale: ArrayLike = 1.0,
                 u_scale: ArrayLike = 1.0, alpha0: ArrayLike | None = None,
                 beta0: ArrayLike | None = None, dt: float | None = None,
                 warm_start: bool = False, normalized: bool = False, eps: float = EPS,
                 divergence_bound: float | None = DIVERGENCE_BOUND) -> None:
        n = positive_int(n, "n")
        n_beta = n if n_beta is None else positive_int(n_beta, "n_beta", 1, n)
        mu_ = as_real_array(mu, "mu")
        if mu_.ndim != 0 or mu_ < 0:
            raise ValueError(f"mu: expected a scalar >= 0, got {mu_.tolist()}")
        self._n = n
        self._setup(np.zeros(0), n, m, r, n_beta,
                    mu_ if mu_alpha is None else mu_alpha, mu_ if mu_beta is None else mu_beta,
                    regressor, normalization, y_scale, u_scale, alpha0, beta0, None, dt,
                    warm_start, normalized, eps, divergence_bound)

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
        """Rebuild from :meth:`state_dict` (every entry checked). Version 1 dicts (without the
        warm start, normalized step and divergence check) load as filters without them.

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
        guard = cfg.pop("guard")
        if guard == "listing":
            raise StateFileError(f"{r.where}.guard: an LMS has no 'listing' guard (IMLMS only)")
        f = cls(n, cfg.pop("m"), cfg.pop("r"), n_beta=cfg.pop("n_beta"),
                warm_start=guard == "count", **cfg)
        f._load_state_part(r)
        return f
