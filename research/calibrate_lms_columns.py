"""Table 6.1, the two plain-LMS columns: why the LMS does not converge in 50 units,
and the search over the admissible identifier settings (docs/chapter6.md, "The plain-LMS columns").

Until the model change at t = 50 the loop runs the fixed exact rigid-body compensator, so the
data the identifier sees over 0-50 (samples 0..1000) do not depend on the identifier. The
script records them once and then

1. measures the conditioning of the LMS regressor ``x = [y(k-1..k-n), u(k-1..k-n)]``
   (eigenvalues of ``R = E[x x']``, their spread, and ``2 mu lambda_i``: the per-sample
   convergence rate of each eigen-direction for the given step sizes) and how much of the
   equation-error least-squares solution ``theta_LS`` (the point the LMS converges to; for
   order 6 it is the true ARMA model of the discretized plant) lies in directions the LMS
   cannot learn in 1000 samples; the same y-lag spread for the record decimated to T = .25
   and .5 shows that the fast sampling (omega T = .05 and .126) is the cause;
2. runs the scenario with the LMS frozen at ``theta_LS`` (``mu = 0``, ``alpha0/beta0 =
   theta_LS``: a diagnostic only, not an admissible setting), i.e. the loop a fully
   converged LMS would give;
3. grid: scalar ``mu_alpha`` x scalar ``mu_beta`` x regressor (equation/output error) x
   numerator (LMS / batch LS over the last 1000 samples); every fit is screened offline
   (the controller's realize path: realize, real modal coordinates, design with the Table
   6.1 weights, closed-loop roots with the true plant), stable loops are rerun through the
   scenario for sigma_c over 50-100;
4. the same with random per-lag step vectors (seeded), equation error;
5. the settings kept in the scenario files, run through the scenario;
6. their robustness to step-size perturbations;
7. (``--prior``) the LMS started at the IMLMS's prior knowledge instead of zero: the exact
   rigid body times the prior flexible denominators (.9 and 2.3 rad/unit, alpha_2 = -1), with
   the rigid model's numerator (``prior_numerator``), every coefficient adapting.

Usage::

    .venv/bin/python research/calibrate_lms_columns.py [--random N4 N6] [--seed S]
    .venv/bin/python research/calibrate_lms_columns.py --prior     # item 7 only (seconds)

(about 8 minutes on one core with the defaults; ``--random 0 0`` skips step 4).
Not run by the tests.
"""

from __future__ import annotations

import argparse
import copy
import itertools
import warnings

import numpy as np
from _before_stage_f import before_stage_f

from equivsys.design import design_compensator
from equivsys.identify import LMS, NumeratorWindow
from equivsys.models import ArmaModel, discretize, theoretical_arma
from equivsys.realize import realize
from equivsys.realize.modal import modal_coordinates
from equivsys.scenarios import load_scenario, run_scenario
from equivsys.scenarios.build import build_simulation, continuous_plant
from equivsys.scenarios.closed_loop import closed_loop_poles
from equivsys.scenarios.loader import validate

DT = 0.05
N_ID = 1001  # samples 0..1000 are processed before the decision at t = 50
MU_ALPHA = np.geomspace(1e-3, 2.0, 23)
MU_BETA = np.geomspace(1e-4, 0.3, 19)


def record(k: int = 3):
    """Y, U over 0-50 (the fixed rigid-body loop; identical for every identifier setting)."""
    sim = build_simulation(load_scenario(f"spacecraft-lms-{k}"), 1)
    sim.run(until=N_ID)
    return sim.record.y[:N_ID, 0].copy(), sim.record.u[:N_ID, 0].copy()


def regressors(Y, U, n):
    X = np.array([np.r_[Y[k - n:k][::-1], U[k - n:k][::-1]] for k in range(n, Y.size)])
    return X, Y[n:]


def ls_asymptote(Y, U, n) -> np.ndarray:
    X, y = regressors(Y, U, n)
    return np.linalg.lstsq(X, y, rcond=None)[0]


def conditioning(Y, U, n, mu_alpha, mu_beta) -> dict:
    """Eigen-structure of the step-scaled regressor covariance and the learnable share."""
    X, _ = regressors(Y, U, n)
    R = X.T @ X / len(X)
    M = np.r_[np.broadcast_to(mu_alpha, (n,)), np.broadcast_to(mu_beta, (n,))]
    Rs = np.sqrt(M)[:, None] * R * np.sqrt(M)[None, :]
    lam, V = np.linalg.eigh(Rs)
    rate = 2.0 * lam  # per-sample contraction of each eigen-direction (theta <- theta + 2 mu e x)
    th = ls_asymptote(Y, U, n)
    c = V.T @ (th / np.sqrt(M))  # theta_LS in the scaled eigen-coordinates
    left = np.abs(1.0 - rate) ** (N_ID - n)  # share of each component still missing at t = 50
    resid = np.sqrt(M) * (V @ (left * c))
    ev = np.linalg.eigvalsh(R)
    yev = np.linalg.eigvalsh(R[:n, :n])
    return {"spread": ev.max() / ev.min(), "y_spread": yev.max() / yev.min(),
            "rates": rate, "learned": int(np.sum(rate * (N_ID - n) > 1.0)),
            "predicted_error": float(np.linalg.norm(resid) / np.linalg.norm(th))}


def y_spread(Y, n, every):
    Ys = Y[::every]
    X = np.array([Ys[k - n:k][::-1] for k in range(n, Ys.size)])
    ev = np.linalg.eigvalsh(X.T @ X / len(X))
    return ev.max() / ev.min()


def lms_fit(Y, U, n, mu_alpha, mu_beta, regressor="equation-error", batch=False):
    """The identifier of the scenario, run offline on the 0-50 record; None if it diverged."""
    f = LMS(n, 1, 1, 0.005, mu_alpha=mu_alpha, mu_beta=mu_beta, regressor=regressor, dt=DT)
    with np.errstate(all="ignore"):
        f.run(Y, U)
    a, b = f.alpha.copy(), f.beta.copy()
    if not (np.all(np.isfinite(a)) and np.all(np.isfinite(b))):
        return None
    if batch:  # [adaptive] numerator = "batch-ls": window of the controller (400..1000)
        w = NumeratorWindow(1, 1, history=6, min_samples=400, max_samples=1000)
        for k in range(Y.size):
            w.append([Y[k]], [U[k]])
        b = w.estimate(a, n)
    return ArmaModel(a, b, dt=DT)


def screen(model: ArmaModel, plant) -> float:
    """Largest |z| of the true loop with the compensator the realize path would design."""
    try:
        with warnings.catch_warnings(), np.errstate(all="ignore"):
            warnings.simplefilter("ignore")
            res = realize(model)
            A, B, H, _ = modal_coordinates(res.A, res.B, res.H)
            comp = design_compensator(A, B, H, 1000.0, 100.0)
    except (ValueError, np.linalg.LinAlgError, ArithmeticError):
        return float("inf")
    if (np.max(np.abs(np.linalg.eigvals(comp.Phi - comp.Gamma @ comp.C))) >= 1.0
            or np.max(np.abs(comp.estimator_poles())) >= 1.0):
        return float("inf")  # the controller rejects it (not stable on its own model)
    return float(np.max(np.abs(closed_loop_poles(plant.A, plant.B, plant.H, comp))))


def negative_real(model: ArmaModel) -> bool:
    p = model.poles()
    return bool(np.any((np.abs(p.imag) < 1e-12) & (p.real < 0)))


def scenario_run(k: int, identifier=None, adaptive=None) -> dict:
    """Run spacecraft-lms-k with [identifier]/[adaptive] keys replaced (None removes one)."""
    data = before_stage_f(f"spacecraft-lms-{k}",
                          copy.deepcopy(load_scenario(f"spacecraft-lms-{k}").data))
    for table, over in (("identifier", identifier), ("adaptive", adaptive)):
        for key, value in (over or {}).items():
            if value is None:
                data[table].pop(key, None)
            else:
                data[table][key] = value
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        r = run_scenario(validate(data, f"calibrate-lms-{k}"))
    ups = [e for e in r.events if e["kind"] == "update-model"]
    rej = [e["rule"] for e in r.events if e["kind"] == "rejected"]
    roots = [complex(np.log(complex(*p)) / DT) for p in ups[0]["identified_poles"]] if ups else []
    return {"sigma_c": r.metrics["sigma_c_50_100s"],
            "max_abs_z": r.metrics["closed_loop_max_abs_z"],
            "stable": r.metrics["closed_loop_stable"], "roots": roots, "rejected": rej}


def fmt_roots(roots) -> str:
    return ", ".join(f"{r.real:.3g}{r.imag:+.3g}j" for r in roots if r.imag >= 0) or "-"


def fmt_mu(mu) -> str:
    mu = np.atleast_1d(mu)
    return f"{mu[0]:.4g}" if np.all(mu == mu[0]) else "[" + ", ".join(f"{v:.3g}" for v in mu) + "]"


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--random", type=int, nargs=2, default=(4000, 3000),
                    help="per-lag random draws for order 4 and order 6 (0 0 skips them)")
    ap.add_argument("--seed", type=int, default=11, help="seed of order 4 (order 6: seed + 1)")
    ap.add_argument("--prior", action="store_true",
                    help="only item 7: the LMS started at the IMLMS's prior knowledge")
    args = ap.parse_args()
    if args.prior:
        prior_start()
        return
    Y, U = record()
    plant = discretize(continuous_plant(load_scenario("spacecraft-lms-3")), DT)
    truth = theoretical_arma(plant)
    th6 = ls_asymptote(Y, U, 6)
    th_true = np.r_[truth.alpha, truth.beta.ravel()]
    print("## 1. Conditioning of the LMS regressor over 0-50 (1001 samples)\n")
    print(f"order-6 LS fit vs the true ARMA model: relative error "
          f"{np.linalg.norm(th6 - th_true) / np.linalg.norm(th_true):.2g}\n")
    print("| n | spread of R | y-lag spread T=.05 | T=.25 | T=.5 | mu_alpha, mu_beta | "
          "2 mu lambda (slowest ... fastest) | directions learned in 1000 samples | "
          "predicted error of theta at t = 50 | LMS error at t = 50 |")
    print("|---|---|---|---|---|---|---|---|---|---|")
    for n, (ma, mb) in itertools.product((4, 6), ((0.1, 0.001), (1.0, 0.1))):
        c = conditioning(Y, U, n, ma, mb)
        th = ls_asymptote(Y, U, n)
        fit = lms_fit(Y, U, n, ma, mb)
        err = (np.linalg.norm(np.r_[fit.alpha, np.ravel(fit.beta)] - th) / np.linalg.norm(th)
               if fit is not None else float("inf"))
        print(f"| {n} | {c['spread']:.2g} | {c['y_spread']:.2g} | {y_spread(Y, n, 5):.2g} | "
              f"{y_spread(Y, n, 10):.2g} | {ma:g}, {mb:g} | {c['rates'].min():.1g} ... "
              f"{c['rates'].max():.2g} | {c['learned']} of {2 * n} | "
              f"{c['predicted_error']:.3f} | {err:.3f} |")
    print("\n## 2. The loop a fully converged LMS would give (LMS frozen at theta_LS; "
          "diagnostic)\n")
    print("| n | sigma_c 50-100 | max abs z | model roots (s) | note |")
    print("|---|---|---|---|---|")
    for n in (4, 6):
        th = ls_asymptote(Y, U, n)
        r = scenario_run(n // 2, {"mu_alpha": 0.0, "mu_beta": 0.0, "alpha0": th[:n].tolist(),
                                  "beta0": th[n:].reshape(n, 1, 1).tolist()},
                         {"numerator": "adaptive"})
        note = ("rejected, rigid-body compensator kept: " + r["rejected"][0][:90]
                if r["rejected"] else "")
        z = ArmaModel(th[:n], th[n:].reshape(n, 1, 1)).poles().astype(complex)
        print(f"| {n} | {r['sigma_c']:.3f} | {r['max_abs_z']:.5f} | "
              f"{fmt_roots(np.log(z) / DT)} | {note} |")
    for n in (4, 6):
        print(f"\n## 3. Scalar grid, order {n}: mu_alpha {MU_ALPHA[0]:g}..{MU_ALPHA[-1]:g} "
              f"({MU_ALPHA.size}), mu_beta {MU_BETA[0]:g}..{MU_BETA[-1]:g} ({MU_BETA.size}), "
              "equation/output error, LMS/batch-LS numerator\n")
        rows, total, diverged = [], 0, 0
        for ma, mb, reg, batch in itertools.product(MU_ALPHA, MU_BETA,
                                                    ("equation-error", "output-error"),
                                                    (False, True)):
            total += 1
            fit = lms_fit(Y, U, n, ma, mb, reg, batch)
            if fit is None:
                diverged += 1
                continue
            if screen(fit, plant) < 1.0:
                rows.append((ma, mb, reg, batch, negative_real(fit)))
        print(f"{total} settings, {diverged} diverged, {len(rows)} stable loops\n")
        report(n, [(float(ma), float(mb), reg, batch, neg) for ma, mb, reg, batch, neg in rows])
        draws = args.random[0] if n == 4 else args.random[1]
        if draws:
            rng = np.random.default_rng(args.seed + (n == 6))
            rows = []
            for _ in range(draws):
                ma = 10 ** rng.uniform(-3, 0.4, n)
                mb = 10 ** rng.uniform(-4, -0.5, n)
                batch = bool(rng.random() < 0.5)
                fit = lms_fit(Y, U, n, ma, mb, "equation-error", batch)
                if fit is not None and screen(fit, plant) < 1.0:
                    rows.append((ma.tolist(), mb.tolist(), "equation-error", batch,
                                 negative_real(fit)))
            print(f"\n## 4. Per-lag random step vectors, order {n} ({draws} draws, "
                  f"seed {args.seed + (n == 6)}): {len(rows)} stable loops\n")
            report(n, rows)
    print("\n## 5. The settings kept in the scenario files\n")
    print("| scenario | sigma_c 50-100 | loop stable | max abs z | identified roots (s) |")
    print("|---|---|---|---|---|")
    for k in (2, 3):
        r = scenario_run(k)
        print(f"| spacecraft-lms-{k} | {r['sigma_c']:.3f} | {r['stable']} | "
              f"{r['max_abs_z']:.5f} | {fmt_roots(r['roots'])} |")
    print("\n## 6. Robustness of the kept settings (offline screen: stable loop or not)\n")
    print("| scenario | all step sizes x .9 / .95 / .98 / 1.02 / 1.05 / 1.1 | "
          "40 draws of independent 5 % per-lag factors (seed 5) |")
    print("|---|---|---|")
    rng = np.random.default_rng(5)
    for k in (2, 3):
        idf = load_scenario(f"spacecraft-lms-{k}").data
        batch = idf.get("adaptive", {}).get("numerator") == "batch-ls"
        n = idf["identifier"]["n"]
        ma = np.broadcast_to(np.asarray(idf["identifier"]["mu_alpha"], float), (n,))
        mb = np.broadcast_to(np.asarray(idf["identifier"]["mu_beta"], float), (n,))
        common = []
        for f in (0.9, 0.95, 0.98, 1.02, 1.05, 1.1):
            fit = lms_fit(Y, U, n, ma * f, mb * f, batch=batch)
            common.append("yes" if fit is not None and screen(fit, plant) < 1.0 else "no")
        ok = 0
        for _ in range(40):
            fa, fb = np.exp(rng.normal(0, 0.05, n)), np.exp(rng.normal(0, 0.05, n))
            fit = lms_fit(Y, U, n, ma * fa, mb * fb, batch=batch)
            ok += fit is not None and screen(fit, plant) < 1.0
        print(f"| spacecraft-lms-{k} | {' / '.join(common)} | {ok} of 40 stable |")


PRIOR_MU_ALPHA = (1e-6, 1e-5, 1e-4, 1e-3, 1e-2, 1e-1)
PRIOR_MU_BETA = (1e-4, 1e-3, 1e-2)


def prior_start():
    """Item 7: plain LMS from the IMLMS's prior (rigid body exact, flexible modes at the priors)."""
    from equivsys.models import combine_denominators
    from equivsys.scenarios.build import initial_model
    from equivsys.supervise.assembly import known_numerator, prior_numerator

    rigid = initial_model(load_scenario("spacecraft-lms-2"))  # the exact rigid-body model
    mode = {0.9: [2 * np.cos(0.9 * DT), -1.0], 2.3: [2 * np.cos(2.3 * DT), -1.0]}
    print("## 7. The LMS started at the IMLMS's prior knowledge (rigid body exact, flexible "
          "priors .9 / 2.3 rad/unit, numerator of the rigid model)\n")
    print("| scenario | mu_alpha | mu_beta | sigma_c 50-100 | loop stable | model roots (s) | "
          "rejected |")
    print("|---|---|---|---|---|---|---|")
    best = {}
    for k, freqs in ((2, (0.9,)), (3, (0.9, 2.3))):
        inc = np.asarray(mode[freqs[0]])
        for w in freqs[1:]:
            inc = combine_denominators(inc, mode[w])
        a0 = combine_denominators(rigid.alpha(), inc)
        b0 = prior_numerator(known_numerator(rigid), inc)
        for ma, mb in itertools.product(PRIOR_MU_ALPHA, PRIOR_MU_BETA):
            r = scenario_run(k, {"alpha0": a0.tolist(), "beta0": b0.tolist(), "mu_alpha": ma,
                                 "mu_beta": mb}, {"numerator": None})
            ok = r["stable"] and not r["rejected"]
            if ok and r["sigma_c"] < best.get(k, (np.inf,))[0]:
                best[k] = (r["sigma_c"], ma, mb)
            print(f"| spacecraft-lms-{k} | {ma:g} | {mb:g} | {r['sigma_c']:.3f} | {r['stable']} | "
                  f"{fmt_roots(r['roots'])} | {r['rejected'][0][:50] if r['rejected'] else ''} |")
    for k in (2, 3):
        b = best.get(k)
        print(f"\nbest stable designed loop, order {2 * k}: " +
              (f"sigma_c {b[0]:.3f} (mu_alpha {b[1]:g}, mu_beta {b[2]:g})" if b else "none"))


def report(n, rows, top=6):
    """Rerun the stable settings through the scenario; print the best by sigma_c."""
    out = []
    for ma, mb, reg, batch, neg in rows:
        r = scenario_run(n // 2, {"mu_alpha": ma, "mu_beta": mb, "regressor": reg},
                         {"numerator": "batch-ls" if batch else "adaptive"})
        out.append((r["sigma_c"], ma, mb, reg, batch, neg, r))
    out.sort(key=lambda o: o[0])
    print("| sigma_c 50-100 | max abs z | mu_alpha | mu_beta | regressor | numerator | "
          "negative real z root | model roots (s) |")
    print("|---|---|---|---|---|---|---|---|")
    for s, ma, mb, reg, batch, neg, r in out[:top]:
        print(f"| {s:.3f} | {r['max_abs_z']:.5f} | {fmt_mu(ma)} | {fmt_mu(mb)} | {reg} | "
              f"{'batch-ls' if batch else 'adaptive'} | {neg} | {fmt_roots(r['roots'])} |")


if __name__ == "__main__":
    main()
