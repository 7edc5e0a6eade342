"""One YADE snapshot from its files: an interactions file (text or VTK) and its bodies or spheres file."""

from __future__ import annotations

import concurrent.futures
import functools
import os
import re

import numpy as np

from granstat.errors import InputError
from granstat.sources.contacts import lengths, refuse_repeated_pair
from granstat.sources.ids import integer_ids
from granstat.sources.reading import reading
from granstat.sources.rows import threads_allowed
from granstat_yade._snapshot_kernels import (BRANCH, CONTACT, FORCE, NORMAL, OVERLAP, PARTICLE_I, PARTICLE_J,
                                             TANGENTIAL, text_snapshot, text_snapshot_parallel, whole_ids)
from granstat_yade.contacts import ID_OFFSET, Bodies, boundary_walls, contact_snapshot, load_and_box
from granstat_yade.files import VTK_EXTENSIONS, companion, step_of
from granstat_yade.text import (interaction_columns, interactions_table, read_bodies, read_textext,
                               refuse_repeated_interactions, sniff_text)
from granstat_yade.vtkfiles import read_vtk

__all__ = ["read_snapshot", "read_particles", "contact_kind", "Snapshot"]

_ITER = re.compile(r"\biter\s+(\d+)(?:\s+time\s+(\S+))?")


def contact_kind(path: str) -> str:
    """What kind of contacts file ``path`` is: interactions text, or a VTK kind (see vtkfiles)."""
    if path.lower().endswith(VTK_EXTENSIONS):
        return "vtk"
    kind = sniff_text(path)
    if kind == "interactions":
        return "text"
    if kind in ("bodies", "textExt"):
        raise InputError(f"this is a YADE {kind} file (particles), not interactions: pass it as bodies= or spheres=, "
                         f"and the interactions file as the path", file=path)
    raise InputError("not a YADE interactions file: expected a '# id1 id2 fn_x ...' header, or a VTK file from "
                     "export.VTKExporter / VTKRecorder", file=path, line=1)


def read_particles(path: str, *, first_id: int | None, known_positions: tuple | None = None) -> Bodies:
    """The bodies of a bodies table, a textExt file or a VTK spheres file (``.vtk``/``.vtu``).

    ``known_positions``: ``(points (m, 3), body ids (m,))`` an interactions
    file gives, which name spheres listed without ids (matched only then).
    """
    if path.lower().endswith(VTK_EXTENSIONS):
        contents = read_vtk(path)
        if contents.kind != "spheres":
            raise InputError(f"not a spheres file: it holds {contents.arrays()}", file=path)
        radius = contents.point_data.get("radius", contents.point_data.get("radii"))
        ids = contents.point_data.get("id", contents.point_data.get("ids"))
        mass = contents.point_data.get("mass")
        positions = contents.points
        ids = _sphere_ids(path, ids, positions, first_id, known_positions)
        return Bodies(ids, positions, radius, mass, np.ones(ids.size, dtype=bool), file=path, complete=False)
    kind = sniff_text(path)
    if kind == "bodies":
        table = read_bodies(path)
        positions = np.column_stack([table["x"], table["y"], table["z"]])
        return Bodies(table["id"], positions, table["radius"], table.get("mass"), table["is_sphere"], file=path,
                      shape=table.get("shape"))
    if kind == "textExt":
        table = read_textext(path)
        positions = np.column_stack([table["x"], table["y"], table["z"]])
        ids = _sphere_ids(path, table.get("id"), positions, first_id, known_positions)
        return Bodies(ids, positions, table["radius"], None, np.ones(ids.size, dtype=bool), file=path,
                      complete=False, material=table.get("matId"))
    raise InputError("not a YADE bodies, textExt or VTK spheres file", file=path, line=1)


def _sphere_ids(path, ids, positions, first_id, known_positions) -> np.ndarray:
    """The ids of spheres listed in body order: from the file, ``first_id``, or the positions the contacts give."""
    if ids is not None:
        return integer_ids(ids, "id", file=path, what="a sphere id")
    if first_id is not None:
        return first_id + np.arange(positions.shape[0], dtype=np.int64)
    if known_positions is not None and len(known_positions[1]):
        points, bodies = known_positions  # the positions the interactions file gives, and their bodies
        lookup = {p.tobytes(): int(b) for p, b in zip(np.asarray(points, dtype=np.float32), bodies)}
        ids = np.full(positions.shape[0], -1, dtype=np.int64)
        for k, point in enumerate(np.asarray(positions, dtype=np.float32)):
            ids[k] = lookup.get(point.tobytes(), -1)
        if np.all(ids >= 0):
            return ids
    raise InputError("the spheres file has no ids (export them, e.g. textExt(format='id_x_y_z_r_matId') or "
                     "exportSpheres(what=dict(id='b.id'))), or pass first_id= (the id of its first sphere)",
                     file=path, parameter="first_id")


def _header_step(path: str) -> tuple[int | None, float | None]:
    """The ``iter`` and ``time`` of the header's first five lines (None where it names none)."""
    with reading(path), open(path, encoding="utf-8") as handle:
        for number, line in zip(range(1, 6), handle):
            match = _ITER.search(line) if line.startswith("#") else None
            if match:
                step = int(match.group(1))
                if step > 2**63 - 1:  # YADE's iteration counter is a 64-bit integer
                    raise InputError(f"iter {match.group(1)[:40]} does not fit in 64 bits", file=path, line=number)
                return step, float(match.group(2)) if match.group(2) else None
    return None, None


def read_snapshot(path: str, particles: str | None, *, first_id: int | None, tensile: str, walls: dict,
                  tensile_count: list | None = None) -> tuple[dict, Bodies]:
    """(snapshot mapping, the bodies) of one interactions file and its particles file."""
    kind = contact_kind(path)
    if kind == "text":
        beside = None  # the bodies read meanwhile by a thread (their kernels hold no GIL), for a large table
        if particles is not None and _size(path) >= THREAD_BYTES:
            pool = concurrent.futures.ThreadPoolExecutor(1, thread_name_prefix="granstat-yade-bodies")
            beside = pool.submit(read_particles, particles, first_id=first_id)
            pool.shutdown(wait=False)  # no more tasks: the thread ends with this one, while the table is parsed
        try:
            table, skip = interactions_table(path)
            if not whole_ids(table["id1"], table["id2"]):
                interaction_columns(path, table, skip)  # raises, naming the id
        except BaseException:
            if beside is not None:
                concurrent.futures.wait([beside])  # its outcome no longer matters: the interactions' error is the one
            raise
        if particles is None:
            raise InputError("the interactions text needs the bodies file (bodies=, or '<base>-bodies.txt' beside it)",
                             file=path, parameter="bodies")
        bodies = beside.result() if beside is not None else read_particles(particles, first_id=first_id)
        if not bodies.complete:
            bodies = _with_boundaries(bodies, {"id1": table["id1"].astype(np.int64),
                                               "id2": table["id2"].astype(np.int64)}, None)
        snap = _text_snapshot(table, bodies, tensile=tensile, walls=walls, tensile_count=tensile_count,
                              repeated=lambda first, second: refuse_repeated_interactions(
                                  path, table, skip, first, second, id_offset=ID_OFFSET))
        step, time = _header_step(path)
        if snap is not None:
            return _stamped(snap, step, time), bodies
        refuse_repeated_interactions(path, table, skip)
        table = interaction_columns(path, table, skip)  # off the common case: NumPy's way, which names the errors
        contacts = {"id1": table["id1"], "id2": table["id2"], "line": table["line"],
                    "fn": _vector(table, "fn"), "fs": _vector(table, "fs", view=True), "n": _vector(table, "n"),
                    "cp": _vector(table, "cp", view=True), "depth": table.get("penetrationDepth")}
    else:
        contents = read_vtk(path)
        contacts, known = _vtk_contacts(contents)
        if particles is None:
            raise InputError("YADE's VTK interactions need the spheres file (spheres=, or the exporter's spheres file "
                             "beside it)", file=path, parameter="spheres")
        bodies = read_particles(particles, first_id=first_id, known_positions=known)
        bodies = _with_boundaries(bodies, contacts, contents)
        step, time = step_of(path), None
    snap = contact_snapshot({k: v for k, v in contacts.items() if v is not None}, bodies, tensile=tensile,
                            walls=walls, file=path, tensile_count=tensile_count)
    return _stamped(snap, step, time), bodies


#: Interactions files from this size on are read while a thread reads the bodies file.
THREAD_BYTES = 1 << 20


def _size(path: str) -> int:
    try:
        return os.path.getsize(path)
    except OSError:
        return 0


def _stamped(snap: dict, step, time) -> dict:
    if step is not None:
        snap["timestep"] = step
    if time is not None:
        snap["time"] = time
    return snap


class Snapshot(dict):
    """A snapshot whose contact arrays are rows of one block of its own, held by nothing else (the dataset may
    keep them as they are, not copied: :func:`granstat.dataset.from_ragged`)."""


#: The columns :func:`_text_snapshot` needs (besides the ids; ``penetrationDepth`` optional).
_STANDARD = ("fn_x", "fn_y", "fn_z", "fs_x", "fs_y", "fs_z", "cp_x", "cp_y", "cp_z", "n_x", "n_y", "n_z")


def _text_snapshot(table: dict, bodies: Bodies, *, tensile: str, walls: dict, tensile_count: list | None,
                   repeated=None):
    """:func:`contact_snapshot` of an interactions table with the standard columns, bit for bit, in one kernel
    pass (:mod:`granstat_yade._snapshot_kernels`) into one block; None where the table needs NumPy's way (other
    columns, an id that is not a body, two boundaries, a tensile contact under ``drop`` or ``raise``, or a
    machine whose ``np.einsum`` adds in another order than the kernel: :func:`kernel_matches`)."""
    if not all(name in table for name in _STANDARD) or not kernel_matches():
        return None
    return _kernel_snapshot(table, bodies, tensile=tensile, walls=walls, tensile_count=tensile_count,
                            repeated=repeated)


@functools.lru_cache(maxsize=1)
def kernel_matches() -> bool:
    """Whether the one-pass kernel gives :func:`contact_snapshot`'s bits here (checked once per process).

    The one sum whose order NumPy does not fix is ``np.einsum("ij,ij->i")``'s
    (the normal force ``fn . n``; SIMD-dependent), which the kernel follows as
    it is on x86-64.  The probe, a table of 512 random interactions with
    boundaries on either side, signed zeros and numbers over 16 decades,
    compares every variable of both ways byte for byte; where any differs the
    reader keeps to NumPy.
    """
    rng = np.random.default_rng(29)
    m, spheres, boundaries = 512, 60, 2
    ids = np.arange(boundaries + spheres)
    is_sphere = ids >= boundaries
    bodies = Bodies(ids, rng.normal(size=(ids.size, 3)), np.where(is_sphere, 1e-3, 0.0), None, is_sphere,
                    shape=np.where(is_sphere, "Sphere", "Wall").astype(object))
    first, second = rng.integers(0, ids.size, m), rng.integers(boundaries, ids.size, m)
    swap = rng.random(m) < 0.3  # boundaries as id2 too
    columns = {"id1": np.where(swap, second, first).astype(np.float64),
               "id2": np.where(swap, first, second).astype(np.float64)}
    for name in _STANDARD + ("penetrationDepth",):
        values = rng.normal(size=m) * 10.0 ** rng.integers(-12, 4, m)
        values[:16], values[16:32] = 0.0, -0.0
        columns[name] = values
    block = np.vstack(list(columns.values()))  # the table's layout: each column a row of one block
    table = {name: block[k] for k, name in enumerate(columns)}
    fast = _kernel_snapshot(table, bodies, tensile="clip", walls={}, tensile_count=None)
    contacts = {"id1": table["id1"].astype(np.int64), "id2": table["id2"].astype(np.int64),
                "fn": _vector(table, "fn"), "fs": _vector(table, "fs", view=True), "n": _vector(table, "n"),
                "cp": _vector(table, "cp", view=True), "depth": table["penetrationDepth"]}
    slow = contact_snapshot(contacts, bodies, tensile="clip", walls={})
    return fast is not None and list(fast) == list(slow) and all(
        np.asarray(fast[name]).dtype == np.asarray(slow[name]).dtype
        and np.asarray(fast[name]).tobytes() == np.asarray(slow[name]).tobytes() for name in slow)


#: Tables of at least this many interactions get their snapshot from numba's threads (:data:`text_snapshot_parallel`).
PARALLEL_ROWS = 1 << 15


def _kernel_snapshot(table: dict, bodies: Bodies, *, tensile: str, walls: dict, tensile_count: list | None,
                     repeated=None):
    """:func:`_text_snapshot`'s kernel pass, on any machine (the probe's and the tests' way in).

    ``repeated(first, second)``: called with the rows' body ids (int64, each pair's as in the file, boundaries
    still bodies) once the kernel has written them; it raises where a pair is there twice.
    """
    m = table["id1"].size
    has_depth = "penetrationDepth" in table
    block = np.empty((OVERLAP + has_depth, m))  # every variable a row: one allocation (huge pages), no copies
    ids = block.view(np.int64)
    wall_rows, wall_body, wall_flip = np.empty(m, np.int64), np.empty(m, np.int64), np.empty(m, np.uint8)
    kernel = text_snapshot_parallel if m >= PARALLEL_ROWS and threads_allowed() else text_snapshot
    status, n_walls, negative = kernel(
        table["id1"], table["id2"], *(table[name] for name in _STANDARD),
        table["penetrationDepth"] if has_depth else np.zeros(0), has_depth, bodies.ids, bodies.contiguous,
        bodies.positions, bodies.is_sphere, tensile == "clip", ID_OFFSET, block, ids, wall_rows, wall_body, wall_flip,
        np.empty(m, np.uint8))
    if status != 0:
        return None
    if repeated is not None:  # before the boundaries become walls: a sphere and a wall body interact once too
        repeated(ids[PARTICLE_I], ids[PARTICLE_J])
    if tensile_count is not None:
        tensile_count.append(negative)
    particle_j = ids[PARTICLE_J]
    planes = []  # (wall id, a point of its plane) of each plane boundary: the box
    if n_walls:  # each boundary named by its inward normal (from the wall into the pack), as contact_snapshot does
        rows = wall_rows[:n_walls]
        n = np.column_stack([table["n_x"][rows], table["n_y"][rows], table["n_z"][rows]])
        inward = np.where(wall_flip[:n_walls].astype(bool)[:, None], -n, n)
        particle_j[rows], planes = boundary_walls(bodies, wall_body[:n_walls], inward, walls)
    snap = Snapshot(normal_force=block[NORMAL], particle_i=ids[PARTICLE_I], particle_j=particle_j,
                    branch_x=block[BRANCH], branch_y=block[BRANCH + 1], branch_z=block[BRANCH + 2],
                    tangential_force=block[TANGENTIAL], force_x=block[FORCE], force_y=block[FORCE + 1],
                    force_z=block[FORCE + 2], contact_x=block[CONTACT], contact_y=block[CONTACT + 1],
                    contact_z=block[CONTACT + 2])
    if has_depth:
        snap["overlap"] = block[OVERLAP]
    return load_and_box(snap, planes)


def _vector(table, stem, view=False):
    """The (m, 3) vector of the columns ``<stem>_x``, ``_y``, ``_z`` (None without them).

    ``view``: where the three are consecutive rows of one block (the table's
    ``numbers[slot]``, the file's column order), that block's rows seen as
    (m, 3) columns (Fortran order), not copied: for the vectors whose
    operations go element by element or through the layout-blind
    ``lengths`` (``fs``, ``cp``), so that no fresh 1.6 MB array a file of
    66 666 rows is written and faulted in.  ``fn`` and ``n`` stay C-ordered
    copies: ``np.einsum``'s sum order follows the layout.
    """
    names = [f"{stem}_{axis}" for axis in "xyz"]
    if not all(name in table for name in names):
        return None
    columns = [table[name] for name in names]
    if view:
        block = columns[0].base
        if (isinstance(block, np.ndarray) and block.ndim == 2 and block.dtype == np.float64
                and block.flags.c_contiguous and block.shape[1] == columns[0].size
                and all(c.base is block and c.flags.c_contiguous for c in columns)):
            row = block.strides[0]
            start = (columns[0].__array_interface__["data"][0] - block.__array_interface__["data"][0]) // row
            if all(c.__array_interface__["data"][0] == block.__array_interface__["data"][0] + (start + k) * row
                   for k, c in enumerate(columns)):
                return block[start:start + 3].T
    return np.column_stack(columns)


def _vtk_contacts(contents) -> tuple[dict, dict]:
    """The contact table of a VTK interactions file, and the positions it gives with their bodies (or None)."""
    path = contents.path
    kind = contents.kind
    if kind == "intr":  # VTKRecorder: a point per body, a line per sphere-sphere interaction
        pairs = contents.lines
        refuse_repeated_pair(pairs[:, 0], pairs[:, 1], file=path, what="interaction")
        data = contents.cell_data
        shear = data.get("absForceT")
        contacts = {"id1": pairs[:, 0], "id2": pairs[:, 1], "fn_norm": data["forceN"],
                    "fs_norm": None if shear is None else lengths(shear.reshape(len(pairs), -1))}
        known = (contents.points, np.arange(contents.points.shape[0], dtype=np.int64))  # a point per body, in order
        return contacts, known
    if kind in ("interactions", "contact_points"):
        data = contents.cell_data if kind == "interactions" else contents.point_data
        missing = [name for name in ("id1", "id2") if name not in data]
        if missing or not ("normalForce" in data or "fn" in data):
            raise InputError(f"YADE interactions need id1, id2 and normalForce (or fn) arrays; this file has "
                             f"{contents.arrays()} (exportInteractions(what=dict(id1='i.id1', id2='i.id2', ...)))",
                             file=path)
        id1 = integer_ids(data["id1"], "id1", file=path, what="a body id")
        id2 = integer_ids(data["id2"], "id2", file=path, what="a body id")
        refuse_repeated_pair(id1, id2, file=path, what="interaction")
        contacts = {"id1": id1, "id2": id2, "fn": data.get("normalForce"), "fs": data.get("shearForce"),
                    "n": data.get("normal"), "depth": data.get("penetrationDepth")}
        if contacts["fn"] is None:
            contacts["fn_norm"] = data["fn"]
        known = None
        if kind == "interactions":
            ends = contents.points.take(contents.lines, axis=0)  # (m, 2, 3): the positions of id1 and id2 (take: the
            # rows fancy indexing gives, 6 -> 1 ms for 105 263 lines)
            contacts["positions1"], contacts["positions2"] = ends[:, 0], ends[:, 1]
            known = (np.concatenate([ends[:, 0], ends[:, 1]]), np.concatenate([id1, id2]))
        else:
            contacts["cp"] = contents.points
        return contacts, known
    raise InputError(f"not a YADE interactions VTK file (it holds {contents.arrays()})", file=path)


def _with_boundaries(bodies: Bodies, contacts: dict, contents) -> Bodies:
    """The spheres plus the boundary bodies the contacts name (positions from the file where it has them)."""
    if bodies.complete:
        return bodies
    ids = np.concatenate([contacts["id1"], contacts["id2"]])
    if bodies.contiguous:  # only the ids outside the spheres' range can be other bodies
        ids = ids[(ids < bodies.ids[0]) | (ids > bodies.ids[-1])]
    others = np.setdiff1d(np.unique(ids), bodies.ids)
    if not others.size:
        return bodies
    positions = np.full((others.size, 3), np.nan)
    if "positions1" in contacts:
        for stem in ("1", "2"):
            side = contacts[f"id{stem}"]
            for k, body in enumerate(others):
                rows = np.flatnonzero(side == body)
                if rows.size:
                    positions[k] = contacts[f"positions{stem}"][rows[0]]
    elif contents is not None and contents.kind == "intr":
        inside = others < contents.points.shape[0]
        positions[inside] = contents.points[others[inside]]
    mass = None if bodies.mass is None else np.concatenate([bodies.mass, np.zeros(others.size)])
    material = None if bodies.material is None else np.concatenate([bodies.material,
                                                                     np.full(others.size, -1, dtype=np.int64)])
    return Bodies(np.concatenate([bodies.ids, others]), np.vstack([bodies.positions, positions]),
                  np.concatenate([bodies.radius, np.zeros(others.size)]), mass,
                  np.concatenate([bodies.is_sphere, np.zeros(others.size, dtype=bool)]), file=bodies.file,
                  complete=True, material=material)


def particles_path(path: str, given: str | None) -> str | None:
    """The particles file of an interactions file: the given one, or its companion by name."""
    if given is not None:
        return os.fspath(given)
    return companion(path)
