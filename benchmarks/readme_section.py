"""Print the README's performance section generated from benchmarks/results.json."""

from __future__ import annotations

import json
import sys
from pathlib import Path


def section(data: dict) -> str:
    """Markdown performance section for ``data`` (the content of results.json).

    Parameters
    ----------
    data : dict
        As written by the benchmarks/bench_*.py modules.

    Returns
    -------
    str
        Markdown text.
    """
    mc = data["machine"]
    L = ["## Performance", "",
         f"Measured by `make bench` on {mc['cpu']} ({mc['cores']} cores, load average "
         f"{mc['loadavg'][0]:.2f}), numpy {mc['numpy']}, numba {mc['numba']}, {mc['time']}.", "",
         "LMS whole-record kernel, ns per sample (C reference: `gcc -O3 -march=native`, fixed "
         "sizes, same work, built in the same run, with and without the parameter history; "
         "`LMS.run()` on a fresh default filter, divergence check on):", "",
         "| (n, m, r) | equivsys kernel | `LMS.run()` | `run(history=\"none\")` | C reference "
         "| C, no history | kernel / C | none / C no history | numpy loop | padasip |",
         "|---|---|---|---|---|---|---|---|---|---|"]
    for k in data["kernels"]:
        pa = "–" if k["padasip_ns"] != k["padasip_ns"] else f"{k['padasip_ns']:.0f}"
        none = k.get("run_none_ns", float("nan"))
        cnh = k.get("c_nohist_ns", float("nan"))
        L.append(f"| {tuple(k['size'])} | {k['kernel_ns']:.1f} | {k['run_ns']:.1f} | "
                 f"{none:.1f} | {k['c_ns']:.1f} | {cnh:.1f} | {k['ratio_c']:.2f} | "
                 f"{none / cnh:.2f} | {k['numpy_ns']:.0f} | {pa} |")
    b = data["batch"]
    L += ["", f"Batch engine (`equivsys.identify.run_batch`), {b['filters']} (2,1,1) filters × "
          f"{b['samples']} samples on {b['threads']} threads: {b['filter_samples_per_s']:.3g} "
          f"filter-samples/s, {b['fraction_of_ceiling']:.0%} of the memory-read ceiling "
          f"({b['ceiling_filter_samples_per_s']:.3g}, {b['read_bandwidth_GBps']:.1f} GB/s) "
          "measured in the same run.", ""]
    u = ", ".join(f"{tuple(x['size'])}: {x['ns'] / 1e3:.2f} µs"
                  + (f" (lists {x['lists_ns'] / x['ns']:.2f} x)" if "lists_ns" in x else "")
                  for x in data["update"])
    L += [f"Streaming `update()` per call, float64 arrays (Python lists, ratio to arrays): {u}.",
          "",
          "Redesign (realize + K + C + F), ms, over 200 calls:", "",
          "| n | p50 | p99 | max |", "|---|---|---|---|"]
    for n, v in data["redesign_ms"].items():
        L.append(f"| {n} | {v['p50']:.3f} | {v['p99']:.3f} | {v['max']:.3f} |")
    ctl = data.get("controller")
    if ctl:
        L += ["", "Adaptive controller (`benchmarks/bench_controller.py`): "
              "`AdaptiveController.step()` between decisions against one `LMS.update()` "
              "of the identifier's size, µs per call "
              "(target: at most 5 x):", "",
              "| scenario | `step()` | `LMS.update()` | ratio |", "|---|---|---|---|"]
        for name, v in ctl["step"].items():
            L.append(f"| {name} | {v['step_us']:.2f} | {v['update_us']:.2f} | "
                     f"{v['ratio']:.2f} |")
        lp = ctl["loop"]
        L += ["", "Compiled closed loop (`equivsys.sim.compiled`), ns per sample, against commit "
              f"{lp['baseline_commit']} (the design before the controller's state moved into its "
              "compiled arrays), both built and timed in the same run in alternating rounds "
              "(target: ratio at most 1.1):", "",
              "| case | this tree | baseline | ratio |", "|---|---|---|---|"]
        for key, label in (("fixed_2", "fixed compensator, n = 2"),
                           ("fixed_6", "fixed compensator, n = 6"),
                           ("adaptive", "adaptive `spacecraft-model-building`")):
            L.append(f"| {label} | {lp['this'][key]:.1f} | {lp['baseline'][key]:.1f} | "
                     f"{lp['ratio'][key]:.2f} |")
    cl = data.get("closed_loop")
    if cl and cl.get("fixed"):
        L += ["", "The same loop three ways (`benchmarks/bench_sim.py`), ns per sample, "
              "10^6 samples: compiled, per sample in Python "
              "(`Simulation(compiled=False)`, bit-identical), and "
              "numpy's augmented recursion:", "",
              "| fixed compensator | compiled | per-sample Python | numpy augmented recursion |",
              "|---|---|---|---|"]
        for f in cl["fixed"]:
            L.append(f"| n = {f['n']} | {f['compiled_ns']:.0f} | {f['python_ns']:.0f} | "
                     f"{f['numpy_ns']:.0f} |")
    if cl and cl.get("scenarios"):
        L += ["", "Every closed-loop scenario (`run_scenario`, best of 3, set-up included):",
              "", "| scenario | samples | samples/s | run s |", "|---|---|---|---|"]
        for sc in cl["scenarios"]:
            L.append(f"| {sc['scenario']} | {sc['samples']} | {sc['samples_per_s']:.0f} | "
                     f"{sc['run_s']:.3f} |")
    j = data["jit"]
    L += ["", f"JIT: first call in a fresh process {j['cold_s']:.2f} s cold, "
          f"{j['cached_s']:.2f} s with the on-disk kernel cache."]
    return "\n".join(L) + "\n"


if __name__ == "__main__":
    path = Path(sys.argv[1]) if len(sys.argv) > 1 else Path(__file__).with_name("results.json")
    print(section(json.loads(path.read_text())))
