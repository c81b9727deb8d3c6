"""Recursive identification (chapter II): MIMO LMS, IMLMS, batch numerator least squares, RLS.

``LMS`` and ``IMLMS`` share one compiled kernel (``_kernels``); ``RLS`` is the baseline a user
would otherwise pick (its own kernels, ``_rls_kernels``); ``run_batch`` advances many independent
LMS/IMLMS filters together (SIMD across cases, threads across blocks); ``estimate_numerator`` is
the batch numerator of eqs 2.52-2.63; ``fit_arx`` is the batch least-squares fit of the whole
shared-denominator model.
"""

from equivsys.identify.arx import fit_arx
from equivsys.identify.batch import BatchResult, run_batch
from equivsys.identify.imlms import IMLMS
from equivsys.identify.lms import LMS
from equivsys.identify.numerator import (
    ExcitationError,
    InsufficientExcitation,
    NumeratorFit,
    NumeratorWindow,
    estimate_increment,
    estimate_numerator,
)
from equivsys.identify.regressor import History
from equivsys.identify.rls import RLS

__all__ = [
    "LMS",
    "IMLMS",
    "RLS",
    "fit_arx",
    "History",
    "run_batch",
    "BatchResult",
    "estimate_numerator",
    "estimate_increment",
    "NumeratorWindow",
    "NumeratorFit",
    "InsufficientExcitation",
    "ExcitationError",
]
