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
        ``"scipy"`` (default): :func:`design_compensator`, identical results. ``"doubling"``:
        the lean path -- both Riccati equations by structure-preserving doubling
        (:mod:`equivsys.design.doubling`, checked against its residual), the gains of eqs 5.7,
        5.13 and 5.30 directly, without the stabilizability/detectability diagnostics; any
        failure falls back to the ``"scipy"`` path. Results agree with it to about 1e-10.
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
    >>> bool(np.allclose(fast.C, comp.C, rtol=1e-9))
    True
    """
    from equivsys.design.synthesis import design_compensator
    from equivsys.realize import realize

    if solver not in ("scipy", "doubling"):
        raise ValueError(f"solver: expected 'scipy' or 'doubling', got {solver!r}")
    with single_thread_blas():
        rz = realize(model, method=method, **(realize_options or {}))
        if solver == "doubling" and set(design_options) <= {"Q", "Qu"}:
            comp = _lean_design(rz.A, rz.B, rz.H, rho_filter, rho_regulator,
                                design_options.get("Q"), design_options.get("Qu"))
            if comp is not None:
                return rz, comp
        comp = design_compensator(rz.A, rz.B, rz.H, rho_filter, rho_regulator, **design_options)
    return rz, comp


def _lean_design(Phi, Gamma, H, rho_f, rho_c, Q, Qu):
    """K (eq 5.7), C (eq 5.13), F (eq 5.30) with doubling Riccati solutions; None on failure."""
    from equivsys.design.compensator import Compensator
    from equivsys.design.doubling import residual, sda
    from equivsys.design.setpoint import setpoint_gain

    Phi, Gamma, H = (np.asarray(a, dtype=float) for a in (Phi, Gamma, H))
    n, m, r = Phi.shape[0], Gamma.shape[1], H.shape[0]
    Qu_m = np.eye(m) if Qu is None else (np.eye(m) * float(Qu) if np.ndim(Qu) == 0
                                         else np.asarray(Qu, dtype=float))
    Qx = rho_c * H.T @ H if Q is None else np.asarray(Q, dtype=float)
    Qw, Rv = rho_f * np.eye(n), np.eye(r)
    P, it_p = sda(Phi.T, H.T, Qw, Rv)
    S, it_s = sda(Phi, Gamma, Qx, Qu_m)
    if it_p < 0 or it_s < 0 or not (np.all(np.isfinite(P)) and np.all(np.isfinite(S))):
        return None
    if residual(Phi.T, H.T, Qw, Rv, P) > 1e-9 or residual(Phi, Gamma, Qx, Qu_m, S) > 1e-9:
        return None
    K = Phi @ P @ H.T @ np.linalg.inv(Rv + H @ P @ H.T)
    C = np.linalg.solve(Qu_m + Gamma.T @ S @ Gamma, Gamma.T @ S @ Phi)
    if (np.max(np.abs(np.linalg.eigvals(Phi - K @ H))) >= 1.0
            or np.max(np.abs(np.linalg.eigvals(Phi - Gamma @ C))) >= 1.0):
        return None
    if r == m:  # eqs 5.22-5.30 inline: [[Phi - I, Gamma], [H, 0]]^-1 -> F1, F2
        M = np.zeros((n + m, n + m))
        M[:n, :n] = Phi - np.eye(n)
        M[:n, n:] = Gamma
        M[n:, :n] = H
        rhs = np.zeros((n + m, r))
        rhs[n:] = np.eye(r)
        try:
            Z = np.linalg.solve(M, rhs)
        except np.linalg.LinAlgError:
            return None
        if not np.all(np.isfinite(Z)) or np.linalg.cond(M) > 1e12:
            return None
        F = C @ Z[:n] + Z[n:]
    else:
        try:
            F = setpoint_gain(Phi, Gamma, H, C)
        except ValueError:
            return None
    info = dict(rho_filter=rho_f, rho_regulator=rho_c, Q=Q, Qu=Qu, P=P, S=S, setpoint="pinv",
                filter_solver="doubling", regulator_solver="doubling")
    return Compensator(Phi, Gamma, H, K, C, F, info=info)
