"""Bad input to the identifiers: clear errors naming the argument, state untouched."""

import numpy as np
import pytest

from equivsys.identify import IMLMS, LMS, RLS


def snapshot(f):
    return {k: v for k, v in f.state_dict().items() if isinstance(v, np.ndarray | int)}


@pytest.mark.parametrize(
    "kwargs, match",
    [
        (dict(n=0), "n"),
        (dict(n=2, mu=-0.1), "mu"),
        (dict(n=2, n_beta=3), "n_beta"),
        (dict(n=2, n_beta=0), "n_beta"),
        (dict(n=2, mu_alpha=[0.1, 0.1, 0.1]), "mu_alpha"),
        (dict(n=2, mu_beta=[-0.1, 0.1]), "mu_beta"),
        (dict(n=2, regressor="measured"), "regressor"),
        (dict(n=2, normalization="x"), "normalization"),
        (dict(n=2, y_scale=0.0), "y_scale"),
        (dict(n=2, m=2, u_scale=[1.0, 2.0, 3.0]), "u_scale"),
        (dict(n=2, alpha0=[1.0]), "alpha0"),
        (dict(n=2, beta0=np.zeros((2, 2, 1))), "beta0"),
        (dict(n=2, mu=float("nan")), "mu"),
        (dict(n=2, m=0), "m"),
        (dict(n=2, r=2, y_scale=[1.0, 2.0], normalization="listing"), "y_scale"),
    ],
)
def test_lms_constructor_errors(kwargs, match):
    with pytest.raises((ValueError, TypeError), match=match):
        LMS(**kwargs)


@pytest.mark.parametrize(
    "args, kwargs, match",
    [
        (([],), dict(p=2), "known_alpha"),
        (([[1.0, 2.0]],), dict(p=2), "known_alpha"),
        (([1.0, float("inf")],), dict(p=2), "known_alpha"),
        (([1.0],), dict(p=0), "p"),
        (([1.0],), dict(p=2, n_beta=4), "n_beta"),
        (([1.0],), dict(p=2, alpha0=[1.0, 2.0, 3.0]), "alpha0"),
        (([1.0],), dict(p=2, guard="always"), "guard"),
    ],
)
def test_imlms_constructor_errors(args, kwargs, match):
    with pytest.raises((ValueError, TypeError), match=match):
        IMLMS(*args, **kwargs)


@pytest.mark.parametrize("make", [
    lambda: LMS(2, 2, 2, mu=0.01, alpha0=[0.1, 0.2]),
    lambda: IMLMS([0.5], 1, 2, 2, alpha0=[0.1]),
    lambda: RLS(2, 2, 2),
])
@pytest.mark.parametrize(
    "y, u, match",
    [
        ([1.0, np.nan], [0.0, 0.0], "y"),
        ([1.0, 0.0], [np.inf, 0.0], "u"),
        ([1.0], [0.0, 0.0], "y"),
        ([1.0, 0.0], [0.0], "u"),
        ([1.0, 0.0], [[0.0, 0.0]], "u"),
        ([1.0 + 1j, 0.0], [0.0, 0.0], "y"),
        (["a", "b"], [0.0, 0.0], "y"),
    ],
)
def test_rejected_update_leaves_state_unchanged(make, y, u, match):
    f = make()
    rng = np.random.default_rng(0)
    for _ in range(5):
        f.update(rng.standard_normal(2), rng.standard_normal(2))
    if isinstance(f, RLS):
        before = (f.alpha.copy(), f.beta.copy(), f.P, f._XS.copy(), f._US.copy(), f.samples)
    else:
        before = snapshot(f)
    with pytest.raises((ValueError, TypeError), match=match):
        f.update(y, u)
    if isinstance(f, RLS):
        after = (f.alpha, f.beta, f.P, f._XS, f._US, f.samples)
        for a, b in zip(before, after, strict=True):
            assert np.array_equal(a, b)
    else:
        after = snapshot(f)
        for k in before:
            assert np.array_equal(before[k], after[k]), k


@pytest.mark.parametrize(
    "Y, U, match",
    [
        (np.zeros((10, 3)), np.zeros((10, 2)), "Y"),
        (np.zeros((10, 2)), np.zeros((9, 2)), "U"),
        (np.full((10, 2), np.nan), np.zeros((10, 2)), "Y"),
    ],
)
def test_run_rejects_bad_records(Y, U, match):
    f = LMS(2, 2, 2)
    with pytest.raises(ValueError, match=match):
        f.run(Y, U)
    assert f.samples == 0


def test_inputs_are_not_modified():
    rng = np.random.default_rng(0)
    Y, U = rng.standard_normal((50, 2)), rng.standard_normal((50, 2))
    Y0, U0 = Y.copy(), U.copy()
    Y.flags.writeable = False
    LMS(2, 2, 2, mu=0.01).run(Y, U)
    assert np.array_equal(Y, Y0) and np.array_equal(U, U0)


def test_empty_record():
    h = LMS(2).run(np.zeros((0, 1)), np.zeros((0, 1)))
    assert h.alpha.shape == (0, 2) and h.beta.shape == (0, 2, 1, 1)


@pytest.mark.parametrize("bad", [np.nan, np.inf, -np.inf])
@pytest.mark.parametrize("make", [lambda: LMS(2), lambda: RLS(2)])
def test_record_finiteness_is_exact_for_large_values(make, bad):
    """The record check (one sum of squares, the entries tested one by one only when it is
    not finite): finite entries whose squares overflow are accepted and give the same numbers
    as the streaming update; a single NaN or inf among them is refused naming the record."""
    Y = np.zeros(8)
    Y[3] = 1e200  # its square overflows: the fast test alone would refuse it
    U = np.ones(8)
    f, g = make(), make()
    with np.errstate(all="ignore"):
        h = f.run(Y, U)
        errs = np.array([g.update(Y[k:k + 1], U[k:k + 1])[1] for k in range(8)])
    assert np.array_equal(h.error, errs, equal_nan=True)
    Y[5] = bad
    before = snapshot(f)
    with pytest.raises(ValueError, match="Y: entries must be finite"):
        f.run(Y, U)
    after = snapshot(f)
    assert before.keys() == after.keys()
    assert all(np.array_equal(before[k], after[k], equal_nan=True) for k in before)
