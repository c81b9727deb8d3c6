"""AdaptiveController: identifier + supervisor + compensator, one sample at a time.

The system of figures I-9 and V-2: a recursive identifier runs every sample in parallel with a
fixed compensator; a supervisor looks at the figures of merit at its decision instants and,
only when its rules say so, realizes a new model and installs a new compensator (sections V-C
to V-E). Identification results never reach the control path between installs.

The controller knows no simulator: a plant reaches it only as measurements ``y(k)``; the
simulator's loop and a real rig drive the same :meth:`AdaptiveController.step`. Every sample
runs one compiled function, :func:`~equivsys.controller.step.adaptive_step`, on the arrays of
:attr:`~AdaptiveController.compiled_state`; the simulator's compiled loop calls that same
function. Python does only what acts: the events' text (:mod:`equivsys.controller.events`), the
model updates and redesigns (:mod:`equivsys.controller.decisions`, the IMLMS stages of
:mod:`equivsys.supervise.stages`), the protective actions, the fallback of an install on
probation (:mod:`equivsys.controller.probation`) and the known probe input's schedule
(:mod:`equivsys.controller.probing`).

A non-finite measurement is not fed to the identifier: that sample's identification is skipped,
the estimator runs on its own prediction, and the sample is counted and recorded as an event.
When the estimator's prediction is non-finite too (the loop has diverged and the state
overflowed), control ends: a ``loss-of-control`` event, zero control, and ``stopped`` set, on
which the simulator ends the run (its record truncated).
"""

from __future__ import annotations

import os
from collections import deque
from collections.abc import Callable, Sequence
from typing import Any

import numpy as np
from numpy.typing import ArrayLike

from equivsys.controller import decisions
from equivsys.controller import step as _k
from equivsys.controller.consistency import check_arguments, merit_window_samples
from equivsys.controller.events import Episodes, decision_event, installed
from equivsys.controller.for_model import plan_for_model
from equivsys.controller.inputs import copy_signal
from equivsys.controller.limits import Limits, default_limits
from equivsys.controller.probation import Probation, fallback_estimate
from equivsys.controller.probing import ProbeInput
from equivsys.controller.slots import flag_slot, float_slot, initial_slots, int_slot
from equivsys.controller.trace import DecisionTrace
from equivsys.design import Compensator
from equivsys.identify import IMLMS, LMS, NumeratorWindow
from equivsys.identify.numerator import WindowState
from equivsys.probe import probe_schedule
from equivsys.state import Reader, load_state, register, save_state
from equivsys.supervise.assembly import ModalModel
from equivsys.supervise.checks import ConvergenceMonitor, DivergenceMonitor
from equivsys.supervise.config import RULES, SupervisorConfig
from equivsys.supervise.merit import C as MERIT_C
from equivsys.supervise.merit import MeritTracker, rms_value
from equivsys.supervise.stages import next_stage

__all__ = ["AdaptiveController"]

_CF, _CI = _k.CF, _k.CI


@register("adaptive-controller", version=2)
class AdaptiveController:
    """Identifier + supervisor + compensator behind one ``step(y, y_com) -> u``.

    Parameters
    ----------
    model : ModalModel
        Initial design model (the known part, in modal blocks).
    compensator : Compensator
        Initial compensator on that model.
    identifier : LMS or IMLMS
        The recursive identifier (run every sample).
    supervisor : SupervisorConfig
        Decision logic and thresholds, kept as given in :attr:`cfg`. Its ``u_limit``,
        ``y_limit`` and ``loss_limit`` may be None, which means "derived": the controller
        computes them once, here, from ``y_amp`` and the initial compensator
        (:mod:`equivsys.controller.limits`). ``cfg`` keeps the None; the limits that apply
        are :attr:`limits`.
    design : dict
        Design weights: ``rho_filter``, ``rho_regulator`` and optionally ``Q``, ``Qu``.
    dt : float
        Sample period, s.
    y_amp : float
        Command amplitude (sigma_c normalization).
    update : {"gamma", "increment", "realize"}
        How a model update is formed (:mod:`equivsys.controller.decisions`).
    merit_normalization : str
        sigma_c divisor (:class:`~equivsys.supervise.merit.MeritTracker`).
    numerator : {"adaptive", "batch-ls"}
        Numerator from the filter or by batch least squares over a sliding window.
    window : tuple of int
        ``(min_samples, max_samples)`` of the batch-LS window (chapter VI: 400, 1000).
    imlms_options : dict, optional
        Options for the IMLMS restarted after each added mode (``p``, ``mu_alpha``,
        ``mu_beta``, ``alpha0``, ``y_scale``, ``u_scale``).
    probe : dict, optional
        Known probe input (keys of :func:`~equivsys.probe.probe_schedule`: ``amplitude``,
        ``shape``, ``pulse_s``, ``period_s``, ``start_s``, ``until_s``); None or a zero
        amplitude: off.
    merit_window_s : float, optional
        Span, s, of a sliding window for the figures of merit (rounded to whole samples, at
        least one): sigma_c, sigma_I and sigma_LMS over the last ``merit_window_s`` since the
        last change, so that a fault after a long good stretch shows within that span. None
        (default): over the whole stretch since the last change, as in the thesis (eqs
        5.31-5.34). A multiple of the command's period keeps sigma_c free of its phase.

    Examples
    --------
    >>> from equivsys.scenarios import build_controller, load_scenario
    >>> ctl = build_controller(load_scenario("helicopter-failure-batch-ls"))
    >>> u = ctl.step([0.0], [0.25]); u.shape
    (1,)

    A limit left unset in the configuration is derived; :attr:`limits` holds the one in force
    (here the protective rules are off: ``loss_limit`` is derived from ``y_amp``, ``y_limit``
    is infinite):

    >>> import math
    >>> ctl.cfg.loss_limit is None, math.isfinite(ctl.limits.loss_limit), ctl.limits.y_limit
    (True, True, inf)
    """

    def __init__(self, model: ModalModel, compensator: Compensator, identifier: LMS | IMLMS,
                 supervisor: SupervisorConfig, design: dict, dt: float, y_amp: float = 1.0, *,
                 update: str = "gamma", merit_normalization: str = "y_amp",
                 numerator: str = "adaptive", window: tuple[int, int] = (400, 1000),
                 imlms_options: dict[str, Any] | None = None,
                 probe: dict[str, Any] | None = None,
                 merit_window_s: float | None = None) -> None:
        dt = check_arguments(model, compensator, identifier, supervisor, dt, y_amp, update,
                             numerator)
        m, r = compensator.m, compensator.r
        ticks = supervisor.decision_ticks(dt)  # a whole number of samples, >= 1 (or an error)
        self._m = m  # inputs: fixed (every compensator installed is designed for them)
        limits = default_limits(supervisor.u_limit, supervisor.y_limit, supervisor.loss_limit,
                                supervisor.protect, float(y_amp), compensator.Phi,
                                compensator.Gamma, compensator.H, compensator.F)
        self.model = model
        self.compensator = compensator
        self.identifier = identifier
        self.cfg = supervisor
        self.design = dict(design)
        self.dt = dt
        self.update_kind = update
        self.numerator = numerator
        self.imlms_options = dict(imlms_options or {})
        self.merit = MeritTracker(y_amp, merit_normalization,
                                  window=merit_window_samples(merit_window_s, dt))
        self.events: list[dict] = []
        self.rho = float(self.design.get("rho_regulator", 1.0))
        self.Q = None if self.design.get("Q") is None else np.asarray(self.design["Q"], float)
        self._every = ticks
        nw = identifier.p + identifier.n_beta * r * m
        self._conv = ConvergenceMonitor(max(1, int(round(self.cfg.convergence_window_s
                                                         / (ticks * dt)))),
                                        self.cfg.convergence_tol, width=nw)
        self._div = DivergenceMonitor(self.cfg.sigma_lms_div,
                                      max(1, int(round(self.cfg.t_div_s / (ticks * dt)))))
        # the last window[1] measurements and inputs: the batch-LS numerator's data, and the
        # records a model update is validated on (supervise.updates.screen_update)
        self._window: NumeratorWindow | None = NumeratorWindow(
            r, m, history=max(model.n, 1) + 4, min_samples=window[0], max_samples=window[1])
        self._window_size = tuple(int(w) for w in window)
        self._ident0 = identifier.snapshot()
        self._last_good = compensator
        self._last_good_model = model
        self._last_info: dict = {}
        self._y_ref: tuple | None = None  # (|y|, |u|) references kept after a fallback
        self._no_window: WindowState | None = None
        self._cf, self._ci = initial_slots(self.cfg, limits, dt, ticks)
        self._probation = Probation(self._cf, self._ci)  # the last install's (see _install)
        self._episodes = Episodes(self._cf, self._ci)
        self._last_pred = np.zeros(r)
        self._probe_u = np.zeros(m)
        self._probe = ProbeInput(probe_schedule(probe, m, dt), self._ci, self._probe_u)
        self._ybuf = np.zeros(r)
        self._ycbuf = np.zeros(r)
        # decision-tick history, bounded so that long runs keep flat memory
        self._trace = DecisionTrace(self._ci, self.cfg.trace_limit)
        self._sync()

    @classmethod
    def for_model(cls, model: Any, dt: float, *, y_amp: float,
                  known_modes: Sequence[int] | None = None, identifier: str | None = None,
                  u_limit: float | None = None, y_limit: float | None = None,
                  mu: float | None = None, supervisor: dict[str, Any] | None = None,
                  design: dict[str, Any] | None = None,
                  probe: dict[str, Any] | None = None,
                  command: ArrayLike | None = None,
                  merit_window_s: float | None = None) -> AdaptiveController:
        """A ready controller for a nominal model of one's own plant (no scenario file).

        Every setting is derived by the rules of :mod:`equivsys.controller.for_model`, whose
        :func:`~equivsys.controller.for_model.plan_for_model` (same arguments) shows them
        without building; its docstring details each argument.

        Parameters
        ----------
        model : StateSpace, ArmaModel, or a python-control or scipy.signal system
            Nominal model, strictly proper; continuous (zero-order hold at ``dt``) or discrete
            at ``dt``.
        dt : float
            Sample period, s.
        y_amp : float
            Command amplitude, output units.
        known_modes : sequence of int, optional
            1-based modes (:func:`~equivsys.controller.nominal.nominal_modes`) held fixed;
            default all.
        identifier : {"lms", "imlms"}, optional
            Gamma update (section VI-A) or modes added (section VI-B).
        u_limit, y_limit : float, optional
            Control and output limits (default :mod:`equivsys.controller.limits`).
        mu : float, optional
            LMS step size in YNORM/UNORM units.
        supervisor, design, probe : dict, optional
            Settings replacing the derived ones; a known probe input.
        command : array_like, shape (N,) or (N, r), optional
            Samples at ``dt`` of the command to follow: the sigma_c goal is a multiple of what
            the nominal design achieves on it (:mod:`equivsys.controller.calibrate`).
        merit_window_s : float, optional
            Sliding window of the figures of merit, s (see the class); the sigma_c goal is
            then calibrated on the same window. Default None: since the last change.

        Returns
        -------
        AdaptiveController
            ``step(y, y_com)``: shapes (r,), (r,) to ``u`` of shape (m,).

        Examples
        --------
        >>> import control
        >>> ctl = AdaptiveController.for_model(control.tf([4.0], [1.0, 0.08, 4.0]), 0.05,
        ...                                    y_amp=1.0)
        >>> ctl.update_kind, ctl.cfg.logic, ctl.cfg.protect
        ('gamma', 'restructure', True)
        """
        plan = plan_for_model(model, dt, y_amp=y_amp, known_modes=known_modes,
                              identifier=identifier, u_limit=u_limit, y_limit=y_limit, mu=mu,
                              supervisor=supervisor, design=design, probe=probe,
                              command=command, merit_window_s=merit_window_s)
        return cls(**plan.arguments())

    # -- the compiled state --------------------------------------------------------------------
    def _sync(self) -> None:
        """Rebuild :attr:`compiled_state` after a component changed (at decisions only)."""
        f, comp = self.identifier, self.compensator
        nw = f.p + f.n_beta * f.r * f.m
        old = getattr(self, "_state", None)
        if old is not None and old.trace_th.shape[1] != nw:
            self._drain()  # the rows so far, before their buffers are replaced
        tt, ts, tth, th = self._trace.buffers(nw)
        if self._conv.width != nw:
            self._conv.reset(width=nw)
        win = self._window
        ci = self._ci
        if win is None:
            ci[_CI["has_window"]] = 0
            if self._no_window is None:
                self._no_window = WindowState(np.zeros((1, f.r)), np.zeros((1, f.m)),
                                              np.zeros(1, dtype=np.int64))
            wst = self._no_window
        else:
            ci[_CI["has_window"]] = 1
            wst = win.compiled_state
        self._state = _k.AdaptiveState(
            comp.compiled_state, f.compiled_state, self._ident0, self.merit.compiled_state,
            wst, self._conv.compiled_state, self._div.compiled_state, self._cf, self._ci,
            self._last_pred, self._probe_u, tt, ts, tth, np.zeros(f.r), np.zeros(f.r), th,
            np.zeros(3))
        self._kernels = _k.kernels(self._state)
        self._holder = self._kernels.make_holder(self._state)


    @property
    def compiled_state(self) -> _k.AdaptiveState:
        """The controller's per-sample state, a NamedTuple of arrays the controller owns.

        :func:`compiled_step` advances it by one sample; the simulator's compiled loop calls
        the same function on it (:mod:`equivsys.protocol`). Replaced (not modified) when a
        decision installs a new compensator or identifier.
        """
        return self._state

    @property
    def compiled_step(self) -> Callable[..., int]:
        """The compiled function ``compiled_step(state, y, y_com, u) -> status`` that advances
        :attr:`compiled_state` by one sample (generated from the formulas of
        :mod:`equivsys.controller.step`; the simulator's compiled loop inlines the same
        formulas)."""
        return self._compiled_step

    def _compiled_step(self, state: _k.AdaptiveState, y: np.ndarray, y_com: np.ndarray,
                       u: np.ndarray) -> int:
        kern = _k.kernels(state)
        return int(kern.entry(kern.make_holder(state), y, y_com, u, False))
    @property
    def limits(self) -> Limits:
        """``u_limit``, ``y_limit`` and ``loss_limit`` in force: those given in the
        :class:`~equivsys.supervise.config.SupervisorConfig`, or derived where it has None
        (:mod:`equivsys.controller.limits`); ``cfg`` keeps the None."""
        u_lim, y_lim = self._probation.limits()  # a probation's tighter ones are not these
        return Limits(u_lim, y_lim, float(self._cf[_CF["loss_limit"]]))

    #: A non-finite measurement is a skipped sample, not an error (the simulator's compiled
    #: loop hands it to :attr:`compiled_step`).
    accepts_nonfinite = True

    k = int_slot("k")
    skipped = int_slot("skipped")
    changes = int_slot("changes")
    stopped = flag_slot("stopped")
    _armed = flag_slot("armed")
    _modes_added = int_slot("modes_added")
    _open_loop = flag_slot("open_loop")
    _t_mod = float_slot("t_mod")
    _sigma_i_prev = float_slot("sigma_i_prev")
    _ymax = float_slot("ymax")
    _umax = float_slot("umax")


    @property
    def trace(self) -> dict[str, deque]:
        """The decision-tick history: ``t``, ``sigma_c``, ``sigma_i``, ``sigma_lms``,
        ``theta`` (identifier parameters, ``n_alpha`` denominator entries first) and ``b11``
        (VI-A), the last ``trace_limit`` ticks."""
        self._drain()
        return self._trace.rows(self.design, self.dt)

    def _drain(self) -> None:
        """Keep the decision-tick rows the compiled step wrote, with the model they had."""
        f = self.identifier
        self._trace.drain(f.p, (self.model, (f.n_beta, f.r, f.m)) if self.update_kind == "gamma"
                          else None)


    @property
    def last_prediction(self) -> np.ndarray | None:
        """The identifier's prediction of the last measurement (None when it has none)."""
        return self._last_pred.copy() if self._ci[_CI["has_pred"]] else None

    @property
    def y_pred(self) -> np.ndarray:
        """The compensator's prediction ``H xh(k)`` of the next measurement."""
        return self.compensator.y_pred

    # -- checkpoints ---------------------------------------------------------------------------
    def save_state(self, path: str | os.PathLike[str]) -> None:
        """Save the complete state to the single file ``path`` (see :mod:`equivsys.state`).

        Loading it and continuing gives the same outputs, bit for bit.

        Parameters
        ----------
        path : path-like
            The file (written atomically, exactly at this path).
        """
        save_state(self, path)

    @classmethod
    def load_state(cls, path: str | os.PathLike[str]) -> AdaptiveController:
        """Restore a controller saved by :meth:`save_state`.

        Parameters
        ----------
        path : path-like
            The file.

        Returns
        -------
        AdaptiveController
            The controller, ready to continue with :meth:`step`.
        """
        return load_state(path, "adaptive-controller")

    def state_dict(self) -> dict:
        """Configuration and complete state as plain data (see :mod:`equivsys.state`).

        Returns
        -------
        dict
            Plain data.
        """
        from equivsys.controller.persist import controller_state

        return controller_state(self)

    def __deepcopy__(self, memo):
        # the compiled state shares its components' arrays: a copy is rebuilt from the dict
        return type(self).from_state_dict(self.state_dict())

    @classmethod
    def from_state_dict(cls, d: dict[str, Any] | Reader) -> AdaptiveController:
        """Rebuild from :meth:`state_dict`; every entry is checked against the configuration.

        Parameters
        ----------
        d : dict
            The state dict.

        Returns
        -------
        AdaptiveController
            The controller.
        """
        from equivsys.controller.persist import controller_from_state

        return controller_from_state(cls, d)

    # -- per sample ---------------------------------------------------------------------------
    def step(self, y: ArrayLike, y_com: ArrayLike) -> np.ndarray:
        """One sample: control, estimator update, identification, merit, decisions.

        Parameters
        ----------
        y : array_like, shape (r,)
            Measurement ``y(k)``: real numbers (a number when r = 1). A non-finite entry or
            one beyond ``EXTREME_FACTOR * loss_limit`` (or 1e150,
            :mod:`equivsys.controller.limits`) makes the reading extreme: it is skipped
            (the estimator runs on its prediction, the identifier waits), counted in
            :attr:`skipped`, and recorded as one ``skip-sample`` event per episode.
        y_com : array_like, shape (r,)
            Command ``y_com(k)``, finite.

        Returns
        -------
        ndarray, shape (m,)
            Control ``u(k)`` to hold until the next sample, never beyond ``u_limit``
            (:attr:`limits`).

        Raises
        ------
        TypeError, ValueError
            ``y`` or ``y_com`` is not ``r`` real numbers, or ``y_com`` is not finite; the
            controller is left as it was.

        Examples
        --------
        >>> from equivsys.scenarios import build_controller, load_scenario
        >>> ctl = build_controller(load_scenario("helicopter-failure"))
        >>> ctl.step([0.01], [0.25]).shape
        (1,)
        >>> ctl.step("0.01", [0.25])
        Traceback (most recent call last):
        ...
        TypeError: y: expected real numbers, got str
        """
        yb, ycb = self._ybuf, self._ycbuf
        copy_signal(y_com, ycb, "y_com")
        copy_signal(y, yb, "y")
        u = np.empty(self._m)
        if self._probe.pending and not self.stopped:
            if not np.isfinite(ycb).all():  # before the probe's schedule moves on
                raise ValueError(f"y_com: entries must be finite, got {ycb.tolist()}")
            self._probe.sample(self.events, self.k, self.dt)
        status = self._kernels.entry(self._holder, yb, ycb, u, False)
        if status:
            u = self.after_step(status, yb, ycb, u)
        return u

    def after_step(self, status: int, y: np.ndarray, y_com: np.ndarray,
                   u: np.ndarray) -> np.ndarray:
        """Python's part of a sample whose compiled step returned ``status`` bits.

        Records the events, carries out a pending protective action (then the rest of the
        sample), and the decision of a decision instant. The simulator's compiled loop calls
        it for the samples that need it.

        Parameters
        ----------
        status : int
            Bits returned by :func:`~equivsys.controller.step.adaptive_step`.
        y : ndarray, shape (r,)
            The measurement of the sample.
        y_com : ndarray, shape (r,)
            Its command.
        u : ndarray, shape (m,)
            The control the compiled step computed.

        Returns
        -------
        ndarray, shape (m,)
            The control to apply.
        """
        if status & _k.BAD_COMMAND:
            raise ValueError(f"y_com: entries must be finite, got {np.asarray(y_com).tolist()}")
        kk = self.k  # the sample's index (already counted unless a protective rule is pending)
        if not status & _k.PENDING:
            kk -= 1
        t = kk * self.dt
        self._drain()  # the rows of the ticks so far, with the model they had
        self._episodes.record(self.events, status, t, kk, y,
                              growth_windows=self.cfg.growth_windows)
        if status & _k.PENDING:
            u = self._protect_action(t, kk, y, u)
            status |= int(self._kernels.entry(self._holder, self._ybuf, self._ycbuf, u, True))
        self._drain()
        if status & _k.FLAGGED:
            self.events.append({"t": t, "k": kk, "kind": "failure-flagged",
                                "rule": "failure detected (given)"})
        if status & _k.FALLBACK:  # the probation's loss test failed (compiled step)
            self._fallback(t, kk, self._probation.loss_rule())
            return u  # the decision of this tick no longer applies
        if status & _k.DECIDE:
            self._act(int(self._ci[_CI["code"]]), t, kk)
        return u

    # -- known probe input (:mod:`equivsys.controller.probing`) ---------------------------------
    @property
    def probe(self) -> dict | None:
        """The known probe input's schedule (:func:`~equivsys.probe.probe_schedule`), or None.
        """
        return self._probe.schedule

    @probe.setter
    def probe(self, value: dict | None) -> None:
        self._probe.schedule = value

    def set_probe(self, probe: dict[str, Any] | None) -> None:
        """Replace (or, with None, switch off) the known probe input from the next sample.

        The schedule's times are controller time (``k dt`` since the first sample). Invalid
        settings raise ``ValueError`` naming the key, and leave the controller untouched.
        Switching off or replacing a running probe records its ``probe-stop`` at the current
        sample index ``k`` (the probe acted up to ``k - 1``); the new schedule starts (with its
        own ``probe-start``) when its ``start_s`` comes.

        Parameters
        ----------
        probe : dict or None
            As the ``probe`` argument of the constructor
            (:func:`~equivsys.probe.probe_schedule`).

        Examples
        --------
        >>> from equivsys.scenarios import build_controller, load_scenario
        >>> ctl = build_controller(load_scenario("spacecraft-model-building"))
        >>> ctl.set_probe({"amplitude": 0.1, "pulse_s": 1.0, "period_s": 2.0, "until_s": 0.1})
        >>> u = [ctl.step([0.0], [0.0]) for _ in range(3)]
        >>> [(e["kind"], e["k"]) for e in ctl.events]
        [('probe-start', 0), ('probe-stop', 2)]
        >>> ctl.set_probe({"amplitude": -1.0})
        Traceback (most recent call last):
        ...
        ValueError: probe.amplitude: expected a number >= 0, got -1.0
        """
        new = probe_schedule(probe, self.compensator.m, self.dt)
        self._probe.replace(self.events, new, self.k, self.dt)

    @property
    def probe_finished(self) -> bool:
        """True when no probe is configured, or its schedule has ended (stop recorded).

        While a probe may still act, the simulator runs the samples through :meth:`step`.

        Examples
        --------
        >>> from equivsys.scenarios import build_controller, load_scenario
        >>> build_controller(load_scenario("spacecraft-model-building")).probe_finished
        True
        """
        return self._probe.finished

    # -- protective rules (section V-E.3) -------------------------------------------------------
    def _protect_action(self, t: float, kk: int, y, u) -> np.ndarray:
        cfg = self.cfg
        umax = float(np.max(np.abs(u)))
        ymax = float(np.max(np.abs(y)))
        breach = self._probation.breach_rule(cfg, umax, ymax)
        if breach is not None:  # the probation's limits, not a protective rule of the config
            self._fallback(t, kk, breach)
            return u
        self._probation.end()  # the protective rule replaces the compensator itself
        rule = decisions.protect_rule(umax, ymax, self.limits.u_limit)
        if cfg.protect_action == "open-loop":
            self._open_loop = True
            action = "compensator off (open loop)"
            u = np.zeros_like(u)
        else:
            good = self._last_good
            if good is not None and good is not self.compensator:
                good.reset(np.zeros(good.n))
                self.compensator = good
                self.model = self._last_good_model
                action = "last known-good compensator"
            else:
                action = "no other compensator: keep"
        self.identifier.restore(self._ident0)  # restart identification
        self.merit.reset()
        self._conv.reset()
        self._div.reset()
        self._t_mod = t
        self._sync()
        self._episodes.protect(self.events, t, kk, rule, action + ", identification restarted")
        return u

    # -- supervisor (:mod:`equivsys.controller.decisions`) -------------------------------------
    def _act(self, code: int, t: float, kk: int) -> None:
        """Carry out the decision ``code`` (an action other than none/wait) of sample kk."""
        action, rule = RULES[code]
        vals = self.merit.values()
        f = self.identifier
        ev = decision_event(t, kk, action, rule, vals, float(np.max(f.y_scale)))
        if action == "reinit-identifier":
            scales = decisions.renormalization(f.alpha, f.beta, self._div.theta_max,
                                               self._ymax, self._umax, self.cfg)
            if scales is not None:
                f.reset()
                f.rescale(*scales)
                self._ident0 = f.snapshot()
                ev.update(kind="renormalize", rule=f"parameters blew up: y_scale = "
                                                   f"{scales[0]:.3g}, u_scale = {scales[1]:.3g}, "
                                                   f"identifier restarted")
            f.restore(self._ident0)
            self.merit.reset_lms()  # judge the restarted filter on its own errors
            self._conv.reset()
            self._div.reset()
            self._sync()
            if ev["kind"] == "reinit-identifier":
                self._episodes.reinit(self.events, ev, kk)
            else:
                self.events.append(ev)
            return
        self._last_info = {}
        self._rho_prev = self.rho
        try:
            new = decisions.propose(
                action, cfg=self.cfg, design=self.design, dt=self.dt,
                update_kind=self.update_kind, compensator=self.compensator, model=self.model,
                identifier=f, rho=self.rho, Q=self.Q, changes=self.changes,
                window=self._window, numerator=self.numerator,
                restart_updates=int(self._ident0.cnt[1]))
        except (ValueError, np.linalg.LinAlgError, ArithmeticError) as exc:
            ev.update(kind="rejected", rule=f"{action}: {exc}")
            self.events.append(ev)
            self._t_mod = t  # wait again before the next attempt
            return
        if new is None:
            self.events.append(ev)
            return
        self.rho, self._last_info = new.rho, new.info
        self._install(new.compensator, new.model, action, t, vals["sigma_i"])
        ev.update(installed(self.compensator))
        ev.update(dict(self._last_info))
        self.events.append(ev)

    def _install(self, new: Compensator, model: ModalModel | None, action: str, t: float,
                 sigma_i: float) -> None:
        old = self.compensator
        self._probation.end()  # a later install ends an earlier probation
        ms = self.merit.compiled_state
        loss_ref = rms_value(ms.s, ms.c, int(ms.cfg[0]), MERIT_C)  # before the reset below
        sigma_i_prev = self._sigma_i_prev
        xh = decisions.install_estimate(old.xh, None if model is None else model.n, action,
                                        self.update_kind)
        if xh is not None:
            new.reset(xh)
        if model is not None and action in ("add-mode", "remove-mode", "update-model"):
            self._sigma_i_prev = sigma_i
        self._switch(new, self.model if model is None else model, old, self.model, t,
                     {"add-mode": 1, "remove-mode": -1}.get(action, 0))
        y_ref, u_ref = self._y_ref if self._y_ref is not None else (self._ymax, self._umax)
        self._probation.start(self.cfg, action, t, self.dt, loss_ref, sigma_i_prev,
                              self._rho_prev, y_ref, u_ref)
        self._sync()

    # -- fallback (a failed probation is undone: :mod:`equivsys.controller.probation`) --------
    def _fallback(self, t: float, kk: int, rule: str) -> None:
        """Undo the install on probation: the compensator and design model installed before
        it come back (the fig V-4 "remove the last mode", without waiting for sigma_I)."""
        p = self._probation.end()
        assert p is not None
        bad, good, model = self.compensator, self._last_good, self._last_good_model
        seg = max(1, int(round(self.cfg.validate_segment_s / self.dt)))
        good.reset(fallback_estimate(bad.xh, model, decisions.window_records(self._window),
                                     seg, new_space=p.action == "update-model"
                                     and self.update_kind == "realize"))
        self.rho = p.rho
        self._sigma_i_prev = p.sigma_i_prev
        self._y_ref = (p.y_ref, p.u_ref)  # the failed install's record is no reference
        self._div.reset()
        self._switch(good, model, good, model, t,
                     {"add-mode": -1, "remove-mode": 1}.get(p.action, 0))
        self._sync()
        self.events.append({"t": t, "k": kk, "kind": "fallback", "rule": rule,
                            "action": p.undone(), "order": int(good.n)})

    def _switch(self, comp: Compensator, model: ModalModel, last_good: Compensator,
                last_good_model: ModalModel, t: float, modes: int) -> None:
        """Put ``comp`` (designed on ``model``) in the loop, a change at ``t``: the figures of
        merit and the convergence test start again; ``modes`` added (or, negative, removed)
        start a new IMLMS stage."""
        self.compensator, self.model = comp, model
        self._last_good, self._last_good_model = last_good, last_good_model
        self._open_loop = False
        self.changes += 1
        self._t_mod = t
        self.merit.reset()
        self._conv.reset()
        if modes:
            self._modes_added += modes
            self._restart_imlms()

    def _restart_imlms(self) -> None:
        """A new IMLMS stage over the updated model (:func:`~.supervise.stages.next_stage`)."""
        f = self.identifier
        if not isinstance(f, IMLMS):
            return
        self._drain()
        self.identifier = next_stage(f, self.model, self.imlms_options, self._modes_added,
                                     self.dt)
        self._ident0 = self.identifier.snapshot()
        self.merit.reset_lms()
        self._div.reset()
        if self._window is not None:
            self._window = NumeratorWindow(f.r, f.m, history=self.identifier.n_beta + 4,
                                           min_samples=self._window.min_samples,
                                           max_samples=self._window.max_samples)
