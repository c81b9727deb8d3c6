"""A controller's decision-tick trace (section VI-A's history of sigma_c, sigma_i, sigma_LMS,
the identified parameters and b_11) in its state file: stored as a few packed arrays, so that a
full trace (``trace_limit`` rows) does not make the file hold more entries than
:data:`equivsys.state.MAX_ENTRIES` -- finding: a controller past 100,000 decision ticks wrote a
file it could not read back -- and every packed array checked against the others."""

from __future__ import annotations

import zipfile

import control
import numpy as np
import pytest

from equivsys import AdaptiveController
from equivsys.state import MAX_ENTRIES, StateFileError, dump, save_state

DT = 0.05
PLANT = control.tf([4.0], [1.0, 0.08, 4.0])  # a lightly damped mode at 2 rad/s


def _loop(ctl, x, k0, n, phi, gam, h):
    """``n`` samples of the closed loop from sample ``k0``: the plant ``x(k+1) = phi x(k) +
    gam u(k)``, ``y = h x`` and a square-wave command; returns the inputs and the plant state."""
    us = []
    for k in range(k0, k0 + n):
        u = ctl.step(h @ x, [1.0 if (k // 200) % 2 else -1.0])
        us.append(u.copy())
        x = phi @ x + gam @ u
    return np.array(us), x


def _plant():
    sys = control.c2d(control.ss(PLANT), DT)
    return np.asarray(sys.A), np.asarray(sys.B), np.asarray(sys.C)


def _controller(limit: int | None = None) -> AdaptiveController:
    sup = {"decision_interval_s": DT}  # a decision tick every sample: the trace fills fast
    if limit is not None:
        sup["trace_limit"] = limit
    return AdaptiveController.for_model(PLANT, DT, y_amp=1.0, supervisor=sup)


def test_full_trace_saves_loads_and_resumes_bit_identically(tmp_path):
    ctl = _controller()
    limit = ctl.trace["t"].maxlen
    assert limit > MAX_ENTRIES // len(ctl.trace)  # one entry a row would be too many
    phi, gam, h = _plant()
    x = np.zeros(phi.shape[0])
    n0 = limit + 200
    _, x = _loop(ctl, x, 0, n0, phi, gam, h)
    assert len(ctl.trace["t"]) == limit  # full
    p = tmp_path / "full.state"
    ctl.save_state(p)
    with zipfile.ZipFile(p) as zf:
        assert len(zf.infolist()) < MAX_ENTRIES // 100  # no longer grows with the trace
    back = AdaptiveController.load_state(p)
    for key, col in ctl.trace.items():
        got = back.trace[key]
        assert got.maxlen == col.maxlen and len(got) == len(col), key
        if key == "theta":
            assert all(np.array_equal(a, b) for a, b in zip(got, col, strict=True))
        else:
            assert np.array_equal(np.array(got, float), np.array(col, float), equal_nan=True)
    u1, _ = _loop(ctl, x, n0, 600, phi, gam, h)
    u2, _ = _loop(back, x, n0, 600, phi, gam, h)
    assert np.array_equal(u1, u2)
    assert np.array_equal(np.array(ctl.trace["t"]), np.array(back.trace["t"]))
    assert all(np.array_equal(a, b) for a, b in
               zip(ctl.trace["theta"], back.trace["theta"], strict=True))


@pytest.fixture(scope="module")
def short():
    """A controller with a short trace and its state dict (with kind and version)."""
    ctl = _controller()
    phi, gam, h = _plant()
    _loop(ctl, np.zeros(phi.shape[0]), 0, 300, phi, gam, h)
    return ctl, dump(ctl)


def _tampered(d, edit):
    tr = {k: np.array(v, copy=True) for k, v in d["trace"].items()}
    edit(tr)
    return {**d, "trace": tr}


@pytest.mark.parametrize("edit, msg", [
    (lambda tr: tr.__setitem__("theta_len", tr["theta_len"] + 1), "theta"),
    (lambda tr: tr.__setitem__("theta", tr["theta"][:-1]), "theta"),
    (lambda tr: tr["theta_len"].__setitem__(0, -1), "theta_len"),
    (lambda tr: tr.__setitem__("theta_len", tr["theta_len"][:-1]), "theta_len"),
    (lambda tr: tr.__setitem__("b11", tr["b11"][1:]), "b11"),
    (lambda tr: tr.__setitem__("t", tr["t"].reshape(-1, 1)), "t"),
    (lambda tr: tr["t"].__setitem__(0, np.nan), "t"),
    (lambda tr: tr["n_alpha"].__setitem__(0, tr["theta_len"][0] + 1), "n_alpha"),
    (lambda tr: tr["n_alpha"].__setitem__(0, -1), "n_alpha"),
    (lambda tr: tr.__setitem__("n_alpha", tr["n_alpha"].astype(float)), "n_alpha"),
])
def test_tampered_packed_trace_is_refused(tmp_path, short, edit, msg):
    ctl, d = short
    p = tmp_path / "edited.state"
    save_state(_tampered(d, edit), p, kind="adaptive-controller")  # digest recomputed
    with pytest.raises(StateFileError, match=msg):
        AdaptiveController.load_state(p)


def test_more_rows_than_the_limit_are_refused(tmp_path, short):
    ctl, d = short
    p = tmp_path / "long.state"
    save_state({**d, "trace_limit": len(ctl.trace["t"]) - 1}, p, kind="adaptive-controller")
    with pytest.raises(StateFileError, match="limit"):
        AdaptiveController.load_state(p)


def test_earlier_layout_is_still_read(tmp_path, short):
    ctl, d = short
    old = {**d, "version": 1, "trace": {k: list(v) for k, v in ctl.trace.items()}}
    p = tmp_path / "v1.state"
    save_state(old, p, kind="adaptive-controller")
    back = AdaptiveController.load_state(p)
    assert np.array_equal(np.array(back.trace["t"]), np.array(ctl.trace["t"]))
    assert all(np.array_equal(a, b) for a, b in
               zip(back.trace["theta"], ctl.trace["theta"], strict=True))
