"""Case evaluation of the chapter III studies: pure functions of a case's parameters.

Each evaluator takes the complete parameter dict of one case (see
:class:`~equivsys.studies.sweep.Sweep`) and returns a flat dict of metrics; nothing else goes in
or out, so a later batched engine can replace :func:`evaluate_batch` without touching the
studies. Randomness (measurement noise) only through ``numpy.random.default_rng(params["seed"])``.

Evaluators (``params["model"]``):

* ``"first-order"`` -- section III-A-2 (Table 3.3, Figs III-5...III-10): ``x' = a x + b u``,
  exact ZOH at ``rate_hz``, square wave ``u_con + u_amp sgn(sin(omega t))`` for ``excite_s``,
  then ``u = 0`` until ``duration_s`` (not stated in the thesis); first-order LMS; e_p (eq 3.7)
  of [alpha, beta] at the final time against the exact ZOH values.
* ``"modal"`` -- sections III-A-3 and III-C (Figs III-11, III-16): modes of eqs 3.26-3.28, pulsed
  wave (3.11), second-order LMS started at the truth scaled by ``1 -/+ init_error``; e_p of the
  denominator and of the numerator terms separately against mode 1 alone.
* ``"phase-gain"`` -- section III-A-4 (Figs III-12...III-14, eqs 3.15-3.23): AR(2) LMS on
  ``sin(omega t)``; in-phase/quadrature sums over one period after the transient; phase, gain
  and RMS prediction error.
* ``"n-parameters"`` -- section III-B (Fig III-15): a plant family of growing parameter count
  ``n + n r m``, LMS denominator and numerator error and the batch least-squares numerator
  (eq 2.63) with the final LMS denominator.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from equivsys.identify import LMS, estimate_numerator
from equivsys.models import StateSpace, discretize, parameter_error, theoretical_arma
from equivsys.sim.plants import simulate_open_loop
from equivsys.sim.signals import pulsed_wave, sample_times, square_wave
from equivsys.systems import modal_plant

__all__ = ["evaluate_case", "evaluate_batch", "EVALUATORS", "N_PARAMETER_PLANTS"]

#: Coefficients larger than this (physical units) count as divergence.
_BIG = 1e3


def _get(params: dict, name: str, kind=float):
    if name not in params:
        raise ValueError(f"params: missing {name!r} (needed by model {params.get('model')!r})")
    v = params[name]
    if kind is float:
        if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v):
            raise ValueError(f"params[{name!r}]: expected a finite number, got {v!r}")
        return float(v)
    if kind is int:
        if isinstance(v, bool) or not isinstance(v, int):
            raise ValueError(f"params[{name!r}]: expected an integer, got {v!r}")
        return v
    return v


def _ep(est, truth) -> float:
    """e_p in percent, ``inf`` when the estimate is not finite."""
    est = np.asarray(est, dtype=float).ravel()
    if not np.all(np.isfinite(est)) or np.any(np.abs(est) > _BIG):
        return math.inf
    with np.errstate(over="ignore"):
        return parameter_error(est, np.asarray(truth, dtype=float).ravel())


def _lms(params: dict, n: int, Y, U, alpha0, beta0, **kw):
    f = LMS(n, m=U.shape[1] if U.ndim == 2 else 1, r=Y.shape[1] if Y.ndim == 2 else 1,
            mu=_get(params, "mu"), regressor=_get(params, "regressor", str),
            normalization=_get(params, "normalization", str),
            y_scale=_get(params, "y_scale"), u_scale=_get(params, "u_scale"),
            alpha0=alpha0, beta0=beta0, **kw)
    with np.errstate(all="ignore"):
        return f.run(Y, U)


def _sigma(err) -> float:
    with np.errstate(all="ignore"):
        s = float(np.sqrt(np.mean(np.asarray(err, dtype=float) ** 2)))
    return s if math.isfinite(s) else math.inf


def first_order_case(params: dict) -> dict:
    """First-order parameter study case (section III-A-2).

    Parameters
    ----------
    params : dict
        ``a``, ``b`` (plant ``x' = a x + b u``), ``rate_hz``, ``duration_s``, ``excite_s``,
        ``u_amp``, ``omega`` (rad/s), ``u_con``, LMS ``mu``, ``regressor``, ``normalization``,
        ``y_scale``, ``u_scale``, ``alpha0``, ``beta0``.

    Returns
    -------
    dict
        ``ep``, ``ep_alpha``, ``ep_beta`` (percent), final ``alpha``, ``beta``, ``sigma_lms``
        (RMS prediction error over the run) and ``diverged`` (0/1: non-finite or e_p > 100 %,
        i.e. farther from the truth than a zero estimate).

    Examples
    --------
    >>> p = dict(model="first-order", a=-0.5, b=2.0, rate_hz=5.0, duration_s=50.0,
    ...          excite_s=40.0, u_amp=1.5, omega=0.5, u_con=0.0, mu=0.005,
    ...          regressor="equation-error", normalization="consistent", y_scale=1.0,
    ...          u_scale=1.0, alpha0=0.9, beta0=0.4, seed=0)
    >>> round(first_order_case(p)["ep"], 3)
    0.385
    """
    a, b, fs = _get(params, "a"), _get(params, "b"), _get(params, "rate_hz")
    if a == 0.0 or b == 0.0:
        raise ValueError("params: a and b must be nonzero (e_p is relative to the truth)")
    t = sample_times(fs, _get(params, "duration_s"))
    u = np.where(t < _get(params, "excite_s"),
                 square_wave(t, _get(params, "u_amp"), _get(params, "omega"),
                             _get(params, "u_con")), 0.0)
    ss = StateSpace(np.array([[a]]), np.array([[b]]), np.array([[1.0]]))
    Y, _ = simulate_open_loop(ss, 1.0 / fs, u)
    truth = theoretical_arma(discretize(ss, 1.0 / fs))
    h = _lms(params, 1, Y, u[:, None], [_get(params, "alpha0")], [_get(params, "beta0")])
    al, be = float(h.alpha[-1, 0]), float(h.beta[-1, 0, 0, 0])
    ep = _ep([al, be], truth.parameters())
    return {"ep": ep, "ep_alpha": _ep([al], truth.alpha), "ep_beta": _ep([be], truth.beta),
            "alpha": al, "beta": be, "sigma_lms": _sigma(h.error),
            "diverged": int(not math.isfinite(ep) or ep > 100.0)}


def modal_case(params: dict) -> dict:
    """Second-order LMS on a one- or two-mode plant (sections III-A-3 and III-C).

    Parameters
    ----------
    params : dict
        ``omega1``, ``zeta1`` (mode 1, b = h = 1), ``hb2`` (h' = b' of mode 2; 0 for no second
        mode), ``omega2``, ``zeta2``, ``rate_hz``, ``duration_s``, pulsed-wave ``u_amp`` and
        ``omega_in`` (rad/s), LMS ``mu``, ``regressor``, ``normalization``, ``y_scale``,
        ``u_scale`` and ``init_error`` (start: truth alpha times ``1 - init_error``, beta times
        ``1 + init_error``).

    Returns
    -------
    dict
        ``ep_den``, ``ep_num``, ``ep`` (percent, against mode 1 alone), ``sigma_lms``, ``y_rms``
        and ``diverged`` (non-finite, coefficients beyond 1e3, or sigma_lms > y_rms).

    Examples
    --------
    >>> p = dict(model="modal", omega1=1.0, zeta1=0.5, hb2=0.0, omega2=0.0, zeta2=0.5,
    ...          rate_hz=20.0, duration_s=20.0, u_amp=0.5, omega_in=1.0, mu=0.005,
    ...          regressor="equation-error", normalization="consistent", y_scale=1.0,
    ...          u_scale=1.0, init_error=0.05, seed=0)
    >>> r = modal_case(p)
    >>> 5.0 < r["ep_den"] < 10.0, r["diverged"]
    (True, 0)
    """
    fs = _get(params, "rate_hz")
    mode1 = {"omega": _get(params, "omega1"), "zeta": _get(params, "zeta1"), "b": 1.0, "h": 1.0}
    modes = [mode1]
    hb2 = _get(params, "hb2")
    if hb2 != 0.0:
        modes.append({"omega": _get(params, "omega2"), "zeta": _get(params, "zeta2"),
                      "b": hb2, "h": hb2})
    t = sample_times(fs, _get(params, "duration_s"))
    u = pulsed_wave(t, _get(params, "u_amp"), _get(params, "omega_in"))
    Y, _ = simulate_open_loop(modal_plant(modes), 1.0 / fs, u)
    truth = theoretical_arma(discretize(modal_plant([mode1]), 1.0 / fs))
    e0 = _get(params, "init_error")
    h = _lms(params, 2, Y, u[:, None], truth.alpha * (1 - e0), truth.beta * (1 + e0))
    y_rms, sig = _sigma(Y), _sigma(h.error)
    ep_den, ep_num = _ep(h.alpha[-1], truth.alpha), _ep(h.beta[-1], truth.beta)
    ep = _ep(np.concatenate([h.alpha[-1], h.beta[-1].ravel()]), truth.parameters())
    div = not (math.isfinite(ep_den) and math.isfinite(ep_num)) or sig > y_rms
    return {"ep_den": ep_den, "ep_num": ep_num, "ep": ep, "sigma_lms": sig, "y_rms": y_rms,
            "diverged": int(div)}


def phase_gain_case(params: dict) -> dict:
    """Phase and gain of the AR(2) LMS predictor of a sinusoid (section III-A-4).

    Parameters
    ----------
    params : dict
        ``rate_hz``, ``omega`` (rad/s; or ``omega_ratio``, the ratio ``omega / (2 pi f_s)``,
        used when ``omega`` is absent), ``mu``, ``hold`` (``"sampled"``: sums of the samples;
        ``"zoh"``: the held prediction integrated exactly), ``transient_s`` (the transient is
        ``max(transient_s, 3 periods)``).

    Returns
    -------
    dict
        ``omega`` (rad/s), ``phase_deg`` (eq 3.22), ``gain_db`` (eq 3.23), ``rms_error`` (RMS
        prediction error over the evaluated period), ``alpha1``, ``alpha2`` and their exact
        values ``alpha1_exact = 2 cos(omega T)`` (``alpha2_exact = -1``), ``diverged``.

    Examples
    --------
    >>> p = dict(model="phase-gain", rate_hz=25.0, omega=1.0, mu=0.05, hold="sampled",
    ...          transient_s=20.0, seed=0)
    >>> abs(phase_gain_case(p)["phase_deg"]) < 15
    True
    """
    fs = _get(params, "rate_hz")
    if "omega" in params:
        omega = _get(params, "omega")
    else:
        omega = _get(params, "omega_ratio") * 2.0 * math.pi * fs
    if not omega > 0:
        raise ValueError(f"params['omega']: expected > 0, got {omega!r}")
    hold = _get(params, "hold", str)
    if hold not in ("sampled", "zoh"):
        raise ValueError(f"params['hold']: expected 'sampled' or 'zoh', got {hold!r}")
    T, period = 1.0 / fs, 2.0 * math.pi / omega
    trans = max(_get(params, "transient_s"), 3.0 * period)
    k0 = int(math.ceil(trans * fs))
    k1 = k0 + max(1, int(round(period * fs)))
    t = np.arange(k1) * T
    y = np.sin(omega * t)
    f = LMS(2, mu=_get(params, "mu"), n_beta=1, mu_beta=0.0)
    with np.errstate(all="ignore"):
        h = f.run(y, np.zeros(k1))
    tt, yp = t[k0:k1], h.y_pred[k0:k1, 0]
    if hold == "sampled":
        P = omega / math.pi * float(np.sum(yp * np.sin(omega * tt))) * T
        Q = omega / math.pi * float(np.sum(yp * np.cos(omega * tt))) * T
    else:  # exact integrals of the held prediction over each sample interval
        P = float(np.sum(yp * (np.cos(omega * tt) - np.cos(omega * (tt + T))))) / math.pi
        Q = float(np.sum(yp * (np.sin(omega * (tt + T)) - np.sin(omega * tt)))) / math.pi
    ok = math.isfinite(P) and math.isfinite(Q) and (P or Q)
    return {"omega": omega,
            "phase_deg": math.degrees(math.atan2(Q, P)) if ok else math.nan,
            "gain_db": 10.0 * math.log10(P * P + Q * Q) if ok else math.nan,
            "rms_error": _sigma(h.error[k0:k1, 0]),
            "alpha1": float(h.alpha[-1, 0]), "alpha2": float(h.alpha[-1, 1]),
            "alpha1_exact": 2.0 * math.cos(omega * T), "diverged": int(not ok)}


#: Plant family of the n-parameters study (Fig III-15): label -> (modes or "first-order", r=m).
#: Modes are (omega rad/s, zeta); every mode has b = h = 1 on input/output 1 and .5 on 2.
N_PARAMETER_PLANTS: dict[str, tuple[Any, int]] = {
    "1st-order SISO": ("first-order", 1),
    "1 mode SISO": ([(1.0, 0.1)], 1),
    "2 modes SISO": ([(1.0, 0.1), (3.0, 0.1)], 1),
    "1 mode 2x2": ([(1.0, 0.1)], 2),
    "3 modes SISO": ([(1.0, 0.1), (3.0, 0.1), (6.0, 0.1)], 1),
    "2 modes 2x2": ([(1.0, 0.1), (3.0, 0.1)], 2),
}


def _family_plant(label: str, scale: float) -> StateSpace:
    if label not in N_PARAMETER_PLANTS:
        raise ValueError(f"params['plant']: expected one of {list(N_PARAMETER_PLANTS)}, "
                         f"got {label!r}")
    modes, rm = N_PARAMETER_PLANTS[label]
    if modes == "first-order":
        return StateSpace(np.array([[-0.5 * scale]]), np.array([[2.0]]), np.array([[1.0]]))
    gains = [1.0, 0.5][:rm]
    ms = [{"omega": w * scale, "zeta": z, "b": gains, "h": gains} for w, z in modes]
    return modal_plant(ms)


def n_parameters_case(params: dict) -> dict:
    """One plant of the parameter-count study (section III-B, Fig III-15).

    Parameters
    ----------
    params : dict
        ``plant`` (a key of :data:`N_PARAMETER_PLANTS`), ``rate_hz``, ``duration_s``, pulsed
        wave ``u_amp`` and ``omega_in`` (input j uses ``omega_in * (1 + .37 j)`` so the inputs
        differ), ``noise_sd`` (measurement noise, drawn from the case's seed), ``prior_scale``
        (the initial model is the plant with every frequency times this), LMS ``mu``,
        ``regressor``, ``normalization``, ``y_scale``, ``u_scale``.

    Returns
    -------
    dict
        ``n_params`` (``n + n r m``), ``ep_den``, ``ep_num_lms`` and ``ep_num_ls`` (the
        per-coefficient RMS relative error in percent, ``e_p / sqrt(count)``, so plants of
        different sizes compare), ``diverged``.

    Examples
    --------
    >>> p = dict(model="n-parameters", plant="1 mode SISO", rate_hz=10.0, duration_s=20.0,
    ...          u_amp=0.5, omega_in=1.0, noise_sd=0.0, prior_scale=1.05, mu=0.005,
    ...          regressor="equation-error", normalization="consistent", y_scale=1.0,
    ...          u_scale=1.0, seed=0)
    >>> n_parameters_case(p)["n_params"]
    4
    """
    fs = _get(params, "rate_hz")
    label = _get(params, "plant", str)
    plant = _family_plant(label, 1.0)
    prior = theoretical_arma(discretize(_family_plant(label, _get(params, "prior_scale")),
                                        1.0 / fs))
    truth = theoretical_arma(discretize(plant, 1.0 / fs))
    t = sample_times(fs, _get(params, "duration_s"))
    U = np.stack([pulsed_wave(t, _get(params, "u_amp"), _get(params, "omega_in") * (1 + .37 * j))
                  for j in range(plant.m)], axis=1)
    Y, _ = simulate_open_loop(plant, 1.0 / fs, U)
    sd = _get(params, "noise_sd")
    if sd > 0:
        rng = np.random.default_rng(_get(params, "seed", int))
        Y = Y + sd * rng.standard_normal(Y.shape)
    h = _lms(params, truth.n, Y, U, prior.alpha, prior.beta)
    a_f, b_f = h.alpha[-1], h.beta[-1]
    n, nb = truth.alpha.size, truth.beta.size
    ep_den = _ep(a_f, truth.alpha) / math.sqrt(n)
    ep_num = _ep(b_f, truth.beta) / math.sqrt(nb)
    if math.isfinite(ep_den):
        b_ls = estimate_numerator(Y, U, a_f, truth.n)
        ep_ls = _ep(b_ls, truth.beta) / math.sqrt(nb)
    else:
        ep_ls = math.inf
    return {"n_params": n + nb, "ep_den": ep_den, "ep_num_lms": ep_num, "ep_num_ls": ep_ls,
            "diverged": int(not (math.isfinite(ep_den) and math.isfinite(ep_num)))}


EVALUATORS = {"first-order": first_order_case, "modal": modal_case,
              "phase-gain": phase_gain_case, "n-parameters": n_parameters_case}


def evaluate_case(params: dict) -> dict:
    """Metrics of one case: dispatch on ``params["model"]`` (a pure function of ``params``).

    Parameters
    ----------
    params : dict
        Complete case parameters, including ``model`` (a key of :data:`EVALUATORS`).

    Returns
    -------
    dict
        Metric name -> float or int.

    Examples
    --------
    >>> r = evaluate_case(dict(model="phase-gain", rate_hz=25.0, omega=2.0, mu=0.05,
    ...                        hold="sampled", transient_s=20.0, seed=0))
    >>> sorted(r)[:3]
    ['alpha1', 'alpha1_exact', 'alpha2']
    """
    if not isinstance(params, dict):
        raise ValueError(f"params: expected a dict, got {type(params).__name__}")
    model = params.get("model")
    if model not in EVALUATORS:
        raise ValueError(f"params['model']: expected one of {list(EVALUATORS)}, got {model!r}")
    return EVALUATORS[model](params)


def evaluate_batch(batch: list) -> list:
    """Evaluate a batch of cases in one worker (the unit of work of every backend).

    Parameters
    ----------
    batch : list of (str, dict)
        ``(key, params)`` pairs.

    Returns
    -------
    list of (str, dict)
        ``(key, metrics)`` pairs in the same order.

    Examples
    --------
    >>> p = dict(model="phase-gain", rate_hz=25.0, omega=2.0, mu=0.05, hold="sampled",
    ...          transient_s=20.0, seed=0)
    >>> [k for k, _ in evaluate_batch([("a", p), ("b", p)])]
    ['a', 'b']
    """
    return [(key, evaluate_case(params)) for key, params in batch]
