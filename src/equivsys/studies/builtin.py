"""The 11 built-in chapter III studies (sections III-A-2 to III-C, Figs III-5...III-16).

Each definition states its base setup in full (regressor form, normalization, initial guess,
mu, run length, input), the thesis's findings and whether the test suite asserts each
(``"asserted"``: on the quick grid, under the setup named with the finding) or only
reports ours beside it (``"reported"``). Setups the thesis omits are documented choices:

* first-order studies (section III-A-2): alpha(0) = .9, beta(0) = .4; "unit-normalised" means
  ``y_scale = 6``, ``u_scale = 1.5`` with ``normalization = "consistent"``;
* damping (section III-A-3): start at the truth with alpha -5 %, beta +5 %;
* unmodelled-mode (section III-C): start at mode 1's coefficients, the values it is judged by
  (fig III-16's 0-4 % axis needs a start without error in the slow directions);
* phase-gain (section III-A-4): mu = .05, sampled sums;
* n-parameters (section III-B): the plant family :data:`~equivsys.studies.cases.N_PARAMETER_PLANTS`.
"""

from __future__ import annotations

import math

from equivsys.reproduce.verdicts import study_tolerance as _tol
from equivsys.studies.cases import N_PARAMETER_PLANTS
from equivsys.studies.study import Finding, PlotSpec, Study
from equivsys.studies.sweep import Sweep

__all__ = ["STUDIES"]

EQ_RAW = {"label": "eq-raw", "regressor": "equation-error", "y_scale": 1.0, "u_scale": 1.0}
EQ_UNIT = {"label": "eq-unit", "regressor": "equation-error", "y_scale": 6.0, "u_scale": 1.5}
OUT_RAW = {"label": "out-raw", "regressor": "output-error", "y_scale": 1.0, "u_scale": 1.0}
OUT_UNIT = {"label": "out-unit", "regressor": "output-error", "y_scale": 6.0, "u_scale": 1.5}
VARIANTS = (EQ_RAW, EQ_UNIT, OUT_RAW, OUT_UNIT)
#: eq-raw started from no knowledge (alpha(0) = beta(0) = 0) instead of .9 / .4: the initial
#: guess under which fig III-6's double minimum appears (docs/studies.md, Conventions tried).
EQ_RAW_ZERO = dict(EQ_RAW, label="eq-raw-zero", alpha0=0.0, beta0=0.0)

#: Table 3.3 nominal first-order setup, 40 s square wave then 10 s of u = 0 (section III-A-2).
FIRST_ORDER = {"model": "first-order", "a": -0.5, "b": 2.0, "rate_hz": 5.0, "duration_s": 50.0,
               "excite_s": 40.0, "u_amp": 1.5, "omega": 0.5, "u_con": 0.0, "mu": 0.005,
               "regressor": "equation-error", "normalization": "consistent", "y_scale": 1.0,
               "u_scale": 1.0, "alpha0": 0.9, "beta0": 0.4}

#: Second-order (one or two modes) setup of sections III-A-3 / III-C.
MODAL = {"model": "modal", "omega1": 1.0, "zeta1": 0.5, "hb2": 0.0, "omega2": 0.0,
         "zeta2": 0.5, "rate_hz": 20.0, "duration_s": 200.0, "u_amp": 0.5, "omega_in": 1.0,
         "mu": 0.005, "regressor": "equation-error", "normalization": "consistent",
         "y_scale": 1.0, "u_scale": 1.0, "init_error": 0.05}

#: AR(2) predictor of a unit sinusoid (section III-A-4).
PHASE = {"model": "phase-gain", "rate_hz": 25.0, "mu": 0.05, "hold": "sampled",
         "transient_s": 20.0}

#: Parameter-count family (section III-B).
NPAR = {"model": "n-parameters", "rate_hz": 10.0, "duration_s": 200.0, "u_amp": 0.5,
        "omega_in": 1.0, "noise_sd": 0.01, "prior_scale": 1.05, "mu": 0.005,
        "regressor": "equation-error", "normalization": "consistent", "y_scale": 1.0,
        "u_scale": 1.0}


def _g(x: float) -> float:
    """A grid value rounded to 4 significant digits (stable JSON, readable CSV)."""
    return float(f"{x:.4g}")


def _curve(rows, x, y, **where):
    pts = [(r[x], r[y]) for r in rows if all(r.get(k) == v for k, v in where.items())]
    return sorted(pts)


def _fmt(v) -> str:
    return "inf" if isinstance(v, float) and math.isinf(v) else f"{v:.3g}"


def _in(x, band) -> bool:
    return band[0] <= x <= band[1]


def _local_minima(pts):
    ys = [y for _, y in pts]
    return [pts[i][0] for i in range(1, len(ys) - 1)
            if math.isfinite(ys[i]) and ys[i] < ys[i - 1] and ys[i] <= ys[i + 1]]


# -- step-size (Fig III-5) ------------------------------------------------------------------
def _mu_threshold(rows, variant):
    pts = sorted((r["mu"], r["diverged"]) for r in rows if r["variant"] == variant)
    div = [mu for mu, d in pts if d]
    ok = [mu for mu, d in pts if not d]
    return (min(div) if div else None), (max(ok) if ok else None), pts


def _check_mu_divergence(rows):
    first, last_ok, pts = _mu_threshold(rows, "eq-unit")
    if first is None:
        return f"no divergence up to mu = {pts[-1][0]}", False
    consistent = all(d for mu, d in pts if mu >= first)
    return (f"diverges from mu = {_fmt(first)} (last convergent {_fmt(last_ok)})",
            bool(consistent and _in(first, _tol("step-size", "first divergent mu, band"))))


def _check_mu_falling(rows):
    first, _, _ = _mu_threshold(rows, "eq-unit")
    limit = first / 2 if first else math.inf
    pts = [(mu, ep) for mu, ep in _curve(rows, "mu", "ep", variant="eq-unit") if mu < limit]
    rise = _tol("step-size", "rise that counts, % points")
    rises = [(a, b) for (a, ea), (b, eb) in zip(pts, pts[1:], strict=False) if eb > ea + rise]
    drop = pts[0][1] - pts[-1][1] if len(pts) > 1 else 0.0
    ours = (f"e_p {_fmt(pts[0][1])} % at mu = {_fmt(pts[0][0])} -> {_fmt(pts[-1][1])} % at "
            f"mu = {_fmt(pts[-1][0])}; rises > .01 point: {len(rises)}")
    return ours, bool(len(pts) >= 3 and not rises and
                      drop > _tol("step-size", "e_p drop below half the divergence mu, % points"))


def _check_mu_two_minima(rows):
    parts, holds = [], False
    for v in sorted({r["variant"] for r in rows}):
        pa = [(mu, e) for mu, e in _curve(rows, "mu", "ep_alpha", variant=v) if math.isfinite(e)]
        pb = [(mu, e) for mu, e in _curve(rows, "mu", "ep_beta", variant=v) if math.isfinite(e)]
        if not pa:
            continue
        ma, mb = min(pa, key=lambda p: p[1])[0], min(pb, key=lambda p: p[1])[0]
        parts.append(f"{v}: alpha best at mu = {_fmt(ma)}, beta best at mu = {_fmt(mb)}")
        holds = holds or ma != mb
    return "; ".join(parts), holds


STEP_SIZE = Study(
    name="step-size", figure="III-5", title="e_p of [alpha, beta] at 50 s vs the step size mu",
    section="III-A-2",
    sweep=Sweep(FIRST_ORDER, {"variant": [EQ_UNIT, OUT_UNIT],
                              "mu": [_g(10 ** (-4 + 0.1 * k)) for k in range(43)]}),
    quick=Sweep(FIRST_ORDER, {"variant": [EQ_UNIT],
                              "mu": [1e-4, 1e-3, 0.005, 0.01, 0.05, 0.1, 0.2, 0.3, 0.5, 0.6,
                                     0.7, 0.8, 0.9, 1.0]}),
    findings=(
        Finding("diverges above mu ~ .8", "asserted", _check_mu_divergence,
                "eq-unit (equation error, y/6, u/1.5)"),
        Finding("too small a mu adapts slowly: e_p falls as mu grows below the divergence",
                "asserted", _check_mu_falling, "eq-unit, mu below half the divergence mu"),
        Finding("two separate minima, one best for alpha and one for beta", "reported",
                _check_mu_two_minima, "all variants run"),
    ),
    plot=PlotSpec(x="mu", panels=(("e_p (%)", ("ep", "ep_alpha", "ep_beta")),), group="variant",
                  logx=True, marks=(("x", 0.8, "thesis: diverges above mu ~ .8"),),
                  xlabel="mu (–)"),
    columns=("ep", "ep_alpha", "ep_beta", "diverged"),
    notes="the thesis's e_p axis is 0-5 %; init .9/.4 gives 5.1 % at t = 0",
)


# -- amplitude (Fig III-6) ------------------------------------------------------------------
def _check_amp_divergence(rows):
    pts = sorted((r["u_amp"], r["diverged"]) for r in rows if r["variant"] == "eq-raw")
    div = [a for a, d in pts if d]
    nominal_ok = all(not d for a, d in pts if a <= _tol("amplitude", "converges up to u_amp"))
    if not div:
        return "no divergence on the grid", False
    return (f"eq-raw diverges from u_amp = {_fmt(min(div))} (converges at u_amp <= 1.5)",
            bool(nominal_ok and all(d for a, d in pts if a >= min(div))
                 and min(div) <= _tol("amplitude", "first divergent u_amp at most")))


def _check_amp_small(rows):
    parts, holds = [], True
    for v in sorted({r["variant"] for r in rows}):
        pts = _curve(rows, "u_amp", "ep", variant=v)
        finite = [(a, e) for a, e in pts if math.isfinite(e)]
        best = min(finite, key=lambda p: p[1])
        parts.append(f"{v}: {_fmt(pts[0][1])} % at u_amp = {_fmt(pts[0][0])}, best "
                     f"{_fmt(best[1])} % at {_fmt(best[0])}")
        k = _tol("amplitude", "smallest u_amp e_p over the best, factor")
        holds = holds and pts[0][1] > k * best[1]
    return "; ".join(parts), holds


#: Depth a well of e_p must have on both sides to count as one of fig III-6's two minima, in
#: percentage points: 2 % of the figure's 0-5 % e_p axis (shallower ripples are invisible
#: on it).
WELL_DEPTH = _tol("amplitude", "well depth, % points")


def _wells(pts, depth=WELL_DEPTH):
    """Local minima of a curve whose highest point on each side, up to the next deeper
    minimum or the end of the finite points, lies at least ``depth`` above them."""
    pts = [(x, y) for x, y in pts if math.isfinite(y)]
    ys = [y for _, y in pts]
    out = []
    for i in range(1, len(ys) - 1):
        if not (ys[i] < ys[i - 1] and ys[i] <= ys[i + 1]):
            continue
        left = right = ys[i]
        for j in range(i - 1, -1, -1):
            if ys[j] < ys[i]:
                break
            left = max(left, ys[j])
        for j in range(i + 1, len(ys)):
            if ys[j] < ys[i]:
                break
            right = max(right, ys[j])
        if min(left, right) - ys[i] >= depth:
            out.append(pts[i][0])
    return out


def _check_amp_double(rows):
    """Fig III-6's double minimum: two wells of e_p, each at least WELL_DEPTH deep (section
    III-A-2: "a similar double minimum" to fig III-5's), in the eq-raw-zero variant (None
    when the grid does not run it); every variant's wells are shown."""
    parts, found = [], None
    for v in sorted({r["variant"] for r in rows}):
        pts = _curve(rows, "u_amp", "ep", variant=v)
        mins, wells = _local_minima(pts), _wells(pts)
        parts.append(f"{v}: local minima at u_amp = {[_fmt(m) for m in mins]}, of them "
                     f"{WELL_DEPTH:g} %-deep wells {[_fmt(m) for m in wells]}")
        if v == EQ_RAW_ZERO["label"]:
            found = len(wells) >= 2
    return "; ".join(parts), found


AMPLITUDE = Study(
    name="amplitude", figure="III-6", title="e_p at 50 s vs the square-wave amplitude u_amp",
    section="III-A-2",
    sweep=Sweep(FIRST_ORDER, {"variant": [*VARIANTS, EQ_RAW_ZERO],
                              "u_amp": [_g(0.25 * k) for k in range(1, 25)]}),
    quick=Sweep(FIRST_ORDER, {"variant": [EQ_RAW, OUT_RAW, EQ_RAW_ZERO],
                              "u_amp": [0.25, 0.5, 1.25, 1.5, 3.0, 4.0, 5.0, 5.5, 6.0]}),
    findings=(
        Finding("too large an amplitude diverges (like too large a mu)", "asserted",
                _check_amp_divergence, "eq-raw (raw data, mu = .005): promoted from reported"),
        Finding("too small an amplitude gives too little information", "asserted",
                _check_amp_small, "every variant run: e_p at the smallest u_amp > 5x the best"),
        Finding("a double minimum in u_amp", "asserted", _check_amp_double,
                "eq-raw-zero (raw data, LMS from alpha(0) = beta(0) = 0): a minimum counts "
                "when e_p rises >= .1 % on both sides; every variant shown"),
    ),
    plot=PlotSpec(x="u_amp", panels=(("e_p (%)", ("ep",)),), group="variant", logy=True,
                  marks=(("x", 1.5, "nominal u_amp = 1.5"),), xlabel="u_amp (–)"),
    columns=("ep", "ep_alpha", "ep_beta", "diverged"),
    notes="the fixed unit scales (y/6, u/1.5) are those of the nominal amplitude",
)


# -- frequency (Fig III-7) ------------------------------------------------------------------
def _check_freq(rows):
    pts = [(o, e) for o, e in _curve(rows, "omega", "ep", variant="out-unit")]
    best = min(pts, key=lambda p: p[1])
    e1 = dict(pts).get(1.0)
    e01 = dict(pts).get(0.1)
    ours = (f"out-unit minimum {_fmt(best[1])} % at omega = {_fmt(best[0])} rad/s; "
            f"{_fmt(e1) if e1 is not None else '-'} % at 1.0, "
            f"{_fmt(e01) if e01 is not None else '-'} % at 0.1")
    k = _tol("frequency", "e_p at omega 1 and .1 over the optimum, factor")
    holds = _in(best[0], _tol("frequency", "optimum omega, band (rad/s)")) and e1 is not None \
        and e01 is not None and e1 > k * best[1] and e01 > k * best[1]
    return ours, bool(holds)


def _check_freq_other(rows):
    parts = []
    for v in sorted({r["variant"] for r in rows} - {"out-unit"}):
        pts = _curve(rows, "omega", "ep", variant=v)
        best = min(pts, key=lambda p: p[1])
        parts.append(f"{v}: minimum {_fmt(best[1])} % at omega = {_fmt(best[0])}")
    return ("; ".join(parts) or "only out-unit run"), None


FREQUENCY = Study(
    name="frequency", figure="III-7", title="e_p at 50 s vs the square-wave frequency omega",
    section="III-A-2",
    sweep=Sweep(FIRST_ORDER, {"variant": [OUT_UNIT, EQ_UNIT, EQ_RAW, OUT_RAW],
                              "omega": [_g(0.05 * k) for k in range(2, 71)]}),
    quick=Sweep(FIRST_ORDER, {"variant": [OUT_UNIT],
                              "omega": [0.1, 0.25, 0.4, 0.5, 0.6, 0.8, 1.0, 1.5, 2.0, 3.5]}),
    findings=(
        Finding("optimum at omega = .5 rad/s (= |a|); very sensitive to omega", "asserted",
                _check_freq, "out-unit (output error, y/6, u/1.5)"),
        Finding("(same optimum in the other variants)", "reported", _check_freq_other,
                "equation error / raw data"),
    ),
    plot=PlotSpec(x="omega", panels=(("e_p (%)", ("ep",)),), group="variant", logy=True,
                  marks=(("x", 0.5, "thesis: optimum at .5 rad/s"),), xlabel="omega (rad/s)"),
    columns=("ep", "ep_alpha", "ep_beta", "diverged"),
)


# -- sample-rate (Fig III-8) ----------------------------------------------------------------
def _check_fs(rows):
    pts = _curve(rows, "rate_hz", "ep", variant="eq-raw")
    ep = dict(pts)
    slow = pts[0]
    mid = [(f, e) for f, e in pts if _in(f, _tol("sample-rate", "irregular band (Hz)"))]
    mid_irregular = any(b > a for (_, a), (_, b) in zip(mid, mid[1:], strict=False)) and \
        any(b < a for (_, a), (_, b) in zip(mid, mid[1:], strict=False))
    fast = _tol("sample-rate", "fast from (Hz)")
    fast_min = min(e for f, e in pts if fast <= f < pts[-1][0]) if len(pts) > 2 else math.nan
    fastest = pts[-1]
    ours = (f"eq-raw: {_fmt(slow[1])} % at {_fmt(slow[0])} Hz, 5-30 Hz "
            f"{[_fmt(e) for _, e in mid]} %, {_fmt(fastest[1])} % at {_fmt(fastest[0])} Hz "
            f"(best from 20 Hz: {_fmt(fast_min)} %)")
    holds = slow[1] == max(ep.values()) and mid_irregular and fast_min < fastest[1] < slow[1]
    return ours, bool(holds)


SAMPLE_RATE = Study(
    name="sample-rate", figure="III-8", title="e_p at 50 s vs the sample rate f_s",
    section="III-A-2",
    sweep=Sweep(FIRST_ORDER, {"variant": [EQ_RAW, EQ_UNIT, OUT_RAW, OUT_UNIT],
                              "rate_hz": [2.0, 3.0, 4.0, 5.0, 7.5, 10.0, 12.5, 15.0, 17.5, 20.0,
                                          25.0, 30.0, 35.0, 40.0, 50.0, 60.0, 70.0, 80.0]}),
    quick=Sweep(FIRST_ORDER, {"variant": [EQ_RAW],
                              "rate_hz": [2.0, 5.0, 10.0, 15.0, 20.0, 40.0, 80.0]}),
    findings=(
        Finding("too slow -> errors grow; irregular between 5 and 30 Hz; too fast -> a mild "
                "accuracy loss (smaller than sampling too slowly)", "asserted", _check_fs,
                "eq-raw (equation error, raw data): promoted from reported"),
    ),
    plot=PlotSpec(x="rate_hz", panels=(("e_p (%)", ("ep",)),), group="variant", logy=True,
                  bands=(("x", 5.0, 30.0, "thesis: irregular 5-30 Hz"),),
                  xlabel="f_s (Hz)"),
    columns=("ep", "ep_alpha", "ep_beta", "diverged"),
    notes="e_p against the ZOH coefficients at each f_s; mu = .005 per sample at every rate",
)


# -- plant-a (Fig III-9) and plant-b (Fig III-10) -------------------------------------------
def _check_a(rows):
    parts, holds = [], True
    for v in sorted({r["variant"] for r in rows}):
        e = dict(_curve(rows, "a", "ep", variant=v))
        e1, e15, e2 = e.get(-1.0), e.get(-1.5), e.get(-2.0)
        if None in (e1, e15, e2):
            return "grid lacks a = -1, -1.5, -2", None
        parts.append(f"{v}: {_fmt(e1)} / {_fmt(e15)} / {_fmt(e2)} %")
        k = _tol("plant-a", "e_p(-2) over e_p(-1), factor")
        holds = holds and e1 < e15 < e2 and e2 >= k * e1 \
            and e2 >= _tol("plant-a", "e_p(-2) at least")
    return "e_p at a = -1 / -1.5 / -2: " + "; ".join(parts), holds


PLANT_A = Study(
    name="plant-a", figure="III-9", title="e_p at 50 s vs the plant pole a", section="III-A-2",
    sweep=Sweep(FIRST_ORDER, {"variant": list(VARIANTS),
                              "a": [_g(-0.1 * k) for k in range(1, 21)]}),
    quick=Sweep(FIRST_ORDER, {"variant": list(VARIANTS), "a": [-0.5, -1.0, -1.5, -2.0]}),
    findings=(
        Finding("the error becomes significant beyond a = -1.5", "asserted", _check_a,
                "all four variants: rising from a = -1 to -2, e_p(-2) >= 2 e_p(-1) and >= 5 %"),
    ),
    plot=PlotSpec(x="a", panels=(("e_p (%)", ("ep",)),), group="variant",
                  marks=(("x", -1.5, "thesis: significant beyond a = -1.5"),),
                  xlabel="a (1/s)"),
    columns=("ep", "ep_alpha", "ep_beta", "diverged"),
    notes="initial guess .9/.4 fixed while the truth moves with a",
)


def _check_b(rows):
    parts, holds = [], True
    for v in ("out-unit", "out-raw"):
        pts = [(b, e) for b, e in _curve(rows, "b", "ep", variant=v) if 1.0 <= b <= 4.0]
        if not pts:
            continue
        es = [e for _, e in pts]
        parts.append(f"{v}: {_fmt(min(es))}-{_fmt(max(es))} % for b in [1, 4]")
        holds = holds and max(es) <= _tol("plant-b", "output-error e_p for b in [1, 4] at most")
    return "; ".join(parts), holds if parts else None


def _check_b_eq(rows):
    parts = []
    for v in ("eq-unit", "eq-raw"):
        es = [e for b, e in _curve(rows, "b", "ep", variant=v) if 1.0 <= b <= 4.0]
        if es:
            parts.append(f"{v}: {_fmt(min(es))}-{_fmt(max(es))} % for b in [1, 4]")
    return ("; ".join(parts) or "equation-error variants not run"), None


PLANT_B = Study(
    name="plant-b", figure="III-10", title="e_p at 50 s vs the plant gain b", section="III-A-2",
    sweep=Sweep(FIRST_ORDER, {"variant": list(VARIANTS),
                              "b": [_g(0.25 * k) for k in range(1, 17)]}),
    quick=Sweep(FIRST_ORDER, {"variant": [OUT_UNIT, OUT_RAW], "b": [1.0, 2.0, 3.0, 4.0]}),
    findings=(
        Finding("weak effect: large changes in b change e_p only a little (axis 0-2.5 %)",
                "asserted", _check_b, "output error: e_p <= 2.5 % for every b in [1, 4]"),
        Finding("(equation error, for contrast)", "reported", _check_b_eq,
                "equation error varies strongly with b"),
    ),
    plot=PlotSpec(x="b", panels=(("e_p (%)", ("ep",)),), group="variant", logy=True,
                  marks=(("y", 2.5, "thesis axis top 2.5 %"),), xlabel="b (1/s)"),
    columns=("ep", "ep_alpha", "ep_beta", "diverged"),
    notes="below b = 1 the output-error error rises (4.7 % at b = .25 with y/6)",
)


# -- damping (Fig III-11) -------------------------------------------------------------------
def _check_zeta_den(rows):
    pts = [(z, e) for z, e in _curve(rows, "zeta1", "ep_den") if math.isfinite(e)]
    best = min(pts, key=lambda p: p[1])
    return (f"denominator e_p {_fmt(min(e for _, e in pts))}-{_fmt(max(e for _, e in pts))} %"
            f", lowest at zeta = {_fmt(best[0])}"), \
        bool(abs(best[0] - 0.5) <= _tol("damping", "denominator minimum within of zeta .5"))


def _check_zeta_num(rows):
    pts = [(z, r, d) for (z, r), (_, d) in zip(_curve(rows, "zeta1", "ep_num"),
                                               _curve(rows, "zeta1", "ep_den"), strict=False)
           if math.isfinite(r)]
    below = [z for z, n, d in pts if n < d]
    return (f"numerator e_p {_fmt(pts[0][1])} % at zeta = {_fmt(pts[0][0])} -> "
            f"{_fmt(pts[-1][1])} % at {_fmt(pts[-1][0])}; below the denominator at zeta = "
            f"{[_fmt(z) for z in below] or 'none'}"), \
        bool(below and min(below) > _tol("damping",
                                         "numerator below the denominator from zeta above"))


DAMPING = Study(
    name="damping", figure="III-11", title="denominator and numerator e_p at 200 s vs zeta",
    section="III-A-3",
    sweep=Sweep(MODAL, {"zeta1": [0.0, 0.05] + [_g(0.1 * k) for k in range(1, 21)]}),
    quick=Sweep(MODAL, {"zeta1": [0.1, 0.5, 1.0, 1.5, 2.0]}),
    findings=(
        Finding("denominator error lowest at zeta = .5", "reported", _check_zeta_den,
                "start at truth alpha -5 %, beta +5 %"),
        Finding("numerator error falls with zeta and drops below the denominator for "
                "zeta > 1.3", "reported", _check_zeta_num, "same"),
    ),
    plot=PlotSpec(x="zeta1", panels=(("e_p (%)", ("ep_den", "ep_num")),), logy=True,
                  marks=(("x", 0.5, "thesis: denominator best at .5"),
                         ("x", 1.3, "thesis: numerator < denominator beyond 1.3")),
                  xlabel="zeta (–)"),
    columns=("ep_den", "ep_num", "sigma_lms", "diverged"),
    notes=("numerator coefficients are ~1.2e-3 at 20 Hz; in 200 s the LMS converges only "
           "along its two fast directions (the DC-gain combinations), the slow ones have time "
           "constants of 1300 s to 5e6 s at mu = .005, and one of them within 200 s would need "
           "mu above the stability bound; zeta = 0 resonates with the input"),
)


# -- phase-gain (Figs III-12, III-13) and phase-margin (Fig III-14) -------------------------
_PHASE_LIMIT = _tol("phase-gain", "phase limit (deg)")


def _check_phase20(rows):
    up_to = _tol("phase-gain", "phase limit holds up to (rad/s)")
    pts = [(o, p) for o, p in _curve(rows, "omega", "phase_deg", variant="mu=.05 sampled")
           if o <= up_to]
    worst = max(pts, key=lambda p: abs(p[1]))
    return (f"|phase| <= {_fmt(abs(worst[1]))} deg up to {up_to:g} rad/s (worst at "
            f"{_fmt(worst[0])} rad/s)"), bool(pts and abs(worst[1]) <= _PHASE_LIMIT and
                                             max(o for o, _ in pts) >= up_to)


def _cross15(pts):
    for o, p in pts:
        if not (math.isfinite(p) and abs(p) <= _PHASE_LIMIT):
            return o
    return None


def _check_phase30(rows):
    parts = []
    for v in sorted({r["variant"] for r in rows}):
        c = _cross15(_curve(rows, "omega", "phase_deg", variant=v))
        parts.append(f"{v}: first |phase| > 15 deg at {_fmt(c) if c else '> grid'} rad/s")
    return "; ".join(parts), None


def _check_gain(rows):
    pts = [(o, g, e) for (o, g), (_, e) in zip(
        _curve(rows, "omega", "gain_db", variant="mu=.05 sampled"),
        _curve(rows, "omega", "rms_error", variant="mu=.05 sampled"), strict=False)]
    flat = [o for o, g, _ in pts if abs(g) <= _tol("phase-gain", "gain flat within (dB)")]
    return (f"mu=.05: |gain| <= 1 dB at {len(flat)}/{len(pts)} frequencies; RMS error "
            f"{', '.join(f'{_fmt(e)}@{_fmt(o)}' for o, _, e in pts)}"), None


PHASE_GAIN = Study(
    name="phase-gain", figure="III-12/III-13",
    title="phase, gain and RMS prediction error of the AR(2) LMS predictor vs omega, 25 Hz",
    section="III-A-4",
    sweep=Sweep(PHASE, {"variant": [{"label": "mu=.05 sampled", "mu": 0.05, "hold": "sampled"},
                                    {"label": "mu=.005 sampled", "mu": 0.005,
                                     "hold": "sampled"},
                                    {"label": "mu=.005 zoh", "mu": 0.005, "hold": "zoh"}],
                        "omega": [0.5, 1.0, 2.0, 3.0, 5.0, 7.5, 10.0, 12.5, 15.0, 17.5, 20.0,
                                  22.5, 25.0, 27.5, 30.0, 35.0, 40.0, 45.0, 50.0, 55.0, 60.0]}),
    quick=Sweep(PHASE, {"variant": [{"label": "mu=.05 sampled", "mu": 0.05,
                                     "hold": "sampled"}],
                        "omega": [0.5, 1.0, 3.0, 5.0, 10.0, 15.0, 20.0]}),
    findings=(
        Finding("phase within 15 deg up to at least 20 rad/s at 25 Hz", "asserted",
                _check_phase20, "mu = .05, sampled sums"),
        Finding("phase within +-15 deg up to ~30 rad/s", "reported", _check_phase30,
                "every variant run"),
        Finding("gain flat (+-1 dB) to ~20 rad/s; RMS error rises above ~20 rad/s",
                "reported", _check_gain, "mu = .05"),
    ),
    plot=PlotSpec(x="omega", panels=(("phase (deg)", ("phase_deg",)),
                                     ("gain (dB)", ("gain_db",)),
                                     ("RMS error (–)", ("rms_error",))),
                  group="variant", marks=(("y", -15.0, "-15 deg"), ("y", 15.0, "+15 deg"),
                                          ("x", 30.0, "thesis: 15 deg at ~30 rad/s")),
                  xlabel="omega (rad/s)"),
    columns=("phase_deg", "gain_db", "rms_error", "diverged"),
    notes="AR(2) LMS from zero; transient max(20 s, 3 periods), then one period evaluated",
)


def _summ_margin(rows):
    out = []
    for v in sorted({r["variant"] for r in rows}):
        for fs in sorted({r["rate_hz"] for r in rows}):
            pts = _curve(rows, "omega_ratio", "phase_deg", rate_hz=fs, variant=v)
            c = _cross15(pts)
            out.append({"variant": v, "rate_hz": fs,
                        "ratio_15deg": c if c is not None else math.nan,
                        "worst_below_deg": max((abs(p) for o, p in pts
                                                if c is None or o < c), default=math.nan)})
    return out


def _check_margin(data):
    _, summary = data
    parts, inside = [], True
    for s in summary:
        parts.append(f"{s['variant']} {_fmt(s['rate_hz'])} Hz: {_fmt(s['ratio_15deg'])}")
        inside = inside and _in(s["ratio_15deg"], _tol("phase-margin", "frequency ratio, band"))
    return "omega_15 / (2 pi f_s) = " + "; ".join(parts), bool(inside)


PHASE_MARGIN = Study(
    name="phase-margin", figure="III-14",
    title="frequency ratio omega_15deg / (2 pi f_s) of the AR(2) LMS predictor vs f_s",
    section="III-A-4",
    sweep=Sweep(PHASE, {"variant": [{"label": "mu=.05 sampled", "mu": 0.05, "hold": "sampled"},
                                    {"label": "mu=.005 zoh", "mu": 0.005, "hold": "zoh"}],
                        "rate_hz": [5.0, 10.0, 25.0, 50.0, 100.0],
                        "omega_ratio": [_g(0.01 * k) for k in range(1, 41)]}),
    quick=Sweep(PHASE, {"variant": [{"label": "mu=.05 sampled", "mu": 0.05,
                                     "hold": "sampled"}],
                        "rate_hz": [10.0, 25.0],
                        "omega_ratio": [0.02, 0.05, 0.1, 0.15, 0.2, 0.25, 0.3, 0.35]}),
    findings=(
        Finding("the 15-degree ratio lies between 1/10 and 1/4 for f_s up to 100 Hz",
                "reported", _check_margin, "first grid ratio with |phase| > 15 deg"),
    ),
    plot=PlotSpec(x="rate_hz", panels=(("omega_15 / (2 pi f_s) (–)", ("ratio_15deg",)),),
                  group="variant", summary=True,
                  bands=(("y", 0.1, 0.25, "thesis: 1/10 - 1/4"),), xlabel="f_s (Hz)"),
    columns=("phase_deg", "gain_db", "diverged"), summarize=_summ_margin,
)


# -- unmodelled-mode (Fig III-16) -----------------------------------------------------------
#: Section III-C's setup (mu = .008, 200 s) with the LMS started at mode 1's theoretical discrete
#: coefficients (``init_error = 0``), the values its accuracy is judged against. The thesis
#: names no other start, and its fig III-16 (axis 0-4 %, "remarkably well for omega_2 greater
#: than 2") and "asymptotic total parameter estimation error" need one: at mu = .008, 20 Hz the
#: two slowest directions of the regressors have time constants of about 800 s and 1.5e5 s,
#: so any start error there survives the 200 s run (a -5 % / +5 % start leaves e_p = 8.47 %
#: for every omega_2, above the whole axis; docs/studies.md, Conventions tried).
UNMODELLED_BASE = {**MODAL, "mu": 0.008, "init_error": 0.0}

def _check_unmod_far(rows):
    """Fig III-16 beyond omega_2 = 2: every h' curve within the figure's 0-4 % axis and
    falling (never rising) as omega_2 grows."""
    parts, holds = [], True
    for hb in sorted({r["hb2"] for r in rows}):
        pts = [(w, e) for w, e in _curve(rows, "omega2", "ep_den", hb2=hb) if w > 2.0]
        if pts:
            es = [e for _, e in pts]
            falls = len(es) >= 2 and all(b <= a for a, b in zip(es, es[1:], strict=False))
            parts.append(f"h'={_fmt(hb)}: {_fmt(es[0])} % at omega_2 = {_fmt(pts[0][0])} -> "
                         f"{_fmt(es[-1])} % at {_fmt(pts[-1][0])} "
                         f"({'falling' if falls else 'not falling'})")
            holds = holds and falls and max(es) <= _tol(
                "unmodelled-mode", "denominator e_p for omega_2 > 2 at most")
    return "; ".join(parts), holds


def _check_unmod_near(rows):
    parts, holds = [], True
    for hb in sorted({r["hb2"] for r in rows}):
        pts = _curve(rows, "omega2", "ep_den", hb2=hb)
        near = min(pts, key=lambda p: abs(p[0] - 1.0))
        far = pts[-1]
        parts.append(f"h'={_fmt(hb)}: {_fmt(near[1])} % at omega_2 = {_fmt(near[0])} vs "
                     f"{_fmt(far[1])} % at {_fmt(far[0])}")
        holds = holds and near[1] > far[1]
    return "; ".join(parts), holds


UNMODELLED = Study(
    name="unmodelled-mode", figure="III-16",
    title="denominator e_p of a second-order LMS on a two-mode plant vs omega_2", section="III-C",
    sweep=Sweep(UNMODELLED_BASE,
                {"hb2": [1.0, 2.0, 5.0],
                 "omega2": [0.25, 0.5, 0.75, 1.25, 1.5, 2.0, 2.5, 3.0, 4.0, 5.0, 6.0, 7.0, 8.0,
                            9.0, 10.0]}),
    quick=Sweep(UNMODELLED_BASE, {"hb2": [1.0, 5.0], "omega2": [0.5, 2.0, 3.0, 5.0, 10.0]}),
    findings=(
        Finding("remarkably good for omega_2 > 2 rad/s (axis 0-4 %), falling as omega_2 grows",
                "asserted", _check_unmod_far,
                "start at mode 1's coefficients: e_p <= 4 % and never rising for omega_2 > 2"),
        Finding("error grows as omega_2 -> 1 rad/s, almost divergent for h' > 2", "reported",
                _check_unmod_near, "same"),
    ),
    plot=PlotSpec(x="omega2", panels=(("denominator e_p (%)", ("ep_den",)),), group="hb2",
                  marks=(("x", 2.0, "thesis: good beyond 2 rad/s"),
                         ("x", 1.0, "omega_1 = 1 rad/s")), xlabel="omega_2 (rad/s)"),
    columns=("ep_den", "ep_num", "sigma_lms", "diverged"),
    notes=("zeta_1 = zeta_2 = .5, h' = b' (Fig III-16's garbled legend read as 1, 2, 5); "
           "truth = mode 1 alone, also the LMS's start (from truth -5 %/+5 % e_p stays at "
           "8.1-8.5 %: the start's error in the slow directions)"),
)


# -- n-parameters (Fig III-15) --------------------------------------------------------------
def _summ_npar(rows):
    out = []
    for plant in N_PARAMETER_PLANTS:
        rs = [r for r in rows if r["plant"] == plant]
        if not rs:
            continue
        ok = [r for r in rs if not r["diverged"]]
        means = {k: (sum(r[k] for r in ok) / len(ok) if ok else math.nan)
                 for k in ("ep_den", "ep_num_lms", "ep_num_ls")}
        out.append({"plant": plant, "n_params": rs[0]["n_params"], "seeds": len(rs), **means})
    return sorted(out, key=lambda s: s["n_params"])


def _rising(v):
    return all(b >= a for a, b in zip(v, v[1:], strict=False))


def _check_npar_mono(data):
    _, s = data
    den = [x["ep_den"] for x in s]
    num = [x["ep_num_lms"] for x in s]
    mono = _rising(num) and _rising(den)
    return (f"n + nrm = {[x['n_params'] for x in s]}: denominator "
            f"{[_fmt(v) for v in den]} %, LMS numerator {[_fmt(v) for v in num]} %"), mono


def _check_npar_num(data):
    _, s = data
    return (f"LMS numerator / denominator = {[_fmt(x['ep_num_lms'] / x['ep_den']) for x in s]}",
            all(x["ep_num_lms"] > x["ep_den"] for x in s))


def _check_npar_ls(data):
    _, s = data
    return (f"batch-LS numerator {[_fmt(x['ep_num_ls']) for x in s]} % vs LMS "
            f"{[_fmt(x['ep_num_lms']) for x in s]} %",
            all(x["ep_num_ls"] < x["ep_num_lms"] for x in s))


N_PARAMETERS = Study(
    name="n-parameters", figure="III-15",
    title="average e_p of denominator and numerator terms vs the parameter count n + n r m",
    section="III-B",
    sweep=Sweep(NPAR, {"plant": list(N_PARAMETER_PLANTS)}, seeds=4),
    quick=Sweep(NPAR, {"plant": ["1st-order SISO", "1 mode SISO", "2 modes SISO"]}, seeds=2),
    findings=(
        Finding("accuracy falls as n + n r m grows (large scatter)", "reported",
                _check_npar_mono, "mean over seeds"),
        Finding("LMS numerator terms worst (25-30 %), denominator lowest (a few %)",
                "reported", _check_npar_num, "mean over seeds"),
        Finding("batch LS (eq 2.63) lowers the numerator error (~10 %)", "reported",
                _check_npar_ls, "batch LS with the final LMS denominator, whole record"),
    ),
    plot=PlotSpec(x="n_params", panels=(("average e_p (%)", ("ep_den", "ep_num_lms",
                                                            "ep_num_ls")),),
                  summary=True, logy=True, xlabel="n + n r m (–)"),
    columns=("n_params", "ep_den", "ep_num_lms", "ep_num_ls", "diverged"),
    summarize=_summ_npar,
    notes=("family: modes (omega 1, 3, 6 rad/s, zeta .1), b = h = 1 (and .5 on channel 2); "
           "input j: pulsed wave at omega_in (1 + .37 j); measurement noise sd .01 per seed; "
           "initial model = the plant with frequencies x1.05; 'average' e_p = e_p / sqrt(count)"),
)


STUDIES = {s.name: s for s in (STEP_SIZE, AMPLITUDE, FREQUENCY, SAMPLE_RATE, PLANT_A, PLANT_B,
                               DAMPING, PHASE_GAIN, PHASE_MARGIN, UNMODELLED, N_PARAMETERS)}
