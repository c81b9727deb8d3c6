"""Restructurable control logic of figure V-3 (spec 02 section 8.2, reconstructed).

Fixed model order; after a flagged failure: wait, test sigma_c, test the model's prediction,
redesign the regulator only or update the model, realize, design; repeat until the sigma_c
goal is met.
"""

from __future__ import annotations

from equivsys.supervise.config import SupervisorConfig, SupervisorState, common_gates

__all__ = ["restructure_decision"]


def restructure_decision(s: SupervisorState, c: SupervisorConfig) -> tuple[str, str]:
    """Figure V-3 (spec 02 section 8.2): the action and the rule that fired.

    Parameters
    ----------
    s : SupervisorState
        Current snapshot.
    c : SupervisorConfig
        Thresholds.

    Returns
    -------
    action, rule : str
        One of :data:`ACTIONS` and a short description.

    Examples
    --------
    >>> st = SupervisorState(80, 25, .3, .5, 1e9, .01, True, False, 0, 0, True)
    >>> restructure_decision(st, SupervisorConfig(logic="restructure"))
    ('update-model', 'sigma_c above goal, model poor, identifier converged')
    """
    gate = common_gates(s, c, "no failure flagged")
    if gate is not None:
        return gate
    if s.sigma_i <= c.sigma_i_max:
        return "redesign-regulator", "sigma_c above goal, sigma_I small"
    if s.sigma_lms > c.sigma_lms_conv or (c.use_convergence and not s.converged):
        return "wait", "identifier not converged"
    return "update-model", "sigma_c above goal, model poor, identifier converged"
