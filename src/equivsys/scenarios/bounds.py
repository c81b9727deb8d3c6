"""What a scenario run will take, estimated before it starts, and the limits it must respect.

:func:`estimate_run` counts the arrays a run keeps for its whole length (the closed-loop record,
or the open-loop record and the identifier's trajectory), the temporaries of scoring, writing
and drawing it, and the text of the CSV files, from the scenario's sizes alone: samples ``N``,
outputs ``r``, inputs ``m`` and the identifier's parameters. :func:`check_limits` refuses a run
whose estimate exceeds :data:`MAX_MEMORY_BYTES` or :data:`MAX_OUTPUT_BYTES` (the command line's
``--max-memory`` and ``--max-output`` raise them), with a one-line
:class:`~equivsys.scenarios.ScenarioError`. The coefficients were measured on the built-in
scenarios (``docs/reliability.md`` gives the measurements); the estimate is an upper bound
by 10-30 % for the memory and 40-100 % for the output (which counts a checkpoint) for runs of
10^5 samples and more.
"""

from __future__ import annotations

from dataclasses import dataclass

from equivsys.scenarios.loader import Scenario, ScenarioError, option

__all__ = ["RunEstimate", "estimate_run", "check_limits", "MAX_MEMORY_BYTES",
           "MAX_OUTPUT_BYTES"]

#: Default limit of a run's estimated peak memory, bytes (4 GiB).
MAX_MEMORY_BYTES = 4 * 1024 ** 3
#: Default limit of a run's estimated output (its folder), bytes (2 GiB).
MAX_OUTPUT_BYTES = 2 * 1024 ** 3

#: Memory of the interpreter with numpy, scipy, numba, matplotlib and the kernels, bytes.
BASE_BYTES = 250 * 1024 ** 2
#: Bytes of CSV text per value written (shortest repr of a double and a separator).
CSV_BYTES_PER_VALUE = 20
#: Bytes of one row of the long-format parameters.csv besides its value and time.
LONG_ROW_BYTES = 14
#: Figures and summary.json, bytes.
FIXED_OUTPUT_BYTES = 2 * 1024 ** 2
#: Bytes of memory per value of a per-sample array kept for the whole run, counting the
#: copies and temporaries of scoring, the checkpoint and drawing the figures.
BYTES_PER_VALUE = 8 * 6


@dataclass(frozen=True)
class RunEstimate:
    """Estimated size of a run.

    Parameters
    ----------
    samples : int
        Samples of the run.
    memory_bytes : int
        Peak memory of the process, bytes.
    output_bytes : int
        Size of the files written to the run's folder, bytes (a checkpoint included).
    """

    samples: int
    memory_bytes: int
    output_bytes: int


def estimate_run(scenario: Scenario) -> RunEstimate:
    """Estimate the samples, peak memory and output size of a scenario's run.

    Parameters
    ----------
    scenario : Scenario
        A validated scenario.

    Returns
    -------
    RunEstimate
        The estimate.

    Examples
    --------
    >>> from equivsys.scenarios import load_scenario
    >>> e = estimate_run(load_scenario("helicopter-failure"))
    >>> e.samples, e.memory_bytes < 1024 ** 3, e.output_bytes < 10 * 1024 ** 2
    (4000, True, True)
    """
    from equivsys.scenarios.build import continuous_plant, run_length
    from equivsys.sim.signals import sample_times

    t = sample_times(option(scenario, "sampling", "rate_hz"), run_length(scenario))
    n_samples = int(t.size)
    ss = continuous_plant(scenario)
    r, m, n = ss.r, ss.m, ss.n
    if scenario.data["kind"] == "closed-loop":
        # the record: t, y, y_plant, y_com, y_model, y_lms, u, three figures of merit; and
        # the command it is built from
        per_sample = 4 + 6 * r + m
        csv_values = 4 + 7 * r + m
        long_rows = 0  # parameters.csv holds the decision ticks only (bounded trace)
        checkpoint = 8 * (4 + 5 * r + m)
    else:
        ident = scenario.data.get("identifier", {})
        na = ident.get("p", 2) if ident.get("type") == "imlms" else ident.get("n", n)
        nb = ident.get("n_beta", na)
        params = na + nb * r * m
        # Y, U, u, w, t; alpha, beta, y_pred, error of the trajectory
        per_sample = 3 + 3 * r + m + params
        csv_values = 1 + 3 * r + m
        long_rows = params
        checkpoint = 0
    memory = BASE_BYTES + BYTES_PER_VALUE * per_sample * n_samples
    output = (FIXED_OUTPUT_BYTES + n_samples * (CSV_BYTES_PER_VALUE * csv_values
                                                + long_rows * (2 * CSV_BYTES_PER_VALUE
                                                               + LONG_ROW_BYTES))
              + n_samples * checkpoint)
    return RunEstimate(n_samples, int(memory), int(output))


def _fmt(n: float) -> str:
    for unit, size in (("TiB", 1024 ** 4), ("GiB", 1024 ** 3), ("MiB", 1024 ** 2)):
        if n >= size:
            return f"{n / size:.3g} {unit}"
    return f"{n / 1024:.3g} KiB"


def check_limits(scenario: Scenario, max_memory: int | None = None,
                 max_output: int | None = None) -> RunEstimate:
    """Refuse a run whose estimate (:func:`estimate_run`) exceeds the limits.

    Parameters
    ----------
    scenario : Scenario
        A validated scenario.
    max_memory : int, optional
        Largest estimated peak memory allowed, bytes (default :data:`MAX_MEMORY_BYTES`).
    max_output : int, optional
        Largest estimated output allowed, bytes (default :data:`MAX_OUTPUT_BYTES`).

    Returns
    -------
    RunEstimate
        The estimate, within the limits.

    Raises
    ------
    ScenarioError
        One line naming the scenario, the estimate, the limit and the option that raises it.

    Examples
    --------
    >>> from equivsys.scenarios import load_scenario
    >>> check_limits(load_scenario("helicopter-failure"), max_output=10 ** 5)
    Traceback (most recent call last):
    ...
    equivsys.scenarios.loader.ScenarioError: builtin:helicopter-failure: sampling: the run's \
estimated output, 3.22 MiB for 4000 samples, exceeds the limit of 97.7 KiB (--max-output \
raises it)
    """
    est = estimate_run(scenario)
    for what, got, limit, option_name in (
            ("memory", est.memory_bytes, max_memory or MAX_MEMORY_BYTES, "--max-memory"),
            ("output", est.output_bytes, max_output or MAX_OUTPUT_BYTES, "--max-output")):
        if got > limit:
            raise ScenarioError(f"{scenario.source}: sampling: the run's estimated {what}, "
                                f"{_fmt(got)} for {est.samples} samples, exceeds the limit of "
                                f"{_fmt(limit)} ({option_name} raises it)")
    return est
