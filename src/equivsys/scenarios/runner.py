"""Run a scenario: the open-loop identification demos of chapter III, and closed loops.

An ``identification`` scenario simulates its plant open loop through a zero-order hold with
the scenario's input, runs the identifier over the record (in one compiled call, or in chunks
when the numerator comes from batch least squares) and scores the estimates against the exact
ZOH coefficients of the plant (:func:`~equivsys.models.theoretical_arma`) with the e_p of
eqs 3.6/3.7. A ``closed-loop`` scenario runs the loop of
:func:`~equivsys.scenarios.build.build_simulation`, with checkpoints. The objects are built by
:mod:`equivsys.scenarios.build`.
"""

from __future__ import annotations

import os
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from equivsys.identify import estimate_numerator
from equivsys.identify.regressor import History
from equivsys.models import ArmaModel, discretize, parameter_error, theoretical_arma
from equivsys.scenarios.loader import Scenario, ScenarioError, option
from equivsys.scenarios.schema import MAX_SEED
from equivsys.sim.plants import simulate_open_loop
from equivsys.sim.signals import sample_times

__all__ = ["Result", "run_scenario", "resume_run", "load_checkpoint", "RunInterrupted",
           "true_models", "CHECKPOINT"]


@dataclass
class Result:
    """Outcome of :func:`run_scenario`.

    Attributes
    ----------
    t : ndarray, shape (N,)
        Sample times, s.
    y : ndarray, shape (N, r)
        Measured outputs.
    u : ndarray, shape (N, m)
        Inputs.
    y_com : ndarray or None
        Commands (closed-loop scenarios).
    events : list of dict
        Supervisor decisions and other events.
    metrics : dict
        Scalar results (final estimates, e_p at the evaluation times).
    history : History or None
        Identifier trajectory.
    truth : ArmaModel or None
        The exact ZOH model the estimates are scored against.
    truth_increment : ndarray or None
        The true incremental denominator (IMLMS scenarios).
    scenario : Scenario
        The scenario as run.
    seed : int
        Seed of the random generator.
    record : Record or None
        The closed-loop log (plant and sensor outputs, model prediction, figures of merit).
    trace : dict or None
        The adaptive controller's decision-tick history (t, figures of merit, identifier
        parameters ``theta`` with ``n_alpha`` denominator entries first).
    """

    t: np.ndarray
    y: np.ndarray
    u: np.ndarray
    y_com: np.ndarray | None
    events: list = field(default_factory=list)
    metrics: dict = field(default_factory=dict)
    history: History | None = None
    truth: ArmaModel | None = None
    truth_increment: np.ndarray | None = None
    scenario: Scenario | None = None
    seed: int = 0
    record: object | None = None
    trace: dict | None = None


def true_models(scenario: Scenario) -> tuple[ArmaModel, np.ndarray | None]:
    """Exact ZOH models (:func:`~equivsys.models.theoretical_arma`) the estimates are scored
    against: (truth, truth_increment).

    Parameters
    ----------
    scenario : Scenario
        Validated identification scenario.

    Returns
    -------
    truth : ArmaModel
        Model of the ``evaluation.truth_modes`` (default the whole plant).
    truth_increment : ndarray or None
        Denominator of the modes that are neither known nor absent (IMLMS), else None.

    Examples
    --------
    >>> from equivsys.scenarios import load_scenario
    >>> truth, inc = true_models(load_scenario("imlms-demo"))
    >>> truth.n, inc.round(6).tolist()
    (4, [1.771388, -0.923116])
    """
    from equivsys.scenarios.build import continuous_plant, sample_period

    dt = sample_period(scenario)
    truth_modes = option(scenario, "evaluation", "truth_modes")
    plant = continuous_plant(scenario, truth_modes)
    truth = theoretical_arma(discretize(plant, dt), n_beta=option(scenario, "identifier",
                                                                   "n_beta"))
    inc = None
    known = option(scenario, "identifier", "known_modes")
    if known:
        new = [i for i in (truth_modes or range(1, len(scenario.data["plant"]["modes"]) + 1))
               if i not in known]
        inc = theoretical_arma(discretize(continuous_plant(scenario, new), dt)).alpha
    return truth, inc


def _run_identifier(f, Y, U, scenario: Scenario) -> History:
    if option(scenario, "identifier", "numerator") != "batch-ls":
        return f.run(Y, U)
    every = option(scenario, "identifier", "numerator_every")
    lo = option(scenario, "identifier", "numerator_min_samples")
    hi = option(scenario, "identifier", "numerator_max_samples")
    parts = []
    diverged_at = None
    for k0 in range(0, Y.shape[0], every):
        k1 = min(k0 + every, Y.shape[0])
        parts.append(f.run(Y[k0:k1], U[k0:k1]))
        if diverged_at is None and parts[-1].diverged_at is not None:
            diverged_at = k0 + parts[-1].diverged_at
        if diverged_at is not None or not (np.all(np.isfinite(f.alpha))
                                           and np.all(np.isfinite(f.beta))):
            continue  # diverged: keep recording, stop re-solving (the run reports it)
        n_hist = f.model.n
        if k1 >= lo + n_hist:
            s = max(0, k1 - hi - n_hist)
            f.beta = estimate_numerator(Y[s:k1], U[s:k1], f.model.alpha, f.n_beta)
            parts[-1].beta[-1] = f.beta
    return History(alpha=np.concatenate([p.alpha for p in parts]),
                   beta=np.concatenate([p.beta for p in parts]),
                   y_pred=np.concatenate([p.y_pred for p in parts]),
                   error=np.concatenate([p.error for p in parts]),
                   updates=sum(p.updates for p in parts), diverged_at=diverged_at)


class RunInterrupted(Exception):  # noqa: N818 - it is a stop, not an error
    """A closed-loop run stopped before its end; its checkpoint is at :attr:`checkpoint`.

    Parameters
    ----------
    checkpoint : path-like
        The checkpoint file written (or, after an interrupt that landed inside a sample, the
        last periodic checkpoint, which is older).
    k : int
        The sample the checkpoint resumes at.
    signal : int, optional
        The signal that stopped the run (``signal.SIGINT``, ``signal.SIGTERM``), if one did.

    Examples
    --------
    >>> str(RunInterrupted("results/x/checkpoint.state", 120))
    'run stopped at sample 120; resume with `equivsys run --resume results/x`'
    """

    def __init__(self, checkpoint: str | os.PathLike[str], k: int,
                 signal: int | None = None) -> None:
        super().__init__(f"run stopped at sample {k}; resume with `equivsys run --resume "
                         f"{Path(checkpoint).parent}`")
        self.checkpoint = checkpoint
        self.k = k
        self.signal = signal


CHECKPOINT = "checkpoint.state"


def _save_checkpoint(scenario: Scenario, seed: int, sim, folder) -> Path:
    from equivsys.state import dump, save_state

    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    return save_state({"scenario": scenario.data, "source": scenario.source, "seed": seed,
                       "sim": dump(sim)}, folder / CHECKPOINT, "run-checkpoint")


class _StopSignals:
    """While active, SIGINT and SIGTERM ask the loop to stop at the next sample boundary.

    The handlers only set a flag: the sample being computed is finished and the checkpoint is
    written between two samples, never in the middle of one. A second signal while the stop
    is pending raises KeyboardInterrupt at once (the last periodic checkpoint then stands).
    Installed only in the main thread (Python delivers signals there); elsewhere inactive.
    """

    def __init__(self):
        self.signum: int | None = None
        self._old: dict = {}

    def __call__(self) -> bool:
        return self.signum is not None

    def request(self, signum: int) -> None:
        if self.signum is None:
            self.signum = signum

    def _handler(self, signum, frame):  # noqa: ARG002 - the signal module's signature
        if self.signum is not None:
            raise KeyboardInterrupt
        self.signum = signum

    def __enter__(self):
        import signal
        import threading

        if threading.current_thread() is threading.main_thread():
            for sig in (signal.SIGINT, signal.SIGTERM):
                try:
                    self._old[sig] = signal.signal(sig, self._handler)
                except (ValueError, OSError):  # pragma: no cover - not settable here
                    pass
        return self

    def __exit__(self, *exc):
        import signal

        for sig, old in self._old.items():
            signal.signal(sig, old)
        self._old.clear()
        return False


def _run_simulation(scenario, seed, sim, progress, checkpoint_dir, checkpoint_every, stop_at):
    import signal
    import time

    from equivsys.scenarios.closed_loop import finish_closed_loop

    stop = _StopSignals()
    saved = [None]  # the sample of the last checkpoint this run wrote

    def save(s):
        path = _save_checkpoint(scenario, seed, s, checkpoint_dir)
        saved[0] = s.k
        return path

    hook = None
    if checkpoint_dir is not None and checkpoint_every is not None:
        last = [time.monotonic()]

        def hook(s):
            if time.monotonic() - last[0] >= checkpoint_every:
                save(s)
                last[0] = time.monotonic()

    bar = progress
    if progress is not None and checkpoint_dir is not None:
        def bar(k, n):  # the progress hook is called between samples: an interrupt raised
            try:        # there is a clean stop
                progress(k, n)
            except KeyboardInterrupt:
                stop.request(signal.SIGINT)

    def finish():
        rec, ctl, metrics = finish_closed_loop(scenario, sim)
        return Result(t=rec.t, y=rec.y, u=rec.u, y_com=rec.y_com, events=rec.events,
                      metrics=metrics, scenario=scenario, seed=seed, record=rec,
                      trace=getattr(ctl, "trace", None))

    try:
        if checkpoint_dir is None:  # nothing to resume from: Ctrl-C stops at once
            sim.run(until=stop_at, progress=bar)
            if not sim.done:
                raise ValueError("stop_at: stopping early needs a checkpoint_dir to resume "
                                 "from")
            return finish()
        with stop:
            sim.run(until=stop_at, progress=bar, checkpoint=hook, interrupt=stop)
            if sim.done:
                result = finish()
    except KeyboardInterrupt:
        # raised inside a sample (a second Ctrl-C, or code of the caller's): the state in
        # memory may be half way through a sample and is not saved; the last checkpoint
        # written (periodic, or the one resumed from) is consistent
        ck = None if checkpoint_dir is None else Path(checkpoint_dir) / CHECKPOINT
        if ck is None or not ck.is_file():
            raise
        k = saved[0]
        if k is None:
            from equivsys.state import Reader, load_state

            k = Reader(Reader(load_state(ck, "run-checkpoint"), "checkpoint").raw("sim"),
                       "checkpoint.sim").int("k", 0)
        raise RunInterrupted(ck, k) from None
    if not sim.done or stop.signum is not None:
        # stopped between two samples, or while the finished run was being scored: the
        # checkpoint resumes from there (a finished loop only re-scores; the record's events
        # are rebuilt from the plant's when a loop is done)
        raise RunInterrupted(save(sim), sim.k, stop.signum)
    return result


def resume_run(folder: str | os.PathLike[str], progress: Callable[[int, int], None] | None = None,
               checkpoint_every: float | None = None, *,
               max_memory: int | None = None, max_output: int | None = None) -> Result:
    """Continue a closed-loop run from the checkpoint in ``folder``.

    The result is bit-identical to an uninterrupted run (the checkpoint holds the plant and
    sensor states, their random generators, the controller and the partial record).

    Parameters
    ----------
    folder : path-like
        The run's output folder (holding ``checkpoint.state``).
    progress : callable, optional
        ``progress(k, N)``.
    checkpoint_every : float, optional
        Keep checkpointing every so many wall-clock seconds.
    max_memory, max_output : int, optional
        Limits of :func:`~equivsys.scenarios.bounds.check_limits` (default its defaults).

    Returns
    -------
    Result
        As :func:`run_scenario`.

    Raises
    ------
    StateFileError
        The checkpoint is missing, damaged, or does not describe the scenario it holds.
    """
    scenario, seed, sim = load_checkpoint(folder, max_memory=max_memory,
                                          max_output=max_output)
    return _run_simulation(scenario, seed, sim, progress, folder, checkpoint_every, None)


def load_checkpoint(folder, *, max_memory: int | None = None,
                    max_output: int | None = None):
    """Read the checkpoint in ``folder``: its scenario, seed and loop, every entry checked.

    Parameters
    ----------
    folder : path-like
        A run folder holding ``checkpoint.state``.
    max_memory, max_output : int, optional
        Limits of :func:`~equivsys.scenarios.bounds.check_limits`.

    Returns
    -------
    scenario : Scenario
        The scenario as run (validated again).
    seed : int
        The run's seed.
    sim : Simulation
        The loop at the checkpoint's sample, checked against the scenario (run length, plant
        sizes, sample period, command).

    Raises
    ------
    StateFileError
        Anything but an intact checkpoint of a closed-loop run that matches its scenario.

    Examples
    --------
    >>> import tempfile
    >>> from equivsys.scenarios import load_scenario
    >>> d = tempfile.mkdtemp()
    >>> try:
    ...     run_scenario(load_scenario("dutch-roll-bias"), checkpoint_dir=d, stop_at=50)
    ... except RunInterrupted as stop:
    ...     print(stop.k)
    50
    >>> load_checkpoint(d)[2].k
    50
    """
    from equivsys.scenarios.bounds import check_limits
    from equivsys.scenarios.loader import validate
    from equivsys.state import Reader, StateFileError, load_state, restore

    path = Path(folder) / CHECKPOINT
    ck = Reader(load_state(path, "run-checkpoint"), "checkpoint")
    try:
        scenario = validate(ck.raw("scenario"), ck.str("source"))
        if scenario.data["kind"] != "closed-loop":
            raise ScenarioError("kind: only closed-loop runs are checkpointed")
        check_limits(scenario, max_memory, max_output)
    except ScenarioError as exc:
        raise StateFileError(f"{path}: checkpoint.scenario: {exc}") from None
    seed = ck.int("seed", 0)
    try:
        sim = restore(ck.raw("sim"), "simulation", "checkpoint.sim")
        _check_matches(scenario, seed, sim)
    except StateFileError as exc:
        raise StateFileError(f"{path}: {exc}") from None
    except (ScenarioError, ValueError, TypeError, ArithmeticError) as exc:  # cannot be built
        msg = " ".join(str(exc).split())
        raise StateFileError(f"{path}: checkpoint.scenario: {msg}") from None
    return scenario, seed, sim


def _check_matches(scenario: Scenario, seed: int, sim) -> None:
    """The restored loop is the one the checkpoint's scenario builds: same run length,
    plant sizes and sample period, and the command it would compute."""
    from equivsys.scenarios.build import (
        build_command,
        build_compensator,
        build_controller,
        build_plant_and_sensor,
        build_simulation,
        continuous_plant,
        run_length,
        sample_period,
    )
    from equivsys.sim.signals import sample_times
    from equivsys.state import StateFileError, dump

    t = sample_times(option(scenario, "sampling", "rate_hz"), run_length(scenario))
    ss = continuous_plant(scenario)
    p = sim.plant
    n_run = sim.N if not sim.ended_early else None
    if n_run is not None and n_run != t.size:
        raise StateFileError(f"checkpoint.sim.N: {sim.N} samples, the scenario runs {t.size}")
    if (p.n, p.m, p.r) != (ss.n, ss.m, ss.r):
        raise StateFileError(f"checkpoint.sim.plant: sizes {(p.n, p.m, p.r)} differ from the "
                             f"scenario's plant {(ss.n, ss.m, ss.r)}")
    if p.dt != sample_period(scenario):
        raise StateFileError(f"checkpoint.sim.plant.dt: {p.dt} differs from the scenario's "
                             f"sample period {sample_period(scenario)}")
    if n_run is not None:
        cmd = build_command(scenario, t, ss.r)
        if not np.array_equal(cmd, sim.record.y_com):
            raise StateFileError("checkpoint.sim.record.y_com: not the scenario's command")
    # the plant and the sensor as the scenario configures them (their state aside)
    fresh, sensor = build_plant_and_sensor(scenario, seed)
    if p.k:  # the faults due before sample k, applied as the run applied them
        fresh.k = p.k - 1
        fresh._apply_faults()
    a, b = dump(fresh), dump(p)
    for key in ("A0", "B0", "H", "dt", "method", "substeps", "noise", "faults", "u_min",
                "u_max"):
        if not _same(a[key], b[key]):
            raise StateFileError(f"checkpoint.sim.plant.{key}: not the scenario's")
    if sim.sensor is not None:
        a, b = dump(sensor), dump(sim.sensor)
        for key in ("r", "bias", "amplitude", "omega", "noise_std", "faults"):
            if not _same(a[key], b[key]):
                raise StateFileError(f"checkpoint.sim.sensor.{key}: not the scenario's")
    # the controller's configuration (what the scenario fixes; not what it adapts)
    ctl = sim.controller
    if {"supervisor", "model"} & set(scenario.data):
        if not hasattr(ctl, "compensator"):
            raise StateFileError("checkpoint.sim.controller: the scenario runs an adaptive "
                                 "controller")
        a, b = dump(build_controller(scenario)), dump(ctl)
        keys = ("supervisor", "design", "dt", "update", "numerator", "imlms_options",
                "window_size", "trace_limit")
        merit = ("y_amp", "normalization", "window")
        a_m, b_m = a["merit"], b["merit"]
    else:
        if hasattr(ctl, "compensator") or ctl is None:
            raise StateFileError("checkpoint.sim.controller: the scenario runs a fixed "
                                 "compensator")
        a, b = dump(build_compensator(scenario)), dump(ctl)
        keys = ("Phi", "Gamma", "H", "K", "C", "F", "noise_states", "disturbance_states")
        merit = ("y_amp", "normalization", "window")
        m_fresh = build_simulation(scenario, seed).merit
        a_m, b_m = dump(m_fresh), dump(sim.merit)
    for key in keys:
        if not _same(a[key], b[key]):
            raise StateFileError(f"checkpoint.sim.controller.{key}: not the scenario's")
    for key in merit:
        if not _same(a_m[key], b_m[key]):
            raise StateFileError(f"checkpoint.sim.merit.{key}: not the scenario's")


def _same(a, b) -> bool:
    """Equal plain data (arrays compared exactly, NaN equal to NaN)."""
    if isinstance(a, np.ndarray) or isinstance(b, np.ndarray):
        a, b = np.asarray(a), np.asarray(b)
        return a.shape == b.shape and bool(np.array_equal(a, b, equal_nan=True))
    if isinstance(a, dict) and isinstance(b, dict):
        return a.keys() == b.keys() and all(_same(a[k], b[k]) for k in a)
    if isinstance(a, list | tuple) and isinstance(b, list | tuple):
        return len(a) == len(b) and all(_same(x, y) for x, y in zip(a, b, strict=True))
    return a == b or (a != a and b != b)



def run_scenario(scenario: Scenario, seed: int | None = None,
                 progress: Callable[[int, int], None] | None = None, *,
                 checkpoint_dir: str | os.PathLike[str] | None = None,
                 checkpoint_every: float | None = None,
                 stop_at: int | None = None, max_memory: int | None = None,
                 max_output: int | None = None) -> Result:
    """Run a scenario and score it.

    Parameters
    ----------
    scenario : Scenario
        From :func:`~equivsys.scenarios.load_scenario`.
    seed : int, optional
        Overrides the scenario's ``seed`` (default 0 when neither is given).
    progress : callable, optional
        ``progress(k, N)`` during closed-loop runs (for a progress bar).
    checkpoint_dir : path-like, optional
        Folder for the closed-loop run's checkpoint (written every ``checkpoint_every``
        wall-clock seconds, on Ctrl-C, and at ``stop_at``).
    checkpoint_every : float, optional
        Wall-clock seconds between checkpoints.
    stop_at : int, optional
        Stop before this sample, checkpoint and raise :class:`RunInterrupted` (tests, batch
        systems with a time limit).
    max_memory, max_output : int, optional
        Refuse (ScenarioError) a run whose estimated peak memory or output exceeds these many
        bytes (default :data:`~equivsys.scenarios.bounds.MAX_MEMORY_BYTES` and
        :data:`~equivsys.scenarios.bounds.MAX_OUTPUT_BYTES`; see
        :func:`~equivsys.scenarios.bounds.check_limits`).

    Returns
    -------
    Result
        Time histories, identifier trajectory, truth and metrics.

    Examples
    --------
    >>> from equivsys.scenarios import load_scenario
    >>> res = run_scenario(load_scenario("first-order-demo"))
    >>> round(res.metrics["alpha"], 3), round(res.metrics["beta"], 3)
    (0.904, 0.386)
    """
    if not isinstance(scenario, Scenario):
        raise TypeError(f"scenario: expected a Scenario, got {type(scenario).__name__}")
    seed = option(scenario, "seed") if seed is None else seed
    if isinstance(seed, bool) or not isinstance(seed, int | np.integer) or \
            not 0 <= int(seed) <= MAX_SEED:
        raise ValueError(f"seed: expected an integer from 0 to 2**63 - 1 (what a checkpoint "
                         f"stores), got {seed!r}")
    seed = int(seed)
    if "probe" in scenario.data and not ({"supervisor", "model"} & set(scenario.data)):
        raise ScenarioError(f"{scenario.source}: probe: only an adaptive controller "
                            f"([supervisor] or [model]) adds a probe input")
    from equivsys.scenarios.bounds import check_limits

    check_limits(scenario, max_memory, max_output)
    from equivsys.scenarios.build import (
        build_identifier,
        build_input,
        build_simulation,
        continuous_plant,
        run_length,
        sample_period,
    )

    if scenario.data["kind"] == "closed-loop":
        sim = build_simulation(scenario, seed)
        return _run_simulation(scenario, seed, sim, progress, checkpoint_dir, checkpoint_every,
                               stop_at)
    rng = np.random.default_rng(seed)
    dt = sample_period(scenario)
    t = sample_times(option(scenario, "sampling", "rate_hz"), run_length(scenario))
    u, w = build_input(scenario, t, rng)
    Y, _ = simulate_open_loop(continuous_plant(scenario), dt, u, w,
                              option(scenario, "plant", "x0"))
    U = u.reshape(-1, 1)
    f = build_identifier(scenario)
    hist = _run_identifier(f, Y, U, scenario)
    truth, inc = true_models(scenario)
    metrics: dict = {"samples": int(t.size), "updates": int(hist.updates)}
    bad = ~(np.all(np.isfinite(hist.alpha), axis=1)
            & np.all(np.isfinite(hist.beta.reshape(t.size, -1)), axis=1))
    if hist.diverged_at is not None:  # the LMS/IMLMS divergence check: estimates kept finite
        bad[max(hist.diverged_at, 0):] = True
    metrics["diverged_at_s"] = float(t[np.argmax(bad)]) if bad.any() else None

    def ep(est, tru):
        return parameter_error(est, tru) if np.all(np.isfinite(est)) else None

    at = option(scenario, "evaluation", "at_s")
    points = [(f"{ts:g}s", int(round(ts / dt)) - 1) for ts in at] if at else [("final", -1)]
    for tag, k in points:
        k = min(max(k, 0), t.size - 1) if k >= 0 else t.size - 1
        # no e_p once the divergence check has flagged the filter (its estimates are frozen;
        # without the check they are not finite, and ep() gives None)
        diverged = hist.diverged_at is not None and k >= hist.diverged_at
        if inc is not None:
            metrics[f"ep_alpha_inc_{tag}"] = None if diverged else ep(hist.alpha[k], inc)
        else:
            metrics[f"ep_alpha_{tag}"] = None if diverged else ep(hist.alpha[k], truth.alpha)
        if hist.beta.shape[1:] == truth.beta.shape:
            metrics[f"ep_beta_{tag}"] = None if diverged else ep(hist.beta[k], truth.beta)
    if hist.alpha.shape[1] == 1 and f.r == 1 and f.m == 1 and inc is None and not bad.any():
        metrics["alpha"] = float(hist.alpha[-1, 0])
        metrics["beta"] = float(hist.beta[-1, 0, 0, 0])
        metrics["ep"] = ep([metrics["alpha"], metrics["beta"]], truth.parameters())
    return Result(t=t, y=Y, u=U, y_com=None, metrics=metrics, history=hist, truth=truth,
                  truth_increment=inc, scenario=scenario, seed=seed)
