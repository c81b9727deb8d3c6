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

import numpy as np

from equivsys.sim import _loopgen
from equivsys.sim._loopkernel import (  # noqa: F401 - CHUNK is read here
    CHUNK,
    F_DT,
    I_ABOVE,
    I_GATE,
    I_KC0,
    I_NTICK,
    I_PEND,
    NONFINITE,
    REINIT,
    loop_chunk,
)

__all__ = ["advance", "supported"]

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
        exc_arr = exc if exc is not None else np.zeros((1, plant.m))
        sen = _sensor_args(sensor, plant.r)
        if ctl is None and not rk2 and _loopgen.specializable(plant.n, comp.n, plant.m,
                                                             plant.r):
            # fixed compensator: the size-specialized kernel (same statements, same order)
            kend, status = _loopgen.fixed_kernel(plant.n, comp.n, plant.m, plant.r)(
                k0, k1, x, xh, P1, P2, plant.H, comp._Phi, comp._Gamma, comp._H, comp._K,
                comp._C, comp._F, lo, hi, plant.u_min is not None, plant.u_max is not None,
                plant._noise, has_pn, Zp, sensor is not None, *sen, has_sn, Zs, plant.dt,
                plant.k, rec.y_com, exc_arr, exc is not None, msum, mcnt, mbuf, w,
                _NORMS[merit.normalization], merit.y_amp, *_loopgen.scratch(CHUNK),
                rec.t, rec.y, rec.y_plant, rec.u,
                rec.y_model, rec.merit["sigma_lms"], rec.merit["sigma_i"],
                rec.merit["sigma_c"])
        else:
            kend, status = loop_chunk(
                k0, k1, ctl is not None,
                x, P1, P2, plant.H, rk2, nsub, h, lo, hi, plant.u_min is not None,
                plant.u_max is not None, plant._noise, has_pn, Zp,
                sensor is not None, *sen, has_sn, Zs, plant.dt,
                plant.k, rec.y_com, exc_arr, exc is not None,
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
