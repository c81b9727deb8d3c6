"""Single-threaded-BLAS redesign path (issue 8 item 4) gives the same results."""

import numpy as np

from equivsys import ArmaModel
from equivsys.design import design_compensator
from equivsys.design.fast import redesign, single_thread_blas
from equivsys.realize import realize


def _model(n, seed=0):
    rng = np.random.default_rng(seed)
    poles = rng.uniform(0.3, 0.9, n) * rng.choice([-1, 1], n)
    alpha = -np.poly(poles)[1:]
    return ArmaModel(alpha, rng.standard_normal((n, 2, 2)))


def test_redesign_equals_direct_path():
    for n in (2, 6):
        mdl = _model(n, n)
        rz, comp = redesign(mdl, 1e3, 10.0)
        rz0 = realize(mdl)
        comp0 = design_compensator(rz0.A, rz0.B, rz0.H, 1e3, 10.0)
        for a, b in ((rz.A, rz0.A), (rz.B, rz0.B), (comp.K, comp0.K), (comp.C, comp0.C),
                     (comp.F, comp0.F)):
            assert np.array_equal(a, b)


def test_single_thread_blas_restores():
    with single_thread_blas():
        x = np.linalg.solve(np.eye(4) * 2.0, np.ones(4))
    assert np.array_equal(x, np.full(4, 0.5))
