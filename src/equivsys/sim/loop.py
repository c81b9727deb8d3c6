"""The sampled-data loop (Appendix I).

At each sample instant t_k, in this order:

1. read the sensor ``y(k)`` (plant output ``H x(t_k)`` plus sensor errors);
2. form the command ``y_com(k)``;
3. compute ``u(k)`` from the controller (``control(y_com)`` then, with the input actually
   applied, ``update(y, u)`` -- or ``step(y, y_com)`` for a controller that offers only
   that), or take the open-loop input; add any identification excitation;
4. run the identifier(s) in parallel with ``y(k)`` and the applied ``u(k)``;
5. update the figures of merit;
6. hold ``u(k)`` and advance the plant to ``t_(k+1)`` (faults take effect at sample
   boundaries).

The controller sees only measurements: any object with ``step(y, y_com) -> u`` plugs in
(the compensator of :mod:`equivsys.design`, or the adaptive controller).
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numpy.typing import ArrayLike

from equivsys.sim import compiled as _compiled
from equivsys.sim.plants import Plant
from equivsys.sim.sensors import Sensor
from equivsys.state import Reader, dump, plain, register, restore
from equivsys.supervise.merit import MeritTracker

__all__ = ["Record", "Simulation", "simulate"]


@dataclass
class Record:
    """Per-sample log of a closed-loop run.

    Attributes
    ----------
    t : ndarray, shape (N,)
        Sample times, s.
    y : ndarray, shape (N, r)
        Measured (sensor) outputs.
    y_plant : ndarray, shape (N, r)
        Plant outputs ``H x``.
    y_com : ndarray, shape (N, r)
        Commands.
    u : ndarray, shape (N, m)
        Inputs applied.
    y_model : ndarray, shape (N, r)
        The controller's prediction ``H xh(k)`` (NaN when it has none).
    y_lms : ndarray, shape (N, r)
        The first identifier's prediction (NaN without identifier).
    merit : dict of str to ndarray
        sigma_lms, sigma_i, sigma_c after each sample.
    events : list of dict
        Faults and controller events with their times.
    """

    t: np.ndarray
    y: np.ndarray
    y_plant: np.ndarray
    y_com: np.ndarray
    u: np.ndarray
    y_model: np.ndarray
    y_lms: np.ndarray
    merit: dict = field(default_factory=dict)
    events: list = field(default_factory=list)


@register("simulation")
class Simulation:
    """The sampled-data loop as a resumable object: all its state is data (no closures).

    Parameters
    ----------
    plant : Plant
        The continuous plant (advanced in place).
    controller : object or None
        See :func:`simulate`.
    command : array_like, shape (N, r)
        Commanded outputs.
    sensor : Sensor, optional
        Sensor errors.
    identifiers : sequence
        Filters run in parallel with control.
    merit : MeritTracker, optional
        Figures of merit (see :func:`simulate`).
    excitation : array_like, shape (N, m), optional
        Added to the control or the open-loop input.
    compiled : bool
        Run the samples between supervisor decisions in the compiled kernel of
        :mod:`equivsys.sim.compiled` where the configuration allows (default); the record is
        bit-identical to ``compiled=False``, the per-sample Python path.

    Examples
    --------
    >>> import numpy as np
    >>> from equivsys import StateSpace
    >>> sim = Simulation(Plant(StateSpace([[-0.5]], [[2.0]], [[1.0]]), 0.2), None,
    ...                  np.zeros((3, 1)), excitation=np.ones((3, 1)))
    >>> _ = sim.run(until=1); sim.k
    1
    >>> np.round(sim.run().y.ravel(), 4).tolist()
    [0.0, 0.3807, 0.7251]
    """

    def __init__(self, plant: Plant, controller: Any, command: ArrayLike, *,
                 sensor: Sensor | None = None, identifiers: Sequence[Any] = (),
                 merit: MeritTracker | None = None, excitation: ArrayLike | None = None,
                 compiled: bool = True) -> None:
        command = np.asarray(command, dtype=float)
        if command.ndim == 1:
            command = command[:, None]
        N = command.shape[0]
        r, m = plant.r, plant.m
        if command.shape != (N, r):
            raise ValueError(f"command: expected shape (N, {r}), got {command.shape}")
        if excitation is not None:
            excitation = np.asarray(excitation, dtype=float).reshape(N, m)
        self.own_merit = merit is not None or not hasattr(controller, "merit")
        if merit is None and self.own_merit:
            merit = MeritTracker(1.0, "none")
        self.plant, self.controller, self.sensor = plant, controller, sensor
        self.identifiers = list(identifiers)
        self._merit = merit
        self.excitation = excitation
        self.N = N
        self.k = 0
        self.compiled = bool(compiled)
        self.ended_early = False
        self.record = Record(t=np.empty(N), y=np.empty((N, r)), y_plant=np.empty((N, r)),
                             y_com=command.copy(), u=np.empty((N, m)),
                             y_model=np.full((N, r), np.nan), y_lms=np.full((N, r), np.nan),
                             merit={k: np.empty(N) for k in ("sigma_lms", "sigma_i", "sigma_c")})

    @property
    def merit(self) -> MeritTracker:
        """The figures of merit recorded (the controller's own when it keeps them)."""
        if self.own_merit and self._merit is not None:  # own_merit: __init__ made one
            return self._merit
        return self.controller.merit

    def _truncate(self) -> None:
        rec, n = self.record, self.k
        for name in ("t", "y", "y_plant", "y_com", "u", "y_model", "y_lms"):
            setattr(rec, name, getattr(rec, name)[:n])
        rec.merit = {key: v[:n] for key, v in rec.merit.items()}
        self.N = n
        self.ended_early = True

    @property
    def done(self) -> bool:
        """True when every sample has been run."""
        return self.k >= self.N

    def run(self, until: int | None = None, progress: Callable[[int, int], None] | None = None,
            checkpoint: Callable[[Simulation], None] | None = None,
            interrupt: Callable[[], bool] | None = None) -> Record:
        """Advance the loop to sample ``until`` (default: the end).

        Parameters
        ----------
        until : int, optional
            Stop before this sample index.
        progress : callable, optional
            ``progress(k, N)`` every 1 % of the run.
        checkpoint : callable, optional
            Called as ``checkpoint(self)`` after each sample (after each run of compiled
            samples on the compiled path); it decides itself when to save (e.g. every few
            wall-clock seconds).
        interrupt : callable, optional
            ``interrupt() -> bool``, asked at the same sample boundaries: True stops the loop
            there (a signal handler sets it; the loop is then between two samples, with
            nothing half applied, and :attr:`done` is False).

        Returns
        -------
        Record
            The log (complete once :attr:`done`).
        """
        stop = self.N if until is None else min(int(until), self.N)
        every = max(1, self.N // 100)
        allow = getattr(self, "compiled", True)
        fast = allow and _compiled.supported(self)
        # a known probe input keeps the run on the per-sample path until it has stopped
        waiting = allow and not fast and not getattr(self.controller, "probe_finished", True)
        while self.k < stop:
            k = self.k
            if fast:
                # compiled runs between the samples that need Python, in 1 % slices
                _compiled.advance(self, min(stop, (k // every + 1) * every))
            else:
                self._sample()
                if waiting and self.controller.probe_finished:
                    waiting = False
                    fast = _compiled.supported(self)
            if progress is not None:
                if fast:
                    progress(self.k, self.N)
                elif k % every == 0 or k == self.N - 1:
                    progress(k + 1, self.N)
            if getattr(self.controller, "stopped", False):  # loss of control: end cleanly
                self._truncate()
                break
            if checkpoint is not None:
                checkpoint(self)
            if interrupt is not None and interrupt():
                break
        if self.done:
            self.record.events = list(self.plant.events)
        return self.record

    def _finish(self, k: int, status: int, scratch) -> None:
        """Complete sample ``k``, which the compiled loop read (its measurement, plant output
        and model prediction are in the record) but whose input the controller had not
        finalized (:data:`equivsys.protocol.HOLD`)."""
        rec, plant, controller = self.record, self.plant, self.controller
        y = rec.y[k].copy()
        u = np.asarray(controller.after_step(status, y, scratch.yc.copy(), scratch.uc.copy()),
                       dtype=float)
        if self.excitation is not None:
            u = u + self.excitation[k]
        u_app = plant.saturate(u)
        y_lms = getattr(controller, "last_prediction", None)
        if self.own_merit:
            self.merit.update(y, rec.y_com[k], y_lms, rec.y_model[k])
        plant.step(u_app)
        rec.u[k] = u_app
        if y_lms is not None:
            rec.y_lms[k] = y_lms
        vals = self.merit.values()
        for key in rec.merit:
            rec.merit[key][k] = vals[key]
        self.k = k + 1

    def _sample(self) -> None:
        """Run sample ``k`` on the per-sample (Python) path and advance ``k``."""
        rec, plant, controller = self.record, self.plant, self.controller
        m = plant.m
        k = self.k
        t = plant.t
        yp = plant.output()
        y = self.sensor.measure(yp, t) if self.sensor is not None else yp
        ycom = rec.y_com[k]
        y_model = None
        if controller is None:
            u = np.zeros(m) if self.excitation is None else self.excitation[k]
            u_app = plant.saturate(u)
        else:
            if hasattr(controller, "y_pred"):
                y_model = np.asarray(controller.y_pred, dtype=float)
            if hasattr(controller, "control") and hasattr(controller, "update"):
                u = np.asarray(controller.control(ycom), dtype=float)
                if self.excitation is not None:
                    u = u + self.excitation[k]
                u_app = plant.saturate(u)
                controller.update(y, u_app)
            else:
                u = np.asarray(controller.step(y, ycom), dtype=float)
                if self.excitation is not None:
                    u = u + self.excitation[k]
                u_app = plant.saturate(u)
        y_lms = getattr(controller, "last_prediction", None)
        for i, ident in enumerate(self.identifiers):
            pred, _ = ident.update(y, u_app)
            if i == 0:
                y_lms = pred
        merit = self.merit
        if self.own_merit:
            merit.update(y, ycom, y_lms, y_model)
        plant.step(u_app)
        rec.t[k] = t
        rec.y[k] = y
        rec.y_plant[k] = yp
        rec.u[k] = u_app
        if y_model is not None:
            rec.y_model[k] = y_model
        if y_lms is not None:
            rec.y_lms[k] = y_lms
        vals = merit.values()
        for key in rec.merit:
            rec.merit[key][k] = vals[key]
        self.k = k + 1


    # -- state files -------------------------------------------------------------------------
    def state_dict(self) -> dict:
        """The loop, its objects and the partial record (see :mod:`equivsys.state`).

        Returns
        -------
        dict
            Plain data (the plant, sensor, controller and identifiers through their own state
            dicts).
        """
        rec = self.record
        c = self.controller
        return {"plant": dump(self.plant),
                "sensor": None if self.sensor is None else dump(self.sensor),
                "controller": None if c is None else dump(c),
                "identifiers": [dump(f) for f in self.identifiers],
                "merit": dump(self._merit) if self.own_merit else None,
                "excitation": self.excitation, "k": self.k, "N": self.N,
                "compiled": self.compiled, "ended_early": self.ended_early,
                "record": {"t": rec.t, "y": rec.y, "y_plant": rec.y_plant, "y_com": rec.y_com,
                           "u": rec.u, "y_model": rec.y_model, "y_lms": rec.y_lms,
                           "merit": dict(rec.merit), "events": [plain(e) for e in rec.events]}}

    @classmethod
    def from_state_dict(cls, d: dict[str, Any] | Reader) -> Simulation:
        """Rebuild from :meth:`state_dict`; the record's shapes and the sample counter are
        checked against the plant and the run length.

        Parameters
        ----------
        d : dict
            The state dict.

        Returns
        -------
        Simulation
            Ready to :meth:`run` on.
        """
        r = Reader(d, "simulation")
        plant = r.obj("plant", "plant")
        sensor = None if not r.has("sensor") else r.obj("sensor", "sensor")
        ctl = None if not r.has("controller") else r.obj("controller")
        idents = [restore(x, None, f"simulation.identifiers[{i}]")
                  for i, x in enumerate(r.list("identifiers", 100))]
        merit = None if not r.has("merit") else r.obj("merit", "merit-tracker")
        N = r.int("N", 0, MAX_SAMPLES)
        k = r.int("k", 0, N)
        rr, m = plant.r, plant.m
        if sensor is not None and sensor.r != rr:
            raise ValueError(f"sensor: has {sensor.r} outputs, the plant {rr}")
        for obj in (ctl, *idents):
            if obj is not None and (getattr(obj, "m", m), getattr(obj, "r", rr)) != (m, rr):
                raise ValueError(f"{type(obj).__name__}: sizes do not match the plant")
        rec = r.sub("record")
        exc = None if not r.has("excitation") else r.array("excitation", (N, m))
        sim = cls(plant, ctl, rec.array("y_com", (N, rr)), sensor=sensor, identifiers=idents,
                  merit=merit, excitation=exc, compiled=r.bool("compiled"))
        R = sim.record
        for key, shape in (("t", (N,)), ("y", (N, rr)), ("y_plant", (N, rr)), ("u", (N, m)),
                           ("y_model", (N, rr)), ("y_lms", (N, rr))):
            getattr(R, key)[...] = rec.array(key, shape, finite=False)
        mr = rec.sub("merit")
        for key in R.merit:
            R.merit[key][...] = mr.array(key, (N,), finite=False)
        R.events = [e for e in rec.list("events", 10 ** 6) if isinstance(e, dict)]
        sim.k = k
        sim.ended_early = r.bool("ended_early")
        if sim.ended_early and N != k:
            raise ValueError(f"ended_early: a run that ended early has N = k, got {N} and {k}")
        # every counter of the loop's objects counts the samples the loop ran
        if plant.k != k:
            raise ValueError(f"plant.k: {plant.k} differs from the loop's sample {k}")
        ck = getattr(ctl, "k", None)
        if isinstance(ck, int | np.integer) and int(ck) != k:
            raise ValueError(f"controller.k: {int(ck)} differs from the loop's sample {k}")
        for i, f in enumerate(idents):
            if getattr(f, "samples", 0) > k:
                raise ValueError(f"identifiers[{i}]: {f.samples} samples, more than the "
                                 f"loop's {k}")
        m_counts = sim.merit.compiled_state.c
        if np.any(m_counts > k):
            raise ValueError(f"merit.c: counts {m_counts.tolist()} exceed the loop's sample {k}")
        return sim


#: Longest run a simulation accepts (samples).
MAX_SAMPLES = 50_000_000


def simulate(plant: Plant, controller: Any, command: ArrayLike, *, sensor: Sensor | None = None,
             identifiers: Sequence[Any] = (), merit: MeritTracker | None = None,
             excitation: ArrayLike | None = None,
             progress: Callable[[int, int], None] | None = None,
             compiled: bool = True) -> Record:
    """Run the sampled-data loop for ``len(command)`` samples.

    Parameters
    ----------
    plant : Plant
        The continuous plant (advanced in place).
    controller : object or None
        ``control(y_com)``/``update(y, u)`` (preferred: the estimator then uses the input
        actually applied) or ``step(y, y_com) -> u``; ``None`` runs open loop.
    command : array_like, shape (N, r)
        Commanded outputs (zeros for a regulator or open-loop run).
    sensor : Sensor, optional
        Sensor errors (default: perfect sensor).
    identifiers : sequence
        Filters with ``update(y, u)``, run in parallel with control.
    merit : MeritTracker, optional
        Figures of merit (default: the controller's own ``merit``, read only, when it has
        one; else a new tracker normalized by 1).
    excitation : array_like, shape (N, m), optional
        Added to the control (identification pulses) or the open-loop input.
    progress : callable, optional
        Called as ``progress(k, N)`` every 1 % of the run.
    compiled : bool
        Use the compiled loop between supervisor decisions where possible (bit-identical).

    Returns
    -------
    Record
        The per-sample log.

    Examples
    --------
    >>> import numpy as np
    >>> from equivsys import StateSpace
    >>> p = Plant(StateSpace([[-0.5]], [[2.0]], [[1.0]]), 0.2)
    >>> rec = simulate(p, None, np.zeros((3, 1)), excitation=np.ones((3, 1)))
    >>> np.round(rec.y.ravel(), 4).tolist()
    [0.0, 0.3807, 0.7251]
    """
    sim = Simulation(plant, controller, command, sensor=sensor, identifiers=identifiers,
                     merit=merit, excitation=excitation, compiled=compiled)
    return sim.run(progress=progress)
