"""The wheel: built from this tree, installed into a fresh virtual environment (system site
packages, ``--no-deps``, no downloads), it carries its metadata, data files and ``py.typed``,
and ``equivsys list`` and the README's Python examples run from that environment."""

import os
import re
import site
import subprocess
import sys
import sysconfig
import zipfile
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]


def readme_examples() -> list[str]:
    text = (ROOT / "README.md").read_text(encoding="utf-8")
    return re.findall(r"```python\n(.*?)```", text, re.S)


def test_readme_has_python_examples():
    assert len(readme_examples()) >= 2


@pytest.fixture(scope="module")
def wheel(tmp_path_factory):
    pytest.importorskip("hatchling", reason="make test installs it (the [dev] extra)")
    dist = tmp_path_factory.mktemp("dist")
    subprocess.run([sys.executable, "-m", "pip", "wheel", "--no-deps", "--no-index",
                    "--no-build-isolation", "--quiet", "-w", str(dist), str(ROOT)],
                   check=True, timeout=600)
    (whl,) = dist.glob("equivsys-*.whl")
    return whl


def test_wheel_carries_metadata_data_and_type_marker(wheel):
    with zipfile.ZipFile(wheel) as z:
        names = set(z.namelist())
        meta_name = next(n for n in names if n.endswith(".dist-info/METADATA"))
        meta = z.read(meta_name).decode()
    assert "equivsys/py.typed" in names
    assert "equivsys/scenarios/first-order-demo.toml" in names
    assert any(n.endswith("dist-info/licenses/LICENSE") for n in names)
    assert "License-Expression: BSD-3-Clause" in meta
    assert "Classifier: Typing :: Typed" in meta and "Project-URL: Documentation" in meta
    for extra in ("interop", "dask", "docs", "dev"):
        assert f"Provides-Extra: {extra}" in meta
    assert re.search(r"Requires-Dist: control>=0\.10\.1; extra == ['\"]interop['\"]", meta)


@pytest.fixture(scope="module")
def venv(wheel, tmp_path_factory):
    env_dir = tmp_path_factory.mktemp("venv") / "v"
    subprocess.run([sys.executable, "-m", "venv", "--system-site-packages", str(env_dir)],
                   check=True, timeout=600)
    py = env_dir / "bin" / "python"
    # the dependencies come from the environment running the tests (no downloads): its
    # site-packages go on the new environment's path, after the environment's own
    purelib = subprocess.run([str(py), "-c", "import sysconfig; print(sysconfig.get_paths()"
                              "['purelib'])"], capture_output=True, text=True,
                             check=True).stdout.strip()
    here = {sysconfig.get_paths()["purelib"], sysconfig.get_paths()["platlib"],
            *site.getsitepackages()}
    Path(purelib, "_equivsys_test_deps.pth").write_text("\n".join(sorted(here)) + "\n")
    subprocess.run([str(py), "-m", "pip", "install", "--no-deps", "--no-index", "--quiet",
                    str(wheel)], check=True, timeout=600)
    return env_dir


def clean_env(tmp: Path) -> dict:
    """The test session's environment without its import paths. The generated kernels and
    numba's cache are the session's own (a kernel is a file named by its source's digest;
    compiling them all again is what made this test slow); the package's own functions are
    cached under their new paths, so they compile afresh from the new environment."""
    from equivsys._codegen import kernel_dir

    env = {k: v for k, v in os.environ.items() if k not in ("PYTHONPATH", "PYTHONHOME")}
    env["EQUIVSYS_KERNEL_DIR"] = str(kernel_dir())
    env["MPLBACKEND"] = "Agg"
    return env


def test_installed_package_comes_from_the_new_environment(venv, tmp_path):
    out = subprocess.run([str(venv / "bin" / "python"), "-c",
                          "import equivsys; print(equivsys.__file__)"], cwd=tmp_path,
                         capture_output=True, text=True, check=True, env=clean_env(tmp_path))
    assert out.stdout.strip().startswith(str(venv)), out.stdout


def test_equivsys_list_runs_from_the_new_environment(venv, tmp_path):
    p = subprocess.run([str(venv / "bin" / "equivsys"), "list"], cwd=tmp_path,
                       capture_output=True, text=True, env=clean_env(tmp_path), timeout=600)
    assert p.returncode == 0, p.stderr
    assert "first-order-demo" in p.stdout and "chapter-6" in p.stdout
    assert "phase-gain" in p.stdout


@pytest.mark.parametrize("index", range(len(readme_examples())))
def test_readme_example_runs_from_the_new_environment(venv, tmp_path, index):
    code = readme_examples()[index]
    p = subprocess.run([str(venv / "bin" / "python"), "-c", code], cwd=tmp_path,
                       capture_output=True, text=True, env=clean_env(tmp_path), timeout=900)
    assert p.returncode == 0, p.stderr
    assert p.stdout.strip()
