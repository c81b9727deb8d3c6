"""Assembling the compensator's design model from modal blocks (FORM and ADMODE, Table I-1).

The model is kept as modal blocks -- the known part plus one block per added mode -- so that
"remove the last mode" and "this block is sensor noise" are block operations (the thesis's
FORM and ADMODE routines)::

    Phi = blkdiag(Phi_known, Phi_mode, ...),  Gamma = [Gamma_known; Gamma_mode; ...],
    H = [H_known, H_mode, ...]

A new mode's block comes from the IMLMS coefficients: the identified numerator over the
combined denominator ``d_known(z) d_mode(z)`` is split by partial fractions,
``N(z) = N_known(z) d_mode(z) + N_mode(z) d_known(z)`` (a Sylvester system, unique when the
two denominators are coprime), and only the mode's part ``N_mode / d_mode`` is realized with
:func:`equivsys.realize.realize`; the known (e.g. rigid-body, z = 1) block is never passed to it.

:func:`gamma_from_numerator` is the update used when only the input matrix changed (VI-A):
with Phi and H known, ``M_k = H C_k Gamma`` (eq 4.42, ``C_k`` the resolvent numerators of
Phi) is linear in Gamma and solved by least squares.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np
import scipy.linalg
from numpy.typing import ArrayLike

from equivsys.models import ArmaModel, StateSpace, combine_denominators, discretize
from equivsys.state import Reader, plain, register

__all__ = ["Block", "ModalModel", "split_increment", "split_with_known", "known_numerator",
           "prior_numerator", "realize_block", "gamma_from_numerator", "continuous_input_matrix"]


@dataclass
class Block:
    """One modal block of the design model.

    Parameters
    ----------
    Phi : ndarray, shape (ni, ni)
        Discrete dynamics of the block.
    Gamma : ndarray, shape (ni, m)
        Input matrix.
    H : ndarray, shape (r, ni)
        Output matrix.
    label : str
        E.g. ``"rigid body"`` or ``"mode 2 (IMLMS)"``.
    known : bool
        Prior knowledge (never removed by "remove the last mode").
    noise : bool
        Classified as sensor noise (estimated, not regulated).
    info : dict
        Provenance (realization residual, control influence, ...).
    disturbance : bool
        An uncontrollable mode kept as part of the plant's output: the regulator counteracts
        it by feedforward (VI-C case b).
    """

    Phi: np.ndarray
    Gamma: np.ndarray
    H: np.ndarray
    label: str = ""
    known: bool = False
    noise: bool = False
    info: dict = field(default_factory=dict)
    disturbance: bool = False

    @property
    def alpha(self) -> np.ndarray:
        """The block's denominator in the thesis's sign convention (``-poly(Phi)[1:]``)."""
        return -np.real(np.poly(self.Phi))[1:]


@register("modal-model")
class ModalModel:
    """Block-diagonal design model (section V-D, the modal blocks of eq 5.35).

    Parameters
    ----------
    blocks : sequence of Block
        Initial blocks (usually the known part).
    dt : float
        Sample period, s.

    Examples
    --------
    >>> from equivsys.models import StateSpace
    >>> mm = ModalModel.from_continuous(StateSpace([[0.0, 1.0], [0.0, 0.0]], [[0.0], [1.0]],
    ...                                            [[1.0, 0.0]]), 0.05, label="rigid body")
    >>> mm.n, mm.n_blocks
    (2, 1)
    """

    def __init__(self, blocks: Sequence[Block], dt: float) -> None:
        self.blocks: list[Block] = list(blocks)
        self.dt = float(dt)

    @classmethod
    def from_continuous(cls, ss: StateSpace, dt: float, label: str = "known") -> ModalModel:
        """A model with one known block, the ZOH discretization of ``ss``.

        Parameters
        ----------
        ss : StateSpace
            Continuous known part.
        dt : float
            Sample period.
        label : str
            Block label.

        Returns
        -------
        ModalModel
            With a single known block.
        """
        d = discretize(ss, dt)
        return cls([Block(np.array(d.A), np.array(d.B), np.array(d.H), label, known=True)], dt)

    @property
    def n(self) -> int:
        """Number of states."""
        return sum(b.Phi.shape[0] for b in self.blocks)

    @property
    def n_blocks(self) -> int:
        """Number of blocks."""
        return len(self.blocks)

    def assemble(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """``(Phi, Gamma, H)`` of the whole model (block diagonal)."""
        Phi = scipy.linalg.block_diag(*[b.Phi for b in self.blocks])
        Gamma = np.vstack([b.Gamma for b in self.blocks])
        H = np.hstack([b.H for b in self.blocks])
        return Phi, Gamma, H

    def block_states(self) -> list[list[int]]:
        """0-based state indices of each block."""
        out, k = [], 0
        for b in self.blocks:
            ni = b.Phi.shape[0]
            out.append(list(range(k, k + ni)))
            k += ni
        return out

    def disturbance_states(self) -> list[int]:
        """States of the uncontrollable blocks kept as plant modes (VI-C case b)."""
        return [i for b, idx in zip(self.blocks, self.block_states(), strict=True)
                if b.disturbance for i in idx]

    def noise_states(self) -> list[int]:
        """States of the blocks classified as sensor noise."""
        return [i for b, idx in zip(self.blocks, self.block_states(), strict=True) if b.noise
                for i in idx]

    def alpha(self) -> np.ndarray:
        """Combined denominator of all blocks (eq 2.65 product), thesis sign convention."""
        out = self.blocks[0].alpha
        for b in self.blocks[1:]:
            out = combine_denominators(out, b.alpha)
        return out

    def add(self, block: Block) -> None:
        """Append a block (ADMODE).

        Parameters
        ----------
        block : Block
            The new mode.
        """
        self.blocks.append(block)

    def remove_last(self) -> Block:
        """Remove the most recently added identified block ("subtract mode")."""
        if not self.blocks or self.blocks[-1].known:
            raise ValueError("blocks: no identified mode to remove")
        return self.blocks.pop()

    def copy(self) -> ModalModel:
        """An independent copy (blocks copied)."""
        return ModalModel([Block(b.Phi.copy(), b.Gamma.copy(), b.H.copy(), b.label, b.known,
                                 b.noise, dict(b.info), b.disturbance)
                           for b in self.blocks], self.dt)

    # -- state files -------------------------------------------------------------------------
    def state_dict(self) -> dict:
        """The blocks and the sample period (see :mod:`equivsys.state`).

        Returns
        -------
        dict
            Plain data.

        Examples
        --------
        >>> m = ModalModel([Block(np.eye(1), np.ones((1, 1)), np.ones((1, 1)), "a")], 0.1)
        >>> ModalModel.from_state_dict(m.state_dict()).blocks[0].label
        'a'
        """
        return {"dt": self.dt, "blocks": [
            {"Phi": b.Phi.copy(), "Gamma": b.Gamma.copy(), "H": b.H.copy(), "label": b.label,
             "known": bool(b.known), "noise": bool(b.noise), "info": plain(b.info),
             "disturbance": bool(b.disturbance)} for b in self.blocks]}

    @classmethod
    def from_state_dict(cls, d) -> ModalModel:
        """Rebuild from :meth:`state_dict` (every block checked).

        Parameters
        ----------
        d : dict
            The state dict.

        Returns
        -------
        ModalModel
            The model.

        Examples
        --------
        >>> m = ModalModel([Block(np.eye(1), np.ones((1, 1)), np.ones((1, 1)), "a")], 0.1)
        >>> ModalModel.from_state_dict(m.state_dict()).n
        1
        """
        r = Reader(d, "model")
        dt = r.float("dt", 0.0)
        blocks = []
        m = rr = None
        for i, raw in enumerate(r.list("blocks", 10_000)):
            b = Reader(raw, f"{r.where}.blocks[{i}]")
            Phi = b.array("Phi", ndim=2)
            ni = Phi.shape[0]
            if Phi.shape != (ni, ni) or ni < 1:
                raise ValueError(f"blocks[{i}].Phi: expected a square matrix, got {Phi.shape}")
            G = b.array("Gamma", (ni, m))
            H = b.array("H", (rr, ni))
            m, rr = G.shape[1], H.shape[0]
            info = b.raw("info")
            blocks.append(Block(Phi, G, H, b.str("label"), b.bool("known"), b.bool("noise"),
                                info if isinstance(info, dict) else {}, b.bool("disturbance")))
        if not blocks:
            raise ValueError("model.blocks: expected at least one block")
        return cls(blocks, dt)


def _poly_z(alpha) -> np.ndarray:
    return np.concatenate(([1.0], -np.asarray(alpha, dtype=float)))


def split_increment(model: ArmaModel, alpha_known: ArrayLike,
                    alpha_mode: ArrayLike) -> tuple[np.ndarray, np.ndarray]:
    """Partial-fraction split of an IMLMS model into known part + new mode.

    Solves ``N(z) = N_known(z) d_mode(z) + N_mode(z) d_known(z)`` entry by entry, with
    ``deg N_known < deg d_known`` and ``deg N_mode < deg d_mode``.

    Parameters
    ----------
    model : ArmaModel
        Combined model, order ``n_known + p`` (denominator ``d_known d_mode``).
    alpha_known : array_like, shape (n_known,)
        Known denominator (thesis sign convention).
    alpha_mode : array_like, shape (p,)
        The new mode's denominator.

    Returns
    -------
    M_known : ndarray, shape (n_known, r, m)
        Numerator matrices of the known part (coefficients of ``z^(n_known-k)``).
    M_mode : ndarray, shape (p, r, m)
        Numerator matrices of the new mode.

    Examples
    --------
    >>> m = ArmaModel(combine_denominators([0.5], [0.9]), [[[1.0]], [[-0.6]]])
    >>> Mk, Mm = split_increment(m, [0.5], [0.9])
    >>> round(float(Mk[0, 0, 0] + Mm[0, 0, 0]), 6)
    1.0
    """
    dk = _poly_z(alpha_known)
    dm = _poly_z(alpha_mode)
    nk, p = dk.size - 1, dm.size - 1
    n = nk + p
    if model.n != n:
        raise ValueError(f"model: expected order {n} = n_known + p, got {model.n}")
    M = model.M  # (n, r, m), M[k-1] multiplies z^(n-k)
    # columns: N_known coefficients (z^(nk-1) .. z^0) times d_mode, then N_mode times d_known
    S = np.zeros((n, n))
    for i in range(nk):
        e = np.zeros(nk)
        e[i] = 1.0
        col = np.polymul(e, dm)
        S[n - col.size:, i] = col
    for i in range(p):
        e = np.zeros(p)
        e[i] = 1.0
        col = np.polymul(e, dk)
        S[n - col.size:, nk + i] = col
    rhs = M.reshape(n, -1)
    sol = np.linalg.solve(S, rhs)
    r, m = model.r, model.m
    return sol[:nk].reshape(nk, r, m), sol[nk:].reshape(p, r, m)


def known_numerator(model: ModalModel) -> np.ndarray:
    """Numerator matrices of the known model's transfer function ``H (zI - Phi)^-1 Gamma``.

    Parameters
    ----------
    model : ModalModel
        The current design model.

    Returns
    -------
    ndarray, shape (n, r, m)
        ``M_k`` multiplying ``z^(n-k)`` over the denominator ``model.alpha()``.

    Examples
    --------
    >>> mm = ModalModel([Block(np.eye(1), np.ones((1, 1)), np.ones((1, 1)))], 0.1)
    >>> known_numerator(mm).ravel().tolist()
    [1.0]
    """
    from equivsys.models import theoretical_arma

    Phi, G, H = model.assemble()
    return np.asarray(theoretical_arma(StateSpace(Phi, G, H, dt=model.dt)).M, dtype=float)


def prior_numerator(M_known: ArrayLike, alpha_mode: ArrayLike) -> np.ndarray:
    """IMLMS starting numerator that reproduces the known model: ``N_known(z) d_mode(z)``.

    With this ``beta0`` the identifier starts at the current design model (its prediction is
    the known part's), so the new mode's numerator grows from zero instead of the whole
    numerator being learned from nothing. The ARMA lags ``beta[i-1]`` of the combined model
    of order ``n + p`` are the coefficients of ``z^(n+p-i)``.

    Parameters
    ----------
    M_known : array_like, shape (n, r, m)
        Known part's numerator (:func:`known_numerator`).
    alpha_mode : array_like, shape (p,)
        Initial incremental denominator (thesis sign).

    Returns
    -------
    ndarray, shape (n + p, r, m)
        ``beta0`` for :class:`~equivsys.identify.IMLMS`.

    Examples
    --------
    >>> prior_numerator([[[1.0]]], [0.5]).ravel().tolist()
    [1.0, -0.5]
    """
    M = np.asarray(M_known, dtype=float)
    dm = _poly_z(alpha_mode)
    n, p = M.shape[0], dm.size - 1
    out = np.zeros((n + p,) + M.shape[1:])
    for l in range(M.shape[1]):
        for j in range(M.shape[2]):
            c = np.polymul(M[:, l, j], dm)  # z^(n-1) .. z^0 times d_mode: z^(n+p-1) .. z^0
            out[n + p - c.size:, l, j] = c
    return out


def split_with_known(model: ArmaModel, alpha_known: ArrayLike, M_known: ArrayLike,
                     alpha_mode: ArrayLike) -> np.ndarray:
    """The new mode's numerator with the known part's numerator held at its known value.

    Least squares for ``N_mode`` in ``N(z) - N_known(z) d_mode(z) = N_mode(z) d_known(z)``.
    Used instead of the free split of :func:`split_increment` when the known part is a
    modal block whose numerator is known: near-common factors (a low-frequency flexible mode
    next to the rigid body's double pole at z = 1) make the free Sylvester split badly
    conditioned, so small numerator errors become large, cancelling block numerators.

    Parameters
    ----------
    model : ArmaModel
        Combined IMLMS model, order ``n_known + p``.
    alpha_known : array_like, shape (n_known,)
        Known denominator (thesis sign).
    M_known : array_like, shape (n_known, r, m)
        Known numerator (:func:`known_numerator`).
    alpha_mode : array_like, shape (p,)
        New mode's denominator.

    Returns
    -------
    ndarray, shape (p, r, m)
        The mode's numerator matrices.

    Examples
    --------
    >>> m = ArmaModel(combine_denominators([0.5], [0.9]), [[[1.0]], [[-0.6]]])
    >>> Mk, Mm = split_increment(m, [0.5], [0.9])
    >>> bool(np.allclose(split_with_known(m, [0.5], Mk, [0.9]), Mm))
    True
    """
    dk = _poly_z(alpha_known)
    dm = _poly_z(alpha_mode)
    nk, p = dk.size - 1, dm.size - 1
    n = nk + p
    if model.n != n:
        raise ValueError(f"model: expected order {n} = n_known + p, got {model.n}")
    prior = prior_numerator(M_known, alpha_mode)  # N_known d_mode, as lags
    res = (np.asarray(model.M, dtype=float) - prior).reshape(n, -1)
    S = np.zeros((n, p))
    for i in range(p):
        e = np.zeros(p)
        e[i] = 1.0
        col = np.polymul(e, dk)
        S[n - col.size:, i] = col
    sol = np.linalg.lstsq(S, res, rcond=None)[0]
    return sol.reshape((p,) + tuple(model.M.shape[1:]))


def realize_block(alpha_mode: ArrayLike, M_mode: ArrayLike, dt: float,
                  method: str = "partitioned-linear") -> Block:
    """Realize one new mode ``N_mode(z) / d_mode(z)`` as a (Phi, Gamma, H) block (chapter IV).

    Parameters
    ----------
    alpha_mode : array_like, shape (p,)
        Mode denominator (thesis sign).
    M_mode : array_like, shape (p, r, m)
        Mode numerator matrices.
    dt : float
        Sample period.
    method : str
        Realization algorithm of :func:`equivsys.realize.realize`.

    Returns
    -------
    Block
        The realized block (``known=False``), with the realization's residual in ``info``.
    """
    from equivsys.realize import realize

    mdl = ArmaModel(alpha_mode, M_mode, dt=dt)
    res = realize(mdl, method=method)
    return Block(np.array(res.A), np.array(res.B), np.array(res.H),
                 info={"residual": float(res.residual), "method": res.method})


def gamma_from_numerator(Phi: ArrayLike, H: ArrayLike, M: ArrayLike) -> np.ndarray:
    """Least-squares input matrix from numerator matrices with Phi and H known (eq 4.42).

    ``M_k = H C_k Gamma`` with ``C_1 = I``, ``C_(k+1) = Phi C_k + a_k I`` (Faddeeva; a_k from
    ``det(zI - Phi)``) is stacked over k and solved for Gamma.

    Parameters
    ----------
    Phi : array_like, shape (n, n)
        Known dynamics.
    H : array_like, shape (r, n)
        Known output matrix.
    M : array_like, shape (n_b, r, m)
        Numerator matrices (``n_b <= n``; missing lags are zero), e.g. an LMS ``beta``.

    Returns
    -------
    ndarray, shape (n, m)
        Gamma.

    Examples
    --------
    >>> Phi = np.array([[0.5]]); H = np.array([[1.0]])
    >>> gamma_from_numerator(Phi, H, [[[0.3]]]).tolist()
    [[0.3]]
    """
    Phi = np.asarray(Phi, dtype=float)
    H = np.asarray(H, dtype=float)
    M = np.asarray(M, dtype=float)
    n = Phi.shape[0]
    a = np.real(np.poly(Phi))[1:]
    Mf = np.zeros((n,) + M.shape[1:])
    Mf[: M.shape[0]] = M
    C = np.eye(n)
    rows = []
    for k in range(n):
        rows.append(H @ C)
        C = Phi @ C + a[k] * np.eye(n)
    A_ls = np.vstack(rows)
    b_ls = Mf.reshape(n * H.shape[0], -1)
    return np.linalg.lstsq(A_ls, b_ls, rcond=None)[0]


def continuous_input_matrix(A: ArrayLike, Gamma: ArrayLike, dt: float) -> np.ndarray:
    """Equivalent continuous B of a discrete Gamma: ``B = (int_0^dt e^(A s) ds)^-1 Gamma``.

    Used to plot the identified control influence b11 against the plant's (fig VI-2).

    Parameters
    ----------
    A : array_like, shape (n, n)
        Continuous dynamics (known).
    Gamma : array_like, shape (n, m)
        Discrete input matrix.
    dt : float
        Sample period.

    Returns
    -------
    ndarray, shape (n, m)
        Continuous B.

    Examples
    --------
    >>> continuous_input_matrix([[-0.5]], [[0.380650]], 0.2).round(4).tolist()
    [[2.0]]
    """
    A = np.asarray(A, dtype=float)
    n = A.shape[0]
    aug = np.zeros((2 * n, 2 * n))
    aug[:n, :n] = A
    aug[:n, n:] = np.eye(n)
    W = scipy.linalg.expm(aug * dt)[:n, n:]
    return np.linalg.solve(W, np.asarray(Gamma, dtype=float))
