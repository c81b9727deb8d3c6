"""Table 3.2 (section III-A-1): first-order LMS demonstration, from first-order-demo.toml.

Acceptance: |alpha - .9040| <= .002 and |beta - .3857| <= .003. The thesis
values come from the scenario's [reference] table; ours are computed by running it.
"""

import numpy as np
import pytest

from equivsys.reproduce.table_3_2 import table_3_2
from equivsys.scenarios import load_scenario, run_scenario


@pytest.fixture(scope="module")
def run():
    return run_scenario(load_scenario("first-order-demo"))


def test_table_3_2_estimates_within_tolerance(run):
    ref = run.scenario.data["reference"]
    assert abs(run.metrics["alpha"] - ref["thesis_alpha"]) <= 0.002
    assert abs(run.metrics["beta"] - ref["thesis_beta"]) <= 0.003


def test_table_3_2_theory_column(run):
    """Theory .9048 / .3807 is the exact ZOH model alpha = e^(aT), beta = (e^(aT) - 1) b / a."""
    np.testing.assert_allclose(run.truth.parameters(), [np.exp(-0.1), (1 - np.exp(-0.1)) * 4],
                               rtol=1e-12)
    ref = run.scenario.data["reference"]
    assert run.truth.alpha[0] == pytest.approx(ref["theory_alpha"], abs=5e-5)
    assert run.truth.beta[0, 0, 0] == pytest.approx(ref["theory_beta"], abs=5e-5)


def test_figs_iii_1_to_4_qualitative_trends(run):
    """Alpha first moves the wrong way (dips below .9 before 15 s), beta improves after 20 s."""
    t, a, b = run.t, run.history.alpha[:, 0], run.history.beta[:, 0, 0, 0]
    assert a[t < 15].min() < 0.899
    b_true = run.truth.beta[0, 0, 0]
    assert abs(b[t >= 30][0] - b_true) < abs(b[t < 20][-1] - b_true)


def test_table_is_written_side_by_side(tmp_path):
    text = table_3_2(tmp_path)
    assert (tmp_path / "table-3.2.md").read_text() == text
    assert "| alpha | 0.9048 | 0.9040 |" in text
