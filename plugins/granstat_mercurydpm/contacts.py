"""One snapshot's contacts from MercuryDPM's rows: forces on ``i``, branch vectors, contact points, walls.

From a ``.fstat`` frame (:func:`fstat_contacts`, then :func:`fstat_snapshot`):

* a particle pair is written twice, as (i, j) and (j, i) with the normal and
  tangent negated; one row is kept (the one with i < j where both are there:
  a fixed partner or a periodic ghost has only one), and the two must agree
  on ``fn`` and ``ft`` (a file whose two rows differ is refused);
* the force on ``i`` is ``fn n + ft t`` for a pair, and ``-(fn n + ft t)`` for a
  wall row (MercuryDPM writes wall rows with the opposite sign; checked
  against the restart's forces in ``SOURCES.md``);
* the normal force is ``fn`` (signed: viscous damping makes a few slightly
  negative; the ``tensile`` policy clips, drops or refuses them), the
  tangential force ``ft``, the overlap ``delta``;
* the branch vector from ``i`` to ``j`` is ``-(r_i + r_j - delta) n`` (n is along
  ``x_i - x_j``: exact for spheres, across periodic boundaries too) and, for a
  wall, ``(r_i - delta/2) n`` to the contact point; the contact point is the
  file's (fstat version 1) or, for older files that write the midpoint of the
  centres (of a periodic image, for a pair across a periodic boundary), the
  point at ``r_i - delta/2`` from ``i``'s centre towards the partner.

Particle ids are MercuryDPM's index (``.fstat``) or id (restart) plus one
(:data:`ID_OFFSET`): granstat's ids are positive.

From a restart (:func:`restart_snapshot`): ``force`` acts on the first id,
the normal is along the line of centres (the minimum image across the
periodic boundaries), and for a wall along the line from the centre to the
contact point, the overlap ``r_P + r_I - |x_P - x_I|`` (wall:
``2 (r_P - |c - x_P|)``).
"""

from __future__ import annotations

import numpy as np

from granstat.errors import InputError
from granstat.sources._pair_kernels import has_repeated_pair
from granstat.sources.contacts import repeated_row
from granstat_mercurydpm._pairs import INDEX_LIMIT, adjacent_pairs, frame_contacts, pair_vectors

__all__ = ["ID_OFFSET", "TENSILE_CHOICES", "fstat_contacts", "fstat_snapshot", "restart_contacts", "restart_snapshot",
           "apply_tensile", "minimum_image"]

TENSILE_CHOICES = ("clip", "drop", "raise")
#: granstat's particle ids are positive (the network reads ids <= 0 as walls): MercuryDPM's index or id + 1.
ID_OFFSET = 1
#: Relative tolerance on the two rows of a pair (the file's 10 significant digits).
PAIR_TOLERANCE = 1e-8


def fstat_contacts(rows: np.ndarray, frame) -> dict:
    """The contacts of one ``.fstat`` frame, one row per contact (see the module docstring)."""
    ok, keep, i, j, with_wall, columns = frame_contacts(rows, PAIR_TOLERANCE)
    if ok:  # one numba pass: the same contacts as below, each column contiguous
        _refuse_doubled_wall_rows(rows, frame)
        return {
            "row": keep, "i": i, "j": j, "with_wall": with_wall, "wall_index": np.where(with_wall, -j - 1, -1),
            "fn": columns[0], "ft": columns[1], "overlap": columns[2], "point": columns[3:6].T,
            "normal": columns[6:9].T, "tangent": columns[9:12].T,
        }
    # something to refuse, or a pair's rows apart: the NumPy path, which names the row
    i_float, j_float = rows[:, 1], rows[:, 2]
    # whole numbers that an int64 holds (inf and nan are not): _pairs._index's test
    whole = (i_float == np.round(i_float)) & (j_float == np.round(j_float)) & (i_float >= 0) \
        & (np.abs(i_float) < INDEX_LIMIT) & (np.abs(j_float) < INDEX_LIMIT)
    if not whole.all():
        k = int(np.flatnonzero(~whole)[0])
        raise InputError(f"columns 2-3 (i, j) must be a particle index and a partner, not {i_float[k]:g} "
                         f"{j_float[k]:g}", file=frame.file, line=frame.line + k, column=2)
    _refuse_doubled_wall_rows(rows, frame)
    i = i_float.astype(np.int64)
    j = j_float.astype(np.int64)
    wall = j < 0
    # MercuryDPM writes a pair's two rows one after the other: pair them, and check them, in one pass
    keep, partner, mismatch, column = adjacent_pairs(i, j, np.ascontiguousarray(rows[:, 8]),
                                                       np.ascontiguousarray(rows[:, 9]), PAIR_TOLERANCE)
    kept = np.flatnonzero(keep & ~wall)
    lo, hi = np.minimum(i[kept], j[kept]), np.maximum(i[kept], j[kept])
    if (lo == hi).any():
        k = int(kept[np.flatnonzero(lo == hi)[0]])
        raise InputError(f"particle {i[k]} in contact with itself", file=frame.file, line=frame.line + k, column=3)
    if has_repeated_pair(lo, hi, False):  # rows of a pair apart from each other: pair them by sorting
        return _sorted_contacts(rows, frame, i, j, wall)
    if mismatch >= 0:
        _check_mirrors(rows, frame, i, j, np.array([mismatch - 1]), np.array([mismatch]))  # raises, naming it
    return _contacts(rows, np.flatnonzero(keep), i, j, wall)


def _refuse_doubled_wall_rows(rows: np.ndarray, frame) -> None:
    """Refuse a wall row written twice: the same particle, wall and contact point (columns 2-6).  A particle has
    one interaction with a wall, or with a non-convex one several at other points, never two at one point; the
    particle-wall pairs are bucketed first (O(n)), their rows compared only where one repeats."""
    wall = np.flatnonzero(rows[:, 2] < 0)
    if wall.size < 2 or not has_repeated_pair(rows[wall, 1].astype(np.int64), (-rows[wall, 2]).astype(np.int64),
                                              True):
        return
    found = repeated_row(rows[wall, 1:6])
    if found is not None:
        a, b = int(wall[found[0]]), int(wall[found[1]])
        raise InputError(f"the contact of particle {rows[b, 1]:g} with wall {-rows[b, 2] - 1:g} at one point is "
                         f"written twice (also at line {frame.line + a})", file=frame.file, line=frame.line + b)


def _check_mirrors(rows, frame, i, j, a, b) -> None:
    """The two rows of each pair agree on fn and ft."""
    for column, name in ((8, "fn"), (9, "ft")):
        scale = np.maximum(np.abs(rows[a, column]), np.abs(rows[b, column]))
        differ = np.abs(rows[a, column] - rows[b, column]) > PAIR_TOLERANCE * scale + 1e-300
        if differ.any():
            first = np.flatnonzero(differ)[0]
            k = int(b[first])
            raise InputError(f"the two rows of the pair ({i[k]}, {j[k]}) disagree on {name} "
                             f"({rows[a[first], column]:.10g} and {rows[k, column]:.10g})",
                             file=frame.file, line=frame.line + k, column=column + 1)


def _contacts(rows, keep, i, j, wall) -> dict:
    r = np.take(rows, keep, axis=0)  # several times faster than rows[keep] for a (n, 16) block
    with_wall = wall[keep]
    return {
        "row": keep, "i": i[keep], "j": j[keep], "with_wall": with_wall,
        "wall_index": np.where(with_wall, -j[keep] - 1, -1),
        "fn": r[:, 8], "ft": r[:, 9], "overlap": r[:, 6], "point": r[:, 3:6],
        "normal": r[:, 10:13], "tangent": r[:, 13:16],
    }


def _sorted_contacts(rows, frame, i, j, wall) -> dict:
    """One row per pair when a pair's two rows are not next to each other (found by sorting)."""
    pairs = np.flatnonzero(~wall)
    lo, hi = np.minimum(i[pairs], j[pairs]), np.maximum(i[pairs], j[pairs])
    order = np.lexsort((i[pairs] > j[pairs], hi, lo))
    ranked = pairs[order]
    lo, hi = lo[order], hi[order]
    first = np.ones(ranked.size, dtype=bool)
    first[1:] = (lo[1:] != lo[:-1]) | (hi[1:] != hi[:-1])
    starts = np.flatnonzero(first)
    sizes = np.diff(np.append(starts, ranked.size))
    if (sizes > 2).any():
        k = int(ranked[starts[np.flatnonzero(sizes > 2)[0]]])
        raise InputError(f"the pair ({min(i[k], j[k])}, {max(i[k], j[k])}) is written more than twice in one frame",
                         file=frame.file, line=frame.line + k)
    twice = starts[sizes == 2]
    _check_mirrors(rows, frame, i, j, ranked[twice], ranked[twice + 1])
    return _contacts(rows, np.sort(np.concatenate([ranked[starts], np.flatnonzero(wall)])), i, j, wall)


def apply_tensile(contacts: dict, tensile: str, *, file: str, line) -> tuple[dict, int]:
    """The contacts with tensile (negative) normal forces clipped to 0, dropped, or refused; and their count."""
    negative = contacts["fn"] < 0
    count = int(negative.sum())
    if not count:
        return contacts, 0
    if tensile == "raise":
        k = int(np.flatnonzero(negative)[0])
        where = line(contacts, k) if callable(line) else line
        raise InputError(f"{count} contacts have a negative (tensile) normal force, the first "
                         f"{contacts['fn'][k]:.6g}; tensile='clip' sets them to 0, 'drop' leaves them out",
                         file=file, line=where, parameter="tensile")
    if tensile == "drop":
        return {k: v[~negative] for k, v in contacts.items()}, count
    clipped = dict(contacts)
    clipped["fn"] = np.where(negative, 0.0, contacts["fn"])
    clipped["fn_signed"] = contacts["fn"]
    return clipped, count


def fstat_snapshot(contacts: dict, version: int, radius: np.ndarray, position: np.ndarray | None,
                   wall_ids: np.ndarray) -> dict:
    """The snapshot (for :func:`granstat.dataset.from_snapshots`) of one frame's contacts.

    ``radius`` and ``position`` are indexed by particle index (NaN where unknown);
    ``wall_ids`` are granstat's ids of the wall rows, in order.
    """
    i, j, with_wall = contacts["i"], contacts["j"], contacts["with_wall"]
    n, t = contacts["normal"], contacts["tangent"]
    fn_signed = contacts.get("fn_signed", contacts["fn"])
    overlap = contacts["overlap"]
    m = i.size
    force = [np.empty(m) for _ in range(3)]
    branch = [np.empty(m) for _ in range(3)]
    pair_vectors(np.asarray(fn_signed, dtype=np.float64), np.asarray(contacts["ft"], dtype=np.float64), n, t,
                 overlap, with_wall, i, j, np.asarray(radius, dtype=np.float64), *force, *branch)  # one pass
    if version >= 1:
        point = contacts["point"]
    else:  # the file's midpoint may be that of a periodic image: the point from i's centre instead
        r_i = _lookup(radius, i)
        x_i = _lookup_rows(position, i) if position is not None else np.full((i.size, 3), np.nan)
        toward = np.where(with_wall, 1.0, -1.0)[:, None] * n
        point = x_i + (r_i - 0.5 * overlap)[:, None] * toward
    particle_j = j + 1  # granstat's ids are positive: MercuryDPM's index + 1 (ID_OFFSET)
    particle_j[with_wall] = wall_ids
    return {  # float64 and int64 already (the rows' columns, the kernel's): no copies
        "normal_force": contacts["fn"].astype(np.float64, copy=False),
        "tangential_force": contacts["ft"].astype(np.float64, copy=False),
        "particle_i": i + ID_OFFSET, "particle_j": particle_j,
        "overlap": overlap,
        "force_x": force[0], "force_y": force[1], "force_z": force[2],
        "branch_x": branch[0], "branch_y": branch[1], "branch_z": branch[2],
        "contact_x": point[:, 0], "contact_y": point[:, 1], "contact_z": point[:, 2],
        "wall_index": (contacts["wall_index"].astype(np.int64, copy=False),
                       {"units": "1", "long_name": "MercuryDPM wall index of a wall contact (-1: a particle pair)"}),
    }


def _lookup(values: np.ndarray, index: np.ndarray) -> np.ndarray:
    out = np.full(index.size, np.nan)
    inside = (index >= 0) & (index < values.size)
    out[inside] = values[index[inside]]
    return out


def _lookup_rows(values: np.ndarray, index: np.ndarray) -> np.ndarray:
    out = np.full((index.size, 3), np.nan)
    inside = (index >= 0) & (index < values.shape[0])
    out[inside] = values[index[inside]]
    return out


def minimum_image(d: np.ndarray, shifts: list) -> np.ndarray:
    """``d`` (n, 3) reduced by the periodic shift vectors (the nearest image along each)."""
    d = d.copy()
    for shift in shifts:
        s = np.asarray(shift, dtype=float)
        length2 = float(s @ s)
        if length2 > 0:
            d -= np.round(d @ s / length2)[:, None] * s
    return d


def restart_contacts(restart) -> dict:
    """The contacts of a restart's interactions (the keys of :func:`fstat_contacts`, and the force on ``i``,
    the branch vector and, for walls, the outward normal ``u``)."""
    file = restart.file
    ids = restart.particle_id
    order = np.argsort(ids, kind="stable")
    sorted_ids = ids[order]

    def rows_of(values, what):
        # (no particles, Particles 0: every interaction names a missing one)
        at = np.minimum(np.searchsorted(sorted_ids, values), max(sorted_ids.size - 1, 0))
        bad = sorted_ids[at] != values if sorted_ids.size else np.ones(values.size, dtype=bool)
        if bad.any():
            raise InputError(f"an interaction names {what} {int(values[np.flatnonzero(bad)[0]])}, which is not "
                             f"among the Particles", file=file)
        return order[at]

    first = rows_of(restart.first, "particle")
    with_wall = restart.with_wall
    partner = np.where(with_wall, 0, restart.partner)
    second = rows_of(partner, "particle") if partner.size else partner
    x_p = restart.position[first]
    r_p = restart.radius[first]
    d_pair = minimum_image(restart.position[second] - x_p, restart.periodic_shifts)
    d_wall = restart.contact_point - x_p
    d = np.where(with_wall[:, None], d_wall, d_pair)
    distance = np.linalg.norm(d, axis=1)
    if (distance == 0).any():
        raise InputError("an interaction whose two centres (or centre and contact point) coincide", file=file)
    u = d / distance[:, None]  # from the first particle towards the partner (a wall: its outward normal)
    force = restart.force
    fn = -(force * u).sum(axis=1)
    tangential = force + fn[:, None] * u
    overlap = np.where(with_wall, 2.0 * (r_p - distance), r_p + restart.radius[second] - distance)
    contacts = {"i": ids[first], "j": np.where(with_wall, restart.partner, ids[second]), "with_wall": with_wall,
                "fn": fn, "ft": np.linalg.norm(tangential, axis=1), "overlap": overlap,
                "force": force, "branch": d, "point": restart.contact_point,
                "wall_index": np.where(with_wall, restart.partner, -1), "u": u}
    return contacts


def restart_snapshot(contacts: dict, wall_ids: np.ndarray) -> dict:
    """The snapshot of a restart's contacts (after :func:`apply_tensile`); ``wall_ids`` for its wall contacts."""
    particle_j = contacts["j"] + ID_OFFSET
    particle_j[contacts["with_wall"]] = wall_ids
    force, branch, point = contacts["force"], contacts["branch"], contacts["point"]
    return {
        "normal_force": contacts["fn"], "tangential_force": contacts["ft"],
        "particle_i": contacts["i"] + ID_OFFSET, "particle_j": particle_j, "overlap": contacts["overlap"],
        "force_x": force[:, 0], "force_y": force[:, 1], "force_z": force[:, 2],
        "branch_x": branch[:, 0], "branch_y": branch[:, 1], "branch_z": branch[:, 2],
        "contact_x": point[:, 0], "contact_y": point[:, 1], "contact_z": point[:, 2],
        "wall_index": (contacts["wall_index"].astype(np.int64, copy=False),
                       {"units": "1", "long_name": "MercuryDPM wall id of a wall contact (-1: a particle pair)"}),
    }
