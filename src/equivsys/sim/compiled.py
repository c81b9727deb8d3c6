"""Compiled sampled-data loop between supervisor decisions (issue 8 item 3; spec 03 section 5.2).

One numba kernel, :func:`loop_chunk`, advances plant, sensor, compensator, identifier, batch-LS
window and figures of merit over a run of samples with explicit loops. It calls the same
per-sample primitives as the Python objects (:mod:`equivsys.design._arith`,
:mod:`equivsys.sim._arith`, the identifier's generic step kernel, which the size-specialized
kernels equal bit for bit) in the same order, so a run through :func:`advance` is bit-identical
to the per-sample loop of :meth:`equivsys.sim.loop.Simulation.run` with ``compiled=False``.

The kernel never decides anything. The driver, :func:`advance`, gives every sample that needs
Python to the per-sample path: supervisor decision instants (``k % decision_interval == 0``),
the sample at which a given failure is flagged, plant faults, active sensor faults, and any
sample the kernel refuses (a non-finite measurement). A restarted identifier (non-finite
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

from equivsys.design._arith import comp_control, comp_update, mat_vec
from equivsys.identify._kernels import lms_step_generic
from equivsys.sim._arith import rk2_step, sensor_error, zoh_step

__all__ = ["advance", "supported"]

#: Samples per kernel call at most (bounds the pre-drawn noise blocks).
CHUNK = 8192

DONE, NONFINITE, REINIT = 0, 1, 2


@nb.njit(cache=True, nogil=True, inline="always")
def _sq(e, r):
    sq = 0.0
    for l in range(r):
        sq += e[l] * e[l]
    return sq


@nb.njit(cache=True, nogil=True, inline="always")
def _acc(s, c, sq, mbuf, mwin, row):
    """One RunningRMS.add on local scalars: returns the new (sum, count)."""
    if mwin > 0:
        i = c % mwin
        s += sq - mbuf[row, i]
        mbuf[row, i] = sq
    else:
        s += sq
    return s, c + 1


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
def _saturate(u, lo, hi, has_lo, has_hi, out):
    for j in range(u.shape[0]):
        v = u[j]
        if has_lo and not (v != v) and not (lo[j] != lo[j]):
            if v < lo[j]:
                v = lo[j]
        if has_hi and not (v != v) and not (hi[j] != hi[j]):
            if v > hi[j]:
                v = hi[j]
        out[j] = v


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
               L_t, L_y, L_yp, L_u, L_ym, L_yl, L_ml, L_mi, L_mc):
    """Advance samples ``k0 .. k1 - 1``; returns ``(k, status)`` (module docstring).

    ``adaptive``: the :meth:`AdaptiveController.step` sequence (control, estimator,
    identifier, window, merit); else the fixed-compensator sequence of the simulator
    (control + excitation, saturate, estimator on the applied input, merit).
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
    out = np.empty(2 * r)
    nw = p + nbeta * r * m
    cap = WY.shape[0]
    MS = np.empty((k1 - k0, 4))
    MC = np.empty((k1 - k0, 4), dtype=np.int64)
    s0, s1, s2, s3 = msum[0], msum[1], msum[2], msum[3]
    c0, c1, c2, c3 = mcnt[0], mcnt[1], mcnt[2], mcnt[3]
    kret = k1
    status = DONE
    for k in range(k0, k1):
        i = k - k0
        kp = kp0 + i
        t = kp * dtp
        mat_vec(Hp, x, yp)
        if has_sensor:
            sensor_error(bias, amp, omega, t, err)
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
        ycom = Ycom[k]
        mat_vec(Hc, xh, ym)
        comp_control(F, C, xh, ycom, uc)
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
            comp_update(Phi, Gam, Hc, K, xh, y, uc, innov, xnew)
            for q in range(nc):
                xh[q] = xnew[q]
            if nf >= 0:
                ups = lms_step_generic(nf, p, nbeta, m, r, ibuf, y, uc, out, icnt[0], oe, guard)
                icnt[1] += ups
                icnt[0] += 1
                bad = False
                for q in range(p):
                    if not np.isfinite(ibuf[q] * ra):
                        bad = True
                for q in range(p, nw):
                    idx = (q - p) % (r * m)
                    if not np.isfinite(ibuf[q] * rb[idx // m, idx % m]):
                        bad = True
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
            for l in range(r):
                e[l] = ycom[l] - y[l]
            s2, c2 = _acc(s2, c2, _sq(e, r), mbuf, mwin, 2)
            s3, c3 = _acc(s3, c3, _sq(ycom, r), mbuf, mwin, 3)
            if have_pred:
                for l in range(r):
                    e[l] = y[l] - out[l]
                s0, c0 = _acc(s0, c0, _sq(e, r), mbuf, mwin, 0)
            for l in range(r):
                e[l] = y[l] - ym[l]
            s1, c1 = _acc(s1, c1, _sq(e, r), mbuf, mwin, 1)
            if has_exc:
                for j in range(m):
                    uc[j] = uc[j] + Exc[k, j]
            _saturate(uc, lo, hi, has_lo, has_hi, ua)
        else:
            if has_exc:
                for j in range(m):
                    uc[j] = uc[j] + Exc[k, j]
            _saturate(uc, lo, hi, has_lo, has_hi, ua)
            comp_update(Phi, Gam, Hc, K, xh, y, ua, innov, xnew)
            for q in range(nc):
                xh[q] = xnew[q]
            for l in range(r):
                e[l] = ycom[l] - y[l]
            s2, c2 = _acc(s2, c2, _sq(e, r), mbuf, mwin, 2)
            s3, c3 = _acc(s3, c3, _sq(ycom, r), mbuf, mwin, 3)
            for l in range(r):
                e[l] = y[l] - ym[l]
            s1, c1 = _acc(s1, c1, _sq(e, r), mbuf, mwin, 1)
        # plant: hold the applied input over the sample (saturation is idempotent)
        _saturate(ua, lo, hi, has_lo, has_hi, drive)
        if has_pn:
            for j in range(m):
                drive[j] = drive[j] + pnoise[j] * Zp[i, j]
        if rk2:
            rk2_step(P1, P2, x, drive, h, nsub, xp)
        else:
            zoh_step(P1, P2, x, drive, xp)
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
        sc = _val(MS[i, 2], MC[i, 2], mwin)
        if norm == 0:
            div = y_amp
        elif norm == 1:
            div = 2.0 * y_amp
        elif norm == 2:
            div = _val(MS[i, 3], MC[i, 3], mwin)
            if div == 0.0:
                div = 1.0
        else:
            div = 1.0
        L_ml[k] = _val(MS[i, 0], MC[i, 0], mwin)
        L_mi[k] = _val(MS[i, 1], MC[i, 1], mwin)
        L_mc[k] = sc / div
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
        if cfg.logic != "none" and ctl.k % ctl._every == 0:
            return True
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
        if cfg.logic != "none":
            e = ctl._every
            end = min(end, k + (e - ctl.k % e) % e)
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
            rec.merit["sigma_lms"], rec.merit["sigma_i"], rec.merit["sigma_c"])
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
            if status == REINIT:
                ctl.events.append({"t": (ctl.k - 1) * ctl.dt, "k": ctl.k - 1,
                                   "kind": "reinit-identifier",
                                   "rule": "non-finite identifier parameters"})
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
