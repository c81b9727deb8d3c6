"""Chapter III trends under the evaluation conventions the thesis's figures leave open
(docs/studies.md, "Conventions tried").

For the five trends the studies do not show -- the amplitude double minimum (fig III-6), the
damping minimum near zeta = .5 (fig III-11), 15 deg of phase near 30 rad/s at 25 Hz (fig
III-12), the 15 deg frequency ratio 1/10-1/4 (fig III-14) and the unmodelled mode's error
falling as omega_2 grows past 2 (fig III-16; shown with the LMS started at mode 1) -- this
script evaluates the study cases (:func:`equivsys.studies.cases.evaluate_case`, the same
pure functions ``equivsys study`` runs) under every convention the figures could imply and
prints, per convention, the feature the thesis shows:

* the hold on the predictor output (``hold``: sums of the samples, or the held prediction
  integrated exactly), the transient before the evaluated period (20 s / 200 s), the step size;
* the length of the run (the read-out time), the error norm (e_p of the denominator, of the
  numerator, of all coefficients), the regressor (equation / output error) and the scaling;
* the initial guess (truth -/+ 5 %, -/+ 20 %, zero numerator).

Usage::

    .venv/bin/python research/explore_chapter3_conventions.py [--only NAME]

(NAME one of amplitude, damping, phase, margin, unmodelled, adaptation; about 2 minutes on one
core for all). Not run by the tests.

``adaptation`` is the diagnosis behind the second-order rows: the LMS trajectory of a few cases
(e_p at the start and later), the eigenvalues of the regressor covariance with their LMS time
constants ``1 / (2 mu lambda)``, the step size one slow time constant in the run would need
against the stability bound ``1 / lambda_max`` (eq 2.24), and the least-squares asymptote
(the Wiener solution ``R^-1 p`` of eqs 2.18-2.23 over the record) the filter would converge to.
"""

from __future__ import annotations

import argparse
import itertools
import math

import numpy as np

from equivsys.models import discretize, parameter_error, theoretical_arma
from equivsys.sim.plants import simulate_open_loop
from equivsys.sim.signals import pulsed_wave, sample_times
from equivsys.studies.builtin import FIRST_ORDER, MODAL, PHASE, VARIANTS, _wells
from equivsys.studies.cases import _lms, evaluate_case
from equivsys.systems import modal_plant


def _variant(v: dict) -> dict:
    return {k: v[k] for k in ("regressor", "y_scale", "u_scale")}


def amplitude():
    """Fig III-6: two wells of e_p (>= .1 % deep) in u_amp, and alpha / beta best apart."""
    amps = [0.25 * k for k in range(1, 25)]
    print("## Fig III-6 amplitude: wells of e_p (>= .1 % deep) and where alpha / beta are "
          "best\n")
    print("| variant | mu | run length (s) | initial guess alpha, beta | wells of e_p | "
          "alpha best at | beta best at | e_p there (alpha / beta, %) |")
    print("|---|---|---|---|---|---|---|---|")
    for v, mu, (dur, exc), (a0, b0) in itertools.product(
            VARIANTS, (0.005, 0.001, 0.02), ((50.0, 40.0), (20.0, 16.0)),
            ((0.9, 0.4), (0.0, 0.0))):
        rows = [evaluate_case(dict(FIRST_ORDER, **_variant(v), u_amp=a, mu=mu, duration_s=dur,
                                   excite_s=exc, alpha0=a0, beta0=b0, seed=0)) for a in amps]
        ep = list(zip(amps, (r["ep"] for r in rows), strict=True))
        conv = [(a, r) for a, r in zip(amps, rows, strict=True) if not r["diverged"]]
        if not conv:
            continue
        aa = min(conv, key=lambda p: p[1]["ep_alpha"])
        bb = min(conv, key=lambda p: p[1]["ep_beta"])
        print(f"| {v['label']} | {mu:g} | {dur:g} | {a0:g}, {b0:g} | "
              f"{[f'{w:g}' for w in _wells(ep)]} | {aa[0]:g} | {bb[0]:g} | "
              f"{aa[1]['ep_alpha']:.2g} / {bb[1]['ep_beta']:.2g} |")
    print()


def damping():
    """Fig III-11: where the denominator error is lowest over zeta."""
    zetas = [0.0, 0.1, 0.2, 0.3, 0.4, 0.5, 0.6, 0.7, 0.8, 1.0, 1.3, 1.6, 2.0]
    print("## Fig III-11 damping: zeta of the lowest denominator e_p (thesis: .5)\n")
    print("| regressor / scaling | mu | run (s) | initial error | lowest ep_den at zeta | "
          "ep_den at 0 / .5 / 2 (%) | numerator below denominator from zeta |")
    print("|---|---|---|---|---|---|---|")
    for v, mu, dur, e0 in itertools.product(VARIANTS, (0.005, 0.05, 0.2), (200.0, 50.0),
                                            (0.05, 0.2)):
        rows = [evaluate_case(dict(MODAL, **_variant(v), zeta1=z, mu=mu, duration_s=dur,
                                   init_error=e0, seed=0)) for z in zetas]
        den = [(z, r["ep_den"]) for z, r in zip(zetas, rows, strict=True)
               if not r["diverged"]]
        if not den:
            continue
        best = min(den, key=lambda p: p[1])
        below = [z for z, r in zip(zetas, rows, strict=True)
                 if not r["diverged"] and r["ep_num"] < r["ep_den"]]
        d = dict(den)
        print(f"| {v['label']} | {mu:g} | {dur:g} | {e0:g} | {best[0]:g} | "
              f"{d.get(0.0, math.nan):.3g} / {d.get(0.5, math.nan):.3g} / "
              f"{d.get(2.0, math.nan):.3g} | {below[0] if below else '-'} |")
    print()
    print("Raw data near the stability bound (start truth -/+ 5 %):\n")
    for mu in (0.5, 1.0, 2.0, 3.0):
        rows = [evaluate_case(dict(MODAL, zeta1=z, mu=mu, seed=0)) for z in zetas]
        print(f"* mu {mu:g}: ep_den " + ", ".join(
            f"{z:g}: {'div' if r['diverged'] else format(r['ep_den'], '.3g')}"
            for z, r in zip(zetas, rows, strict=True)))
    print("\nStart held at the nominal (zeta = .5) model -/+ e0 for every zeta, mu .005, 200 s:\n")
    nominal = _modal_data(0.5, 0.0, 0.0)[3]
    for e0 in (0.05, 0.02, 0.0):
        a0, b0 = nominal.alpha * (1 - e0), nominal.beta * (1 + e0)
        out = []
        for z in zetas[1:]:
            _, u, y, tr = _modal_data(z, 0.0, 0.0)
            h = _lms(MODAL, 2, y, u[:, None], a0, b0)
            out.append(f"{z:g}: {parameter_error(h.alpha[-1], tr.alpha):.3g} "
                       f"(start {parameter_error(a0, tr.alpha):.3g}, numerator "
                       f"{parameter_error(h.beta[-1].ravel(), tr.beta.ravel()):.3g})")
        print(f"* -/+ {e0:g}: ep_den " + ", ".join(out))
    print()


def _cross15(fs: float, mu: float, hold: str, trans: float, omegas) -> float:
    for w in omegas:
        r = evaluate_case(dict(PHASE, rate_hz=fs, omega=w, mu=mu, hold=hold,
                               transient_s=trans, seed=0))
        if r["diverged"] or not abs(r["phase_deg"]) <= 15.0:
            return w
    return math.inf


def phase():
    """Fig III-12: the first frequency with |phase| > 15 deg at 25 Hz (thesis: ~30 rad/s)."""
    omegas = list(np.round(np.geomspace(0.5, 150.0, 60), 3))
    print("## Fig III-12 phase at 25 Hz: first omega with |phase| > 15 deg (thesis ~30 rad/s)\n")
    print("| mu | hold | transient (s) | first omega beyond 15 deg (rad/s) |")
    print("|---|---|---|---|")
    for mu, hold, trans in itertools.product((0.005, 0.02, 0.05, 0.1, 0.2),
                                             ("sampled", "zoh"), (20.0, 200.0)):
        print(f"| {mu:g} | {hold} | {trans:g} | {_cross15(25.0, mu, hold, trans, omegas):.3g} |")
    print()


def margin():
    """Fig III-14: omega_15 / (2 pi f_s) for several f_s (thesis: 1/10 to 1/4)."""
    print("## Fig III-14 phase margin: omega_15 / (2 pi f_s) (thesis 1/10 to 1/4)\n")
    print("| mu | hold | transient (s) | 10 Hz | 25 Hz | 100 Hz | all in band |")
    print("|---|---|---|---|---|---|---|")
    for mu, hold, trans in itertools.product((0.005, 0.05, 0.2), ("sampled", "zoh"),
                                             (20.0, 200.0)):
        ratios = []
        for fs in (10.0, 25.0, 100.0):
            omegas = list(2 * math.pi * fs * np.geomspace(0.005, 0.5, 50))
            ratios.append(_cross15(fs, mu, hold, trans, omegas) / (2 * math.pi * fs))
        ok = all(0.1 <= r <= 0.25 for r in ratios)
        print(f"| {mu:g} | {hold} | {trans:g} | " + " | ".join(f"{r:.3f}" for r in ratios)
              + f" | {'yes' if ok else 'no'} |")
    print()


def unmodelled():
    """Fig III-16: does the error fall as omega_2 grows past 2 (thesis: to 0-4 %)?"""
    w2s = [1.25, 1.5, 2.0, 2.5, 3.0, 4.0, 6.0, 10.0]
    print("## Fig III-16 unmodelled mode: e_p vs omega_2 (thesis: falls past 2, 0-4 %)\n")
    print("| h' | regressor / scaling | mu | run (s) | initial error | norm | e_p at omega_2 "
          "1.25 / 2 / 4 / 10 (%) | falls past 2 |")
    print("|---|---|---|---|---|---|---|---|")
    for hb, v, mu, dur, e0 in itertools.product((1.0, 2.0, 5.0), VARIANTS[:3:2], (0.008, 0.05),
                                                (200.0, 1000.0), (0.0, 0.05, 0.2)):
        rows = [evaluate_case(dict(MODAL, **_variant(v), hb2=hb, omega2=w, mu=mu,
                                   duration_s=dur, init_error=e0, seed=0)) for w in w2s]
        for norm in ("ep", "ep_den"):
            e = dict((w, r[norm] if not r["diverged"] else math.inf)
                     for w, r in zip(w2s, rows, strict=True))
            past = [e[w] for w in w2s if w >= 2.0]
            falls = all(b <= a for a, b in zip(past, past[1:], strict=False)) and \
                past[0] - past[-1] > 1.0
            print(f"| {hb:g} | {v['label']} | {mu:g} | {dur:g} | {e0:g} | {norm} | "
                  f"{e[1.25]:.3g} / {e[2.0]:.3g} / {e[4.0]:.3g} / {e[10.0]:.3g} | "
                  f"{'yes' if falls else 'no'} |")
    print()


def _modal_data(zeta: float, hb2: float, omega2: float, dur: float = 200.0):
    fs = MODAL["rate_hz"]
    m1 = {"omega": 1.0, "zeta": zeta, "b": 1.0, "h": 1.0}
    modes = [m1] + ([{"omega": omega2, "zeta": 0.5, "b": hb2, "h": hb2}] if hb2 else [])
    t = sample_times(fs, dur)
    u = pulsed_wave(t, MODAL["u_amp"], MODAL["omega_in"])
    y = simulate_open_loop(modal_plant(modes), 1.0 / fs, u)[0]
    return t, u, y, theoretical_arma(discretize(modal_plant([m1]), 1.0 / fs))


def adaptation():
    """Figs III-11 / III-16: does the second-order LMS adapt, and in which directions?"""
    fs, n_run = MODAL["rate_hz"], int(MODAL["duration_s"] * MODAL["rate_hz"])
    print("## Second-order LMS (figs III-11, III-16): adaptation diagnosis, start truth -/+ 5 %\n")
    print("| case | mu | ep_den at 0 / 10 / 50 / 200 s (%) | ep_num at 0 / 200 s (%) | "
          "regressor eigenvalues | time constants (s) | mu for one slow time constant in "
          "200 s / bound 1/lambda_max | LS asymptote ep_den / ep_num (%) |")
    print("|---|---|---|---|---|---|---|---|")
    for zeta, hb, w2, mu in ((0.1, 0, 0, 0.005), (0.5, 0, 0, 0.005), (2.0, 0, 0, 0.005),
                             (0.5, 1.0, 2.0, 0.008), (0.5, 1.0, 5.0, 0.008),
                             (0.5, 1.0, 10.0, 0.008), (0.5, 5.0, 5.0, 0.008)):
        t, u, y, tr = _modal_data(zeta, hb, w2)
        h = _lms(dict(MODAL, mu=mu), 2, y, u[:, None], tr.alpha * 0.95, tr.beta * 1.05)
        ks = [int(s * fs) for s in (0.0, 10.0, 50.0)] + [len(t) - 1]
        den = [parameter_error(h.alpha[k], tr.alpha) for k in ks]
        num = [parameter_error(h.beta[k].ravel(), tr.beta.ravel()) for k in (0, len(t) - 1)]
        yy = y[:, 0]
        phi = np.stack([yy[1:-1], yy[:-2], u[1:-1], u[:-2]], axis=1)
        lam = np.linalg.eigvalsh(phi.T @ phi / len(phi))
        ls = np.linalg.lstsq(phi, yy[2:], rcond=None)[0]
        case = f"zeta {zeta:g}" + (f", h' {hb:g}, omega_2 {w2:g}" if hb else "")
        print(f"| {case} | {mu:g} | {' / '.join(f'{e:.3g}' for e in den)} | "
              f"{num[0]:.3g} / {num[1]:.3g} | {', '.join(f'{v:.2g}' for v in lam)} | "
              f"{', '.join(f'{1 / (2 * mu * v) / fs:.3g}' for v in lam)} | "
              f"{1 / (2 * n_run * lam[0]):.3g} / {1 / lam[-1]:.3g} | "
              f"{parameter_error(ls[:2], tr.alpha):.3g} / "
              f"{parameter_error(ls[2:], tr.beta.ravel()):.3g} |")
    print("\nBest YNORM/UNORM ratio (per-group step sizes mu/YNORM^2, mu/UNORM^2; section II-B):"
          " slow time constants covered in 200 s at mu = 1 / lambda_max of the scaled R\n")
    for zeta in (0.1, 0.5, 2.0):
        t, u, y, _ = _modal_data(zeta, 0.0, 0.0)
        yy = y[:, 0]
        phi = np.stack([yy[1:-1], yy[:-2], u[1:-1], u[:-2]], axis=1)
        r = phi.T @ phi / len(phi)
        best = max((2 * n_run * ev.min() / ev.max(), s) for s in np.logspace(-4, 4, 161)
                   for ev in [np.linalg.eigvalsh(np.diag([1, 1, s, s]) ** 0.5 @ r
                                                 @ np.diag([1, 1, s, s]) ** 0.5)])
        print(f"* zeta {zeta:g}: {best[0]:.3g} time constants (beta/alpha step ratio "
              f"{best[1]:.3g})")
    print()


PARTS = {"amplitude": amplitude, "damping": damping, "phase": phase, "margin": margin,
         "unmodelled": unmodelled, "adaptation": adaptation}

if __name__ == "__main__":
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--only", choices=sorted(PARTS))
    args = ap.parse_args()
    for name, fn in PARTS.items():
        if args.only in (None, name):
            fn()
