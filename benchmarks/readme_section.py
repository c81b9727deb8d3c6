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
        As written by benchmarks/bench_kernels.py.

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
        v = v.get("default_threads", v)
        L.append(f"| {n} | {v['p50']:.3f} | {v['p99']:.3f} | {v.get('max', float('nan')):.3f} |")
    cl = data.get("closed_loop")
    if cl:
        L += ["", "Closed loop (`equivsys.sim.compiled`, issue 8 item 3): the samples between "
              "supervisor decisions run in one compiled kernel, bit-identical to the per-sample "
              "path (`Simulation(compiled=False)`; tests/sim/test_compiled.py). ns per sample, "
              "10^6-sample runs:", "",
              "| fixed compensator | compiled | per-sample Python | numpy augmented recursion |",
              "|---|---|---|---|"]
        for f in cl["fixed"]:
            L.append(f"| n = {f['n']} | {f['compiled_ns']:.0f} | {f['python_ns']:.0f} | "
                     f"{f['numpy_ns']:.0f} |")
        a = cl["adaptive"]
        L += ["", f"Adaptive `{a['scenario']}` configuration, decisions every "
              f"{a['decision_interval_s']:g} s, {a['samples']:.0e} samples: "
              f"{a['compiled_per_s']:.3g} samples/s compiled, {a['python_per_s']:.3g} "
              "per-sample (the quiet decision instants are evaluated in the kernel; the "
              "decisions that act, and their redesigns, run in Python)."]
        if cl.get("scenarios"):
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
