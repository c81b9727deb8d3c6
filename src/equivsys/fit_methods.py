"""The identifiers behind ``equivsys identify``: one model from an estimation record, by name.

:func:`fit_model` runs batch least squares or one of the recursive identifiers of chapter II
(RLS, LMS, normalized LMS, IMLMS) on outputs and inputs scaled to unit RMS, with a divergence
check whose bound (:func:`divergence_bound`) follows from the record; :mod:`equivsys.fit_file`
validates and writes the model.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from equivsys.identify import IMLMS, LMS, RLS, check_excitation, fit_arx
from equivsys.models import ArmaModel

__all__ = ["METHODS", "NLMS_MU", "FitError", "DivergedError", "divergence_bound", "fit_model",
           "known_model_problem"]

METHODS = ("arx", "rls", "lms", "nlms", "imlms")
#: Default step size of the normalized LMS (``--method nlms``): the step is divided by
#: ``eps + |phi|^2``, so mu is a fraction of the a-posteriori correction (0 < mu <= 1).
NLMS_MU = 0.1


class FitError(ValueError):
    """Settings that cannot be used with this record (one-line message, starting with the
    Python argument it is about: ``"split: ..."``)."""


class DivergedError(FitError):
    """A recursive identifier diverged on the estimation record (its divergence check flagged
    sample ``sample``: a prediction or the parameters' 1-norm went beyond ``bound``).

    Parameters
    ----------
    method : str
        The identifier (``"lms"``, ``"nlms"``, ``"imlms"``).
    sample : int
        The sample of the estimation record at which the check flagged, counted from 0.
    bound : float
        The bound of the check, physical units (see :func:`divergence_bound`).

    Examples
    --------
    >>> str(DivergedError("lms", 583, 1.6e4))
    "mu: lms diverged at sample 583 (parameters beyond 1.6e+04): reduce mu (or use method='nlms')"
    """

    def __init__(self, method: str, sample: int, bound: float) -> None:
        self.method, self.sample, self.bound = method, int(sample), float(bound)
        self.detail = f"{method} diverged at sample {sample} (parameters beyond {bound:.2g})"
        super().__init__(f"mu: {self.detail}: reduce mu (or use method='nlms')")


def _scale(a: np.ndarray) -> np.ndarray:
    s = np.sqrt(np.mean(a ** 2, axis=0))
    return np.where(s > 0, s, 1.0)


#: Margin of :func:`divergence_bound` over the largest coefficients of a sane model.
DIVERGENCE_MARGIN = 1e3


def divergence_bound(Y: np.ndarray, U: np.ndarray, order: int) -> float:
    """Bound of the recursive identifiers' divergence check used by :func:`fit_model`.

    A stable denominator of order n, ``prod (1 - p_i z^-1)`` with ``|p_i| <= 1``, has
    coefficients of 1-norm at most ``2^n``; on data scaled to unit RMS (the YNORM/UNORM of
    Appendix II) a numerator is of the same size, ``y_rms / u_rms`` times that in physical units,
    and a prediction stays of the size of ``max |y|``. The bound is :data:`DIVERGENCE_MARGIN`
    times the largest of these, so that a model it stops is no model of the record.

    Parameters
    ----------
    Y : ndarray, shape (N, r)
        Outputs of the estimation record.
    U : ndarray, shape (N, m)
        Its inputs.
    order : int
        Denominator order n.

    Returns
    -------
    float
        The bound, physical units (those of the weights and the predictions).

    Examples
    --------
    >>> import numpy as np
    >>> divergence_bound(np.ones((5, 1)), np.ones((5, 1)), 3)
    8000.0
    """
    ratio = float(np.max(_scale(Y)) / np.min(_scale(U)))
    peak = float(np.max(np.abs(Y))) if Y.size else 0.0
    return DIVERGENCE_MARGIN * max(2.0 ** int(order) * max(1.0, ratio), peak)


def fit_model(method: str, Y: np.ndarray, U: np.ndarray, order: int, *,
              dt: float | None = None,
              mu: float | None = None, known_model: ArmaModel | None = None,
              direct: bool = False, delay: int = 1) -> ArmaModel:
    """Fit one model with the named identifier on an estimation record.

    Parameters
    ----------
    method : {"arx", "rls", "lms", "nlms", "imlms"}
        :func:`~equivsys.identify.fit_arx` (batch least squares); :class:`~equivsys.identify.RLS`
        (exact warm start); :class:`~equivsys.identify.LMS` (eqs 2.38/2.40, on outputs and
        inputs scaled to unit RMS, the YNORM/UNORM of Appendix II, with a warm start); its
        normalized variant ``LMS(normalized=True)``; or :class:`~equivsys.identify.IMLMS`
        (eqs 2.69/2.73, warm start) around the modes of ``known_model``. A recursive filter
        that diverges (its divergence check, with the bound :func:`divergence_bound`) is a
        :class:`DivergedError` naming ``mu``.
    Y : ndarray, shape (N, r)
        Outputs.
    U : ndarray, shape (N, m)
        Inputs.
    order : int
        Denominator order n (for imlms: the total, known plus incremental).
    dt : float, optional
        Sample period, s.
    mu : float, optional
        LMS/IMLMS step size (default .005, the chapter III value); nlms: the fraction of the
        normalized step, 0 < mu <= 1 (default :data:`NLMS_MU` = .1).
    known_model : ArmaModel, optional
        imlms: the model whose denominator is held fixed (z domain, no direct term, delay 1:
        :func:`known_model_problem`).
    direct : bool
        arx only: fit a direct term.
    delay : int
        arx only: input delay, samples.

    Returns
    -------
    ArmaModel
        The model at the end of the record.

    Raises
    ------
    FitError
        An option the method cannot use, or one missing; :class:`DivergedError` when a
        recursive identifier diverges.
    equivsys.identify.ExcitationError
        The input is zero on every equation's regressors, whatever the method
        (:func:`~equivsys.identify.check_excitation`).

    Warns
    -----
    equivsys.identify.InsufficientExcitation
        The regression of eq 2.30 of this order is rank deficient, whatever the method.

    Examples
    --------
    >>> import numpy as np
    >>> rng = np.random.default_rng(0)
    >>> U = rng.standard_normal((300, 1)); Y = np.zeros((300, 1))
    >>> for k in range(1, 300): Y[k] = 0.9 * Y[k - 1] + 0.4 * U[k - 1]
    >>> round(float(fit_model("rls", Y, U, 1).alpha[0]), 9)
    0.9
    """
    if method not in METHODS:
        raise FitError(f"method: expected one of {', '.join(METHODS)}, got {method!r}")
    if (direct or delay != 1) and method != "arx":
        raise FitError(f"{'direct' if direct else 'delay'}: only the arx method fits a "
                       f"direct term or a delay, not {method}")
    if known_model is not None and method != "imlms":
        raise FitError(f"known_model: only used by the imlms method, not {method}")
    r, m = Y.shape[1], U.shape[1]
    if method == "arx":
        return fit_arx(Y, U, order, direct=direct, delay=delay, dt=dt)
    if method == "imlms":
        if known_model is None:
            raise FitError("known_model: the imlms method needs the model whose modes it "
                           "holds (a model.json)")
        problem = known_model_problem(known_model)
        if problem:
            raise FitError(f"known_model: {problem}")
        if order - known_model.n < 1:
            raise FitError(f"order: {order} must exceed the known model's order "
                           f"{known_model.n} for imlms (the incremental order is the "
                           "difference)")
        if known_model.dt is not None and dt is not None and \
                not math.isclose(known_model.dt, dt):
            raise FitError(f"known_model: sampled at dt = {known_model.dt} s, the record at "
                           f"{dt} s")
    # the recursive filters minimize the same equation error (eq 2.30) sample by sample: a
    # record that leaves it undetermined is refused or noted as fit_arx would
    check_excitation(Y, U, order)
    if method == "rls":
        f = RLS(order, m, r, dt=dt)
        f.run(Y, U)
        return f.model
    step = (NLMS_MU if method == "nlms" else 0.005) if mu is None else mu
    bound = divergence_bound(Y, U, order)
    scales: dict[str, Any] = dict(y_scale=_scale(Y), u_scale=_scale(U), dt=dt,
                                  divergence_bound=bound)
    if method in ("lms", "nlms"):
        lms = LMS(order, m, r, mu=step, warm_start=True, normalized=method == "nlms",
                  **scales)
        lms.run(Y, U, history="none")
        _check_diverged(lms, method, bound)
        return lms.model
    assert known_model is not None  # checked above
    im = IMLMS(known_model.alpha, order - known_model.n, m, r, step, step, warm_start=True,
               **scales)
    im.run(Y, U, history="none")
    _check_diverged(im, method, bound)
    return im.model


def known_model_problem(model: ArmaModel) -> str | None:
    """Why a model cannot be the known model of the imlms method, or None.

    IMLMS (eqs 2.69/2.73) holds the known model's denominator ``alpha`` fixed as z-domain
    modes and identifies an incremental denominator and a whole numerator of unit delay with
    no direct term; nothing else of the known model is used. A model of the s domain (its
    ``alpha`` are no z-domain modes), with a direct term or with a delay other than 1 (a
    structure the identified model cannot have) would be used wrongly or in part, silently.

    Parameters
    ----------
    model : ArmaModel
        The candidate known model.

    Returns
    -------
    str or None
        The reason, starting with the entry of the model file (``"model.domain: ..."``).

    Examples
    --------
    >>> known_model_problem(ArmaModel([0.9], [0.4], dt=0.1)) is None
    True
    >>> known_model_problem(ArmaModel([-2.0], [1.0], domain="s"))
    "model.domain: 's', but imlms holds the known modes in the z domain"
    """
    if model.domain != "z":
        return f"model.domain: {model.domain!r}, but imlms holds the known modes in the z domain"
    if model.has_direct:
        return ("model.direct: imlms identifies no direct term, so the known model's would "
                "be dropped; give a model without one")
    if model.delay != 1:
        return (f"model.delay: {model.delay}, but imlms identifies a numerator of delay 1; "
                "give a model of delay 1")
    return None


def _check_diverged(f: LMS | IMLMS, method: str, bound: float) -> None:
    if f.diverged_at is not None:
        raise DivergedError(method, f.diverged_at, bound)
