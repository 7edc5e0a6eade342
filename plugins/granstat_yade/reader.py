"""One YADE snapshot from its files: an interactions file (text or VTK) and its bodies or spheres file."""

from __future__ import annotations

import os
import re

import numpy as np

from granstat.errors import InputError
from granstat.sources.contacts import lengths
from granstat.sources.reading import reading
from granstat_yade.contacts import Bodies, contact_snapshot
from granstat_yade.files import VTK_EXTENSIONS, companion, step_of
from granstat_yade.text import read_bodies, read_interactions, read_textext, sniff_text
from granstat_yade.vtkfiles import read_vtk

__all__ = ["read_snapshot", "read_particles", "contact_kind"]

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
        ids = np.asarray(ids)
        if np.any(ids != np.round(ids)):
            raise InputError("sphere ids are not integers", file=path, column="id")
        return ids.astype(np.int64)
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
    with reading(path), open(path, encoding="utf-8") as handle:
        for _, line in zip(range(5), handle):
            match = _ITER.search(line) if line.startswith("#") else None
            if match:
                return int(match.group(1)), float(match.group(2)) if match.group(2) else None
    return None, None


def read_snapshot(path: str, particles: str | None, *, first_id: int | None, tensile: str, walls: dict,
                  tensile_count: list | None = None) -> tuple[dict, Bodies]:
    """(snapshot mapping, the bodies) of one interactions file and its particles file."""
    kind = contact_kind(path)
    if kind == "text":
        table = read_interactions(path)
        if particles is None:
            raise InputError("the interactions text needs the bodies file (bodies=, or '<base>-bodies.txt' beside it)",
                             file=path, parameter="bodies")
        contacts = {"id1": table["id1"], "id2": table["id2"], "line": table["line"],
                    "fn": _vector(table, "fn"), "fs": _vector(table, "fs", view=True), "n": _vector(table, "n"),
                    "cp": _vector(table, "cp", view=True), "depth": table.get("penetrationDepth")}
        bodies = _with_boundaries(read_particles(particles, first_id=first_id), contacts, None)
        step, time = _header_step(path)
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
    if step is not None:
        snap["timestep"] = step
    if time is not None:
        snap["time"] = time
    return snap, bodies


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
        id1 = _ids(path, data["id1"], "id1")
        id2 = _ids(path, data["id2"], "id2")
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


def _ids(path, values, name) -> np.ndarray:
    values = np.asarray(values)
    if np.any(values != np.round(values)):
        raise InputError(f"{name} values are not integers", file=path, column=name)
    return values.astype(np.int64)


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
