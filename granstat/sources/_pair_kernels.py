"""numba kernel: whether a contact table lists one pair of particles twice.

An engine lists each interaction of two spheres once in a snapshot (YADE's
``O.interactions`` is keyed by the pair, Chrono::GPU and DEM-Engine write a
contact once; MercuryDPM writes each pair twice on purpose, side by side, and
its reader pairs them first).  A pair listed twice elsewhere is a file put
together wrongly (frames run together, a line doubled), and reading it would
count the contact twice in P(f) and in the coordination number.
"""

from __future__ import annotations

import numpy as np
from numba import njit

__all__ = ["has_repeated_pair", "has_repeated_pair_in_frames"]

#: A group of rows with one smaller id up to this size has its partners compared pair by pair, a larger one sorted.
_SMALL_GROUP = 16


@njit(cache=True)
def _repeat_in(partners, start, stop):
    """Whether ``partners[start:stop]`` holds one value twice."""
    if stop - start <= _SMALL_GROUP:
        for a in range(start, stop):
            for b in range(a + 1, stop):
                if partners[a] == partners[b]:
                    return True
        return False
    ordered = np.sort(partners[start:stop])  # a wall body of YADE touches thousands of spheres
    for k in range(1, ordered.size):
        if ordered[k] == ordered[k - 1]:
            return True
    return False


@njit(cache=True)
def _ends(a, b, ordered):
    """The (bucket, partner) ids of a row: ``(a, b)`` for an ordered pair, else the smaller id first."""
    if ordered:
        return a, b
    return min(a, b), max(a, b)


@njit(cache=True)
def has_repeated_pair(first, second, ordered=False):
    """Whether a pair ``(first[k], second[k])`` is there twice, in either order (``ordered``: in the same order,
    ``(i, j)`` and ``(j, i)`` being two listings); rows with a negative id (a wall: a sphere may touch one wall at
    two points, or two facets of it) are not compared.

    The rows are put in buckets by their smaller (``ordered``: first) id (a
    counting sort), and the other ids of each bucket marked in a stamp array
    (:func:`_bucketed`): O(n + largest id).  Where the ids are far beyond the
    rows' count (a stray 1e15), the same groups come from an argsort and
    their partners are compared, O(n log n).
    """
    n = first.size
    span = 0
    largest = 0
    for k in range(n):
        a, b = first[k], second[k]
        if a >= 0 and b >= 0:
            low, high = _ends(a, b, ordered)
            span = max(span, low + 1)
            largest = max(largest, high)
    if span == 0:
        return False
    if span > 4 * n + 1024:
        lo = np.full(n, -1, dtype=np.int64)
        hi = np.empty(n, dtype=np.int64)
        for k in range(n):
            a, b = first[k], second[k]
            if a >= 0 and b >= 0:
                lo[k], hi[k] = _ends(a, b, ordered)
        order = np.argsort(lo, kind="mergesort")
        partners = hi[order]
        group = 0
        for k in range(1, n + 1):
            if k == n or lo[order[k]] != lo[order[group]]:
                if lo[order[group]] >= 0 and k - group > 1 and _repeat_in(partners, group, k):
                    return True
                group = k
        return False
    if largest < (1 << 31) - 1 and largest <= 4 * n + 1024:
        return _bucketed(first, second, ordered, span, largest)
    return _bucketed_sorted(first, second, ordered, span)  # partners far apart: sorted in each bucket instead


@njit(cache=True)
def _fill_buckets(first, second, ordered, span, partners):
    """The rows' partner ids put in ``partners`` bucket by bucket (a counting sort by bucket id, below ``span``);
    returns each bucket's start (``span + 1`` offsets)."""
    start = np.zeros(span + 1, dtype=np.int64)
    for k in range(first.size):
        a, b = first[k], second[k]
        if a >= 0 and b >= 0:
            start[_ends(a, b, ordered)[0] + 1] += 1
    for d in range(span):
        start[d + 1] += start[d]
    fill = start[:span].copy()
    for k in range(first.size):
        a, b = first[k], second[k]
        if a >= 0 and b >= 0:
            low, high = _ends(a, b, ordered)
            partners[fill[low]] = high
            fill[low] += 1
    return start


@njit(cache=True)
def _bucketed(first, second, ordered, span, largest):
    """:func:`has_repeated_pair` for ids below ``span`` (bucket ids) and dense partner ids: the rows put in buckets
    (:func:`_fill_buckets`, int32 partners), then each bucket's partners marked in a stamp array indexed by partner
    id (the bucket's number): a partner met twice in one bucket is the repeat.  O(n + largest id)."""
    partners = np.empty(first.size, dtype=np.int32)
    start = _fill_buckets(first, second, ordered, span, partners)
    stamp = np.zeros(largest + 1, dtype=np.int32)
    for d in range(span):
        mark = d + 1
        for k in range(start[d], start[d + 1]):
            if stamp[partners[k]] == mark:
                return True
            stamp[partners[k]] = mark
    return False


@njit(cache=True)
def _bucketed_sorted(first, second, ordered, span):
    """:func:`_bucketed` where the partner ids are too far apart for a stamp array: each bucket's partners
    compared pair by pair (a few) or sorted (many)."""
    partners = np.empty(first.size, dtype=np.int64)
    start = _fill_buckets(first, second, ordered, span, partners)
    for d in range(span):
        if start[d + 1] - start[d] > 1 and _repeat_in(partners, start[d], start[d + 1]):
            return True
    return False


@njit(cache=True)
def has_repeated_pair_in_frames(first, second, bounds, ordered=False):
    """:func:`has_repeated_pair` of each frame of a table whose frame ``t`` is the rows ``bounds[t]:bounds[t + 1]``
    (a pair in two frames is two contacts): one frame at a time, each frame's buckets small enough for the cache."""
    for t in range(bounds.size - 1):
        if bounds[t + 1] - bounds[t] > 1 and has_repeated_pair(first[bounds[t]:bounds[t + 1]],
                                                               second[bounds[t]:bounds[t + 1]], ordered):
            return True
    return False
