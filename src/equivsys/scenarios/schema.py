"""Declarative schema of scenario files (TOML); see ``docs/scenarios.md``.

A scenario is a TOML document whose top-level tables are listed in :data:`SCHEMA`. Each table
maps key names to a :class:`Key` (type, whether required, constraints). Unknown keys are
errors. Later issues extend the schema by adding tables or keys here, never by replacing it.
"""

from __future__ import annotations

from dataclasses import dataclass, field

__all__ = ["Key", "Table", "SCHEMA", "MAX_STATES", "MAX_SAMPLES"]

#: Bounds that protect the loader from absurd sizes (spec: scenario files are data only).
MAX_STATES = 64
MAX_SAMPLES = 50_000_000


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
    doc : str
        One-line description (used by ``docs/scenarios.md``).
    item : Table, optional
        Schema of each element of a ``"table-list"``.
    """

    kind: str
    required: bool = False
    choices: tuple = ()
    positive: bool = False
    nonneg: bool = False
    doc: str = ""
    item: Table | None = None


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
    """

    keys: dict[str, Key] = field(default_factory=dict)
    required: bool = False
    doc: str = ""


_MODE = Table(
    {
        "omega": Key("float", required=True, positive=True, doc="natural frequency, rad/s"),
        "zeta": Key("float", required=True, nonneg=True, doc="damping ratio"),
        "b": Key("float", required=True, doc="input gain of the mode (eq 3.27)"),
        "h": Key("float", required=True, doc="output gain of the mode (eq 3.28)"),
    },
    doc="one second-order mode, blocks (3.26)-(3.28)",
)

SCHEMA: dict[str, Key | Table] = {
    "name": Key("str", required=True, doc="scenario name (one output folder per name)"),
    "description": Key("str", doc="what the scenario reproduces"),
    "kind": Key(
        "str",
        required=True,
        choices=("identification", "closed-loop"),
        doc="open-loop identification demo or closed-loop run",
    ),
    "seed": Key("int", nonneg=True, doc="seed of the numpy Generator"),
    "plant": Table(
        {
            "A": Key("matrix", doc="continuous dynamics matrix (n, n)"),
            "B": Key("matrix", doc="continuous input matrix (n, m)"),
            "H": Key("matrix", doc="output matrix (r, n)"),
            "modes": Key("table-list", item=_MODE, doc="modal form (3.26)-(3.28) instead of A/B/H"),
            "x0": Key("vector", doc="initial state (default zero)"),
        },
        required=True,
        doc="continuous LTI plant",
    ),
    "sampling": Table(
        {
            "rate_hz": Key("float", required=True, positive=True, doc="sample rate, Hz"),
            "duration_s": Key("float", required=True, positive=True, doc="run length, s"),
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
            "u_con": Key("float", doc="constant part"),
            "u_amp": Key("float", nonneg=True, doc="amplitude"),
            "omega": Key("float", positive=True, doc="wave frequency, rad/s"),
        },
        doc="open-loop input of an identification scenario",
    ),
    "identifier": Table(
        {
            "type": Key("str", required=True, choices=("lms", "imlms", "rls"), doc="filter"),
            "n": Key("int", positive=True, doc="denominator order (LMS, RLS)"),
            "n_beta": Key("int", positive=True, doc="numerator order"),
            "p": Key("int", positive=True, doc="incremental order (IMLMS)"),
            "known_modes": Key("int-list", doc="1-based plant modes whose denominator is known"),
            "mu": Key("float", nonneg=True, doc="scalar step size"),
            "mu_alpha": Key("number-or-vector", nonneg=True, doc="denominator step sizes"),
            "mu_beta": Key("number-or-vector", nonneg=True, doc="numerator step sizes, per lag"),
            "regressor": Key(
                "str", choices=("equation-error", "output-error"), doc="stored past outputs"
            ),
            "normalization": Key("str", choices=("consistent", "listing"), doc="YNORM/UNORM use"),
            "guard": Key("str", choices=("listing", "count", "none"), doc="IMLMS warm-up guard"),
            "y_scale": Key("number-or-vector", positive=True, doc="YNORM"),
            "u_scale": Key("number-or-vector", positive=True, doc="UNORM"),
            "alpha0": Key("vector", doc="initial denominator (or incremental) coefficients"),
            "beta0": Key("array", doc="initial numerator, shape (n_beta, r, m)"),
            "forgetting": Key("float", positive=True, doc="RLS forgetting factor"),
            "p0": Key("float", positive=True, doc="RLS initial covariance scale"),
            "numerator": Key(
                "str", choices=("adaptive", "batch-ls"), doc="numerator from the filter or batch LS"
            ),
            "numerator_every": Key("int", positive=True, doc="samples between batch-LS solves"),
            "numerator_min_samples": Key("int", positive=True, doc="batch-LS window minimum"),
            "numerator_max_samples": Key("int", positive=True, doc="batch-LS window maximum"),
        },
        doc="recursive identifier",
    ),
    "evaluation": Table(
        {
            "truth_modes": Key("int-list", doc="1-based plant modes that form the true model"),
            "at_s": Key("vector", nonneg=True, doc="times at which e_p is reported, s"),
        },
        doc="how the run is scored",
    ),
    "reference": Key("table", doc="the thesis's published values, for side-by-side tables"),
    "design": Table(
        {
            "rho_filter": Key(
                "float", required=True, positive=True, doc="Kalman process-noise weight rho_K"
            ),
            "rho_regulator": Key(
                "float", required=True, positive=True, doc="regulator output weight rho_C"
            ),
            "Q": Key("matrix", doc="state weight (n, n), replaces rho_C H'H"),
            "Qu": Key("array", doc="input weight: a number (times I) or an (m, m) matrix"),
            "setpoint": Key(
                "str", choices=("pinv", "constrained"), doc="set-point generalization for r > m"
            ),
        },
        doc="compensator design weights (spec 02 section 7, equivsys.design)",
    ),
}
