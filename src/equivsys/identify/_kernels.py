"""Compiled per-sample loops shared by the identifiers (numba, ``cache=True``).

One formula serves both LMS and IMLMS: plain LMS is IMLMS with an empty fixed denominator
(section II-E: the equation-error IMLMS is an LMS on the prefiltered output).

:func:`lms_sample` is one sample, in the order of the thesis's FORTRAN listings (Appendix II):
predict from the stored past data, form the error, update the weights with the pre-update
stores, then shift the stores (newest in row 0). Internally everything is in scaled units:

* regressors ``XS = y / ysr`` (or the scaled prediction in the output-error form) and
  ``US = u / us``;
* the target ``y / yst`` (``yst = ysr`` for ``normalization="consistent"``, ``yst = 1`` for
  ``"listing"``).

It writes the physical prediction ``y_pred = yp * yst`` and error ``y - y_pred``. The options
of :mod:`equivsys.identify.lms` are run-time arguments of it (from the filter's compiled state
``opt``/``par``): the warm-up guard (``GUARD_COUNT`` is the warm start), the normalized step and
the divergence check; a caller that passes a constant (the adaptive controller passes the check
as False, the batch engine all of them) gets that branch folded away. Every other
LMS loop calls it: the record loop :func:`lms_run`, the streaming step, the adaptive
controller's compiled step; the size-specialized kernels (straight-line code for small sizes,
every coefficient and stored regressor a local scalar) and the batch engine
(:mod:`equivsys.identify.batch`) are generated from its source by :mod:`equivsys._codegen`,
so all of them are bit-identical (tests/identify/test_kernels_specialized.py). Which of the
generated and the generic kernels a filter runs is the rule of
:mod:`equivsys.identify._kernel_choice`; :func:`equivsys.identify._lms_generated.lms_kernels`
gives either.
"""

from __future__ import annotations

import math
from typing import Any

import numba as nb
import numpy as np

from equivsys._codegen import formula, load_module

GUARD_NONE = 0
GUARD_LISTING = 1
GUARD_COUNT = 2

#: Slots of the int options ``opt`` (:class:`~equivsys.identify.lms.LmsState`): the regressor
#: form (1: output error), the warm-up guard code, the normalized step (1: on), the divergence
#: check (1: on).
OPT_OE, OPT_GUARD, OPT_NORM, OPT_CHECK = 0, 1, 2, 3
N_OPT = 4
#: Slots of the float options ``par``: eps of the normalized step, the divergence bound.
PAR_EPS, PAR_BOUND = 0, 1
N_PAR = 2
#: Slots of the counters ``cnt``: samples seen, samples whose weights were updated, the sample
#: at which divergence was flagged (-1: none).
CNT_SAMPLES, CNT_UPDATES, CNT_DIVERGED = 0, 1, 2
N_CNT = 3
#: What :func:`lms_sample` returns: the weights were not updated (a guard, or a filter that has
#: diverged), were updated, or the update was refused because divergence begins at this sample.
SKIPPED, UPDATED, DIVERGED = 0, 1, 2

#: Bump when the generated code changes (part of the generated modules' names).
GENERATOR_VERSION = 5

#: Source text of the numba type of the sample vectors ``y``, ``u`` a step kernel takes: any
#: float64 vector (strided and read-only ones too), which it only reads.
VEC_IN = "nb.types.Array(nb.float64, 1, 'A', readonly=True)"
#: Fixed signature of the streaming step kernels ``step(buf, y, u, out, cnt, opt)`` (source
#: text, in a module that imports numba as ``nb``): one compiled entry, no type dispatch, and
#: a ``TypeError`` for anything else (the wrapper converts first, see
#: :func:`equivsys.identify.regressor.step_vectors`).
STEP_SIGNATURE = (f"nb.int64(nb.float64[::1], {VEC_IN}, {VEC_IN}, nb.float64[::1], "
                  "nb.int64[::1], nb.int64[::1])")
_VEC = nb.types.Array(nb.float64, 1, "A", readonly=True)


@formula
@nb.njit(cache=True, nogil=True, inline="always")
def lms_update(ai, beta, US, mua, mub, w, err):
    """The weight update of one sample: eq 2.73 (2.38 for LMS), summed over outputs, and eq
    2.40 with its per-lag step size, from the pre-update stores."""
    r = w.shape[1]
    m = US.shape[1]
    p = ai.shape[0]
    nb_ = beta.shape[0]
    for f in range(p):  # (2.73), summed over outputs
        g = 0.0
        for l in range(r):
            g += err[l] * w[f, l]
        ai[f] += 2.0 * mua[f] * g
    for l in range(r):  # (2.40), per-lag step size (lags innermost: the long loop)
        for j in range(m):
            for i in range(nb_):
                beta[i, l, j] += (2.0 * mub[i] * err[l]) * US[i, j]


@formula
@nb.njit(cache=True, nogil=True, inline="always")
def lms_keep(ai, beta, keep):
    """Copy the weights into ``keep`` (shape (p + n_beta r m,): ``ai``, then ``beta`` in C
    order)."""
    p = ai.shape[0]
    r = beta.shape[1]
    m = beta.shape[2]
    for f in range(p):
        keep[f] = ai[f]
    for i in range(beta.shape[0]):
        for l in range(r):
            for j in range(m):
                keep[p + (i * r + l) * m + j] = beta[i, l, j]


@formula
@nb.njit(cache=True, nogil=True, inline="always")
def lms_back(ai, beta, keep):
    """The weights back from :func:`lms_keep`'s copy."""
    p = ai.shape[0]
    r = beta.shape[1]
    m = beta.shape[2]
    for f in range(p):
        ai[f] = keep[f]
    for i in range(beta.shape[0]):
        for l in range(r):
            for j in range(m):
                beta[i, l, j] = keep[p + (i * r + l) * m + j]


@formula
@nb.njit(cache=True, nogil=True, inline="always")
def lms_bounded(ai, beta, ratio, bound):
    """Whether the weights' 1-norm in physical units (the sum of their magnitudes, which
    bounds each one; ``ratio`` as in :class:`~equivsys.identify.lms.LmsState`) is finite and at
    most ``bound``: one test, no branch per weight, and partial sums (alpha; beta entry by
    entry over the lags) so that the additions do not form one long chain."""
    m = beta.shape[2]
    sa = 0.0
    for f in range(ai.shape[0]):
        sa += abs(ai[f])
    s = sa * ratio[0]
    for l in range(beta.shape[1]):
        for j in range(m):
            t = 0.0
            for i in range(beta.shape[0]):
                t += abs(beta[i, l, j])
            s += t * ratio[1 + l * m + j]
    return s <= bound


@formula
@nb.njit(cache=True, nogil=True, inline="always")
def lms_sample(y, u, af, ai, beta, XS, US, mua, mub, ysr, yst, us, output_error, guard,
               normalized, eps, check, bound, ratio, diverged, cnt, w, yp, err, out, keep):
    """One LMS/IMLMS sample (eqs 2.69, 2.73, 2.40; 2.28, 2.38, 2.40 when ``af`` is empty).

    ``cnt``: samples seen before this one (the ``"count"`` guard, i.e. the warm start).
    ``normalized``: divide the step by ``eps + |phi|^2`` (module :mod:`equivsys.identify.lms`,
    "Normalized step"). ``check``: refuse the update when a prediction is not finite or larger
    than ``bound`` in magnitude, or the updated weights' 1-norm is (physical units, ``ratio``
    as in :class:`~equivsys.identify.lms.LmsState`; the weights then go back to their copy in
    ``keep``); ``diverged``: the filter was flagged before (no update then). Updates ``ai``,
    ``beta``, ``XS``, ``US`` in place, writes ``out[:r]`` = physical prediction and ``out[r:]``
    = error; ``w``, ``yp``, ``err`` and ``keep`` (shape (p + n_beta r m,)) are scratch.
    Returns :data:`UPDATED`, :data:`SKIPPED` or :data:`DIVERGED`.
    """
    r = XS.shape[1]
    m = US.shape[1]
    nf = af.shape[0]
    p = ai.shape[0]
    nb_ = beta.shape[0]
    ns = nf + p
    # prefiltered regressors w[f, l] = y_l(k-f-1) - sum_i af_i y_l(k-f-1-i-1)   (2.72)
    for l in range(r):
        for f in range(p):
            acc = XS[f, l]
            for i in range(nf):
                acc -= af[i] * XS[i + f + 1, l]
            w[f, l] = acc
    # prediction (2.69) and error, in internal units
    for l in range(r):
        acc = 0.0
        for i in range(nf):
            acc += af[i] * XS[i, l]
        for f in range(p):
            acc += ai[f] * w[f, l]
        if m == 1:
            for i in range(nb_):
                acc += beta[i, l, 0] * US[i, 0]
        else:
            for i in range(nb_):
                for j in range(m):
                    acc += beta[i, l, j] * US[i, j]
        yp[l] = acc
        ty = y[l] / yst[l]
        out[l] = ty  # scratch until the end: the equation-error store reuses it below
        err[l] = ty - acc
    upd = True
    if guard == GUARD_LISTING:
        upd = XS[ns - 1, 0] != 0.0
    elif guard == GUARD_COUNT:
        upd = cnt >= ns
    code = 0
    if upd and normalized:
        # normalized step: the error divided by eps + |phi|^2, phi the sample's r stacked
        # regressors [w_l; u(k-1..k-n_beta)] (the beta part once per output)
        ss = 0.0
        for l in range(r):
            for f in range(p):
                ss += w[f, l] * w[f, l]
        su = 0.0
        for j in range(m):
            for i in range(nb_):
                su += US[i, j] * US[i, j]
        den = eps + (ss + r * su)
        for l in range(r):
            err[l] = err[l] / den
    if check:
        # divergence: the prediction, then the updated weights, must be finite and within the
        # bound; otherwise the weights go back to their copy from before the update
        ok = True
        if diverged:
            ok = False
        for l in range(r):
            ok = ok & (abs(yp[l] * yst[l]) <= bound)
        if ok and upd:
            lms_keep(ai, beta, keep)
            lms_update(ai, beta, US, mua, mub, w, err)
            ok = lms_bounded(ai, beta, ratio, bound)
            if ok:
                code = 1
            else:
                lms_back(ai, beta, keep)
        if not ok and not diverged:
            code = 2
    elif upd:
        lms_update(ai, beta, US, mua, mub, w, err)
        code = 1
    # shift the stores, newest in row 0
    for l in range(r):
        for i in range(ns - 1, 0, -1):
            XS[i, l] = XS[i - 1, l]
        if output_error:
            XS[0, l] = yp[l] if yst[l] == ysr[l] else yp[l] * yst[l] / ysr[l]
        else:  # y / ysr is y / yst when the scales are equal (one division, the same bits)
            XS[0, l] = out[l] if yst[l] == ysr[l] else y[l] / ysr[l]
    for j in range(m):
        for i in range(nb_ - 1, 0, -1):
            US[i, j] = US[i - 1, j]
        US[0, j] = u[j] / us[j]
    for l in range(r):
        ypl = yp[l] * yst[l]
        out[l] = ypl
        out[r + l] = y[l] - ypl
    return code


@formula
@nb.njit(cache=True, nogil=True, inline="always")
def lms_check(y, u, out, r, m):
    """Whether ``y`` (r,), ``u`` (m,) are finite and ``out`` holds 2 r values."""
    ok = y.shape[0] == r and u.shape[0] == m and out.shape[0] >= 2 * r
    if ok:
        for l in range(y.shape[0]):
            if not np.isfinite(y[l]):
                ok = False
        for j in range(u.shape[0]):
            if not np.isfinite(u[j]):
                ok = False
    return ok


@nb.njit(cache=True, nogil=True)
def lms_run(Y, U, af, ai, beta, XS, US, mua, mub, ysr, yst, us, ratio, opt, par, cnt, every,
            H_ai, H_beta, H_yp, H_err):
    """:func:`lms_sample` over a record, with the unit ratios ``ratio``, the options
    ``opt``/``par`` and the counters ``cnt`` of :class:`~equivsys.identify.lms.LmsState`
    (updated).

    Records the physical prediction and error after every sample, and the coefficients
    (internal units) after every ``every``-th sample of the record (rows after samples
    ``every - 1``, ``2 every - 1``, ...; none when ``every`` is 0). Returns the number of
    updates."""
    N = Y.shape[0]
    r = XS.shape[1]
    p = ai.shape[0]
    nb_ = beta.shape[0]
    m = US.shape[1]
    w = np.empty((p, r))
    yp = np.empty(r)
    err = np.empty(r)
    out = np.empty(2 * r)
    keep = np.empty(p + nb_ * r * m)
    oe = opt[0] != 0
    guard = opt[1]
    normalized = opt[2] != 0
    check = opt[3] != 0
    eps = par[0]
    bound = par[1]
    count0 = cnt[0]
    div = cnt[2]
    n_up = 0
    c = every
    h = 0
    for k in range(N):
        code = lms_sample(Y[k], U[k], af, ai, beta, XS, US, mua, mub, ysr, yst, us, oe, guard,
                          normalized, eps, check, bound, ratio, div >= 0, count0 + k, w, yp, err,
                          out, keep)
        if code == 1:
            n_up += 1
        elif code == 2:
            div = count0 + k
        if every > 0:
            c -= 1
            if c == 0:
                c = every
                for f in range(p):
                    H_ai[h, f] = ai[f]
                for i in range(nb_):
                    for l in range(r):
                        for j in range(m):
                            H_beta[h, i, l, j] = beta[i, l, j]
                h += 1
        for l in range(r):
            H_yp[k, l] = out[l]
            H_err[k, l] = out[r + l]
    cnt[0] = count0 + N
    cnt[1] += n_up
    cnt[2] = div
    return n_up


def lms_layout(nf: int, p: int, nb_: int, m: int, r: int) -> dict[str, Any]:
    """Offsets of the packed LMS/IMLMS buffer: ``name -> (offset, shape)`` and ``"size"``.

    Order: ``ai (p), beta (nb r m), XS (ns r), US (nb m), af (nf), mua (p), mub (nb), ysr (r),
    yst (r), us (m), par (2), ratio (1 + r m)``; the scratch of one sample (``w (p, r),
    yp (r), err (r), out (2 r), keep (p + nb r m)``) is listed after ``size`` (not in the
    buffer).
    """
    ns = nf + p
    parts = [("ai", (p,)), ("beta", (nb_, r, m)), ("XS", (ns, r)), ("US", (nb_, m)),
             ("af", (nf,)), ("mua", (p,)), ("mub", (nb_,)), ("ysr", (r,)), ("yst", (r,)),
             ("us", (m,)), ("par", (N_PAR,)), ("ratio", (1 + r * m,))]
    out: dict[str, Any] = {}
    off = 0
    for name, shape in parts:
        out[name] = (off, shape)
        off += math.prod(shape)
    out["size"] = off
    for name, shape in (("w", (p, r)), ("yp", (r,)), ("err", (r,)), ("out", (2 * r,)),
                        ("keep", (p + nb_ * r * m,))):
        out[name] = (None, shape)
    return out


#: Packed-buffer entries that are state (stored back by a generated step).
_STATE = ("ai", "beta", "XS", "US")
#: Packed-buffer entries, in order.
_PACKED = ("ai", "beta", "XS", "US", "af", "mua", "mub", "ysr", "yst", "us", "par", "ratio")
#: Local-scalar names of the packed entries in generated code.
LOCALS = {"ai": "a", "beta": "b", "XS": "x", "US": "v", "af": "F", "mua": "ma", "mub": "mb",
          "ysr": "sr", "yst": "st", "us": "su", "par": "pr", "ratio": "rt", "w": "w",
          "yp": "yp", "err": "e", "out": "o", "keep": "kp"}


@nb.njit(nb.int64(nb.int64, nb.int64, nb.int64, nb.int64, nb.int64, nb.float64[::1], _VEC, _VEC,
                  nb.float64[::1], nb.int64[::1], nb.int64[::1]), cache=True, nogil=True)
def lms_step_generic(nf, p, nb_, m, r, buf, y, u, out, cnt, opt):
    """One sample on the packed buffer of :func:`lms_layout` (generic sizes) with the options
    ``opt``, counted in ``cnt`` (:class:`~equivsys.identify.lms.LmsState`); returns the code
    of :func:`lms_sample`, or -1 when ``y`` or ``u`` is not finite or of the wrong size
    (nothing changed)."""
    ok = lms_check(y, u, out, r, m)
    if not ok:
        return -1
    count0 = cnt[0]
    ns = nf + p
    o = 0
    ai = buf[o:o + p]
    o += p
    beta = buf[o:o + nb_ * r * m].reshape((nb_, r, m))
    o += nb_ * r * m
    XS = buf[o:o + ns * r].reshape((ns, r))
    o += ns * r
    US = buf[o:o + nb_ * m].reshape((nb_, m))
    o += nb_ * m
    af = buf[o:o + nf]
    o += nf
    mua = buf[o:o + p]
    o += p
    mub = buf[o:o + nb_]
    o += nb_
    ysr = buf[o:o + r]
    o += r
    yst = buf[o:o + r]
    o += r
    us = buf[o:o + m]
    o += m
    par = buf[o:o + N_PAR]
    o += N_PAR
    ratio = buf[o:o + 1 + r * m]
    w = np.empty((p, r))
    yp = np.empty(r)
    err = np.empty(r)
    keep = np.empty(p + nb_ * r * m)
    code = lms_sample(y, u, af, ai, beta, XS, US, mua, mub, ysr, yst, us, opt[0] != 0, opt[1],
                      opt[2] != 0, par[0], opt[3] != 0, par[1], ratio, cnt[2] >= 0, count0, w,
                      yp, err, out, keep)
    cnt[0] = count0 + 1
    if code == 1:
        cnt[1] += 1
    elif code == 2:
        cnt[2] = count0
    return code


def _load_source(stem: str, src: str):
    """Import generated source (see :func:`equivsys._codegen.load_module`)."""
    return load_module(stem, src)
