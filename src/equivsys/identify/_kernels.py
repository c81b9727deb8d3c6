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

It writes the physical prediction ``y_pred = yp * yst`` and error ``y - y_pred``. Every other
LMS loop calls it: the record loop :func:`lms_run`, the streaming step, the adaptive
controller's compiled step; the size-specialized kernels (straight-line code for small sizes,
every coefficient and stored regressor a local scalar) and the batch engine
(:mod:`equivsys.identify.batch`) are generated from its source by :mod:`equivsys._codegen`,
so all of them are bit-identical (tests/identify/test_kernels_specialized.py).
"""

from __future__ import annotations

import functools
from collections.abc import Callable
from typing import Any

import numba as nb
import numpy as np

from equivsys._codegen import ArrayRef, Expr, Scalars, formula, generate, load_module

GUARD_NONE = 0
GUARD_LISTING = 1
GUARD_COUNT = 2

#: Bump when the generated code changes (part of the generated modules' names).
GENERATOR_VERSION = 3
#: LMS/IMLMS sizes with more adaptive weights than this use the generic kernel.
LMS_MAX_WEIGHTS = 96
#: ... or with more stored scalars (``(nf + p) r + n_beta m``) than this.
LMS_MAX_STORE = 64

#: Fixed signature of the streaming step kernels: one compiled entry, no type dispatch, and a
#: ``TypeError`` (the wrapper's cue to validate and convert) for anything else.
STEP_SIGNATURE = ("int64(float64[::1], float64[::1], float64[::1], float64[::1], "
                  "int64[::1], boolean, int64)")


@formula
@nb.njit(cache=True, nogil=True, inline="always")
def lms_sample(y, u, af, ai, beta, XS, US, mua, mub, ysr, yst, us, output_error, guard, cnt,
               w, yp, err, out):
    """One LMS/IMLMS sample (eqs 2.69, 2.73, 2.40; 2.38/2.40 when ``af`` is empty).

    ``cnt``: samples seen before this one (the ``"count"`` guard). Updates ``ai``, ``beta``,
    ``XS``, ``US`` in place, writes ``out[:r]`` = physical prediction and ``out[r:]`` = error;
    ``w``, ``yp``, ``err`` are scratch. Returns 1 when the weights were updated, else 0.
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
        err[l] = y[l] / yst[l] - acc
    upd = True
    if guard == GUARD_LISTING:
        upd = XS[ns - 1, 0] != 0.0
    elif guard == GUARD_COUNT:
        upd = cnt >= ns
    n_up = 0
    if upd:
        n_up = 1
        for f in range(p):  # (2.73), summed over outputs
            g = 0.0
            for l in range(r):
                g += err[l] * w[f, l]
            ai[f] += 2.0 * mua[f] * g
        for l in range(r):  # (2.40), per-lag step size (lags innermost: the long loop)
            for j in range(m):
                for i in range(nb_):
                    beta[i, l, j] += (2.0 * mub[i] * err[l]) * US[i, j]
    # shift the stores, newest in row 0
    for l in range(r):
        for i in range(ns - 1, 0, -1):
            XS[i, l] = XS[i - 1, l]
        if output_error:
            XS[0, l] = yp[l] if yst[l] == ysr[l] else yp[l] * yst[l] / ysr[l]
        else:
            XS[0, l] = y[l] / ysr[l]
    for j in range(m):
        for i in range(nb_ - 1, 0, -1):
            US[i, j] = US[i - 1, j]
        US[0, j] = u[j] / us[j]
    for l in range(r):
        ypl = yp[l] * yst[l]
        out[l] = ypl
        out[r + l] = y[l] - ypl
    return n_up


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
def lms_run(Y, U, af, ai, beta, XS, US, mua, mub, ysr, yst, us, output_error, guard, count0,
            H_ai, H_beta, H_yp, H_err):
    """:func:`lms_sample` over a record; records the coefficients (internal units), the
    physical prediction and error after each sample k. Returns the number of updates."""
    N = Y.shape[0]
    r = XS.shape[1]
    p = ai.shape[0]
    nb_ = beta.shape[0]
    m = US.shape[1]
    w = np.empty((p, r))
    yp = np.empty(r)
    err = np.empty(r)
    out = np.empty(2 * r)
    n_up = 0
    for k in range(N):
        n_up += lms_sample(Y[k], U[k], af, ai, beta, XS, US, mua, mub, ysr, yst, us,
                           output_error, guard, count0 + k, w, yp, err, out)
        for f in range(p):
            H_ai[k, f] = ai[f]
        for i in range(nb_):
            for l in range(r):
                for j in range(m):
                    H_beta[k, i, l, j] = beta[i, l, j]
        for l in range(r):
            H_yp[k, l] = out[l]
            H_err[k, l] = out[r + l]
    return n_up


def lms_layout(nf: int, p: int, nb_: int, m: int, r: int) -> dict[str, Any]:
    """Offsets of the packed LMS/IMLMS buffer: ``name -> (offset, shape)`` and ``"size"``.

    Order: ``ai (p), beta (nb r m), XS (ns r), US (nb m), af (nf), mua (p), mub (nb), ysr (r),
    yst (r), us (m)``; the scratch of one sample (``w (p, r), yp (r), err (r), out (2 r)``) is
    listed after ``size`` (not in the buffer).
    """
    ns = nf + p
    parts = [("ai", (p,)), ("beta", (nb_, r, m)), ("XS", (ns, r)), ("US", (nb_, m)),
             ("af", (nf,)), ("mua", (p,)), ("mub", (nb_,)), ("ysr", (r,)), ("yst", (r,)),
             ("us", (m,))]
    out: dict[str, Any] = {}
    off = 0
    for name, shape in parts:
        out[name] = (off, shape)
        off += int(np.prod(shape))
    out["size"] = off
    for name, shape in (("w", (p, r)), ("yp", (r,)), ("err", (r,)), ("out", (2 * r,))):
        out[name] = (None, shape)
    return out


#: Packed-buffer entries that are state (stored back by a generated step).
_STATE = ("ai", "beta", "XS", "US")
#: Local-scalar names of the packed entries in generated code.
LOCALS = {"ai": "a", "beta": "b", "XS": "x", "US": "v", "af": "F", "mua": "ma", "mub": "mb",
          "ysr": "sr", "yst": "st", "us": "su", "w": "w", "yp": "yp", "err": "e", "out": "o"}


@nb.njit("int64(int64, int64, int64, int64, int64, " + STEP_SIGNATURE[6:], cache=True,
         nogil=True)
def lms_step_generic(nf, p, nb_, m, r, buf, y, u, out, cnt, output_error, guard):
    """One sample on the packed buffer of :func:`lms_layout` (generic sizes), counted in
    ``cnt = [samples, updates]``; -1 when ``y`` or ``u`` is not finite or of the wrong size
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
    w = np.empty((p, r))
    yp = np.empty(r)
    err = np.empty(r)
    n_up = lms_sample(y, u, af, ai, beta, XS, US, mua, mub, ysr, yst, us, output_error, guard,
                      count0, w, yp, err, out)
    cnt[0] += 1
    cnt[1] += n_up
    return n_up


def _lms_step_template(buf, y, u, out, cnt, output_error, guard):
    """Source of the generated streaming step: :func:`lms_step_generic` with the sizes known
    (the packed entries are bound to local scalars)."""
    ok = lms_check(y, u, out, R, M)  # noqa: F821 - sizes bound at generation
    if not ok:
        return -1
    count0 = cnt[0]
    n_up = lms_sample(y, u, af, ai, beta, XS, US, mua, mub, ysr, yst, us,  # noqa: F821
                      output_error, guard, count0, w, yp, err, out)  # noqa: F821
    cnt[0] += 1
    cnt[1] += n_up
    return n_up


def _packed_bindings(nf, p, nb_, m, r) -> dict:
    """Bindings of the packed entries to local scalars loaded from ``buf`` (state stored back)."""
    lay = lms_layout(nf, p, nb_, m, r)
    b = {}
    for name in ("ai", "beta", "XS", "US", "af", "mua", "mub", "ysr", "yst", "us"):
        off, shape = lay[name]
        b[name] = Scalars(LOCALS[name], shape, load="buf[{pos}]",
                          store="buf[{pos}]" if name in _STATE else None, offset=off)
    for name in ("w", "yp", "err"):
        b[name] = Scalars(LOCALS[name], lay[name][1])
    return b


def _lms_source(nf, p, nb_, m, r) -> str:
    from equivsys._codegen import Const

    lay = lms_layout(nf, p, nb_, m, r)
    run_b = {"Y": ArrayRef("Y", (None, r)), "U": ArrayRef("U", (None, m)),
             "output_error": Expr("output_error"), "guard": Expr("guard"),
             "count0": Expr("count0"), "H_ai": ArrayRef("H_ai", (None, p)),
             "H_beta": ArrayRef("H_beta", (None, nb_, r, m)),
             "H_yp": ArrayRef("H_yp", (None, r)), "H_err": ArrayRef("H_err", (None, r))}
    for name, arr in (("af", "af"), ("ai", "ai"), ("beta", "beta"), ("XS", "XS"),
                      ("US", "US"), ("mua", "mua"), ("mub", "mub"), ("ysr", "ysr"),
                      ("yst", "yst"), ("us", "us")):
        shape = lay[name][1]
        run_b[name] = Scalars(LOCALS[name], shape, load=arr + "[{idx}]",
                              store=arr + "[{idx}]" if name in _STATE else None)
    for name in ("w", "yp", "err", "out"):
        run_b[name] = Scalars(LOCALS[name], lay[name][1])
    head = (f'"""Generated by equivsys.identify._kernels (LMS/IMLMS nf={nf} p={p} nb={nb_} '
            f'm={m} r={r}, v{GENERATOR_VERSION}) from lms_run and lms_sample."""\n'
            "import math\n\nimport numba as nb\nimport numpy as np\n\n\n")
    run = generate(lms_run, run_b, name="run")
    step_b = {"buf": ArrayRef("buf"), "y": ArrayRef("y", (None,)), "u": ArrayRef("u", (None,)),
              "out": ArrayRef("out", (None,)), "cnt": ArrayRef("cnt", (2,)),
              "output_error": Expr("output_error"), "guard": Expr("guard"),
              "R": Const(r), "M": Const(m)}
    step_b.update(_packed_bindings(nf, p, nb_, m, r))
    step = generate(_lms_step_template, step_b, name="step",
                    decorator=f"@nb.njit({STEP_SIGNATURE!r}, cache=True, nogil=True)")
    return head + run + "\n\n" + step


def lms_specializable(nf: int, p: int, nb_: int, m: int, r: int) -> bool:
    """Whether (nf, p, n_beta, m, r) gets a generated kernel (else the generic one)."""
    return p + nb_ * r * m <= LMS_MAX_WEIGHTS and (nf + p) * r + nb_ * m <= LMS_MAX_STORE


def lms_kernels(nf: int, p: int, nb_: int, m: int, r: int,
                specialize: bool = True) -> tuple[Callable[..., Any], Callable[..., Any]]:
    """``(run, step)`` for these sizes: generated (compile-time sizes) or the generic pair.

    ``run`` has the signature of :func:`lms_run`; ``step(buf, y, u, out, cnt, output_error,
    guard)`` advances one sample on the packed buffer of :func:`lms_layout`, writes
    ``[y_pred, error]`` to ``out``, counts it in ``cnt`` and returns 1/0 (updated or not) or
    -1 (non-finite or wrongly sized y or u, nothing changed).
    """
    if specialize and lms_specializable(nf, p, nb_, m, r):
        return _lms_generated(nf, p, nb_, m, r)
    return lms_run, functools.partial(lms_step_generic, nf, p, nb_, m, r)


@functools.cache
def _lms_generated(nf, p, nb_, m, r):
    """The generated ``(run, step)`` for these sizes (generated once per process)."""
    mod = load_module(f"lms_{nf}_{p}_{nb_}_{m}_{r}", _lms_source(nf, p, nb_, m, r))
    return mod.run, mod.step


def _load_source(stem: str, src: str):
    """Import generated source (see :func:`equivsys._codegen.load_module`)."""
    return load_module(stem, src)
