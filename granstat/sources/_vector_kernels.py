"""Numba kernels of the engine readers' vector arithmetic, bit for bit what NumPy gives, in one pass.

:func:`row_lengths` is ``np.linalg.norm(v, axis=1)`` of an ``(m, 3)`` array:
``sqrt((x*x + y*y) + z*z)``, the squares summed in NumPy's order (its
reduction over a row of three adds them left to right; checked bit for bit,
including infinities, NaN and subnormals, in
``tests/sources/test_source_vectors.py``), without NumPy's temporaries and
its slow reduction over rows of three (0.27 against 2.0 ms for 150 000 rows).
"""

from __future__ import annotations

import numpy as np
from numba import njit

__all__ = ["row_lengths"]


@njit(cache=True)
def row_lengths(vectors):
    """The Euclidean length of each row of ``vectors`` (m, 3), float64 (any layout)."""
    out = np.empty(vectors.shape[0])
    for k in range(vectors.shape[0]):
        x = vectors[k, 0]
        y = vectors[k, 1]
        z = vectors[k, 2]
        out[k] = np.sqrt((x * x + y * y) + z * z)
    return out
