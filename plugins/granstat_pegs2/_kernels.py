"""numba kernels of the PeGS2 reader: the other fit of each pair of a frame's rows, the particle rows of ids, a
boundary row written twice."""

from __future__ import annotations

import numpy as np
from numba import njit

__all__ = ["pair_partners", "frame_partners", "frame_rows", "doubled_wall_rows"]


@njit(cache=True)
def pair_partners(id1, id2):
    """For each row (i, j) of a frame the row of (j, i), or -1 (a wall row, j = -1, or a pair fitted once).

    The rows are put in buckets by their fitted disc ``i`` (a counting sort,
    stable: each bucket in file order); the mirror of (i, j) is the first row
    of bucket ``j`` whose other disc is ``i`` (a row given twice pairs with
    the first of its mirrors).  O(rows + discs), a disc having a few contacts.
    """
    n = id1.size
    partner = np.full(n, -1, dtype=np.int64)
    if n == 0:
        return partner
    span = 0
    for k in range(n):
        span = max(span, id1[k] + 1, id2[k] + 1)
    start = np.zeros(span + 1, dtype=np.int64)
    for k in range(n):
        if id1[k] >= 0:
            start[id1[k] + 1] += 1
    for d in range(span):
        start[d + 1] += start[d]
    fill = start[:-1].copy()
    rows = np.empty(n, dtype=np.int64)
    for k in range(n):
        if id1[k] >= 0:
            rows[fill[id1[k]]] = k
            fill[id1[k]] += 1
    for k in range(n):
        j = id2[k]
        if j < 0:
            continue
        for at in range(start[j], start[j + 1]):
            m = rows[at]
            if id2[m] == id1[k]:
                partner[k] = m
                break
    return partner


@njit(cache=True)
def frame_partners(id1, id2, bounds):
    """:func:`pair_partners` of each frame ``[bounds[t], bounds[t + 1])`` of the rows, as rows of the whole table."""
    partner = np.full(id1.size, -1, dtype=np.int64)
    for t in range(bounds.size - 1):
        a, b = bounds[t], bounds[t + 1]
        local = pair_partners(id1[a:b], id2[a:b])
        for k in range(b - a):
            if local[k] >= 0:
                partner[a + k] = a + local[k]
    return partner


@njit(cache=True)
def frame_rows(wanted, bounds, ids, particle_bounds, wall):
    """The particle row of each ``wanted`` id among its frame's sorted ``ids``, and the first row not found (-1).

    Frame ``t`` has the rows ``[bounds[t], bounds[t + 1])`` and the particles
    ``[particle_bounds[t], particle_bounds[t + 1])`` (rows of the whole
    particle table).  With ``wall``, an id of -1 (the boundary) takes the
    frame's first particle row (its values are not used).  A frame whose ids
    run in a row (PeGS2's 1..n) is looked up by subtraction, another by
    bisection.
    """
    rows = np.zeros(wanted.size, dtype=np.int64)
    for t in range(bounds.size - 1):
        p, q = particle_bounds[t], particle_bounds[t + 1]
        in_a_row = q > p and ids[q - 1] - ids[p] == q - p - 1
        for k in range(bounds[t], bounds[t + 1]):
            w = wanted[k]
            if wall and w == -1:
                rows[k] = p
                continue
            if q == p:
                return rows, k
            if in_a_row:
                r = w - ids[p]
                if r < 0 or r >= q - p:
                    return rows, k
                rows[k] = p + r
            else:
                r = p + np.searchsorted(ids[p:q], w)
                if r >= q or ids[r] != w:
                    return rows, k
                rows[k] = r
    return rows, -1


@njit(cache=True)
def doubled_wall_rows(id1, id2, ft, fn, bounds):
    """``(earlier, later)``: the first boundary row (``id2 = -1``) of a frame that repeats an earlier one of the
    same frame exactly (the same disc, ``Ft`` and ``Fn``), or ``(-1, -1)``.  A disc in a corner has two boundary
    rows, each fitted on its own; two with the same fitted forces are one line written twice.  Rows whose two
    forces are both 0 are not compared: two unloaded boundary contacts of one disc would look the same."""
    best_earlier, best_later = -1, -1
    for t in range(bounds.size - 1):
        a, b = bounds[t], bounds[t + 1]
        walls = np.flatnonzero(id2[a:b] == -1) + a
        if walls.size < 2:
            continue
        order = walls[np.argsort(id1[walls], kind="mergesort")]  # stable: each disc's rows in file order
        group = 0
        for k in range(1, order.size + 1):
            if k == order.size or id1[order[k]] != id1[order[group]]:
                for p in range(group, k):
                    for q in range(p + 1, k):
                        r, s = order[p], order[q]
                        if ft[r] == ft[s] and fn[r] == fn[s] and (ft[r] != 0 or fn[r] != 0) \
                                and (best_later < 0 or s < best_later):
                            best_earlier, best_later = r, s
                group = k
        if best_later >= 0:
            return best_earlier, best_later
    return best_earlier, best_later
