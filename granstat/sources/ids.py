"""Particle and body ids from the float columns a text table gives: whole numbers in int64's range, or refused.

A table parser reads every column as float64, ids too.  ``astype(np.int64)``
of a float beyond int64's range, an infinity or a NaN gives
-9223372036854775808 (NumPy's cast, with a RuntimeWarning at most): an id
that then names no body, or worse, one that indexes memory.  Every source
converts its id columns here, so that such a value is refused with the file,
the line and the column of its row.
"""

from __future__ import annotations

import numpy as np

from granstat.errors import InputError

__all__ = ["integer_ids", "ID_LIMIT"]

#: The magnitude an id must stay below: 2**63, the first float that int64 cannot hold.
ID_LIMIT = float(2**63)


def integer_ids(values, name: str, *, file: str | None, lines=None, minimum: int | None = None,
                what: str = "an id") -> np.ndarray:
    """``values`` (a float or integer column) as int64 ids, each a whole number in int64's range.

    Parameters
    ----------
    values : array_like
        The column.
    name : str
        Its name, the error's column.
    file : str or None
        The file it was read from.
    lines : array_like of int, optional
        The file line of each row (the error names the first bad row's);
        None: the error names no line.
    minimum : int, optional
        The smallest id allowed (0 for ids that are non-negative).
    what : str
        What an id is, for the message ("a body id", "a frame").

    Returns
    -------
    numpy.ndarray of int64

    Raises
    ------
    granstat.InputError
        At the first value that is a fraction, not finite, at or beyond
        2**63 in magnitude, or below ``minimum``.
    """
    array = np.asarray(values)
    if array.dtype.kind in "iu" and array.dtype != np.uint64:
        bad = array < minimum if minimum is not None else np.zeros(array.shape, dtype=bool)
    else:
        floats = array.astype(np.float64)
        with np.errstate(invalid="ignore"):
            bad = ~(np.abs(floats) < ID_LIMIT) | (floats != np.round(floats))  # NaN fails the first test
            if minimum is not None:
                bad |= floats < minimum
    if bad.any():
        k = int(np.flatnonzero(bad)[0])
        value = array.reshape(-1)[k]
        shown = repr(float(value)) if array.dtype.kind == "f" else str(value)
        bound = f", from {minimum}" if minimum is not None else ""
        raise InputError(f"{shown} is not {what} (a whole number below 2**63 in magnitude{bound})",
                         file=file, line=None if lines is None else int(np.asarray(lines).reshape(-1)[k]),
                         column=name)
    return array.astype(np.int64)
