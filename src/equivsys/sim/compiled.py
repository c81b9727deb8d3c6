"""The compiled sampled-data loop (Appendix I): plant, sensor and controller in one kernel.

:func:`loop_chunk` runs the samples of :meth:`equivsys.sim.loop.Simulation._sample` -- read the
sensor, let the controller compute ``u(k)``, add the excitation, saturate, hold the input over
the sample, record -- for a run of samples, in compiled code. The plant and the sensor are
advanced by their own formulas (:mod:`equivsys.sim.plants`, :mod:`equivsys.sim.sensors`); the
controller by its own compiled step, through :mod:`equivsys.protocol` (numba inlines the
implementation the controller registered for its ``compiled_state``). The simulator contains
no controller arithmetic.

The kernel returns when the controller's step reports anything for Python to do (an event, a
decision, a pending protective action -- then before the input is applied), when a measurement
is not finite and the controller does not accept that, or at the chunk's end. :func:`advance`
drives it between the samples that need Python: a plant fault, a sensor fault, and whatever
the kernel hands back.

For a fixed compensator (whose step is the Compensator's), an exact-ZOH plant and small sizes,
the kernel is *generated* from :func:`loop_chunk`'s own source by :mod:`equivsys._codegen`:
the same statements with the sizes known, loops unrolled and the state in local scalars. The
generic and the generated kernels are therefore the same computation, bit for bit.

Random draws: the process and sensor noise of a chunk are drawn in advance from the plant's and
the sensor's generators with the same shapes per sample, which numpy's ``Generator`` produces
identically whether drawn one sample at a time or as a block; when the kernel stops early the
generators are rewound and advanced by exactly the samples consumed.
"""

from __future__ import annotations

import threading
from collections.abc import Callable
from typing import Any, NamedTuple

import numpy as np

from equivsys import protocol
from equivsys._codegen import (
    ArrayRef,
    Binding,
    Const,
    Elem,
    Expr,
    Scalars,
    formula,
    generate,
    load_module,
    scratch_spec,
    signature,
    state_binding,
)
from equivsys.sim.plants import plant_advance, plant_output, plant_saturate
from equivsys.sim.sensors import sensor_read
from equivsys.supervise.merit import rms_add, rms_of, sigma_c_of

__all__ = ["advance", "supported", "loop_chunk", "CHUNK", "NONFINITE", "HOLD"]

#: Samples per kernel call at most (bounds the pre-drawn noise blocks).
CHUNK = 16384
#: Status of a kernel that stopped before a non-finite measurement.
NONFINITE = -1
#: The status bit of a sample that Python completes (the protocol's HOLD).
HOLD = protocol.HOLD

#: Matrix entries (plant + compensator) above which the generic kernel is used.
MAX_ENTRIES = 400
#: Bump when the generated code changes (part of the generated modules' names).
VERSION = 3


class LoopScratch(NamedTuple):
    """Scratch vectors of one sample of the loop.

    Parameters
    ----------
    y, yp, ym, yl, e, yc : ndarray, shape (r,)
        Measurement, plant output, model prediction, identifier prediction, an error, the
        command.
    uc, ua, drive, z0 : ndarray, shape (m,)
        Control, applied input, the plant's drive, zero noise.

    Examples
    --------
    >>> LoopScratch.make(1, 2).uc.shape
    (2,)
    """

    y: np.ndarray
    yp: np.ndarray
    ym: np.ndarray
    yl: np.ndarray
    e: np.ndarray
    yc: np.ndarray
    uc: np.ndarray
    ua: np.ndarray
    drive: np.ndarray
    z0: np.ndarray

    @classmethod
    def make(cls, r: int, m: int) -> LoopScratch:
        """New scratch for ``r`` outputs and ``m`` inputs.

        Parameters
        ----------
        r : int
            Outputs.
        m : int
            Inputs.

        Returns
        -------
        LoopScratch
            Zeroed vectors.
        """
        return cls(*(np.zeros(r) for _ in range(6)), *(np.zeros(m) for _ in range(4)))


@formula
def loop_chunk(k0, k1, kp0, dtp, ps, ss, has_sensor, has_sn, Zs, has_pn, Zp, cs,
               nonfinite_ok, own_merit, ms, Ycom, Exc, has_exc, sc, L_t, L_y, L_yp, L_u,
               L_ym, L_yl, L_ml, L_mi, L_mc, MS, MC):
    """Samples ``k0`` to ``k1 - 1`` of the loop (module docstring; the source of the generated
    kernels).

    Parameters
    ----------
    k0, k1 : int
        First sample, end (exclusive), record indices.
    kp0 : int
        The plant's sample index at ``k0``.
    dtp : float
        Sample period, s.
    ps : PlantState
        The plant.
    ss : SensorState
        The sensor (unused without ``has_sensor``).
    has_sensor, has_sn : bool
        Whether there is a sensor, and whether it adds noise.
    Zs : ndarray, shape (n, r)
        Pre-drawn sensor noise.
    has_pn : bool
        Whether the plant adds process noise.
    Zp : ndarray, shape (n, m)
        Pre-drawn process noise.
    cs : NamedTuple
        The controller's compiled state (:mod:`equivsys.protocol`).
    nonfinite_ok : bool
        The controller accepts non-finite measurements.
    own_merit : bool
        Update ``ms`` here (else the controller does).
    ms : MeritState
        The figures of merit recorded.
    Ycom : ndarray, shape (N, r)
        Commands.
    Exc : ndarray, shape (N, m)
        Excitation added to the control (used with ``has_exc``).
    has_exc : bool
        Whether there is one.
    sc : LoopScratch
        Scratch (its ``y``, ``yc``, ``uc`` hold the last sample's values on return).
    L_t, L_y, L_yp, L_u, L_ym, L_yl, L_ml, L_mi, L_mc : ndarray
        The record (see :class:`~equivsys.sim.loop.Record`).
    MS, MC : ndarray, shape (CHUNK, 4)
        Scratch: the running sums after each sample.

    Returns
    -------
    tuple of int
        The first sample not completed and the status (0, :data:`NONFINITE`, or the
        controller's bits; with :data:`HOLD` the sample was read but not completed).
    """
    r = L_y.shape[1]
    m = L_u.shape[1]
    y, yp, ym, yl, e, yc, uc, ua, drive, z0 = sc
    ms_s, ms_c, ms_buf, ms_cfg, ms_yamp = ms
    w = ms_cfg[0]
    kret = k1
    status = 0
    for k in range(k0, k1):
        i = k - k0
        t = (kp0 + i) * dtp
        plant_output(ps, yp)
        if has_sensor:
            sensor_read(ss, yp, t, has_sn, Zs[i], y)
        else:
            for q in range(r):
                y[q] = yp[q]
        fin = True
        for q in range(r):
            if not np.isfinite(y[q]):
                fin = False
        if not fin and not nonfinite_ok:
            kret = k
            status = NONFINITE
            break
        protocol.predict(cs, ym)
        for q in range(r):
            yc[q] = Ycom[k, q]
        st = protocol.control(cs, y, yc, uc)
        if st & HOLD != 0:
            L_t[k] = t
            for q in range(r):
                L_y[k, q] = y[q]
                L_yp[k, q] = yp[q]
                L_ym[k, q] = ym[q]
            kret = k
            status = st
            break
        if has_exc:
            for j in range(m):
                uc[j] = uc[j] + Exc[k, j]
        plant_saturate(ps, uc, ua)
        protocol.applied(cs, y, ua)
        have = protocol.prediction(cs, yl)
        if own_merit:
            for q in range(r):
                e[q] = yc[q] - y[q]
            rms_add(ms_s, ms_c, ms_buf, w, 2, e)
            rms_add(ms_s, ms_c, ms_buf, w, 3, yc)
            if have:
                for q in range(r):
                    e[q] = y[q] - yl[q]
                rms_add(ms_s, ms_c, ms_buf, w, 0, e)
            for q in range(r):
                e[q] = y[q] - ym[q]
            rms_add(ms_s, ms_c, ms_buf, w, 1, e)
        plant_advance(ps, ua, Zp, i, drive)  # (Zp is read only with process noise)
        L_t[k] = t
        for q in range(r):
            L_y[k, q] = y[q]
            L_yp[k, q] = yp[q]
            L_ym[k, q] = ym[q]
            if have:
                L_yl[k, q] = yl[q]
        for j in range(m):
            L_u[k, j] = ua[j]
        for q in range(4):
            MS[i, q] = ms_s[q]
            MC[i, q] = ms_c[q]
        if st != 0:
            kret = k + 1
            status = st
            break
    # the figures of merit after each sample, in a second pass that vectorizes (square roots
    # and divisions are correctly rounded either way: the values of MeritTracker.values())
    for i in range(kret - k0):
        k = k0 + i
        L_ml[k] = rms_of(MS[i, 0], MC[i, 0], w)
        L_mi[k] = rms_of(MS[i, 1], MC[i, 1], w)
        L_mc[k] = sigma_c_of(MS[i, 2], MC[i, 2], MS[i, 3], MC[i, 3], w, ms_cfg[1], ms_yamp[0])
    return kret, status


# ---------------------------------------------------------------------------------------------
# the size-specialized kernel of a fixed compensator
# ---------------------------------------------------------------------------------------------

_GEN_LOCK = threading.Lock()
_GEN: dict = {}


def kernel_for(ps: Any, ss: Any, cs: Any, ms: Any, sc: Any,
               specialize: bool = True) -> Callable[..., Any]:
    """The compiled loop for these states: generated from :func:`loop_chunk` with the
    controller's protocol functions inlined, size-specialized for a small fixed compensator.

    Parameters
    ----------
    ps, ss, cs, ms, sc : NamedTuple
        Plant, sensor, controller, merit and scratch compiled states.
    specialize : bool
        Allow the size-specialized kernel.

    Returns
    -------
    callable
        ``run`` with :func:`loop_chunk`'s signature.
    """
    from equivsys.design.compensator import CompensatorState

    n, m = ps.P2.shape
    r = ps.H.shape[0]
    small = False
    if specialize and type(cs) is CompensatorState and ps.flags[2] == 0:
        nc = cs.Phi.shape[0]
        small = (n * n + n * m + r * n + nc * nc + nc * m + 2 * r * nc + nc * r + m * r
                 <= MAX_ENTRIES)
    key = (small,) + ((n, cs.Phi.shape[0], m, r) if small else ()) + \
        signature(ps, ss, cs, ms, sc)
    with _GEN_LOCK:
        fn = _GEN.get(key)
    if fn is not None:
        return fn
    src = _source(ps, ss, cs, ms, sc, small)
    stem = (f"loop_fixed_{n}_{cs.Phi.shape[0]}_{m}_{r}" if small
            else f"loop_{type(cs).__name__.lower()}")
    fn = load_module(f"{stem}_v{VERSION}", src).run
    with _GEN_LOCK:
        _GEN[key] = fn
    return fn


def _source(ps, ss, cs, ms, sc, small: bool) -> str:
    """The generated loop's source (generic sizes, or every size known when ``small``)."""
    n, m = ps.P2.shape
    r = ps.H.shape[0]
    memo: dict = {}
    if small:
        ps_b = state_binding(ps, "ps", {
            "x": ("x", "state"), "P1": ("p", "load"), "P2": ("g", "load"), "H": ("hp", "load"),
            "lo": ("lo", "load"), "hi": ("hi", "load"), "noise": ("pn", "load"),
            "flags": Elem(lambda i: "0" if i == 2 else f"ps_flags[{i}]", (5,)),
            "scratch": ("psc", "scratch")}, memo)
        ss_b = state_binding(ss, "ss", {"bias": ("bi", "load"), "amplitude": ("am", "load"),
                                        "noise_std": ("sd", "load"), "err": ("er", "scratch")},
                             memo)
        cs_b = state_binding(cs, "cs", {
            "Phi": ("ph", "load"), "Gamma": ("ga", "load"), "H": ("hc", "load"),
            "K": ("kk", "load"), "C": ("cc", "load"), "F": ("ff", "load"), "xh": ("z", "state"),
            "innov": ("inn", "scratch"), "xnew": ("zn", "scratch")}, memo)
        ms_b = state_binding(ms, "ms", {"s": ("ms", "state"), "c": ("mc", "state")}, memo)
        sc_b = state_binding(sc, "sc", {
            **{name: (name + "_", "scratch") for name in ("y", "yp", "ym", "yl", "e", "yc",
                                                          "uc", "ua", "drive")},
            "z0": Scalars("z0_", (m,), const=np.zeros(m))}, memo)
    else:
        ps_b = state_binding(ps, "ps", {"scratch": "fresh"}, memo)
        ss_b = state_binding(ss, "ss", {"err": "fresh"}, memo)
        cs_b = state_binding(cs, "cs", scratch_spec(type(cs)), memo)
        ms_b = state_binding(ms, "ms", None, memo)
        sc_b = state_binding(sc, "sc", {name: "fresh" for name in ("yp", "ym", "yl", "e", "ua",
                                                                    "drive", "z0")}, memo)
    bind: dict[str, Binding] = {
        name: Expr(name) for name in ("k0", "k1", "kp0", "dtp", "has_sensor", "has_sn", "has_pn",
                                      "has_exc", "nonfinite_ok", "own_merit")}
    if small:
        bind.update({"nonfinite_ok": Const(False), "own_merit": Const(True)})
    rr, mm = (r, m) if small else (None, None)
    bind.update({"Zs": ArrayRef("Zs", (None, rr)), "Zp": ArrayRef("Zp", (None, mm)),
                 "Ycom": ArrayRef("Ycom", (None, rr)), "Exc": ArrayRef("Exc", (None, mm)),
                 "ps": ps_b, "ss": ss_b, "cs": cs_b, "ms": ms_b, "sc": sc_b})
    for name, width in (("L_y", r), ("L_yp", r), ("L_u", m), ("L_ym", r), ("L_yl", r)):
        bind[name] = ArrayRef(name, (None, width if small else None))
    for name in ("L_t", "L_ml", "L_mi", "L_mc"):
        bind[name] = ArrayRef(name, (None,))
    bind["MS"] = ArrayRef("MS", (None, 4))
    bind["MC"] = ArrayRef("MC", (None, 4))
    what = (f"fixed compensator n={n} nc={cs.Phi.shape[0]} m={m} r={r}" if small
            else f"{type(cs).__name__}, generic sizes")
    head = (f'"""Generated by equivsys.sim.compiled from loop_chunk ({what}, v{VERSION})."""\n'
            "import math\n\nimport numba as nb\nimport numpy as np\n\n\n")
    return head + generate(loop_chunk, bind, name="run")


# ---------------------------------------------------------------------------------------------
# Python driver
# ---------------------------------------------------------------------------------------------

def supported(sim: Any) -> bool:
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
    c = sim.controller
    if sim.identifiers or c is None or getattr(c, "compiled_state", None) is None:
        return False
    if protocol.implementation(type(c.compiled_state), "control") is None:
        return False
    plant, sensor = sim.plant, sim.sensor
    if sensor is not None:
        if sensor.has_stuck_fault():
            return False
        if sensor.has_noise and plant.rng is not None and sensor.rng is plant.rng:
            return False
    return getattr(c, "probe_finished", True)


def _chunk_end(sim, stop: int) -> int:
    """Exclusive end of the compiled run starting at ``sim.k``."""
    k = sim.k
    end = min(stop, k + CHUNK)
    plant = sim.plant
    end = min(end, k + (plant.next_fault_sample() - plant.k))
    if sim.sensor is not None and sim.sensor.faults:
        end = min(end, k + (sim.sensor.next_fault_sample(plant.k, plant.k + (end - k),
                                                         plant.dt) - plant.k))
    return max(end, k)


def _python_needed(sim) -> bool:
    plant = sim.plant
    if plant.next_fault_sample() == plant.k:
        return True
    return bool(sim.sensor is not None and sim.sensor.faults and
                sim.sensor.fault_active(plant.t))


def advance(sim: Any, stop: int) -> None:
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
    plant, sensor, rec, ctl = sim.plant, sim.sensor, sim.record, sim.controller
    r, m = plant.r, plant.m
    scratch, MSb, MCb = _buffers(r, m)
    exc = sim.excitation
    exc_arr = exc if exc is not None else np.zeros((1, m))
    own = sim.own_merit
    nonfinite_ok = bool(getattr(ctl, "accepts_nonfinite", False))
    z_s = np.zeros((1, r))
    while sim.k < stop:
        if _python_needed(sim):
            sim._sample()
            if getattr(ctl, "stopped", False):
                return
            continue
        k0 = sim.k
        k1 = _chunk_end(sim, stop)
        if k1 <= k0:  # pragma: no cover - defensive: never stall
            sim._sample()
            continue
        n = k1 - k0
        p_tok, Zp = plant.noise_block(n)
        s_tok, Zs = sensor.noise_block(n) if sensor is not None else (None, z_s)
        ps = plant.compiled_state
        ss = sensor.compiled_state if sensor is not None else _NO_SENSOR(r)
        cs = ctl.compiled_state
        ms = sim.merit.compiled_state
        args = (k0, k1, plant.k, plant.dt, ps, ss, sensor is not None,
                sensor is not None and sensor.has_noise, Zs, bool(ps.flags[4]), Zp, cs)
        tail = (ms, rec.y_com, exc_arr, exc is not None, scratch, rec.t, rec.y, rec.y_plant,
                rec.u, rec.y_model, rec.y_lms, rec.merit["sigma_lms"], rec.merit["sigma_i"],
                rec.merit["sigma_c"], MSb, MCb)
        kern = _kernel(ps, ss, cs, ms, scratch, own and not nonfinite_ok)
        kend, status = kern(*args, nonfinite_ok, own, *tail)
        hold = status != NONFINITE and status & HOLD != 0
        used = kend - k0
        plant.consumed(p_tok, used)
        if sensor is not None:
            used_s = used + 1 if hold else used
            last = rec.y[kend] if hold else (rec.y[kend - 1] if used else None)
            sensor.consumed(s_tok, used_s, last)
        plant.k += used
        sim.k = kend
        if status == NONFINITE:
            sim._sample()  # the per-sample path handles (or raises on) the bad measurement
        elif hold:
            sim._finish(kend, status, scratch)
        elif status != 0:
            ctl.after_step(status, scratch.y.copy(), scratch.yc.copy(), scratch.uc.copy())
            vals = sim.merit.values()
            for key in rec.merit:
                rec.merit[key][kend - 1] = vals[key]
        if getattr(ctl, "stopped", False):
            return


_BUFFERS: dict = {}
_LAST: list = [None]


def _buffers(r: int, m: int):
    """Scratch and merit buffers for ``r`` outputs and ``m`` inputs (reused across calls)."""
    key = (r, m, threading.get_ident())
    buf = _BUFFERS.get(key)
    if buf is None:
        buf = (LoopScratch.make(r, m), np.empty((CHUNK, 4)), np.empty((CHUNK, 4), np.int64))
        _BUFFERS[key] = buf
    return buf


def _kernel(ps, ss, cs, ms, sc, specialize: bool):
    """:func:`kernel_for`, remembered for the last states seen (the same objects between a
    controller's decisions: no signature walk per chunk)."""
    last = _LAST[0]
    if last is not None and last[0] is ps and last[1] is ss and last[2] is cs and \
            last[3] is ms and last[4] is sc and last[5] == specialize:
        return last[6]
    kern = kernel_for(ps, ss, cs, ms, sc, specialize=specialize)
    _LAST[0] = (ps, ss, cs, ms, sc, specialize, kern)
    return kern


_NO_SENSORS: dict = {}


def _NO_SENSOR(r: int):  # noqa: N802 - a cached constant
    st = _NO_SENSORS.get(r)
    if st is None:
        from equivsys.sim.sensors import SensorState

        st = SensorState(np.zeros(r), np.zeros(r), np.zeros(r), np.zeros(1), np.zeros(r))
        _NO_SENSORS[r] = st
    return st
