"""Parameter checks shared by the special functions.

``granstat.special`` imports nothing else of granstat except
:mod:`granstat.errors` (which has no dependencies), so that a refusal of a bad
order or argument is the project's :class:`~granstat.errors.InputError`, a
:class:`ValueError` that names the parameter.
"""

from __future__ import annotations

import math

import numpy as np

from granstat.errors import InputError

__all__ = ["InputError", "check_order", "as_float_array"]


def check_order(value, name: str, low: float, high: float, *, low_open=True, high_open=True) -> float:
    """Return ``value`` as a Python float, or raise InputError naming ``name``.

    The admissible interval is ``(low, high)``; ``low_open``/``high_open``
    say whether each end is excluded.  NaN, infinities, non-real and
    non-scalar values are refused.
    """
    try:
        arr = np.asarray(value)
        if arr.ndim != 0 or np.iscomplexobj(arr) or arr.dtype.kind not in "fiub":
            raise TypeError
        v = float(arr)
    except (TypeError, ValueError):
        raise InputError(f"must be a real scalar, got {value!r}", parameter=name) from None
    ok = math.isfinite(v)
    if ok:
        ok = (v > low if low_open else v >= low) and (v < high if high_open else v <= high)
    if not ok:
        lb = "(" if low_open else "["
        hb = ")" if high_open else "]"
        raise InputError(f"must lie in {lb}{low:g}, {high:g}{hb}, got {v!r}", parameter=name)
    return v


def as_float_array(x, name: str = "x") -> np.ndarray:
    """``x`` as a float64 array (any shape); NaN is kept (it propagates)."""
    try:
        arr = np.asarray(x, dtype=np.float64)
    except (TypeError, ValueError):
        raise InputError(f"must be real numbers, got {x!r}", parameter=name) from None
    return arr


def scalar_or_array(result: np.ndarray, like):
    """Return a Python-float-like numpy scalar when the input was a scalar."""
    if np.ndim(like) == 0:
        return result[()] if isinstance(result, np.ndarray) else result
    return result
