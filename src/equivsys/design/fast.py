"""Redesign path (realize + K + C + F) with single-threaded BLAS (issue 8 item 4).

On small matrices a multi-threaded OpenBLAS can stall (thread wake-up and spinning cost far more
than the arithmetic, ~8 ms per design with two threads on two cores). :func:`redesign` runs the
partitioned-linear realization (chapter IV) and :func:`~equivsys.design.design_compensator`
(chapter V) with the BLAS limited to one thread, via ``threadpoolctl`` when it is installed and
otherwise through OpenBLAS's own ``*_set_num_threads`` entry points (found in the loaded shared
libraries). The arithmetic is unchanged, so the results equal the unrestricted ones
(tests/design/test_fast.py).
"""

from __future__ import annotations

import contextlib
import ctypes
import threading

__all__ = ["single_thread_blas", "redesign"]

_LOCK = threading.Lock()
_SETTERS: list | None = None


def _openblas_setters() -> list:
    """``(get, set)`` ctypes pairs of every loaded OpenBLAS (numpy's and scipy's)."""
    global _SETTERS
    if _SETTERS is not None:
        return _SETTERS
    found, seen = [], set()
    try:
        with open("/proc/self/maps") as fh:
            paths = {ln.split()[-1] for ln in fh if "openblas" in ln.lower() and "/" in ln}
    except OSError:
        paths = set()
    for path in sorted(paths):
        if path in seen:
            continue
        seen.add(path)
        try:
            lib = ctypes.CDLL(path)
        except OSError:
            continue
        for pre in ("openblas", "scipy_openblas", "scipy_openblas64_"):
            for suf in ("", "64_"):
                try:
                    get = getattr(lib, f"{pre}_get_num_threads{suf}")
                    put = getattr(lib, f"{pre}_set_num_threads{suf}")
                except AttributeError:
                    continue
                get.restype = ctypes.c_int
                found.append((get, put))
                break
            else:
                continue
            break
    _SETTERS = found
    return found


_CONTROLLER: list = []


def _threadpool_controller():
    if not _CONTROLLER:
        try:
            from threadpoolctl import ThreadpoolController
        except ImportError:
            _CONTROLLER.append(None)
        else:
            _CONTROLLER.append(ThreadpoolController())
    return _CONTROLLER[0]


@contextlib.contextmanager
def single_thread_blas():
    """Context manager limiting the BLAS to one thread (restored on exit).

    Yields
    ------
    None

    Examples
    --------
    >>> import numpy as np
    >>> with single_thread_blas():
    ...     x = np.linalg.solve(np.eye(3), np.ones(3))
    >>> x.tolist()
    [1.0, 1.0, 1.0]
    """
    controller = _threadpool_controller()
    if controller is not None:
        # the controller (the scan of the loaded BLAS libraries) is made once, not per call
        with controller.limit(limits=1, user_api="blas"):
            yield
        return
    with _LOCK:
        setters = _openblas_setters()
        old = [get() for get, _ in setters]
        for _, put in setters:
            put(1)
    try:
        yield
    finally:
        with _LOCK:
            for (_, put), n in zip(setters, old, strict=True):
                put(n)


def redesign(model, rho_filter: float, rho_regulator: float, *, method="partitioned-linear",
             realize_options=None, **design_options):
    """Realize an identified model and design its compensator, BLAS single-threaded.

    Parameters
    ----------
    model : ArmaModel
        Identified model (z domain).
    rho_filter : float
        Kalman process-noise intensity ``rho_K`` (see :func:`design_compensator`).
    rho_regulator : float
        Regulator output weight ``rho_C``.
    method : str
        Realization method of :func:`equivsys.realize.realize`.
    realize_options : dict, optional
        Extra options for :func:`equivsys.realize.realize`.
    **design_options
        Keyword options of :func:`design_compensator` (``Q``, ``Qu``, ``noise_states``, ...).

    Returns
    -------
    tuple
        ``(realization, compensator)``, identical to calling ``realize`` and
        ``design_compensator`` directly.

    Examples
    --------
    >>> from equivsys import ArmaModel
    >>> rz, comp = redesign(ArmaModel([1.2, -0.35], [[[1.0]], [[0.5]]]), 1e3, 10.0)
    >>> comp.C.shape, comp.K.shape
    ((1, 2), (2, 1))
    """
    from equivsys.design.synthesis import design_compensator
    from equivsys.realize import realize

    with single_thread_blas():
        rz = realize(model, method=method, **(realize_options or {}))
        comp = design_compensator(rz.A, rz.B, rz.H, rho_filter, rho_regulator, **design_options)
    return rz, comp
