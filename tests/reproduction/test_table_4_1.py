"""Table 4.1 (IV-F exact case, eqs 4.54-4.62, reconstructed where garbled)."""

import numpy as np
import pytest

from equivsys.realize import realize
from equivsys.realize.examples import SEED_H0, THESIS, iv_f_exact

OPTIONS = {
    "sdfp": dict(start="random", seed=0),
    "partitioned-sdfp": dict(h0=SEED_H0),
    "partitioned-newton": dict(h0=SEED_H0),
    "partitioned-linear": {},
}


@pytest.fixture(scope="module")
def results():
    return {meth: realize(iv_f_exact(), meth, **opt) for meth, opt in OPTIONS.items()}


def test_partitioned_linear_gives_eqs_4_59_4_60_in_one_call(results):
    res = results["partitioned-linear"]
    assert res.function_calls == 1
    assert np.allclose(res.B, [[0.0, 0.25], [1.0, 0.75]], atol=1e-9)  # eq 4.59 (4.61)
    assert np.allclose(res.H, [[1.0, 1.0], [4.0, 0.0]], atol=1e-9)  # eq 4.60 (4.62)
    assert res.residual < 1e-20  # thesis 2.31e-18 (1983 round-off)
    assert np.allclose(res.A, [[-5, 1], [-6, 0]])  # eq 4.55


@pytest.mark.parametrize("method", ["sdfp", "partitioned-sdfp", "partitioned-newton"])
def test_every_nonlinear_method_converges(results, method):
    res = results[method]
    assert res.converged
    assert res.residual < 1e-12  # thesis: 4.01e-7, 1.21e-14, 1.70e-11 (stopping tolerances)
    assert np.allclose(res.B, [[0.0, 0.25], [1.0, 0.75]], atol=1e-5)
    assert np.allclose(res.H, [[1.0, 1.0], [4.0, 0.0]], atol=1e-5)


def test_function_call_ordering(results):
    calls = {k: v.function_calls for k, v in results.items()}
    assert calls["sdfp"] > calls["partitioned-sdfp"] > calls["partitioned-newton"] > 1
    assert THESIS["table-4.1"]["sdfp"][0] > THESIS["table-4.1"]["partitioned-sdfp"][0]
