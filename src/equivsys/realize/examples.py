"""The 2x2x2 examples of thesis IV-F, reconstructed where the print is garbled (eqs 4.54-4.66).

* :func:`iv_f_exact` -- ``P(s) = [[s+6, s+3], [4, s+3]] / (s^2 + 5s + 6)`` (eqs 4.54-4.57).
* :func:`iv_f_inexact` -- ``P(s) = [[1.11s+6.19, 1.02s+3.25], [0.10s+4.11, 0.90s+3.12]] /
  (s^2 + 5.03s + 6.62)`` (eq 4.63 as reconstructed); ``drop_s_term=True`` sets the 0.10 s
  coefficient to zero, the variant that reproduces the printed eq 4.66.
* :data:`THESIS` -- the numbers printed in Tables 4.1 and 4.2 and eqs 4.61/4.62, 4.64-4.66.
"""

from __future__ import annotations

from typing import Any

from equivsys.models import ArmaModel

__all__ = ["iv_f_exact", "iv_f_inexact", "THESIS", "SEED_H0"]

#: Initial guess of the partitioned methods in IV-F: h21 = 1, h22 = 0.25.
SEED_H0 = ((1.0, 0.25),)

#: Values printed in the thesis (section IV-F, Tables 4.1 and 4.2).
THESIS: dict[str, Any] = {
    "table-4.1": {
        "sdfp": (25, 4.01e-7),
        "partitioned-sdfp": (7, 1.21e-14),
        "partitioned-newton": (3, 1.70e-11),
        "partitioned-linear": (1, 2.31e-18),
    },
    "table-4.2": {
        "sdfp": (39, 3.40e-7),
        "partitioned-sdfp": (10, 4.44e-6),
        "partitioned-newton": (5, 7.36e-7),
        "partitioned-linear": (1, 3.51e-4),
    },
    # eq 4.61 / 4.62 (the garbled exponent of h22 read as -11)
    "B-4.61": ((2.39e-10, 0.25), (1.0, 0.75)),
    "H-4.62": ((1.0, 1.0), (4.0, 9.57e-11)),
    # eq 4.64 / 4.65 (second row of H legible only as ".32 ... -.?0")
    "B-4.64": ((0.04, 0.23), (1.07, 0.79)),
    "H-4.65": ((1.0, 1.0), (None, None)),
    # eq 4.66, second row: (s coefficient, constant) of each entry
    "refit-4.66": (((1.11, 6.19), (1.02, 3.25)), ((0.057, 4.086), (0.907, 3.156))),
}


def iv_f_exact() -> ArmaModel:
    """The exact IV-F example (eqs 4.54-4.57), an s-domain :class:`ArmaModel`.

    Returns
    -------
    ArmaModel
        n = r = m = 2, ``a = [5, 6]``, ``M_1 = [[1, 1], [0, 1]]``, ``M_2 = [[6, 3], [4, 3]]``.

    Examples
    --------
    >>> m = iv_f_exact()
    >>> m.a.tolist(), m.domain
    ([5.0, 6.0], 's')
    """
    return ArmaModel.from_polynomial([5.0, 6.0], [[[1.0, 1.0], [0.0, 1.0]],
                                                  [[6.0, 3.0], [4.0, 3.0]]], domain="s")


def iv_f_inexact(drop_s_term: bool = False) -> ArmaModel:
    """The inexact IV-F example (eq 4.63, reconstructed from its legible digits and Table 4.2).

    Parameters
    ----------
    drop_s_term : bool
        Set the 0.10 s coefficient of entry (2, 1) to zero, as the thesis's own
        partitioned-linear run apparently did (it then reproduces eq 4.66).

    Returns
    -------
    ArmaModel
        n = r = m = 2, s domain.

    Examples
    --------
    >>> iv_f_inexact().M[0].tolist()
    [[1.11, 1.02], [0.1, 0.9]]
    """
    m21 = 0.0 if drop_s_term else 0.10
    return ArmaModel.from_polynomial([5.03, 6.62], [[[1.11, 1.02], [m21, 0.90]],
                                                    [[6.19, 3.25], [4.11, 3.12]]], domain="s")
