"""Compiled per-sample loops shared by the identifiers (numba, ``cache=True``).

One kernel serves both LMS and IMLMS: plain LMS is IMLMS with an empty fixed denominator
(spec 01 section 6.3, "the equation-error IMLMS is an LMS on the prefiltered output").

Per sample k the order is that of the FORTRAN listings (spec 01 section 7): predict from the
stored past data, form the error, update the weights with the pre-update stores, then shift
the stores (newest in row 0). Internally everything is in scaled units:

* regressors ``XS = y / ysr`` (or the scaled prediction in the output-error form) and
  ``US = u / us``;
* the target ``y / yst`` (``yst = ysr`` for ``normalization="consistent"``, ``yst = 1`` for
  ``"listing"``).

The kernels write the physical prediction ``y_pred = yp * yst`` and error ``y - y_pred``.
"""

from __future__ import annotations

import numba as nb
import numpy as np

GUARD_NONE = 0
GUARD_LISTING = 1
GUARD_COUNT = 2


@nb.njit(cache=True, nogil=True)
def lms_run(Y, U, af, ai, beta, XS, US, mua, mub, ysr, yst, us, output_error, guard, count0,
            H_ai, H_beta, H_yp, H_err):
    """IMLMS/LMS over a record (eqs 2.69, 2.73, 2.40; 2.38/2.40 when ``af`` is empty).

    Updates ``ai``, ``beta``, ``XS``, ``US`` in place and records, after each sample k, the
    coefficients (internal units) and the physical prediction and error. The streaming
    ``update()`` calls this same kernel with N = 1, so both paths are one implementation.
    Returns the number of samples whose weights were updated.
    """
    N = Y.shape[0]
    r = Y.shape[1]
    m = U.shape[1]
    nf = af.shape[0]
    p = ai.shape[0]
    nb_ = beta.shape[0]
    ns = nf + p
    w = np.empty((p, r))
    yp = np.empty(r)
    err = np.empty(r)
    n_up = 0
    for k in range(N):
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
            for i in range(nb_):
                for j in range(m):
                    acc += beta[i, l, j] * US[i, j]
            yp[l] = acc
            err[l] = Y[k, l] / yst[l] - acc
        update = True
        if guard == GUARD_LISTING:
            update = XS[ns - 1, 0] != 0.0
        elif guard == GUARD_COUNT:
            update = count0 + k >= ns
        if update:
            n_up += 1
            for f in range(p):  # (2.73), summed over outputs
                g = 0.0
                for l in range(r):
                    g += err[l] * w[f, l]
                ai[f] += 2.0 * mua[f] * g
            for i in range(nb_):  # (2.40), per-lag step size
                c = 2.0 * mub[i]
                for l in range(r):
                    ce = c * err[l]
                    for j in range(m):
                        beta[i, l, j] += ce * US[i, j]
        # shift the stores, newest in row 0
        for l in range(r):
            for i in range(ns - 1, 0, -1):
                XS[i, l] = XS[i - 1, l]
            if output_error:
                XS[0, l] = yp[l] if yst[l] == ysr[l] else yp[l] * yst[l] / ysr[l]
            else:
                XS[0, l] = Y[k, l] / ysr[l]
        for j in range(m):
            for i in range(nb_ - 1, 0, -1):
                US[i, j] = US[i - 1, j]
            US[0, j] = U[k, j] / us[j]
        # record
        for f in range(p):
            H_ai[k, f] = ai[f]
        for i in range(nb_):
            for l in range(r):
                for j in range(m):
                    H_beta[k, i, l, j] = beta[i, l, j]
        for l in range(r):
            ypl = yp[l] * yst[l]
            H_yp[k, l] = ypl
            H_err[k, l] = Y[k, l] - ypl
    return n_up


@nb.njit(cache=True, nogil=True)
def rls_run(Y, U, theta, P, XS, US, ysr, yst, us, output_error, lam, H_theta, H_yp, H_err):
    """RLS over a record (eqs 2.15/2.16), the r scalar equations of a sample in sequence.

    ``theta = [alpha (n), beta.ravel() (n_b r m, C order over (i, l, j))]``. Forgetting:
    ``P <- P / lam`` once per sample, then the standard update (spec 01 section 2.2).
    ``update()`` calls this kernel with N = 1. Records theta after each sample.
    """
    N = Y.shape[0]
    r = Y.shape[1]
    m = U.shape[1]
    n = XS.shape[0]
    nb_ = US.shape[0]
    nt = theta.shape[0]
    yp = np.empty(r)
    phi = np.empty(nt)
    Pphi = np.empty(nt)
    for k in range(N):
        for l in range(r):  # prediction from past data with the current weights
            acc = 0.0
            for i in range(n):
                acc += theta[i] * XS[i, l]
            for i in range(nb_):
                for j in range(m):
                    acc += theta[n + (i * r + l) * m + j] * US[i, j]
            yp[l] = acc
        if lam != 1.0:
            for a in range(nt):
                for b in range(nt):
                    P[a, b] /= lam
        for l in range(r):
            for a in range(nt):
                phi[a] = 0.0
            for i in range(n):
                phi[i] = XS[i, l]
            for i in range(nb_):
                for j in range(m):
                    phi[n + (i * r + l) * m + j] = US[i, j]
            e = Y[k, l] / yst[l]
            for a in range(nt):
                e -= phi[a] * theta[a]
            denom = 1.0
            for a in range(nt):
                acc = 0.0
                for b in range(nt):
                    acc += P[a, b] * phi[b]
                Pphi[a] = acc
                denom += phi[a] * acc
            for a in range(nt):
                theta[a] += Pphi[a] * e / denom
            for a in range(nt):
                ca = Pphi[a] / denom
                for b in range(nt):
                    P[a, b] -= ca * Pphi[b]
        for l in range(r):
            for i in range(n - 1, 0, -1):
                XS[i, l] = XS[i - 1, l]
            if output_error:
                XS[0, l] = yp[l] if yst[l] == ysr[l] else yp[l] * yst[l] / ysr[l]
            else:
                XS[0, l] = Y[k, l] / ysr[l]
        for j in range(m):
            for i in range(nb_ - 1, 0, -1):
                US[i, j] = US[i - 1, j]
            US[0, j] = U[k, j] / us[j]
        for a in range(nt):
            H_theta[k, a] = theta[a]
        for l in range(r):
            ypl = yp[l] * yst[l]
            H_yp[k, l] = ypl
            H_err[k, l] = Y[k, l] - ypl
