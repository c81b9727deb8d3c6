"""`make bench` modules import and expose run() (no timing here: timing belongs to make bench)."""

import importlib.util
from pathlib import Path

import pytest

BENCH = Path(__file__).resolve().parents[1] / "benchmarks"


@pytest.fixture(autouse=True)
def _bench_on_path(monkeypatch):
    """benchmarks/ on sys.path, as when benchmarks/run.py is the script (results_store)."""
    monkeypatch.syspath_prepend(str(BENCH))


@pytest.mark.parametrize("path", sorted(BENCH.glob("bench_*.py")), ids=lambda p: p.stem)
def test_benchmark_module_imports(path):
    spec = importlib.util.spec_from_file_location(path.stem, path)
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    assert callable(mod.run)


def test_numpy_baseline_loop_agrees_with_lms():
    """The numpy per-step baseline of bench_kernels computes eqs 2.38/2.40 like the kernel."""
    import numpy as np

    from equivsys.identify import LMS

    spec = importlib.util.spec_from_file_location("bk", BENCH / "bench_kernels.py")
    bk = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(bk)
    rng = np.random.default_rng(0)
    Y, U = rng.standard_normal((200, 2)), rng.standard_normal((200, 2))
    a, b = bk.numpy_lms_loop(Y, U, 2, 1e-3)
    f = LMS(2, 2, 2, mu=1e-3)
    f.run(Y, U)
    np.testing.assert_allclose(f.alpha, a, rtol=1e-10)
    np.testing.assert_allclose(f.beta, b, rtol=1e-10)
