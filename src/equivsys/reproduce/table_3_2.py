"""Table 3.2 of the thesis recomputed: the first-order LMS demonstration of section III-A-1."""

from __future__ import annotations

from pathlib import Path

from equivsys.io import atomic_write_text
from equivsys.report.tables import markdown_table
from equivsys.reproduce.verdicts import TOLERANCES, tolerance_text

__all__ = ["table_3_2"]


def table_3_2(out: Path) -> str:
    """Table 3.2 (section III-A-1): first-order LMS estimates at 50 s.

    Runs the built-in ``first-order-demo`` scenario and puts the exact ZOH values, the
    thesis's estimates and equivsys's side by side; writes ``out / "table-3.2.md"``.

    Parameters
    ----------
    out : Path
        Output folder.

    Returns
    -------
    str
        The Markdown text.
    """
    from equivsys.models import parameter_error
    from equivsys.scenarios import load_scenario, run_scenario

    sc = load_scenario("first-order-demo")
    res = run_scenario(sc)
    ref = sc.data["reference"]
    if res.truth is None:  # pragma: no cover - an identification run always has one
        raise ValueError("first-order-demo: the run has no exact ZOH model to compare with")
    theory = res.truth.parameters()
    ours = [res.metrics["alpha"], res.metrics["beta"]]
    thesis = [ref["thesis_alpha"], ref["thesis_beta"]]
    rows = []
    for i, name in enumerate(["alpha", "beta"]):
        pe_thesis = (thesis[i] - theory[i]) / theory[i] * 100
        pe_ours = (ours[i] - theory[i]) / theory[i] * 100
        rows.append([name, float(theory[i]), float(thesis[i]), float(ours[i]),
                     f"{pe_thesis:+.2f}", f"{pe_ours:+.2f}", f"{ours[i] - thesis[i]:+.4f}"])
    rows.append(["e_p (eq 3.7, RSS), %", "", ref["thesis_ep_percent"],
                 round(parameter_error(ours, theory), 2), "", "", ""])
    text = (
        "# Table 3.2 — first-order LMS demonstration (section III-A-1)\n\n"
        f"Scenario `first-order-demo` (seed {res.seed}): a = -.5, b = 2, 5 Hz, 50 s, "
        "mu = .005, equation error, alpha(0) = .90, beta(0) = .40, Table 3.1 input.\n\n"
        + markdown_table(
            ["parameter", "theory (ZOH)", "thesis", "equivsys", "thesis error %",
             "equivsys error %", "equivsys - thesis"], rows)
        + "\n\nAcceptance (equivsys.reproduce.verdicts): "
        + "; ".join(f"{t.row} {tolerance_text(t)}" for t in TOLERANCES
                    if t.target == "table-3.2") + ".\n"
    )
    atomic_write_text(Path(out) / "table-3.2.md", text)
    return text
