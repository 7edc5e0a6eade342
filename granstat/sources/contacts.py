"""What engine readers share once the numbers are read: the tensile policy and walls named by their normals.

* :func:`apply_tensile`: contacts whose normal force is negative (a fitted
  photoelastic force, cohesion, damping while separating) are set to 0 and
  counted (``"clip"``), dropped (``"drop"``) or refused (``"raise"``), the
  ``tensile`` option every reader of granstat takes;
* :func:`wall_from_normal`: the canonical wall id of a plane from its
  inward normal (the direction from the wall into the pack): +z bottom, -z
  top, +x left, -x right, +y front, -y back; any other direction is
  "other" (-5);
* :func:`lengths`: the length of each row of an ``(m, 3)`` array, bit for
  bit ``np.linalg.norm(v, axis=1)`` in one numba pass;
* :func:`refuse_repeated_pair`: a snapshot that lists one pair of particles
  twice (a line doubled, frames run together) is refused, naming both lines.
"""

from __future__ import annotations

import numpy as np

from granstat.dataset import WALL_IDS
from granstat.errors import InputError
from granstat.sources._pair_kernels import has_repeated_pair
from granstat.sources._vector_kernels import row_lengths

__all__ = ["TENSILE_CHOICES", "check_tensile", "apply_tensile", "wall_from_normal", "lengths", "AXIS_WALLS",
           "repeated_row", "repeated_pair", "refuse_repeated_pair"]

#: The values of the ``tensile`` option.
TENSILE_CHOICES = ("clip", "drop", "raise")
#: (axis, sign of the inward normal) -> wall name.
AXIS_WALLS = {(2, 1): "bottom", (2, -1): "top", (0, 1): "left", (0, -1): "right", (1, 1): "front", (1, -1): "back"}


def lengths(vectors) -> np.ndarray:
    """The length of each row of ``vectors`` (m, 3): ``np.linalg.norm(vectors, axis=1)`` bit for bit, faster.

    Other shapes go to NumPy itself.
    """
    vectors = np.asarray(vectors, dtype=np.float64)
    if vectors.ndim != 2 or vectors.shape[1] != 3:
        return np.linalg.norm(vectors, axis=1)
    return row_lengths(vectors)


def check_tensile(tensile: str) -> str:
    """The ``tensile`` option, checked."""
    if tensile not in TENSILE_CHOICES:
        raise InputError(f"tensile must be 'clip', 'drop' or 'raise', got {tensile!r}", parameter="tensile")
    return tensile


def apply_tensile(normal_force: np.ndarray, tensile: str, *, file: str | None = None,
                  lines: np.ndarray | None = None) -> tuple[np.ndarray, np.ndarray, int]:
    """(rows kept, their normal forces, number of tensile contacts) under the ``tensile`` policy.

    ``normal_force`` (N) is signed, compression positive.  ``lines`` (the
    file line of each row) lets ``"raise"`` name the first tensile row.
    """
    normal_force = np.asarray(normal_force, dtype=np.float64)
    negative = normal_force < 0
    count = int(negative.sum())
    if not count:
        return np.ones(normal_force.size, dtype=bool), normal_force, 0
    if tensile == "raise":
        k = int(np.flatnonzero(negative)[0])
        raise InputError(f"{count} contact(s) with a negative (tensile) normal force, the first {normal_force[k]:g} N; "
                         f"pass tensile='clip' (set to 0) or 'drop'", file=file,
                         line=None if lines is None else int(lines[k]), parameter="tensile")
    if tensile == "drop":
        return ~negative, normal_force[~negative], count
    return np.ones(normal_force.size, dtype=bool), np.where(negative, 0.0, normal_force), count


def wall_from_normal(normal, *, tolerance: float = 1e-3) -> int:
    """The wall id of a plane whose inward normal (into the pack) is ``normal`` (2 or 3 components)."""
    n = np.asarray(normal, dtype=np.float64).reshape(-1)
    length = np.linalg.norm(n)
    if not np.isfinite(length) or length == 0:
        return WALL_IDS["other"]
    n = n / length
    if n.size == 2:  # 2D: y is up
        n = np.array([n[0], 0.0, n[1]])
    axis = int(np.argmax(np.abs(n)))
    if abs(abs(n[axis]) - 1.0) > tolerance:
        return WALL_IDS["other"]
    return WALL_IDS[AXIS_WALLS[(axis, 1 if n[axis] > 0 else -1)]]


def repeated_row(columns) -> tuple[int, int] | None:
    """The rows ``(earlier, later)`` of the first row of ``columns`` (n, k) equal in every column to an earlier one
    (the one whose repeat comes first in the table), or None: one stable sort of the rows."""
    columns = np.asarray(columns)
    if columns.shape[0] < 2:
        return None
    order = np.lexsort(columns.T[::-1])  # stable: equal rows stay in table order
    same = np.all(columns[order][1:] == columns[order][:-1], axis=1)
    if not same.any():
        return None
    later = order[1:][same]
    k = int(np.argmin(later))
    return int(order[:-1][same][k]), int(later[k])


def repeated_pair(first, second, *, ordered: bool = False) -> tuple[int, int] | None:
    """The rows ``(earlier, later)`` of the first pair of particles listed twice, in either order (the one whose
    second listing comes first), or None.  ``ordered``: ``(i, j)`` and ``(j, i)`` are two listings (PeGS2's two
    fits of a pair), only the same order twice is a repeat.  Rows with a negative id (a wall: one sphere may touch
    a wall at two points, or two facets of one wall) are not compared.

    The check is a numba pass (:func:`granstat.sources._pair_kernels.has_repeated_pair`, O(n)); the rows are
    found by :func:`repeated_row` only where it finds a repeat.
    """
    first = np.ascontiguousarray(first, dtype=np.int64)
    second = np.ascontiguousarray(second, dtype=np.int64)
    if first.shape != second.shape or first.ndim != 1:
        raise ValueError("repeated_pair takes two id arrays of one length")
    if not has_repeated_pair(first, second, ordered):
        return None
    rows = np.flatnonzero((first >= 0) & (second >= 0))
    lo, hi = first[rows], second[rows]
    if not ordered:
        lo, hi = np.minimum(lo, hi), np.maximum(lo, hi)
    earlier, later = repeated_row(np.column_stack([lo, hi]))
    return int(rows[earlier]), int(rows[later])


def refuse_repeated_pair(first, second, *, file: str | None = None, lines=None, what: str = "contact",
                         id_offset: int = 0, ordered: bool = False) -> None:
    """Raise :class:`InputError` where a pair of particles is listed twice (:func:`repeated_pair`).

    ``lines`` (indexable: the file line of each row, e.g. a
    :class:`granstat.sources.tables.RowLines`) names the second listing's
    line and the first's; without it the rows are named (from 0).  For the
    engines that list each interaction once a snapshot (YADE, DEM-Engine by
    geometry ids, Chrono::GPU); not for sources whose rows repeat a pair on
    purpose (PeGS2's two directions, DEM-Engine's clumps by owner).
    ``id_offset``: the ids given are the file's plus this (the message names
    the file's); ``ordered``: as :func:`repeated_pair`'s.
    """
    found = repeated_pair(first, second, ordered=ordered)
    if found is None:
        return
    earlier, later = found
    a, b = int(np.asarray(first)[later]) - id_offset, int(np.asarray(second)[later]) - id_offset
    twice = f"the {what} of particles {a} and {b} is listed twice{' in this order' if ordered else ''}"
    if lines is None:
        raise InputError(f"{twice} (rows {earlier} and {later}); the engine lists each once", file=file)
    raise InputError(f"{twice} (also at line {int(lines[earlier])}); the engine lists each once", file=file,
                     line=int(lines[later]))
