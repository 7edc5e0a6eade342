"""The companion atom file (``dump custom``): joined to the contacts by timestep, and its wall contacts.

An :class:`AtomFrame` is one frame of the atom file indexed by atom id, in SI
units: positions ``x y z`` (or unwrapped ``xu yu zu``, or scaled ``xs ys zs``),
``radius`` (or ``diameter``), ``mass``, and the box with its periodic axes
for the minimum image of branch vectors.  :class:`AtomFrameJoin` walks the
atom file beside the contact file and hands out the frame of each contact
frame's timestep (an atom file may hold more frames; it may not miss one).

Wall contacts come from the per-atom columns of a wall fix:

* LAMMPS ``fix wall/gran ... contacts``: 8 columns ``f_ID[1..8]`` per atom:
  in-contact flag, force on the atom (3), contact point (3), radius;
  the wall normal is the unit vector from the contact point to the atom centre;
* LIGGGHTS ``fix wall/gran ... store_force yes``: 3 columns
  ``f_force_ID[1..3]``, the force on the atom; the wall normal is the axis
  along which the fix's forces push most, its sign that of each contact's force.

Each contact gets the wall id of the ``walls=`` option, or the one its normal
``n`` (from the wall into the pack) says: ``n`` along "up" (y in 2D, z in 3D)
is the bottom (-1), against it the top (-2, the piston); along +x the left
wall (-3), -x the right (-4); anything else "other" (-5).  The normal force
is ``F . n``, the tangential force ``|F - (F . n) n|``.
"""

from __future__ import annotations

import os
import re

import numpy as np

from granstat.dataset import WALL_IDS
from granstat.errors import InputError
from granstat_lammps import _kernels
from granstat_lammps.dump import Frame, iter_frames

__all__ = [
    "AtomFrame",
    "AtomFrameJoin",
    "particle_ids",
    "check_same_atoms",
    "particle_data",
    "wall_groups",
    "wall_contacts",
    "walls_from_normals",
]


def particle_ids(values: np.ndarray, name: str, frame: Frame, column: str) -> np.ndarray:
    """Particle ids (int64) from a float column, checked in one numba pass.

    Parameters
    ----------
    values : ndarray of float64
        The column (LIGGGHTS writes ids as decimals).
    name : str
        What the column is, for the error message (``particle_i``, ``id``).
    frame : Frame
        The frame it is from (file, first data line, timestep of the error).
    column : str
        The column's header name.

    Raises
    ------
    InputError
        At the row of the first value that is not a positive whole number.
    """
    out = np.empty(values.size, dtype=np.int64)
    k = _kernels.whole_ids(values, out)
    if k >= 0:
        raise InputError(
            f"{name} is not a positive whole number: {values[k]!r} in row {k + 1} (LIGGGHTS: write ids "
            "with %.10g, its %d prints garbage)", file=frame.file, line=frame.data_line + k,
            column=column, timestep=frame.timestep)
    return out


class AtomFrame:
    """A ``dump custom`` frame, indexed by atom id, in SI units.

    Parameters
    ----------
    frame : Frame
        The parsed frame; it needs an ``id`` column.
    units : tuple of float
        (m per length unit, N per force unit, kg per mass unit, s per time
        unit), a value of :data:`granstat_lammps.options.UNIT_SYSTEMS`.

    Attributes
    ----------
    ids, sorted_ids, order : ndarray of int64
        The ids in file order, sorted, and the argsort (``ids[order] == sorted_ids``).
    xyz : ndarray (n, 3) or None
        Positions (m).
    radii, masses : ndarray or None
        Radii (m) and masses (kg).
    box : ndarray (3, 2) or None
        Box bounds (m).
    periodic : list of bool
        Whether each axis is periodic.
    vertical : int
        The "up" axis: 1 (y) when every atom has the same z (a 2D run), else 2 (z).
    """

    def __init__(self, frame: Frame, units):
        length, force_unit, mass_unit, _ = units
        self.frame = frame
        self.length, self.force_unit = length, force_unit
        cols = frame.columns
        where = {"file": frame.file, "line": frame.line, "timestep": frame.timestep}
        if "id" not in cols:
            raise InputError(f"the atom file needs an 'id' column; header: {' '.join(cols)}", **where,
                             parameter="atoms")
        self.ids = particle_ids(frame.column("id"), "id", frame, "id")
        order = np.argsort(self.ids, kind="stable")
        self.sorted_ids = self.ids[order]
        self.order = order
        if np.any(np.diff(self.sorted_ids) == 0):
            raise InputError("the atom file lists an atom id twice", **where, parameter="atoms")
        self.xyz = None
        for names in (("x", "y", "z"), ("xu", "yu", "zu"), ("xs", "ys", "zs")):
            if all(n in cols for n in names):
                xyz = np.stack([frame.column(n) for n in names], axis=1)
                if names[0] == "xs" and frame.box is not None:
                    xyz = frame.box[:, 0] + xyz * (frame.box[:, 1] - frame.box[:, 0])
                self.xyz = xyz * length
                break
        self.radii = frame.column("radius") * length if "radius" in cols else (
            frame.column("diameter") * length / 2 if "diameter" in cols else None)
        if self.radii is not None:
            bad = ~(self.radii > 0) | ~np.isfinite(self.radii)
            if bad.any():
                k = int(np.flatnonzero(bad)[0])
                raise InputError(f"atom {int(self.ids[k])} has radius {self.radii[k]:g} m; radii must be positive",
                                 file=frame.file, line=frame.data_line + k, timestep=frame.timestep,
                                 column="radius" if "radius" in cols else "diameter", parameter="atoms")
        self.masses = frame.column("mass") * mass_unit if "mass" in cols else None
        for name, values in (("x y z", self.xyz), ("mass", self.masses)):
            if values is not None and not np.all(np.isfinite(values)):
                k = int(np.flatnonzero((~np.isfinite(values.reshape(values.shape[0], -1))).any(axis=1))[0])
                raise InputError(f"atom {int(self.ids[k])} has a non-finite {name}", file=frame.file,
                                 line=frame.data_line + k, timestep=frame.timestep, parameter="atoms")
        self.box = frame.box * length if frame.box is not None else None
        self.periodic = [bool(b) and b[0] == "p" for b in (frame.boundary or [])]
        # 2D if every atom has the same z
        if self.xyz is not None and self.xyz.shape[0] and np.ptp(self.xyz[:, 2]) == 0:
            self.vertical = 1
        else:
            self.vertical = 2

    def rows(self, ids: np.ndarray, frame: Frame) -> np.ndarray:
        """Rows of the atoms ``ids`` (named by the contact ``frame``); an id not in this frame is an error."""
        k = np.searchsorted(self.sorted_ids, ids)
        k = np.clip(k, 0, max(self.sorted_ids.size - 1, 0))
        missing = self.sorted_ids.size == 0 or np.any(self.sorted_ids[k] != ids)
        if missing:
            bad = ids[self.sorted_ids[k] != ids] if self.sorted_ids.size else ids
            raise InputError(f"contact names atom {int(bad[0])}, which is not in the atom file at this timestep",
                             file=frame.file, line=frame.line, timestep=frame.timestep, parameter="atoms")
        return self.order[k]

    def position(self, ids, frame: Frame) -> np.ndarray:
        """Positions (m) of the atoms ``ids``, shape (n, 3)."""
        if self.xyz is None:
            raise InputError("the atom file has no x y z columns", file=self.frame.file, line=self.frame.line,
                             timestep=self.frame.timestep, parameter="atoms")
        return self.xyz[self.rows(ids, frame)]

    def radius(self, ids, frame: Frame) -> np.ndarray:
        """Radii (m) of the atoms ``ids``."""
        if self.radii is None:
            raise InputError("the atom file has no radius (or diameter) column", file=self.frame.file,
                             line=self.frame.line, timestep=self.frame.timestep, parameter="atoms")
        return self.radii[self.rows(ids, frame)]

    def minimum_image(self, branch: np.ndarray) -> np.ndarray:
        """Branch vectors (m, (n, 3), changed in place) wrapped to the nearest image along periodic axes."""
        if self.box is None:
            return branch
        for axis, periodic in enumerate(self.periodic[:3]):
            if periodic:
                size = self.box[axis, 1] - self.box[axis, 0]
                branch[:, axis] -= size * np.rint(branch[:, axis] / size)
        return branch


class AtomFrameJoin:
    """The frames of an atom file, matched to the contact frames by timestep.

    Parameters
    ----------
    pattern : str
        The atom file or ``*`` series.
    truncated : {"raise", "drop"}
        What a truncated last frame of the atom file is.

    Call :meth:`frame_at` with the contact frames in increasing timesteps; it
    reads the atom file forward, one frame at a time, skipping atom frames of
    other timesteps.
    """

    def __init__(self, pattern: str, truncated: str = "raise"):
        self.pattern = os.fspath(pattern)
        self._frames = iter_frames(self.pattern, truncated=truncated)
        self._pending: Frame | None = None

    def frame_at(self, frame: Frame, units) -> AtomFrame:
        """The atom frame of the contact ``frame``'s timestep, as an :class:`AtomFrame` in ``units``."""
        pending = self._pending
        while pending is None or pending.timestep < frame.timestep:
            last = pending
            pending = next(self._frames, None)
            if last is not None and pending is not None and pending.timestep <= last.timestep:
                raise InputError(f"timestep {pending.timestep} follows timestep {last.timestep} in the "
                                 f"atom file (frames must come in increasing timesteps)",
                                 file=pending.file, line=pending.line, timestep=pending.timestep,
                                 parameter="atoms")
            if pending is None:
                raise InputError(f"the atom file {self.pattern} has no frame of timestep {frame.timestep}",
                                 file=frame.file, line=frame.line, timestep=frame.timestep, parameter="atoms")
        self._pending = pending
        if pending.timestep != frame.timestep:
            raise InputError(
                f"the atom file {self.pattern} has no frame of timestep {frame.timestep} "
                f"(next one is {pending.timestep})",
                file=frame.file, line=frame.line, timestep=frame.timestep, parameter="atoms")
        return AtomFrame(pending, units)


def check_same_atoms(first: AtomFrame, other: AtomFrame) -> None:
    """Refuse an atom file whose atoms change between snapshots (the particle data are per run)."""
    if not np.array_equal(other.sorted_ids, first.sorted_ids):
        raise InputError("the atom file holds different atoms at different timesteps; granstat needs the "
                         "same particles in every snapshot", file=other.frame.file, line=other.frame.line,
                         timestep=other.frame.timestep, parameter="atoms")


def particle_data(frames: list[AtomFrame], *, positions: bool = True) -> dict:
    """The particle variables of the dataset, ordered by id.

    Parameters
    ----------
    frames : list of AtomFrame
        One per snapshot, the same atoms in each (checked).
    positions : bool
        Add ``x``, ``y``, ``z`` (m, shape (snapshot, particle)) where the
        frames have positions.

    Returns
    -------
    dict
        ``particle_id`` and, where known, ``radius`` (m), ``mass`` (kg), ``x/y/z``.
    """
    first = frames[0]
    for other in frames[1:]:
        check_same_atoms(first, other)
    out: dict = {"particle_id": first.sorted_ids}
    if first.radii is not None:
        out["radius"] = first.radii[first.order]
    if first.masses is not None:
        out["mass"] = first.masses[first.order]
    if positions and first.xyz is not None:
        xyz = np.stack([f.xyz[f.order] for f in frames])
        out["x"], out["y"], out["z"] = xyz[..., 0], xyz[..., 1], xyz[..., 2]
    return out


# --------------------------------------------------------------------- walls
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
        -1 bottom (normal up), -2 top (down), -3 left (+x), -4 right (-x), -5
        other (no component of magnitude 0.9 or more, or along the third axis).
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
    return ids
