"""Compiled sampled-data loop between supervisor decisions (issue 8 item 3; spec 03 section 5.2).

One numba kernel, :func:`loop_chunk`, advances plant, sensor, compensator, identifier, batch-LS
window and figures of merit over a run of samples with explicit loops. It repeats, statement
for statement and in the same order, the per-sample primitives of the Python objects
(:func:`equivsys.design._arith.comp_control` / ``comp_update`` / ``mat_vec``,
:func:`equivsys.sim._arith.zoh_step` / ``sensor_error``, ``Plant.saturate``,
``RunningRMS.add``, and :func:`equivsys.identify._kernels.lms_run` for one sample, which the
size-specialized identifier kernels equal bit for bit), written out inside the sample loop
rather than called: a numba helper that takes arrays, even one inlined with
``inline="always"``, costs a reference-count increment and decrement (two calls into the
runtime) per array argument, several times the arithmetic of a sample (an IMLMS step measured
~190 ns as an inlined helper, ~23 ns written out). So a run through
:func:`advance` is bit-identical to the per-sample loop of
:meth:`equivsys.sim.loop.Simulation.run` with ``compiled=False`` (``tests/sim/
test_compiled.py`` checks every closed-loop scenario, the gate's branches and a 20,000-sample
run).

Supervisor decision instants (``k % decision_interval == 0``) run in the kernel when they are
quiet. The decision functions of figures V-3 and V-4 are pure functions of plain numbers (the
figures of merit, the wait timer, the change and mode counters, the divergence timer and the
convergence test on the parameter ring), so the kernel evaluates them (:func:`_quiet`) in
their order after doing the tick's bookkeeping of :meth:`AdaptiveController._decide`
tentatively. When the action is "none" or "wait" -- nearly every tick -- the bookkeeping is
committed (divergence timer, convergence ring, one trace row) and the loop goes on; the driver
replays the rows into the controller's trace and monitors after the call
(:func:`_gate_replay`). Any other action (or a tick in the same sample as an identifier
restart) ends the call after that sample and Python runs :meth:`AdaptiveController._decide`
for it, exactly where :meth:`AdaptiveController.step` would; the figures of merit recorded for
that sample are then re-read, as the per-sample loop records them after the decision.

The driver, :func:`advance`, gives every other sample that needs Python to the per-sample
path: the sample at which a given failure is flagged, plant faults, active sensor faults, and
any sample the kernel refuses (a non-finite measurement). A restarted identifier (non-finite
parameters) is handled inside the kernel exactly as :meth:`AdaptiveController.step` does, and
the kernel stops after that sample so that the event is recorded. Configurations the kernel does
not cover (protective rules, RLS, extra parallel identifiers, a random stream shared by plant
and sensor, sensor faults of kind "stuck") run entirely on the per-sample path.

Random draws: the process and sensor noise of a chunk are drawn in advance from the same
generators with the same shapes per sample, which numpy's ``Generator`` produces identically
whether drawn one sample at a time or as a block; when the kernel stops early the generators are
rewound and advanced by exactly the samples consumed.
"""

from __future__ import annotations

import math

import numba as nb
import numpy as np

from equivsys.identify._kernels import GUARD_COUNT, GUARD_LISTING
from equivsys.sim._arith import rk2_step

__all__ = ["advance", "supported"]

#: Samples per kernel call at most (bounds the pre-drawn noise blocks).
CHUNK = 16384

DONE, NONFINITE, REINIT, DECIDE = 0, 1, 2, 3

# GF (float gate parameters) and GI (integer gate state) slots of loop_chunk
(F_TMOD, F_WAIT, F_GOAL, F_SIMAX, F_SIPREV, F_GI, F_SLCONV, F_CTOL, F_CEPS, F_DSMAX, F_DTMAX,
 F_YS, F_DT) = range(13)
(I_ON, I_GATE, I_LOGIC, I_ARMED, I_CHANGES, I_MAXCH, I_MODES, I_NMAX, I_USECONV, I_DDUR,
 I_ABOVE, I_CBHEAD, I_CBLEN, I_NTICK, I_PEND, I_EVERY, I_KC0) = range(17)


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
                v = uc[j]
                if has_lo and not (v != v) and not (lo[j] != lo[j]):
                    if v < lo[j]:
                        v = lo[j]
                if has_hi and not (v != v) and not (hi[j] != hi[j]):
                    if v > hi[j]:
                        v = hi[j]
                ua[j] = v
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
                v = uc[j]
                if has_lo and not (v != v) and not (lo[j] != lo[j]):
                    if v < lo[j]:
                        v = lo[j]
                if has_hi and not (v != v) and not (hi[j] != hi[j]):
                    if v > hi[j]:
                        v = hi[j]
                ua[j] = v
        # plant: hold the applied input over the sample (saturation is idempotent)
        for j in range(m):  # Plant.saturate(ua) -> drive
            v = ua[j]
            if has_lo and not (v != v) and not (lo[j] != lo[j]):
                if v < lo[j]:
                    v = lo[j]
            if has_hi and not (v != v) and not (hi[j] != hi[j]):
                if v > hi[j]:
                    v = hi[j]
            drive[j] = v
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


# ---------------------------------------------------------------------------------------------
# Python driver
# ---------------------------------------------------------------------------------------------

_NORMS = {"y_amp": 0, "2y_amp": 1, "rms": 2, "none": 3}


def _identifier(ctl):
    from equivsys.identify.lms import _LmsCore

    f = ctl.identifier
    return f if isinstance(f, _LmsCore) else None


def supported(sim) -> bool:
    """Whether :func:`advance` can run ``sim``'s samples in the compiled kernel.

    Parameters
    ----------
    sim : Simulation
        The loop (its controller, plant, sensor and identifiers).

    Returns
    -------
    bool
        False for configurations the kernel does not cover (they run sample by sample).

    Examples
    --------
    >>> import numpy as np
    >>> from equivsys import StateSpace
    >>> from equivsys.sim.loop import Simulation
    >>> from equivsys.sim.plants import Plant
    >>> supported(Simulation(Plant(StateSpace([[-1.0]], [[1.0]], [[1.0]]), 0.1), None,
    ...                      np.zeros((3, 1))))
    False
    """
    from equivsys.controller import AdaptiveController
    from equivsys.design import Compensator

    c = sim.controller
    if sim.identifiers:
        return False
    plant, sensor = sim.plant, sim.sensor
    if sensor is not None:
        if any(f["kind"] == "stuck" for f in sensor.faults):
            return False
        if (np.any(sensor.noise_std > 0) and np.any(plant._noise > 0)
                and sensor._rng is plant._rng):
            return False
    if isinstance(c, AdaptiveController):
        if c.cfg.protect or _identifier(c) is None:
            return False
        if c.merit.y_amp != c.merit.y_amp:  # pragma: no cover - NaN guard
            return False
        return True
    if type(c) is Compensator:
        return True
    return False


def _next_fault_sample(plant) -> int:
    """First plant sample index k >= plant.k whose step applies a scheduled fault."""
    if plant._next_fault >= len(plant._faults):
        return 1 << 62
    f = plant._faults[plant._next_fault]
    dt = plant.dt
    k = max(plant.k, int(math.floor(f.t / dt)) - 1)
    while not (f.t <= k * dt + 1e-9 * dt):
        k += 1
    return k


def _sensor_blocked(sensor, t: float) -> bool:
    for f in sensor.faults:
        t0 = f.get("t0", 0.0)
        t1 = f.get("t1", float("inf"))
        if f["kind"] == "bias":
            if t >= t0:
                return True
        elif t0 <= t < t1:
            return True
    return False


def _next_sensor_fault(sensor, plant, k_limit: int) -> int:
    """First plant sample in [plant.k, k_limit) at which a sensor fault is active."""
    if sensor is None or not sensor.faults:
        return 1 << 62
    dt = plant.dt
    best = 1 << 62
    for f in sensor.faults:
        t0 = f.get("t0", 0.0)
        k = max(plant.k, int(math.floor(t0 / dt)) - 1)
        while k < k_limit and not _sensor_blocked(sensor, k * dt):
            k += 1
        best = min(best, k)
    return best


def _python_needed(sim, ctl) -> bool:
    """Whether the current sample must take the per-sample path."""
    plant = sim.plant
    if _next_fault_sample(plant) == plant.k:
        return True
    if sim.sensor is not None and sim.sensor.faults and _sensor_blocked(sim.sensor, plant.t):
        return True
    if ctl is not None:
        cfg = ctl.cfg
        if cfg.failure_at_s >= 0 and not ctl._armed and ctl.k * ctl.dt >= cfg.failure_at_s:
            return True
    return False


def _chunk_end(sim, ctl, stop: int) -> int:
    """Exclusive end of the compiled run starting at ``sim.k``."""
    k = sim.k
    end = min(stop, k + CHUNK)
    plant = sim.plant
    end = min(end, k + (_next_fault_sample(plant) - plant.k))
    if sim.sensor is not None and sim.sensor.faults:
        end = min(end, k + (_next_sensor_fault(sim.sensor, plant, plant.k + (end - k))
                            - plant.k))
    if ctl is not None:
        cfg = ctl.cfg
        if cfg.failure_at_s >= 0 and not ctl._armed:
            ka = ctl.k
            ka = max(ka, int(math.floor(cfg.failure_at_s / ctl.dt)) - 1)
            while not (ka * ctl.dt >= cfg.failure_at_s):
                ka += 1
            end = min(end, k + (ka - ctl.k))
    return max(end, k)


def _merit_pack(mt):
    rows = (mt.sigma_lms, mt.sigma_i, mt.sigma_c, mt._com)
    w = rows[0].window or 0
    msum = np.array([s._sum for s in rows], dtype=float)
    mcnt = np.array([s._count for s in rows], dtype=np.int64)
    mbuf = (np.stack([s._buf for s in rows]) if w else np.zeros((4, 1)))
    return msum, mcnt, mbuf, w


def _merit_unpack(mt, msum, mcnt, mbuf, w) -> None:
    for i, s in enumerate((mt.sigma_lms, mt.sigma_i, mt.sigma_c, mt._com)):
        s._sum = float(msum[i])
        s._count = int(mcnt[i])
        if w:
            s._buf[:] = mbuf[i]


def _plant_args(plant):
    if plant.method == "zoh":
        if plant._discrete is None:
            from equivsys.models import StateSpace, discretize

            d = discretize(StateSpace(plant._A, plant._B, plant.H), plant.dt)
            plant._discrete = (np.array(d.A), np.array(d.B))
        P1, P2 = plant._discrete
        return P1, P2, False, 1, 0.0
    return plant._A, plant._B, True, plant.substeps, plant.dt / plant.substeps


def _draws(rng, n: int, width: int, active: bool):
    if not active or n == 0:
        return None, np.zeros((max(n, 1), width))
    state = rng.bit_generator.state
    return state, rng.standard_normal((n, width))


def _rewind(rng, state, used: int, width: int) -> None:
    if state is None:
        return
    rng.bit_generator.state = state
    if used:
        rng.standard_normal((used, width))


_NO_GATE = (np.zeros(F_DT + 1), np.zeros(I_KC0 + 1, dtype=np.int64), np.zeros((1, 1)),
            np.zeros(1), np.zeros((1, 3)), np.zeros((1, 1)))


def _count(v) -> int:
    """An integer limit ``L`` for the kernel with ``c >= L`` as in Python for every count c.

    Infinite limits become +-2**62, and NaN (never reached: ``c >= nan`` is False) 2**62.
    """
    v = float(v)
    if not math.isfinite(v):
        return -(1 << 62) if v < 0 else (1 << 62)
    if v != math.floor(v):  # pragma: no cover - limits are whole numbers
        return math.ceil(v)  # n >= 2.5 <=> n >= 3 for integer n
    return int(v)


def _gate_pack(ctl, n: int, nw: int):
    """The supervisor's gate numbers and bookkeeping buffers for one kernel call.

    Returns ``(GF, GI, CB, TT, TS, TH)`` (see :func:`loop_chunk`); ``GI[I_GATE]`` is 0 (every
    decision instant goes back to Python) when the convergence monitor holds parameter
    vectors of another size than the identifier's.
    """
    cfg = ctl.cfg
    if cfg.logic == "none":
        return _NO_GATE
    conv, div = ctl._conv, ctl._div
    f = ctl.identifier
    every = ctl._every
    GF = np.array([ctl._t_mod,
                   cfg.wait_s if (ctl.changes == 0 or cfg.rewait_s < 0) else cfg.rewait_s,
                   cfg.sigma_c_goal, cfg.sigma_i_max, ctl._sigma_i_prev, cfg.g_i,
                   cfg.sigma_lms_conv, conv.tol, conv.eps, div.sigma_max, div.theta_max,
                   float(np.max(getattr(f, "_ysr", [1.0]))), ctl.dt], dtype=float)
    cap = conv.window + 1
    CB = np.zeros((cap, nw))
    buf = conv._buf
    gate = all(b.shape == (nw,) for b in buf)
    if gate and buf:
        CB[:len(buf)] = np.stack(buf)
    GI = np.array([1, int(gate), 0 if cfg.logic == "restructure" else 1, int(bool(ctl._armed)),
                   ctl.changes, _count(cfg.max_changes), ctl._modes_added, _count(cfg.n_max),
                   int(bool(cfg.use_convergence)), div.duration, div._above, 0, len(buf), 0, 0,
                   every, ctl.k], dtype=np.int64)
    nt = n // every + 2
    return GF, GI, CB, np.empty(nt), np.empty((nt, 3)), np.empty((nt, nw))


def _gate_replay(ctl, GI, CB, TT, TS, TH, p: int) -> None:
    """Write the bookkeeping of the quiet decision ticks done in the kernel back to ``ctl``.

    The same entries, in the same order, as :meth:`AdaptiveController._decide` appends: the
    convergence monitor's parameter vectors, the divergence timer, and the trace.
    """
    nt = int(GI[I_NTICK])
    if nt == 0:
        return
    ctl._div._above = int(GI[I_ABOVE])
    conv = ctl._conv
    cap = CB.shape[0]
    keep = min(nt, cap)
    conv._buf.extend(list(TH[nt - keep:nt].copy()))
    tr = ctl.trace
    rows = list(TH[:nt])
    tr["t"].extend(TT[:nt].tolist())
    tr["sigma_c"].extend(TS[:nt, 0].tolist())
    tr["sigma_i"].extend(TS[:nt, 1].tolist())
    tr["sigma_lms"].extend(TS[:nt, 2].tolist())
    tr["theta"].extend(rows)
    tr["n_alpha"].extend([p] * nt)
    if ctl.update_kind == "gamma":
        shape = ctl.identifier._beta.shape
        tr["b11"].extend([ctl._b11(th[p:].reshape(shape)) for th in rows])
    else:
        tr["b11"].extend([np.nan] * nt)


def advance(sim, stop: int) -> None:
    """Advance ``sim`` to sample ``stop`` with the compiled kernel between Python samples.

    Parameters
    ----------
    sim : Simulation
        A loop for which :func:`supported` is true.
    stop : int
        Stop before this sample index (``<= sim.N``).

    Examples
    --------
    >>> import numpy as np
    >>> from equivsys import StateSpace
    >>> from equivsys.design import design_compensator
    >>> from equivsys.sim.loop import Simulation
    >>> from equivsys.sim.plants import Plant
    >>> comp = design_compensator([[0.9]], [[0.5]], [[1.0]], 1e3, 10.0)
    >>> sim = Simulation(Plant(StateSpace([[-1.0]], [[1.0]], [[1.0]]), 0.1), comp,
    ...                  np.ones((50, 1)), compiled=True)
    >>> advance(sim, 50); sim.k
    50
    """
    from equivsys.controller import AdaptiveController

    ctl = sim.controller if isinstance(sim.controller, AdaptiveController) else None
    plant, sensor, rec = sim.plant, sim.sensor, sim.record
    while sim.k < stop:
        if _python_needed(sim, ctl):
            sim._sample()
            if getattr(sim.controller, "stopped", False):
                return
            continue
        k0 = sim.k
        k1 = _chunk_end(sim, ctl, stop)
        if k1 <= k0:  # pragma: no cover - defensive: never stall
            sim._sample()
            continue
        n = k1 - k0
        comp = ctl.compensator if ctl is not None else sim.controller
        merit = sim.merit
        P1, P2, rk2, nsub, h = _plant_args(plant)
        has_pn = bool(np.any(plant._noise > 0))
        has_sn = sensor is not None and bool(np.any(sensor.noise_std > 0))
        p_state, Zp = _draws(plant._rng, n, plant.m, has_pn)
        s_state, Zs = _draws(sensor._rng if sensor is not None else None, n, plant.r, has_sn)
        lo = plant.u_min if plant.u_min is not None else np.zeros(plant.m)
        hi = plant.u_max if plant.u_max is not None else np.zeros(plant.m)
        xh = comp._xh.copy()
        x = plant.x.copy()
        msum, mcnt, mbuf, w = _merit_pack(merit)
        f = _identifier(ctl) if ctl is not None else None
        last_pred = np.zeros(plant.r)
        if f is not None:
            nf, p, nbeta = f._af.shape[0], f._p, f._beta.shape[0]
            nstate = p + nbeta * f._r * f._m + f._XS.size + f._US.size
            ibuf0 = f._buf.copy()
            s0 = ctl._ident0
            ibuf0[:nstate] = np.concatenate([np.ravel(s0[k]) for k in
                                             ("alpha_int", "beta_int", "XS", "US")])
            icnt = np.array([f._count, f._updates], dtype=np.int64)
            icnt0 = np.array([int(s0["count"]), int(s0["updates"])], dtype=np.int64)
            ra = float(f._alpha_ratio())
            rb = np.ascontiguousarray(f._yst[:, None] / f._us[None, :])
            ibuf, oe, guard = f._buf, bool(f._oe), int(f._guard)
        else:
            nf, p, nbeta, nstate = -1, 0, 0, 0
            ibuf = ibuf0 = np.zeros(1)
            icnt = icnt0 = np.zeros(2, dtype=np.int64)
            ra, rb, oe, guard = 1.0, np.ones((1, 1)), False, 0
        win = ctl._window if ctl is not None else None
        if win is not None:
            WY, WU, wcnt = win._Y, win._U, np.array([win._count], dtype=np.int64)
        else:
            WY, WU, wcnt = np.zeros((1, 1)), np.zeros((1, 1)), np.zeros(1, dtype=np.int64)
        cs = np.array([ctl._ymax, ctl._umax]) if ctl is not None else np.zeros(2)
        G = _gate_pack(ctl, n, p + nbeta * plant.r * plant.m) if ctl is not None else _NO_GATE
        exc = sim.excitation
        kend, status = loop_chunk(
            k0, k1, ctl is not None,
            x, P1, P2, plant.H, rk2, nsub, h, lo, hi, plant.u_min is not None,
            plant.u_max is not None, plant._noise, has_pn, Zp,
            sensor is not None, *(_sensor_args(sensor, plant.r)), has_sn, Zs, plant.dt,
            plant.k, rec.y_com, exc if exc is not None else np.zeros((1, plant.m)),
            exc is not None,
            comp._Phi, comp._Gamma, comp._H, comp._K, comp._C, comp._F, xh,
            nf, p, nbeta, ibuf, ibuf0, nstate, icnt, icnt0, oe, guard, ra, rb,
            win is not None, WY, WU, wcnt,
            msum, mcnt, mbuf, w,
            _NORMS[merit.normalization], merit.y_amp,
            cs, last_pred,
            rec.t, rec.y, rec.y_plant, rec.u, rec.y_model, rec.y_lms,
            rec.merit["sigma_lms"], rec.merit["sigma_i"], rec.merit["sigma_c"], *G)
        used = kend - k0
        _rewind(plant._rng, p_state, used, plant.m)
        _rewind(sensor._rng if sensor is not None else None, s_state, used, plant.r)
        # write the state back
        plant.x = x
        plant.k += used
        comp._xh = xh
        _merit_unpack(merit, msum, mcnt, mbuf, w)
        if sensor is not None and used:
            sensor._last = rec.y[kend - 1].copy()
        if ctl is not None and used:
            ctl.k += used
            ctl._ymax, ctl._umax = float(cs[0]), float(cs[1])
            ctl._skipping = False
            if f is not None:
                f._count, f._updates = int(icnt[0]), int(icnt[1])
                ctl.last_prediction = None if status == REINIT else last_pred.copy()
            if win is not None:
                win._count = int(wcnt[0])
            if G is not _NO_GATE:
                _gate_replay(ctl, G[1], *G[2:], p)
            if status == REINIT:
                ctl.events.append({"t": (ctl.k - 1) * ctl.dt, "k": ctl.k - 1,
                                   "kind": "reinit-identifier",
                                   "rule": "non-finite identifier parameters"})
            if G[1][I_PEND]:
                # the last sample is a decision instant the kernel could not prove quiet:
                # decide as step() does, then record the figures of merit after it
                ctl.k -= 1
                ctl._decide(ctl.k * ctl.dt)
                ctl.k += 1
                vals = merit.values()
                for key in rec.merit:
                    rec.merit[key][kend - 1] = vals[key]
        sim.k = kend
        if status == NONFINITE:
            sim._sample()  # the per-sample path handles (or raises on) the bad measurement
            if getattr(sim.controller, "stopped", False):
                return


def _sensor_args(sensor, r: int):
    if sensor is None:
        z = np.zeros(r)
        return z, z, 0.0, z
    return sensor.bias, sensor.amplitude, sensor.omega, sensor.noise_std
