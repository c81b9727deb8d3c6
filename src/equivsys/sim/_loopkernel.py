"""The numba kernel of the compiled closed loop (see :mod:`equivsys.sim.compiled`).

:func:`loop_chunk` advances the samples between the decisions that need Python; :func:`_quiet`
evaluates the decision logic of figures V-3 / V-4 on plain numbers so that quiet decision
instants stay in the kernel. Everything here repeats the per-sample Python objects statement for
statement (no fast-math), which tests/sim/test_compiled.py checks bit for bit.
"""

from __future__ import annotations

import math

import numba as nb
import numpy as np

from equivsys.identify._kernels import GUARD_COUNT, GUARD_LISTING
from equivsys.sim._arith import rk2_step

__all__: list[str] = []

#: Samples per kernel call at most (bounds the pre-drawn noise blocks).
CHUNK = 16384

DONE, NONFINITE, REINIT, DECIDE = 0, 1, 2, 3

# GF (float gate parameters) and GI (integer gate state) slots of loop_chunk
(F_TMOD, F_WAIT, F_GOAL, F_SIMAX, F_SIPREV, F_GI, F_SLCONV, F_CTOL, F_CEPS, F_DSMAX, F_DTMAX,
 F_YS, F_DT) = range(13)
(I_ON, I_GATE, I_LOGIC, I_ARMED, I_CHANGES, I_MAXCH, I_MODES, I_NMAX, I_USECONV, I_DDUR,
 I_ABOVE, I_CBHEAD, I_CBLEN, I_NTICK, I_PEND, I_EVERY, I_KC0) = range(17)


@nb.njit(cache=True, nogil=True, inline="always")
def _clip(v, lo, hi, has_lo, has_hi):
    """Plant.saturate for one scalar (np.maximum / np.minimum; NaN passes through)."""
    if has_lo and not (v != v) and not (lo != lo):
        if v < lo:
            v = lo
    if has_hi and not (v != v) and not (hi != hi):
        if v > hi:
            v = hi
    return v


@nb.njit(cache=True, nogil=True, inline="always")
def _val(s, c, mwin):
    n = c
    if mwin > 0 and n > mwin:
        n = mwin
    if n == 0:
        return 0.0
    if s < 0.0:
        s = 0.0
    return math.sqrt(s / n)


@nb.njit(cache=True, nogil=True, inline="always")
def _sigc(s2, c2, s3, c3, mwin, norm, y_amp):
    """MeritTracker.values()["sigma_c"] from the local sums."""
    sc = _val(s2, c2, mwin)
    if norm == 0:
        div = y_amp
    elif norm == 1:
        div = 2.0 * y_amp
    elif norm == 2:
        div = _val(s3, c3, mwin)
        if div == 0.0:
            div = 1.0
    else:
        div = 1.0
    return sc / div


@nb.njit(cache=True, nogil=True)
def _converged(th, CB, GI, GF):
    """ConvergenceMonitor.converged() after pushing ``th`` (without pushing it)."""
    cap = CB.shape[0]
    head, ln = GI[I_CBHEAD], GI[I_CBLEN]
    if ln + 1 < cap:
        return False  # rate() is inf until the window is full
    old = CB[head] if ln + 1 == cap else CB[(head + 1) % cap]
    for q in range(th.shape[0]):
        if not (np.isfinite(th[q]) and np.isfinite(old[q])):
            return False
    rate = -np.inf
    eps = GF[F_CEPS]
    for q in range(th.shape[0]):
        v = abs(th[q] - old[q]) / (abs(th[q]) + eps)
        if v > rate:
            rate = v
    return rate < GF[F_CTOL]


@nb.njit(cache=True, nogil=True)
def _quiet(tc, sc, si, sln, diverging, th, CB, GI, GF):
    """Whether the supervisor's decision at this tick is "none" or "wait".

    The decision functions of :mod:`equivsys.supervise.restructure` (``GI[I_LOGIC] == 0``)
    and :mod:`equivsys.supervise.model_building` (1), with :func:`common_gates`, on plain
    numbers, in their order; any other action returns False.
    """
    if GI[I_ARMED] == 0:
        return True
    if diverging:
        return False
    if tc - GF[F_TMOD] < GF[F_WAIT]:
        return True
    if sc <= GF[F_GOAL]:
        return True
    if GI[I_CHANGES] >= GI[I_MAXCH]:
        return True
    if GI[I_LOGIC] == 0:
        if si <= GF[F_SIMAX]:
            return False
    else:
        if GI[I_MODES] > 0 and si > GF[F_GI] * GF[F_SIPREV]:
            return False
        if si <= GF[F_SIMAX]:
            return False
        if GI[I_MODES] >= GI[I_NMAX]:
            return True
    if sln > GF[F_SLCONV]:
        return True
    if GI[I_USECONV] != 0 and not _converged(th, CB, GI, GF):
        return True
    return False


@nb.njit(cache=True, nogil=True)
def loop_chunk(k0, k1, adaptive,
               x, P1, P2, Hp, rk2, nsub, h, lo, hi, has_lo, has_hi, pnoise, has_pn, Zp,
               has_sensor, bias, amp, omega, snoise, has_sn, Zs, dtp, kp0,
               Ycom, Exc, has_exc,
               Phi, Gam, Hc, K, C, F, xh,
               nf, p, nbeta, ibuf, ibuf0, nstate, icnt, icnt0, oe, guard, ra, rb,
               has_win, WY, WU, wcnt,
               msum, mcnt, mbuf, mwin, norm, y_amp,
               cs, last_pred,
               L_t, L_y, L_yp, L_u, L_ym, L_yl, L_ml, L_mi, L_mc,
               GF, GI, CB, TT, TS, TH):
    """Advance samples ``k0 .. k1 - 1``; returns ``(k, status)`` (module docstring).

    ``adaptive``: the :meth:`AdaptiveController.step` sequence (control, estimator,
    identifier, window, merit); else the fixed-compensator sequence of the simulator
    (control + excitation, saturate, estimator on the applied input, merit).

    Supervisor decision instants (``GI[I_ON]``; controller sample ``GI[I_KC0] + k - k0`` a
    multiple of ``GI[I_EVERY]``): with ``GI[I_GATE]`` the tick's bookkeeping of
    :meth:`AdaptiveController._decide` is done here (convergence ring ``CB``, divergence
    timer ``GI[I_ABOVE]``, trace rows ``TT``, ``TS``, ``TH``, counted in ``GI[I_NTICK]``)
    when :func:`_quiet` proves the action "none" or "wait"; otherwise (or after a restart
    in the same sample) the sample is completed, ``GI[I_PEND]`` is set and the kernel
    returns ``DECIDE`` so that Python decides at that instant.
    """
    n = x.shape[0]
    m = lo.shape[0]
    r = Hp.shape[0]
    nc = Phi.shape[0]
    yp = np.empty(r)
    y = np.empty(r)
    err = np.empty(r)
    ym = np.empty(r)
    e = np.empty(r)
    uc = np.empty(m)
    ua = np.empty(m)
    drive = np.empty(m)
    innov = np.empty(r)
    xnew = np.empty(nc)
    xp = np.empty(n)
    uin = np.empty(m)
    out = np.empty(2 * r)
    nw = p + nbeta * r * m
    th = np.empty(nw)
    decide = GI[I_ON] != 0
    gate = GI[I_GATE] != 0
    every = GI[I_EVERY]
    kc0 = GI[I_KC0]
    # views of the identifier's packed buffer (the layout of lms_step_generic)
    nfa = max(nf, 0)
    ns = nfa + p
    o = 0
    f_ai = ibuf[o:o + p]
    o += p
    f_beta = ibuf[o:o + nbeta * r * m].reshape((nbeta, r, m))
    o += nbeta * r * m
    f_XS = ibuf[o:o + ns * r].reshape((ns, r))
    o += ns * r
    f_US = ibuf[o:o + nbeta * m].reshape((nbeta, m))
    o += nbeta * m
    f_af = ibuf[o:o + nfa]
    o += nfa
    f_mua = ibuf[o:o + p]
    o += p
    f_mub = ibuf[o:o + nbeta]
    o += nbeta
    f_ysr = ibuf[o:o + r]
    o += r
    f_yst = ibuf[o:o + r]
    o += r
    f_us = ibuf[o:o + m]
    f_w = np.empty((p, r))
    f_yp = np.empty(r)
    f_err = np.empty(r)
    cap = WY.shape[0]
    MS = np.empty((k1 - k0, 4))
    MC = np.empty((k1 - k0, 4), dtype=np.int64)
    s0, s1, s2, s3 = msum[0], msum[1], msum[2], msum[3]
    c0, c1, c2, c3 = mcnt[0], mcnt[1], mcnt[2], mcnt[3]
    kret = k1
    status = DONE
    for k in range(k0, k1):
        # The per-sample primitives (module docstring) are written out here statement for
        # statement: passing arrays to a helper costs numba two reference-count calls per
        # array, several times the arithmetic of a sample.
        i = k - k0
        kp = kp0 + i
        t = kp * dtp
        for q in range(r):  # mat_vec(Hp, x, yp)
            acc = 0.0
            for j in range(n):
                acc += Hp[q, j] * x[j]
            yp[q] = acc
        if has_sensor:
            sn = math.sin(omega * t)  # sensor_error(bias, amp, omega, t, err)
            for l in range(r):
                err[l] = bias[l] + amp[l] * sn
            for l in range(r):
                y[l] = yp[l] + err[l]
            if has_sn:
                for l in range(r):
                    y[l] = y[l] + snoise[l] * Zs[i, l]
        else:
            for l in range(r):
                y[l] = yp[l]
        finite = True
        for l in range(r):
            if not np.isfinite(y[l]):
                finite = False
        if not finite:
            kret = k
            status = NONFINITE
            break
        for q in range(r):  # mat_vec(Hc, xh, ym)
            acc = 0.0
            for j in range(nc):
                acc += Hc[q, j] * xh[j]
            ym[q] = acc
        for q in range(m):  # comp_control(F, C, xh, ycom, uc)
            a = 0.0
            for j in range(r):
                a += F[q, j] * Ycom[k, j]
            b = 0.0
            for j in range(nc):
                b += C[q, j] * xh[j]
            uc[q] = a - b
        have_pred = False
        if adaptive:
            for l in range(r):
                a = abs(y[l])
                if a > cs[0]:
                    cs[0] = a
            for j in range(m):
                a = abs(uc[j])
                if a > cs[1]:
                    cs[1] = a
            for q in range(m):
                uin[q] = uc[q]
        else:
            if has_exc:
                for j in range(m):
                    uc[j] = uc[j] + Exc[k, j]
            for j in range(m):  # Plant.saturate(uc) -> ua
                ua[j] = _clip(uc[j], lo[j], hi[j], has_lo, has_hi)
            for q in range(m):
                uin[q] = ua[q]
        # comp_update(Phi, Gam, Hc, K, xh, y, uin, innov, xnew); uin = uc (adaptive: the
        # controller's own control) or ua (fixed compensator: the applied input)
        for l in range(r):
            acc = 0.0
            for j in range(nc):
                acc += Hc[l, j] * xh[j]
            innov[l] = y[l] - acc
        for q in range(nc):
            a = 0.0
            for j in range(nc):
                a += Phi[q, j] * xh[j]
            b = 0.0
            for j in range(m):
                b += Gam[q, j] * uin[j]
            c = 0.0
            for l in range(r):
                c += K[q, l] * innov[l]
            xnew[q] = (a + b) + c
        for q in range(nc):
            xh[q] = xnew[q]
        if adaptive:
            if nf >= 0:
                # lms_step_generic(y, uc): lms_run for one sample, on the buffer views
                ups = 0
                fin_in = True
                for l in range(r):
                    if not np.isfinite(y[l]):
                        fin_in = False
                for j in range(m):
                    if not np.isfinite(uc[j]):
                        fin_in = False
                if not fin_in:
                    ups = -1
                else:
                    for l in range(r):
                        for f in range(p):
                            acc = f_XS[f, l]
                            for q in range(nfa):
                                acc -= f_af[q] * f_XS[q + f + 1, l]
                            f_w[f, l] = acc
                    for l in range(r):
                        acc = 0.0
                        for q in range(nfa):
                            acc += f_af[q] * f_XS[q, l]
                        for f in range(p):
                            acc += f_ai[f] * f_w[f, l]
                        for q in range(nbeta):
                            for j in range(m):
                                acc += f_beta[q, l, j] * f_US[q, j]
                        f_yp[l] = acc
                        f_err[l] = y[l] / f_yst[l] - acc
                    update = True
                    if guard == GUARD_LISTING:
                        update = f_XS[ns - 1, 0] != 0.0
                    elif guard == GUARD_COUNT:
                        update = icnt[0] >= ns
                    if update:
                        ups = 1
                        for f in range(p):
                            g = 0.0
                            for l in range(r):
                                g += f_err[l] * f_w[f, l]
                            f_ai[f] += 2.0 * f_mua[f] * g
                        for q in range(nbeta):
                            cq = 2.0 * f_mub[q]
                            for l in range(r):
                                ce = cq * f_err[l]
                                for j in range(m):
                                    f_beta[q, l, j] += ce * f_US[q, j]
                    for l in range(r):
                        for q in range(ns - 1, 0, -1):
                            f_XS[q, l] = f_XS[q - 1, l]
                        if oe:
                            f_XS[0, l] = (f_yp[l] if f_yst[l] == f_ysr[l]
                                          else f_yp[l] * f_yst[l] / f_ysr[l])
                        else:
                            f_XS[0, l] = y[l] / f_ysr[l]
                    for j in range(m):
                        for q in range(nbeta - 1, 0, -1):
                            f_US[q, j] = f_US[q - 1, j]
                        f_US[0, j] = uc[j] / f_us[j]
                    for l in range(r):
                        ypl = f_yp[l] * f_yst[l]
                        out[l] = ypl
                        out[r + l] = y[l] - ypl
                icnt[1] += ups
                icnt[0] += 1
                # the identifier's alpha and beta properties (physical units) all finite?
                bad = False
                for q in range(p):
                    if not np.isfinite(ibuf[q] * ra):
                        bad = True
                q = p
                for _ib in range(nbeta):
                    for l in range(r):
                        for j in range(m):
                            if not np.isfinite(ibuf[q] * rb[l, j]):
                                bad = True
                            q += 1
                if bad:
                    for q in range(nstate):
                        ibuf[q] = ibuf0[q]
                    icnt[0] = icnt0[0]
                    icnt[1] = icnt0[1]
                    s0 = 0.0
                    c0 = 0
                    for q in range(mbuf.shape[1]):
                        mbuf[0, q] = 0.0
                    status = REINIT
                else:
                    have_pred = True
                    for l in range(r):
                        last_pred[l] = out[l]
            if has_win:
                iw = wcnt[0] % cap
                for l in range(r):
                    WY[iw, l] = y[l]
                for j in range(m):
                    WU[iw, j] = uc[j]
                wcnt[0] += 1
        # MeritTracker.update: sigma_c, the command, sigma_LMS, sigma_I (RunningRMS.add)
        sq = 0.0
        for l in range(r):
            e[l] = Ycom[k, l] - y[l]
        for l in range(r):
            sq += e[l] * e[l]
        if mwin > 0:
            iq = c2 % mwin
            s2 += sq - mbuf[2, iq]
            mbuf[2, iq] = sq
        else:
            s2 += sq
        c2 += 1
        sq = 0.0
        for l in range(r):
            sq += Ycom[k, l] * Ycom[k, l]
        if mwin > 0:
            iq = c3 % mwin
            s3 += sq - mbuf[3, iq]
            mbuf[3, iq] = sq
        else:
            s3 += sq
        c3 += 1
        if have_pred:
            sq = 0.0
            for l in range(r):
                e[l] = y[l] - out[l]
            for l in range(r):
                sq += e[l] * e[l]
            if mwin > 0:
                iq = c0 % mwin
                s0 += sq - mbuf[0, iq]
                mbuf[0, iq] = sq
            else:
                s0 += sq
            c0 += 1
        sq = 0.0
        for l in range(r):
            e[l] = y[l] - ym[l]
        for l in range(r):
            sq += e[l] * e[l]
        if mwin > 0:
            iq = c1 % mwin
            s1 += sq - mbuf[1, iq]
            mbuf[1, iq] = sq
        else:
            s1 += sq
        c1 += 1
        if adaptive:
            if has_exc:
                for j in range(m):
                    uc[j] = uc[j] + Exc[k, j]
            for j in range(m):  # Plant.saturate(uc) -> ua
                ua[j] = _clip(uc[j], lo[j], hi[j], has_lo, has_hi)
        # plant: hold the applied input over the sample (saturation is idempotent)
        for j in range(m):  # Plant.saturate(ua) -> drive
            drive[j] = _clip(ua[j], lo[j], hi[j], has_lo, has_hi)
        if has_pn:
            for j in range(m):
                drive[j] = drive[j] + pnoise[j] * Zp[i, j]
        if rk2:
            rk2_step(P1, P2, x, drive, h, nsub, xp)
        else:
            for q in range(n):  # zoh_step(P1, P2, x, drive, xp)
                a = 0.0
                for j in range(n):
                    a += P1[q, j] * x[j]
                b = 0.0
                for j in range(m):
                    b += P2[q, j] * drive[j]
                xp[q] = a + b
        for q in range(n):
            x[q] = xp[q]
        # record
        L_t[k] = t
        for l in range(r):
            L_y[k, l] = y[l]
            L_yp[k, l] = yp[l]
            L_ym[k, l] = ym[l]
            if have_pred:
                L_yl[k, l] = out[l]
        for j in range(m):
            L_u[k, j] = ua[j]
        MS[i, 0] = s0
        MS[i, 1] = s1
        MS[i, 2] = s2
        MS[i, 3] = s3
        MC[i, 0] = c0
        MC[i, 1] = c1
        MC[i, 2] = c2
        MC[i, 3] = c3
        if decide and (kc0 + i) % every == 0:
            if status != DONE or not gate:
                GI[I_PEND] = 1
                status = DECIDE if status == DONE else status
            else:
                # _decide's bookkeeping, committed only if the action is proven quiet
                tc = (kc0 + i) * GF[F_DT]
                sl = _val(s0, c0, mwin)
                si = _val(s1, c1, mwin)
                sc = _sigc(s2, c2, s3, c3, mwin, norm, y_amp)
                for q in range(p):
                    th[q] = ibuf[q] * ra
                q = p
                for _ib in range(nbeta):
                    for l in range(r):
                        for j in range(m):
                            th[q] = ibuf[q] * rb[l, j]
                            q += 1
                sln = sl / GF[F_YS]
                above = GI[I_ABOVE]
                blown = False
                mx = 0.0
                for q in range(nw):
                    if not np.isfinite(th[q]):
                        blown = True
                    elif abs(th[q]) > mx:
                        mx = abs(th[q])
                if blown or mx > GF[F_DTMAX]:
                    diverging = True
                else:
                    if not np.isfinite(sln) or sln > GF[F_DSMAX]:
                        above += 1
                    else:
                        above = 0
                    diverging = above >= GI[I_DDUR]
                if _quiet(tc, sc, si, sln, diverging, th, CB, GI, GF):
                    GI[I_ABOVE] = above
                    ccap = CB.shape[0]
                    head, ln = GI[I_CBHEAD], GI[I_CBLEN]
                    if ln < ccap:
                        slot = (head + ln) % ccap
                        GI[I_CBLEN] = ln + 1
                    else:
                        slot = head
                        GI[I_CBHEAD] = (head + 1) % ccap
                    for q in range(nw):
                        CB[slot, q] = th[q]
                    nt = GI[I_NTICK]
                    TT[nt] = tc
                    TS[nt, 0] = sc
                    TS[nt, 1] = si
                    TS[nt, 2] = sl
                    for q in range(nw):
                        TH[nt, q] = th[q]
                    GI[I_NTICK] = nt + 1
                else:
                    GI[I_PEND] = 1
                    status = DECIDE
        if status != DONE:
            kret = k + 1
            break
    msum[0], msum[1], msum[2], msum[3] = s0, s1, s2, s3
    mcnt[0], mcnt[1], mcnt[2], mcnt[3] = c0, c1, c2, c3
    # the figures of merit after each sample, in a second pass that vectorizes (square roots
    # and divisions are correctly rounded either way, so the values are those of
    # MeritTracker.values())
    for i in range(kret - k0):
        k = k0 + i
        L_ml[k] = _val(MS[i, 0], MC[i, 0], mwin)
        L_mi[k] = _val(MS[i, 1], MC[i, 1], mwin)
        L_mc[k] = _sigc(MS[i, 2], MC[i, 2], MS[i, 3], MC[i, 3], mwin, norm, y_amp)
    return kret, status
