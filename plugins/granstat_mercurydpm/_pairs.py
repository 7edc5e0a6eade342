"""numba kernels of the MercuryDPM reader: the two rows MercuryDPM writes of each pair of a ``.fstat`` frame, and
the force and branch vector of each contact."""

from __future__ import annotations

import numpy as np
from numba import njit

from granstat.sources._pair_kernels import has_repeated_pair

__all__ = ["INDEX_LIMIT", "adjacent_pairs", "pair_vectors", "frame_contacts"]


@njit(cache=True)
def adjacent_pairs(i, j, fn, ft, tolerance):
    """Keep mask of a frame's rows when each pair's two rows follow each other, as MercuryDPM writes them.

    Returns ``(keep, partner)``: ``keep[k]`` for a wall row (j < 0), a pair row without its
    mirror next to it, or the first row of a mirrored pair (i, j) (j, i); ``partner[k]`` the
    mirror's row (-1 if none); ``mismatch`` the first mirror row whose ``fn`` or ``ft`` differs from
    its pair's by more than ``tolerance`` relative (-1 if none), and ``column`` which (8 or 9).
    Whether a pair is still kept twice (its rows not adjacent) is for the caller to check.
    """
    n = i.size
    keep = np.zeros(n, dtype=np.bool_)
    partner = np.full(n, -1, dtype=np.int64)
    mismatch = -1
    column = 0
    k = 0
    while k < n:
        if j[k] < 0:
            keep[k] = True
            k += 1
            continue
        if k + 1 < n and j[k + 1] >= 0 and i[k + 1] == j[k] and j[k + 1] == i[k]:
            keep[k] = True
            partner[k] = k + 1
            if mismatch < 0:
                if abs(fn[k] - fn[k + 1]) > tolerance * max(abs(fn[k]), abs(fn[k + 1])) + 1e-300:
                    mismatch, column = k + 1, 8
                elif abs(ft[k] - ft[k + 1]) > tolerance * max(abs(ft[k]), abs(ft[k + 1])) + 1e-300:
                    mismatch, column = k + 1, 9
            k += 2
            continue
        keep[k] = True  # a partner that is fixed or a periodic ghost: one row only
        k += 1
    return keep, partner, mismatch, column


@njit(cache=True, error_model="numpy")
def pair_vectors(fn_signed, ft, normal, tangent, overlap, with_wall, i, j, radius, force_x, force_y, force_z,
                 branch_x, branch_y, branch_z):
    """The force on i and the branch vector of each contact of a ``.fstat`` frame (version >= 1), row by row.

    The same operations, in the same order, as NumPy's one array a step in
    :func:`granstat_mercurydpm.contacts.fstat_snapshot`: the force
    ``s (fn n + ft t)`` (``s`` -1 for a wall row, whose force MercuryDPM writes
    with the opposite sign), the branch vector ``arm n`` with ``arm`` =
    ``r_i - overlap / 2`` for a wall, ``-(r_i + r_j - overlap)`` for a pair;
    a radius NaN for an index outside ``radius``.
    """
    size = radius.size
    for k in range(fn_signed.size):
        wall = with_wall[k]
        sign = -1.0 if wall else 1.0
        n0 = normal[k, 0]
        n1 = normal[k, 1]
        n2 = normal[k, 2]
        fs = fn_signed[k]
        fk = ft[k]
        force_x[k] = sign * (fs * n0 + fk * tangent[k, 0])
        force_y[k] = sign * (fs * n1 + fk * tangent[k, 1])
        force_z[k] = sign * (fs * n2 + fk * tangent[k, 2])
        a = i[k]
        r_i = radius[a] if 0 <= a < size else np.nan
        if wall:
            arm = r_i - 0.5 * overlap[k]
        else:
            b = j[k]
            r_j = radius[b] if 0 <= b < size else np.nan
            arm = -(r_i + r_j - overlap[k])
        branch_x[k] = arm * n0
        branch_y[k] = arm * n1
        branch_z[k] = arm * n2


#: The columns of a ``.fstat`` row that :func:`frame_contacts` gathers, in its order: fn ft delta, the contact
#: point, the normal, the tangent.
GATHERED = (8, 9, 6, 3, 4, 5, 10, 11, 12, 13, 14, 15)


#: The largest magnitude of a column-2/3 value (``i`` or ``j``) read as an index: below 2**62, exact in an int64.
INDEX_LIMIT = 4.6e18


@njit(cache=True)
def _index(value):
    """Whether a column-2/3 value (``i`` or ``j``) is a whole number the NumPy path would cast as it is."""
    return abs(value) < INDEX_LIMIT and value == np.floor(value)


@njit(cache=True)
def frame_contacts(rows, tolerance):
    """The contacts of a ``.fstat`` frame's ``(n, 16)`` rows in one pass over them, when nothing needs a word.

    Returns ``(ok, keep, i, j, wall, columns)``: the rows that
    :func:`adjacent_pairs` keeps, their particle index and partner, whether the
    partner is a wall, and ``columns`` (12, m) the kept rows' columns of
    :data:`GATHERED`, each contiguous.  ``ok`` is False (and the arrays empty)
    where :func:`granstat_mercurydpm.contacts.fstat_contacts`'s NumPy path has
    something to say or to do: an ``i`` or ``j`` that is not a whole number (or
    beyond 2**62), a negative ``i``, a particle in contact with itself, a pair
    whose two rows disagree or are kept twice (not next to each other).
    """
    n = rows.shape[0]
    width = len(GATHERED)
    empty = np.zeros(0, dtype=np.int64)
    nothing = (False, empty, empty, empty, np.zeros(0, dtype=np.bool_), np.zeros((width, 0)))
    columns = np.empty((width, n))  # the rows not kept: pages never touched
    kept = np.empty(n, dtype=np.int64)
    i_kept = np.empty(n, dtype=np.int64)
    j_kept = np.empty(n, dtype=np.int64)
    wall = np.empty(n, dtype=np.bool_)
    lo = np.empty(n, dtype=np.int64)
    hi = np.empty(n, dtype=np.int64)
    m = 0
    pairs = 0
    k = 0
    while k < n:
        a = rows[k, 1]
        b = rows[k, 2]
        if not (a >= 0.0 and _index(a) and _index(b)):
            return nothing
        ik = np.int64(a)
        jk = np.int64(b)
        step = 1
        if jk >= 0:
            if ik == jk:
                return nothing
            if k + 1 < n:
                a2 = rows[k + 1, 1]
                b2 = rows[k + 1, 2]
                if not (a2 >= 0.0 and _index(a2) and _index(b2)):
                    return nothing
                if b2 >= 0.0 and np.int64(a2) == jk and np.int64(b2) == ik:  # its mirror: the same test as
                    for c in (8, 9):  # adjacent_pairs, fn then ft
                        x = rows[k, c]
                        y = rows[k + 1, c]
                        if abs(x - y) > tolerance * max(abs(x), abs(y)) + 1e-300:
                            return nothing
                    step = 2
            lo[pairs] = min(ik, jk)
            hi[pairs] = max(ik, jk)
            pairs += 1
        kept[m] = k
        i_kept[m] = ik
        j_kept[m] = jk
        wall[m] = jk < 0
        for c in range(width):
            columns[c, m] = rows[k, GATHERED[c]]
        m += 1
        k += step
    if has_repeated_pair(lo[:pairs], hi[:pairs], False):
        return nothing
    return True, kept[:m], i_kept[:m], j_kept[:m], wall[:m], columns[:, :m]
