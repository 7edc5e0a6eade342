"""The contacts of one frame: forces, branch vectors, overlaps and wall contacts, in SI units.

One function, :func:`contact_snapshot`, turns a parsed ``dump local`` frame
(its columns already mapped to fields by :mod:`granstat_lammps.columns`) and
the atom frame of the same timestep into the snapshot dictionary that
:func:`granstat.dataset.from_snapshots` takes.  The eager reader and the lazy
one (which builds each chunk again when it is computed) both call it; what
it counts across frames goes into an explicit :class:`ReadState`.

Vectors are forces on particle i; ``b = x_i - x_j`` is the branch vector of
the file's convention and ``n = b / |b|``:

* normal force ``F_n`` = the ``force`` column (pair/local), else ``F_n . n`` of
  a normal force vector, else ``F . n`` of the total force vector (LIGGGHTS
  ``force``); ``b`` comes from the ``p10..p12`` columns (pair_style granular),
  the LIGGGHTS ``pos`` group, or the atom positions (minimum image across
  the periodic axes of ``ITEM: BOX BOUNDS``, with or without an atom file);
* tangential force = ``p4``, else ``|F_t|``, else ``|F - (F . n) n|``;
* overlap ``r_i + r_j - |b|`` and contact point ``x_i - n (r_i - overlap / 2)``
  where the radii are known;
* ``force_x/y/z``: the total contact force on particle i (N), where it can be made;
* the dataset's branch vector runs from i to j: ``-b``.

Rows whose normal and tangential forces are both zero (neighbour pairs not in
contact) and repeated pairs (either order) are dropped and counted; negative
normal forces are clipped, dropped or refused (``tensile``).
"""

from __future__ import annotations

import dataclasses

import numpy as np

from granstat.dataset import WALL_IDS
from granstat.dataset import minimum_image as _minimum_image
from granstat.errors import InputError
from granstat_lammps import _kernels
from granstat_lammps import columns as _columns
from granstat_lammps.atoms import AtomFrame, particle_ids
from granstat_lammps.dump import Frame
from granstat_lammps.walls import wall_contacts

__all__ = ["ReadState", "contact_snapshot", "check_overlaps", "frame_box", "box_volume_of", "minimum_image",
           "NEGATIVE_OVERLAP_SHARE"]

#: the share of contacts (with a force) whose particles do not overlap beyond which the columns are wrong
NEGATIVE_OVERLAP_SHARE = 0.5
_TENSILE_MODES = {"clip": 0, "drop": 1, "raise": 2}


@dataclasses.dataclass
class ReadState:
    """What a reading counts and learns across frames (the dataset's ``lammps_*`` attributes).

    Attributes
    ----------
    tensile, zero, duplicates : int
        Contacts with a negative normal force; rows with zero normal and
        tangential force (dropped); repeated pairs (dropped).
    wall_info : dict
        Wall fix id -> {"wall", "walls", "layout"} (:func:`granstat_lammps.walls.wall_contacts`).
    units_used : set of str
        The unit systems the frames were read in.
    previous_timestep : int or None
        The timestep of the last frame read (frames must come in increasing timesteps).
    units_warned : bool
        Whether the "file says other units than units=" warning was given.
    types : dict
        Atom id -> atom type, from the ``ptype1 ptype2`` columns of ``compute
        property/local`` (the particle types where there is no atom file).
    """

    tensile: int = 0
    zero: int = 0
    duplicates: int = 0
    wall_info: dict = dataclasses.field(default_factory=dict)
    units_used: set = dataclasses.field(default_factory=set)
    previous_timestep: int | None = None
    units_warned: bool = False
    types: dict = dataclasses.field(default_factory=dict)


def _record_types(frame: Frame, fields, ids_i, ids_j, state: ReadState) -> None:
    """Learn atom id -> type from the ``ptype1 ptype2`` columns; an atom of two types is an error."""
    type_i, type_j = fields.column("type_i"), fields.column("type_j")
    if type_i is None or type_j is None:
        return
    ids = np.concatenate([ids_i, ids_j])
    types = np.concatenate([type_i, type_j])
    if types.size and (not np.all(np.isfinite(types)) or np.any(types != np.rint(types)) or np.any(types < 1)):
        raise InputError("the atom type columns (ptype1 ptype2) must hold whole numbers >= 1", file=frame.file,
                         line=frame.data_line, timestep=frame.timestep, parameter="property_local")
    order = np.lexsort((types, ids))
    ids, types = ids[order], types[order].astype(np.int64)
    first = np.ones(ids.size, dtype=bool)
    first[1:] = ids[1:] != ids[:-1]
    twice = ~first & (types != np.roll(types, 1))
    if twice.any():
        atom = int(ids[np.flatnonzero(twice)[0]])
        raise InputError(f"atom {atom} has two types in the ptype1 ptype2 columns", file=frame.file,
                         line=frame.data_line, timestep=frame.timestep, parameter="property_local")
    for atom, kind in zip(ids[first].tolist(), types[first].tolist()):
        known = state.types.setdefault(atom, kind)
        if known != kind:
            raise InputError(f"atom {atom} is of type {known} in an earlier frame and of type {kind} here",
                             file=frame.file, line=frame.data_line, timestep=frame.timestep,
                             parameter="property_local")


class _FrameFields:
    """The mapped columns of a frame: scalars and (x, y, z) vectors, as views where they can be."""

    def __init__(self, frame: Frame, mapping: dict[str, int]):
        self.data = frame.data
        self.mapping = mapping

    def column(self, name: str) -> np.ndarray | None:
        return self.data[:, self.mapping[name]] if name in self.mapping else None

    def vector(self, prefix: str = "", suffix: str = "") -> np.ndarray | None:
        names = [prefix + c + suffix for c in ("x", "y", "z")]
        if not all(n in self.mapping for n in names):
            return None
        first = self.mapping[names[0]]
        if [self.mapping[n] for n in names] == [first, first + 1, first + 2]:
            return self.data[:, first:first + 3]  # adjacent columns (the usual case): a view, no copy
        return np.stack([self.data[:, self.mapping[n]] for n in names], axis=1)


class _Branch:
    """The branch vectors ``b = x_i - x_j`` (m) and, made only when asked for, ``|b|`` and ``n = b / |b|``."""

    def __init__(self, vectors: np.ndarray | None):
        self.vectors = vectors
        self._norm = self._unit = None
        self._made = vectors is None

    def _make(self):
        if not self._made:
            norm = np.sqrt(np.einsum("ij,ij->i", self.vectors, self.vectors))
            with np.errstate(invalid="ignore", divide="ignore"):
                self._unit = self.vectors / norm[:, None]
            self._norm = norm
            self._made = True

    @property
    def norm(self) -> np.ndarray | None:
        self._make()
        return self._norm

    @property
    def unit(self) -> np.ndarray | None:
        self._make()
        return self._unit


def _scaled(values, factor):
    return values if factor == 1.0 else values * factor


def _contact_ids(frame: Frame, fields: _FrameFields, where: dict) -> tuple[np.ndarray, np.ndarray]:
    """The particle ids of each row, checked (whole, positive, no atom in contact with itself)."""
    mapping = fields.mapping
    ids_i, ids_j = fields.column("particle_i"), fields.column("particle_j")
    if ids_i is None or ids_j is None:
        raise InputError(
            "no particle ids among the columns (property/local patom1 patom2, LIGGGHTS id, or columns=); "
            f"header: {' '.join(frame.columns)}", **where, parameter="property_local")
    ids_i = particle_ids(ids_i, "particle_i", frame, frame.columns[mapping["particle_i"]])
    ids_j = particle_ids(ids_j, "particle_j", frame, frame.columns[mapping["particle_j"]])
    itself = ids_i == ids_j
    if itself.any():
        k = int(np.flatnonzero(itself)[0])
        raise InputError(f"row {k + 1} is a contact of atom {int(ids_i[k])} with itself (are the id columns "
                         f"right?)", file=frame.file, line=frame.data_line + k, timestep=frame.timestep,
                         column=frame.columns[mapping["particle_j"]])
    return ids_i, ids_j


def _all_finite(values: np.ndarray, frame: Frame, what: str) -> None:
    """Refuse a NaN or infinite value the dump itself holds (never stored as "unknown"), naming its line."""
    if frame.finite:  # the parser saw no NaN or infinity in the frame: nothing to look for
        return
    bad = ~np.all(np.isfinite(values), axis=1)
    if bad.any():
        k = int(np.argmax(bad))
        raise InputError(f"non-finite {what} ({', '.join(f'{v:g}' for v in values[k])}) in row {k + 1}",
                         file=frame.file, line=frame.data_line + k, timestep=frame.timestep)


def _all_columns_finite(frame: Frame, mapping: dict[str, int]) -> None:
    """Every column granstat reads from the frame holds finite numbers; else an InputError naming row and column."""
    data = frame.data
    if frame.finite or data.dtype.kind != "f" or not data.size:
        return  # the parser saw no NaN or infinity in the whole frame
    columns = sorted(set(mapping.values()))
    row, col = _kernels.first_nonfinite(data, np.array(columns, dtype=np.int64))  # no copy of the columns
    if row >= 0:
        names = {index: name for name, index in mapping.items()}
        column = columns[col]
        raise InputError(f"non-finite value ({data[row, column]:g}) for {names[column]} in row {row + 1}",
                         file=frame.file, line=frame.data_line + row, timestep=frame.timestep,
                         column=frame.columns[column] if column < len(frame.columns) else column)


def frame_box(frame: Frame, length: float) -> dict | None:
    """The frame's ``ITEM: BOX BOUNDS`` as the dataset's box: ``box_lower``, ``box_upper`` (m), ``box_periodic``.

    An axis is periodic when its boundary flags start with ``p`` (``pp``; ``ff``,
    ``fs``, ``fm``, ``ss``, ... are bounded).  A triclinic box with a nonzero
    tilt (or a general triclinic one, ``abc origin``) is refused: its dump
    bounds are the bounding box, not the cell, and the minimum image across a
    tilted cell is not the per-axis one.  None where the frame has no box.
    """
    if frame.box is None:
        return None
    where = {"file": frame.file, "line": frame.line, "timestep": frame.timestep}
    if frame.box.shape != (3, 2):
        raise InputError("a general triclinic box (BOX BOUNDS abc origin) is not supported: granstat's minimum "
                         "image is per axis; write the dump from an orthogonal box", **where)
    if frame.tilt is not None and np.any(frame.tilt != 0):
        raise InputError(f"a triclinic box with tilt factors xy xz yz = {' '.join(f'{t:g}' for t in frame.tilt)} "
                         "is not supported: its BOX BOUNDS are the bounding box, and the minimum image across a "
                         "tilted cell is not the per-axis one; write the dump from an orthogonal box", **where)
    flags = list(frame.boundary or [])
    if flags and len(flags) != 3:
        raise InputError(f"BOX BOUNDS needs 3 boundary flags (x y z), got {' '.join(flags)!r}", **where)
    periodic = np.array([bool(f) and f[0].lower() == "p" for f in flags] if flags else [False] * 3)
    return {"box_lower": frame.box[:, 0] * length, "box_upper": frame.box[:, 1] * length,
            "box_periodic": periodic}


def minimum_image(branch: np.ndarray, box: dict | None) -> np.ndarray:
    """Branch vectors (m, (n, 3)) folded to the nearest image across the periodic axes of :func:`frame_box`."""
    if box is None or not np.any(box["box_periodic"]):
        return branch
    periods = np.where(box["box_periodic"], box["box_upper"] - box["box_lower"], 0.0)
    return _minimum_image(branch, periods)


def _branch(frame, fields, atoms, ids_i, ids_j, length, box=None) -> _Branch:
    """b = x_i - x_j (m): the branch columns, the pair's positions, or the atom file's positions.

    Differences of positions take the minimum image across the box's periodic
    axes (the atom file's box, else the contact file's own ``BOX BOUNDS``).
    """
    branch = fields.vector("branch_")
    if branch is not None:
        _all_finite(branch, frame, "branch vector")
        return _Branch(_scaled(branch, length))
    pos_i, pos_j = fields.vector(suffix="_i"), fields.vector(suffix="_j")
    if pos_i is not None and pos_j is not None:
        _all_finite(pos_i, frame, "position of atom i")
        _all_finite(pos_j, frame, "position of atom j")
        branch = (pos_i - pos_j) * length
        return _Branch(atoms.minimum_image(branch) if atoms is not None else minimum_image(branch, box))
    if atoms is not None:
        return _Branch(atoms.minimum_image(atoms.position(ids_i, frame) - atoms.position(ids_j, frame)))
    return _Branch(None)


def _forces(frame, fields, branch: _Branch, force_unit, where):
    """(normal (N, signed), tangential (N) or None, total force vector (file units) or None)."""
    fn_signed = fields.column("normal_force")
    fn_vec = fields.vector("normal_force_")
    f_total = fields.vector("force_")
    ft_vec = fields.vector("tangential_force_")
    ft_mag = fields.column("tangential_force")
    if fn_signed is not None:
        normal = _scaled(fn_signed, force_unit)
        if fn_vec is None and ft_vec is not None and branch.vectors is not None:
            fn_vec = normal[:, None] * branch.unit / force_unit
    elif fn_vec is not None:
        unit = branch.unit
        normal = (np.einsum("ij,ij->i", fn_vec, unit) if unit is not None
                  else np.linalg.norm(fn_vec, axis=1)) * force_unit
    elif f_total is not None:
        unit = branch.unit
        if unit is None:
            raise InputError(
                "the total contact force needs a branch vector to give the normal force: dump the "
                "LIGGGHTS 'pos' group or give atoms= (a dump custom file with id x y z)", **where,
                parameter="atoms")
        along = np.einsum("ij,ij->i", f_total, unit)
        normal = along * force_unit
        fn_vec = along[:, None] * unit
        if ft_vec is None:
            ft_vec = f_total - fn_vec
    else:
        raise InputError(
            "no normal force among the columns: need compute pair/local 'force' or 'fx fy fz', LIGGGHTS "
            "'force' or 'force_normal': give pair_local= (the compute's keyword list), pair_gran_local=, "
            f"columns=, or a preset ({', '.join(_columns.PRESETS)}); header: {' '.join(frame.columns)}",
            **where, parameter="pair_local")
    if ft_mag is not None:
        tangential = _scaled(ft_mag, force_unit)
    elif ft_vec is not None:
        tangential = np.linalg.norm(ft_vec, axis=1) * force_unit
    else:
        tangential = None
    no_tangential = ft_mag is not None and not ft_mag.any()
    if f_total is None and fn_vec is None and branch.vectors is not None and no_tangential:
        fn_vec = normal[:, None] * branch.unit / force_unit
    if f_total is None and fn_vec is not None and ft_vec is not None:
        f_total = fn_vec + ft_vec
    elif f_total is None and fn_vec is not None and no_tangential:
        f_total = fn_vec
    return normal, tangential, f_total


def _kept_rows(frame, normal, tangential, ids_i, ids_j, tensile: str, state: ReadState):
    """(rows kept, normal force with tensile ones clipped): zero-force rows, tensile rows, repeated pairs.

    One numba pass finds non-finite forces, zero rows (neighbour pairs not in
    contact) and tensile rows; the repeated pairs (either order) are rare and
    looked for in NumPy.
    """
    n = normal.size
    keep = np.empty(n, dtype=np.bool_)
    normal_out = np.empty(n, dtype=np.float64)
    first_bad, zeros, n_tensile, first_tensile = _kernels.classify_contacts(
        normal, tangential if tangential is not None else normal, tangential is not None,
        _TENSILE_MODES[tensile], keep, normal_out)
    if first_bad >= 0:
        k = first_bad
        which, value = ("normal", normal[k]) if not np.isfinite(normal[k]) else ("tangential", tangential[k])
        raise InputError(f"non-finite {which} force ({value}) in row {k + 1}", file=frame.file,
                         line=frame.data_line + k, timestep=frame.timestep)
    state.zero += zeros
    state.tensile += n_tensile
    if n_tensile and tensile == "raise":
        k = first_tensile
        raise InputError(f"negative (tensile) normal force {normal[k]:g} N in row {k + 1} "
                         "(tensile='clip' or 'drop' to accept)", file=frame.file,
                         line=frame.data_line + k, timestep=frame.timestep, parameter="tensile")
    lo, hi = np.minimum(ids_i, ids_j), np.maximum(ids_i, ids_j)
    pair_key = lo * (int(hi.max(initial=0)) + 1) + hi
    ordered = np.sort(pair_key)
    if ordered.size > 1 and (ordered[1:] == ordered[:-1]).any():  # rare: find and drop the repeats
        _, first = np.unique(pair_key, return_index=True)
        unique = np.zeros(n, dtype=bool)
        unique[first] = True
        state.duplicates += int((~unique & keep).sum())
        keep &= unique
    return keep, normal_out


def check_overlaps(overlap, r_sum, frame: Frame, mapping, rows) -> None:
    """Refuse a frame where most contacts with a force have particles apart (swapped columns, wrong radii).

    Parameters
    ----------
    overlap, r_sum : ndarray
        Overlap ``r_i + r_j - |b|`` and ``r_i + r_j`` (m) of the kept contacts.
    frame : Frame
        The contact frame (file, line, timestep of the error).
    mapping : dict
        Field -> column position, to say which columns were read.
    rows : ndarray or None
        The frame row of each kept contact (None: every row kept).

    Raises
    ------
    InputError
        When more than :data:`NEGATIVE_OVERLAP_SHARE` of the contacts are apart
        by more than 1e-6 of their radii, at the first such row.
    """
    if overlap.size == 0:
        return
    apart = overlap < -1e-6 * r_sum
    share = float(np.count_nonzero(apart)) / overlap.size
    if share > NEGATIVE_OVERLAP_SHARE:
        k = int(np.flatnonzero(apart)[0])
        row = int(rows[k]) if rows is not None else k
        used = ", ".join(f"{name} = {frame.columns[i]}" for name, i in sorted(mapping.items(), key=lambda kv: kv[1])
                         if name in ("distance", "normal_force", "overlap"))
        raise InputError(f"{share:.0%} of the contacts have particles further apart than their radii (row "
                         f"{row + 1}: overlap {overlap[k]:.3g} m): are the columns in the order of the compute's "
                         f"keywords (pair_local=, columns=)? read as {used}",
                         file=frame.file, line=frame.data_line + row, timestep=frame.timestep)


def _add_walls(snap, pieces, walls, keep, sel, atoms, frame, tensile, state: ReadState) -> None:
    """Append the wall contacts to the snapshot; the top wall's load is the applied load."""
    w_keep = np.ones(walls["normal_force"].size, dtype=bool)
    w_tensile = walls["normal_force"] < 0
    if w_tensile.any():
        state.tensile += int(w_tensile.sum())
        if tensile == "raise":
            raise InputError("negative normal force on a wall contact", file=atoms.frame.file,
                             line=atoms.frame.line, timestep=frame.timestep, parameter="tensile")
        if tensile == "drop":
            w_keep &= ~w_tensile
        else:
            walls["normal_force"] = np.where(w_tensile, 0.0, walls["normal_force"])
    for name in ("normal_force", "tangential_force", "particle_i", "particle_j"):
        base = snap.get(name)
        if base is None:
            base = np.full(int(np.count_nonzero(keep)), np.nan)
        snap[name] = np.concatenate([base, walls[name][w_keep]])
    if "overlap" in snap:
        snap["overlap"] = np.concatenate([snap["overlap"], walls["overlap"][w_keep]])
    for key in ("force", "contact", "branch"):
        if pieces[key] is not None:
            pieces[key] = np.concatenate([pieces[key][sel], walls[key][w_keep]])
    top = walls["particle_j"][w_keep] == WALL_IDS["top"]
    if top.any():
        snap["applied_load"] = float(walls["normal_force"][w_keep][top].sum())
        snap["piston_position"] = float(np.mean(walls["contact"][w_keep][top][:, atoms.vertical]))


def _box_volume(frame: Frame, atoms, branch: np.ndarray | None, length: float):
    """The box's volume (m^3), or its area (m^2, x-y) in a 2D run, with attributes."""
    if atoms is not None:
        two_d = atoms.vertical == 1  # every atom at the same z: dimension 2, in x-y
    else:
        two_d = branch is not None and branch.shape[0] > 0 and not branch[:, 2].any()
    return box_volume_of(frame, two_d, length)


def box_volume_of(frame: Frame, two_d: bool, length: float):
    """The box's volume (m^3), or its area (m^2, x-y) where ``two_d``, with attributes."""
    extent = np.diff(frame.box[:, :2], axis=1)[:, 0] * length
    if two_d:
        return float(extent[0] * extent[1]), {"units": "m^2", "long_name": "area of the simulation box (x-y)"}
    return float(np.prod(extent)), {"units": "m^3", "long_name": "volume of the simulation box"}


def contact_snapshot(frame: Frame, mapping: dict[str, int], atoms: AtomFrame | None, units, state: ReadState, *,
                     tensile: str = "clip", walls: dict[str, int] | None = None) -> dict:
    """The snapshot of one frame (module docstring), as :func:`granstat.dataset.from_snapshots` takes it.

    Parameters
    ----------
    frame : Frame
        The parsed ``dump local`` frame.
    mapping : dict
        Field -> column position (:func:`granstat_lammps.columns.resolve_columns`).
    atoms : AtomFrame or None
        The atom frame of the same timestep.
    units : tuple of float
        (m, N, kg, s) per unit of the files (:data:`granstat_lammps.options.UNIT_SYSTEMS`).
    state : ReadState
        Counters and wall information, updated.
    tensile : {"clip", "drop", "raise"}
        What a negative normal force is.
    walls : dict, optional
        Fix id -> wall id for the atom file's wall fixes (the others: from their normals).

    Returns
    -------
    dict
        ``normal_force``, ``particle_i``, ``particle_j``, ``timestep`` and,
        where known, ``tangential_force``, ``time`` (s), ``overlap`` (m),
        ``force_x/y/z`` (N), ``contact_x/y/z``, ``branch_x/y/z`` (m),
        ``mean_relative_overlap``, ``max_relative_overlap``, ``applied_load``
        (N), ``piston_position`` (m), ``box_volume``, and the box
        (``box_lower``, ``box_upper`` (m), ``box_periodic``: :func:`frame_box`); no array shares memory
        with the frame.

    Raises
    ------
    InputError
        Naming file, line and timestep: no ids or no normal force among the
        columns, bad ids, non-finite forces, a tensile force with
        ``tensile="raise"``, particles apart in most contacts.
    """
    length, force_unit, _mass, time_unit = units
    where = {"file": frame.file, "line": frame.data_line, "timestep": frame.timestep}
    fields = _FrameFields(frame, mapping)
    ids_i, ids_j = _contact_ids(frame, fields, where)
    _record_types(frame, fields, ids_i, ids_j, state)
    box = frame_box(frame, length)
    branch = _branch(frame, fields, atoms, ids_i, ids_j, length, box)
    normal, tangential, f_total = _forces(frame, fields, branch, force_unit, where)
    keep, normal = _kept_rows(frame, normal, tangential, ids_i, ids_j, tensile, state)
    _all_columns_finite(frame, mapping)  # every number the dump supplies: a NaN is refused, never stored

    sel = slice(None) if keep.all() else keep  # no copies when every row is kept
    snap: dict = {"normal_force": normal[sel], "particle_i": ids_i[sel], "particle_j": ids_j[sel],
                  "timestep": frame.timestep}
    if tangential is not None:
        snap["tangential_force"] = tangential[sel]
    if frame.time is not None:
        snap["time"] = frame.time * time_unit
    r_i, r_j = (atoms.radius(ids_i, frame), atoms.radius(ids_j, frame)) if atoms is not None else (None, None)
    overlap = fields.column("overlap")
    if overlap is not None:
        overlap = overlap * length
    elif atoms is not None:
        distance = fields.column("distance")
        distance = _scaled(distance, length) if distance is not None else branch.norm
        if distance is not None:
            overlap = r_i + r_j - distance
    if overlap is not None:
        snap["overlap"] = overlap[sel]
    point = fields.vector("contact_")
    if point is not None:  # LIGGGHTS contactPoint
        point = _scaled(point, length)
    elif atoms is not None and branch.vectors is not None and overlap is not None:
        point = atoms.position(ids_i, frame) - branch.unit * (r_i - overlap / 2)[:, None]
    if atoms is not None:
        r_sum = r_i + r_j
        if overlap is not None:
            check_overlaps(overlap[sel], r_sum[sel], frame, mapping, None if keep.all() else np.flatnonzero(keep))
            rel = overlap[sel] / r_sum[sel]
            if rel.size:
                snap["mean_relative_overlap"] = float(np.mean(rel))
                snap["max_relative_overlap"] = float(np.max(rel))
    # the dataset's branch vector runs from i to j: -b
    pieces = {"force": _scaled(f_total, force_unit) if f_total is not None else None, "contact": point,
              "branch": -branch.vectors if branch.vectors is not None else None}
    wall_rows = wall_contacts(atoms, walls or {}, state.wall_info) if atoms is not None else None
    if wall_rows is not None and wall_rows["normal_force"].size:
        _add_walls(snap, pieces, wall_rows, keep, sel, atoms, frame, tensile, state)
    else:
        for key in ("force", "contact", "branch"):
            if pieces[key] is not None:
                pieces[key] = pieces[key][sel]
    if pieces["force"] is not None:
        for axis, c in enumerate("xyz"):
            snap[f"force_{c}"] = (pieces["force"][:, axis],
                                  {"units": "N", "long_name": f"contact force on particle_i, {c} component"})
    for key in ("contact", "branch"):
        if pieces[key] is not None:
            for axis, c in enumerate("xyz"):
                snap[f"{key}_{c}"] = pieces[key][:, axis]
    if box is not None:
        snap["box_volume"] = _box_volume(frame, atoms, branch.vectors, length)
        snap.update(box)
    # keep no views of the frame: it would stay in memory until the dataset is built
    for key, value in snap.items():
        values, attrs = value if isinstance(value, tuple) else (value, None)
        if isinstance(values, np.ndarray) and np.may_share_memory(values, frame.data):
            values = values.copy()
            snap[key] = values if attrs is None else (values, attrs)
    return snap
