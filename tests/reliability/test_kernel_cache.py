"""The caches of compiled code run nothing planted: the generated kernel modules are compiled
from the generated source after their file's bytes were found equal to it, only in a private
directory of ours; numba's cache (whose index files are pickles) follows the same rules, and
there is no shared fallback in $TMPDIR.

These tests set EQUIVSYS_KERNEL_DIR and NUMBA_CACHE_DIR themselves (in subprocesses for
numba's, which is configured once per process)."""

import hashlib
import os
import stat
import subprocess
import sys
import tempfile
from pathlib import Path

import pytest

from equivsys import _cachedir
from equivsys._codegen import load_module

SRC = str(Path(__file__).resolve().parents[2] / "src")
ROOT = os.geteuid() == 0 if hasattr(os, "geteuid") else False


def _name(stem, src):
    return f"_equivsys_gen_{stem}_{hashlib.sha256(src.encode()).hexdigest()[:16]}"


def _src(tag):
    return f"VALUE = {tag!r}\n"


def test_planted_kernel_file_is_not_executed(tmp_path, monkeypatch):
    """Finding 4: the generated modules were imported from the cache by file name alone."""
    d = tmp_path / "kernels"
    d.mkdir(mode=0o700)
    monkeypatch.setenv("EQUIVSYS_KERNEL_DIR", str(d))
    src = _src("planted-file-test")
    path = d / (_name("t1", src) + ".py")
    marker = tmp_path / "pwned"
    path.write_text(f"open({str(marker)!r}, 'w').close()\nVALUE = 'planted'\n")
    path.chmod(0o600)
    mod = load_module("t1", src)
    assert mod.VALUE == "planted-file-test" and not marker.exists()
    assert path.read_text() == src  # rewritten with the generated source
    assert stat.S_IMODE(path.stat().st_mode) == 0o600


@pytest.mark.parametrize("how", ["group-writable", "world-writable", "foreign"])
def test_unsafe_kernel_dir_is_refused_and_tmpdir_is_never_used(tmp_path, monkeypatch, how):
    """Finding 4: with the cache directory unusable the modules went to the shared
    $TMPDIR/equivsys-kernels/, where anyone can plant a file with the expected name."""
    if how == "foreign" and not ROOT:
        pytest.skip("making a directory of another user needs root")
    d = tmp_path / "kernels"
    d.mkdir(mode=0o700)
    if how == "group-writable":
        d.chmod(0o770)
    elif how == "world-writable":
        d.chmod(0o777)
    else:
        os.chown(d, 65534, 65534)
    shared = tmp_path / "tmp"
    shared.mkdir()
    monkeypatch.setenv("EQUIVSYS_KERNEL_DIR", str(d))
    monkeypatch.setenv("TMPDIR", str(shared))
    monkeypatch.setattr(tempfile, "tempdir", None)
    src = _src(f"unsafe-{how}")
    planted = d / (_name("t2", src) + ".py")
    planted.write_text("VALUE = 'planted'\n")
    mod = load_module("t2", src)
    assert mod.VALUE == f"unsafe-{how}"
    assert getattr(mod, "__file__", None) is None  # compiled in memory
    assert planted.read_text() == "VALUE = 'planted'\n"  # left alone, never executed
    assert list(shared.iterdir()) == []
    assert _cachedir.unsafe_reason(str(d)) is not None


def test_planted_file_that_is_group_writable_is_replaced(tmp_path, monkeypatch):
    d = tmp_path / "kernels"
    d.mkdir(mode=0o700)
    monkeypatch.setenv("EQUIVSYS_KERNEL_DIR", str(d))
    src = _src("gw-file")
    path = d / (_name("t3", src) + ".py")
    path.write_text(src)  # the right bytes, but anyone in the group could change them
    path.chmod(0o664)
    assert load_module("t3", src).VALUE == "gw-file"
    assert stat.S_IMODE(path.stat().st_mode) == 0o600


def test_folder_above_writable_by_others_is_refused(tmp_path):
    top = tmp_path / "open"
    top.mkdir()
    top.chmod(0o777)  # writable by all, no sticky bit: anyone can swap "kernels"
    (top / "kernels").mkdir(mode=0o700)
    assert "a folder above it" in _cachedir.unsafe_reason(str(top / "kernels"))
    top.chmod(0o1777)  # like /tmp
    assert _cachedir.unsafe_reason(str(top / "kernels")) is None


def test_default_kernel_dir_is_created_private(tmp_path):
    d = _cachedir.private_dir(str(tmp_path / "a" / "kernels"))
    assert d is not None and stat.S_IMODE(os.stat(d).st_mode) == 0o700


def _numba_probe(env_extra, tmp_path):
    code = ("import warnings, sys\nwarnings.simplefilter('always')\nimport equivsys, numba\n"
            "from equivsys._cachedir import numba_cache_dir\n"
            "print(numba_cache_dir()); print(numba.config.CACHE_DIR)\n")
    env = {k: v for k, v in os.environ.items() if k not in ("NUMBA_CACHE_DIR",)}
    env.update({"PYTHONPATH": SRC, "XDG_CACHE_HOME": str(tmp_path / "xdg"), **env_extra})
    p = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, env=env,
                       timeout=300)
    assert p.returncode == 0, p.stderr
    ours, numbas = p.stdout.split()
    return ours, numbas, p.stderr


def test_numba_cache_defaults_to_a_private_per_user_dir(tmp_path):
    ours, numbas, _ = _numba_probe({"EQUIVSYS_KERNEL_DIR": str(tmp_path / "k")}, tmp_path)
    assert ours == numbas == os.path.realpath(tmp_path / "xdg" / "equivsys" / "numba")
    assert stat.S_IMODE(os.stat(ours).st_mode) == 0o700


@pytest.mark.parametrize("mode", [0o777, 0o775])
def test_unsafe_numba_cache_dir_is_refused(tmp_path, mode):
    """NUMBA_CACHE_DIR (pickled index files) follows the kernel directory's rules."""
    bad = tmp_path / "shared-numba"
    bad.mkdir()
    bad.chmod(mode)
    ours, numbas, err = _numba_probe({"NUMBA_CACHE_DIR": str(bad),
                                      "EQUIVSYS_KERNEL_DIR": str(tmp_path / "k")}, tmp_path)
    assert ours == numbas != str(bad)
    assert "NUMBA_CACHE_DIR" in err and "writable by group or others" in err
    assert list(bad.iterdir()) == []


def test_safe_numba_cache_dir_is_kept_and_doubtful_files_removed(tmp_path):
    good = tmp_path / "numba"
    good.mkdir(mode=0o755)
    pkg = Path(SRC) / "equivsys" / "sim"
    sub = good / _cachedir._numba_subdir(str(pkg))
    sub.mkdir(mode=0o755)
    planted = sub / "plants.plant_advance-1.py311.nbi"
    planted.write_bytes(b"not a real index")
    planted.chmod(0o666)  # writable by anyone: a pickle anyone could have written
    kept = sub / "plants.other-2.py311.nbi"
    kept.write_bytes(b"ours")
    kept.chmod(0o644)
    ours, numbas, _ = _numba_probe({"NUMBA_CACHE_DIR": str(good),
                                    "EQUIVSYS_KERNEL_DIR": str(tmp_path / "k")}, tmp_path)
    assert ours == numbas == str(good)
    assert not planted.exists() and kept.exists()
