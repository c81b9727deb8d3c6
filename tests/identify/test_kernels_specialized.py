"""Size-specialized identifier kernels are bit-identical to the generic ones.

Each case runs the same record through a filter using the generated kernel and through one
forced onto the generic kernel (``_kernels.lms_run``) and compares every output with
``np.array_equal``; streaming ``update()`` (the packed-buffer step kernel) must equal ``run()``.
Few sizes, so that the suite compiles few kernels (they are cached on disk). Each path is forced
explicitly (``_use_kernels``); the rule that picks one by default (docs/performance.md, "Which
kernel") is checked at the end.
"""

import numpy as np
import pytest

from equivsys.identify import IMLMS, LMS, _kernel_choice, _kernels, _lms_generated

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
    f._use_kernels("generic")
    return f


def _specialized(f):
    f._use_kernels("specialized")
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
    f, g = _specialized(LMS(n, m, r, **kw)), _generic(LMS(n, m, r, **kw))
    assert f._choice.run_kernel(400) is not _kernels.lms_run
    assert g._choice.run_kernel(400) is _kernels.lms_run
    with np.errstate(all="ignore"):
        assert _same(f.run(Y, U), g.run(Y, U))
    assert np.array_equal(f._buf, g._buf)


@pytest.mark.parametrize("guard", [None, "listing", "count"])
@pytest.mark.parametrize("regressor", ["equation-error", "output-error"])
def test_imlms_specialized_equals_generic_and_update(guard, regressor):
    Y, U = _data(300, 1, 1, seed=2)
    kw = dict(mu_alpha=[0.01, 0.02], mu_beta=[0.02, 0.01, 0.005], guard=guard,
              regressor=regressor, y_scale=1.5, alpha0=[0.2, -0.1])
    f, g, s = (_specialized(IMLMS([0.5], 2, **kw)) for _ in range(3))
    _generic(g)
    h = f.run(Y, U)
    assert _same(h, g.run(Y, U))
    errs = np.array([s.update(Y[k], U[k])[1] for k in range(Y.shape[0])])
    assert np.array_equal(errs, h.error) and s.updates == h.updates
    assert np.array_equal(s._buf, f._buf)


def test_update_fast_path_equals_run_and_generic_step():
    Y, U = _data(200, 2, 2, seed=4)
    kw = dict(mu=0.02, y_scale=[2.0, 3.0], regressor="output-error")
    f, s = _specialized(LMS(2, 2, 2, **kw)), _specialized(LMS(2, 2, 2, **kw))
    gen = _generic(LMS(2, 2, 2, **kw))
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
    assert not _lms_generated.lms_specializable(0, 40, 40, 2, 2)
    run, step = _lms_generated.lms_kernels(0, 40, 40, 2, 2)
    assert run is _kernels.lms_run


def _fake_choice(specializable, ready, run_min=1000, step_min=5, kind="auto"):
    kernels = {True: ("spec-run", "spec-step"), False: ("gen-run", "gen-step")}
    return _kernel_choice.KernelChoice(kernels.__getitem__, specializable, lambda f: ready,
                                       run_min, step_min, kind)


def test_rule_specializes_long_records_and_ready_kernels_only():
    """docs/performance.md, "Which kernel": run() takes the specialized kernel for records of
    at least run_min samples or when it costs no compilation; update() starts generic and
    switches after step_min updates; a size without a specialized form stays generic."""
    c = _fake_choice(True, False)
    assert c.run_kernel(999) == "gen-run" and c.run_kernel(1000) == "spec-run"
    assert c.first_step() == ("gen-step", 5) and c.specialized_step() == "spec-step"
    r = _fake_choice(True, True)
    assert r.run_kernel(1) == "spec-run" and r.first_step() == ("spec-step", 0)
    n = _fake_choice(False, False)
    assert n.run_kernel(10**9) == "gen-run" and n.first_step() == ("gen-step", 0)
    assert _fake_choice(True, True, kind="generic").run_kernel(10**9) == "gen-run"
    assert _fake_choice(True, False, kind="specialized").first_step() == ("spec-step", 0)
    with pytest.raises(ValueError, match="kind"):
        _fake_choice(True, True, kind="fast")


def test_short_record_does_not_compile_a_new_specialized_kernel(tmp_path, monkeypatch):
    """A fresh size on a short record runs the generic kernel: the generated module is not
    even loaded (its compilation, seconds, is what the rule avoids)."""
    monkeypatch.setenv("EQUIVSYS_KERNEL_DIR", str(tmp_path))
    sizes = (0, 5, 1, 1, 3)
    stem, src = _lms_generated.stem(*sizes), _lms_generated._lms_source(*sizes)
    from equivsys._codegen import loaded_module

    if loaded_module(stem, src) is not None:
        pytest.skip("this size was compiled earlier in this process")
    assert not _lms_generated.lms_ready(*sizes, "run")
    Y, U = _data(300, 1, 3)
    f = LMS(5, 1, 3, n_beta=1, mu=0.01)
    h = f.run(Y, U)
    for k in range(5):
        f.update(Y[k], U[k])
    assert loaded_module(stem, src) is None
    g = _generic(LMS(5, 1, 3, n_beta=1, mu=0.01))
    assert _same(h, g.run(Y, U))


def test_ready_once_compiled_in_this_process():
    f = _specialized(LMS(2, 2, 2, mu=0.01))
    f.run(*_data(20, 2, 2))
    assert all(_lms_generated.lms_ready(0, 2, 2, 2, 2, func) for func in ("run", "step"))
    assert not _kernel_choice.ready("no_such_kernel", "x = 1\n", "run")


@pytest.mark.parametrize("kind", ["LMS", "IMLMS"])
def test_streaming_switch_to_the_specialized_step_mid_stream_is_bit_identical(kind):
    """update() starts on the generic step and switches to the generated one after step_min
    samples; both advance the same packed buffer (lms_layout), so every number (eqs 2.28-2.40,
    2.69-2.73) continues unchanged."""
    Y, U = _data(300, 2, 2, seed=5)
    if kind == "LMS":
        make, sizes = (lambda: LMS(2, 2, 2, mu=0.02, y_scale=[2.0, 1.0])), (0, 2, 2, 2, 2)
    else:
        make, sizes = (lambda: IMLMS([0.5], 1, 2, 2, mu_alpha=0.01, mu_beta=0.02,
                                     guard="count")), (1, 1, 2, 2, 2)
    ref = _generic(make())
    h = ref.run(Y, U)
    s = make()
    gen_step = _lms_generated.lms_kernels(*sizes, specialize=False)[1]
    spec_step = _lms_generated.lms_kernels(*sizes)[1]
    s._bind_choice(_kernel_choice.KernelChoice(
        lambda spec: _lms_generated.lms_kernels(*sizes, specialize=spec), True, lambda f: False,
        10**9, 101))
    for k in range(300):
        assert (s._step_k is spec_step) == (k >= 101)
        yp, err = s.update(Y[k], U[k])
        assert np.array_equal(yp, h.y_pred[k]) and np.array_equal(err, h.error[k])
    assert gen_step is not spec_step
    assert np.array_equal(s._buf, ref._buf) and s.updates == h.updates
