"""Matplotlib figures of identification and closed-loop runs (figures III-1 to III-4,
III-17 to III-21, VI-5 to VI-18 style)."""

from __future__ import annotations

import io

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

__all__ = ["identification_figures", "closed_loop_figures", "window_figure", "chain_schematic"]


def _png(fig) -> bytes:
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=110, bbox_inches="tight")
    plt.close(fig)
    return buf.getvalue()


def identification_figures(result) -> dict[str, bytes]:
    """PNG figures of an identification run, keyed by name.

    ``signals`` (output and input, figs III-1/III-17/III-18 style) and ``parameters`` (each
    estimate against its exact ZOH value, figs III-2..III-4 / III-20, III-21 style).

    Parameters
    ----------
    result : Result
        From :func:`~equivsys.scenarios.run_scenario`.

    Returns
    -------
    dict of str to bytes
        Figure name to PNG content.
    """
    name = result.scenario.name if result.scenario else "run"
    figs = {}
    fig, axes = plt.subplots(2, 1, figsize=(8, 5), sharex=True)
    axes[0].plot(result.t, result.y, lw=1)
    if result.history is not None:
        axes[0].plot(result.t, result.history.y_pred, lw=0.8, ls="--")
        axes[0].legend(["y (measured)", "y^ (one-step prediction)"], fontsize=8)
    axes[0].set_ylabel("output y")
    axes[1].step(result.t, result.u, where="post", lw=1)
    axes[1].set_ylabel("input u")
    axes[1].set_xlabel("time, s")
    axes[0].set_title(f"{name}: output and input")
    figs["signals"] = _png(fig)

    h = result.history
    if h is None:
        return figs
    inc = result.truth_increment
    true_alpha = inc if inc is not None else result.truth.alpha
    alpha_label = "alpha_f" if inc is not None else "alpha"
    n_a = h.alpha.shape[1]
    beta_flat = h.beta.reshape(h.beta.shape[0], -1)
    true_beta = result.truth.beta.ravel() if result.truth.beta.shape == h.beta.shape[1:] else None
    n_plots = n_a + beta_flat.shape[1]
    cols = min(n_plots, 3)
    rows = int(np.ceil(n_plots / cols))
    fig, axes = plt.subplots(rows, cols, figsize=(4 * cols, 2.6 * rows), squeeze=False)
    panels = [(f"{alpha_label}_{i + 1}", h.alpha[:, i], true_alpha[i]) for i in range(n_a)]
    panels += [(f"beta_{i + 1}", beta_flat[:, i], None if true_beta is None else true_beta[i])
               for i in range(beta_flat.shape[1])]
    ref = (result.scenario.data.get("reference", {}) if result.scenario else {})
    for ax, (label, traj, truth) in zip(axes.ravel(), panels, strict=False):
        ax.plot(result.t, traj, lw=1, label="equivsys")
        if truth is not None:
            ax.axhline(truth, color="k", ls=":", lw=1, label="theory (exact ZOH)")
        key = f"thesis_{label.split('_')[0]}"
        if n_a == 1 and key in ref and isinstance(ref[key], int | float):
            ax.plot(result.t[-1], ref[key], "rx", label="thesis (Table 3.2)")
        ax.set_title(label, fontsize=9)
        ax.tick_params(labelsize=8)
    for ax in axes.ravel()[n_plots:]:
        ax.axis("off")
    axes[0, 0].legend(fontsize=7)
    fig.suptitle(f"{name}: parameter estimates", fontsize=10)
    fig.tight_layout()
    figs["parameters"] = _png(fig)
    return figs


def closed_loop_figures(result) -> dict[str, bytes]:
    """PNG figures of a closed-loop run (figs VI-1, VI-6..VI-18 style).

    ``response`` (command, plant and sensor outputs, and the control, with fault and
    supervisor events marked) and ``merit`` (sigma_c, sigma_I, sigma_LMS against time).

    Parameters
    ----------
    result : Result
        From :func:`~equivsys.scenarios.run_scenario` for a closed-loop scenario.

    Returns
    -------
    dict of str to bytes
        Figure name to PNG content.
    """
    rec = result.record
    name = result.scenario.name if result.scenario else "run"
    figs = {}
    fig, axes = plt.subplots(2, 1, figsize=(9, 5.5), sharex=True,
                             gridspec_kw={"height_ratios": [2, 1]})
    ax = axes[0]
    ax.step(rec.t, rec.y_com, where="post", color="k", lw=0.8, label="y_com")
    ax.plot(rec.t, rec.y_plant, lw=1.0, label="plant output")
    if not np.allclose(rec.y, rec.y_plant):
        ax.plot(rec.t, rec.y, lw=0.8, alpha=0.8, label="sensor output")
    ax.set_ylabel("output")
    ax.legend(fontsize=8, loc="upper right")
    ax.set_title(f"{name}: command following")
    axes[1].step(rec.t, rec.u, where="post", lw=0.9)
    axes[1].set_ylabel("control u")
    axes[1].set_xlabel("time")
    for ev in result.events:
        for a in axes:
            a.axvline(ev["t"], color="r", ls="--", lw=0.8)
        axes[0].annotate(ev.get("kind", "event"), (ev["t"], 0.95),
                         xycoords=("data", "axes fraction"), fontsize=7, color="r",
                         rotation=90, va="top")
    figs["response"] = _png(fig)

    fig, ax = plt.subplots(figsize=(9, 3))
    for key, label in (("sigma_c", "sigma_c (normalized)"), ("sigma_i", "sigma_I"),
                       ("sigma_lms", "sigma_LMS")):
        v = rec.merit[key]
        if np.any(v > 0):
            ax.plot(rec.t, v, lw=1, label=label)
    ax.set_xlabel("time")
    ax.set_ylabel("figure of merit")
    ax.legend(fontsize=8)
    ax.set_title(f"{name}: figures of merit (eqs 5.31-5.34)")
    figs["merit"] = _png(fig)
    return figs


def window_figure(result, t0: float, t1: float, title: str, output: str = "plant",
                  channel: int = 0) -> bytes:
    """Command and one output of a closed-loop run over ``[t0, t1)`` (figs VI-6 to VI-18).

    Parameters
    ----------
    result : Result
        From :func:`~equivsys.scenarios.run_scenario` for a closed-loop scenario.
    t0, t1 : float
        The time window, in the scenario's time unit.
    title : str
        Figure title (e.g. ``"fig VI-9: ..."``).
    output : {"plant", "sensor"}
        Which output to draw: the plant's or the one the sensor reports.
    channel : int
        Output channel (MIMO runs).

    Returns
    -------
    bytes
        PNG content; supervisor events inside the window are marked.

    Examples
    --------
    >>> from equivsys.scenarios import load_scenario, run_scenario
    >>> png = window_figure(run_scenario(load_scenario("first-order-demo")), 0.0, 5.0,
    ...                     "demo")  # doctest: +SKIP
    """
    if output not in ("plant", "sensor"):
        raise ValueError(f"output: expected 'plant' or 'sensor', got {output!r}")
    if not t1 > t0:
        raise ValueError(f"t1: expected a value above t0 = {t0}, got {t1}")
    rec = result.record
    sel = (rec.t >= t0) & (rec.t < t1)
    y = rec.y_plant if output == "plant" else rec.y
    fig, ax = plt.subplots(figsize=(8, 3.2))
    ax.step(rec.t[sel], rec.y_com[sel, channel], where="post", color="k", lw=0.8,
            label="y_com")
    ax.plot(rec.t[sel], y[sel, channel], lw=1.0, label=f"{output} output")
    for ev in result.events:
        if t0 <= ev["t"] < t1:
            ax.axvline(ev["t"], color="r", ls="--", lw=0.8)
            ax.annotate(ev.get("kind", "event"), (ev["t"], 0.95), fontsize=7, color="r",
                        xycoords=("data", "axes fraction"), rotation=90, va="top")
    ax.set_xlabel("time")
    ax.set_ylabel("output")
    ax.set_title(title, fontsize=10)
    ax.legend(fontsize=8, loc="upper right")
    return _png(fig)


def chain_schematic(masses, actuators, title: str) -> bytes:
    """Masses in a line joined by springs, actuated and sensed masses marked (fig VI-5).

    Parameters
    ----------
    masses : sequence of float
        Masses, in units of the first.
    actuators : sequence of int
        1-based indices of the masses with a collocated actuator/sensor pair.
    title : str
        Figure title.

    Returns
    -------
    bytes
        PNG content.

    Examples
    --------
    >>> png = chain_schematic([1.0, 0.716, 2.817], [2], "fig VI-5")
    >>> png[:4] == bytes([0x89]) + b"PNG"
    True
    """
    fig, ax = plt.subplots(figsize=(7, 2.2))
    x = 0.0
    centres = []
    for i, m in enumerate(masses):
        w = 0.6 + 0.25 * np.sqrt(m)
        ax.add_patch(plt.Rectangle((x, 0.0), w, w, fill=False, lw=1.5))
        ax.text(x + w / 2, w / 2, f"m{i + 1}\n{m:g}", ha="center", va="center", fontsize=9)
        centres.append((x + w / 2, w))
        if i < len(masses) - 1:  # zigzag spring to the next mass
            xs = np.linspace(x + w, x + w + 1.0, 13)
            ys = 0.3 + 0.08 * np.r_[0, np.tile([1, -1], 5), 1, 0][:13]
            ax.plot(xs, ys, "k", lw=1)
            ax.text(x + w + 0.5, 0.48, f"k{i + 1}", ha="center", fontsize=8)
        x += w + 1.0
    for j in actuators:
        cx, top = centres[j - 1]
        ax.annotate("", (cx, top), (cx, top + 0.5), arrowprops={"arrowstyle": "->"})
        ax.text(cx, top + 0.55, f"u, y at m{j}", ha="center", fontsize=8)
    ax.set_xlim(-0.2, x)
    ax.set_ylim(-0.2, 2.0)
    ax.set_aspect("equal")
    ax.axis("off")
    ax.set_title(title, fontsize=10)
    return _png(fig)
