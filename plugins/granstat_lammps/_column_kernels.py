"""Numba kernel of the LAMMPS reader's columnar path: a parsed frame's kept contacts, written into whole-file columns.

:func:`frame_contacts` does to one frame's parsed rows (the float block of
:mod:`granstat_lammps._kernels`) what
:func:`granstat_lammps.contacts.contact_snapshot` does, value for value, and
writes the kept contacts into the columns of :mod:`granstat_lammps.columnar`,
without the GIL.  The ids follow :func:`granstat_lammps._kernels.whole_ids`'
rule (:func:`~granstat_lammps._kernels.whole_id`).
"""

from __future__ import annotations

import numpy as np
from numba import njit

from granstat_lammps._kernels import whole_id

__all__ = ["frame_contacts", "COL_I", "COL_J", "COL_NORMAL", "COL_TANGENTIAL", "COL_FORCE_A", "COL_FORCE_B",
           "COL_BRANCH", "COL_OVERLAP", "COL_CONTACT", "SLOT_NORMAL", "SLOT_TANGENTIAL", "SLOT_FORCE", "SLOT_BRANCH",
           "SLOT_OVERLAP", "SLOT_CONTACT"]

#: Positions in the ``cols`` argument of :func:`frame_contacts` (each the frame's column index, -1 where absent).
COL_I, COL_J, COL_NORMAL, COL_TANGENTIAL, COL_FORCE_A, COL_FORCE_B, COL_BRANCH, COL_OVERLAP, COL_CONTACT = \
    0, 1, 2, 3, 4, 7, 10, 13, 14
#: Positions in the ``slots`` argument of :func:`frame_contacts` (each a row of ``fout``, -1 where not made).
SLOT_NORMAL, SLOT_TANGENTIAL, SLOT_FORCE, SLOT_BRANCH, SLOT_OVERLAP, SLOT_CONTACT = 0, 1, 2, 3, 4, 5
_GOLDEN = np.uint64(0x9E3779B97F4A7C15)
_MIX = np.uint64(0xC2B2AE3D27D4EB4F)
_INT64_MAX = np.int64(9223372036854775807)


@njit(cache=True, nogil=True)
def frame_contacts(data, cols, slots, length, force_unit, tensile_mode, fout, iout, offset, table, stats):
    """The kept contacts of one parsed frame, written straight into whole-file columns.

    What :func:`granstat_lammps.contacts.contact_snapshot` makes of a frame
    without an atom file, for the column layouts it covers
    (:func:`granstat_lammps.columnar.column_plan`), value for value: the ids
    (:func:`~granstat_lammps._kernels.whole_ids`' rule), the normal force ``F * force_unit`` and the
    tangential one, zero-force rows dropped, tensile rows clipped or dropped
    (:func:`~granstat_lammps._kernels.classify_contacts`), repeated pairs (either order, the first
    one kept) dropped, and per kept row the total force ``(a + b) *
    force_unit`` (``b`` absent: ``a * force_unit``), the branch vector
    ``-(b * length)``, the overlap and the contact point ``* length``.
    One pass over the rows: whether a row is kept is known at that row.

    Parameters
    ----------
    data : (n, n_cols) float64
        The frame's rows (finite: the caller takes only frames the parser
        saw no NaN or infinity in).
    cols : int64[17]
        The frame's column of each input (-1: absent): ``COL_I``, ``COL_J``,
        ``COL_NORMAL``, ``COL_TANGENTIAL``, ``COL_FORCE_A`` (3), ``COL_FORCE_B``
        (3), ``COL_BRANCH`` (3), ``COL_OVERLAP``, ``COL_CONTACT`` (3).
    slots : int64[6]
        The row of ``fout`` of each output (``SLOT_*``; a vector takes three rows); -1: not made.
    tensile_mode : int
        0 clip, 1 drop, 2 raise.
    fout, iout : (k, capacity) float64, (2, capacity) int64
        The whole-file columns; the kept rows go to ``offset``, ``offset + 1``, ...
        (written also where the frame is declined: the caller then ignores them).
    table : int64[2, 2**m] with 2**m >= 2 n
        Scratch (the pairs seen).
    stats : int64[6]
        Written: status (0: done; 1: the frame is the per-snapshot reader's
        to read: an id that is not a positive whole number, an atom in contact
        with itself, a non-finite force, a tensile force with ``tensile_mode``
        2, a pair key beyond int64), rows kept, zero-force rows, tensile
        rows, repeated pairs dropped, and whether some branch vector has a
        nonzero z (after the unit).
    """
    n = data.shape[0]
    ci = cols[COL_I]
    cj = cols[COL_J]
    cn = cols[COL_NORMAL]
    ct = cols[COL_TANGENTIAL]
    cb = cols[COL_BRANCH]
    ca = cols[COL_FORCE_A]
    cf = cols[COL_FORCE_B]
    co = cols[COL_OVERLAP]
    cc = cols[COL_CONTACT]
    s_n = slots[SLOT_NORMAL]
    s_t = slots[SLOT_TANGENTIAL]
    s_f = slots[SLOT_FORCE]
    s_b = slots[SLOT_BRANCH]
    s_o = slots[SLOT_OVERLAP]
    s_c = slots[SLOT_CONTACT]
    has_t = ct >= 0
    size = table.shape[1]
    bits = 1
    while (1 << bits) < size:
        bits += 1
    shift = np.uint64(64 - bits)
    mask = size - 1
    for h in range(size):
        table[0, h] = 0
    zeros = 0
    tensile = 0
    dups = 0
    lo_max = np.int64(0)
    hi_max = np.int64(0)
    z_nonzero = 0
    stats[0] = 1
    m = offset
    for k in range(n):
        ok_i, a = whole_id(data[k, ci])
        ok_j, b = whole_id(data[k, cj])
        if not (ok_i and ok_j) or a == b:
            return
        f = data[k, cn] * force_unit
        t = data[k, ct] * force_unit if has_t else 0.0
        if not (np.isfinite(f) and np.isfinite(t)):
            return
        if cb >= 0 and data[k, cb + 2] * length != 0.0:
            z_nonzero = 1
        kept = True
        if f == 0.0 and t == 0.0:
            kept = False
            zeros += 1
        elif f < 0.0:
            tensile += 1
            if tensile_mode == 2:
                return
            if tensile_mode == 1:
                kept = False
            else:
                f = 0.0
        lo = min(a, b)
        hi = max(a, b)
        lo_max = max(lo_max, lo)
        hi_max = max(hi_max, hi)
        h = np.int64(((np.uint64(lo) * _GOLDEN) ^ (np.uint64(hi) * _MIX)) >> shift)
        while True:
            if table[0, h] == 0:
                table[0, h] = lo
                table[1, h] = hi
                break
            if table[0, h] == lo and table[1, h] == hi:  # a repeat: the first of the pair is kept
                if kept:
                    dups += 1
                kept = False
                break
            h = (h + 1) & mask
        if not kept:
            continue
        fout[s_n, m] = f
        if s_t >= 0:
            fout[s_t, m] = t
        if s_f >= 0:
            for axis in range(3):
                if cf >= 0:
                    fout[s_f + axis, m] = (data[k, ca + axis] + data[k, cf + axis]) * force_unit
                else:
                    fout[s_f + axis, m] = data[k, ca + axis] * force_unit
        if s_b >= 0:
            for axis in range(3):
                fout[s_b + axis, m] = -(data[k, cb + axis] * length)
        if s_o >= 0:
            fout[s_o, m] = data[k, co] * length
        if s_c >= 0:
            for axis in range(3):
                fout[s_c + axis, m] = data[k, cc + axis] * length
        iout[0, m] = a
        iout[1, m] = b
        m += 1
    if lo_max > (_INT64_MAX - hi_max) // (hi_max + 1):
        return  # the per-snapshot reader's pair key lo * (max + 1) + hi would wrap: its answer, not this one
    stats[0] = 0
    stats[1] = m - offset
    stats[2] = zeros
    stats[3] = tensile
    stats[4] = dups
    stats[5] = z_nonzero
