"""equivsys: on-line equivalent system identification for adaptive control.

After S. M. Sliwa, *An On-Line Equivalent System Identification Scheme for Adaptive Control*,
NASA TM-85737 / Stanford PhD thesis, 1984. See ``docs/`` and the specification for the
equations each module implements.
"""

from equivsys.models import (
    ArmaModel,
    StateSpace,
    combine_denominators,
    discretize,
    parameter_error,
    theoretical_arma,
)

__version__ = "0.1.0"

__all__ = [
    "ArmaModel",
    "StateSpace",
    "combine_denominators",
    "discretize",
    "parameter_error",
    "theoretical_arma",
    "__version__",
]
