"""Construction checks: the parts handed to an adaptive controller must belong together.

The model update the supervisor makes (section V-E) fixes what the identifier may estimate:

* ``"gamma"`` (section VI-A) holds the design model's denominator and re-estimates Gamma
  from the numerator (eq 4.42): the identifier must be an ``LMS`` whose denominator is that of
  the model and is held (``mu_alpha = 0``). A free denominator drifts away from the model whose
  Phi and H the update keeps.
* ``"increment"`` (sections VI-B, VI-C) adds IMLMS modes over the model: the identifier must
  be an ``IMLMS`` whose known denominator is the model's.
* ``"realize"`` realizes the whole identified model: any ``LMS`` or ``IMLMS``.

The compensator must be one designed on the model: the same order and the same Phi, Gamma
and H (eqs 6.6, 6.7).
"""

from __future__ import annotations

import numpy as np

from equivsys.identify import IMLMS, LMS

__all__ = ["check_parts"]


def _close(a, b) -> bool:
    a, b = np.asarray(a, float), np.asarray(b, float)
    scale = max(1.0, float(np.max(np.abs(a), initial=0.0)), float(np.max(np.abs(b),
                                                                        initial=0.0)))
    return a.shape == b.shape and bool(np.all(np.abs(a - b) <= 1e-8 * scale))


def check_parts(model, compensator, identifier, update: str) -> None:
    """Raise a ``ValueError`` naming the part that does not fit (module docstring).

    Parameters
    ----------
    model : ModalModel
        The design model.
    compensator : Compensator
        The initial compensator.
    identifier : LMS or IMLMS
        The recursive identifier.
    update : {"gamma", "increment", "realize"}
        The supervisor's model update.

    Raises
    ------
    ValueError
        With the argument's name and what was expected.

    Examples
    --------
    >>> from equivsys.scenarios import build_controller, load_scenario
    >>> ctl = build_controller(load_scenario("helicopter-failure"))
    >>> check_parts(ctl.model, ctl.compensator, ctl.identifier, "gamma")
    >>> check_parts(ctl.model, ctl.compensator, ctl.identifier, "increment")
    ... # doctest: +ELLIPSIS
    Traceback (most recent call last):
    ...
    ValueError: identifier: update 'increment' adds IMLMS modes ...; expected an IMLMS, got LMS
    """
    if compensator.n != model.n:
        raise ValueError(f"compensator: has {compensator.n} states, the model {model.n}; "
                         f"expected a compensator designed on the model")
    Phi, Gamma, H = model.assemble()
    for name, a, b in (("Phi", compensator.Phi, Phi), ("Gamma", compensator.Gamma, Gamma),
                       ("H", compensator.H, H)):
        if not _close(a, b):
            raise ValueError(f"compensator: its {name} is not the model's (expected a "
                             f"compensator designed on the model)")
    if update == "gamma":
        if type(identifier) is not LMS:
            raise ValueError(f"identifier: update 'gamma' holds the model's denominator; "
                             f"expected an LMS, got {type(identifier).__name__}")
        mu_a = np.asarray(identifier.mu_alpha, float)
        if np.any(mu_a != 0):
            raise ValueError(f"identifier: update 'gamma' holds the model's denominator; "
                             f"expected mu_alpha = 0, got {mu_a.tolist()}")
        if not _close(identifier.alpha, model.alpha()):
            raise ValueError("identifier: update 'gamma' holds the model's denominator; its "
                             "alpha must be the model's ARMA denominator")
    elif update == "increment":
        if not isinstance(identifier, IMLMS):
            raise ValueError(f"identifier: update 'increment' adds IMLMS modes over the "
                             f"model; expected an IMLMS, got {type(identifier).__name__}")
        if not _close(identifier.known_alpha, model.alpha()):
            raise ValueError("identifier: its known denominator is not the model's (update "
                             "'increment' adds modes over the design model)")
