"""numba kernel of the YADE interactions text: the snapshot's contact variables in one pass, into one block.

:func:`text_snapshot` does for a table with the standard columns (``fn``,
``fs``, ``cp``, ``n``, optionally ``penetrationDepth``) what
:func:`granstat_yade.contacts.contact_snapshot` does with NumPy, row by row
and with the same operations in the same order (so the same bits): the body
rows of ``id1``/``id2``, the normal force ``fn . n`` (einsum's order:
``0 + ((x + z) + y)``; ``|fn|`` where that is not finite), the tangential
force ``|fs|`` (``np.linalg.norm``'s order), the particles, the branch
vectors (``x1 - x2``, or the contact point minus the sphere's centre for a
boundary), the force on ``particle_i`` (``(fn + fs)`` times the flip's sign,
minus the clipped normal force), the contact points and overlaps.  It writes
every variable into a row of one ``(variables, m)`` block the caller hands
over (one allocation of a few MB, huge pages, instead of a dozen
half-megabyte arrays and their temporaries, each faulted in page by page in
a fresh process), and the rows of the boundary contacts into scratch arrays
(their wall names need the mean normal of each boundary: NumPy's
``nanmean``, in the caller).

Anything off the common case (an id that is not a body, an interaction of
two boundaries, a tensile contact under ``drop`` or ``raise``) stops the
kernel with a status, and the caller reads the table the NumPy way, which
names the error or applies the policy.
"""

from __future__ import annotations

import numpy as np
from numba import njit, prange

from granstat.sources._kernel_variants import njit_variant

__all__ = ["text_snapshot", "text_snapshot_parallel", "whole_ids", "NORMAL", "TANGENTIAL", "PARTICLE_I", "PARTICLE_J",
           "BRANCH", "FORCE", "CONTACT", "OVERLAP"]

#: Rows of the output block (``BRANCH``, ``FORCE``, ``CONTACT``: the first of three, x y z).
NORMAL, TANGENTIAL, PARTICLE_I, PARTICLE_J, BRANCH, FORCE, CONTACT, OVERLAP = 0, 1, 2, 3, 4, 7, 10, 13

_LIMIT = 2.0 ** 62  # ids beyond it: the NumPy path (its int64 conversion), never met in practice


@njit(cache=True)
def whole_ids(id1, id2):
    """Whether every id of the two columns is a whole number within int64's range."""
    for k in range(id1.size):
        a = id1[k]
        b = id2[k]
        if a != np.round(a) or b != np.round(b) or not (-_LIMIT < a < _LIMIT) or not (-_LIMIT < b < _LIMIT):
            return False
    return True


@njit(cache=True, inline="always")
def _row(ids, contiguous, body):
    """The row of body id ``body`` among the sorted ``ids`` (-1 if it is none)."""
    nb = ids.size
    if nb == 0:
        return -1
    if contiguous:
        row = body - ids[0]
        return row if 0 <= row < nb else -1
    row = np.searchsorted(ids, body)
    if row >= nb:
        row = nb - 1
    return row if ids[row] == body else -1


def _text_snapshot_impl(id1, id2, fnx, fny, fnz, fsx, fsy, fsz, cpx, cpy, cpz, nx, ny, nz, depth, has_depth, ids,
                        contiguous, positions, is_sphere, clip, offset, out, out_ids, wall_rows, wall_body, wall_flip,
                        wall_kind):
    """Fill ``out`` (float64 rows) and ``out_ids`` (the same block as int64) with one snapshot (module docstring).

    Returns ``(status, walls, negative)``: status 0 done, 1 an id that is
    not a body, 2 two boundaries, 3 a tensile contact and ``clip`` False;
    ``walls`` the boundary contacts (their rows, body rows and flips in
    ``wall_rows``, ``wall_body``, ``wall_flip``, in row order); ``negative``
    the tensile contacts (clipped).  ``wall_kind`` (uint8, one per row) is
    scratch: 0 two spheres, 1 a boundary as ``id1``, 2 a boundary as ``id2``.
    Each row is computed on its own (the rows split among numba's threads in
    :data:`text_snapshot_parallel`), the boundary rows gathered in order
    between the two passes.
    """
    m = id1.size
    unknown = 0
    two_boundaries = 0
    for k in prange(m):  # the rows and roles first: a boundary anywhere changes the branch vectors
        r1 = _row(ids, contiguous, np.int64(id1[k]))
        r2 = _row(ids, contiguous, np.int64(id2[k]))
        if r1 < 0 or r2 < 0:
            unknown += 1
            continue
        s1 = is_sphere[r1]
        s2 = is_sphere[r2]
        if not s1 and not s2:
            two_boundaries += 1
            continue
        flip = not s2
        i_row = r1 if flip else r2
        j_row = r2 if flip else r1
        out_ids[PARTICLE_I, k] = ids[i_row] + offset
        out_ids[PARTICLE_J, k] = ids[j_row] + offset
        wall_kind[k] = 0 if s1 and s2 else 2 if flip else 1
    if unknown:
        return 1, 0, 0
    if two_boundaries:
        return 2, 0, 0
    walls = 0
    for k in range(m):
        if wall_kind[k] != 0:
            flip = wall_kind[k] == 2
            wall_rows[walls] = k
            wall_body[walls] = _row(ids, contiguous, np.int64(id2[k] if flip else id1[k]))
            wall_flip[walls] = flip
            walls += 1
    negative = 0
    refused = 0
    for k in prange(m):
        a = fnx[k]
        b = fny[k]
        c = fnz[k]
        # np.einsum("ij,ij->i", fn, n)'s order: its SIMD loop holds the three products in one vector, then
        # adds its halves, (x + z) + y, to the output's 0 (checked bit for bit on the benchmark's 66 666 rows)
        signed = 0.0 + ((a * nx[k] + c * nz[k]) + b * ny[k])
        if not np.isfinite(signed) and np.isfinite(a) and np.isfinite(b) and np.isfinite(c):
            signed = np.sqrt((a * a + b * b) + c * c)
        x = fsx[k]
        y = fsy[k]
        z = fsz[k]
        out[TANGENTIAL, k] = np.sqrt((x * x + y * y) + z * z)
        tensile = signed < 0
        if tensile:
            if not clip:
                refused += 1
                continue
            negative += 1
            out[NORMAL, k] = 0.0
        else:
            out[NORMAL, k] = signed
        is_wall = wall_kind[k] != 0
        flip = wall_kind[k] == 2
        sign = -1.0 if flip else 1.0
        for axis in range(3):
            f = (a if axis == 0 else b if axis == 1 else c)
            s = (x if axis == 0 else y if axis == 1 else z)
            force = sign * (f + s)
            if tensile:
                force -= sign * f  # a clipped contact carries no normal force
            out[FORCE + axis, k] = force
        r1 = _row(ids, contiguous, np.int64(id1[k]))
        r2 = _row(ids, contiguous, np.int64(id2[k]))
        i_row = r1 if flip else r2
        j_row = r2 if flip else r1
        cp0 = cpx[k]
        cp1 = cpy[k]
        cp2 = cpz[k]
        out[CONTACT, k] = cp0
        out[CONTACT + 1, k] = cp1
        out[CONTACT + 2, k] = cp2
        if is_wall:  # the contact point seen from the sphere's centre
            out[BRANCH, k] = cp0 - positions[i_row, 0]
            out[BRANCH + 1, k] = cp1 - positions[i_row, 1]
            out[BRANCH + 2, k] = cp2 - positions[i_row, 2]
        else:
            for axis in range(3):
                out[BRANCH + axis, k] = positions[j_row, axis] - positions[i_row, axis]
        if has_depth:
            out[OVERLAP, k] = depth[k]
    if refused:
        return 3, walls, negative
    return 0, walls, negative


#: :func:`_text_snapshot_impl` row after row (small tables: no threads to start).
text_snapshot = njit_variant(_text_snapshot_impl, "serial")
#: The same, its two row passes split among numba's threads (large tables).
text_snapshot_parallel = njit_variant(_text_snapshot_impl, "parallel", parallel=True)
