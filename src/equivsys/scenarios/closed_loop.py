"""Closed-loop scenarios: run the sampled-data loop and score it (the chapter VI plants).

:func:`run_closed_loop` runs the loop that :func:`~equivsys.scenarios.build.build_simulation`
builds (the plant, its faults, sensor and integration method, the command of eq 6.13, and a
fixed compensator or an adaptive controller); :func:`finish_closed_loop` and :func:`score`
turn the record into metrics: sigma_c (eq 5.34) per window, the closed-loop roots and the
regulator's dominant damping.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import numpy as np
from numpy.typing import ArrayLike

from equivsys.controller.limits import EXTREME_FACTOR
from equivsys.design import Compensator
from equivsys.design.stability import closed_loop_matrix
from equivsys.models import StateSpace, discretize
from equivsys.scenarios.build import build_simulation, continuous_plant, sample_period
from equivsys.scenarios.loader import Scenario, option
from equivsys.scenarios.verdict import divergence, verdict_y_limit
from equivsys.sim.loop import Record, Simulation

__all__ = ["closed_loop_poles", "damping", "finish_closed_loop", "run_closed_loop", "score",
           "settings_in_force"]


def closed_loop_poles(Phi: ArrayLike, Gamma: ArrayLike, H: ArrayLike,
                      comp: Compensator) -> np.ndarray:
    """Eigenvalues of the true plant (Phi, Gamma, H) in closed loop with ``comp``.

    State ``[x; xh]`` with ``u = -C xh`` and ``xh+ = Phi_m xh + Gamma_m u + K (H x - H_m xh)``.

    Parameters
    ----------
    Phi, Gamma, H : array_like
        Discrete plant matrices (n, n), (n, m), (r, n).
    comp : Compensator
        The compensator.

    Returns
    -------
    ndarray, shape (n + n_m,)
        Complex eigenvalues.
    """
    M = closed_loop_matrix(comp.Phi, comp.Gamma, comp.H, comp.K, comp.C, Phi_plant=Phi,
                           Gamma_plant=Gamma, H_plant=H)
    return np.linalg.eigvals(M)


def damping(z: complex, dt: float) -> tuple[float, float]:
    """Damping ratio and natural frequency (rad/s) of a z-plane root, via ``s = ln z / dt``.

    Parameters
    ----------
    z : complex
        Root.
    dt : float
        Sample period, s.

    Returns
    -------
    zeta, wn : float
        Damping ratio and natural frequency.

    Examples
    --------
    >>> zeta, wn = damping(0.7537 + 0.1598j, 0.05)
    >>> round(zeta, 2), round(wn, 2)
    (0.78, 6.68)
    """
    s = np.log(complex(z)) / dt
    wn = abs(s)
    return float(-s.real / wn) if wn > 0 else 1.0, float(wn)


def finish_closed_loop(scenario: Scenario, sim: Simulation) -> tuple[Record, Any, dict[str, Any]]:
    """Score a finished closed-loop simulation.

    Parameters
    ----------
    scenario : Scenario
        The scenario it was prepared from.
    sim : Simulation
        Run to the end.

    Returns
    -------
    record : Record
        The log (with the controller's events merged in time order).
    controller : Compensator or AdaptiveController
        The controller after the run.
    metrics : dict
        From :func:`score` (plus changes and skipped samples for an adaptive controller).
    """
    dt = sample_period(scenario)
    rec, ctl = sim.record, sim.controller
    adaptive = hasattr(ctl, "compensator")
    comp = ctl.compensator if adaptive else ctl
    if adaptive:
        rec.events = sorted(rec.events + ctl.events, key=lambda e: e["t"])
    metrics = score(scenario, rec, comp, continuous_plant(scenario), dt,
                    option(scenario, "command", "y_amp"),
                    option(scenario, "merit", "normalization"),
                    ctl.limits.y_limit if adaptive else None,
                    EXTREME_FACTOR * ctl.limits.loss_limit if adaptive else np.inf,
                    window_s=ctl.cfg.decision_interval_s if adaptive else None)
    metrics["ended_early_at_s"] = (float(rec.t[-1]) if getattr(sim, "ended_early", False)
                                   and rec.t.size else None)
    if adaptive:
        metrics["changes"] = ctl.changes
        metrics["skipped_samples"] = ctl.skipped
        metrics["final_order"] = int(comp.n)
        metrics.update(settings_in_force(ctl))
    return rec, ctl, metrics


def settings_in_force(ctl: Any) -> dict[str, Any]:
    """What an adaptive controller decided with, for a run's summary: the sigma_c goal, the
    decision interval, the limits in force (given or derived; an infinite one as None) and
    the design weights in force at the end (rho_C changes with the redesign-regulator action
    of fig V-3).

    Parameters
    ----------
    ctl : AdaptiveController
        The controller after the run.

    Returns
    -------
    dict
        ``setting_sigma_c_goal``, ``setting_decision_interval_s``, ``setting_u_limit``,
        ``setting_y_limit``, ``setting_loss_limit``, ``setting_rho_filter``,
        ``setting_rho_regulator`` (JSON numbers or None).

    Examples
    --------
    >>> from equivsys.scenarios import build_controller, load_scenario
    >>> s = settings_in_force(build_controller(load_scenario("helicopter-failure")))
    >>> s["setting_y_limit"] is None, s["setting_decision_interval_s"]
    (True, 1.0)
    """
    def number(v):
        v = None if v is None else float(v)
        return v if v is not None and np.isfinite(v) else None

    lim = ctl.limits
    return {"setting_sigma_c_goal": number(ctl.cfg.sigma_c_goal),
            "setting_decision_interval_s": number(ctl.cfg.decision_interval_s),
            "setting_u_limit": number(lim.u_limit), "setting_y_limit": number(lim.y_limit),
            "setting_loss_limit": number(lim.loss_limit),
            "setting_rho_filter": number(ctl.design.get("rho_filter")),
            "setting_rho_regulator": number(ctl.rho)}


def run_closed_loop(scenario: Scenario, seed: int,
                    progress: Callable[[int, int], None] | None = None
                    ) -> tuple[Record, Any, dict[str, Any]]:
    """Run a closed-loop scenario (fixed or adaptive controller) to the end.

    Parameters
    ----------
    scenario : Scenario
        Validated ``kind = "closed-loop"`` scenario.
    seed : int
        Seed; the plant noise and the sensor noise get independent child streams.
    progress : callable, optional
        ``progress(k, N)``.

    Returns
    -------
    record : Record
        The per-sample log.
    controller : Compensator or AdaptiveController
        The controller after the run.
    metrics : dict
        sigma_c (whole run and per ``[merit] windows``), closed-loop roots and stability.
    """
    sim = build_simulation(scenario, seed)
    sim.run(progress=progress)
    return finish_closed_loop(scenario, sim)


def score(scenario: Scenario, rec: Record, comp: Compensator, ss: StateSpace, dt: float,
          y_amp: float, normalization: str, y_limit: float | None = None,
          y_extreme: float = np.inf, window_s: float | None = None) -> dict[str, Any]:
    """Metrics of a closed-loop record: sigma_c per window and closed-loop roots.

    Parameters
    ----------
    scenario : Scenario
        The scenario (for ``[merit] windows``).
    rec : Record
        The run.
    comp : Compensator
        The compensator (for the closed-loop roots).
    ss : StateSpace
        Continuous plant before faults.
    dt : float
        Sample period.
    y_amp : float
        Command amplitude.
    normalization : str
        sigma_c divisor (see :class:`~equivsys.supervise.merit.MeritTracker`).
    y_limit : float, optional
        Output magnitude beyond which the record has diverged (default: the controller's
        ``y_limit`` or, when that is infinite, ``Y_FACTOR * y_amp`` of
        :mod:`equivsys.controller.limits`).
    y_extreme : float
        The controller's skip threshold (``EXTREME_FACTOR * loss_limit``): readings beyond
        it are not counted against ``y_limit``.
    window_s : float, optional
        The decision window of the divergence verdict (default: the scenario's
        ``[supervisor] decision_interval_s``, else 1 s).

    Returns
    -------
    dict
        JSON-friendly metrics. ``closed_loop_stable`` is the record's verdict
        (:func:`~equivsys.scenarios.verdict.divergence`, the reason in ``divergence``);
        ``final_loop_stable`` that of the last compensator's poles with the plant.
    """
    y_limit = verdict_y_limit(y_limit, y_amp)
    if window_s is None:
        window_s = float(scenario.data.get("supervisor", {}).get("decision_interval_s", 1.0))
    window = max(1, int(round(float(window_s) / dt)))
    div = {"y_amp": y_amp, "2y_amp": 2 * y_amp, "none": 1.0}.get(normalization)

    def sig(mask):
        e = rec.y_com[mask] - rec.y[mask]
        rms = float(np.sqrt(np.mean(np.sum(e**2, axis=1)))) if mask.any() else float("nan")
        scale = div if div is not None else float(np.sqrt(np.mean(np.sum(
            rec.y_com[mask] ** 2, axis=1)))) or 1.0
        return rms / scale

    m = {"samples": int(rec.t.size), "sigma_c": sig(np.ones(rec.t.size, bool)),
         "sigma_c_normalization": normalization}
    # sigma_c sums the squares over the outputs (eq 5.34); per output it is / sqrt(r)
    m["sigma_c_per_output"] = m["sigma_c"] / np.sqrt(rec.y.shape[1])
    e_plant = rec.y_com - rec.y_plant
    m["rms_plant_error"] = float(np.sqrt(np.mean(np.sum(e_plant**2, axis=1))))
    m["rms_sensor_error"] = float(np.sqrt(np.mean(np.sum((rec.y_com - rec.y) ** 2, axis=1))))
    for t0, t1 in option(scenario, "merit", "windows") or []:
        w = (rec.t >= t0) & (rec.t < t1)
        tag = f"{t0:g}_{t1:g}s"
        m[f"sigma_c_{tag}"] = sig(w)
        if w.any():
            pulses = w & np.any(rec.y_com != 0, axis=1)
            m[f"rms_plant_error_{tag}"] = float(np.sqrt(np.mean(np.sum(e_plant[w] ** 2, 1))))
            m[f"rms_sensor_error_{tag}"] = float(np.sqrt(np.mean(np.sum(
                (rec.y_com[w] - rec.y[w]) ** 2, 1))))
            if pulses.any():
                m[f"offset_plant_{tag}"] = float(np.mean(-e_plant[pulses]))
                m[f"offset_sensor_{tag}"] = float(np.mean(rec.y[pulses] - rec.y_com[pulses]))
    d = discretize(ss, dt)
    poles = closed_loop_poles(d.A, d.B, d.H, comp)
    m["closed_loop_max_abs_z"] = float(np.max(np.abs(poles)))
    # the design's last compensator with the plant before faults: its poles
    m["final_loop_stable"] = bool(m["closed_loop_max_abs_z"] < 1.0)
    # the record itself (equivsys.scenarios.verdict)
    why = divergence(rec.y, rec.y_com, rec.events, y_limit, window, y_extreme)
    m["closed_loop_stable"] = why is None
    m["divergence"] = why
    reg = comp.regulator_poles()
    dom = reg[np.argmax(np.abs(reg))]
    m["regulator_dominant_zeta"], m["regulator_dominant_wn"] = damping(dom, dt)
    m["events"] = len(rec.events)
    return m
