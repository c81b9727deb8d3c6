"""The adaptive controller's compiled step: one sample of figures I-9 and V-2.

:func:`adaptive_step` advances the arrays of an :class:`AdaptiveState` by one sample: the
control law (eq 6.7) with the known probe input, the estimator (eq 6.6), the identifier (eqs
2.38/2.40 or 2.69/2.73), the batch-LS window, the figures of merit (eqs 5.31-5.34), the
protective-rule checks of section V-E.3, the failure flag and, at decision instants, the
supervisor's bookkeeping (convergence ring, divergence timer, trace row) and the decision
logic of figures V-3/V-4 (:func:`~equivsys.supervise.config.decision_code`). Everything that
acts -- a model update, a redesign, a protective action -- is left to Python, signalled by the
returned status bits; so are the events, whose text Python writes.

The same function runs from :meth:`AdaptiveController.step` (one sample per call) and, inlined,
in the simulator's compiled loop (:mod:`equivsys.protocol`), so both are one implementation.

A sample is split in two: :func:`adaptive_core` (up to and including the protective-rule check)
and :func:`adaptive_tail` (the failure flag and the decision instant). When a protective rule
fires (:data:`PENDING`), Python carries out its action and then runs the tail, which keeps the
order of the sample exactly.
"""

from __future__ import annotations

import math
import types
from typing import NamedTuple

import numpy as np

from equivsys import protocol
from equivsys._codegen import (
    ArrayRef,
    Expr,
    formula,
    generate,
    load_module,
    outlined,
    scratch_fields,
    signature,
    state_binding,
)
from equivsys.design._arith import comp_advance_from, comp_control, mat_vec
from equivsys.design.compensator import CompensatorState
from equivsys.identify._kernels import lms_sample
from equivsys.identify.lms import LmsSnapshot, LmsState
from equivsys.identify.numerator import WindowState, window_append
from equivsys.supervise.checks import ConvState, DivState, conv_push, conv_rate, div_update
from equivsys.supervise.config import decision_code
from equivsys.supervise.merit import C as MERIT_C
from equivsys.supervise.merit import MeritState, merit_reset, rms_add, rms_of, sigma_values

__all__ = ["AdaptiveState", "adaptive_step", "adaptive_core", "adaptive_tail", "kernels",
           "STATUS", "CF", "CI"]

# status bits returned by the step
SKIP_EVENT = 1      # a non-finite measurement began an episode: record a skip-sample event
REINIT = 2          # non-finite identifier parameters: the identifier was restarted
PENDING = 4         # a protective rule fired: Python acts, then runs the tail
FLAGGED = 8         # the given failure was flagged
DECIDE = 16         # a decision instant whose action is not "none"/"wait" (code in ci)
LOSS = 32           # control has been lost (this sample): record a loss-of-control event
STOPPED = 64        # control had ended before this sample (zero control)
TRACE_FULL = 128    # the trace buffer is full: drain it
BAD_U = 256         # with LOSS: the control was not finite with a finite measurement
LOSS_PROTECT = 512  # loss of control by the loss rule (|y| >= loss_limit for loss_duration_s)
SKIP_END = 1024     # an episode of extreme readings has ended (a decision interval without one)
LOSS_GROWTH = 2048  # loss of control: the tracking error grew over consecutive windows
BAD_COMMAND = 4096  # a non-finite command: nothing was done (the caller raises)
FALLBACK = 8192     # the probation's loss test failed: Python undoes the install
HOLD = protocol.HOLD  # with PENDING: the input is not final

#: Readings beyond this magnitude are always extreme (their squares overflow float64 in the
#: figures of merit).
Y_CEILING = 1e150

#: Status bit names, for messages.
STATUS = {SKIP_EVENT: "skip-event", REINIT: "reinit", PENDING: "pending", FLAGGED: "flagged",
          DECIDE: "decide", LOSS: "loss", STOPPED: "stopped", TRACE_FULL: "trace-full",
          BAD_U: "bad-u", LOSS_PROTECT: "loss-protect", SKIP_END: "skip-end",
          LOSS_GROWTH: "loss-growth", BAD_COMMAND: "bad-command", FALLBACK: "fallback"}

#: Slots of the float array ``cf``.
CF = {name: i for i, name in enumerate((
    "dt", "ymax", "umax", "t_mod", "sigma_i_prev", "failure_at", "wait_s", "rewait_s", "goal",
    "max_changes", "sigma_i_max", "sigma_lms_conv", "g_i", "n_max", "u_limit", "y_limit",
    "loss_limit", "y_extreme", "e_win", "c_win", "e_prev", "prob_s", "prob_loss", "prob_ratio",
    "prob_ref", "prob_ulim", "prob_ylim"))}
#: Slots of the integer array ``ci``.
CI = {name: i for i, name in enumerate((
    "k", "skipped", "skipping", "stopped", "armed", "changes", "modes_added", "every", "logic",
    "use_convergence", "protect", "loss_count", "loss_ticks", "open_loop", "has_window",
    "probe_on", "code", "has_pred", "trace_n", "decide_on", "skip_gap", "win_n", "grow",
    "grow_windows", "prob_on", "prob_k_end", "prob_c", "prob_protect"))}

(F_DT, F_YMAX, F_UMAX, F_TMOD, F_SIPREV, F_FAIL, F_WAIT, F_REWAIT, F_GOAL, F_MAXCH, F_SIMAX,
 F_SLCONV, F_GI, F_NMAX, F_ULIM, F_YLIM, F_LOSS, F_YEXT, F_EWIN, F_CWIN, F_EPREV, F_PROBS,
 F_PROBLOSS, F_PROBRATIO, F_PROBREF, F_PROBULIM, F_PROBYLIM) = range(len(CF))
(I_K, I_SKIPPED, I_SKIPPING, I_STOPPED, I_ARMED, I_CHANGES, I_MODES, I_EVERY, I_LOGIC,
 I_USECONV, I_PROTECT, I_LOSSCNT, I_LOSSTICKS, I_OPEN, I_HASWIN, I_PROBE, I_CODE, I_HASPRED,
 I_TRACEN, I_DECIDE, I_SKIPGAP, I_WINN, I_GROW, I_GROWWIN, I_PROB, I_PROBKEND, I_PROBC,
 I_PROBPROT) = range(len(CI))


class AdaptiveState(NamedTuple):
    """The arrays of an :class:`~equivsys.controller.AdaptiveController` (its compiled state).

    Parameters
    ----------
    comp : CompensatorState
        The installed compensator's arrays.
    ident : LmsState
        The identifier's arrays.
    ident0 : LmsSnapshot
        The identifier's state to restart from.
    merit : MeritState
        The figures of merit.
    window : WindowState
        The batch-LS window (unused unless ``ci[has_window]``).
    conv : ConvState
        The convergence monitor.
    div : DivState
        The divergence monitor.
    cf : ndarray, shape (len(CF),)
        Float settings and state (:data:`CF`).
    ci : ndarray of int64, shape (len(CI),)
        Integer settings, counters and flags (:data:`CI`).
    last_pred : ndarray, shape (r,)
        The identifier's last prediction (valid when ``ci[has_pred]``).
    probe_u : ndarray, shape (m,)
        The probe input of this sample (added when ``ci[probe_on]``).
    trace_t : ndarray, shape (cap,)
        Decision-tick times not yet drained into the controller's trace.
    trace_s : ndarray, shape (cap, 3)
        sigma_c, sigma_I, sigma_LMS of those ticks.
    trace_th : ndarray, shape (cap, width)
        Identifier parameters of those ticks.
    ym : ndarray, shape (r,)
        Scratch: the compensator's prediction.
    e : ndarray, shape (r,)
        Scratch: an error vector.
    th : ndarray, shape (width,)
        Scratch: the identifier parameters (physical units).
    vals : ndarray, shape (3,)
        Scratch: the figures of merit.

    Examples
    --------
    >>> from equivsys.scenarios import build_controller, load_scenario
    >>> st = build_controller(load_scenario("helicopter-failure")).compiled_state
    >>> type(st).__name__, st.comp.xh.shape
    ('AdaptiveState', (2,))
    """

    comp: CompensatorState
    ident: LmsState
    ident0: LmsSnapshot
    merit: MeritState
    window: WindowState
    conv: ConvState
    div: DivState
    cf: np.ndarray
    ci: np.ndarray
    last_pred: np.ndarray
    probe_u: np.ndarray
    trace_t: np.ndarray
    trace_s: np.ndarray
    trace_th: np.ndarray
    ym: np.ndarray
    e: np.ndarray
    th: np.ndarray
    vals: np.ndarray




# the scratch a compiled loop allocates itself (so that the compiler knows it aliases nothing)
scratch_fields(AdaptiveState, {"comp": {"innov": "fresh", "xnew": "fresh"},
                               "ident": {"w": "fresh", "yp": "fresh", "err": "fresh",
                                         "out": "fresh"},
                               "ym": "fresh", "e": "fresh", "th": "fresh", "vals": "fresh"})
@formula
def _finite(v):
    ok = True
    for i in range(v.shape[0]):
        if not np.isfinite(v[i]):
            ok = False
    return ok


@formula
def _finite_both(a, b):
    ok = True
    for i in range(a.shape[0]):
        if not np.isfinite(a[i]):
            ok = False
    for i in range(b.shape[0]):
        if not np.isfinite(b[i]):
            ok = False
    return ok


@formula
def _theta(ai, beta, ratio, th):
    """The identifier's parameters in physical units: ``[alpha, beta.ravel()]``; True when all
    are finite (the ``alpha`` and ``beta`` properties of the filter; ``ratio`` as in
    :class:`~equivsys.identify.lms.LmsState`)."""
    p = ai.shape[0]
    m = beta.shape[2]
    ra = ratio[0]
    ok = True
    for f in range(p):
        v = ai[f] * ra
        th[f] = v
        if not np.isfinite(v):
            ok = False
    q = p
    for i in range(beta.shape[0]):
        for l in range(beta.shape[1]):
            for j in range(m):
                v = beta[i, l, j] * ratio[1 + l * m + j]
                th[q] = v
                if not np.isfinite(v):
                    ok = False
                q += 1
    return ok


@formula
def _theta_finite(ai, beta, ratio):
    """Whether every parameter of :func:`_theta` is finite (the same products, without
    storing them; the lags innermost, the long loop)."""
    m = beta.shape[2]
    ra = ratio[0]
    ok = True
    for f in range(ai.shape[0]):
        ok = ok & np.isfinite(ai[f] * ra)
    for l in range(beta.shape[1]):
        for j in range(m):
            rb = ratio[1 + l * m + j]
            for i in range(beta.shape[0]):
                ok = ok & np.isfinite(beta[i, l, j] * rb)
    return ok


@formula
def _restart_identifier(ai, beta, XS, US, cnt, ident0):
    """The identifier back to its snapshot (:meth:`~equivsys.identify.LMS.restore`)."""
    ai0, beta0, XS0, US0, cnt0 = ident0
    for f in range(ai.shape[0]):
        ai[f] = ai0[f]
    for i in range(beta.shape[0]):
        for l in range(beta.shape[1]):
            for j in range(beta.shape[2]):
                beta[i, l, j] = beta0[i, l, j]
    for i in range(XS.shape[0]):
        for l in range(XS.shape[1]):
            XS[i, l] = XS0[i, l]
    for i in range(US.shape[0]):
        for j in range(US.shape[1]):
            US[i, j] = US0[i, j]
    cnt[0] = cnt0[0]
    cnt[1] = cnt0[1]


@formula
def adaptive_core(st, y, y_com, u):
    """The sample up to the protective-rule check (module docstring).

    Parameters
    ----------
    st : AdaptiveState
        The controller's compiled state (advanced in place).
    y : ndarray, shape (r,)
        Measurement ``y(k)``.
    y_com : ndarray, shape (r,)
        Command ``y_com(k)``.
    u : ndarray, shape (m,)
        Output: the control ``u(k)``.

    Returns
    -------
    int
        Status bits.
    """
    (comp, ident, ident0, merit, window, conv, div, cf, ci, last_pred, probe_u, trace_t,
     trace_s, trace_th, ym, e, th, vals) = st
    Phi, Gamma, H, K, C, F, xh, innov, xnew = comp
    (ai, beta, XS, US, af, mua, mub, ysr, yst, us, w, yp, err, out, cnt, opt, ratio, par,
     keep) = ident
    ms_s, ms_c, ms_buf, ms_cfg, ms_yamp = merit
    WY, WU, wcnt = window
    m = u.shape[0]
    r = y.shape[0]
    status = 0
    if ci[I_STOPPED] != 0:  # control has ended (loss of control): zero control from here on
        for j in range(m):
            u[j] = 0.0
        status = STOPPED
    else:
        mat_vec(H, xh, ym)
        comp_control(F, C, xh, y_com, u)
        if ci[I_PROBE] != 0:
            for j in range(m):
                u[j] = u[j] + probe_u[j]
        fin = _within(y, cf[F_YEXT])  # finite and not extreme
        if fin:
            for l in range(r):
                a = abs(y[l])
                if a > cf[F_YMAX]:
                    cf[F_YMAX] = a
            for j in range(m):
                a = abs(u[j])
                if a > cf[F_UMAX]:
                    cf[F_UMAX] = a
            fin_u = _finite(u)
            if fin_u:
                _clip_magnitude(u, cf[F_ULIM])
            if not fin_u:
                # the estimator has overflowed (the loop diverged): control ends here
                ci[I_STOPPED] = 1
                for j in range(m):
                    u[j] = 0.0
                status = LOSS | BAD_U
            else:
                comp_advance_from(Phi, Gamma, K, xh, ym, y, u, innov, xnew)
                # the filter's run-time options (regressor form, warm start/guard, normalized
                # step); its divergence check is off here: the controller's own rule below
                # restarts the identifier when a weight stops being finite
                n_up = lms_sample(y, u, af, ai, beta, XS, US, mua, mub, ysr, yst, us,
                                  opt[0] != 0, opt[1], opt[2] != 0, par[0], False, 0.0, ratio,
                                  False, cnt[0], w, yp, err, out, keep)
                cnt[1] += n_up
                cnt[0] += 1
                have_pred = True
                ok = _theta_finite(ai, beta, ratio)
                if not ok:
                    # never keep a non-finite parameter: restart the filter at once
                    _restart_identifier(ai, beta, XS, US, cnt, ident0)
                    merit_reset(ms_s, ms_c, ms_buf, 0, 1)
                    status = REINIT
                    have_pred = False
                ci[I_HASPRED] = 1 if have_pred else 0
                if have_pred:
                    for l in range(r):
                        last_pred[l] = out[l]
                if ci[I_HASWIN] != 0:
                    window_append(WY, WU, wcnt, y, u)
                wwin = ms_cfg[0]
                for l in range(r):
                    e[l] = y_com[l] - y[l]
                rms_add(ms_s, ms_c, ms_buf, wwin, 2, e)
                rms_add(ms_s, ms_c, ms_buf, wwin, 3, y_com)
                if have_pred:
                    for l in range(r):
                        e[l] = y[l] - out[l]
                    rms_add(ms_s, ms_c, ms_buf, wwin, 0, e)
                for l in range(r):
                    e[l] = y[l] - ym[l]
                rms_add(ms_s, ms_c, ms_buf, wwin, 1, e)
                for l in range(r):
                    d = y_com[l] - y[l]
                    cf[F_EWIN] += d * d
                    cf[F_CWIN] += y_com[l] * y_com[l]
                ci[I_WINN] += 1
                if ci[I_SKIPPING] != 0:
                    ci[I_SKIPGAP] += 1
                    if ci[I_SKIPGAP] >= ci[I_EVERY]:  # the episode has ended
                        ci[I_SKIPPING] = 0
                        status |= SKIP_END
        else:
            fin_b = _finite_both(ym, u)
            if not fin_b:
                # the estimator has overflowed with the plant (the loop diverged): control ends
                ci[I_STOPPED] = 1
                for j in range(m):
                    u[j] = 0.0
                status = LOSS
            else:
                # innovation zero: the estimator runs on its prediction
                _clip_magnitude(u, cf[F_ULIM])
                comp_advance_from(Phi, Gamma, K, xh, ym, ym, u, innov, xnew)
                ci[I_SKIPPED] += 1
                if ci[I_SKIPPING] == 0:
                    status = SKIP_EVENT
                ci[I_SKIPPING] = 1
                ci[I_SKIPGAP] = 0
        if status & (LOSS | BAD_U) == 0:
            status |= _loss_check(cf, ci, y, u)
            if status & LOSS_PROTECT == 0 and ci[I_PROTECT] != 0:
                status |= _protect_check(cf, ci, y, u)
    return status


@formula
def _within(v, bound):
    """Whether every entry of ``v`` is finite and at most ``bound`` in magnitude."""
    ok = True
    for i in range(v.shape[0]):
        if not (abs(v[i]) <= bound):
            ok = False
    return ok


@formula
def _clip_magnitude(u, bound):
    """``u`` limited to ``[-bound, bound]`` entry by entry (the control limit ``u_limit``)."""
    for j in range(u.shape[0]):
        if u[j] > bound:
            u[j] = bound
        elif u[j] < -bound:
            u[j] = -bound


@formula
def _loss_check(cf, ci, y, u):
    """Loss of control from the measurements (always on): ``|y| >= loss_limit`` for
    ``loss_ticks`` samples in a row ends control."""
    m = u.shape[0]
    fin = _finite(y)
    ymax = 0.0
    if fin:
        for l in range(y.shape[0]):
            a = abs(y[l])
            if a > ymax:
                ymax = a
    if fin and ymax >= cf[F_LOSS]:
        ci[I_LOSSCNT] += 1
    else:
        ci[I_LOSSCNT] = 0
    status = 0
    ticks = ci[I_LOSSTICKS]
    if ticks < 1:
        ticks = 1
    if ci[I_LOSSCNT] >= ticks:
        ci[I_STOPPED] = 1
        for j in range(m):
            u[j] = 0.0
        status = LOSS_PROTECT
    return status


@formula
def _protect_check(cf, ci, y, u):
    """Protective rules 1-2 of section V-E.3 up to their action (the action is Python's)."""
    m = u.shape[0]
    fin = _finite(y)
    ymax = np.inf
    if fin:
        ymax = 0.0
        for l in range(y.shape[0]):
            a = abs(y[l])
            if a > ymax:
                ymax = a
    status = 0
    if ci[I_OPEN] != 0:
        for j in range(m):
            u[j] = 0.0
    elif fin:
        umax = 0.0
        for j in range(m):
            a = abs(u[j])
            if a > umax:
                umax = a
        if not (umax < cf[F_ULIM] and ymax <= cf[F_YLIM]):
            status = PENDING | HOLD
    return status


@formula
def _growth_check(cf, ci):
    """End of a decision window: the tracking error's growth. Control is lost when the
    window's RMS(y_com - y) exceeds twice the previous window's, and the RMS of the command
    itself, for ``grow_windows`` windows in a row (0: never)."""
    status = 0
    n = ci[I_WINN]
    if n > 0:
        e_now = cf[F_EWIN] / n
        c_now = cf[F_CWIN] / n
        if ci[I_GROWWIN] > 0 and e_now > 4.0 * cf[F_EPREV] and e_now > c_now:
            ci[I_GROW] += 1
        else:
            ci[I_GROW] = 0
        cf[F_EPREV] = e_now
        cf[F_EWIN] = 0.0
        cf[F_CWIN] = 0.0
        ci[I_WINN] = 0
        if ci[I_GROWWIN] > 0 and ci[I_GROW] >= ci[I_GROWWIN]:
            ci[I_STOPPED] = 1
            status = LOSS_GROWTH
    return status


@formula
def _probation_check(cf, ci, ms_s, ms_c, w):
    """A decision instant of a probation (:mod:`equivsys.controller.probation`): RMS(y_com - y)
    over the last decision interval against ``prob_ratio`` times its value before the install
    (:data:`FALLBACK` above it); at the probation's end, the limits in force before it return.
    """
    status = 0
    if w > 0:  # a sliding window: its own RMS
        loss = rms_of(ms_s[MERIT_C], ms_c[MERIT_C], w)
    else:
        s = ms_s[MERIT_C]
        c = ms_c[MERIT_C]
        if c < ci[I_PROBC]:  # the sums restarted (failure flag)
            cf[F_PROBS] = 0.0
            ci[I_PROBC] = 0
        dc = c - ci[I_PROBC]
        loss = 0.0
        if dc > 0:
            d = s - cf[F_PROBS]
            if d < 0.0:
                d = 0.0
            loss = math.sqrt(d / dc)
        cf[F_PROBS] = s
        ci[I_PROBC] = c
    cf[F_PROBLOSS] = loss
    if loss > cf[F_PROBRATIO] * cf[F_PROBREF]:
        status = FALLBACK
    elif ci[I_K] >= ci[I_PROBKEND]:
        ci[I_PROB] = 0
        cf[F_YLIM] = cf[F_PROBYLIM]
        cf[F_ULIM] = cf[F_PROBULIM]
        ci[I_PROTECT] = ci[I_PROBPROT]
    return status


@formula
def adaptive_tail(st):
    """The failure flag and the decision instant of the sample (module docstring), then
    ``k += 1``.

    Parameters
    ----------
    st : AdaptiveState
        The controller's compiled state (advanced in place).

    Returns
    -------
    int
        Status bits.
    """
    (comp, ident, ident0, merit, window, conv, div, cf, ci, last_pred, probe_u, trace_t,
     trace_s, trace_th, ym, e, th, vals) = st
    ms_s, ms_c, ms_buf, ms_cfg, ms_yamp = merit
    status = 0
    t = ci[I_K] * cf[F_DT]
    if cf[F_FAIL] >= 0 and ci[I_ARMED] == 0 and t >= cf[F_FAIL]:
        ci[I_ARMED] = 1
        cf[F_TMOD] = t
        merit_reset(ms_s, ms_c, ms_buf, 0, 4)
        status = FLAGGED
    if ci[I_K] % ci[I_EVERY] == 0:
        status |= _growth_check(cf, ci)
        if ci[I_LOGIC] >= 0 and status & LOSS_GROWTH == 0:
            status |= _decision_instant(st, t)
            if ci[I_PROB] != 0:
                status |= _probation_check(cf, ci, ms_s, ms_c, ms_cfg[0])
    ci[I_K] += 1
    return status


@outlined
def _decision_instant(st, t):
    """The bookkeeping of a decision instant and the decision code (figures V-3/V-4)."""
    (comp, ident, ident0, merit, window, conv, div, cf, ci, last_pred, probe_u, trace_t,
     trace_s, trace_th, ym, e, th, vals) = st
    (ai, beta, XS, US, af, mua, mub, ysr, yst, us, w, yp, err, out, cnt, opt, ratio, par,
     keep) = ident
    ms_s, ms_c, ms_buf, ms_cfg, ms_yamp = merit
    cbuf, cci, ccf = conv
    di, df = div
    sigma_values(ms_s, ms_c, ms_cfg[0], ms_cfg[1], ms_yamp[0], vals)
    ys = ysr[0]
    for l in range(ysr.shape[0]):
        if ysr[l] > ys:
            ys = ysr[l]
    _theta(ai, beta, ratio, th)
    conv_push(cbuf, cci, th)
    sln = vals[0] / ys
    diverging = div_update(di, df, sln, th)
    n = ci[I_TRACEN]
    status = 0
    if n < trace_t.shape[0]:  # (never past the buffer, even if Python did not drain it)
        trace_t[n] = t
        trace_s[n, 0] = vals[2]
        trace_s[n, 1] = vals[1]
        trace_s[n, 2] = vals[0]
        for q in range(th.shape[0]):
            trace_th[n, q] = th[q]
        ci[I_TRACEN] = n + 1
    if n + 1 >= trace_t.shape[0]:
        status = TRACE_FULL
    rate = conv_rate(cbuf, cci, ccf)
    converged = rate < ccf[0]
    code = decision_code(ci[I_LOGIC], t, cf[F_TMOD], vals[2], vals[1], cf[F_SIPREV],
                         sln, converged, diverging, ci[I_MODES], ci[I_CHANGES],
                         ci[I_ARMED] != 0, cf[F_WAIT], cf[F_REWAIT], cf[F_GOAL], cf[F_MAXCH],
                         cf[F_SIMAX], cf[F_SLCONV], ci[I_USECONV] != 0, cf[F_GI], cf[F_NMAX])
    ci[I_CODE] = code
    if not (code == 0 or code == 1 or code == 3 or code == 4 or code == 5 or code == 7 or
            code == 11 or code == 12):
        status |= DECIDE
    return status


@formula
def adaptive_step(st, y, y_com, u):
    """One sample: :func:`adaptive_core`, then :func:`adaptive_tail` unless a protective rule
    is pending (its action comes first).

    Parameters
    ----------
    st : AdaptiveState
        The controller's compiled state (advanced in place).
    y : ndarray, shape (r,)
        Measurement ``y(k)``.
    y_com : ndarray, shape (r,)
        Command ``y_com(k)``.
    u : ndarray, shape (m,)
        Output: the control ``u(k)``.

    Returns
    -------
    int
        Status bits (0: nothing for Python to do).
    """
    ci = st.ci
    status = BAD_COMMAND  # a non-finite command: nothing changes
    ok = _finite(y_com)
    if ok:
        status = adaptive_core(st, y, y_com, u)
        if status & PENDING == 0:
            if status & (STOPPED | LOSS) != 0:
                ci[I_K] += 1
            else:
                status |= adaptive_tail(st)
    return status


# -- the protocol (the simulator's compiled loop) ----------------------------------------------
def _p_predict(state, y_model):
    Phi, Gamma, H, K, C, F, xh, innov, xnew = state.comp
    mat_vec(H, xh, y_model)


def _p_control(state, y, y_com, u):
    status = adaptive_step(state, y, y_com, u)
    return status


def _p_applied(state, y, u_applied):
    pass


def _p_prediction(state, out):
    ci = state.ci
    last_pred = state.last_pred
    ok = ci[I_HASPRED] != 0
    if ok:
        for l in range(out.shape[0]):
            out[l] = last_pred[l]
    return ok


protocol.implement(AdaptiveState, predict=_p_predict, control=_p_control, applied=_p_applied,
                   prediction=_p_prediction)


# -- the compiled entry, generated from the formulas above ----------------------------------------
def _entry_template(h, y, y_com, u, tail_only):
    if tail_only:
        status = adaptive_tail(h_state)  # noqa: F821 - bound at generation
    else:
        status = adaptive_step(h_state, y, y_com, u)  # noqa: F821 - bound at generation
    return status


#: Bump when the generated code changes (part of the generated module's name).
VERSION = 3
_KERNELS: dict = {}


def kernels(state: AdaptiveState) -> types.ModuleType:
    """The compiled functions for ``state``'s array types, generated from this module's
    formulas (:mod:`equivsys._codegen`; one module per type signature, cached on disk).

    One compiled function holds the whole sample (its size is what compiling costs):
    ``entry(holder, y, y_com, u, tail_only)`` runs :func:`adaptive_step` on the state held by a
    :class:`~equivsys.controller.holder.StateHolder` or, with ``tail_only``, the
    :func:`adaptive_tail` of a sample whose protective action Python has just carried out;
    ``make_holder(state)`` builds the holder (compiled and cached with it).

    Parameters
    ----------
    state : AdaptiveState
        A compiled state (its arrays' dimensions select the kernels; sizes are run-time).

    Returns
    -------
    module
        With ``entry`` and ``make_holder``.
    """
    key = signature(state)
    mod = _KERNELS.get(key)
    if mod is not None:
        return mod
    vec = {name: ArrayRef(name, (None,)) for name in ("y", "y_com", "u")}
    parts = ['"""Generated by equivsys.controller.step (the adaptive controller\'s compiled step, '
             f'v{VERSION})."""', "import math", "", "import numba as nb", "import numpy as np",
             "", "from equivsys.controller.holder import StateHolder", "", ""]
    deco = "@nb.njit(cache=True, nogil=True)"
    parts.append(generate(_entry_template, {"h": ArrayRef("h"),
                                            "h_state": state_binding(state, "h.state"),
                                            "tail_only": Expr("tail_only"), **vec},
                          name="entry", decorator=deco))
    parts.append(f"{deco}\ndef make_holder(st):\n    return StateHolder(st)\n")
    mod = load_module(f"adaptive_step_v{VERSION}", "\n\n".join(parts))
    _KERNELS[key] = mod
    return mod
