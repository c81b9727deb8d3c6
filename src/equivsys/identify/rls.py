"""Recursive least squares baseline (spec 01 section 2.2, eqs 2.15/2.16).

Stacked form of spec 01 section 3.3: ``theta = [alpha (n); beta.ravel()]`` (beta in the API
layout (n_beta, r, m), C order) and, for output l, ``phi_l = [y_l(k-1..k-n); vec(B_l)]`` with
only output l's numerator entries non-zero. The r scalar equations of one sample are
processed sequentially::

    P <- P / lambda                                    (forgetting, once per sample)
    e_l   = y_l - phi_l' theta
    theta = theta + P phi_l e_l / (1 + phi_l' P phi_l)
    P     = P - P phi_l phi_l' P / (1 + phi_l' P phi_l)   (2.16)
"""

from __future__ import annotations

import numpy as np

from equivsys.identify import _kernels
from equivsys.identify.regressor import History, RecursiveFilter, as_real_array, positive_int
from equivsys.models import ArmaModel

__all__ = ["RLS"]


class RLS(RecursiveFilter):
    """Recursive least squares on the shared-denominator MIMO ARMA model.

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
    p0 : float
        Initial covariance ``P(0) = p0 * I`` (large: weak prior), > 0.
    n_beta : int, optional
        Numerator order, 1 <= n_beta <= n (default n).
    regressor : {"equation-error", "output-error"}
        Stored past outputs: measured or predicted.
    normalization : {"consistent", "listing"}
        Scaling mode of spec 01 section 4.3.
    y_scale : float or array_like of shape (r,)
        Output scale.
    u_scale : float or array_like of shape (m,)
        Input scale.
    alpha0 : array_like of shape (n,), optional
        Initial denominator (default zeros).
    beta0 : array_like of shape (n_beta, r, m), optional
        Initial numerator (default zeros).
    dt : float, optional
        Sample period in seconds, carried into :attr:`model`.

    Examples
    --------
    >>> import numpy as np
    >>> rng = np.random.default_rng(0)
    >>> u = rng.standard_normal(200); y = np.zeros(200)
    >>> for k in range(1, 200): y[k] = 0.9 * y[k-1] + 0.4 * u[k-1]
    >>> f = RLS(1)
    >>> h = f.run(y, u)
    >>> round(float(f.alpha[0]), 6), round(float(f.beta[0, 0, 0]), 6)
    (0.9, 0.4)
    """

    def __init__(self, n: int, m: int = 1, r: int = 1, forgetting: float = 1.0,
                 p0: float = 1e6, *, n_beta: int | None = None,
                 regressor: str = "equation-error", normalization: str = "consistent",
                 y_scale=1.0, u_scale=1.0, alpha0=None, beta0=None, dt: float | None = None):
        n = positive_int(n, "n")
        n_beta = n if n_beta is None else positive_int(n_beta, "n_beta", 1, n)
        lam = float(as_real_array(forgetting, "forgetting"))
        if not 0.0 < lam <= 1.0:
            raise ValueError(f"forgetting: expected 0 < forgetting <= 1, got {lam}")
        p0 = float(as_real_array(p0, "p0"))
        if p0 <= 0:
            raise ValueError(f"p0: expected a positive initial covariance scale, got {p0}")
        self._init_common(m, r, regressor, normalization, y_scale, u_scale, n, n_beta)
        self._n = n
        self.forgetting = lam
        self.dt = dt
        ratio = self._alpha_ratio()
        a0 = np.zeros(n)
        if alpha0 is not None:
            a0 = as_real_array(alpha0, "alpha0")
            if a0.shape != (n,):
                raise ValueError(f"alpha0: expected shape ({n},), got {a0.shape}")
            a0 = a0 / ratio
        b0 = self._initial_beta(beta0)
        self._theta = np.concatenate((a0, b0.ravel()))
        self._P = np.eye(self._theta.size) * p0
        self._init = (self._theta.copy(), self._P.copy())
        nt = self._theta.size
        self._run_k = _kernels.rls_kernel(n, n_beta, self._m, self._r)
        self._rec1 = (np.empty((1, nt)), np.empty((1, self._r)), np.empty((1, self._r)))

    def update(self, y, u) -> tuple[np.ndarray, np.ndarray]:
        """Process one sample; see :meth:`equivsys.identify.LMS.update`.

        Parameters
        ----------
        y : array_like, shape (r,)
            Measurement at sample k.
        u : array_like, shape (m,)
            Control applied at sample k.

        Returns
        -------
        y_pred, error : ndarray, shape (r,)
            Prediction from past data and ``y - y_pred``.
        """
        y, u = self._sample(y, u)
        rec = self._rec1
        self._run_k(y.reshape(1, -1), u.reshape(1, -1), self._theta, self._P, self._XS,
                         self._US, self._ysr, self._yst, self._us,
                         self.regressor == "output-error", self.forgetting, *rec)
        self._count += 1
        return rec[1][0].copy(), rec[2][0].copy()

    def run(self, Y, U) -> History:
        """Process a whole record in one compiled call; identical to repeated :meth:`update`.

        Parameters
        ----------
        Y : array_like, shape (N, r)
            Measurements.
        U : array_like, shape (N, m)
            Controls.

        Returns
        -------
        History
            Coefficients after every sample, predictions and errors.
        """
        Y, U = self._record(Y, U)
        N = Y.shape[0]
        H_theta = np.empty((N, self._theta.size))
        H_yp = np.empty((N, self._r))
        H_err = np.empty((N, self._r))
        self._run_k(Y, U, self._theta, self._P, self._XS, self._US, self._ysr, self._yst,
                         self._us, self.regressor == "output-error", self.forgetting, H_theta,
                         H_yp, H_err)
        self._count += N
        n = self._n
        beta = H_theta[:, n:].reshape((N, self._n_beta, self._r, self._m))
        return History(alpha=H_theta[:, :n] * self._alpha_ratio(),
                       beta=self._beta_to_phys(beta), y_pred=H_yp, error=H_err, updates=N)

    def reset(self) -> None:
        """Restore the initial estimate and covariance and empty the stores."""
        self._theta[:] = self._init[0]
        self._P[:] = self._init[1]
        self._XS[:] = 0.0
        self._US[:] = 0.0
        self._count = 0

    @property
    def n(self) -> int:
        """Denominator order."""
        return self._n

    @property
    def P(self) -> np.ndarray:
        """Current covariance matrix, shape (n + n_beta r m, n + n_beta r m) (a copy)."""
        return self._P.copy()

    @property
    def alpha(self) -> np.ndarray:
        """Current denominator estimate, shape (n,)."""
        return self._theta[: self._n] * self._alpha_ratio()

    @property
    def beta(self) -> np.ndarray:
        """Current numerator estimate, shape (n_beta, r, m), physical units."""
        b = self._theta[self._n:].reshape((self._n_beta, self._r, self._m))
        return self._beta_to_phys(b)

    @property
    def model(self) -> ArmaModel:
        """Current estimate as an :class:`~equivsys.ArmaModel`."""
        return ArmaModel(self.alpha, self.beta, dt=self.dt)
