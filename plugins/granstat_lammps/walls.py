"""The wall contacts of an atom frame, from the per-atom columns of the wall fixes:

* LAMMPS ``fix wall/gran ... contacts``: 8 columns ``f_ID[1..8]`` per atom:
  in-contact flag, force on the atom (3), contact point (3), radius;
  the wall normal is the unit vector from the contact point to the atom centre;
* LIGGGHTS ``fix wall/gran ... store_force yes``: 3 columns
  ``f_force_ID[1..3]``, the force on the atom; the wall normal is the axis
  along which the fix's forces push most, its sign that of each contact's force.

Each contact gets the wall id of the ``walls=`` option, or the one its normal
``n`` (from the wall into the pack) says: ``n`` along "up" (y in 2D, z in 3D)
is the bottom (-1), against it the top (-2, the piston); along +x the left
wall (-3), -x the right (-4); in 3D +y the front (-6), -y the back (-7);
anything else "other" (-5).  The normal force
is ``F . n``, the tangential force ``|F - (F . n) n|``.
"""

from __future__ import annotations

import re

import numpy as np

from granstat.dataset import WALL_IDS
from granstat.errors import InputError
from granstat_lammps.atoms import AtomFrame

__all__ = ["wall_groups", "wall_contacts", "walls_from_normals"]


def wall_groups(columns: list[str]) -> dict[str, tuple[str, list[int]]]:
    """Wall fixes in an atom file's header: fix id -> (layout, column positions).

    The layout is ``"lammps-contacts"`` (``f_ID[1..8]``) or
    ``"liggghts-store-force"`` (``f_force_ID[1..3]``, keyed by ``ID``).
    """
    groups: dict[str, list[tuple[int, int]]] = {}
    for position, name in enumerate(columns):
        match = re.fullmatch(r"f_([^\[\]]+)\[(\d+)\]", name)
        if match:
            groups.setdefault(match.group(1), []).append((int(match.group(2)), position))
    out = {}
    for fix, cols in groups.items():
        cols.sort()
        if [i for i, _ in cols] != list(range(1, len(cols) + 1)):
            continue
        positions = [p for _, p in cols]
        if len(cols) == 8:
            out[fix] = ("lammps-contacts", positions)
        elif len(cols) == 3 and fix.startswith("force_"):
            out[fix[len("force_"):]] = ("liggghts-store-force", positions)
    return out


def wall_contacts(atoms: AtomFrame, walls: dict[str, int], wall_info: dict) -> dict | None:
    """The wall contacts of an atom frame (module docstring), or None where it has no wall fix.

    Parameters
    ----------
    atoms : AtomFrame
        The atom frame.
    walls : dict
        The ``walls=`` option: fix id -> wall id (fixes not named get the wall of their normals).
    wall_info : dict
        Fix id -> {"wall", "walls", "layout"}, updated with the walls seen
        (the ``lammps_walls`` attribute of the dataset).

    Returns
    -------
    dict or None
        Arrays over the wall contacts: ``normal_force``, ``tangential_force``
        (N), ``particle_i`` (atom id), ``particle_j`` (wall id), ``force``
        (N, (n, 3), on the atom), ``contact`` (m, (n, 3), the contact point),
        ``overlap`` (m; NaN where unknown), ``branch`` (m, (n, 3), centre to
        contact point).
    """
    frame = atoms.frame
    groups = wall_groups(frame.columns)
    unknown = sorted(set(walls) - set(groups))
    if unknown:
        raise InputError(
            f"walls names fix(es) {', '.join(unknown)} that are not in the atom file as wall contacts "
            f"(LAMMPS fix wall/gran ... contacts: f_ID[1..8]; LIGGGHTS store_force: f_force_ID[1..3]); "
            f"found: {', '.join(groups) or 'none'}", file=frame.file, line=frame.line,
            timestep=frame.timestep, parameter="walls")
    if not groups:
        return None
    data = frame.data
    parts = {k: [] for k in ("normal_force", "tangential_force", "particle_i", "particle_j", "force",
                              "contact", "overlap", "branch")}
    for fix, (layout, positions) in groups.items():
        block = data[:, positions]
        finite = np.isfinite(block)
        if not finite.all():  # a wall fix's NaN would become a wall contact's force, its line lost
            row, column = (int(k) for k in np.argwhere(~finite)[0])
            raise InputError(f"atom {int(atoms.ids[row])}'s wall contact ({fix}) has a non-finite value "
                             f"({float(block[row, column])!r})", file=frame.file, line=frame.data_line + row,
                             timestep=frame.timestep, column=frame.columns[positions[column]], parameter="atoms")
        if layout == "lammps-contacts":
            in_contact = block[:, 0] != 0
            force = block[in_contact, 1:4] * atoms.force_unit
            point = block[in_contact, 4:7] * atoms.length
            centre = atoms.xyz[in_contact]
            towards = centre - point
            dist = np.linalg.norm(towards, axis=1)
            with np.errstate(invalid="ignore", divide="ignore"):
                normal = towards / dist[:, None]
            radius = block[in_contact, 7] * atoms.length
            overlap = radius - dist
        else:
            force_all = block * atoms.force_unit
            in_contact = np.any(force_all != 0, axis=1)
            force = force_all[in_contact]
            # the wall's axis: the one the forces push along most; each contact's own sign says which
            # side (one fix for both side walls, as xplane 0.0 0.305 writes them, has two)
            axis = int(np.argmax(np.abs(force).sum(axis=0))) if force.size else atoms.vertical
            normal = np.zeros(force.shape)
            normal[:, axis] = np.where(force[:, axis] >= 0, 1.0, -1.0)
            radius = atoms.radii[in_contact] if atoms.radii is not None else np.zeros(force.shape[0])
            centre = atoms.xyz[in_contact]
            point = centre - normal * radius[:, None]
            overlap = np.full(force.shape[0], np.nan)
        if fix in walls:
            wall = np.full(force.shape[0], walls[fix], dtype=np.int64)
        elif force.shape[0]:
            wall = walls_from_normals(normal, atoms.vertical)  # each contact by its own normal
        else:
            continue
        seen = set(wall_info.get(fix, {}).get("walls", ())) | {int(w) for w in np.unique(wall)}
        wall_info[fix] = {"wall": min(seen) if len(seen) == 1 else sorted(seen), "walls": sorted(seen),
                          "layout": layout}
        fn = np.einsum("ij,ij->i", force, normal)
        ft = np.linalg.norm(force - fn[:, None] * normal, axis=1)
        parts["normal_force"].append(fn)
        parts["tangential_force"].append(ft)
        parts["particle_i"].append(atoms.ids[in_contact])
        parts["particle_j"].append(wall)
        parts["force"].append(force)
        parts["contact"].append(point)
        parts["overlap"].append(overlap)
        parts["branch"].append(point - centre)  # centre to the contact point
    if not parts["normal_force"]:
        return {"normal_force": np.zeros(0)}
    return {k: np.concatenate(v) for k, v in parts.items()}


def walls_from_normals(normals: np.ndarray, vertical: int) -> np.ndarray:
    """Wall id of each contact from its unit normal (from the wall into the pack).

    Parameters
    ----------
    normals : array_like, shape (n, 3)
        Unit normals.
    vertical : int
        The "up" axis (1 in 2D, 2 in 3D).

    Returns
    -------
    ndarray of int64
        -1 bottom (normal up), -2 top (down), -3 left (+x), -4 right (-x),
        in 3D -6 front (+y) and -7 back (-y), -5 other (no component of
        magnitude 0.9 or more, or along z in 2D).
    """
    normals = np.asarray(normals, dtype=np.float64).reshape(-1, 3)
    axis = np.argmax(np.abs(normals), axis=1)
    component = normals[np.arange(normals.shape[0]), axis]
    up = component > 0
    ids = np.full(normals.shape[0], WALL_IDS["other"], dtype=np.int64)
    clear = np.isfinite(component) & (np.abs(component) >= 0.9)
    vertical_wall = clear & (axis == vertical)
    ids[vertical_wall & up] = WALL_IDS["bottom"]
    ids[vertical_wall & ~up] = WALL_IDS["top"]
    side = clear & (axis == 0) & (axis != vertical)
    ids[side & up] = WALL_IDS["left"]
    ids[side & ~up] = WALL_IDS["right"]
    depth = clear & (axis == 1) & (vertical == 2)  # 3D walls normal to y
    ids[depth & up] = WALL_IDS["front"]
    ids[depth & ~up] = WALL_IDS["back"]
    return ids
