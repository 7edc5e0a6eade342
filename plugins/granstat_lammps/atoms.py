"""The companion atom file (``dump custom``): its frames by atom id, joined to the contacts by timestep.

An :class:`AtomFrame` is one frame of the atom file indexed by atom id, in SI
units: positions ``x y z`` (or unwrapped ``xu yu zu``, or scaled ``xs ys zs``),
``radius`` (or ``diameter``), ``mass``, and the box with its periodic axes
for the minimum image of branch vectors.  :class:`AtomFrameJoin` walks the
atom file beside the contact file and hands out the frame of each contact
frame's timestep (an atom file may hold more frames; it may not miss one).

The wall contacts in its columns are read by :mod:`granstat_lammps.walls`.
"""

from __future__ import annotations

import os

import numpy as np

from granstat.dataset import minimum_image
from granstat.errors import InputError
from granstat_lammps import _kernels
from granstat_lammps.dump import Frame, iter_frames

__all__ = [
    "AtomFrame",
    "AtomFrameJoin",
    "particle_ids",
    "check_same_atoms",
    "particle_data",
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
    types : ndarray of int64 or None
        The atom types (the ``type`` column).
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
        self.types = None
        if "type" in cols:
            self.types = particle_ids(frame.column("type"), "type", frame, "type")  # whole numbers >= 1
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
        """Branch vectors (m, (n, 3)) wrapped to the nearest image along the periodic axes (a new array)."""
        if self.box is None or not any(self.periodic[:3]):
            return branch
        periodic = np.zeros(3, dtype=bool)
        periodic[: len(self.periodic[:3])] = self.periodic[:3]
        return minimum_image(branch, np.where(periodic, self.box[:, 1] - self.box[:, 0], 0.0))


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
        ``particle_id`` and, where known, ``radius`` (m), ``mass`` (kg),
        ``particle_type`` (the atom type), ``x/y/z``.
    """
    first = frames[0]
    for other in frames[1:]:
        check_same_atoms(first, other)
    out: dict = {"particle_id": first.sorted_ids}
    if first.radii is not None:
        out["radius"] = first.radii[first.order]
    if first.masses is not None:
        out["mass"] = first.masses[first.order]
    if first.types is not None:
        out["particle_type"] = first.types[first.order]
    if positions and first.xyz is not None:
        xyz = np.stack([f.xyz[f.order] for f in frames])
        out["x"], out["y"], out["z"] = xyz[..., 0], xyz[..., 1], xyz[..., 2]
    return out
