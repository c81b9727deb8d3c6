"""RLS baseline (eqs 2.15/2.16)."""

import numpy as np
import pytest

from equivsys.identify import RLS, fit_arx

from .reference import rls_reference
from .test_lms import EXAMPLE_ALPHA, EXAMPLE_BETA, arma_data


def test_eq_2_16_sequential_mimo_matches_reference():
    rng = np.random.default_rng(1)
    Y, U = arma_data(EXAMPLE_ALPHA, EXAMPLE_BETA, 200, rng)
    f = RLS(2, 2, 2, p0=100.0, forgetting=0.99, warm_start=False)  # the reference's start
    h = f.run(Y, U)
    ref = rls_reference(Y, U, 2, 100.0, lam=0.99)
    np.testing.assert_allclose(h.alpha, ref[:, :2], rtol=1e-9, atol=1e-12)
    np.testing.assert_allclose(h.beta.reshape(len(Y), -1), ref[:, 2:], rtol=1e-9, atol=1e-12)


def test_noise_free_mimo_recovered_exactly():
    """Noise-free 2x2 data give back all 10 parameters."""
    rng = np.random.default_rng(2)
    Y, U = arma_data(EXAMPLE_ALPHA, EXAMPLE_BETA, 400, rng)
    f = RLS(2, 2, 2)
    f.run(Y, U)
    np.testing.assert_allclose(f.alpha, EXAMPLE_ALPHA, atol=1e-6)
    np.testing.assert_allclose(f.beta, EXAMPLE_BETA, atol=1e-6)


def test_run_equals_update():
    rng = np.random.default_rng(3)
    Y, U = arma_data(EXAMPLE_ALPHA, EXAMPLE_BETA, 200, rng)
    f, g = RLS(2, 2, 2, forgetting=0.98), RLS(2, 2, 2, forgetting=0.98)
    h = f.run(Y, U)
    preds = np.array([g.update(Y[k], U[k])[0] for k in range(len(Y))])
    assert np.array_equal(h.y_pred, preds) and np.array_equal(f.P, g.P)


@pytest.mark.parametrize("bad", [0.0, 1.5, -1.0])
def test_forgetting_out_of_range(bad):
    with pytest.raises(ValueError, match="forgetting"):
        RLS(1, forgetting=bad)


# -- exact start, warm start (RLS with lambda = 1 is the least-squares answer) -----------

def _noisy_mimo(N=400, seed=11):
    rng = np.random.default_rng(seed)
    Y, U = arma_data(EXAMPLE_ALPHA, EXAMPLE_BETA, N, rng)
    return Y + 0.01 * rng.standard_normal(Y.shape), U


def _own_lstsq(Y, U, n, n_beta):
    """Stacked least squares of eq 2.28 written out independently of fit_arx."""
    N, r = Y.shape
    m = U.shape[1]
    rows, rhs = [], []
    for k in range(max(n, n_beta), N):
        for l in range(r):
            phi = np.zeros(n + n_beta * r * m)
            phi[:n] = [Y[k - i, l] for i in range(1, n + 1)]
            B = np.zeros((n_beta, r, m))
            for i in range(1, n_beta + 1):
                B[i - 1, l] = U[k - i]
            phi[n:] = B.ravel()
            rows.append(phi)
            rhs.append(Y[k, l])
    return np.linalg.lstsq(np.array(rows), np.array(rhs), rcond=None)[0]


@pytest.mark.parametrize("n, n_beta, m, r", [(2, 2, 2, 2), (3, 2, 1, 1), (4, 4, 1, 2)])
def test_exact_start_with_lambda_1_is_the_least_squares_answer(n, n_beta, m, r):
    rng = np.random.default_rng(n + m + r)
    U = rng.standard_normal((500, m))
    Y = np.zeros((500, r))
    for k in range(2, 500):
        Y[k] = 1.2 * Y[k - 1] - 0.5 * Y[k - 2] + U[k - 1].sum() * np.arange(1, r + 1) * 0.3
    Y += 0.05 * rng.standard_normal(Y.shape)
    f = RLS(n, m, r, n_beta=n_beta)
    f.run(Y, U)
    theta = np.concatenate((f.alpha, f.beta.ravel()))
    ref = _own_lstsq(Y, U, n, n_beta)
    assert np.linalg.norm(theta - ref) <= 1e-10 * np.linalg.norm(ref)
    m_arx = fit_arx(Y, U, n, n_beta=n_beta)
    np.testing.assert_allclose(f.model.parameters(), m_arx.parameters(), rtol=1e-9, atol=1e-12)


def test_warm_start_uses_no_equation_before_the_store_holds_real_samples():
    Y, U = _noisy_mimo(50)
    f = RLS(2, 2, 2, alpha0=[0.3, 0.1])
    for k in range(2):
        f.update(Y[k], U[k])
    assert f.updates == 0 and np.array_equal(f.alpha, [0.3, 0.1]) and not f.initialized
    f.update(Y[2], U[2])
    assert f.updates == 1
    g = RLS(2, 2, 2, warm_start=False)
    g.run(Y[:3], U[:3])
    assert g.updates == 3


def test_no_estimate_until_every_parameter_is_determined():
    """The exact start waits for a full-rank record; the prior start (p0) does not."""
    f = RLS(2)
    h = f.run(np.zeros(100), np.zeros(100))
    assert not f.initialized and f.P is None and np.all(h.alpha == 0.0) and h.updates == 98
    g = RLS(2, p0=10.0)
    assert g.initialized and np.allclose(g.P, 10.0 * np.eye(4))


def _rls_pair(n, m, r, **kw):
    from equivsys.identify import _rls_kernels

    f, g = RLS(n, m, r, **kw), RLS(n, m, r, **kw)
    f._use_kernels("specialized")
    g._use_kernels("generic")
    assert f._choice.run_kernel(1) is not g._choice.run_kernel(1)
    assert f._choice.run_kernel(1) is _rls_kernels.rls_kernels(n, n, m, r)[0]
    return f, g


@pytest.mark.parametrize("n, m, r", [(2, 1, 1), (2, 2, 2), (3, 1, 2)])
@pytest.mark.parametrize("kw", [dict(), dict(forgetting=0.97, regressor="output-error"),
                                dict(p0=100.0, normalization="listing", y_scale=2.0),
                                dict(forgetting=0.99, y_scale=2.0, u_scale=0.5,
                                     warm_start=False)])
def test_straight_line_kernel_equals_loop_kernel_and_update_equals_run(n, m, r, kw):
    rng = np.random.default_rng(4)
    U = rng.standard_normal((300, m))
    Y = np.zeros((300, r))
    for k in range(2, 300):
        Y[k] = (1.1 * Y[k - 1] - 0.3 * Y[k - 2] + 0.2 * U[k - 1].sum()
                + 0.01 * rng.standard_normal(r))
    f, g = _rls_pair(n, m, r, **kw)
    hf, hg = f.run(Y, U), g.run(Y, U)
    for a in ("alpha", "beta", "y_pred", "error"):
        assert np.array_equal(getattr(hf, a), getattr(hg, a)), a
    assert hf.updates == hg.updates and np.array_equal(f._buf, g._buf)
    s, t = _rls_pair(n, m, r, **kw)
    for k in range(300):
        ps, es = s.update(Y[k], U[k])
        pt, et = t.update(Y[k], U[k])
        assert np.array_equal(ps, hf.y_pred[k]) and np.array_equal(pt, hf.y_pred[k])
    assert np.array_equal(s._buf, f._buf) and np.array_equal(t._buf, f._buf)


def test_constant_input_with_forgetting_keeps_running():
    """lambda = .95 with a constant input: no ZeroDivisionError, finite estimates, P bounded
    (forgetting suspended above the windup limit), the whole history kept."""
    rng = np.random.default_rng(0)
    N = 20000
    U = np.ones(N)
    U[:300] = rng.standard_normal(300)
    Y = np.zeros(N)
    for k in range(2, N):
        Y[k] = 1.5 * Y[k - 1] - 0.7 * Y[k - 2] + 0.5 * U[k - 1] + 1e-3 * rng.standard_normal()
    for kw in (dict(), dict(p0=1e3)):
        f = RLS(2, forgetting=0.95, **kw)
        h = f.run(Y, U)
        assert h.alpha.shape == (N, 2) and np.all(np.isfinite(h.alpha))
        assert np.all(np.isfinite(h.beta)) and np.all(np.isfinite(h.y_pred))
        D = f._view("D")
        assert np.all(np.isfinite(D)) and D.max() <= f._buf[f._lay["plim"][0]] / 0.95
        np.testing.assert_allclose(f.alpha, [1.5, -0.7], atol=0.05)
    g = RLS(2, forgetting=0.95)  # constant from the start: never determined, never fails
    h = g.run(Y[300:], U[300:])
    assert not g.initialized and np.all(h.alpha == 0.0)


def test_update_accepts_lists_and_scalars_like_arrays():
    Y, U = _noisy_mimo(60)
    f, g = RLS(2, 2, 2), RLS(2, 2, 2)
    for k in range(60):
        a = f.update(Y[k], U[k])
        b = g.update(Y[k].tolist(), U[k].tolist())
        assert np.array_equal(a[0], b[0])
    s, t = RLS(1), RLS(1)
    for k in range(20):
        assert np.array_equal(s.update(float(Y[k, 0]), float(U[k, 0]))[0],
                              t.update(Y[k, :1], U[k, :1])[0])


def test_run_rejects_a_bad_record_and_leaves_the_state():
    Y, U = _noisy_mimo(40)
    f = RLS(2, 2, 2)
    f.run(Y[:20], U[:20])
    before = f._buf.copy()
    bad = Y.copy()
    bad[30, 1] = np.nan
    with pytest.raises(ValueError, match="Y"):
        f.run(bad, U)
    with pytest.raises(ValueError, match="U"):
        f.run(Y, U[:10])
    assert np.array_equal(f._buf, before) and f.samples == 20


@pytest.mark.parametrize("kw, match", [(dict(p0=-1.0), "p0"), (dict(p0=[1.0, 2.0]), "p0"),
                                       (dict(windup_factor=1.0), "windup_factor"),
                                       (dict(warm_start="yes"), "warm_start"),
                                       (dict(forgetting=[0.9, 0.9]), "forgetting"),
                                       (dict(dt=-0.1), "dt")])
def test_constructor_errors_name_the_argument(kw, match):
    with pytest.raises((ValueError, TypeError), match=match):
        RLS(2, **kw)


# -- state dicts (equivsys.state) ---------------------------------------------------------------

@pytest.mark.parametrize("split", [5, 150])  # during the exact start, and after it
def test_restore_dump_continues_bit_identically(split, tmp_path):
    from equivsys.state import dump, load_state, restore, save_state

    Y, U = _noisy_mimo(300)
    f = RLS(2, 2, 2, forgetting=0.99, regressor="output-error", y_scale=[2.0, 1.0], dt=0.05)
    f.run(Y[:split], U[:split])
    g = restore(dump(f))
    save_state(f, tmp_path / "rls.state")
    h = load_state(tmp_path / "rls.state")
    assert isinstance(g, RLS) and isinstance(h, RLS) and g.samples == split
    hf, hg, hh = (x.run(Y[split:], U[split:]) for x in (f, g, h))
    for a in ("alpha", "beta", "y_pred", "error"):
        assert np.array_equal(getattr(hf, a), getattr(hg, a))
        assert np.array_equal(getattr(hf, a), getattr(hh, a))
    assert np.array_equal(f._buf, g._buf) and np.array_equal(f._buf, h._buf)
    assert g.model.dt == 0.05 and g.updates == f.updates


@pytest.mark.parametrize("key, value", [("theta", np.zeros(3)), ("D", -np.ones(10)),
                                        ("XS", np.zeros((3, 2))), ("count", -1),
                                        ("updates", 10**6), ("n", "two"),
                                        ("regressor", "measured"), ("y_scale", np.ones(3)),
                                        ("forgetting", 2.0), ("U", np.full(45, np.nan))])
def test_tampered_state_dict_is_refused_naming_the_key(key, value):
    from equivsys.state import StateFileError, dump, restore

    f = RLS(2, 2, 2)
    f.run(*_noisy_mimo(50))
    d = dump(f)
    d[key] = value
    with pytest.raises(StateFileError, match=key):
        restore(d)
    del d[key]
    with pytest.raises(StateFileError, match=key):
        restore(d)


def test_streaming_switch_to_the_straight_line_step_mid_stream_is_bit_identical():
    """The rule of docs/performance.md ("Which kernel"): update() starts on the loop form and
    switches to the straight-line step after step_min samples; both read and write the same
    packed buffer (rls_layout), so the numbers (eqs 2.15/2.16) continue unchanged."""
    from equivsys.identify import _kernel_choice, _rls_kernels

    rng = np.random.default_rng(7)
    U = rng.standard_normal((200, 2))
    Y = np.zeros((200, 2))
    for k in range(2, 200):
        Y[k] = 1.1 * Y[k - 1] - 0.3 * Y[k - 2] + 0.2 * U[k - 1].sum()
    ref = RLS(2, 2, 2, forgetting=0.98)
    ref._use_kernels("generic")
    h = ref.run(Y, U)
    s = RLS(2, 2, 2, forgetting=0.98)
    loops, straight = (_rls_kernels.rls_kernels(2, 2, 2, 2, specialize=b)[1] for b in (False, True))
    s._bind_choice(_kernel_choice.KernelChoice(
        lambda spec: _rls_kernels.rls_kernels(2, 2, 2, 2, specialize=spec), True,
        lambda func: False, 10**9, 57))
    for k in range(200):
        assert s._step_k is (loops if k < 57 else straight)
        yp, _ = s.update(Y[k], U[k])
        assert np.array_equal(yp, h.y_pred[k])
    assert np.array_equal(s._buf, ref._buf) and s.updates == h.updates
