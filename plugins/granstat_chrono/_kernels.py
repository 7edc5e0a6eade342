"""numba kernel of the ``deme`` reader: a snapshot of sphere-sphere contacts in one pass over the rows.

:func:`pair_contacts` computes, row by row, what ``deme_snapshot``'s NumPy
path computes with one array a step (the normal, the signed normal force,
the tangential force, the clipped force, the branch vector, the overlap),
each value by the same IEEE operations in the same order, and writes it
straight into the column the dataset keeps: no ``(m, 3)`` temporaries.  The
one sum whose order NumPy does not fix is the dot product ``f . n``
(``np.einsum("ij,ij->i")``): the kernel adds ``(f0 n0 + f2 n2) + f1 n1`` to
``+0``, what einsum does on x86-64 for rows of three, and the reader uses
the kernel only after checking, once per process, that it gives the NumPy
path's bits on a probe snapshot (``granstat_chrono.deme.fused_matches``).
"""

from __future__ import annotations

import numpy as np
from numba import njit

__all__ = ["pair_ids", "pair_contacts"]

#: Where the normal of a contact comes from (``mode``).
NORMAL_COLUMNS = 0
NORMAL_FROM_POINT = 1
NORMAL_FROM_CENTRES = 2


@njit(cache=True)
def pair_ids(geo_a, geo_b, n_spheres, id_offset, particle_i, particle_j):
    """The particle ids of each row (``geo + id_offset``, int64) where every id of both columns is a sphere row
    (a whole number from 0 to ``n_spheres - 1``); returns False at the first that is not (the caller's NumPy
    checks then name it): the rows ``body_ids`` and the sphere-range check of ``table_snapshot`` accept, as
    ``values.astype(np.int64)`` converts them."""
    for k in range(geo_a.size):
        a = geo_a[k]
        b = geo_b[k]
        if not (a >= 0.0 and a < n_spheres and np.floor(a) == a and b >= 0.0 and b < n_spheres
                and np.floor(b) == b):  # NaN fails every test
            return False
        particle_i[k] = np.int64(a) + id_offset
        particle_j[k] = np.int64(b) + id_offset
    return True


@njit(cache=True, error_model="numpy")  # IEEE division: 0 / 0 is NaN, as in NumPy
def pair_contacts(fx, fy, fz, cx, cy, cz, nx, ny, nz, sx, sy, sz, radius, id_a, id_b, id_offset, mode, force_unit,
                  length, clip, normal, tangential, force_x, force_y, force_z, contact_x, contact_y, contact_z, branch_x,
                  branch_y, branch_z, overlap):
    """Fill the output columns of a snapshot whose rows are all sphere-sphere contacts.

    ``f*`` the forces on A, ``c*`` the contact points (empty without them),
    ``n*`` the normal columns (empty unless ``mode`` is
    :data:`NORMAL_COLUMNS`), ``s*`` and ``radius`` the spheres, ``id_a``,
    ``id_b`` their rows plus ``id_offset`` (:func:`pair_ids`'s particle ids); ``force_unit`` and ``length`` the units' factors
    (applied only when not 1, as the NumPy path does).  ``clip``: a negative
    signed normal force is written as 0 and the force keeps only its
    tangential part.  The force and contact outputs may be the input
    columns themselves (each row is read before it is written).  Returns
    ``(negatives, nan_branch)``: the rows with a negative signed normal force
    and whether a branch vector holds a NaN.
    """
    negatives = 0
    nan_branch = False
    for k in range(fx.size):
        a = id_a[k] - id_offset
        b = id_b[k] - id_offset
        f0 = fx[k]
        f1 = fy[k]
        f2 = fz[k]
        if force_unit != 1.0:
            f0 = f0 * force_unit
            f1 = f1 * force_unit
            f2 = f2 * force_unit
        xa0 = sx[a]
        xa1 = sy[a]
        xa2 = sz[a]
        e0 = sx[b] - xa0
        e1 = sy[b] - xa1
        e2 = sz[b] - xa2
        if cx.size:
            c0 = cx[k]
            c1 = cy[k]
            c2 = cz[k]
            if length != 1.0:
                c0 = c0 * length
                c1 = c1 * length
                c2 = c2 * length
            contact_x[k] = c0
            contact_y[k] = c1
            contact_z[k] = c2
        if mode == NORMAL_COLUMNS:
            n0 = nx[k]
            n1 = ny[k]
            n2 = nz[k]
        else:
            if mode == NORMAL_FROM_POINT:
                v0 = c0 - xa0
                v1 = c1 - xa1
                v2 = c2 - xa2
            else:
                v0 = e0
                v1 = e1
                v2 = e2
            size = np.sqrt((v0 * v0 + v1 * v1) + v2 * v2)
            n0 = v0 / size
            n1 = v1 / size
            n2 = v2 / size
        signed = -(((f0 * n0 + f2 * n2) + f1 * n1) + 0.0)  # einsum's sum starts from +0: no -0 result
        t0 = n0 * signed + f0
        t1 = n1 * signed + f1
        t2 = n2 * signed + f2
        tangential[k] = np.sqrt((t0 * t0 + t1 * t1) + t2 * t2)
        if signed < 0:
            negatives += 1
            if clip:
                normal[k] = 0.0
                f0 = f0 + signed * n0
                f1 = f1 + signed * n1
                f2 = f2 + signed * n2
            else:
                normal[k] = signed
        else:
            normal[k] = signed
        force_x[k] = f0
        force_y[k] = f1
        force_z[k] = f2
        branch_x[k] = e0
        branch_y[k] = e1
        branch_z[k] = e2
        if e0 != e0 or e1 != e1 or e2 != e2:
            nan_branch = True
        overlap[k] = (radius[a] + radius[b]) - np.sqrt((e0 * e0 + e1 * e1) + e2 * e2)
    return negatives, nan_branch
