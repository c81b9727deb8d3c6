"""AdaptiveController: identifier + supervisor + compensator, one sample at a time.

The system of figures I-9 and V-2: a recursive identifier runs every sample in parallel with a
fixed compensator; a supervisor looks at the figures of merit at its decision instants and,
only when its rules say so, realizes a new model and installs a new compensator (spec 02
sections 7.4-8.5, spec 03 section 1). Identification results never reach the control path
between installs.

The controller knows no simulator: a plant reaches it only as measurements ``y(k)``; the
simulator's loop and a real rig drive the same :meth:`AdaptiveController.step`. A non-finite
measurement is not fed to the identifier: that sample's identification is skipped, the
estimator runs on its own prediction, and the sample is counted and recorded as an event.

Model updates (``[adaptive] update``):

* ``"gamma"`` (VI-A): the denominator is known and held; Gamma is re-estimated from the
  identified numerator with Phi and H known (:func:`~equivsys.supervise.assembly.
  gamma_from_numerator`), so the design weights stay in the original coordinates.
* ``"increment"`` (VI-B, VI-C): IMLMS identifies one new mode over the current model's
  denominator; the mode is split off by partial fractions, realized alone and appended as a
  modal block (possibly classified as sensor noise).
* ``"realize"`` (the LMS comparison of VI-B): the whole identified model is realized.

Known probe input (``[probe]``, off by default): a deterministic excitation the controller adds
to the compensator's control, pulses or doublets on one input at a time, alternating between the
inputs, during a time window (:func:`probe_schedule`, :func:`probe_value`). The applied control
``u = u_comp + probe`` is what the Kalman estimator and the identifier see, so a MIMO identifier
is excited along input directions the compensator alone never takes (section VI-B MIMO: the
rigid-only compensator drives both actuators along the rank-1 rigid-body input matrix). Its start
and stop are events in the run record.
"""

from __future__ import annotations

from collections import deque

import numpy as np

from equivsys.design import Compensator, design_compensator
from equivsys.identify import IMLMS, NumeratorWindow, estimate_increment
from equivsys.models import ArmaModel, combine_denominators
from equivsys.supervise.assembly import (
    Block,
    ModalModel,
    gamma_from_numerator,
    known_numerator,
    modal_coordinates,
    prior_numerator,
    realize_block,
    split_with_known,
)
from equivsys.supervise.checks import ConvergenceMonitor, DivergenceMonitor, pole_zero_issues
from equivsys.supervise.config import SupervisorConfig, SupervisorState
from equivsys.supervise.merit import MeritTracker
from equivsys.supervise.model_building import model_building_decision
from equivsys.supervise.restructure import restructure_decision

__all__ = ["AdaptiveController", "probe_schedule", "probe_value"]


def _poles_json(p) -> list[list[float]]:
    return [[float(np.real(z)), float(np.imag(z))] for z in np.asarray(p).ravel()]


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
        Decision logic and thresholds.
    design : dict
        Design weights: ``rho_filter``, ``rho_regulator`` and optionally ``Q``, ``Qu``.
    dt : float
        Sample period, s.
    y_amp : float
        Command amplitude (sigma_c normalization).
    update : {"gamma", "increment", "realize"}
        How a model update is formed (module docstring).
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
        Known probe input (keys of :func:`probe_schedule`: ``amplitude``, ``shape``,
        ``pulse_s``, ``period_s``, ``start_s``, ``until_s``); None or a zero amplitude: off.

    Examples
    --------
    >>> from equivsys.scenarios import load_scenario
    >>> ctl = AdaptiveController.from_config(load_scenario("helicopter-failure-batch-ls"))
    >>> u = ctl.step([0.0], [0.25]); u.shape
    (1,)
    """

    #: Not part of the saved state (see :mod:`equivsys.state`).
    _transient_attrs = ("_sim",)
    #: Defaults for state files written before the probe existed.
    probe = None
    _probe_on = False
    _probe_done = False

    def __init__(self, model: ModalModel, compensator: Compensator, identifier,
                 supervisor: SupervisorConfig, design: dict, dt: float, y_amp: float = 1.0, *,
                 update: str = "gamma", merit_normalization: str = "y_amp",
                 numerator: str = "adaptive", window=(400, 1000), imlms_options=None,
                 probe=None):
        if update not in ("gamma", "increment", "realize"):
            raise ValueError(f"update: expected gamma, increment or realize, got {update!r}")
        if numerator not in ("adaptive", "batch-ls"):
            raise ValueError(f"numerator: expected adaptive or batch-ls, got {numerator!r}")
        probe = probe_schedule(probe, compensator.m, dt)
        if probe is not None:
            self.probe = probe
        self.model = model
        self.compensator = compensator
        self.identifier = identifier
        self.cfg = supervisor
        self.design = dict(design)
        self.dt = float(dt)
        self.update_kind = update
        self.numerator = numerator
        self.imlms_options = dict(imlms_options or {})
        self.merit = MeritTracker(y_amp, merit_normalization)
        self.k = 0
        self.events: list[dict] = []
        self.skipped = 0
        self.changes = 0
        self.rho = float(self.design.get("rho_regulator", 1.0))
        self.Q = None if self.design.get("Q") is None else np.asarray(self.design["Q"], float)
        ticks = max(1, int(round(self.cfg.decision_interval_s / self.dt)))
        self._every = ticks
        self._conv = ConvergenceMonitor(max(1, int(round(self.cfg.convergence_window_s
                                                         / (ticks * self.dt)))),
                                        self.cfg.convergence_tol)
        self._div = DivergenceMonitor(self.cfg.sigma_lms_div,
                                      max(1, int(round(self.cfg.t_div_s / (ticks * self.dt)))))
        self._window = (NumeratorWindow(compensator.r, compensator.m,
                                        history=max(model.n, 1) + 4, min_samples=window[0],
                                        max_samples=window[1])
                        if numerator == "batch-ls" else None)
        self._ident0 = identifier.state_dict()
        self._armed = self.cfg.failure_at_s < 0
        self._t_mod = self.cfg.start_s
        self._sigma_i_prev = float("inf")
        self._modes_added = 0
        self._skipping = False
        self.last_prediction = None
        self.stopped = False
        self._ymax = 0.0
        self._umax = 0.0
        self._loss_count = 0
        self._open_loop = False
        self._last_good = compensator
        self._last_good_model = model
        # decision-tick history, bounded so that long runs keep flat memory
        self.trace: dict[str, deque] = {
            key: deque(maxlen=self.cfg.trace_limit)
            for key in ("t", "sigma_c", "sigma_i", "sigma_lms", "theta", "n_alpha", "b11")}

    # -- construction from a scenario -------------------------------------------------------
    @classmethod
    def from_config(cls, scenario) -> AdaptiveController:
        """Build from a scenario (or its data dict), as the simulator does.

        Parameters
        ----------
        scenario : Scenario or dict
            A closed-loop scenario with ``[adaptive]``, ``[supervisor]``, ``[identifier]``,
            ``[design]`` and ``[compensator]`` tables.

        Returns
        -------
        AdaptiveController
            Ready to :meth:`step`.
        """
        from equivsys.scenarios.adaptive import controller_from_scenario

        return controller_from_scenario(scenario)

    # -- checkpoints ---------------------------------------------------------------------------
    def save_state(self, path) -> None:
        """Save the complete state (identifier, compensator, model, supervisor, merit, trace).

        Written as ``path.json`` + ``path.npz`` (versioned, never pickle; see
        :mod:`equivsys.state`). Loading it and continuing gives the same outputs, bit for bit.

        Parameters
        ----------
        path : path-like
            File name without suffix.
        """
        from equivsys.state import save_state

        save_state(self, path, "adaptive-controller")

    @classmethod
    def load_state(cls, path) -> AdaptiveController:
        """Restore a controller saved by :meth:`save_state`.

        Parameters
        ----------
        path : path-like
            File name without suffix.

        Returns
        -------
        AdaptiveController
            The controller, ready to continue with :meth:`step`.
        """
        from equivsys.state import load_state

        return load_state(path, "adaptive-controller")

    # -- per sample ---------------------------------------------------------------------------
    @property
    def y_pred(self) -> np.ndarray:
        """The compensator's prediction ``H xh(k)`` of the next measurement."""
        return self.compensator.y_pred

    def step(self, y, y_com) -> np.ndarray:
        """One sample: control, estimator update, identification, merit, decisions.

        Parameters
        ----------
        y : array_like, shape (r,)
            Measurement ``y(k)`` (non-finite entries mark a bad sample).
        y_com : array_like, shape (r,)
            Command ``y_com(k)``.

        Returns
        -------
        ndarray, shape (m,)
            Control ``u(k)`` to hold until the next sample.
        """
        comp = self.compensator
        y = np.asarray(y, dtype=float).reshape(comp.r)
        y_com = np.asarray(y_com, dtype=float).reshape(comp.r)
        t = self.k * self.dt
        y_model = comp.y_pred
        u = comp.control(y_com)
        if self.probe is not None and not self._probe_done:
            u = self._add_probe(t, u)
        if np.all(np.isfinite(y)):
            self._ymax = max(self._ymax, float(np.max(np.abs(y))))
            self._umax = max(self._umax, float(np.max(np.abs(u))))
            comp.update(y, u)
            pred, _ = self.identifier.update(y, u)
            f = self.identifier
            if not (np.isfinite(f.alpha).all() and np.isfinite(f.beta).all()):
                # never keep a non-finite parameter: restart the filter at once (the
                # divergence monitor would otherwise only see it at the next decision)
                f.load_state_dict(self._ident0)
                self.merit.sigma_lms.reset()
                self.events.append({"t": t, "k": self.k, "kind": "reinit-identifier",
                                    "rule": "non-finite identifier parameters"})
                pred = None
            self.last_prediction = pred
            if self._window is not None:
                self._window.append(y, u)
            self.merit.update(y, y_com, pred, y_model)
            self._skipping = False
        else:
            comp.update(y_model, u)  # innovation zero: the estimator runs on its prediction
            self.skipped += 1
            if not self._skipping:
                self.events.append({"t": t, "k": self.k, "kind": "skip-sample",
                                    "rule": "non-finite measurement"})
            self._skipping = True
        if self.cfg.protect:
            u = self._protect(t, y, u)
        if self.cfg.failure_at_s >= 0 and not self._armed and t >= self.cfg.failure_at_s:
            self._armed = True
            self._t_mod = t
            self.merit.reset()
            self.events.append({"t": t, "k": self.k, "kind": "failure-flagged",
                                "rule": "failure detected (given)"})
        if self.cfg.logic != "none" and self.k % self._every == 0:
            self._decide(t)
        self.k += 1
        return u

    # -- known probe input ------------------------------------------------------------------------
    def _add_probe(self, t: float, u) -> np.ndarray:
        """``u`` plus the probe of sample ``k``; records the probe's start and stop."""
        p = probe_value(self.probe, self.k)
        on = p is not None
        if on != self._probe_on:
            pr = self.probe
            if on:
                rule = (f"probe schedule: {pr['shape']}s of {pr['pulse_s']:g} s every "
                        f"{pr['period_s']:g} s, inputs in turn, amplitude "
                        f"{np.round(pr['amplitude'], 6).tolist()}")
            else:
                rule = f"probe schedule: until_s = {pr['until_s']:g}"
            self.events.append({"t": t, "k": self.k, "kind": "probe-start" if on
                                else "probe-stop", "rule": rule})
            self._probe_on = on
            self._probe_done = not on
        return u + p if on else u

    def set_probe(self, probe) -> None:
        """Replace (or, with None, switch off) the known probe input from the next sample.

        The schedule's times are controller time (``k dt`` since the first sample). Invalid
        settings raise ``ValueError`` naming the key, and leave the controller untouched.
        Switching a running probe off records a ``probe-stop`` event at the next sample.

        Parameters
        ----------
        probe : dict or None
            As the ``probe`` argument of the constructor (:func:`probe_schedule`).

        Examples
        --------
        >>> from equivsys.scenarios import load_scenario
        >>> ctl = AdaptiveController.from_config(load_scenario("spacecraft-model-building"))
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
        if new is None:
            # keep the old schedule only to record its stop at the next sample
            if self.probe is not None and self._probe_on:
                self.probe = dict(self.probe, until_k=self.k, until_s=self.k * self.dt)
            else:
                self.probe, self._probe_done = None, False
            return
        self.probe, self._probe_done = new, False

    @property
    def probe_finished(self) -> bool:
        """True when no probe is configured, or its schedule has ended (stop recorded).

        The compiled loop (:func:`equivsys.sim.compiled.supported`) runs only then; while a
        probe may still act the samples run through :meth:`step`.

        Examples
        --------
        >>> from equivsys.scenarios import load_scenario
        >>> ctl = AdaptiveController.from_config(load_scenario("spacecraft-model-building"))
        >>> ctl.probe_finished
        True
        """
        return self.probe is None or self._probe_done

    def run_until(self, k_stop: int, plant, command, *, sensor=None, excitation=None):
        """Run the closed loop with ``plant`` up to sample ``k_stop`` on the compiled path.

        Between supervisor decision instants the samples run in one compiled kernel
        (:mod:`equivsys.sim.compiled`: plant, sensor, compensator, identifier, figures of
        merit); the decision samples, and any sample that needs Python (a fault, a non-finite
        measurement), run through :meth:`step`. The result is bit-identical to calling
        :meth:`step` sample by sample (with the plant advanced in between, as the simulator
        does). Call again with a larger ``k_stop`` to continue: the loop (plant, command,
        sensor) given at the first call is kept.

        Parameters
        ----------
        k_stop : int
            Stop before this sample index (0-based, counted from the first call).
        plant : Plant
            The continuous plant (advanced in place; the controller still sees only its
            measurements).
        command : array_like, shape (N, r)
            Commanded outputs for the whole run (N >= k_stop).
        sensor : Sensor, optional
            Sensor errors.
        excitation : array_like, shape (N, m), optional
            Added to the control before the actuator.

        Returns
        -------
        Record
            The log of the samples run so far (:class:`~equivsys.sim.loop.Record`; arrays of
            length N, filled up to ``k_stop``).

        Examples
        --------
        >>> import numpy as np
        >>> from equivsys.scenarios import load_scenario
        >>> from equivsys.scenarios.closed_loop import build_plant_and_sensor
        >>> sc = load_scenario("spacecraft-model-building")
        >>> ctl = AdaptiveController.from_config(sc)
        >>> plant, sensor = build_plant_and_sensor(sc, sc.data.get("seed", 0))
        >>> rec = ctl.run_until(100, plant, np.full((200, 1), 0.5), sensor=sensor)
        >>> ctl.k, plant.k
        (100, 100)
        """
        from equivsys.sim.loop import Simulation

        sim = getattr(self, "_sim", None)
        if sim is None or sim.plant is not plant:
            sim = Simulation(plant, self, command, sensor=sensor, excitation=excitation)
            self._sim = sim
        k_stop = int(k_stop)
        if not 0 <= k_stop <= sim.N:
            raise ValueError(f"k_stop: expected 0 <= k_stop <= {sim.N}, got {k_stop}")
        sim.run(until=k_stop)
        return sim.record

    # -- protective rules (spec 02 section 8.4 items 1-2; opt-in) -----------------------------
    def _protect(self, t: float, y, u) -> np.ndarray:
        cfg = self.cfg
        finite = np.all(np.isfinite(y))
        ymax = float(np.max(np.abs(y))) if finite else float("inf")
        self._loss_count = self._loss_count + 1 if finite and ymax >= cfg.loss_limit else 0
        if self.stopped or self._loss_count >= max(1, round(cfg.loss_duration_s / self.dt)):
            if not self.stopped:
                self.events.append({"t": t, "k": self.k, "kind": "loss-of-control",
                                    "rule": f"|y| = {ymax:.3g} >= loss_limit {cfg.loss_limit}"})
            self.stopped = True
            return np.zeros_like(u)
        if self._open_loop:
            return np.zeros_like(u)
        umax = float(np.max(np.abs(u)))
        if umax < cfg.u_limit and ymax <= cfg.y_limit:
            return u
        if not finite:
            return u
        rule = (f"control saturation |u| = {umax:.3g}" if umax >= cfg.u_limit
                else f"output |y| = {ymax:.3g} beyond y_limit")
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
        self.identifier.load_state_dict(self._ident0)  # restart identification
        self.merit.reset()
        self._conv.reset()
        self._div.reset()
        self._t_mod = t
        self.events.append({"t": t, "k": self.k, "kind": "protect", "rule": rule,
                            "action": action + ", identification restarted"})
        return u

    # -- supervisor -------------------------------------------------------------------------
    def _theta(self) -> np.ndarray:
        return np.concatenate([np.ravel(self.identifier.alpha), np.ravel(self.identifier.beta)])

    def _beta(self, alpha_full, n_beta) -> np.ndarray:
        if self._window is not None and self._window.ready:
            return self._window.estimate(alpha_full, n_beta)
        return self.identifier.beta

    def _decide(self, t: float) -> None:
        vals = self.merit.values()
        ys = float(np.max(getattr(self.identifier, "_ysr", [1.0])))
        theta = self._theta()
        self._conv.push(theta)
        diverging = self._div.update(vals["sigma_lms"] / ys, theta)
        tr = self.trace
        tr["t"].append(t)
        for key in ("sigma_c", "sigma_i", "sigma_lms"):
            tr[key].append(vals[key])
        tr["theta"].append(theta)
        tr["n_alpha"].append(int(np.size(self.identifier.alpha)))
        tr["b11"].append(self._b11() if self.update_kind == "gamma" else np.nan)
        st = SupervisorState(t=t, t_mod=self._t_mod, sigma_c=vals["sigma_c"],
                             sigma_i=vals["sigma_i"], sigma_i_prev=self._sigma_i_prev,
                             sigma_lms=vals["sigma_lms"] / ys, converged=self._conv.converged(),
                             diverging=diverging, modes_added=self._modes_added,
                             changes=self.changes, armed=self._armed)
        fn = restructure_decision if self.cfg.logic == "restructure" else model_building_decision
        action, rule = fn(st, self.cfg)
        if action in ("none", "wait"):
            return
        ev = {"t": t, "k": self.k, "kind": action, "rule": rule, "sigma_c": vals["sigma_c"],
              "sigma_i": vals["sigma_i"], "sigma_lms": vals["sigma_lms"] / ys}
        if action == "reinit-identifier":
            f = self.identifier
            blown = not np.all(np.isfinite(theta)) or np.max(np.abs(theta)) > self._div.theta_max
            if self.cfg.protect and self.cfg.renormalize and blown and hasattr(f, "rescale"):
                ys = max(self._ymax, 1e-12)
                us = max(self._umax, 1e-12)
                f.reset()
                f.rescale(ys, us)
                self._ident0 = f.state_dict()
                ev.update(kind="renormalize", rule=f"parameters blew up: y_scale = {ys:.3g}, "
                                                   f"u_scale = {us:.3g}, identifier restarted")
            self.identifier.load_state_dict(self._ident0)
            self.merit.sigma_lms.reset()  # judge the restarted filter on its own errors
            self._conv.reset()
            self._div.reset()
            self.events.append(ev)
            return
        try:
            new, model = self._new_compensator(action)
        except (ValueError, np.linalg.LinAlgError, ArithmeticError) as exc:
            ev.update(kind="rejected", rule=f"{action}: {exc}")
            self.events.append(ev)
            self._t_mod = t  # wait again before the next attempt
            return
        if new is None:
            self.events.append(ev)
            return
        self._install(new, model, action, st)
        ev.update(order=int(self.compensator.n),
                  poles=_poles_json(np.linalg.eigvals(self.compensator.Phi)),
                  regulator_poles=_poles_json(self.compensator.regulator_poles()))
        ev.update({k: v for k, v in getattr(self, "_last_info", {}).items()})
        self.events.append(ev)

    def _b11(self, beta=None) -> float:
        """b_11 of the continuous input matrix of the model with the identified numerator.

        ``beta``: the numerator (default: the identifier's current one; the compiled loop
        passes the one of a past decision tick).
        """
        from equivsys.supervise.assembly import continuous_input_matrix

        A_c = self.design.get("A_continuous")
        if A_c is None:
            return float("nan")
        Phi, _, H = self.model.assemble()
        G = gamma_from_numerator(Phi, H, self.identifier.beta if beta is None else beta)
        return float(continuous_input_matrix(A_c, G, self.dt)[0, 0])

    def _design(self, Phi, Gamma, H, noise=None, rho=None, Q=None,
                disturbance=None) -> Compensator:
        d = self.design
        comp = design_compensator(Phi, Gamma, H, d["rho_filter"], rho or self.rho,
                                  Q=Q, Qu=d.get("Qu"), noise_states=noise or None,
                                  disturbance_states=disturbance or None,
                                  setpoint=d.get("setpoint", "pinv"))
        # the regulator is judged on the states it regulates: noise and disturbance modes are
        # uncontrollable and keep their own (possibly undamped) eigenvalues in Phi - Gamma C
        p = list(comp.regulated_states)
        reg = np.linalg.eigvals(comp.Phi[np.ix_(p, p)] - comp.Gamma[p] @ comp.C[:, p])
        if np.max(np.abs(reg)) >= 1.0 or np.max(np.abs(comp.estimator_poles())) >= 1.0:
            raise ValueError("designed loop is not stable on its model")
        return comp

    def _new_compensator(self, action: str):
        self._last_info = {}
        if action == "redesign-regulator":
            self.rho *= self.cfg.g_rho
            Q = None if self.Q is None else self.Q * self.cfg.g_rho ** (self.changes + 1)
            return self.compensator.with_regulator(self.rho, Q=Q, Qu=self.design.get("Qu")), None
        if action == "update-model" and self.update_kind == "gamma":
            Phi, _, H = self.model.assemble()
            beta = self._beta(self.model.alpha(), self.identifier.n_beta)
            issues = pole_zero_issues(ArmaModel(self.model.alpha(), beta),
                                      zero_max=self.cfg.zero_max)
            self._check_issues(issues)
            G = gamma_from_numerator(Phi, H, beta)
            model = ModalModel([Block(Phi, G, H, "identified Gamma", known=True)], self.dt)
            self._last_info = {"b11": self._b11_from(G)}
            return self._design(Phi, G, H, Q=self.Q), model
        if action == "update-model":  # whole-model realization
            from equivsys.realize import realize

            f = self.identifier
            mdl = ArmaModel(f.alpha, self._beta(f.alpha, f.n_beta), dt=self.dt)
            self._check_issues(pole_zero_issues(mdl, zero_max=self.cfg.zero_max))
            res = realize(mdl)
            # design in real modal coordinates: the canonical form is too ill-conditioned for
            # the Riccati solvers beyond order ~4 (same transfer function)
            A_m, B_m, H_m, _ = modal_coordinates(res.A, res.B, res.H)
            model = ModalModel([Block(A_m, B_m, H_m, "LMS whole model")], self.dt)
            self._last_info = {"identified_poles": _poles_json(mdl.poles())}
            return self._design(A_m, B_m, H_m), model
        if action == "add-mode":
            f = self.identifier
            a_known, a_inc = f.known_alpha, f.alpha
            if self._window is not None and self._window.ready:
                # batch counterpart of the equation-error IMLMS (its least-squares asymptote);
                # coefficients with a zero step size stay at their preset (eq 6.25)
                held = np.where(np.asarray(f._mua) == 0.0, a_inc, np.nan)
                Yw, Uw = self._window.records()
                a_inc, beta = estimate_increment(Yw, Uw, a_known, f.p, f.n_beta,
                                                 alpha_fixed=held)
                full = ArmaModel(combine_denominators(a_known, a_inc), beta)
            else:
                full = ArmaModel(f.combined_alpha, self._beta(f.combined_alpha, f.n_beta))
            issues = pole_zero_issues(ArmaModel(a_inc, np.ones((1, 1, 1))), check_zeros=False)
            # a blown-up alpha_1 (e.g. stale stores after a sensor dropout) gives a real pair
            # z, 1/z with |z| >> 1 that the negative-real test does not see
            issues += [f"unstable incremental pole |z| = {abs(z):.4g}"
                       for z in np.roots(np.r_[1.0, -a_inc]) if abs(z) > 1.01]
            self._check_issues(issues)
            # the known part's numerator is known too: hold it (free split: split_increment)
            M_mode = split_with_known(full, a_known, known_numerator(self.model), a_inc)
            block = realize_block(a_inc, M_mode, self.dt)
            influence = float(np.max(np.abs(M_mode)))
            block.label = f"mode {self.model.n_blocks + 1} (IMLMS)"
            block.info["control_influence"] = influence
            uncontrollable = influence < self.cfg.controllability_tol
            # VI-C: an uncontrollable mode is sensor noise (case c) or a plant mode the
            # regulator counteracts by feedforward (case b)
            block.noise = self.cfg.classify_noise and uncontrollable
            block.disturbance = uncontrollable and not self.cfg.classify_noise
            model = self.model.copy()
            model.add(block)
            Phi, G, H = model.assemble()
            self._last_info = {"identified_poles": _poles_json(np.roots(np.r_[1.0, -a_inc])),
                               "control_influence": influence, "noise": bool(block.noise),
                               "uncontrollable": bool(uncontrollable)}
            return self._design(Phi, G, H, noise=model.noise_states(),
                                disturbance=model.disturbance_states()), model
        if action == "remove-mode":
            model = self.model.copy()
            model.remove_last()
            Phi, G, H = model.assemble()
            return self._design(Phi, G, H, noise=model.noise_states(),
                                disturbance=model.disturbance_states()), model
        return None, None

    def _b11_from(self, G) -> float:
        from equivsys.supervise.assembly import continuous_input_matrix

        A_c = self.design.get("A_continuous")
        return float("nan") if A_c is None else float(
            continuous_input_matrix(A_c, G, self.dt)[0, 0])

    def _check_issues(self, issues: list[str]) -> None:
        if not issues:
            return
        if self.cfg.pole_zero == "reject":
            raise ValueError("pole/zero check: " + "; ".join(issues))
        if self.cfg.pole_zero == "record":
            self._last_info["pole_zero_issues"] = issues

    def _install(self, new: Compensator, model: ModalModel | None, action: str,
                 st: SupervisorState) -> None:
        old = self.compensator
        self._last_good, self._last_good_model = old, self.model
        self._open_loop = False
        if model is not None:
            if model.n == old.n and action in ("update-model",) and self.update_kind == "gamma":
                new.reset(old.xh)
            elif model.n > old.n:  # blocks appended: keep the retained estimates
                new.reset(np.concatenate([old.xh, np.zeros(model.n - old.n)]))
            elif model.n < old.n:
                new.reset(old.xh[: model.n])
            if action in ("add-mode", "remove-mode", "update-model"):
                self._sigma_i_prev = st.sigma_i
            self.model = model
        else:
            new.reset(old.xh)
        self.compensator = new
        self.changes += 1
        self._t_mod = st.t
        self.merit.reset()
        self._conv.reset()
        if action == "add-mode":
            self._modes_added += 1
            self._restart_imlms()
        elif action == "remove-mode":
            self._modes_added -= 1
            self._restart_imlms()

    def _stage_option(self, key: str, stage: int, p: int, default=None):
        """Option ``key`` for IMLMS stage ``stage`` (0-based).

        ``alpha0`` and ``mu_alpha`` may hold one ``p``-vector per stage, concatenated (stage i
        uses entries ``i p .. (i + 1) p - 1``; the last stage's values are reused beyond that);
        ``mu_beta`` may be a scalar or one value per stage. A scalar applies to every stage.
        """
        o = self.imlms_options
        if key not in o or o[key] is None:
            return default
        return stage_value(o[key], stage, p if key != "mu_beta" else 1)

    def _restart_imlms(self) -> None:
        f = self.identifier
        if not isinstance(f, IMLMS):
            return
        o = self.imlms_options
        known = self.model.alpha()
        p = o.get("p", f.p)
        n_beta = known.size + p
        stage = self._modes_added
        a0 = self._stage_option("alpha0", stage, p)
        a0 = np.zeros(p) if a0 is None else np.asarray(a0, dtype=float).reshape(p)
        self.identifier = IMLMS(known, p, f.m, f.r, self._stage_option("mu_alpha", stage, p, 0.0),
                                self._stage_option("mu_beta", stage, p, 0.0), n_beta=n_beta,
                                regressor=f.regressor,
                                normalization=o.get("normalization", "consistent"),
                                y_scale=o.get("y_scale", 1.0), u_scale=o.get("u_scale", 1.0),
                                guard=o.get("guard", "count"),
                                alpha0=a0, beta0=prior_numerator(known_numerator(self.model),
                                                                  a0),
                                dt=self.dt)
        self._ident0 = self.identifier.state_dict()
        self.merit.sigma_lms.reset()
        self._div.reset()
        if self._window is not None:
            self._window = NumeratorWindow(f.r, f.m, history=n_beta + 4,
                                           min_samples=self._window.min_samples,
                                           max_samples=self._window.max_samples)


def stage_value(value, stage: int, p: int):
    """The slice of a per-stage IMLMS option for one stage (see ``[identifier]`` docs).

    Parameters
    ----------
    value : float or array_like
        A scalar (every stage), a ``p``-vector (every stage) or ``k p`` values (k stages,
        concatenated).
    stage : int
        0-based stage (number of modes added so far).
    p : int
        Entries per stage.

    Returns
    -------
    float or ndarray
        The stage's value.

    Examples
    --------
    >>> stage_value([1.99, -1.0, 1.98, -1.0], 1, 2).tolist()
    [1.98, -1.0]
    >>> stage_value(0.5, 3, 2)
    0.5
    """
    a = np.asarray(value, dtype=float)
    if a.ndim == 0 or a.size == 1 and p == 1:
        return float(a.ravel()[0]) if a.ndim else float(a)
    a = a.ravel()
    if a.size % p:
        raise ValueError(f"identifier: per-stage option of length {a.size} is not a multiple "
                         f"of p = {p}")
    k = min(stage, a.size // p - 1)
    out = a[k * p:(k + 1) * p]
    return float(out[0]) if p == 1 else out


#: Probe pulse shapes: one pulse of ``+a``, or a doublet ``+a`` then ``-a`` (zero mean, no net
#: impulse: a rigid body is moved but not set drifting).
PROBE_SHAPES = ("doublet", "pulse")
_PROBE_KEYS = ("amplitude", "shape", "pulse_s", "period_s", "start_s", "until_s")


def _probe_number(cfg, key, default, lo, strict, what):
    v = cfg.get(key, default)
    ok = (isinstance(v, int | float | np.integer | np.floating) and not isinstance(v, bool)
          and bool(np.isfinite(v)) and (v > lo if strict else v >= lo))
    if not ok:
        raise ValueError(f"probe.{key}: expected {what}, got {v!r}")
    return float(v)


def probe_schedule(probe, m: int, dt: float) -> dict | None:
    """Validate a probe configuration and convert its times to sample counts.

    Pulse ``i`` (``i = 0, 1, ...``, one every ``period_s`` from ``start_s``) goes to input
    ``i mod m`` alone, with that input's amplitude: a ``"pulse"`` of ``+a`` for ``pulse_s``,
    or a ``"doublet"`` of ``+a`` for ``pulse_s`` then ``-a`` for ``pulse_s``. The probe acts
    from ``start_s`` up to (not including) ``until_s``. Times are rounded to whole samples.

    Parameters
    ----------
    probe : dict or None
        ``amplitude`` (number, or one number per input, >= 0; default 0 = off), ``shape``
        (``"doublet"``, default, or ``"pulse"``), ``pulse_s`` (> 0, at least one sample;
        default 1.0), ``period_s`` (time between pulse starts, at least one pulse (doublet:
        two) long; default 10.0), ``start_s`` (>= 0, default 0.0), ``until_s`` (> start_s,
        default: never stops).
    m : int
        Number of inputs.
    dt : float
        Sample period, s.

    Returns
    -------
    dict or None
        The schedule (the values above plus ``pulse_n``, ``period_n``, ``start_k`` and
        ``until_k`` in samples, ``until_k = -1`` for never), or None when the probe is off.

    Raises
    ------
    ValueError
        A bad value; the message names the key (``probe.<key>``) and what was expected.

    Examples
    --------
    >>> s = probe_schedule({"amplitude": [0.1, 0.2], "pulse_s": 1.0, "period_s": 5.0,
    ...                     "until_s": 20.0}, 2, 0.05)
    >>> s["pulse_n"], s["period_n"], s["start_k"], s["until_k"]
    (20, 100, 0, 400)
    >>> probe_schedule({"amplitude": 0.0}, 2, 0.05) is None
    True
    >>> probe_schedule({"amplitude": 0.1, "pulse_s": 3.0, "period_s": 5.0}, 1, 0.05)
    Traceback (most recent call last):
    ...
    ValueError: probe.period_s: expected >= 6 s (two pulse_s: a doublet), got 5.0
    """
    if probe is None:
        return None
    if not isinstance(probe, dict):
        raise ValueError(f"probe: expected a table (dict) of {', '.join(_PROBE_KEYS)}, "
                         f"got {type(probe).__name__}")
    for key in probe:
        if key not in _PROBE_KEYS:
            raise ValueError(f"probe.{key}: unknown key (expected one of "
                             f"{', '.join(_PROBE_KEYS)})")
    a = probe.get("amplitude", 0.0)
    try:
        amp = np.asarray(a, dtype=float)
    except (TypeError, ValueError):
        amp = np.array([np.nan])
    if amp.ndim == 0:
        amp = np.full(m, float(amp))
    if (isinstance(a, bool) or amp.shape != (m,) or not np.all(np.isfinite(amp))
            or np.any(amp < 0)):
        what = "a number >= 0" + (f" or {m} numbers >= 0 (one per input)" if m > 1 else "")
        raise ValueError(f"probe.amplitude: expected {what}, got {a!r}")
    shape = probe.get("shape", "doublet")
    if shape not in PROBE_SHAPES:
        raise ValueError(f"probe.shape: expected one of {', '.join(PROBE_SHAPES)}, "
                         f"got {shape!r}")
    pulse_s = _probe_number(probe, "pulse_s", 1.0, 0.0, True, "a number > 0, s")
    period_s = _probe_number(probe, "period_s", 10.0, 0.0, True, "a number > 0, s")
    start_s = _probe_number(probe, "start_s", 0.0, 0.0, False, "a number >= 0, s")
    until = probe.get("until_s")
    until_s = (float("inf") if until is None else
               _probe_number(probe, "until_s", None, start_s, True, f"a number > start_s "
                             f"= {start_s:g}, s"))
    pulse_n = int(round(pulse_s / dt))
    if pulse_n < 1:
        raise ValueError(f"probe.pulse_s: expected at least one sample period ({dt:g} s), "
                         f"got {pulse_s!r}")
    per_pulse = 2 if shape == "doublet" else 1
    period_n = int(round(period_s / dt))
    if period_n < per_pulse * pulse_n:
        what = "two pulse_s: a doublet" if per_pulse == 2 else "pulse_s"
        raise ValueError(f"probe.period_s: expected >= {per_pulse * pulse_s:g} s ({what}), "
                         f"got {period_s!r}")
    start_k = int(round(start_s / dt))
    until_k = -1 if until is None else int(round(until_s / dt))
    if until_k != -1 and until_k <= start_k:
        raise ValueError(f"probe.until_s: expected at least one sample after start_s "
                         f"= {start_s:g}, got {until_s!r}")
    if not np.any(amp > 0):
        return None
    return {"amplitude": amp, "shape": shape, "pulse_s": pulse_s, "period_s": period_s,
            "start_s": start_s, "until_s": until_s, "pulse_n": pulse_n, "period_n": period_n,
            "start_k": start_k, "until_k": until_k}


def probe_value(schedule: dict | None, k: int) -> np.ndarray | None:
    """The probe added to the control at sample ``k``.

    Parameters
    ----------
    schedule : dict or None
        From :func:`probe_schedule`.
    k : int
        Sample index (controller time ``k dt``).

    Returns
    -------
    ndarray, shape (m,), or None
        The probe (zero between pulses) while the schedule is on; None outside it.

    Examples
    --------
    >>> s = probe_schedule({"amplitude": 0.5, "pulse_s": 0.1, "period_s": 0.4}, 2, 0.1)
    >>> [probe_value(s, k).tolist() for k in range(6)]
    [[0.5, 0.0], [-0.5, 0.0], [0.0, 0.0], [0.0, 0.0], [0.0, 0.5], [0.0, -0.5]]
    """
    if schedule is None:
        return None
    j = k - schedule["start_k"]
    if j < 0 or 0 <= schedule["until_k"] <= k:
        return None
    amp = schedule["amplitude"]
    out = np.zeros(amp.size)
    n, phase = divmod(j, schedule["period_n"])
    i = n % amp.size
    if phase < schedule["pulse_n"]:
        out[i] = amp[i]
    elif schedule["shape"] == "doublet" and phase < 2 * schedule["pulse_n"]:
        out[i] = -amp[i]
    return out
