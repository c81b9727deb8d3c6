"""LMS/IMLMS options: warm start, normalized step, divergence check, history.

Each option is checked against an explicit statement of the thesis's equations it modifies
(2.28/2.38/2.40 for LMS, 2.69/2.72/2.73/2.40 for IMLMS; ``reference.lms_reference``), against
padasip where it implements the same filter, and for bit-identity where it must change nothing.
"""

import numpy as np
import pytest

from equivsys.identify import IMLMS, LMS, RLS
from equivsys.state import StateFileError, dump, restore

from .reference import lms_reference
from .test_imlms import KNOWN
from .test_imlms import data as imlms_data
from .test_lms import EXAMPLE_ALPHA, EXAMPLE_BETA, arma_data


def _same_history(h1, h2):
    return all(np.array_equal(getattr(h1, a), getattr(h2, a))
               for a in ("alpha", "beta", "y_pred", "error")) and h1.updates == h2.updates


def _example_record(N=400, seed=3):
    return arma_data(EXAMPLE_ALPHA, EXAMPLE_BETA, N, np.random.default_rng(seed))


# -- warm start ----------------------------------------------------------------------------------

def test_warm_start_eqs_2_38_2_40_skip_the_first_n_samples():
    """warm_start=True: eqs 2.38/2.40 apply from sample n on (the stores then hold real
    samples); before that the weights stay at alpha0/beta0."""
    Y, U = _example_record(200)
    mu_a, mu_b = np.array([0.01, 0.02]), np.array([0.03, 0.015])
    b0 = np.full((2, 2, 2), 0.1)
    f = LMS(2, 2, 2, mu_alpha=mu_a, mu_beta=mu_b, alpha0=[0.5, 0.1], beta0=b0,
            warm_start=True)
    h = f.run(Y, U)
    ra, rb = lms_reference(Y, U, 2, 2, mu_a, mu_b, [0.5, 0.1], b0, start=2)
    np.testing.assert_allclose(h.alpha, ra, rtol=1e-12, atol=1e-15)
    np.testing.assert_allclose(h.beta, rb, rtol=1e-12, atol=1e-15)
    assert np.array_equal(h.alpha[1], [0.5, 0.1]) and h.updates == 198 and f.warm_start


def test_warm_start_has_the_meaning_of_rls_warm_start():
    """The same samples are skipped by LMS (eqs 2.38/2.40), IMLMS (2.73/2.40) and RLS (2.16):
    those before the store is full."""
    Y, U = _example_record(50)
    for n, nb in ((2, 2), (3, 1)):
        rls = RLS(n, 2, 2, n_beta=nb, warm_start=True)
        lms = LMS(n, 2, 2, n_beta=nb, mu=1e-3, warm_start=True)
        assert rls.run(Y, U).updates == lms.run(Y, U).updates == 50 - n
    im = IMLMS(KNOWN, 1, 2, 2, warm_start=True)
    assert im.run(Y, U).updates == 50 - 3 and im.guard == "count"


@pytest.mark.parametrize("regressor", ["equation-error", "output-error"])
def test_imlms_warm_start_is_the_count_guard_bit_for_bit(regressor):
    """One mechanism: IMLMS(warm_start=True) is IMLMS(guard="count") (eq 2.69/2.73)."""
    Y, U, _ = imlms_data(300)
    kw = dict(mu_alpha=[0.002], mu_beta=[0.004, 0.002, 0.001], regressor=regressor,
              alpha0=[0.5])
    a, b = IMLMS(KNOWN, 1, warm_start=True, **kw), IMLMS(KNOWN, 1, guard="count", **kw)
    assert _same_history(a.run(Y, U), b.run(Y, U)) and a.warm_start and b.warm_start
    assert np.array_equal(a._buf, b._buf)
    with pytest.raises(ValueError, match="warm_start"):
        IMLMS(KNOWN, 1, warm_start=True, guard="listing")


# -- normalized step -----------------------------------------------------------------------------

@pytest.mark.parametrize("regressor", ["equation-error", "output-error"])
def test_normalized_eqs_2_38_2_40_match_reference(regressor):
    """NLMS: the steps of 2.38/2.40 divided by eps + |phi|^2 (the r stacked regressors);
    2x2, per-coefficient step sizes, a y_scale that makes the internal units differ."""
    Y, U = _example_record(300)
    mu_a, mu_b = np.array([0.1, 0.2]), np.array([0.3, 0.15])
    b0 = np.full((2, 2, 2), 0.05)
    f = LMS(2, 2, 2, mu_alpha=mu_a, mu_beta=mu_b, alpha0=[0.5, 0.1], beta0=b0,
            regressor=regressor, normalized=True, eps=0.01)
    h = f.run(Y, U)
    ra, rb = lms_reference(Y, U, 2, 2, mu_a, mu_b, [0.5, 0.1], b0,
                           output_error=regressor == "output-error", normalized=True, eps=0.01)
    assert h.diverged_at is None and f.normalized and f.eps == 0.01
    np.testing.assert_allclose(h.alpha, ra, rtol=1e-11, atol=1e-14)
    np.testing.assert_allclose(h.beta, rb, rtol=1e-11, atol=1e-14)


def test_normalized_imlms_eqs_2_69_2_73_2_40_match_reference():
    """Normalized IMLMS: phi holds the prefiltered regressors w of eq 2.72 (not y)."""
    Y, U, _ = imlms_data(300, m=2, r=2)
    mu_a, mu_b = [0.2], [0.3, 0.2, 0.1]
    b0 = np.full((3, 2, 2), 0.05)
    f = IMLMS(KNOWN, 1, 2, 2, mu_alpha=mu_a, mu_beta=mu_b, alpha0=[0.5], beta0=b0,
              normalized=True, eps=1e-3)
    h = f.run(Y, U)
    ra, rb = lms_reference(Y, U, 1, 3, mu_a, mu_b, [0.5], b0, known=KNOWN, normalized=True,
                           eps=1e-3)
    np.testing.assert_allclose(h.alpha, ra, rtol=1e-11, atol=1e-14)
    np.testing.assert_allclose(h.beta, rb, rtol=1e-11, atol=1e-14)


def test_normalized_lms_matches_padasip_filter_nlms():
    """SISO, n = 2: LMS(normalized=True) is padasip's FilterNLMS on x = [y(k-1), y(k-2),
    u(k-1), u(k-2)] (its mu = 2 x ours, the convention of eq 2.13; the same eps)."""
    pa = pytest.importorskip("padasip")
    rng = np.random.default_rng(11)
    Y, U = arma_data([1.5, -0.7], [[[0.2]], [[0.1]]], 800, rng)
    mu, eps = 0.3, 0.5
    f = LMS(2, mu=mu, alpha0=[0.1, 0.0], beta0=[0.05, 0.0], normalized=True, eps=eps)
    h = f.run(Y, U)
    peer = pa.filters.FilterNLMS(n=4, mu=2 * mu, eps=eps, w=np.array([0.1, 0.0, 0.05, 0.0]))
    y, u = Y[:, 0], U[:, 0]
    traj = []
    for k in range(len(y)):
        x = np.array([y[k - 1] if k >= 1 else 0.0, y[k - 2] if k >= 2 else 0.0,
                      u[k - 1] if k >= 1 else 0.0, u[k - 2] if k >= 2 else 0.0])
        peer.adapt(y[k], x)
        traj.append(peer.w.copy())
    traj = np.array(traj)
    np.testing.assert_allclose(h.alpha, traj[:, :2], rtol=0, atol=1e-12)
    np.testing.assert_allclose(h.beta[:, :, 0, 0], traj[:, 2:], rtol=0, atol=1e-12)
    np.testing.assert_allclose(f.alpha, [1.5, -0.7], atol=1e-3)


def test_normalized_step_does_not_depend_on_the_signal_scale():
    """The same mu on a record 10^4 times larger (eps scaled with |phi|^2) gives the same
    alphas and betas, where plain LMS (eqs 2.38/2.40) with that mu diverges on it."""
    Y, U = _example_record(2000)
    c = 1e4
    a = LMS(2, 2, 2, mu=0.2, normalized=True, eps=1e-6)
    b = LMS(2, 2, 2, mu=0.2, normalized=True, eps=1e-6 * c * c)
    a.run(Y, U, history="none")
    b.run(c * Y, c * U, history="none")
    np.testing.assert_allclose(b.alpha, a.alpha, rtol=1e-9)
    np.testing.assert_allclose(b.beta, a.beta, rtol=1e-9, atol=1e-15)
    assert a.diverged_at is None and b.diverged_at is None
    plain = LMS(2, 2, 2, mu=0.2)
    assert plain.run(c * Y, c * U, history="none").diverged_at is not None


def test_normalized_run_equals_update_and_generic_kernel():
    """The option is a run-time flag of one kernel: generated and generic kernels, record
    and streaming calls agree bit for bit."""
    Y, U = _example_record(300)
    kw = dict(mu=0.2, normalized=True, warm_start=True, y_scale=[2.0, 0.5], u_scale=3.0)
    f, g, s = (LMS(2, 2, 2, **kw) for _ in range(3))
    f._use_kernels("specialized")
    g._use_kernels("generic")
    s._use_kernels("generic")
    h = f.run(Y, U)
    assert _same_history(h, g.run(Y, U))
    errs = np.array([s.update(Y[k], U[k])[1] for k in range(Y.shape[0])])
    assert np.array_equal(errs, h.error) and np.array_equal(s._buf, f._buf)
    assert np.array_equal(g._buf, f._buf)


# -- divergence ----------------------------------------------------------------------------------

def _first_divergence(h_ieee, bound):
    """The first sample at which the unchecked trajectory breaks the rule of the check: a
    prediction's magnitude, or the weights' 1-norm (physical units), not finite or > bound."""
    bound = min(bound, np.finfo(float).max)  # inf: finiteness only
    with np.errstate(all="ignore"):
        w1 = (np.abs(h_ieee.alpha).sum(axis=1)
              + np.abs(h_ieee.beta).reshape(len(h_ieee.alpha), -1).sum(axis=1))
        yp = np.abs(h_ieee.y_pred).max(axis=1)
    bad = ~(w1 <= bound) | ~(yp <= bound)
    return int(np.argmax(bad)) if bad.any() else None


@pytest.mark.parametrize("bound", [1e6, 1e100, np.inf])
def test_divergence_is_flagged_at_its_first_sample_and_weights_stay_finite(bound):
    """mu far too large for eqs 2.38/2.40: History.diverged_at is the first sample whose
    update the check refuses; the weights are those before it from then on, never inf/NaN."""
    Y, U = _example_record(400)
    kw = dict(mu=3.0, y_scale=2.0, u_scale=0.5)
    ieee = LMS(2, 2, 2, divergence_bound=None, **kw)
    with np.errstate(all="ignore"):
        h0 = ieee.run(Y, U)
    assert not np.all(np.isfinite(h0.alpha[-1]))  # without the check: inf/NaN (the listings)
    f = LMS(2, 2, 2, divergence_bound=bound, **kw)
    h = f.run(Y, U)
    k = _first_divergence(h0, bound)
    assert k is not None and h.diverged_at == k == f.diverged_at and h.updates == k
    for a in ("alpha", "beta", "y_pred", "error"):  # identical up to the flagged sample
        assert np.array_equal(getattr(h, a)[:k], getattr(h0, a)[:k]), a
    assert np.all(h.alpha[k:] == h.alpha[k - 1]) and np.all(h.beta[k:] == h.beta[k - 1])
    assert np.all(np.isfinite(h.alpha)) and np.all(np.isfinite(h.beta))
    assert f.updates == k and f.samples == 400
    # streaming: the same flag and weights; the refused update is not an error
    s = LMS(2, 2, 2, divergence_bound=bound, **kw)
    for j in range(400):
        s.update(Y[j], U[j])
    assert s.diverged_at == k and np.array_equal(s._buf, f._buf)
    # a second record starts after the flag: it reports it as before its start
    assert f.run(Y[:10], U[:10]).diverged_at == k - 400
    f.reset()
    assert f.diverged_at is None and f.samples == 0


def test_unstable_output_error_prediction_is_flagged():
    """Output-error regressor (the listing's predicted outputs, eq 2.69) with an unstable
    frozen model: the prediction grows past the bound; the (unchanged) weights stay."""
    Y, U = _example_record(300)
    f = LMS(1, 2, 2, mu=0.0, alpha0=[1.5], beta0=np.full((1, 2, 2), 0.1),
            regressor="output-error", divergence_bound=1e8)
    h = f.run(Y, U)
    assert h.diverged_at is not None and h.updates == h.diverged_at
    assert np.abs(h.y_pred[h.diverged_at]).max() > 1e8 >= np.abs(h.y_pred[h.diverged_at - 1]).max()
    assert np.all(h.alpha == 1.5)


def test_check_changes_nothing_on_a_converging_run():
    """With no divergence the check leaves every number of eqs 2.28/2.38/2.40 as they are."""
    Y, U = _example_record(600)
    for kw in (dict(), dict(regressor="output-error", mu=0.01), dict(normalization="listing")):
        a = LMS(2, 2, 2, **kw)
        b = LMS(2, 2, 2, divergence_bound=None, **kw)
        assert _same_history(a.run(Y, U), b.run(Y, U)) and a.diverged_at is None


def test_snapshot_restore_clears_the_flag():
    """A diverged filter (eqs 2.38/2.40 with mu too large) restarts from its snapshot."""
    Y, U = _example_record(300)
    f = LMS(2, 2, 2, mu=3.0)
    s = f.snapshot()
    f.run(Y, U, history="none")
    assert f.diverged_at is not None
    f.restore(s)
    assert f.diverged_at is None and f.samples == 0


# -- history ---------------------------------------------------------------------------------------

@pytest.mark.parametrize("N", [0, 1, 7, 300])
def test_history_every_k_final_none_are_the_rows_of_all(N):
    """The kept rows are those of the full trajectory of eqs 2.38/2.40, bit for bit."""
    Y, U = _example_record(max(N, 1))
    Y, U = Y[:N], U[:N]
    kw = dict(mu=0.02, y_scale=2.0, u_scale=[0.5, 1.5])
    full = LMS(2, 2, 2, **kw).run(Y, U)
    for history in (1, 3, 7, 1000, "final", "none"):
        f = LMS(2, 2, 2, **kw)
        h = f.run(Y, U, history=history)
        idx = {"final": np.arange(max(N - 1, 0), N), "none": np.arange(0)}.get(history)
        if idx is None:
            idx = np.arange(history - 1, N, history)
        assert np.array_equal(h.index if h.index is not None else np.arange(N), idx)
        assert np.array_equal(h.alpha, full.alpha[idx]) and np.array_equal(h.beta, full.beta[idx])
        assert np.array_equal(h.y_pred, full.y_pred) and np.array_equal(h.error, full.error)
        assert h.updates == full.updates
        if N:
            assert np.array_equal(f.alpha, full.alpha[-1]) and np.array_equal(f.beta,
                                                                               full.beta[-1])
    assert LMS(2).run(np.ones(5), np.ones(5)).index is None


@pytest.mark.parametrize("history", [0, -2, True, 2.0, "every", None])
def test_history_errors_name_the_argument(history):
    f = LMS(2)
    with pytest.raises(ValueError, match="history"):
        f.run(np.ones(5), np.ones(5), history=history)
    assert f.samples == 0


# -- update() inputs -------------------------------------------------------------------------------

def _inputs(y, u):
    """The same sample in every accepted form."""
    ro_y = y.copy()
    ro_y.flags.writeable = False
    fortran_row = np.asfortranarray(np.vstack([y, -y]))[0]  # strided
    return [(y.tolist(), u.tolist()), (tuple(y), tuple(u)), ([np.float64(v) for v in y], u),
            (np.repeat(y, 2)[::2], np.repeat(u, 2)[::2]), (ro_y, u), (fortran_row, u)]


@pytest.mark.parametrize("make", [lambda: LMS(2, 2, 2, mu=0.01),
                                  lambda: IMLMS([0.5], 1, 2, 2, normalized=True),
                                  lambda: RLS(2, 2, 2)])
def test_update_accepts_every_real_vector_form_like_arrays(make):
    """Lists, tuples, numpy scalars, strided and read-only vectors: the same sample of eqs
    2.38/2.40 (LMS), 2.69/2.73 (normalized IMLMS), 2.16 (RLS) as float64 arrays."""
    Y, U = _example_record(40)
    ref = make()
    outs = [ref.update(Y[k], U[k]) for k in range(40)]
    for j in range(6):
        f = make()
        for k in range(40):
            y, u = _inputs(Y[k], U[k])[j]
            a = f.update(y, u)
            assert np.array_equal(a[0], outs[k][0]) and np.array_equal(a[1], outs[k][1]), j
        assert np.array_equal(f._buf, ref._buf)


@pytest.mark.parametrize("make", [lambda: LMS(1), lambda: RLS(1)])
def test_update_accepts_numbers_for_one_input_and_output(make):
    f, g = make(), make()
    for y, u in ((1.0, 2), (np.float64(0.5), np.int64(1)), (np.float32(0.25), np.uint8(1))):
        a, b = f.update(y, u), g.update(np.array([float(y)]), np.array([float(u)]))
        assert np.array_equal(a[0], b[0])
    assert np.array_equal(f._buf, g._buf)


@pytest.mark.parametrize("make", [lambda: LMS(2, 2, 2, mu=0.01), lambda: RLS(2, 2, 2)])
@pytest.mark.parametrize("y, u, match", [
    ([], [0.0, 0.0], "y"),
    ([1.0, 0.0], [], "u"),
    (np.array([1.0 + 1j, 0.0]), [0.0, 0.0], "y"),
    ([np.complex128(1 + 1j), 0.0], [0.0, 0.0], "y"),
    ([1.0, 0.0], np.complex128(1 + 1j), "u"),
    ([1.0, None], [0.0, 0.0], "y"),
    ("ab", [0.0, 0.0], "y"),
    (np.zeros((2, 1)), [0.0, 0.0], "y"),
    ([1.0, 0.0], np.zeros((1, 2)), "u"),
])
def test_update_bad_input_names_the_argument_and_changes_nothing(make, y, u, match):
    f = make()
    f.update(np.ones(2), np.ones(2))
    before = f._buf.copy()
    with pytest.raises((ValueError, TypeError), match=match):
        f.update(y, u)
    assert np.array_equal(f._buf, before) and f.samples == 1


# -- constructor errors ----------------------------------------------------------------------------

@pytest.mark.parametrize("cls", [LMS, IMLMS])
@pytest.mark.parametrize("kw, match", [
    (dict(y_scale=1e-320), "y_scale"), (dict(u_scale=1e200), "u_scale"),
    (dict(dt="x"), "dt"), (dict(dt=-1.0), "dt"), (dict(dt=float("nan")), "dt"),
    (dict(eps=0.0), "eps"), (dict(eps=-1.0), "eps"), (dict(eps=float("nan")), "eps"),
    (dict(eps=float("inf")), "eps"), (dict(eps="a"), "eps"),
    (dict(divergence_bound=0.0), "divergence_bound"),
    (dict(divergence_bound=float("nan")), "divergence_bound"),
    (dict(divergence_bound="big"), "divergence_bound"),
    (dict(warm_start="yes"), "warm_start"), (dict(normalized=1), "normalized"),
])
def test_option_errors_name_the_argument(cls, kw, match):
    args = (2,) if cls is LMS else ([0.5], 1)
    with pytest.raises((ValueError, TypeError), match=match):
        cls(*args, **kw)


def test_rls_scale_range_is_checked_too():
    with pytest.raises(ValueError, match="y_scale"):
        RLS(2, y_scale=1e-320)


# -- state dicts -----------------------------------------------------------------------------------

@pytest.mark.parametrize("make", [
    lambda: LMS(2, 2, 2, mu=0.3, normalized=True, warm_start=True, eps=1e-3,
                divergence_bound=1e9, dt=0.1),
    lambda: LMS(2, 2, 2, mu=3.0, divergence_bound=1e6),  # diverges in the first part
    lambda: IMLMS(KNOWN, 1, 2, 2, 0.2, 0.1, normalized=True, warm_start=True,
                  divergence_bound=None),
])
def test_state_dict_round_trip_continues_bit_identically(make, tmp_path):
    """Saved half way and restored, the filter continues eqs 2.38/2.40 (2.73/2.40) with its
    options and divergence flag exactly as the uninterrupted one."""
    from equivsys.state import load_state, save_state

    Y, U = _example_record(300)
    whole = make()
    h = whole.run(Y, U)
    first = make()
    first.run(Y[:150], U[:150])
    d = dump(first)
    assert d["version"] == 2
    save_state(first, tmp_path / "f.state")
    second = load_state(tmp_path / "f.state")
    assert (second.normalized, second.warm_start, second.eps, second.divergence_bound,
            second.diverged_at) == (first.normalized, first.warm_start, first.eps,
                                    first.divergence_bound, first.diverged_at)
    h2 = second.run(Y[150:], U[150:])
    assert np.array_equal(h2.alpha, h.alpha[150:]) and np.array_equal(h2.error, h.error[150:])
    assert np.array_equal(second._buf, whole._buf) and second.updates == whole.updates


def test_version_1_state_dict_loads_without_the_new_options():
    """A dict from before these options (no normalized/eps/divergence_bound/diverged_at
    keys, version 1) describes a filter without them, and loads as one."""
    f = LMS(2, 2, 2, mu=0.01)
    f.run(*_example_record(20))
    d = dump(f)
    for key in ("normalized", "eps", "divergence_bound", "diverged_at"):
        del d[key]
    d["version"] = 1
    g = restore(d)
    assert not g.normalized and g.divergence_bound is None and g.diverged_at is None
    for name in ("ai", "beta", "XS", "US", "mua", "mub", "ysr", "us", "ratio"):
        assert np.array_equal(getattr(g.compiled_state, name), getattr(f.compiled_state, name))
    assert g.samples == f.samples == 20 and g.updates == f.updates


@pytest.mark.parametrize("key, value, match", [
    ("guard", "listing", "guard"), ("diverged_at", 500, "diverged_at"),
    ("eps", -1.0, "eps"), ("normalized", "yes", "normalized")])
def test_tampered_lms_state_dict_is_refused_naming_the_key(key, value, match):
    f = LMS(2, mu=0.01)
    f.run(np.ones(30), np.ones(30))
    d = dump(f)
    d[key] = value
    with pytest.raises(StateFileError, match=match):
        restore(d)
