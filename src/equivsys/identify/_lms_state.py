"""The compiled state of the LMS/IMLMS filters and their state dicts.

:class:`LmsState` names the parts of a filter's packed buffer (the layout of
:func:`equivsys.identify._kernels.lms_layout`), :class:`LmsSnapshot` is a copy of its mutable
part, and the functions here write and read the state-dict entries of
:mod:`equivsys.identify.lms` (see :mod:`equivsys.state`), every entry checked before the state
is touched.
"""

from __future__ import annotations

from typing import Any, NamedTuple

import numpy as np

from equivsys._codegen import fixed_size
from equivsys.identify._lms_options import EPS
from equivsys.state import Reader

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
    """A copy of an LMS/IMLMS filter's mutable state, to restart it (the filter's
    ``restore()``).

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



def take_snapshot(st: LmsState) -> LmsSnapshot:
    """A copy of the mutable part of ``st``."""
    return LmsSnapshot(st.ai.copy(), st.beta.copy(), st.XS.copy(), st.US.copy(), st.cnt.copy())


def put_snapshot(st: LmsState, snap: LmsSnapshot) -> None:
    """Write ``snap`` into ``st`` after checking every part (nothing written on an error)."""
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


def config_part(f: Any) -> dict:
    """The configuration entries of filter ``f``'s state dict (from its public attributes;
    ``m``, ``r``, ``n_beta`` given by the filter)."""
    return {"mu_alpha": f.mu_alpha, "mu_beta": f.mu_beta, "regressor": f.regressor,
            "normalization": f.normalization, "y_scale": f.y_scale, "u_scale": f.u_scale,
            "guard": f.guard, "dt": f.dt, "normalized": f.normalized, "eps": f.eps,
            "divergence_bound": f.divergence_bound}


def state_part(st: LmsState, init: tuple[np.ndarray, np.ndarray],
               diverged_at: int | None) -> dict:
    """The state entries of a state dict: weights, stores, counters, divergence flag and the
    initial weights ``init`` (internal units)."""
    return {"ai": st.ai.copy(), "beta": st.beta.copy(), "XS": st.XS.copy(),
            "US": st.US.copy(), "count": int(st.cnt[0]), "updates": int(st.cnt[1]),
            "diverged_at": diverged_at, "init_ai": init[0].copy(), "init_beta": init[1].copy()}


def load_state_part(r: Reader, st: LmsState) -> tuple[np.ndarray, np.ndarray]:
    """Read the entries of :func:`state_part` into ``st`` (all checked first); returns the
    initial weights."""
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
    return init_ai, init_beta


def read_config(r: Reader) -> dict:
    """The constructor arguments in a state dict (those of :func:`config_part` and ``m``,
    ``r``, ``n_beta``), checked."""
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
