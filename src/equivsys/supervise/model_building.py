"""Model-building logic of figure V-4 (spec 02 section 8.3, reconstructed).

Minimum and maximum model order, wait time since the last change, add a mode with IMLMS when
sigma_I is large and the filter has converged, remove the last mode when sigma_I grew since
the last change, redesign only the regulator when sigma_c is large and sigma_I small.
"""

from __future__ import annotations

from equivsys.supervise.config import SupervisorConfig, SupervisorState, common_gates

__all__ = ["model_building_decision"]


def model_building_decision(s: SupervisorState, c: SupervisorConfig) -> tuple[str, str]:
    """Figure V-4 (spec 02 section 8.3): the action and the rule that fired.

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
    >>> st = SupervisorState(60, 0, .3, .5, 1e9, .01, True, False, 0, 0, True)
    >>> model_building_decision(st, SupervisorConfig(logic="model-building"))
    ('add-mode', 'sigma_I large, IMLMS converged')
    """
    gate = common_gates(s, c, "not started")
    if gate is not None:
        return gate
    if s.modes_added > 0 and s.sigma_i > c.g_i * s.sigma_i_prev:
        return "remove-mode", "sigma_I grew since the last mode was added"
    if s.sigma_i <= c.sigma_i_max:
        return "redesign-regulator", "sigma_c large, sigma_I small"
    if s.modes_added >= c.n_max:
        return "none", "maximum model order reached"
    if s.sigma_lms > c.sigma_lms_conv or (c.use_convergence and not s.converged):
        return "wait", "IMLMS not converged"
    return "add-mode", "sigma_I large, IMLMS converged"
