"""Exceptions of the design package (chapter V).

:class:`DesignError` is a ``ValueError``; its subclasses name the model defect (uncontrollable or
undetectable modes, no Riccati solution, no set point) so that the supervisor can react to it.
They are re-exported by :mod:`equivsys.design.checks` and :mod:`equivsys.design`.
"""

from __future__ import annotations

import numpy as np

__all__ = [
    "DesignError",
    "UncontrollableModeError",
    "UndetectableModeError",
    "RiccatiError",
    "SetpointError",
]


class DesignError(ValueError):
    """A model or weight for which the compensator cannot be designed.

    Examples
    --------
    >>> issubclass(UncontrollableModeError, DesignError), issubclass(DesignError, ValueError)
    (True, True)
    """


class ModeError(DesignError):
    """A PBH test failed; ``.eigenvalues`` holds the offending modes.

    Parameters
    ----------
    message : str
        Explanation naming the modes.
    eigenvalues : array_like, complex
        The modes that fail the PBH test.

    Examples
    --------
    >>> ModeError("mode z = 1.1 fails", [1.1]).eigenvalues.tolist()
    [(1.1+0j)]
    """

    def __init__(self, message: str, eigenvalues=()):
        super().__init__(message)
        self.eigenvalues = np.asarray(eigenvalues, dtype=complex)


class UncontrollableModeError(ModeError):
    """``(Phi, Gamma)`` is not stabilizable; ``.eigenvalues`` holds the offending modes.

    Parameters
    ----------
    message : str
        Explanation naming the modes.
    eigenvalues : array_like, complex
        The modes that fail the PBH test.

    Examples
    --------
    >>> err = UncontrollableModeError("mode z = 1.1 is uncontrollable", [1.1])
    >>> err.eigenvalues.tolist()
    [(1.1+0j)]
    """


class UndetectableModeError(ModeError):
    """``(Phi, H)`` (or the state weight) is not detectable; ``.eigenvalues`` lists the modes.

    Parameters
    ----------
    message : str
        Explanation naming the modes.
    eigenvalues : array_like, complex
        The modes that fail the PBH test.

    Examples
    --------
    >>> err = UndetectableModeError("mode z = 1.1 is undetectable", [1.1])
    >>> err.eigenvalues.tolist()
    [(1.1+0j)]
    """


class RiccatiError(DesignError):
    """Neither ``scipy.linalg.solve_discrete_are`` nor the fallback iteration succeeded.

    Examples
    --------
    >>> issubclass(RiccatiError, DesignError)
    True
    """


class SetpointError(DesignError):
    """The set-point matrix of eq 5.22 is singular (transmission zero at z = 1).

    Examples
    --------
    >>> issubclass(SetpointError, DesignError)
    True
    """
