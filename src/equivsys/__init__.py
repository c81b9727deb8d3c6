"""equivsys: on-line equivalent system identification for adaptive control.

After S. M. Sliwa, *An On-Line Equivalent System Identification Scheme for Adaptive Control*,
NASA TM-85737 / Stanford PhD thesis, 1984. See ``docs/`` for the thesis
equations each module implements.
"""

from equivsys._cachedir import configure_numba as _configure_numba

_configure_numba()  # numba's cache in a private directory, before any compiled function exists

from equivsys import systems as _systems  # noqa: E402,F401  (installs the model conversions)
from equivsys.models import (  # noqa: E402
    ArmaModel,
    StateSpace,
    combine_denominators,
    discretize,
    parameter_error,
    theoretical_arma,
)

__version__ = "0.1.0"

__all__ = [
    "AdaptiveController",
    "ArmaModel",
    "StateSpace",
    "combine_denominators",
    "discretize",
    "parameter_error",
    "theoretical_arma",
    "__version__",
]


def __getattr__(name):
    """Import :class:`~equivsys.controller.AdaptiveController` lazily (it pulls in the
    identifiers, the realization and the design packages)."""
    if name == "AdaptiveController":
        from equivsys.controller import AdaptiveController

        return AdaptiveController
    raise AttributeError(f"module 'equivsys' has no attribute {name!r}")
