"""Which compiled form a filter runs: the size-specialized kernel or the generic one.

Every identifier has two compiled forms that evaluate the same operations in the same order
and so give the same numbers bit for bit (tests/identify/test_kernels_specialized.py,
tests/identify/test_rls.py):

* the **size-specialized** form: code generated for one size (straight-line code, every weight
  and stored regressor a local scalar): the LMS/IMLMS kernels of
  :func:`equivsys.identify._lms_generated.lms_kernels` and RLS's straight-line form
  (:func:`equivsys.identify._rls_kernels.rls_kernels`). It saves tens of ns per sample, but
  each new size costs a compilation of seconds;
* the **generic** form: LMS/IMLMS's loops over any size, compiled once for all sizes
  (:func:`equivsys.identify._kernels.lms_run`), and RLS's loop form, which compiles several
  times faster than the straight-line form of the same size.

The rule (docs/performance.md, "Which kernel"): a filter uses the size-specialized form

* in ``run()``, when the record has at least :data:`LMS_RUN_MIN` samples (RLS:
  :data:`RLS_RUN_MIN`), the length at which the time saved repays the compilation (compile
  seconds / seconds saved per sample, measured by ``make bench``, benchmarks/bench_kernels.py);
* in ``update()``, once the filter has processed :data:`LMS_STEP_MIN` (RLS:
  :data:`RLS_STEP_MIN`) streaming samples; the two forms keep the same packed buffer, so the
  switch mid-stream changes no number;
* from the start, when that kernel is already compiled in this process or cached on disk
  (numba's cache of the generated module), since it then costs nothing to load;

and the generic form otherwise.
"""

from __future__ import annotations

import glob
import os
import types
from collections.abc import Callable
from typing import Any

from equivsys._cachedir import kernel_dir
from equivsys._codegen import loaded_module, module_name

# The thresholds: compile CPU seconds of the specialized form (beyond the generic one) / CPU
# seconds it saves per sample, measured by ``make bench`` (benchmarks/bench_kernels.py,
# "specialized kernel or generic") on a shared 2-core x86-64 machine, rounded: LMS
# (n, m, r) = (4, 2, 2) 3.5 s / 290 ns per run() sample (331 against 39 ns) = 1.2e7 and
# 3.5 s / 630 ns per update() call = 5.5e6; RLS (2, 2, 2) 6.6 s / 170 ns per run() sample
# (263 against 94 ns) = 3.9e7 and 6.6 s / 180 ns per update() = 3.6e7.

#: Record length (samples) from which LMS/IMLMS ``run()`` compiles the size-specialized kernel.
LMS_RUN_MIN = 10_000_000
#: Streaming samples after which LMS/IMLMS ``update()`` switches to the specialized step.
LMS_STEP_MIN = 5_000_000
#: Record length from which RLS ``run()`` compiles the straight-line form.
RLS_RUN_MIN = 40_000_000
#: Streaming samples after which RLS ``update()`` switches to the straight-line step.
RLS_STEP_MIN = 40_000_000

#: Forced choices (tests, benchmarks); "auto" is the rule above.
KINDS = ("auto", "specialized", "generic")


def _dummy() -> None:  # pragma: no cover - a function object for numba's cache locators
    pass


def _on_disk(name: str, func: str) -> bool:
    """Whether numba's cache holds an index for function ``func`` of generated module
    ``name`` (the module's file in :func:`~equivsys._codegen.kernel_dir`)."""
    path = os.path.join(kernel_dir(), name + ".py")
    if not os.path.isfile(path):
        return False
    try:
        from numba.core.caching import CacheImpl

        for cls in CacheImpl._locator_classes:
            loc = cls.from_function(_dummy, path)  # type: ignore[attr-defined]
            if loc is not None:
                pattern = os.path.join(glob.escape(loc.get_cache_path()), f"{name}.{func}-*.nbi")
                return bool(glob.glob(pattern))
    except Exception:  # noqa: BLE001 - any failure of the look-up: treat as not cached
        return False
    return False


def ready(stem: str, src: str, func: str) -> bool:
    """Whether function ``func`` of the generated module of ``src`` is compiled in this process
    or cached on disk (then it costs no compilation)."""
    mod: types.ModuleType | None = loaded_module(stem, src)
    if mod is not None and getattr(mod, func).signatures:
        return True
    return _on_disk(module_name(stem, src), func)


def use_specialized(samples: int, threshold: int, is_ready: bool) -> bool:
    """The rule: the specialized form when ``samples`` reach ``threshold`` or it is ready."""
    return is_ready or samples >= threshold


class KernelChoice:
    """The compiled forms of one filter's sizes, chosen by the rule or forced.

    ``kernels(specialize)`` gives ``(run, step)`` of the specialized (True) or generic form,
    ``specializable`` says whether the sizes have a specialized form, ``ready(func)`` whether
    its ``func`` (``"run"``/``"step"``) costs no compilation; ``run_min`` and ``step_min`` are
    the thresholds of the rule; ``kind`` one of :data:`KINDS`.
    """

    def __init__(self, kernels: Callable[[bool], tuple[Any, Any]], specializable: bool,
                 ready: Callable[[str], bool], run_min: int, step_min: int,
                 kind: str = "auto") -> None:
        if kind not in KINDS:
            raise ValueError(f"kind: expected one of {KINDS}, got {kind!r}")
        self.kernels, self.specializable, self.ready = kernels, specializable, ready
        self.run_min, self.step_min, self.kind = run_min, max(int(step_min), 1), kind

    def _forced(self) -> bool | None:
        return None if self.kind == "auto" else self.kind == "specialized"

    def run_kernel(self, N: int) -> Any:
        """The record loop for a record of N samples."""
        spec = self._forced()
        if spec is None:
            spec = self.specializable and use_specialized(N, self.run_min, self.ready("run"))
        return self.kernels(spec)[0]

    def first_step(self) -> tuple[Any, int]:
        """The streaming step to start with, and the number of updates after which to switch
        to :meth:`specialized_step` (0: never)."""
        spec = self._forced()
        if spec is not None:
            return self.kernels(spec)[1], 0
        spec = self.specializable and use_specialized(0, self.step_min, self.ready("step"))
        return self.kernels(spec)[1], 0 if spec or not self.specializable else self.step_min

    def specialized_step(self) -> Any:
        """The specialized streaming step (the same buffer layout as the generic one)."""
        return self.kernels(True)[1]
