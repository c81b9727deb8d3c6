"""Private per-user directories for compiled code: the generated kernels and numba's cache.

Both hold files that end up executed: the generated kernel modules are Python source, and
numba's cache index and data files are pickles. The rules, for both:

* the directory is per user, ``$XDG_CACHE_HOME/equivsys/`` (default ``~/.cache/equivsys/``),
  created 0700, unless ``$EQUIVSYS_KERNEL_DIR`` / ``$NUMBA_CACHE_DIR`` name another one;
* a directory is refused when it (or, after resolving symbolic links, a folder above it) is
  owned by another user or writable by group or others -- a folder above may be
  world-writable only with the sticky bit, as ``/tmp`` is -- or when it is not a directory;
* a file inside is refused (removed, so that it is compiled anew) when it is not a regular
  file of ours or is writable by group or others;
* there is no shared fallback: when no safe directory is available, the kernels are compiled
  in memory and numba caches in a fresh private directory of this process only (made by
  :func:`tempfile.mkdtemp`, removed at exit).

:func:`configure_numba` applies them to numba's cache before the first compiled function of
equivsys is defined (``import equivsys`` calls it).
"""

from __future__ import annotations

import atexit
import hashlib
import os
import shutil
import stat
import tempfile
import warnings

__all__ = ["cache_root", "kernel_dir", "unsafe_reason", "private_dir", "safe_file",
           "configure_numba", "numba_cache_dir"]

_WRITABLE_BY_OTHERS = stat.S_IWGRP | stat.S_IWOTH


def _uid() -> int | None:
    return os.geteuid() if hasattr(os, "geteuid") else None


def cache_root() -> str:
    """``$XDG_CACHE_HOME/equivsys`` (default ``~/.cache/equivsys``).

    Returns
    -------
    str
        The path (not necessarily existing yet).

    Examples
    --------
    >>> cache_root().endswith("equivsys")
    True
    """
    base = os.environ.get("XDG_CACHE_HOME") or os.path.join(os.path.expanduser("~"), ".cache")
    return os.path.join(base, "equivsys")


def unsafe_reason(path: str) -> str | None:
    """Why the existing directory ``path`` is not safe for code we execute (None: safe).

    Parameters
    ----------
    path : str
        A directory.

    Returns
    -------
    str or None
        The reason, or None when it is a directory of ours, not writable by group or others,
        below folders that are ours or root's and not writable by others (or sticky).

    Examples
    --------
    >>> import tempfile
    >>> unsafe_reason(tempfile.mkdtemp()) is None
    True
    """
    uid = _uid()
    real = os.path.realpath(path)
    try:
        st = os.lstat(real)
    except OSError as exc:
        return f"cannot be read ({exc.strerror})"
    if not stat.S_ISDIR(st.st_mode):
        return "is not a directory"
    if uid is not None and st.st_uid != uid:
        return "is owned by another user"
    if st.st_mode & _WRITABLE_BY_OTHERS:
        return "is writable by group or others"
    parent = os.path.dirname(real)
    while True:
        try:
            st = os.stat(parent)
        except OSError as exc:  # pragma: no cover - an ancestor we cannot see
            return f"{parent} cannot be read ({exc.strerror})"
        if uid is not None and st.st_uid not in (uid, 0):
            return f"{parent}, a folder above it, is owned by another user"
        if st.st_mode & _WRITABLE_BY_OTHERS and not st.st_mode & stat.S_ISVTX:
            return f"{parent}, a folder above it, is writable by group or others"
        up = os.path.dirname(parent)
        if up == parent:
            return None
        parent = up


def private_dir(path: str) -> str | None:
    """Create ``path`` (mode 0700) if missing; its resolved path when safe, else None.

    Parameters
    ----------
    path : str
        The directory.

    Returns
    -------
    str or None
        The real path to use from now on (so that a symbolic link changed later cannot
        redirect it), or None when :func:`unsafe_reason` refuses it.

    Examples
    --------
    >>> import os, tempfile
    >>> d = private_dir(os.path.join(tempfile.mkdtemp(), "k"))
    >>> oct(os.stat(d).st_mode & 0o777)
    '0o700'
    """
    try:
        os.makedirs(path, mode=0o700, exist_ok=True)
    except OSError:
        return None
    return None if unsafe_reason(path) else os.path.realpath(path)


def safe_file(path: str) -> bool:
    """Whether ``path`` is a regular file of ours, not writable by group or others.

    Parameters
    ----------
    path : str
        The file (not followed if it is a symbolic link).

    Returns
    -------
    bool
        True when it may be used.

    Examples
    --------
    >>> import os, tempfile
    >>> fd, p = tempfile.mkstemp(); os.close(fd)
    >>> safe_file(p), (os.chmod(p, 0o666), safe_file(p))[1]
    (True, False)
    """
    try:
        st = os.lstat(path)
    except OSError:
        return False
    uid = _uid()
    if not stat.S_ISREG(st.st_mode) or (uid is not None and st.st_uid != uid):
        return False
    return not st.st_mode & _WRITABLE_BY_OTHERS


def _numba_subdir(source_dir: str) -> str:
    """The folder numba's user-provided cache locator uses for sources in ``source_dir``."""
    source_dir = os.path.abspath(source_dir)
    digest = hashlib.sha1(source_dir.encode()).hexdigest()
    return f"{os.path.basename(source_dir)}_{digest}"


def _clean(folder: str) -> bool:
    """Make ``folder`` (inside a safe directory) private: a doubtful entry is removed."""
    try:
        st = os.lstat(folder)
    except FileNotFoundError:
        try:
            os.mkdir(folder, 0o700)
            return True
        except OSError:
            return False
    except OSError:
        return False
    uid = _uid()
    if (not stat.S_ISDIR(st.st_mode) or (uid is not None and st.st_uid != uid)
            or st.st_mode & _WRITABLE_BY_OTHERS):
        try:  # regenerate: numba compiles again into a private folder
            if stat.S_ISDIR(st.st_mode):
                shutil.rmtree(folder)
            else:
                os.unlink(folder)
            os.mkdir(folder, 0o700)
        except OSError:
            return False
        return True
    try:
        names = os.listdir(folder)
    except OSError:
        return False
    for name in names:
        p = os.path.join(folder, name)
        if not safe_file(p):
            try:
                if os.path.isdir(p) and not os.path.islink(p):
                    shutil.rmtree(p)
                else:
                    os.unlink(p)
            except OSError:
                return False
    return True


_STATE: dict = {}


def _source_dirs() -> list[str]:
    """The folders of equivsys's compiled sources: the package's and the kernel directory."""
    pkg = os.path.dirname(os.path.abspath(__file__))
    dirs = [root for root, _, files in os.walk(pkg) if any(f.endswith(".py") for f in files)]
    kd = private_dir(kernel_dir())
    if kd is not None:
        dirs.append(kd)
    return dirs


def kernel_dir() -> str:
    """Directory of the generated kernel sources.

    ``$EQUIVSYS_KERNEL_DIR`` when set, else ``cache_root()/kernels``
    (``~/.cache/equivsys/kernels`` by default).

    Returns
    -------
    str
        The path (not necessarily existing yet).

    Examples
    --------
    >>> kernel_dir().endswith("kernels")
    True
    """
    return os.environ.get("EQUIVSYS_KERNEL_DIR") or os.path.join(cache_root(), "kernels")


def numba_cache_dir() -> str | None:
    """The directory numba caches equivsys's compiled functions in (after
    :func:`configure_numba`), or None before.

    Returns
    -------
    str or None
        The path.

    Examples
    --------
    >>> import equivsys
    >>> numba_cache_dir() is not None
    True
    """
    return _STATE.get("dir")


def configure_numba() -> str:
    """Point numba's cache at a safe private directory (see the module docstring).

    ``$NUMBA_CACHE_DIR`` is kept when it is safe; otherwise (with a RuntimeWarning that says
    why) equivsys's own ``cache_root()/numba`` is used, or, when that is not safe either, a
    fresh private directory of this process. The choice is written to ``NUMBA_CACHE_DIR``
    (numba and child processes read it there) and to ``numba.config.CACHE_DIR`` when numba is
    already imported. The folders numba will use for equivsys's sources are created 0700, and
    a doubtful file in them is removed.

    Returns
    -------
    str
        The directory in use.

    Examples
    --------
    >>> import os
    >>> configure_numba() == os.environ["NUMBA_CACHE_DIR"]
    True
    """
    import sys

    requested = os.environ.get("NUMBA_CACHE_DIR") or ""
    if _STATE.get("dir") is not None and requested == _STATE["dir"]:
        return _STATE["dir"]
    chosen = None
    if requested:
        try:
            os.makedirs(requested, mode=0o700, exist_ok=True)
        except OSError:
            pass
        reason = unsafe_reason(requested)
        if reason is None:
            chosen = os.path.realpath(requested)
    if chosen is None:
        chosen = private_dir(os.path.join(cache_root(), "numba"))
        if requested:
            warnings.warn(f"NUMBA_CACHE_DIR={requested}: {reason}; equivsys caches its "
                          f"compiled code in {chosen or 'a private temporary folder'} instead",
                          RuntimeWarning, stacklevel=2)
    if chosen is not None:
        for d in _source_dirs():
            if not _clean(os.path.join(chosen, _numba_subdir(d))):
                chosen = None
                break
    if chosen is None:
        chosen = tempfile.mkdtemp(prefix="equivsys-numba-")
        atexit.register(shutil.rmtree, chosen, ignore_errors=True)
    os.environ["NUMBA_CACHE_DIR"] = chosen
    config = sys.modules.get("numba.core.config")
    if config is not None:
        setattr(config, "CACHE_DIR", chosen)  # noqa: B010 - numba's config module
    _STATE["dir"] = chosen
    return chosen
