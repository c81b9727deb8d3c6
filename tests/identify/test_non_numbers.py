"""Text, booleans and object arrays are not numbers: the identifiers' ``update()``, their
settings and ``AdaptiveController.step()`` name them (numpy would silently read True as 1.0
and "1" as 1.0; found by an attacker), and nothing changes."""

import numpy as np
import pytest

from equivsys.identify import LMS, RLS
from equivsys.scenarios import build_controller, load_scenario


@pytest.mark.parametrize("cls", [LMS, RLS])
@pytest.mark.parametrize("y, u", [("1", 1.0), ([True], [1.0]), (1.0, [True]),
                                  (np.array([1.0], dtype=object), [1.0]), ([1.0], ["2"])])
def test_update_names_a_non_number_and_changes_nothing(cls, y, u):
    f = cls(2)
    f.update([0.5], [0.2])
    before = f.state_dict()
    with pytest.raises(TypeError, match="expected real numbers"):
        f.update(y, u)
    after = f.state_dict()
    assert before.keys() == after.keys()
    for k in before:
        np.testing.assert_array_equal(np.asarray(before[k], dtype=object),
                                      np.asarray(after[k], dtype=object))


@pytest.mark.parametrize("mu", ["0.1", True])
def test_step_size_must_be_a_number(mu):
    with pytest.raises(TypeError, match="mu"):
        LMS(2, mu=mu)


def test_step_refuses_a_boolean_mixed_with_numbers():
    ctl = build_controller(load_scenario("spacecraft-mimo"))
    ctl.step([0.0, 0.0], [0.0, 0.0])
    k = ctl.k
    with pytest.raises(TypeError, match="y: expected real numbers, got bool"):
        ctl.step([0.1, True], [0.0, 0.0])
    assert ctl.k == k
