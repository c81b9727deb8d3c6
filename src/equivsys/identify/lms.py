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

from typing import Any

import numpy as np
from numpy.typing import ArrayLike

from equivsys.identify._lms_core import _LmsCore
from equivsys.identify._lms_options import DIVERGENCE_BOUND, EPS
from equivsys.identify._lms_state import STATE_VERSION, LmsSnapshot, LmsState
from equivsys.identify.regressor import as_real_array, positive_int
from equivsys.models import ArmaModel
from equivsys.state import Reader, StateFileError, register

__all__ = ["LMS", "LmsState", "LmsSnapshot"]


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
