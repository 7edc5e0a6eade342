"""YADE's interactions as one snapshot of the canonical dataset.

YADE stores an interaction once, with ``id1 < id2`` (a wall, created
first, is id1), and gives ``i.phys.normalForce`` and ``i.phys.shearForce``
as the force **on id2**; ``i.geom.normal`` points from id1 to id2.  In the
canonical dataset ``particle_i`` is id2 (the sphere of a wall contact) and
``particle_j`` id1, so the force on ``particle_i`` is ``fn + fs`` as YADE
writes it (an interaction whose id2 is not a sphere is turned round:
``particle_i = id1`` and the force ``-(fn + fs)``).  The normal force is
``fn . n`` (positive in compression: YADE's repulsive ``fn`` points along
``n`` onto id2), the tangential force ``|fs|``, the overlap
``penetrationDepth``.  Branch vectors run from the centre of
``particle_i`` to that of ``particle_j``, or, for a wall, to the contact
point (``i.geom.contactPoint``; without it ``x_i - (r_i - overlap/2) n``).

Particle ids are YADE's body ids + 1 (:data:`ID_OFFSET`: granstat's ids
are positive, and YADE numbers its bodies from 0).  A wall body becomes the canonical wall of its inward normal (the mean
``n`` of its contacts, from the wall into the pack): +z bottom, -z top,
+x left, -x right, +y front, -y back, anything else "other"
(:func:`granstat.sources.contacts.wall_from_normal`); ``walls=`` names
them by hand.  YADE's ``getStress`` uses the wall's ``state.pos`` as its
"centre" instead, which is why that tensor is not symmetric; the branch
vector to the contact point is the one :mod:`granstat.network` uses.
"""

from __future__ import annotations

from collections.abc import Mapping

import numpy as np

from granstat.dataset import WALL_IDS
from granstat.errors import InputError
from granstat.sources.boxes import box_entries, box_from_walls, grain_roles
from granstat.sources.contacts import apply_tensile, lengths, wall_from_normal

__all__ = ["Bodies", "contact_snapshot", "boundary_walls", "load_and_box", "wall_names", "ID_OFFSET"]

#: granstat's particle ids are positive (ids <= 0 are walls): a YADE body's particle id is its id + 1.
ID_OFFSET = 1


class Bodies:
    """The bodies of a YADE scene: ``ids`` (sorted), positions (m), radii (m, 0 for a boundary), masses, spheres."""

    def __init__(self, ids, positions, radius, mass=None, is_sphere=None, *, file: str | None = None,
                 complete: bool = True, shape=None, material=None):
        ids = np.asarray(ids, dtype=np.int64)
        # in body order already (YADE's files list them so): the arrays as they are, not gathered
        order = slice(None) if ids.size < 2 or bool(np.all(ids[1:] > ids[:-1])) else np.argsort(ids, kind="stable")
        self.ids = ids[order]
        if self.ids.size and np.any(np.diff(self.ids) == 0):
            k = int(np.flatnonzero(np.diff(self.ids) == 0)[0])
            raise InputError(f"body id {int(self.ids[k])} appears twice", file=file, column="id")
        self.positions = np.asarray(positions, dtype=np.float64).reshape(-1, 3)[order]
        self.radius = np.asarray(radius, dtype=np.float64)[order]
        self.mass = None if mass is None else np.asarray(mass, dtype=np.float64)[order]
        self.is_sphere = (self.radius > 0) if is_sphere is None else np.asarray(is_sphere, dtype=bool)[order]
        #: the shape class of each body (``Sphere``, ``Wall``, ``Facet``, ``Box``...), or None where the file omits it
        self.shape = None if shape is None else np.asarray(shape)[order]  # as given (a table's str objects: no
        # conversion to a fixed-width str array, which took 2.2 of Bodies' 2.4 ms on 20 000 bodies)
        #: the material id of each body (``matId``), or None
        self.material = None if material is None else np.asarray(material, dtype=np.int64)[order]
        self.file = file
        #: Whether the ids are whole numbers in a row (then a body's row is its id's offset from the first)
        self.contiguous = bool(self.ids.size) and int(self.ids[-1]) - int(self.ids[0]) == self.ids.size - 1
        #: Whether every body is listed (a bodies table), or only the spheres (the boundaries then come from the
        #: interactions: granstat_yade.reader._with_boundaries).
        self.complete = complete

    def rows(self, ids: np.ndarray, *, file: str | None, lines=None, column: str) -> np.ndarray:
        """Rows of ``ids`` in the bodies; an id that is not a body is an InputError naming its line."""
        if self.contiguous:  # ids first .. first + n - 1, as YADE numbers its bodies: the row is the offset
            rows = ids - self.ids[0]
            bad = (rows < 0) | (rows >= self.ids.size)
            rows = np.where(bad, 0, rows)
        else:
            rows = np.searchsorted(self.ids, ids)
            rows = np.minimum(rows, max(self.ids.size - 1, 0))
            bad = (self.ids[rows] != ids) if self.ids.size else np.ones(ids.size, dtype=bool)
        if np.any(bad):
            k = int(np.flatnonzero(bad)[0])
            where = self.file or "the bodies"
            raise InputError(f"body {int(ids[k])} is not among the {self.ids.size} bodies of {where}", file=file,
                             line=None if lines is None else int(lines[k]), column=column)
        return rows

    def particles(self) -> dict:
        """The particle variables of the spheres (ids, radius, mass, x, y, z), for from_snapshots."""
        keep = self.is_sphere
        out = {"particle_id": self.ids[keep] + ID_OFFSET, "radius": self.radius[keep],
               "x": self.positions[keep, 0], "y": self.positions[keep, 1], "z": self.positions[keep, 2]}
        if self.mass is not None:
            out["mass"] = self.mass[keep]
        out.update(grain_roles(int(keep.sum()), None if self.material is None else self.material[keep]))
        return out


def wall_names(value) -> dict[int, int]:
    """The ``walls`` option: body id -> wall name ("bottom", ...) or id (-1..-7), as body id -> wall id."""
    if value is None:
        return {}
    if isinstance(value, str):
        pairs = [item.split("=", 1) for item in value.replace(",", " ").split()]
        if any(len(pair) != 2 for pair in pairs):
            raise InputError("walls is 'BODY=NAME ...', e.g. '0=bottom 1=left'", parameter="walls")
        value = dict(pairs)
    if not isinstance(value, Mapping):
        raise InputError("walls must map body ids to wall names, e.g. {0: 'bottom'}", parameter="walls")
    out = {}
    for body, name in value.items():
        try:
            body = int(body)
        except (TypeError, ValueError):
            raise InputError(f"walls: {body!r} is not a body id", parameter="walls") from None
        if isinstance(name, str) and name.lower() in WALL_IDS:
            out[body] = WALL_IDS[name.lower()]
        elif not isinstance(name, str) and int(name) in WALL_IDS.values():
            out[body] = int(name)
        else:
            raise InputError(f"walls: unknown wall {name!r} for body {body}; names: {', '.join(WALL_IDS)}",
                             parameter="walls")
    return out


def contact_snapshot(table: Mapping[str, np.ndarray], bodies: Bodies, *, tensile: str, walls: Mapping[int, int],
                     file: str | None = None, tensile_count: list | None = None) -> dict:
    """One snapshot (from_snapshots' mapping) of YADE interactions (see the module docstring).

    ``table`` holds ``id1``, ``id2`` and the force on id2: ``fn`` (m, 3) or
    ``fn_norm`` (m,), ``fs`` (m, 3) or ``fs_norm`` (m,); optionally ``n`` (m, 3:
    the unit normal id1 -> id2), ``cp`` (m, 3: contact points), ``depth``
    (penetration depths), ``line`` (file lines, for errors),
    ``positions1``/``positions2`` (the positions the file itself gives) and
    ``shift`` (m, 3: a periodic cell's ``hSize . cellDist`` of each pair),
    ``cell`` (3, 3: an axis-aligned periodic cell's ``hSize``).

    The box: a periodic ``cell`` spans the origin to its diagonal, periodic
    along x, y and z; else the plane boundaries give the bounds they face
    (:func:`granstat.sources.boxes.box_from_walls`: a wall body's
    ``state.pos`` lies on its plane, so does a facet's; a ``Box`` body's is
    its centre and gives none), no axis periodic; no boundary, no box.
    """
    id1 = np.asarray(table["id1"], dtype=np.int64)
    id2 = np.asarray(table["id2"], dtype=np.int64)
    lines = table.get("line")
    row1 = bodies.rows(id1, file=file, lines=lines, column="id1")
    row2 = bodies.rows(id2, file=file, lines=lines, column="id2")
    sphere1, sphere2 = bodies.is_sphere[row1], bodies.is_sphere[row2]
    both_walls = ~sphere1 & ~sphere2
    if both_walls.any():
        k = int(np.flatnonzero(both_walls)[0])
        raise InputError(f"an interaction between two bodies that are not spheres ({int(id1[k])}, {int(id2[k])})",
                         file=file, line=None if lines is None else int(lines[k]))
    flip = ~sphere2  # id2 is a boundary: particle_i is id1
    flipped = bool(flip.any())
    wall = ~(sphere1 & sphere2)
    walled = bool(wall.any())
    n = table.get("n")
    shift = table.get("shift")
    # sphere-sphere pairs only, the normal given, no periodic shift: the branch vector is all the positions are
    # needed for, x1 - x2 written column by column (the same subtractions, no (m, 3) arrays to fault in)
    columns_only = n is not None and not walled and shift is None
    if not columns_only:
        x1 = bodies.positions.take(row1, axis=0)  # take: the rows NumPy's fancy indexing gives, 4x faster
        x2 = bodies.positions.take(row2, axis=0)
    fn = table.get("fn")
    if n is None and (fn is not None or walled):  # the normal, where it is needed: id1 -> id2
        n = x2 - x1
        with np.errstate(invalid="ignore", divide="ignore"):
            n = n / lengths(n)[:, None]
    elif n is not None:
        n = np.asarray(n, dtype=np.float64)
    fs = table.get("fs")
    if fn is not None:
        fn = np.asarray(fn, dtype=np.float64)
        signed = np.einsum("ij,ij->i", fn, n)
        bad = ~np.isfinite(signed) & np.isfinite(fn).all(axis=1)  # no normal (a wall without n): |fn|
        signed = np.where(bad, lengths(fn), signed)
    else:
        signed = np.asarray(table["fn_norm"], dtype=np.float64)
    tangential = (lengths(fs) if fs is not None
                  else np.asarray(table["fs_norm"], dtype=np.float64) if "fs_norm" in table else None)
    keep, normal, count = apply_tensile(signed, tensile, file=file, lines=lines)
    if tensile_count is not None:
        tensile_count.append(count)
    if keep.all():
        keep = slice(None)  # every row: views, not copies

    i_rows = np.where(flip, row1, row2) if flipped else row2
    j_rows = np.where(flip, row2, row1) if flipped else row1
    wall_rows = j_rows
    ids_i = bodies.ids[i_rows] + ID_OFFSET
    ids_j = bodies.ids[j_rows] + ID_OFFSET
    # the wall of each boundary body, named by its inward normal (from the wall into the pack)
    inward = (np.where(flip[:, None], -n, n) if flipped else n) if walled else None
    planes = []  # (wall id, a point of its plane) of each plane boundary: the box
    if walled:
        ids_j[wall], planes = boundary_walls(bodies, wall_rows[wall], inward[wall], walls)
    if columns_only:  # not walled, so not flipped: branch = x1 - x2
        branch = [bodies.positions[:, axis].take(row1) - bodies.positions[:, axis].take(row2) for axis in range(3)]
    else:
        xi = bodies.positions.take(i_rows, axis=0) if flipped else x2
        branch = (bodies.positions.take(j_rows, axis=0) if flipped else x1) - xi
        if shift is not None:  # a periodic pair: id2 seen from id1 across the cell, x2 + hSize . cellDist
            branch[~wall] -= np.asarray(shift, dtype=np.float64)[~wall]
        branch = [branch[:, axis] for axis in range(3)]
    cp = table.get("cp")
    depth = table.get("depth")
    if walled:
        if cp is not None:
            lever = np.asarray(cp, dtype=np.float64)[wall] - xi[wall]
        else:
            overlap = np.zeros(int(wall.sum())) if depth is None else np.asarray(depth, dtype=np.float64)[wall]
            lever = -(bodies.radius[i_rows][wall] - overlap / 2)[:, None] * inward[wall]
        for axis in range(3):
            branch[axis][wall] = lever[:, axis]
    snap = {"normal_force": normal, "particle_i": ids_i[keep], "particle_j": ids_j[keep],
            "branch_x": branch[0][keep], "branch_y": branch[1][keep], "branch_z": branch[2][keep]}
    if tangential is not None:
        snap["tangential_force"] = tangential[keep]
    if fn is not None and fs is not None:  # fn + fs, column by column (each a contiguous array, no (m, 3) one)
        fs = np.asarray(fs, dtype=np.float64)
        sign = np.where(flip, -1.0, 1.0) if flipped else None
        negative = signed < 0 if tensile == "clip" and count else None  # a clipped contact carries no normal force
        for axis, name in enumerate(("force_x", "force_y", "force_z")):
            force = fn[:, axis] + fs[:, axis]
            if flipped:
                force = sign * force
            if negative is not None:
                force[negative] -= np.where(flip[negative], -1.0, 1.0) * fn[negative, axis]
            snap[name] = force[keep]
    if cp is not None:
        cp = np.asarray(cp, dtype=np.float64)
        snap.update(contact_x=cp[keep, 0], contact_y=cp[keep, 1], contact_z=cp[keep, 2])
    if depth is not None:
        snap["overlap"] = np.asarray(depth, dtype=np.float64)[keep]
    return load_and_box(snap, planes, table.get("cell"))


def boundary_walls(bodies: Bodies, body_rows: np.ndarray, inward: np.ndarray,
                   walls: Mapping[int, int]) -> tuple[np.ndarray, list]:
    """The wall id of each boundary contact, and the planes of the boundaries.

    ``body_rows``: the row in ``bodies`` of each contact's boundary body;
    ``inward`` (k, 3): its unit normal from the wall into the pack.  A body
    named in ``walls`` (body id -> wall id) is that wall; any other is named
    by the mean of its contacts' inward normals
    (:func:`granstat.sources.contacts.wall_from_normal`).  Returns the wall
    ids (k,) and ``(wall id, a point of its plane)`` of each boundary that
    is a plane (a ``Box`` body's ``state.pos`` is its centre, not a face).
    """
    wall_ids = np.empty(body_rows.size, dtype=np.int64)
    planes = []
    for body_row in np.unique(body_rows):
        body = int(bodies.ids[body_row])
        mask = body_rows == body_row
        if body in walls:
            wid = walls[body]
        else:
            mean = np.nanmean(inward[mask], axis=0) if np.isfinite(inward[mask]).any() else np.full(3, np.nan)
            wid = wall_from_normal(mean)
        wall_ids[mask] = wid
        if bodies.shape is None or bodies.shape[body_row] != "Box":
            planes.append((wid, bodies.positions[body_row]))
    return wall_ids, planes


def load_and_box(snap: dict, planes: list, cell=None) -> dict:
    """``snap`` with its ``applied_load`` (the normal forces on the top wall, N) and its box: a periodic
    ``cell`` (O.cell.hSize: axis-aligned, from the origin to its diagonal), else the bounds the plane
    boundaries give where the file gives their positions."""
    top = snap["particle_j"] == WALL_IDS["top"]
    if top.any():
        snap["applied_load"] = float(snap["normal_force"][top].sum())
    if cell is not None:
        snap.update(box_entries(np.zeros(3), np.diag(cell), np.ones(3, dtype=bool)))
    elif planes:
        lower, upper = box_from_walls(planes)
        if np.isfinite(lower).any() or np.isfinite(upper).any():
            snap.update(box_entries(lower, upper))
    return snap
