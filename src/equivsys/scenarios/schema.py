"""Declarative schema of scenario files (TOML); see ``docs/scenarios.md``.

A scenario is a TOML document whose top-level tables are listed in :data:`SCHEMA`. Each table
maps key names to a :class:`Key` (type, whether required, constraints, default). Unknown keys
are errors. The schema grows by adding tables or keys here, never by replacing it.

Defaults are declared here, once: the builders of :mod:`equivsys.scenarios.build` read every
key through :func:`~equivsys.scenarios.loader.option`, which returns :attr:`Key.default` when
the key is absent. Two tables keep their defaults with the object that owns them (named by
:attr:`Table.defaults_in`): ``[supervisor]`` those of
:class:`~equivsys.supervise.config.SupervisorConfig`, ``[probe]`` those of
:func:`~equivsys.probe.probe_schedule`.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

__all__ = ["Key", "Table", "SCHEMA", "MAX_STATES", "MAX_SAMPLES", "MAX_SUBSTEPS", "MAX_STEPS",
           "MAX_COEFFICIENT", "MAX_NAME"]

#: Bounds that protect the loader from absurd sizes (scenario files are data, never code).
MAX_STATES = 64
MAX_SAMPLES = 50_000_000
#: Most RK2 steps per sample, and most RK2 steps in a whole run (samples times substeps).
MAX_SUBSTEPS = 1000
MAX_STEPS = 500_000_000
#: Largest magnitude of a plant coefficient (A, B, H, modes, chain), state, noise or fault
#: factor: beyond it the discretization or the simulation overflows long before anything
#: physical happens.
MAX_COEFFICIENT = 1e6
#: Largest design weight (rho_K, rho_C): beyond it the Riccati equations of chapter V overflow.
MAX_WEIGHT = 1e9
#: Longest scenario name (a folder name: no separators, no "..").
MAX_NAME = 100


@dataclass(frozen=True)
class Key:
    """One scenario key.

    Parameters
    ----------
    kind : str
        ``"str"``, ``"int"``, ``"float"``, ``"bool"``, ``"matrix"`` (list of equal-length lists of
        numbers), ``"vector"`` (list of numbers), ``"number-or-vector"``, ``"array"`` (nested
        lists of numbers, any depth), ``"int-list"``, ``"table-list"`` (list of tables validated
        by ``item``), ``"table"`` (free table of numbers / lists of numbers) or ``"any-number"``.
    required : bool
        Whether the key must be present.
    choices : tuple, optional
        Allowed values for a string key.
    positive : bool
        Require a number > 0 (every entry for vectors).
    nonneg : bool
        Require a number >= 0 (every entry for vectors).
    max_abs : float, optional
        Largest magnitude allowed (every entry for vectors and matrices).
    doc : str
        One-line description (used by ``docs/scenarios.md``).
    item : Table, optional
        Schema of each element of a ``"table-list"``.
    default : object, optional
        The value the builders use when the key is absent. None: the key has no default (it
        is off, or its value is derived from other keys, as ``doc`` says).
    required_unless : str
        A top-level table whose presence makes the key optional (its value then derived);
        without that table the key is required. Empty: ``required`` alone decides.

    Examples
    --------
    >>> Key("float", positive=True, default=0.005, doc="step size").default
    0.005
    """

    kind: str
    required: bool = False
    choices: tuple = ()
    positive: bool = False
    nonneg: bool = False
    max_abs: float | None = None
    doc: str = ""
    item: Table | None = None
    default: Any = None
    required_unless: str = ""


@dataclass(frozen=True)
class Table:
    """A TOML table with a fixed set of keys.

    Parameters
    ----------
    keys : dict
        Key name to :class:`Key`.
    required : bool
        Whether the table must be present.
    doc : str
        One-line description.
    defaults_in : str, optional
        Dotted name of the object that holds the defaults of this table's keys, for the tables
        whose defaults are not declared here (``[supervisor]``, ``[probe]``).
    required_unless : str
        A top-level table whose presence makes this table optional; without it the table is
        required. Empty: ``required`` alone decides.

    Examples
    --------
    >>> t = Table({"rate_hz": Key("float", required=True)}, required=True, doc="sampling")
    >>> sorted(t.keys)
    ['rate_hz']
    """

    keys: dict[str, Key] = field(default_factory=dict)
    required: bool = False
    doc: str = ""
    defaults_in: str = ""
    required_unless: str = ""


_MODE = Table(
    {
        "omega": Key("float", required=True, positive=True, max_abs=MAX_COEFFICIENT,
                     doc="natural frequency, rad/s"),
        "zeta": Key("float", required=True, nonneg=True, max_abs=100.0, doc="damping ratio"),
        "b": Key("float", required=True, max_abs=MAX_COEFFICIENT,
                 doc="input gain of the mode (eq 3.27)"),
        "h": Key("float", required=True, max_abs=MAX_COEFFICIENT,
                 doc="output gain of the mode (eq 3.28)"),
    },
    doc="one second-order mode, blocks (3.26)-(3.28)",
)


#: The largest seed: a checkpoint stores it as a 64-bit signed integer.
MAX_SEED = (1 << 63) - 1

SCHEMA: dict[str, Key | Table] = {
    "name": Key("str", required=True,
                doc="scenario name, the output folder's (no path separators, no '..', not "
                    "starting with '.')"),
    "description": Key("str", doc="what the scenario reproduces"),
    "kind": Key(
        "str",
        required=True,
        choices=("identification", "closed-loop"),
        doc="open-loop identification demo or closed-loop run",
    ),
    "seed": Key("int", nonneg=True, max_abs=MAX_SEED, default=0,
                doc="seed of the numpy Generator (at most 2**63 - 1)"),
    "plant": Table(
        {
            "A": Key("matrix", max_abs=MAX_COEFFICIENT, doc="continuous dynamics matrix (n, n)"),
            "B": Key("matrix", max_abs=MAX_COEFFICIENT, doc="continuous input matrix (n, m)"),
            "H": Key("matrix", max_abs=MAX_COEFFICIENT, doc="output matrix (r, n)"),
            "modes": Key("table-list", item=_MODE, doc="modal form (3.26)-(3.28) instead of A/B/H"),
            "x0": Key("vector", max_abs=MAX_COEFFICIENT,
                      doc="initial state (default: at rest, zero)"),
            "chain": Key(
                "table",
                doc="mass-spring chain {masses, springs, zeta, actuators, sensors} (VI-B): "
                    "masses and springs > 0, zeta >= 0, actuators and sensors mass indices",
            ),
            "process_noise_std": Key(
                "number-or-vector", nonneg=True, default=0.0, max_abs=MAX_COEFFICIENT,
                doc="white noise added to the held input"
            ),
        },
        required_unless="model",
        doc="the true continuous LTI plant, simulated; a file with a [model] and no [plant] "
            "only builds a controller",
    ),
    "model": Table(
        {
            "A": Key("matrix", max_abs=MAX_COEFFICIENT, doc="continuous dynamics matrix (n, n)"),
            "B": Key("matrix", max_abs=MAX_COEFFICIENT, doc="continuous input matrix (n, m)"),
            "H": Key("matrix", max_abs=MAX_COEFFICIENT, doc="output matrix (r, n)"),
            "modes": Key("table-list", item=_MODE, doc="modal form (3.26)-(3.28) instead of A/B/H"),
            "known_modes": Key("int-list",
                               doc="1-based modes the design model starts with and the IMLMS "
                                   "holds fixed, numbered by natural frequency "
                                   "(equivsys.controller.for_model.nominal_modes; default: all)"),
            "identifier": Key("str", choices=("lms", "imlms"),
                              doc="'lms': denominator held, Gamma re-estimated (VI-A, fig V-3); "
                                  "'imlms': modes added (VI-B, fig V-4); default: 'lms' when "
                                  "every mode is known, else 'imlms'"),
            "mu": Key("float", positive=True,
                      doc="LMS step size in YNORM/UNORM units (default: the rule of "
                          "equivsys.controller.for_model)"),
            "merit_window_s": Key("float", positive=True, max_abs=MAX_COEFFICIENT,
                                  doc="sliding window of the figures of merit, s (default: "
                                      "since the last change)"),
        },
        doc="the nominal model the adaptive controller is built for, by "
            "AdaptiveController.for_model (every setting derived from it; [supervisor] and "
            "[design] keys given replace the derived ones); the true plant is [plant]. Not "
            "with [adaptive], [compensator] or [identifier]",
    ),
    "sampling": Table(
        {
            "rate_hz": Key("float", required=True, positive=True, max_abs=MAX_COEFFICIENT,
                           doc="sample rate, Hz"),
            "duration_s": Key("float", positive=True,
                              doc="run length, s (needed to simulate; building a controller "
                                  "does not need it)"),
        },
        required=True,
        doc="sampling and run length",
    ),
    "input": Table(
        {
            "type": Key(
                "str",
                required=True,
                choices=("table-3.1", "pulsed", "square"),
                doc="identification input (Table 3.1 schedule, eq 3.11 pulsed wave, square wave)",
            ),
            "u_con": Key("float", default=0.0, max_abs=MAX_COEFFICIENT, doc="constant part"),
            "u_amp": Key("float", nonneg=True, default=1.0, max_abs=MAX_COEFFICIENT,
                         doc="amplitude"),
            "omega": Key("float", positive=True, default=1.0, max_abs=MAX_COEFFICIENT,
                         doc="wave frequency, rad/s"),
        },
        doc="open-loop input of an identification scenario",
    ),
    "identifier": Table(
        {
            "type": Key("str", required=True, choices=("lms", "imlms", "rls"), doc="filter"),
            "n": Key("int", positive=True,
                     doc="denominator order (LMS, RLS; default: the plant's order)"),
            "n_beta": Key("int", positive=True,
                          doc="numerator order (default: n; IMLMS: the known order + p)"),
            "p": Key("int", positive=True, default=2, doc="incremental order (IMLMS)"),
            "known_modes": Key("int-list", doc="1-based plant modes whose denominator is known"),
            "mu": Key("float", nonneg=True, default=0.005, doc="scalar step size"),
            "mu_alpha": Key("number-or-vector", nonneg=True,
                            doc="denominator step sizes (default: mu; [adaptive] update = "
                                "'gamma' with hold_denominator: 0)"),
            "mu_beta": Key("number-or-vector", nonneg=True,
                           doc="numerator step sizes, per lag (model building: per stage; "
                               "default: mu)"),
            "regressor": Key(
                "str", choices=("equation-error", "output-error"), default="equation-error",
                doc="stored past outputs"
            ),
            "normalization": Key("str", choices=("consistent", "listing"), default="consistent",
                                 doc="YNORM/UNORM use"),
            "guard": Key("str", choices=("listing", "count", "none"),
                         doc="IMLMS warm-up guard (default: none; the later stages of model "
                             "building: 'count')"),
            "y_scale": Key("number-or-vector", positive=True, default=1.0, doc="YNORM"),
            "u_scale": Key("number-or-vector", positive=True, default=1.0, doc="UNORM"),
            "alpha0": Key("vector", doc="initial denominator (or incremental) coefficients"),
            "beta0": Key("array", doc="initial numerator, shape (n_beta, r, m)"),
            "forgetting": Key("float", positive=True, default=1.0, doc="RLS forgetting factor"),
            "p0": Key("float", positive=True, default=1e6, doc="RLS initial covariance scale"),
            "numerator": Key(
                "str", choices=("adaptive", "batch-ls"), default="adaptive",
                doc="numerator from the filter or batch LS"
            ),
            "numerator_every": Key("int", positive=True, default=20,
                                   doc="samples between batch-LS solves"),
            "numerator_min_samples": Key("int", positive=True, default=400,
                                         doc="batch-LS window minimum"),
            "numerator_max_samples": Key("int", positive=True, default=1000,
                                         doc="batch-LS window maximum"),
        },
        doc="recursive identifier",
    ),
    "evaluation": Table(
        {
            "truth_modes": Key("int-list", doc="1-based plant modes that form the true model "
                                               "(default: all)"),
            "at_s": Key("vector", nonneg=True,
                        doc="times at which e_p is reported, s (default: the end)"),
        },
        doc="how the run is scored",
    ),
    "command": Table(
        {
            "type": Key("str", required=True, choices=("pulse", "step", "none"),
                        doc="eq 6.13 three-level pulse, a step, or no command"),
            "y_amp": Key("float", positive=True, default=1.0, max_abs=MAX_COEFFICIENT,
                         doc="command amplitude (a pulse needs it)"),
            "omega": Key("float", positive=True, max_abs=MAX_COEFFICIENT,
                         doc="pulse frequency, rad/s (a pulse needs it)"),
            "t0": Key("float", nonneg=True, default=0.0, doc="step time, s"),
        },
        doc="command of a closed-loop scenario (without the table: no command)",
    ),
    "compensator": Table(
        {
            "source": Key("str", required=True, choices=("published", "design"),
                          doc="published gains K, C, F, or designed with [design]"),
            "K": Key("matrix", doc="published predictor gain (n, r)"),
            "C": Key("matrix", doc="published regulator gain (m, n)"),
            "F": Key("matrix", doc="published feedforward gain (m, r)"),
            "model_modes": Key("int-list", doc="1-based modes of a truncated design model"),
            "rho_filter": Key("float", positive=True, max_abs=MAX_WEIGHT,
                              doc="source = 'design': this compensator's filter weight "
                                  "(default: [design] rho_filter)"),
            "rho_regulator": Key("float", positive=True, max_abs=MAX_WEIGHT,
                                 doc="source = 'design': this compensator's regulator weight "
                                     "(default: [design] rho_regulator; the controller's "
                                     "later designs keep [design]'s)"),
        },
        doc="fixed compensator of a closed-loop scenario (model: the exact discretized plant, "
            "or the truncated modal model of model_modes)",
    ),
    "faults": Key(
        "table-list",
        item=Table(
            {
                "t": Key("float", required=True, nonneg=True, doc="time, s"),
                "A": Key("matrix", max_abs=MAX_COEFFICIENT, doc="new dynamics matrix"),
                "B": Key("matrix", max_abs=MAX_COEFFICIENT, doc="new input matrix"),
                "B_scale": Key("number-or-vector", max_abs=MAX_COEFFICIENT,
                               doc="actuator effectiveness factor"),
                "u_min": Key("number-or-vector", max_abs=MAX_COEFFICIENT,
                             doc="lower actuator limit"),
                "u_max": Key("number-or-vector", max_abs=MAX_COEFFICIENT,
                             doc="upper actuator limit (above u_min)"),
            }
        ),
        doc="scheduled plant changes (taken at sample boundaries)",
    ),
    "sensor": Table(
        {
            "bias": Key("number-or-vector", default=0.0, max_abs=MAX_COEFFICIENT,
                        doc="constant sensor bias s_b"),
            "amplitude": Key("number-or-vector", nonneg=True, default=0.0,
                             max_abs=MAX_COEFFICIENT, doc="sinusoidal error s_a"),
            "omega": Key("float", nonneg=True, default=0.0, max_abs=MAX_COEFFICIENT,
                         doc="sinusoid frequency s_w, rad/s"),
            "noise_std": Key("number-or-vector", nonneg=True, default=0.0,
                             max_abs=MAX_COEFFICIENT, doc="white measurement noise"),
        },
        doc="sensor errors (section VI-C)",
    ),
    "sensor_faults": Key(
        "table-list",
        item=Table(
            {
                "kind": Key("str", required=True, choices=("dropout", "stuck", "spike", "bias"),
                            doc="NaN readings, frozen reading, added spike, bias step"),
                "t0": Key("float", required=True, nonneg=True, doc="start, s"),
                "t1": Key("float", nonneg=True, doc="end, s (dropout, stuck, spike)"),
                "value": Key("float", doc="spike height or bias"),
            }
        ),
        doc="sensor faults (docs/faults.md)",
    ),
    "integration": Table(
        {
            "method": Key("str", choices=("zoh", "rk2"), default="zoh",
                          doc="exact hold or Heun RK2"),
            "substeps": Key("int", positive=True, default=1, max_abs=MAX_SUBSTEPS,
                            doc="RK2 steps per sample"),
        },
        doc="how the continuous plant is advanced",
    ),
    "merit": Table(
        {
            "normalization": Key("str", choices=("y_amp", "2y_amp", "rms", "none"),
                                 default="y_amp", doc="divisor of sigma_c"),
            "window_s": Key("float", positive=True, doc="sliding window (default: since change)"),
            "windows": Key("array", doc="[[t0, t1], ...] windows for reported sigma_c, s"),
        },
        doc="figures of merit",
    ),
    "adaptive": Table(
        {
            "update": Key("str", required=True, choices=("gamma", "increment", "realize"),
                          doc="model update: Gamma with Phi, H known (VI-A), IMLMS mode "
                              "increments (VI-B/C), or whole-model realization"),
            "numerator": Key("str", choices=("adaptive", "batch-ls"), default="adaptive",
                             doc="numerator from the filter or by batch least squares"),
            "window_min": Key("int", positive=True, default=400,
                              doc="batch-LS window minimum, samples"),
            "window_max": Key("int", positive=True, default=1000,
                              doc="batch-LS window maximum, samples"),
            "hold_denominator": Key("bool", default=True,
                                    doc="freeze the known denominator (VI-A)"),
        },
        doc="how the adaptive controller updates its model",
    ),
    "probe": Table(
        {
            "amplitude": Key("number-or-vector", nonneg=True,
                             doc="pulse height, one number or one per input (0, the default: "
                                 "no probe)"),
            "shape": Key("str", choices=("doublet", "pulse"),
                         doc="+a then -a for pulse_s each (default), or +a for pulse_s"),
            "pulse_s": Key("float", positive=True,
                           doc="length of one pulse (of each half of a doublet), s; default 1"),
            "period_s": Key("float", positive=True,
                            doc="time between pulse starts, s (default 10); pulse i goes to "
                                "input i mod m alone"),
            "start_s": Key("float", nonneg=True, doc="probe on from this time, s (default 0)"),
            "until_s": Key("float", positive=True,
                           doc="probe off from this time, s (default: never), e.g. when model "
                               "building is done"),
        },
        doc="known probe input added by the adaptive controller to its control (the estimator "
            "and the identifier see it; off by default; VI-B MIMO)",
        defaults_in="equivsys.probe.probe_schedule",
    ),
    "supervisor": Table(
        {
            "logic": Key("str", choices=("restructure", "model-building", "none"),
                         required_unless="model",
                         doc="figure V-3, figure V-4, or no adaptation (with a [model]: "
                             "derived)"),
            "decision_interval_s": Key("float", nonneg=True,
                                       doc="time between decisions, s, rounded to whole "
                                           "samples: at least one sample period (0: every "
                                           "sample)"),
            "wait_s": Key("float", nonneg=True, doc="T_wait after a failure or the start"),
            "rewait_s": Key("float", doc="wait after later changes (negative: wait_s)"),
            "sigma_c_goal": Key("float", nonneg=True, doc="command-following goal"),
            "sigma_i_max": Key("float", nonneg=True, doc="'sigma_I small' threshold"),
            "sigma_lms_conv": Key("float", positive=True, doc="not-converged threshold"),
            "sigma_lms_div": Key("float", positive=True, doc="divergence threshold"),
            "t_div_s": Key("float", positive=True, doc="T_div"),
            "g_rho": Key("float", positive=True, doc="regulator weight factor"),
            "g_i": Key("float", positive=True, doc="sigma_I growth that removes a mode"),
            "n_max": Key("int", nonneg=True, doc="maximum modes to add"),
            "n_min": Key("int", nonneg=True, doc="minimum blocks before closing the loop"),
            "max_changes": Key("int", nonneg=True, doc="maximum model changes / redesigns"),
            "convergence_window_s": Key("float", positive=True, doc="T_c of the rate test"),
            "convergence_tol": Key("float", positive=True, doc="relative rate tolerance"),
            "use_convergence": Key("bool", doc="require the parameter-rate test"),
            "pole_zero": Key("str", choices=("reject", "record", "off"), doc="POLZER check"),
            "zero_max": Key("float", positive=True, doc="zeros beyond this radius fail"),
            "controllability_tol": Key("float", positive=True, doc="uncontrollable threshold"),
            "classify_noise": Key("bool", doc="uncontrollable added modes are sensor noise"),
            "failure_at_s": Key("float", doc="time a failure is flagged (negative: none)"),
            "start_s": Key("float", nonneg=True, doc="no decision before this time"),
            "protect": Key("bool", doc="protective rules of section V-E.3 (on by default; the "
                                        "thesis reproductions switch them off)"),
            "u_limit": Key("float", positive=True, doc="control magnitude = saturation"),
            "y_limit": Key("float", positive=True, doc="output magnitude: compensator off"),
            "loss_limit": Key("float", positive=True, doc="output magnitude: loss of control"),
            "loss_duration_s": Key("float", positive=True, doc="how long beyond loss_limit"),
            "trace_limit": Key("int", positive=True, doc="decision ticks kept in the trace"),
            "renormalize": Key("bool", doc="rescale and restart the identifier on blow-up"),
            "protect_action": Key("str", choices=("last-good", "open-loop"),
                                  doc="what replaces the compensator"),
            "validate_ratio": Key("float", positive=True,
                                  doc="new model's simulation error / current one's (1e9: off)"),
            "validate_segment_s": Key("float", positive=True,
                                      doc="segment of that validation (own initial state), s"),
            "min_updates_per_parameter": Key("float", nonneg=True,
                                             doc="identifier updates needed per parameter"),
            "stability_margin": Key("float", nonneg=True,
                                    doc="designed poles at most 1 - margin from the origin"),
            "identified_check": Key("str", choices=("record", "reject", "off"),
                                    doc="new loop closed around the identified model"),
            "gain_margin": Key("float", positive=True,
                               doc="input-gain factor the new loop must tolerate (1: off)"),
            "current_tol": Key("float", nonneg=True,
                               doc="new loop with the current model: radius at most 1 + tol "
                                   "(1e9: off)"),
            "probation_s": Key("float", doc="probation after an install (negative: the wait)"),
            "fallback_loss_ratio": Key(
                "float", positive=True,
                doc="RMS(y_com - y) growth that undoes an install (1e9: off)"),
            "fallback_y_ratio": Key("float", positive=True,
                                    doc="output growth that undoes an install (1e9: off)"),
            "fallback_u_ratio": Key("float", positive=True,
                                    doc="control growth that undoes an install (1e9: off)"),
        },
        doc="supervisor thresholds and timers (chapter V: figures V-3 and V-4, section V-E)",
        defaults_in="equivsys.supervise.config.SupervisorConfig",
    ),
    "reference": Key("table", doc="the thesis's published values, for side-by-side tables"),
    "design": Table(
        {
            "rho_filter": Key(
                "float", required=True, positive=True, max_abs=MAX_WEIGHT,
                doc="Kalman process-noise weight rho_K"
            ),
            "rho_regulator": Key(
                "float", required=True, positive=True, max_abs=MAX_WEIGHT,
                doc="regulator output weight rho_C"
            ),
            "Q": Key("matrix", doc="state weight (n, n), replaces rho_C H'H"),
            "Qu": Key("array", doc="input weight: a number (times I) or an (m, m) matrix"),
            "setpoint": Key(
                "str", choices=("pinv", "constrained", "pinv-always"), default="pinv",
                doc="set-point generalization (r > m, or singular: pinv-always)"
            ),
        },
        doc="compensator design weights (docs/design.md, equivsys.design)",
    ),
}
