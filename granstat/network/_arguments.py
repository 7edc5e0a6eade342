"""The checks of the user's numbers at the public entries of :mod:`granstat.network`, in one place.

Each public function passes its arguments through these before any work:
the type first (a string, None, a list or a boolean where a number is
expected is refused by name, never a ``float()``/``int()``/``np.isfinite``
error), then the range; an allocation that grows with a number (bins,
thresholds) is capped, with a message naming the number.
"""

from __future__ import annotations

import math

import numpy as np
import xarray as xr

from granstat.errors import InputError

__all__ = ["MAX_BINS", "MAX_THRESHOLDS", "MAX_CELLS", "number", "whole", "number_list", "cells", "sample",
           "tensor"]

#: The most bins a histogram of the network may have (orientation, wall forces, mobilization).
MAX_BINS = 100_000
#: The most thresholds of a percolation sweep.
MAX_THRESHOLDS = 100_000

#: The most cells (bins) a profile, a correlation or a field grid may have: beyond, the memory runs out.
MAX_CELLS = 50_000_000

_REALS = (int, float, np.integer, np.floating)


def _is_real(value) -> bool:
    return isinstance(value, _REALS) and not isinstance(value, (bool, np.bool_))


def _shown(value) -> str:
    """``value`` for a message: a huge integer as its size (never Python's int-to-text limit error)."""
    if isinstance(value, (int, np.integer)) and abs(int(value)) > 10**15:
        digits = int(abs(int(value)).bit_length() * 0.30103) + 1
        return f"{float(value):.3g}" if digits < 300 else f"an integer of about {digits} digits"
    return repr(value)


def _label(value) -> str:
    text = repr(value)
    return text if len(text) <= 60 else f"{text[:40]}... ({type(value).__name__})"


def number(value, name: str, *, minimum: float | None = None, maximum: float | None = None,
           strict_min: bool = False, optional: bool = False) -> float | None:
    """``value`` as a finite float in ``[minimum, maximum]`` (``strict_min``: above it); None if ``optional``."""
    if value is None and optional:
        return None
    if not _is_real(value):
        raise InputError(f"{name} must be a number, got {_label(value)}", parameter=name)
    x = float(value) if abs(value) < 1e308 or isinstance(value, (float, np.floating)) else math.inf
    low = "" if minimum is None else (f" > {minimum:g}" if strict_min else f" >= {minimum:g}")
    high = "" if maximum is None else f" <= {maximum:g}"
    if not math.isfinite(x) or (minimum is not None and (x <= minimum if strict_min else x < minimum)) \
            or (maximum is not None and x > maximum):
        raise InputError(f"{name} must be a finite number{low}{' and' if low and high else ''}{high}, "
                         f"got {_shown(value)}", parameter=name)
    return x


def whole(value, name: str, *, minimum: int = 0, maximum: int | None = None, optional: bool = False) -> int | None:
    """``value`` as an int in ``[minimum, maximum]`` (a whole float such as 3.0 passes); None if ``optional``."""
    if value is None and optional:
        return None
    if not _is_real(value):
        raise InputError(f"{name} must be a whole number, got {_label(value)}", parameter=name)
    if isinstance(value, (float, np.floating)) and not (math.isfinite(value) and float(value).is_integer()):
        raise InputError(f"{name} must be a whole number, got {value!r}", parameter=name)
    n = int(value)
    maximum = 2**53 if maximum is None else maximum  # a count beyond any array: refused, never formatted whole
    if n < minimum or n > maximum:
        top = f" to {maximum}"
        raise InputError(f"{name} must be a whole number from {minimum}{top}, got {_shown(value)}", parameter=name)
    return n


def number_list(values, name: str, *, maximum_size: int, minimum_size: int = 1) -> np.ndarray:
    """A 1-D list of finite numbers (a single number is a list of one), at most ``maximum_size`` long."""
    if isinstance(values, (str, bytes, dict)) or values is None:
        raise InputError(f"{name} must be a list of numbers, got {values!r}", parameter=name)
    items = list(values) if isinstance(values, (list, tuple, np.ndarray)) and np.ndim(values) else [values]
    if np.ndim(values) > 1:
        raise InputError(f"{name} must be a flat list of numbers", parameter=name)
    if not minimum_size <= len(items) <= maximum_size:
        raise InputError(f"{name} must have {minimum_size} to {maximum_size} entries, got {len(items)}",
                         parameter=name)
    for item in items:
        number(item, name)
    return np.asarray([float(v) for v in items], dtype=np.float64)


def sample(values, name: str, *, instead: str = "") -> np.ndarray:
    """A 1-D float array of numbers (a DataArray's values too); a dataset, text, a mapping or None is refused by name
    (``instead``: what to call with a contact dataset)."""
    if isinstance(values, xr.Dataset):
        raise InputError(f"{name} is a 1-D sample of numbers, not a contact dataset: pass ds.normal_force.values"
                         f"{', or ' + instead if instead else ''}", parameter=name)
    if isinstance(values, (str, bytes, dict, set)) or values is None:
        raise InputError(f"{name} must be a 1-D array of numbers, got {_label(values)}", parameter=name)
    try:
        array = np.asarray(values, dtype=np.float64)
    except (TypeError, ValueError, OverflowError):
        raise InputError(f"{name} must be a 1-D array of numbers; it holds something else", parameter=name) from None
    if array.ndim != 1:
        raise InputError(f"{name} must be a 1-D array of numbers, got {array.ndim} dimension(s)", parameter=name)
    return array


def tensor(value, name: str) -> np.ndarray:
    """The float values (..., d, d) of a DataArray of tensors (d = 2 or 3), as :func:`granstat.network.stress` gives."""
    if not isinstance(value, xr.DataArray):
        raise InputError(f"{name} must be a DataArray of (..., row, column) tensors, as gs.network.stress or "
                         f"particle_stress give, got {type(value).__name__}", parameter=name)
    if value.ndim < 2 or value.shape[-1] != value.shape[-2] or value.shape[-1] not in (2, 3):
        raise InputError(f"{name} must end in two dims of size 2 or 3 (row, column), has shape {value.shape}",
                         parameter=name)
    if value.dtype.kind not in "fiu":
        raise InputError(f"{name} must hold numbers, has dtype {value.dtype}", parameter=name)
    return np.asarray(value.values, dtype=np.float64)


def cells(extent: float, step: float, name: str, what: str) -> int:
    """``ceil(extent / step)`` cells (at least 1), refused above :data:`MAX_CELLS` naming ``name``.

    Computed in floating point first, so a step of 1e-300 m is a refusal, not an int overflow or an
    allocation that runs out of memory.
    """
    ratio = float(extent) / float(step) if extent > 0 else 0.0
    if not ratio <= MAX_CELLS:  # also inf and NaN
        raise InputError(f"{what} would have {ratio:.3g} cells (extent {extent:.3g} m over {step:.3g} m): "
                         f"more than {MAX_CELLS}; choose a larger {name}", parameter=name)
    return max(1, math.ceil(ratio - 1e-9))
