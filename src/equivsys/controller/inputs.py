"""Checking what a caller hands :meth:`~equivsys.controller.AdaptiveController.step`.

A measurement or a command is accepted when it is real numbers of the right size: a sequence, a
numpy array (any memory layout, read-only included) or, for one output, a number. Everything
else -- text, booleans, complex numbers, masked arrays, objects, the wrong number of entries --
is refused with an error that names the argument, before the controller changes. Non-finite
measurements are accepted (the controller skips them and records the episode); the command
must be finite.
"""

from __future__ import annotations

import numbers

import numpy as np

from equivsys.identify.regressor import non_number

__all__ = ["copy_signal"]


def copy_signal(value, out: np.ndarray, name: str, *, finite: bool = False) -> None:
    """Copy the signal ``value`` into ``out`` (float64, shape (r,)) after checking it.

    Parameters
    ----------
    value : array_like
        ``r`` real numbers: shape ``(r,)``, ``(r, 1)`` or ``(1, r)``, or a number when
        ``r == 1``.
    out : ndarray, shape (r,)
        Destination (unchanged when ``value`` is refused).
    name : str
        The argument's name, for the error message.
    finite : bool
        Also require every entry to be finite.

    Raises
    ------
    TypeError
        ``value`` is not real numbers (text, booleans, complex, masked, objects).
    ValueError
        Wrong number of entries, or (with ``finite``) a non-finite entry.

    Examples
    --------
    >>> out = np.empty(2)
    >>> copy_signal([1, 2.5], out, "y"); out
    array([1. , 2.5])
    >>> copy_signal([1.0], out, "y")
    Traceback (most recent call last):
    ...
    ValueError: y: expected 2 values (shape (2,)), got shape (1,)
    """
    r = out.shape[0]
    if type(value) is np.ndarray and value.dtype == np.float64 and value.shape == (r,):
        if finite and not np.isfinite(value).all():
            raise ValueError(f"{name}: entries must be finite, got {value.tolist()}")
        out[:] = value  # read-only and strided arrays included
        return
    if isinstance(value, np.ma.MaskedArray):
        raise TypeError(f"{name}: masked arrays are not accepted (fill the masked entries, "
                        f"e.g. with nan for a missing measurement)")
    bad = non_number(value)  # text, booleans, None, also inside a list
    if bad is not None:
        raise TypeError(f"{name}: expected real numbers, got {bad}")
    if isinstance(value, numbers.Number) and not isinstance(value, numbers.Real):
        raise TypeError(f"{name}: expected real numbers, got {type(value).__name__}")
    try:
        a = np.asarray(value)
    except (ValueError, TypeError) as exc:
        raise TypeError(f"{name}: expected {r} real numbers ({exc})") from None
    if a.dtype.kind not in "iuf":
        raise TypeError(f"{name}: expected real numbers, got an array of {a.dtype}")
    if not (a.shape in ((r,), (r, 1), (1, r)) or (a.ndim == 0 and r == 1)):
        raise ValueError(f"{name}: expected {r} value{'s' if r > 1 else ''} (shape ({r},)), "
                         f"got shape {a.shape}")
    a = a.astype(np.float64, copy=False).reshape(r)
    if finite and not np.isfinite(a).all():
        raise ValueError(f"{name}: entries must be finite, got {a.tolist()}")
    out[:] = a
