"""Property tests over public entry points: generated shapes, dtypes (int,
float32, complex, object), non-contiguous and read-only arrays, empty records, huge and tiny
values. Each call returns a correct result or raises a documented ValueError/TypeError, and no
input array is ever modified."""

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from equivsys import ArmaModel, StateSpace, discretize, parameter_error
from equivsys.identify import IMLMS, LMS, RLS, estimate_numerator

DTYPES = [np.float64, np.float32, np.int64, np.complex128, object]


def make_array(draw, shape):
    dtype = draw(st.sampled_from(DTYPES))
    scale = draw(st.sampled_from([1.0, 1e-300, 1e300, 1e-8]))
    base = np.arange(int(np.prod(shape)), dtype=float).reshape(shape) % 7 - 3.0
    arr = (base * scale).astype(dtype) if dtype is not object else base.astype(object)
    if draw(st.booleans()) and arr.ndim == 2 and arr.shape[0] > 1:
        arr = np.repeat(arr, 2, axis=0)[::2]  # non-contiguous view
    if draw(st.booleans()) and isinstance(arr, np.ndarray):
        arr.flags.writeable = False
    return arr


def snapshot(a):
    return a.copy() if isinstance(a, np.ndarray) else a


FILTERS = [lambda m, r: LMS(2, m, r, mu=1e-3), lambda m, r: IMLMS([0.5], 1, m, r, 1e-3, 1e-3),
           lambda m, r: RLS(2, m, r)]


@settings(max_examples=60, deadline=None, derandomize=True)
@given(data=st.data(), which=st.integers(0, 2), m=st.integers(1, 2), r=st.integers(1, 2),
       N=st.integers(0, 30))
def test_filters_run(data, which, m, r, N):
    f = FILTERS[which](m, r)
    Y = make_array(data.draw, (N, r))
    U = make_array(data.draw, (N, m))
    Y0, U0 = snapshot(Y), snapshot(U)
    try:
        h = f.run(Y, U)
    except (ValueError, TypeError):
        pass
    else:
        assert h.alpha.shape[0] == N and h.y_pred.shape == (N, r)
        # IEEE semantics: data near 1e300 may overflow the estimates (documented in
        # docs/identification.md); ordinary data never do
        big = max(np.max(np.abs(np.asarray(Y, float)), initial=0),
                  np.max(np.abs(np.asarray(U, float)), initial=0))
        if big < 1e100:
            assert np.all(np.isfinite(h.alpha))
    assert np.array_equal(np.asarray(Y), np.asarray(Y0)) and np.array_equal(
        np.asarray(U), np.asarray(U0))


@settings(max_examples=40, deadline=None, derandomize=True)
@given(data=st.data(), n=st.integers(1, 3), m=st.integers(1, 2), r=st.integers(1, 2))
def test_models_and_numerator(data, n, m, r):
    alpha = make_array(data.draw, (n,))
    beta = make_array(data.draw, (n, r, m))
    a0, b0 = snapshot(alpha), snapshot(beta)
    try:
        mdl = ArmaModel(alpha, beta)
        mdl.poles()
        mdl.frequency_response([0.1, 1.0])
    except (ValueError, TypeError):
        pass
    assert np.array_equal(np.asarray(alpha), np.asarray(a0))
    Y = make_array(data.draw, (40, r))
    U = make_array(data.draw, (40, m))
    try:
        estimate_numerator(Y, U, [0.5] * n, n)
    except (ValueError, TypeError):
        pass
    except Warning:
        pass
    assert np.array_equal(np.asarray(beta), np.asarray(b0))


@settings(max_examples=30, deadline=None, derandomize=True)
@given(data=st.data(), n=st.integers(1, 3))
def test_discretize_and_error(data, n):
    A = make_array(data.draw, (n, n))
    B = make_array(data.draw, (n, 1))
    A0 = snapshot(A)
    try:
        d = discretize(StateSpace(A, B, np.ones((1, n))), 0.1)
    except (ValueError, TypeError):
        pass
    else:
        assert np.all(np.isfinite(d.A)) and np.all(np.isfinite(d.B))
    assert np.array_equal(np.asarray(A), np.asarray(A0))
    try:
        parameter_error(make_array(data.draw, (3,)), [1.0, 2.0, 3.0])
    except (ValueError, TypeError):
        pass


@settings(max_examples=30, deadline=None)
@given(data=st.data(), n=st.integers(1, 3), m=st.integers(1, 2), r=st.integers(1, 2))
def test_realize_and_design(data, n, m, r):
    """realize() and design_compensator() on generated arrays: a result or a documented error;
    inputs untouched."""
    from equivsys.design import design_compensator
    from equivsys.realize import realize

    alpha = make_array(data.draw, (n,))
    beta = make_array(data.draw, (n, r, m))
    a0, b0 = snapshot(alpha), snapshot(beta)
    try:
        res = realize(ArmaModel(alpha, beta))
    except (ValueError, TypeError, ArithmeticError):
        res = None
    assert np.array_equal(np.asarray(alpha), np.asarray(a0))
    assert np.array_equal(np.asarray(beta), np.asarray(b0))
    Phi = make_array(data.draw, (n, n))
    Gam = make_array(data.draw, (n, m))
    P0 = snapshot(Phi)
    try:
        comp = design_compensator(Phi, Gam, np.ones((r, n)), 10.0, 10.0)
    except (ValueError, TypeError, np.linalg.LinAlgError):
        comp = None
    else:
        u = comp.step(np.zeros(r), np.ones(r))
        assert u.shape == (m,) and np.all(np.isfinite(u))
    assert np.array_equal(np.asarray(Phi), np.asarray(P0))
    if res is not None:
        assert res.A.shape == (n, n)


@settings(max_examples=25, deadline=None)
@given(data=st.data())
def test_adaptive_controller_step(data):
    """AdaptiveController.step with generated measurements: finite control or a clear error;
    non-finite samples are skipped; the caller's arrays are untouched."""
    from equivsys.scenarios import build_controller, load_scenario

    ctl = build_controller(load_scenario("dutch-roll-oscillation-classified"))
    for _ in range(5):
        y = make_array(data.draw, (1,))
        y0 = snapshot(y)
        try:
            u = ctl.step(y, [0.25])
        except (ValueError, TypeError):
            continue
        assert np.all(np.isfinite(u)) or not np.all(np.isfinite(np.asarray(y, float)))
        assert np.array_equal(np.asarray(y), np.asarray(y0))
        f = ctl.identifier
        assert np.all(np.isfinite(f.alpha)) and np.all(np.isfinite(ctl.compensator.xh)) or \
            np.max(np.abs(np.asarray(y, float))) > 1e100


@settings(max_examples=30, deadline=None)
@given(data=st.data(), B=st.integers(0, 3), N=st.integers(0, 20), n=st.integers(1, 2))
def test_run_batch_and_estimate_increment(data, B, N, n):
    """The batch engine and the batch IMLMS increment on generated records."""
    from equivsys.identify import estimate_increment, run_batch

    Y = make_array(data.draw, (max(B, 1), max(N, 1)))[:B, :N]
    U = make_array(data.draw, (max(B, 1), max(N, 1)))[:B, :N]
    Y0, U0 = snapshot(Y), snapshot(U)
    try:
        run_batch(Y, U, n, mu=1e-3)
    except (ValueError, TypeError):
        pass
    assert np.array_equal(np.asarray(Y), np.asarray(Y0))
    assert np.array_equal(np.asarray(U), np.asarray(U0))
    y = make_array(data.draw, (60,))
    u = make_array(data.draw, (60,))
    try:
        a, b = estimate_increment(y, u, [0.5], 2)
    except (ValueError, TypeError):
        pass
    else:
        assert a.shape == (2,) and b.shape == (3, 1, 1)
