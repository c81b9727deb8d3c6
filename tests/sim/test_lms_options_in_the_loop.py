"""The LMS options are run-time flags of the filter's compiled state: the adaptive controller's
compiled step (``AdaptiveController.step``) and the simulator's compiled loop, which inline the
one formula ``lms_sample``, run them as the filter's own kernels do.

The helicopter run (section VI-A) with its identifier switched to the normalized step (the
steps of eqs 2.38/2.40 divided by eps + |phi|^2) and the warm start, for the first 400 samples
(no decision changes the identifier there): the identifier's predictions inside the loop equal,
bit for bit, a stand-alone ``LMS(normalized=True, warm_start=True)`` fed the loop's measurements
and controls. The controller keeps its own divergence rule (the filter's check is off in its
step).
"""

import numpy as np
import pytest

from equivsys.identify import LMS, _kernels
from equivsys.scenarios import load_scenario
from equivsys.scenarios.build import build_simulation
from equivsys.state import dump

K = 400


@pytest.mark.parametrize("compiled", [True, False])
def test_controller_runs_the_identifiers_normalized_step_and_warm_start(compiled):
    sim = build_simulation(load_scenario("helicopter-failure"), 0)
    f = sim.controller.identifier
    opt = f.compiled_state.opt
    opt[_kernels.OPT_NORM] = 1
    opt[_kernels.OPT_GUARD] = _kernels.GUARD_COUNT
    start = dump(f)
    sim.compiled = compiled
    sim.run(until=K)
    rec = sim.record
    alone = LMS.from_state_dict({**start, "normalized": True, "guard": "count",
                                 "divergence_bound": None})
    pred = np.array([alone.update(rec.y[k], rec.u[k])[0] for k in range(K)])
    np.testing.assert_array_equal(pred, rec.y_lms[:K], strict=True)
    assert f.updates == alone.updates == K - f.n
    np.testing.assert_array_equal(f.alpha, alone.alpha, strict=True)
    np.testing.assert_array_equal(f.beta, alone.beta, strict=True)
    # the options had an effect: the plain filter predicts otherwise
    plain = build_simulation(load_scenario("helicopter-failure"), 0)
    plain.compiled = compiled
    plain.run(until=K)
    assert not np.array_equal(plain.record.y_lms[:K], rec.y_lms[:K])
