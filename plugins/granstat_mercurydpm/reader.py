"""MercuryDPM files to the canonical contact dataset, in memory.

Three inputs (:func:`input_kind`):

* a ``.fstat`` and its ``.data`` (one snapshot per ``.fstat`` frame, joined
  with the ``.data`` frame of the same time for positions, radii and species);
* a restart in the keyword format (version 1.0, 0.14): one snapshot, every
  interaction with its force, the walls' own forces, species, masses;
* a restart of version 3, which stores no interactions: one snapshot, the
  ``.fstat`` frame at the restart's time, with the restart's particles.

Values are multiplied by ``length_unit`` (m per MercuryDPM length) and
``force_unit`` (N per MercuryDPM force): MercuryDPM has no units of its own,
and a run is in SI only when its author set it up so (the default, 1, takes
the numbers as metres and newtons; the attribute ``mercurydpm_units`` says so).
:func:`frame_plan` and :func:`snapshot_of` are what the lazy reader shares.
"""

from __future__ import annotations

import json
import os
import warnings
from dataclasses import dataclass

import numpy as np

from granstat.dataset import from_snapshots
from granstat.errors import GranstatWarning, InputError
from granstat.sources import reading
from granstat.sources.ids import integer_ids
from granstat.sources.boxes import BOX_ATTRIBUTE, box_entries, grain_roles
from granstat_mercurydpm.contacts import (
    ID_OFFSET,
    apply_tensile,
    fstat_contacts,
    fstat_snapshot,
    restart_contacts,
    restart_snapshot,
)
from granstat_mercurydpm.datafile import data_rows, index_data, particle_columns
from granstat_mercurydpm.fstat import FstatFrame, fstat_rows, index_fstat, read_fstat
from granstat_mercurydpm.restart import Restart, periodic_axes_of, read_restart, restart_version
from granstat.sources.rows import open_bytes
from granstat_mercurydpm.walls import WallNames

__all__ = ["Config", "Plan", "read_eager", "frame_plan", "snapshot_of", "snapshot_scalars", "particle_data", "attributes",
           "companion", "input_kind", "TIME_TOLERANCE"]

#: Relative tolerance of the times that join a ``.fstat`` frame with a ``.data`` frame or a restart.
TIME_TOLERANCE = 1e-8

LENGTH_NAMES = ("overlap", "branch_x", "branch_y", "branch_z", "contact_x", "contact_y", "contact_z")
FORCE_NAMES = ("normal_force", "tangential_force", "force_x", "force_y", "force_z")


@dataclass(frozen=True)
class Config:
    """The checked options of a read: the files, policies and units."""

    kind: str  # "fstat", "restart", "restart3"
    path: str
    fstat: str | None
    data: str | None
    tensile: str = "clip"
    truncated: str = "raise"
    length_unit: float = 1.0
    force_unit: float = 1.0


def companion(path: str, extension: str) -> str:
    """The file beside ``path`` with the same name and ``extension`` (``run.fstat`` -> ``run.data``)."""
    stem, _ = os.path.splitext(path)
    return stem + extension


@dataclass
class Plan:
    """What a read needs to make each snapshot: the frames, the join, the walls' names, the particles."""

    config: Config
    frames: list  # FstatFrame per snapshot (or [None] for a keyword restart)
    particles_of: list  # DataFrameInfo per snapshot, or the Restart
    dimension: int
    n_particles: int
    wall_ids: dict  # wall index or id -> granstat id
    wall_table: dict  # wall -> {"name", "normal"}
    restart: Restart | None = None
    counts: list | None = None
    tensile_count: int = 0
    periodic_axes: list | None = None  # (axis, lower, upper) per periodic axis; None: no restart says
    box_source: str = ""


def _join(frames: list[FstatFrame], data_frames, config: Config) -> list:
    times = np.array([d.time for d in data_frames])
    joined = []
    for frame in frames:
        k = int(np.argmin(np.abs(times - frame.time))) if times.size else -1
        if k < 0 or abs(times[k] - frame.time) > TIME_TOLERANCE * max(1.0, abs(frame.time)):
            raise InputError(f"no frame of {config.data} at t = {frame.time:.10g}: the .fstat and .data of a run "
                             f"are written at the same times", file=frame.file, line=frame.header_line)
        joined.append(data_frames[k])
    return joined


def _particle_table(info, buf_cache) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(positions (n, 3), radii, species) of a ``.data`` frame or a restart."""
    if isinstance(info, Restart):
        return info.position, info.radius, info.particle_species
    key = (info.file, info.start, info.end)
    every = buf_cache.get("particle tables")  # the eager read's: each frame's table, made once (the snapshot's,
    if every is not None and key in every:  # then particle_data's), as its dataset holds them all anyway
        return every[key]
    last = buf_cache.get("particle table")
    if last is not None and last[0] == key:  # else the frame parsed last only, so that memory stays one table
        return last[1]
    buf = buf_cache.get(info.file)
    if buf is None:
        buf = buf_cache[info.file] = open_bytes(info.file)
    rows = data_rows(info, buf)
    columns = particle_columns(info.dimension)
    position = np.zeros((info.particles, 3))
    for axis, name in enumerate("xyz"):
        if name in columns:
            position[:, axis] = rows[:, columns[name]]
    # the radii copied: a table does not hold its frame's rows
    species = integer_ids(rows[:, columns["species"]], "indSpecies", file=info.file,
                          lines=info.line + np.arange(rows.shape[0]), what="a species index")
    table = position, rows[:, columns["radius"]].copy(), species
    if every is not None:
        every[key] = table
    else:
        buf_cache["particle table"] = (key, table)
    return table


def _fstat_contacts(frame, config, buf, rows=None):
    rows = fstat_rows(frame, buf) if rows is None else rows
    contacts = fstat_contacts(rows, frame)
    return apply_tensile(contacts, config.tensile, file=frame.file, line=lambda c, k: frame.line + int(c["row"][k]))


def _usable(frames, config, buf):
    """The frames, without a last one cut short when ``truncated="drop"`` (with a warning)."""
    if config.truncated != "drop" or not frames:
        return frames
    try:
        fstat_rows(frames[-1], buf)
    except InputError as error:
        if frames[-1].end < buf.size:
            raise
        warnings.warn(f"{frames[-1].file}: the last frame (t = {frames[-1].time:g}) is cut short and is left "
                      f"out ({error.message})", GranstatWarning, stacklevel=3)
        return frames[:-1]
    return frames


def _refuse_times_out_of_order(frames) -> None:
    """The frames of an ``.fstat`` come in increasing output times: a time again or earlier is a run restarted
    into the same file (its restart frame written twice), or files run together, whose contacts would count
    twice."""
    for before, frame in zip(frames, frames[1:]):
        if not frame.time > before.time:
            raise InputError(f"the frame at t = {frame.time:.10g} follows the frame at t = {before.time:.10g} (line "
                             f"{before.header_line}): the frames of a .fstat come in increasing times (a run restarted "
                             f"into the same file writes its restart time twice; cut the file there)",
                             file=frame.file, line=frame.header_line)


def frame_plan(config: Config, *, keep_contacts: bool = False) -> tuple[Plan, list]:
    """Read every frame once: the joins, the walls' normals, the contact counts (and, if asked, the contacts)."""
    restart = None
    if config.kind in ("restart", "restart3"):
        restart = read_restart(config.path)
        if config.kind == "restart" and not restart.stores_interactions:
            raise InputError("this restart file has no Interactions section", file=config.path)
    if config.kind == "restart":
        contacts, tensile = apply_tensile(restart_contacts(restart), config.tensile, file=config.path, line=None)
        names = WallNames(restart.dimension)
        walls = contacts["with_wall"]
        names.add(contacts["j"][walls], contacts["u"][walls])
        plan = Plan(config, [None], [restart], restart.dimension, restart.particle_id.size, {}, {}, restart,
                    [contacts["fn"].size], tensile)
        _name_walls(plan, names)
        _find_periodic(plan)
        return plan, [contacts]
    buf = open_bytes(config.fstat)
    made = {}  # an .fstat read: each frame's contacts made as soon as its rows are parsed, its rows then freed
    refusal = []  # the first refusal of a frame's contacts, given once every frame has parsed (as before)

    def consume(frame, rows):
        if refusal:
            return
        try:
            made[id(frame)] = _fstat_contacts(frame, config, buf, rows)
        except InputError as error:
            refusal.append(error)

    if keep_contacts:  # the eager read: each frame's rows parsed as its end is found (one pass)
        pairs, dropped = read_fstat(config.fstat, buf, truncated=config.truncated,
                                    consume=consume if config.kind == "fstat" else None)
        if dropped is not None:
            warnings.warn(f"{config.fstat}: the last frame is cut short and is left out ({dropped})",
                          GranstatWarning, stacklevel=3)
        frames = [frame for frame, _ in pairs]
        parsed = {id(frame): rows for frame, rows in pairs if rows is not None}
    else:
        frames = _usable(index_fstat(config.fstat, buf, truncated=config.truncated), config, buf)
        parsed = {}
    _refuse_times_out_of_order(frames)
    if config.kind == "restart3":
        times = np.array([f.time for f in frames])
        match = np.flatnonzero(np.abs(times - restart.time) <= TIME_TOLERANCE * max(1.0, abs(restart.time)))
        if not match.size:
            raise InputError(f"a version-3 restart stores no interactions, and {config.fstat} has no frame at its "
                             f"time t = {restart.time:.10g} (frames: {', '.join(f'{t:g}' for t in times)})",
                             file=config.path, parameter="fstat")
        frames = [frames[int(match[-1])]]
        particles_of = [restart]
        dimension = restart.dimension
        n_particles = restart.particle_id.size
    else:
        data_frames = index_data(config.data)
        particles_of = _join(frames, data_frames, config)
        dimension = data_frames[0].dimension
        n_particles = max((d.particles for d in particles_of), default=0)
    names = WallNames(dimension)
    counts, kept, tensile = [], [], 0
    for frame, info in zip(frames, particles_of):
        if refusal and id(frame) not in made:
            raise refusal[0]
        done = made.pop(id(frame), None)
        contacts, clipped = done if done is not None else _fstat_contacts(frame, config, buf,
                                                                           parsed.pop(id(frame), None))
        _check_particles(frame, contacts, info)
        tensile += clipped
        walls = contacts["with_wall"]
        names.add(contacts["wall_index"][walls], contacts["normal"][walls])
        counts.append(int(contacts["fn"].size))
        if keep_contacts:
            kept.append(contacts)
    plan = Plan(config, frames, particles_of, dimension, n_particles, {}, {}, restart, counts, tensile)
    _name_walls(plan, names)
    _find_periodic(plan)
    return plan, kept


def _check_particles(frame: FstatFrame, contacts: dict, info) -> None:
    """Every particle index of a frame's contacts is one of its ``.data`` frame's (or restart's) particles."""
    count = info.particle_id.size if isinstance(info, Restart) else info.particles
    i, j, wall = contacts["i"], contacts["j"], contacts["with_wall"]
    beyond = (i >= count) | (~wall & (j >= count))
    if beyond.any():
        k = int(np.flatnonzero(beyond)[0])
        column = 2 if i[k] >= count else 3
        index = int(i[k] if column == 2 else j[k])
        raise InputError(f"particle index {index} is not one of the {count} particles of {info.file} at "
                         f"t = {frame.time:.10g} (indices 0..{count - 1})", file=frame.file,
                         line=frame.line + int(contacts["row"][k]), column=column)


def _find_periodic(plan: Plan) -> None:
    """The periodic axes of the run: its restart's ``PeriodicBoundary`` lines (for a ``.fstat``, those of the
    ``.restart`` beside it by name, read up to its particles); where there is none, the box is taken as bounded."""
    config = plan.config
    where = "the domain of the restart's header (xMin .. zMax)"
    if plan.restart is not None:
        plan.periodic_axes = plan.restart.periodic_axes
        where += ", periodic axes from its Boundaries section"
    else:
        beside = companion(config.fstat, ".restart")
        plan.periodic_axes = periodic_axes_of(beside) if os.path.isfile(beside) else None
        where = "the box of each .fstat frame's header"
        if plan.periodic_axes is None:
            where += ("; periodic axes unknown (no readable .restart beside the .fstat, where MercuryDPM writes "
                      "its PeriodicBoundary lines): taken as bounded")
        else:
            where += f", periodic axes from the PeriodicBoundary lines of {beside}"
    if plan.periodic_axes is not None:
        where += f" ({', '.join('xyz'[a] for a, _, _ in plan.periodic_axes) or 'none'})"
    if plan.dimension == 2:
        where += "; 2D: z unknown (NaN)"
    plan.box_source = where


def _name_walls(plan: Plan, names: WallNames) -> None:
    plan.wall_ids = {w: int(i) for w, i in zip(names.first, names.ids(np.array(list(names.first), dtype=np.int64)))}
    plan.wall_table = {str(w): {"name": name, "normal": [float(v) for v in names.first[w]]}
                       for w, name in sorted(names.names().items())}


def snapshot_of(plan: Plan, k: int, contacts: dict | None = None, buf_cache: dict | None = None) -> dict:
    """Snapshot ``k`` of a plan (its contacts read again unless given), in granstat's units."""
    config = plan.config
    buf_cache = {} if buf_cache is None else buf_cache
    frame = plan.frames[k]
    info = plan.particles_of[k]
    if config.kind == "restart":
        walls = contacts["with_wall"]
        snap = restart_snapshot(contacts, np.array([plan.wall_ids[int(w)] for w in contacts["j"][walls]],
                                                   dtype=np.int64))
    else:
        if contacts is None:
            buf = buf_cache.get(frame.file)
            if buf is None:
                buf = buf_cache[frame.file] = open_bytes(frame.file)
            contacts, _ = _fstat_contacts(frame, config, buf)
            if contacts["fn"].size != plan.counts[k]:
                raise InputError(f"the file changed since it was opened: {contacts['fn'].size} contacts at "
                                 f"t = {frame.time:g}, {plan.counts[k]} before", file=frame.file,
                                 line=frame.header_line)
        position, radius, _ = _particle_table(info, buf_cache)  # by index (a version-3 restart numbers them so)
        walls = contacts["with_wall"]
        wall_ids = np.array([plan.wall_ids[int(w)] for w in contacts["wall_index"][walls]], dtype=np.int64)
        snap = fstat_snapshot(contacts, frame.version, radius, position, wall_ids)
    length, force = config.length_unit, config.force_unit
    for names, unit in ((LENGTH_NAMES, length), (FORCE_NAMES, force)):
        if unit != 1.0:  # SI already: no copies
            for name in names:
                snap[name] = snap[name] * unit
    snap.update(snapshot_scalars(plan, k))
    return snap


def snapshot_scalars(plan: Plan, k: int) -> dict:
    """The time, box volume (area in 2D) and box of snapshot ``k``, from the frame header or the restart.

    The box's bounds are the domain MercuryDPM writes (``xMin .. zMax``); an
    axis with an axis-aligned ``PeriodicBoundary`` is periodic, between the
    boundary's own positions (see :func:`granstat_mercurydpm.restart.read_restart`).
    In 2D the z bounds are unknown (NaN).
    """
    if plan.frames[k] is None:
        time, box = plan.restart.time, np.concatenate([plan.restart.box_min, plan.restart.box_max])
    else:
        time, box = plan.frames[k].time, np.asarray(plan.frames[k].box, dtype=float)
    length = plan.config.length_unit
    extent = (box[3:] - box[:3]) * length
    lower, upper = box[:3] * length, box[3:] * length
    periodic = np.zeros(3, dtype=bool)
    for axis, left, right in plan.periodic_axes or ():
        if left is not None and right is not None and right > left:
            lower[axis], upper[axis] = left * length, right * length
        periodic[axis] = True
    if plan.dimension == 2:
        lower[2] = upper[2] = np.nan
        periodic[2] = False
        scalars = {"time": time, "box_volume": (float(extent[0] * extent[1]),
                                                {"units": "m^2", "long_name": "area of the box"})}
    else:
        scalars = {"time": time, "box_volume": float(np.prod(extent))}
    scalars.update(box_entries(lower, upper, periodic))
    return scalars


def particle_data(plan: Plan, buf_cache: dict | None = None) -> dict:
    """Positions (per snapshot), radii, species and (restarts) masses of the particles, in granstat's units."""
    buf_cache = {} if buf_cache is None else buf_cache
    config = plan.config
    if isinstance(plan.particles_of[0], Restart):
        restart = plan.particles_of[0]
        ids = restart.particle_id
        position = restart.position[None, :, :]
        radius = restart.radius
        species = restart.particle_species
        with np.errstate(divide="ignore"):
            mass = np.where(restart.inverse_mass > 0, 1.0 / restart.inverse_mass, np.nan)
        fixed = (restart.inverse_mass == 0).astype(np.int8)
    else:
        n = plan.n_particles
        ids = np.arange(n, dtype=np.int64)
        position = np.full((len(plan.frames), n, 3), np.nan)
        radius = np.full(n, np.nan)
        species = np.full(n, -1, dtype=np.int64)
        for k, info in enumerate(plan.particles_of):
            xyz, r, s = _particle_table(info, buf_cache)
            position[k, : info.particles] = xyz
            radius[: info.particles] = r
            species[: info.particles] = s
        mass = fixed = None
    length = config.length_unit
    out = {"particle_id": ids + ID_OFFSET, "radius": radius * length, **grain_roles(ids.size, species),
           "mercurydpm_id": (ids, {"units": "1", "long_name": "MercuryDPM's own particle id (index in a .fstat)"})}
    axes = "xy" if plan.dimension == 2 else "xyz"
    for a, name in enumerate(axes):
        out[name] = position[:, :, a] * length
    if mass is not None:
        out["mass"] = mass  # 1 / invMass, in the run's own mass unit (kg for a run set up in SI)
        out["fixed"] = (fixed, {"units": "1", "long_name": "1 for a particle MercuryDPM holds fixed (invMass 0)"})
    return out


def attributes(plan: Plan) -> dict:
    """The dataset attributes: the run, its walls and species, the units' meaning."""
    config = plan.config
    attrs = {
        "spatial_axes": "x y" if plan.dimension == 2 else "x y z",
        "mercurydpm_input": config.kind,
        "mercurydpm_walls": json.dumps(plan.wall_table, sort_keys=True),
        "mercurydpm_units": (f"MercuryDPM has no units: lengths were multiplied by length_unit = "
                             f"{config.length_unit:g} m and forces by force_unit = {config.force_unit:g} N"),
        "tensile_contacts": int(plan.tensile_count),
        BOX_ATTRIBUTE: plan.box_source,
        "particle_ids": "MercuryDPM's particle index (.fstat, .data) or id (restart) + 1: granstat's ids are positive",
        "particle_types": "MercuryDPM's species index (indSpecies; the .data's info column)",
    }
    if config.kind != "restart":
        attrs["fstat_version"] = int(plan.frames[0].version) if plan.frames else 1
    restart = plan.restart
    if restart is not None:
        attrs.update({
            "mercurydpm_restart_version": restart.version, "mercurydpm_name": restart.name,
            "mercurydpm_species": json.dumps(restart.species, sort_keys=True),
            "gravity": " ".join(f"{g:g}" for g in restart.gravity),
            "periodic_shifts": json.dumps(restart.periodic_shifts),
        })
        friction = {s.get("slidingFrictionCoefficient", s.get("mu")) for s in restart.species
                    if not s["type"].endswith("MixedSpecies")}
        if len(friction) == 1 and isinstance(next(iter(friction)), float):
            attrs["friction"] = next(iter(friction))  # one sliding friction for every species (gs.network)
        forces = {str(w["id"]): w["force"] for w in restart.walls if w["force"] is not None}
        if forces:
            attrs["mercurydpm_wall_forces"] = json.dumps(forces, sort_keys=True)
    return attrs


def read_eager(config: Config, *, source: str, source_options: dict):
    """The whole dataset in memory."""
    plan, contacts = frame_plan(config, keep_contacts=True)
    cache: dict = {"particle tables": {}}  # each .data frame parsed once
    snapshots = [snapshot_of(plan, k, contacts[k], cache) for k in range(len(plan.frames))]
    # copy=False: a one-frame dataset keeps the snapshot's own new arrays (no second copy of each column)
    return from_snapshots(snapshots, particles=particle_data(plan, cache), source=source,
                          source_options=source_options, attrs=attributes(plan), check=False, copy=False)


def input_kind(path: str) -> str:
    """"restart", "restart3" or "fstat", from the first bytes of ``path``."""
    with reading(path):
        with open(path, "rb") as handle:
            head = handle.read(256)
    first = head.split(b"\n", 1)[0].decode("ascii", "replace")
    version = restart_version(first)
    if version == "3":
        return "restart3"
    if version is not None:
        return "restart"
    return "fstat"
