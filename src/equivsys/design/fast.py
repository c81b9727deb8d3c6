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

import numpy as np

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
             realize_options=None, solver: str = "scipy", **design_options):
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
    solver : {"scipy", "doubling"}
        ``"scipy"`` (default): :func:`equivsys.realize.realize` and :func:`design_compensator`,
        identical results. ``"doubling"``: the lean compiled path of
        :mod:`equivsys.design._fastdesign` -- the partitioned-linear realization and both
        Riccati equations (structure-preserving doubling with Newton refinement,
        :func:`equivsys.design.doubling.dare`) in two numba kernels, the gains of eqs 5.7,
        5.13 and 5.30 directly, without the stabilizability/detectability diagnostics but with
        every result verified (Riccati residuals, closed-loop stability, set-point matrix);
        any failure falls back to the ``"scipy"`` path (which then raises the documented
        errors). Results agree with the ``"scipy"`` path to rounding: about 1e-14 relative for
        n <= 6, and to the Riccati residual of scipy's own solution for ill-conditioned
        canonical forms (n = 20: residuals ~1e-11, gains within ~1e-8).
    **design_options
        Keyword options of :func:`design_compensator` (``Q``, ``Qu``, ``noise_states``, ...);
        the doubling path handles ``Q`` and ``Qu`` and defers the others to the scipy path.

    Returns
    -------
    tuple
        ``(realization, compensator)``.

    Examples
    --------
    >>> from equivsys import ArmaModel
    >>> rz, comp = redesign(ArmaModel([1.2, -0.35], [[[1.0]], [[0.5]]]), 1e3, 10.0)
    >>> comp.C.shape, comp.K.shape
    ((1, 2), (2, 1))
    >>> _, fast = redesign(ArmaModel([1.2, -0.35], [[[1.0]], [[0.5]]]), 1e3, 10.0,
    ...                    solver="doubling")
    >>> fast.info["regulator_solver"], bool(np.allclose(fast.C, comp.C, rtol=1e-9))
    ('doubling', True)
    """
    from equivsys.design.synthesis import design_compensator
    from equivsys.realize import realize

    if solver not in ("scipy", "doubling"):
        raise ValueError(f"solver: expected 'scipy' or 'doubling', got {solver!r}")
    realize_options = realize_options or {}
    with single_thread_blas():
        if solver == "doubling" and set(design_options) <= {"Q", "Qu"}:
            rz = _lean_realization(model, method, realize_options)
            if rz is None:
                rz = realize(model, method=method, **realize_options)
            comp = _lean_design(rz.A, rz.B, rz.H, rho_filter, rho_regulator,
                                design_options.get("Q"), design_options.get("Qu"))
            if comp is not None:
                return rz, comp
        else:
            rz = realize(model, method=method, **realize_options)
        comp = design_compensator(rz.A, rz.B, rz.H, rho_filter, rho_regulator, **design_options)
    return rz, comp


def _lean_realization(model, method, options):
    """:func:`equivsys.realize.realize` (partitioned linear) by the compiled kernel, or None."""
    from equivsys.design._fastdesign import lean_realize
    from equivsys.models import ArmaModel
    from equivsys.realize import Realization

    if (method != "partitioned-linear" or not isinstance(model, ArmaModel)
            or not set(options) <= {"normalization", "cond_limit"}):
        return None
    sol = lean_realize(model.a, model.M, **options)
    if sol is None:
        return None
    r, m = sol.H.shape[0], sol.B.shape[1]
    return Realization(A=sol.A, B=sol.B, H=sol.H, L=np.zeros((r, m)), residual=sol.residual,
                       function_calls=1, method=method, fixed=sol.fixed, cond=sol.cond,
                       M_fit=sol.M_fit, message="direct solution", domain=model.domain,
                       dt=model.dt)


def _lean_design(Phi, Gamma, H, rho_f, rho_c, Q, Qu):
    """K (eq 5.7), C (eq 5.13), F (eq 5.30) by the compiled kernel; None on any failure."""
    from equivsys.design._fastdesign import lean_design
    from equivsys.design.compensator import Compensator

    d = lean_design(Phi, Gamma, H, rho_f, rho_c, Q, Qu)
    if d is None:
        return None
    info = dict(rho_filter=float(rho_f), rho_regulator=float(rho_c), Q=Q, Qu=Qu, P=d.P, S=d.S,
                setpoint="pinv", filter_solver="doubling", regulator_solver="doubling",
                iterations=d.iterations, residuals=d.residuals)
    return Compensator(Phi, Gamma, H, d.K, d.C, d.F, info=info)
