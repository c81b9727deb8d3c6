"""Size-specialized identifier kernels are bit-identical to the generic ones.

Each case runs the same record through a filter using the generated kernel and through one
forced onto the generic kernel (``_kernels.lms_run``) and compares every output with
``np.array_equal``; streaming ``update()`` (the packed-buffer step kernel) must equal ``run()``.
Few sizes, so that the suite compiles few kernels (they are cached on disk).
"""

import numpy as np
import pytest

from equivsys.identify import IMLMS, LMS, _kernels

SIZES = [(1, 1, 1), (2, 2, 2), (3, 1, 2)]


def _data(N, m, r, seed=0):
    rng = np.random.default_rng(seed)
    U = rng.standard_normal((N, m))
    Y = np.zeros((N, r))
    for k in range(2, N):
        Y[k] = (1.1 * Y[k - 1] - 0.3 * Y[k - 2] + 0.2 * U[k - 1].sum()
                + 0.01 * rng.standard_normal(r))
    return Y, U


def _generic(f):
    f._run_k = _kernels.lms_run
    return f


def _same(h1, h2):
    return all(np.array_equal(getattr(h1, a), getattr(h2, a))
               for a in ("alpha", "beta", "y_pred", "error")) and h1.updates == h2.updates


@pytest.mark.parametrize("n, m, r", SIZES)
@pytest.mark.parametrize("regressor", ["equation-error", "output-error"])
@pytest.mark.parametrize("normalization", ["consistent", "listing"])
def test_lms_specialized_equals_generic(n, m, r, regressor, normalization):
    Y, U = _data(400, m, r)
    kw = dict(mu_alpha=np.linspace(0.01, 0.02, n), mu_beta=np.linspace(0.02, 0.005, n),
              regressor=regressor, normalization=normalization, y_scale=2.0,
              u_scale=np.linspace(0.5, 1.5, m), alpha0=np.full(n, 0.1))
    f, g = LMS(n, m, r, **kw), _generic(LMS(n, m, r, **kw))
    assert f._run_k is not _kernels.lms_run
    with np.errstate(all="ignore"):
        assert _same(f.run(Y, U), g.run(Y, U))
    assert np.array_equal(f._buf, g._buf)


@pytest.mark.parametrize("guard", [None, "listing", "count"])
@pytest.mark.parametrize("regressor", ["equation-error", "output-error"])
def test_imlms_specialized_equals_generic_and_update(guard, regressor):
    Y, U = _data(300, 1, 1, seed=2)
    kw = dict(mu_alpha=[0.01, 0.02], mu_beta=[0.02, 0.01, 0.005], guard=guard,
              regressor=regressor, y_scale=1.5, alpha0=[0.2, -0.1])
    f, g, s = (IMLMS([0.5], 2, **kw) for _ in range(3))
    _generic(g)
    h = f.run(Y, U)
    assert _same(h, g.run(Y, U))
    errs = np.array([s.update(Y[k], U[k])[1] for k in range(Y.shape[0])])
    assert np.array_equal(errs, h.error) and s.updates == h.updates
    assert np.array_equal(s._buf, f._buf)


def test_update_fast_path_equals_run_and_generic_step():
    Y, U = _data(200, 2, 2, seed=4)
    kw = dict(mu=0.02, y_scale=[2.0, 3.0], regressor="output-error")
    f, s = LMS(2, 2, 2, **kw), LMS(2, 2, 2, **kw)
    gen = LMS(2, 2, 2, **kw)
    gen._step_k = _kernels.lms_kernels(0, 2, 2, 2, 2, specialize=False)[1]
    h = f.run(Y, U)
    for k in range(Y.shape[0]):
        a = s.update(Y[k], U[k])
        b = gen.update(list(Y[k]), U[k].tolist())  # slow (validated) path, generic step
        assert np.array_equal(a[0], b[0]) and np.array_equal(a[1], h.error[k])
    assert np.array_equal(s._buf, f._buf) and np.array_equal(gen._buf, f._buf)


def test_update_rejects_bad_samples_without_state_change():
    f = LMS(2, 2, 2, mu=0.01)
    f.update(np.ones(2), np.ones(2))
    before = f._buf.copy()
    for y, u in [(np.array([np.nan, 1.0]), np.ones(2)), (np.ones(3), np.ones(2)),
                 (np.ones(2), np.array([1.0, np.inf]))]:
        with pytest.raises(ValueError):
            f.update(y, u)
    assert np.array_equal(f._buf, before) and f.samples == 1


def test_generic_fallback_for_large_sizes():
    assert not _kernels.lms_specializable(0, 40, 40, 2, 2)
    run, step = _kernels.lms_kernels(0, 40, 40, 2, 2)
    assert run is _kernels.lms_run
