"""Section VI-A side by side with the thesis: rows for ``equivsys reproduce chapter-6`` and
figures VI-1 to VI-4.

Both variants (``helicopter-failure``: numerator from the recursive LMS alone;
``helicopter-failure-batch-ls``: batch least squares over 400-1000 samples) are run through the
sampled-data loop; every compensator the supervisor installs is kept, and the one installed at
75 s is evaluated on the true failed plant (dominant damping, set-point ratio).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from equivsys.identify import estimate_numerator
from equivsys.models import StateSpace, discretize
from equivsys.reproduce.verdicts import chapter6_row
from equivsys.scenarios import load_scenario
from equivsys.scenarios.build import (
    build_command,
    build_controller,
    build_plant_and_sensor,
    continuous_plant,
)
from equivsys.scenarios.closed_loop import closed_loop_poles, damping
from equivsys.scenarios.loader import option
from equivsys.sim.loop import simulate
from equivsys.sim.signals import sample_times
from equivsys.supervise.assembly import continuous_input_matrix, gamma_from_numerator

__all__ = ["run_vi_a", "vi_a_rows", "vi_a_figures"]

VARIANTS = ("helicopter-failure", "helicopter-failure-batch-ls")


class _Watch:
    """Wraps an AdaptiveController and keeps every compensator it installs."""

    def __init__(self, ctl, dt):
        self.ctl, self.dt = ctl, dt
        self.installs = [(0.0, ctl.compensator)]

    merit = property(lambda self: self.ctl.merit)
    y_pred = property(lambda self: self.ctl.y_pred)
    last_prediction = property(lambda self: self.ctl.last_prediction)

    def step(self, y, y_com):
        u = self.ctl.step(y, y_com)
        if self.ctl.compensator is not self.installs[-1][1]:
            self.installs.append(((self.ctl.k - 1) * self.dt, self.ctl.compensator))
        return u


def run_vi_a(name: str) -> dict:
    """Run one VI-A variant and evaluate it.

    Parameters
    ----------
    name : str
        ``"helicopter-failure"`` or ``"helicopter-failure-batch-ls"``.

    Returns
    -------
    dict
        ``record``, ``controller``, ``installs`` [(t, Compensator)], ``b11_75`` (the b11 of
        the first model update), ``zeta_75`` and ``ratio_75`` (dominant damping and
        y_ss / y_com of the failed plant with the 75-s compensator), ``goal_s`` (first
        decision after the last change, one wait later, with sigma_c at the goal; None if
        never) and ``b11_batch`` (t, b11) of the batch estimate.
    """
    sc = load_scenario(name)
    d = sc.data
    dt = 1.0 / d["sampling"]["rate_hz"]
    t = sample_times(d["sampling"]["rate_hz"], d["sampling"]["duration_s"])
    ss = continuous_plant(sc)
    plant, sensor = build_plant_and_sensor(sc, int(option(sc, "seed")))
    ctl = build_controller(sc)
    watch = _Watch(ctl, dt)
    rec = simulate(plant, watch, build_command(sc, t, 1), sensor=sensor)
    failed = discretize(StateSpace(ss.A, np.asarray(ss.B) * 0.5, ss.H), dt)
    upd = [e for e in ctl.events if e["kind"] == "update-model"]
    out = {"record": rec, "controller": ctl, "installs": watch.installs,
           "b11_75": upd[0]["b11"] if upd else float("nan")}
    comp = next((c for tt, c in watch.installs if tt >= 74.99), None)
    if comp is not None:
        poles = closed_loop_poles(failed.A, failed.B, failed.H, comp)
        out["zeta_75"] = min(damping(p, dt)[0] for p in poles if p.imag > 1e-9)
        A_cl = np.block([[failed.A, -failed.B @ comp.C],
                         [comp.K @ failed.H, comp.Phi - comp.Gamma @ comp.C - comp.K @ comp.H]])
        B_cl = np.vstack([failed.B @ comp.F, comp.Gamma @ comp.F])
        x_ss = np.linalg.solve(np.eye(A_cl.shape[0]) - A_cl, B_cl)
        out["ratio_75"] = float((failed.H @ x_ss[: ss.n, 0])[0])
    last = max((e["t"] for e in ctl.events if e["kind"] in ("update-model",
                                                            "redesign-regulator")), default=0.0)
    wait = ctl.cfg.rewait_s if ctl.cfg.rewait_s >= 0 else ctl.cfg.wait_s
    met = [tt for tt, s in zip(ctl.trace["t"], ctl.trace["sigma_c"], strict=True)
           if tt >= last + wait and s <= ctl.cfg.sigma_c_goal]
    out["goal_s"] = met[0] if met else None
    nominal = discretize(ss, dt)
    alpha = -np.real(np.poly(nominal.A))[1:]
    bt = []
    for k in range(int(45.0 / dt), t.size, int(1.0 / dt)):
        s0 = max(0, k - 1000)
        beta = estimate_numerator(rec.y[s0:k], rec.u[s0:k], alpha, 2)
        G = gamma_from_numerator(nominal.A, nominal.H, beta)
        bt.append((t[k], float(continuous_input_matrix(ss.A, G, dt)[0, 0])))
    out["b11_batch"] = bt
    return out


def vi_a_rows(runs: dict | None = None) -> list[list]:
    """Rows ``[quantity, thesis, equivsys, difference, tolerance, verdict]`` of section VI-A,
    judged by :func:`~equivsys.reproduce.verdicts.chapter6_row`.

    Parameters
    ----------
    runs : dict, optional
        Variant name to :func:`run_vi_a` output (computed when not given).

    Returns
    -------
    list of list
        Table rows.
    """
    runs = runs or {n: run_vi_a(n) for n in VARIANTS}
    lms, bls = runs["helicopter-failure"], runs["helicopter-failure-batch-ls"]

    e_l, e_b = abs(lms["b11_75"] - 1.0), abs(bls["b11_75"] - 1.0)
    bias = None if "ratio_75" not in lms else abs(lms["ratio_75"] - 1.0)
    return [
        chapter6_row("VI-A b11 error at 75 s, LMS only", e_l),
        chapter6_row("VI-A b11 error at 75 s, batch LS", e_b),
        chapter6_row("VI-A damping after LMS-only redesign", lms.get("zeta_75")),
        chapter6_row("VI-A set-point bias after LMS-only redesign", bias),
        chapter6_row("VI-A damping after batch-LS redesign", bls.get("zeta_75")),
        chapter6_row("VI-A sigma_c goal reached, LMS only (s)", lms["goal_s"]),
    ]


def vi_a_figures(out: Path, runs: dict | None = None) -> list[Path]:
    """Figures VI-1 to VI-4 as PNG files in ``out`` (time in seconds).

    VI-1 and VI-3 the command and output of each variant to 100 s, with the failure (25 s)
    and the redesign (75 s) marked; VI-2 the control influence b11 (continuous, 1/s²) as the
    LMS and the batch least squares estimate it; VI-4 sigma_c of both variants in % of
    2 y_amp.

    Parameters
    ----------
    out : Path
        Output folder.
    runs : dict, optional
        Variant name to :func:`run_vi_a` output.

    Returns
    -------
    list of Path
        The files written.
    """
    from equivsys.report.figures import save_figure, traces_figure
    from equivsys.report.units import PURE, label

    runs = runs or {n: run_vi_a(n) for n in VARIANTS}
    files = []
    t_label = label("t", "s")
    for fig_no, name in (("VI-1", "helicopter-failure"), ("VI-3", "helicopter-failure-batch-ls")):
        rec = runs[name]["record"]
        sel = rec.t <= 100.0
        fig = traces_figure(rec.t[sel], [("y_com (command)", rec.y_com[sel, 0]),
                                         ("y (attitude)", rec.y[sel, 0])],
                            xlabel=t_label, ylabel=label("output y", PURE),
                            title=f"fig {fig_no}: {name}", steps=["y_com (command)"],
                            marks=[(25.0, "power halved"), (75.0, "new compensator")])
        files.append(save_figure(fig, Path(out) / f"fig-{fig_no}.png"))
    tr = runs["helicopter-failure"]["controller"].trace
    tt = np.array(tr["t"])
    bt = np.array(runs["helicopter-failure-batch-ls"]["b11_batch"])
    fig = traces_figure(tt, [("actual", np.where(tt < 25.0, 2.0, 1.0)),
                             ("LMS estimate", np.asarray(tr["b11"])),
                             ("batch LS estimate", (bt[:, 0], bt[:, 1]))],
                        xlabel=t_label, ylabel=label("b11", "1/s²"),
                        title="fig VI-2: control-influence coefficient b11")
    files.append(save_figure(fig, Path(out) / "fig-VI-2.png"))
    traces = []
    for name in VARIANTS:
        rec = runs[name]["record"]
        sel = rec.t <= 100.0
        traces.append((name, (rec.t[sel], 100 * rec.merit["sigma_c"][sel])))
    fig = traces_figure(None, traces, xlabel=t_label, ylabel=label("sigma_c / (2 y_amp)", "%"),
                        title="fig VI-4: normalized command-following error since the last "
                              "change", hlines=[(10.0, "10 % goal")], ylim=(0.0, 50.0))
    files.append(save_figure(fig, Path(out) / "fig-VI-4.png"))
    return files
