"""The decision-tick history of an adaptive controller (its ``trace``).

At every decision instant the compiled step (:func:`~equivsys.controller.step.adaptive_step`)
writes one row -- the time, sigma_c, sigma_I, sigma_LMS (eqs 5.31-5.34) and the identifier's
parameters -- into buffers of :data:`TRACE_BUFFER` rows, counting them in ``ci[trace_n]``.
:class:`DecisionTrace` owns those buffers, drains them into blocks (each with the model in
force, so that a block's b_11 column of section VI-A is computed with its own model), and
expands the blocks into the bounded columns only when the trace is read: b_11 costs a matrix
logarithm per row.
"""

from __future__ import annotations

from collections import deque

import numpy as np

from equivsys.controller import step as _k
from equivsys.supervise import updates
from equivsys.supervise.assembly import ModalModel, gamma_from_numerator

__all__ = ["DecisionTrace", "TRACE_BUFFER", "TRACE_KEYS", "b11_of"]

#: Decision-tick rows the compiled step buffers before Python drains them into the trace.
TRACE_BUFFER = 4096
#: The trace's columns.
TRACE_KEYS = ("t", "sigma_c", "sigma_i", "sigma_lms", "theta", "n_alpha", "b11")

_TRACE_N = _k.CI["trace_n"]


def b11_of(design: dict, dt: float, model: ModalModel, beta: np.ndarray) -> float:
    """b_11 of the continuous input matrix of ``model`` with the numerator ``beta`` (VI-A).

    Parameters
    ----------
    design : dict
        The design settings; without ``A_continuous`` there is no continuous b_11.
    dt : float
        Sample period, s.
    model : ModalModel
        The design model (its Phi and H are kept, Gamma comes from ``beta``, eq 4.42).
    beta : ndarray, shape (n_beta, r, m)
        The identified numerator.

    Returns
    -------
    float
        b_11, or nan without ``A_continuous``.

    Examples
    --------
    >>> from equivsys.scenarios import build_controller, load_scenario
    >>> ctl = build_controller(load_scenario("helicopter-failure"))
    >>> b = b11_of(ctl.design, ctl.dt, ctl.model, ctl.identifier.beta)
    >>> bool(np.isfinite(b)), np.isnan(b11_of({}, ctl.dt, ctl.model, ctl.identifier.beta))
    (True, np.True_)
    """
    if design.get("A_continuous") is None:
        return float("nan")
    Phi, _, H = model.assemble()
    G = gamma_from_numerator(Phi, H, beta)
    return updates.continuous_b11(design, G, dt)


class DecisionTrace:
    """The bounded decision-tick history and the compiled step's buffers for it.

    Parameters
    ----------
    ci : ndarray of int64, shape (len(CI),)
        The controller's integer slots (:data:`equivsys.controller.step.CI`), shared: the
        compiled step counts its rows in ``ci[trace_n]``.
    limit : int
        Rows kept (the last ``limit`` decision ticks).

    Examples
    --------
    >>> from equivsys.controller.step import CI
    >>> ci = np.zeros(len(CI), dtype=np.int64)
    >>> tr = DecisionTrace(ci, limit=2)
    >>> tt, ts, tth, _ = tr.buffers(3)
    >>> tt[:3] = [1.0, 2.0, 3.0]; ci[CI["trace_n"]] = 3
    >>> tr.drain(p=1, model=None)
    >>> list(tr.rows({}, 0.1)["t"]), int(ci[CI["trace_n"]])
    ([2.0, 3.0], 0)
    """

    def __init__(self, ci: np.ndarray, limit: int) -> None:
        self._ci = ci
        self._rows: dict[str, deque] = {key: deque(maxlen=limit) for key in TRACE_KEYS}
        self._blocks: deque = deque()  # drained blocks not yet moved into the rows
        self._pending = 0
        self._buffers: tuple | None = None

    def buffers(self, width: int) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """The compiled step's trace buffers for parameter vectors of ``width`` entries.

        New (zero) buffers when the width changes; drain the old ones first.

        Parameters
        ----------
        width : int
            Identifier parameters per row (``p + n_beta r m``).

        Returns
        -------
        tuple of ndarray
            ``trace_t`` (TRACE_BUFFER,), ``trace_s`` (TRACE_BUFFER, 3), ``trace_th``
            (TRACE_BUFFER, width) and the scratch ``th`` (width,).
        """
        if self._buffers is None or self._buffers[2].shape[1] != width:
            self._buffers = (np.zeros(TRACE_BUFFER), np.zeros((TRACE_BUFFER, 3)),
                             np.zeros((TRACE_BUFFER, width)), np.zeros(width))
        return self._buffers

    def drain(self, p: int, model: tuple | None) -> None:
        """Keep the rows the compiled step wrote as one block (only the last ``limit`` rows
        are kept), and empty the buffers.

        Parameters
        ----------
        p : int
            Denominator entries at the start of each row's parameters.
        model : tuple or None
            ``(ModalModel, (n_beta, r, m))`` when the rows' b_11 is computed with that model
            (the Gamma update of section VI-A), else None (b_11 is nan).
        """
        n = int(self._ci[_TRACE_N])
        if n <= 0 or self._buffers is None:
            return
        tt, ts, tth, _ = self._buffers
        self._blocks.append((tt[:n].copy(), ts[:n].copy(), tth[:n].copy(), p, model))
        self._pending += n
        limit = self._rows["t"].maxlen
        while limit is not None and self._pending - self._blocks[0][0].shape[0] >= limit:
            self._pending -= self._blocks.popleft()[0].shape[0]
        self._ci[_TRACE_N] = 0

    def rows(self, design: dict, dt: float) -> dict[str, deque]:
        """The columns, the drained blocks moved in (b_11 computed by :func:`b11_of`).

        Parameters
        ----------
        design : dict
            The controller's design settings.
        dt : float
            Sample period, s.

        Returns
        -------
        dict of deque
            The columns of :data:`TRACE_KEYS`, the last ``limit`` ticks.
        """
        blocks, self._blocks = self._blocks, deque()
        self._pending = 0
        tr = self._rows
        for t, s, th, p, model in blocks:
            n = t.shape[0]
            tr["t"].extend(t.tolist())
            tr["sigma_c"].extend(s[:, 0].tolist())
            tr["sigma_i"].extend(s[:, 1].tolist())
            tr["sigma_lms"].extend(s[:, 2].tolist())
            tr["theta"].extend(th)
            tr["n_alpha"].extend([p] * n)
            if model is None:
                tr["b11"].extend([np.nan] * n)
            else:
                mdl, shape = model
                tr["b11"].extend(b11_of(design, dt, mdl, row[p:].reshape(shape))
                                 for row in th)
        return tr

    def restore(self, rows: dict[str, deque]) -> None:
        """Take back saved columns (nothing drained is pending).

        Parameters
        ----------
        rows : dict of deque
            The columns of :data:`TRACE_KEYS`, each a deque bounded by the limit.
        """
        self._rows = rows
        self._blocks = deque()
        self._pending = 0
