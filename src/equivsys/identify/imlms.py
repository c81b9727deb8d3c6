"""Incremental-Mode LMS, IMLMS (section II-F, eqs 2.64-2.73, Appendix II listing).

A known (fixed) denominator of order n times an incremental part of order p whose
coefficients adapt::

    H(z) = sum_i B_i z^-i / [(1 - sum_i alpha_i z^-i)(1 - sum_f alpha_f z^-f)]       (2.66)
    y^_l(k) = sum_i alpha_i y_l(k-i) + sum_f alpha_f w_l(k-f) + sum_i sum_j B_i[l, j] u_j(k-i)
    w_l(k-f) = y_l(k-f) - sum_i alpha_i y_l(k-i-f)                                   (2.72)
    alpha_f(k+1) = alpha_f(k) + 2 mu_alpha_f sum_l e_l(k) w_l(k-f)                   (2.73)
    B_i[l, j](k+1) = B_i[l, j](k) + 2 mu_beta_i e_l(k) u_j(k-i)                      (2.40)

With measured regressors this is an LMS on the output prefiltered by the fixed denominator.
"""

from __future__ import annotations

import numpy as np

from equivsys.identify._lms_core import _LmsCore
from equivsys.identify._lms_options import DIVERGENCE_BOUND, EPS
from equivsys.identify._lms_state import STATE_VERSION
from equivsys.identify.regressor import as_real_array, positive_int
from equivsys.models import ArmaModel, combine_denominators
from equivsys.state import Reader, register

__all__ = ["IMLMS"]


@register("imlms", STATE_VERSION)
class IMLMS(_LmsCore):
    """Incremental-Mode LMS: adapt only new modes while the known denominator stays fixed.

    Parameters
    ----------
    known_alpha : array_like, shape (n,)
        Fixed (known) denominator coefficients, the listing's ``ALPHAF``.
    p : int
        Order of the incremental denominator (2 per added oscillatory mode).
    m : int
        Number of inputs.
    r : int
        Number of outputs.
    mu_alpha : float or array_like of shape (p,)
        Step sizes of the incremental coefficients (the listing's ``XMUD``); 0 freezes one.
    mu_beta : float or array_like of shape (n_beta,)
        Step sizes of the numerator by lag (the listing's ``XMUN``).
    n_beta : int, optional
        Numerator order, 1 <= n_beta <= n + p (default n + p, eq 2.66).
    regressor : {"equation-error", "output-error"}
        Stored past outputs: measured (eq 2.69) or predicted (the Appendix II listing).
    normalization : {"consistent", "listing"}
        Scaling mode (Appendix II; ``"listing"`` is consistent only for y_scale = 1).
    y_scale : float or array_like of shape (r,)
        Output scale YNORM.
    u_scale : float or array_like of shape (m,)
        Input scale UNORM.
    alpha0 : array_like of shape (p,), optional
        Initial incremental coefficients (default zeros).
    beta0 : array_like of shape (n_beta, r, m), optional
        Initial numerator, physical units (default zeros).
    guard : {None, "listing", "count"}
        Warm-up guard: ``"listing"`` skips updates while the oldest stored output of output 1
        is exactly zero (Appendix II); ``"count"`` skips the first n + p samples (the same as
        ``warm_start=True``).
    dt : float, optional
        Sample period in seconds, carried into :attr:`model`.
    warm_start : bool
        No update until the regressor stores hold real samples (the first n + p samples): the
        ``"count"`` guard, and the meaning of RLS's ``warm_start``; not with
        ``guard="listing"``. Default False.
    normalized : bool
        Normalized step: those of eqs 2.73 and 2.40 divided by ``eps + |phi(k)|^2``, phi the
        prefiltered regressors w (2.72) and the inputs (:mod:`equivsys.identify.lms`).
    eps : float
        Regularization of the normalized step, > 0, squared internal units (default 1e-6).
    divergence_bound : float or None
        Divergence check, as for :class:`~equivsys.identify.LMS` (default 1e100; None: off).

    Examples
    --------
    >>> f = IMLMS([0.5], 1, mu_alpha=0.01, mu_beta=0.01, alpha0=[0.2])
    >>> f.model.n
    2
    >>> [round(float(v), 3) for v in f.model.alpha]
    [0.7, -0.1]
    """

    def __init__(self, known_alpha, p: int, m: int = 1, r: int = 1, mu_alpha=0.005,
                 mu_beta=0.005, *, n_beta: int | None = None,
                 regressor: str = "equation-error", normalization: str = "consistent",
                 y_scale=1.0, u_scale=1.0, alpha0=None, beta0=None, guard: str | None = None,
                 dt: float | None = None, warm_start: bool = False, normalized: bool = False,
                 eps: float = EPS, divergence_bound: float | None = DIVERGENCE_BOUND):
        af = as_real_array(known_alpha, "known_alpha")
        if af.ndim != 1 or af.size < 1:
            raise ValueError(f"known_alpha: expected a non-empty 1-d array, got shape {af.shape}")
        p = positive_int(p, "p")
        n_total = af.size + p
        n_beta = n_total if n_beta is None else positive_int(n_beta, "n_beta", 1, n_total)
        self._setup(np.ascontiguousarray(af.copy()), p, m, r, n_beta, mu_alpha, mu_beta,
                    regressor, normalization, y_scale, u_scale, alpha0, beta0, guard, dt,
                    warm_start, normalized, eps, divergence_bound)

    @property
    def known_alpha(self) -> np.ndarray:
        """Fixed denominator coefficients, shape (n,) (a copy)."""
        return self._st.af.copy()

    @property
    def combined_alpha(self) -> np.ndarray:
        """Combined denominator of eq 2.65/2.68, shape (n + p,)."""
        return combine_denominators(self._st.af, self.alpha)

    @property
    def model(self) -> ArmaModel:
        """Combined model (order n + p) as an :class:`~equivsys.ArmaModel`."""
        return ArmaModel(self.combined_alpha, self.beta, dt=self.dt)

    def state_dict(self) -> dict:
        """Configuration and state (see :mod:`equivsys.state`).

        Returns
        -------
        dict
            Plain data.

        Examples
        --------
        >>> f = IMLMS([0.5], 1, mu_alpha=0.01, mu_beta=0.01)
        >>> sorted(f.state_dict())[:3]
        ['US', 'XS', 'ai']
        """
        return {"known_alpha": self._st.af.copy(), "p": int(self._st.ai.shape[0]), **self._config(),
                **self._state_part()}

    @classmethod
    def from_state_dict(cls, d) -> IMLMS:
        """Rebuild from :meth:`state_dict` (every entry checked). Version 1 dicts (without the
        normalized step and divergence check) load as filters without them.

        Parameters
        ----------
        d : dict
            The state dict.

        Returns
        -------
        IMLMS
            The filter, ready to continue.

        Examples
        --------
        >>> f = IMLMS([0.5], 1, mu_alpha=0.01, mu_beta=0.01)
        >>> IMLMS.from_state_dict(f.state_dict()).p
        1
        """
        r = Reader(d, "imlms")
        cfg = cls._read_config(r)
        af = r.array("known_alpha", ndim=1)
        p = r.int("p", 1, 100_000)
        f = cls(af, p, cfg.pop("m"), cfg.pop("r"), cfg.pop("mu_alpha"), cfg.pop("mu_beta"),
                **cfg)
        f._load_state_part(r)
        return f
