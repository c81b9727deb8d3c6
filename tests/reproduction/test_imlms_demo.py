"""Section III-D IMLMS demonstration (Figs III-17..III-21; eqs 2.64-2.73, Appendix II).

Mode 1 of the sixth-order modal plant is known exactly, IMLMS (p = 2, n_beta = 4) identifies
mode 2, and mode 3 is unmodelled. The truths are always computed from the plant (exact ZOH,
``true_models``); independent reference figures appear only inside tolerances.

Four checks in place of the thesis's .23 % (each test's name cites section III-D), then the
e_p of the shipped ``imlms-demo.toml`` at 20 s against the thesis's .23 % (see
docs/imlms-demo.md and docs/errata.md, chapter III).
"""

from __future__ import annotations

import copy
import warnings

import numpy as np
import pytest

from equivsys import discretize, theoretical_arma
from equivsys.identify.numerator import InsufficientExcitation
from equivsys.models import combine_denominators, parameter_error
from equivsys.scenarios import load_scenario, run_scenario
from equivsys.scenarios.build import continuous_plant
from equivsys.scenarios.loader import validate
from equivsys.scenarios.runner import true_models
from equivsys.sim.plants import simulate_open_loop
from equivsys.sim.signals import pulsed_wave, sample_times

#: The adaptive numerator of eq 2.40: removes the batch-LS keys of the shipped scenario.
ADAPTIVE = dict(numerator=None, numerator_every=None, numerator_min_samples=None,
                numerator_max_samples=None)


def _variant(duration_s, at_s=None, modes=None, **identifier):
    """imlms-demo with another run length / mode set / [identifier] keys (None drops a key)."""
    data = copy.deepcopy(load_scenario("imlms-demo").data)
    data["sampling"]["duration_s"] = float(duration_s)
    data["evaluation"]["at_s"] = [float(t) for t in (at_s or [duration_s])]
    if modes is not None:
        data["plant"]["modes"] = [data["plant"]["modes"][i - 1] for i in modes]
        data["evaluation"]["truth_modes"] = list(range(1, len(modes) + 1))
    for key, value in identifier.items():
        if value is None:
            data["identifier"].pop(key, None)
        else:
            data["identifier"][key] = value
    return validate(data, "test-imlms-demo")


def _run(scenario):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", InsufficientExcitation)
        return run_scenario(scenario)


def _equation_error_ls(scenario):
    """Least-squares asymptote of equation-error IMLMS over the scenario's whole record.

    Equation-error IMLMS is an LMS on w = (1 - sum alpha_i z^-i) y (eqs 2.69/2.73), so its
    stationary point is the least-squares fit of w(k) on [w(k-1), w(k-2), u(k-1..n_beta)].
    """
    dt = 1.0 / scenario.data["sampling"]["rate_hz"]
    t = sample_times(scenario.data["sampling"]["rate_hz"], scenario.data["sampling"]["duration_s"])
    inp = scenario.data["input"]
    u = pulsed_wave(t, inp["u_amp"], inp["omega"])
    y = simulate_open_loop(continuous_plant(scenario), dt, u)[0][:, 0]
    idf = scenario.data["identifier"]
    af = theoretical_arma(discretize(continuous_plant(scenario, idf["known_modes"]), dt)).alpha
    p, nb = idf["p"], idf["n_beta"]
    w = y.copy()
    for i, a in enumerate(af, start=1):
        w[i:] -= a * y[:-i]
    k = np.arange(af.size + p + nb, t.size)
    Phi = np.column_stack([w[k - f] for f in range(1, p + 1)]
                          + [u[k - i] for i in range(1, nb + 1)])
    theta = np.linalg.lstsq(Phi, w[k], rcond=None)[0]
    return theta[:p], theta[p:]


def test_section_iii_d_check1_exact_recovery_without_mode_3():
    """Check 1: modes 1+2 only, equation error, noise-free.

    From the undamped guess (2, -1) and beta(0) = 0, the incremental alphas and the numerator
    converge to the exact ZOH model of modes 1+2, with the adaptive numerator (eq 2.40) and with
    the batch-LS numerator in the loop.
    """
    common = dict(regressor="equation-error", alpha0=[2.0, -1.0], beta0=None, guard=None)
    adaptive = _run(_variant(3000.0, modes=[1, 2], mu_alpha=100.0, mu_beta=0.1,
                             **ADAPTIVE, **common))
    batch = _run(_variant(1000.0, modes=[1, 2], mu_alpha=100.0, mu_beta=0.0,
                          numerator="batch-ls", numerator_every=10, numerator_min_samples=40,
                          numerator_max_samples=1000, **common))
    truth, inc = true_models(_variant(1.0, modes=[1, 2]))
    # independent reference numbers (ZOH of the section III-D plant), as a reference only
    np.testing.assert_allclose(inc, [1.771388, -0.923116], atol=2e-6)
    np.testing.assert_allclose(truth.beta.ravel(), [0.034994, -0.033795, -0.032321, 0.033209],
                               atol=2e-6)
    known = theoretical_arma(discretize(continuous_plant(batch.scenario, [1]), 0.1)).alpha
    for res in (adaptive, batch):
        assert res.metrics["updates"] == res.metrics["samples"]
        assert parameter_error(res.history.alpha[-1], inc) < 1e-6
        assert parameter_error(res.history.beta[-1], truth.beta) < 1e-6
        np.testing.assert_allclose(combine_denominators(known, res.history.alpha[-1]),
                                   truth.alpha, rtol=1e-8)


def test_section_iii_d_check2_equation_error_bias_from_mode_3():
    """Check 2: with mode 3 present the equation-error form is biased.

    The least-squares asymptote (n_beta = 4) of the incremental alphas is 5.31 % off mode 2 over
    2000 s (an independent reference gives 5.34 %, a shorter record gives 5.35 % at 200 s); a 2000 s
    equation-error IMLMS run with the batch-LS numerator (mu_alpha = 10) settles next to it.
    """
    long = _variant(2000.0, regressor="equation-error", alpha0=[2.0, -1.0], mu_alpha=10.0,
                    mu_beta=0.0, numerator="batch-ls", numerator_every=200,
                    numerator_min_samples=400, numerator_max_samples=20000)
    _, inc = true_models(long)
    a_ls, _ = _equation_error_ls(long)
    ep_ls = parameter_error(a_ls, inc)
    assert 5.0 < ep_ls < 5.7
    assert ep_ls == pytest.approx(5.34, abs=0.15)  # independent reference
    assert a_ls[0] < inc[0] and a_ls[1] > inc[1]  # pulled toward a faster, better-damped mode
    res = _run(long)
    a_end = res.history.alpha[-1]
    assert abs(parameter_error(a_end, inc) - ep_ls) < 0.4
    np.testing.assert_allclose(a_end, a_ls, atol=5e-3)


def test_section_iii_d_check3_listing_output_error_never_starts():
    """Check 3 (Appendix II listing): beta(0) = 0, output-error, guard="listing".

    The predictions stay exactly zero, so the oldest stored (predicted) output is always zero and
    the listing's guard blocks every update: 0 updates in 200 steps, parameters unchanged.
    A non-listing guard ("count") does start (numerator-only adaptation from a stable guess, with
    a small step because the output-error numerator diverges for larger ones).
    """
    a0 = [2.0, -1.0]
    res = _run(_variant(20.0, regressor="output-error", guard="listing", alpha0=a0, beta0=None,
                        mu_alpha=1.0, mu_beta=0.005, **ADAPTIVE))
    assert res.metrics["samples"] == 200
    assert res.metrics["updates"] == 0
    np.testing.assert_array_equal(res.history.alpha, np.tile(a0, (200, 1)))
    np.testing.assert_array_equal(res.history.beta, 0.0)
    np.testing.assert_array_equal(res.history.y_pred, 0.0)
    count = _run(_variant(20.0, regressor="output-error", guard="count", alpha0=[1.8, -0.9],
                          beta0=None, mu_alpha=0.0, mu_beta=1e-4, **ADAPTIVE))
    assert count.metrics["updates"] > 0
    assert np.any(count.history.beta[-1] != 0.0)


def test_section_iii_d_check4_output_error_stable_near_truth():
    """Check 4: output error started at the truth, mu_beta = 0.

    With beta fixed at its true value (mu_beta = 0) and mu_alpha = .01 the predicted form stays
    bounded and almost unbiased: the alpha_f drift is .0146 % after 20 s and .168 % after 200 s
    (independent reference: about .014 % and .17 %).
    """
    probe = _variant(1.0)
    truth, inc = true_models(probe)
    res = _run(_variant(200.0, at_s=[20.0, 200.0], regressor="output-error", guard=None,
                        alpha0=inc.tolist(), beta0=truth.beta.tolist(), mu_alpha=0.01,
                        mu_beta=0.0, **ADAPTIVE))
    a = res.history.alpha
    assert np.all(np.isfinite(a))
    np.testing.assert_array_equal(res.history.beta, np.broadcast_to(truth.beta, res.history.beta
                                                                    .shape))
    ep20, ep200 = res.metrics["ep_alpha_inc_20s"], res.metrics["ep_alpha_inc_200s"]
    assert ep20 == pytest.approx(0.014, abs=0.005)  # independent reference .014 %
    assert ep200 == pytest.approx(0.17, abs=0.05)  # independent reference .17 %
    eps = np.array([parameter_error(x, inc) for x in a[::50]])
    assert eps.max() < 0.3  # bounded: never more than .3 % over 200 s
    assert np.all(np.abs(np.roots(np.r_[1.0, -a[-1]])) < 1.0)


def test_section_iii_d_shipped_configuration_e_p_at_20s():
    """The shipped imlms-demo.toml (IMLMS + batch-LS numerator, guess (2, -1)) at 20 s.

    e_p of (alpha_f1, alpha_f2) is .80 % at 20 s, below the 1 % acceptance line (thesis: .23 %),
    with no truth in the configuration. It is not a converged value: the estimate still swings
    between about .5 and 1.7 % over 15..20 s and drifts toward the 5.3 % equation-error bias later
    (3.5 % at 60 s), and neighbouring step sizes give .4 to 3 % at 20 s (docs/imlms-demo.md).
    The second assertion pins that swing.
    """
    res = _run(load_scenario("imlms-demo"))
    ep20 = res.metrics["ep_alpha_inc_20s"]
    assert ep20 < 1.0
    inc = res.truth_increment
    late = [parameter_error(a, inc) for a in res.history.alpha[149:]]
    assert max(late) < 1.9  # 1.70 % measured
    assert res.metrics["ep_alpha_inc_5s"] > ep20  # it did converge from the 15.4 % start
