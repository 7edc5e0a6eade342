"""Reading the files into snapshots: the walk over the frames, and the dataset the snapshots make.

Both readers run the same steps: :func:`walk_frames` yields each contact frame
with its column map, its atom frame (joined by timestep) and its unit system;
:func:`granstat_lammps.contacts.contact_snapshot` turns it into a snapshot;
:func:`build_dataset` makes the canonical dataset of the snapshots with the
reading's ``lammps_*`` attributes.  :func:`read_eager` does it all in memory,
where it can without the snapshots: :func:`read_frames` writes the contacts of
every frame into whole-file columns (:mod:`granstat_lammps.columnar`) and
:func:`build_columns_dataset` makes the same dataset of them;
:func:`granstat_lammps.lazy.read_lazy` keeps only the counts and builds each
snapshot again when its dask chunk is computed.
"""

from __future__ import annotations

import os
from collections.abc import Iterable, Iterator

import numpy as np
import xarray as xr

from granstat.dataset import from_snapshots
from granstat.errors import InputError
from granstat_lammps import columns as _columns
from granstat_lammps._warnings import warn_user
from granstat_lammps.atoms import AtomFrame, AtomFrameJoin, particle_data
from granstat_lammps.columnar import ContactColumns, Fallback, SharedColumns, column_plan
from granstat_lammps.contacts import ReadState, contact_snapshot
from granstat_lammps.dump import Frame, iter_frames
from granstat_lammps.options import UNIT_SYSTEMS, ReaderConfig
from granstat_lammps.stream import expand_series

__all__ = ["walk_frames", "dataset_attrs", "build_dataset", "build_columns_dataset", "read_frames", "read_eager"]


def walk_frames(config: ReaderConfig, state: ReadState, frames: Iterable[Frame] | None = None
                ) -> Iterator[tuple[Frame, dict, AtomFrame | None, tuple]]:
    """Yield ``(frame, mapping, atoms, units)`` for each snapshot of the files.

    One frame (and one atom frame) at a time: memory is bounded by a snapshot.

    Parameters
    ----------
    config : ReaderConfig
        The checked options.
    state : ReadState
        Updated: the previous timestep, the unit systems used, the units warning.
    frames : iterable of Frame, optional
        The contact frames to walk (default: every frame of ``config.path``;
        a worker of :mod:`granstat_lammps.parallel` passes those of its byte range).

    Yields
    ------
    frame : Frame
        The contact frame.
    mapping : dict
        Field -> column position of its header (resolved once per distinct header).
    atoms : AtomFrame or None
        The atom frame of its timestep.
    units : tuple of float
        (m, N, kg, s) per unit of the files: ``units=``, else the file's
        ``ITEM: UNITS``, else si.

    Raises
    ------
    InputError
        Naming file, line and timestep: timesteps not increasing, unknown
        units, an atom file without the frame's timestep.
    """
    recipe = config.recipe
    atom_join = AtomFrameJoin(config.atoms, config.truncated) if config.atoms is not None else None
    mapping_cache: dict[tuple, dict[str, int]] = {}
    if frames is None:
        frames = iter_frames(config.path, truncated=config.truncated)
    for frame in frames:
        key = tuple(frame.columns)
        if key not in mapping_cache:
            if frame.label.upper() == "ATOMS":  # a dump custom file where the contacts (dump local) belong
                raise InputError(
                    f"this is a 'dump custom' atom file (ITEM: ATOMS {' '.join(frame.columns[:6])}"
                    f"{' ...' if len(frame.columns) > 6 else ''}), not the 'dump local' file of the contacts; "
                    f"read the contacts file and pass this one with atoms={frame.file}",
                    file=frame.file, line=frame.line, parameter="atoms")
            mapping_cache[key] = _columns.resolve_columns(
                frame.columns,
                pair_local=recipe.pair_local_words,
                property_local=recipe.property_local_words,
                pair_gran_local=recipe.pair_gran_local_words,
                explicit=config.columns,
                pair_style=recipe.pair_style,
                file=frame.file,
            )
        previous = state.previous_timestep
        if previous is not None and frame.timestep <= previous:
            what = "the same frame twice?" if frame.timestep == previous else "timesteps go backwards:"
            raise InputError(f"timestep {frame.timestep} follows timestep {previous} ({what} frames must "
                             f"come in increasing timesteps; a restart that resets the step counter belongs "
                             f"in a file of its own)", file=frame.file, line=frame.line, timestep=frame.timestep)
        state.previous_timestep = frame.timestep
        if config.units is not None and frame.units is not None and frame.units != config.units \
                and not state.units_warned:
            state.units_warned = True
            warn_user(f"{frame.file}:{frame.line}: the file says ITEM: UNITS {frame.units} but units="
                      f"{config.units!r} was given: the option wins (values read as {config.units!r})")
        units = config.units or frame.units or "si"
        state.units_used.add(units)
        if units not in UNIT_SYSTEMS:
            raise InputError(f"ITEM: UNITS {units!r} is not supported ({', '.join(UNIT_SYSTEMS)})",
                             file=frame.file, line=frame.line, timestep=frame.timestep)
        atoms = atom_join.frame_at(frame, UNIT_SYSTEMS[units]) if atom_join is not None else None
        yield frame, mapping_cache[key], atoms, UNIT_SYSTEMS[units]


def dataset_attrs(config: ReaderConfig, state: ReadState) -> dict:
    """The ``lammps_*`` attributes of the dataset: pair style, what was counted and dropped, units, walls."""
    attrs = {
        "lammps_pair_style": config.recipe.pair_style,
        "lammps_tensile_contacts": state.tensile,
        "lammps_tensile_handling": config.tensile,
        "lammps_zero_force_rows_dropped": state.zero,
        "lammps_duplicate_pairs_dropped": state.duplicates,
        "lammps_units": ", ".join(sorted(state.units_used)),
    }
    if state.wall_info:
        attrs["lammps_walls"] = {k: v["wall"] for k, v in state.wall_info.items()}
    return attrs


def _with_roles(particles: dict | None, config: ReaderConfig, state: ReadState) -> dict | None:
    """The particle data with ``particle_type`` (the atom file's, else ``ptype1 ptype2``) and ``particle_role``."""
    if particles is None and state.types:  # no atom file: the particles named by the ptype columns
        ids = np.fromiter(sorted(state.types), dtype=np.int64, count=len(state.types))
        particles = {"particle_id": ids, "particle_type": np.asarray([state.types[i] for i in ids.tolist()])}
    if particles is None:
        if config.roles:
            raise InputError("roles needs the atom types: an atom file with a type column (atoms=) or the "
                             "ptype1 ptype2 columns of compute property/local", file=config.path, parameter="roles")
        return None
    particles = dict(particles)
    if "particle_type" not in particles:
        if config.roles:
            raise InputError("roles needs the atom types: the atom file has no type column (dump custom ... type)",
                             file=config.atoms or config.path, parameter="roles")
        particles["particle_role"] = np.full(np.asarray(particles["particle_id"]).size, "grain")
        return particles
    types = np.asarray(particles["particle_type"], dtype=np.int64)
    missing = sorted(set(config.roles) - set(np.unique(types).tolist()))
    if missing:
        raise InputError(f"roles names atom type(s) {', '.join(map(str, missing))}, which no atom has (types: "
                         f"{', '.join(map(str, np.unique(types).tolist()))})", file=config.atoms or config.path,
                         parameter="roles")
    particles["particle_role"] = np.asarray([config.roles.get(t, "grain") for t in types.tolist()], dtype=str)
    return particles


def _finish(particles: dict | None, config: ReaderConfig, state: ReadState) -> dict | None:
    """The particle data with roles, and the tensile warning: what both dataset builders do first."""
    particles = _with_roles(particles, config, state)
    if state.tensile:
        done = "set them to 0" if config.tensile == "clip" else "dropped them"
        warn_user(f"{config.path}: {state.tensile} contact(s) had a negative (tensile) normal force; "
                  f"tensile={config.tensile!r} {done}")
    return particles


def build_dataset(snapshots: list[dict], particles: dict | None, config: ReaderConfig, state: ReadState, *,
                  source: str, source_options: dict) -> xr.Dataset:
    """The canonical dataset of the snapshots (not validated: the source's ``read`` validates it once).

    Warns (:class:`granstat.errors.GranstatWarning`) when contacts had a
    tensile normal force, saying what was done with them.
    """
    if not snapshots:
        raise InputError("no frames in the file", file=config.path)
    if any("applied_load" in s for s in snapshots):
        for s in snapshots:
            s.setdefault("applied_load", 0.0)
    particles = _finish(particles, config, state)
    return from_snapshots(snapshots, particles=particles, source=source, source_options=source_options,
                          attrs=dataset_attrs(config, state), check=False)


def build_columns_dataset(columns: ContactColumns, config: ReaderConfig, state: ReadState, *, source: str,
                          source_options: dict) -> xr.Dataset:
    """:func:`build_dataset` of frames read into whole-file columns (:mod:`granstat_lammps.columnar`)."""
    particles = _finish(None, config, state)
    return columns.dataset(particles, source=source, source_options=source_options,
                           attrs=dataset_attrs(config, state))


def read_frames(config: ReaderConfig, state: ReadState, frames: Iterable[Frame] | None = None, *,
                columnar: bool = True, total_bytes: int = 0, start: int = 0,
                shared: tuple[SharedColumns, int] | None = None
                ) -> tuple[ContactColumns | None, list[dict], list[AtomFrame]]:
    """Read the frames into whole-file columns where it can, else into snapshots.

    Returns ``(columns, snapshots, atom_frames)``: ``columns``
    (:class:`granstat_lammps.columnar.ContactColumns`) holds every frame and
    ``snapshots`` is empty, or ``columns`` is None and ``snapshots`` holds
    one :func:`contact_snapshot` per frame.  The columns are taken where the
    first frame's header has a :func:`~granstat_lammps.columnar.column_plan`
    and there is no atom file (and ``columnar``); a frame they cannot hold
    (another header, a time or a box where the others have none) turns the
    frames read so far into their snapshots, and the walk goes on with
    snapshots, reading no frame twice.  ``total_bytes`` and ``start``: the
    bytes to be read and where in the first file (the columns' first guess
    of their length).  ``shared``: whole-file columns shared with the other
    reader threads and this reader's slot in them
    (:class:`~granstat_lammps.columnar.SharedColumns`).
    """
    snapshots: list[dict] = []
    atom_frames: list[AtomFrame] = []
    columns = None
    columns_mapping = None
    for frame, mapping, atoms, units in walk_frames(config, state, frames):
        if atoms is not None:
            atom_frames.append(atoms)
        if columnar and columns is None:
            plan = column_plan(mapping) if atoms is None else None
            if plan is None:
                columnar = False
            else:
                columns = ContactColumns(plan, total_bytes, config.tensile, start, mapping=mapping, shared=shared)
                columns_mapping = mapping
        snap = None
        if columns is not None:
            try:
                if mapping is not columns_mapping and mapping != columns_mapping:
                    raise Fallback("another header")
                if columns.add_frame(frame, units, state):
                    continue
                snap = contact_snapshot(frame, mapping, atoms, units, state, tensile=config.tensile,
                                        walls=config.walls)
                columns.add_snapshot(snap, frame)
                continue
            except Fallback:
                snapshots = columns.snapshots()
                columns = None
                columnar = False
        if snap is None:
            snap = contact_snapshot(frame, mapping, atoms, units, state, tensile=config.tensile, walls=config.walls)
        snapshots.append(snap)
    return columns, snapshots, atom_frames


def read_eager(config: ReaderConfig, *, source: str, source_options: dict, columnar: bool = True) -> xr.Dataset:
    """Every snapshot of the files, in memory, as the canonical dataset (not yet validated).

    ``columnar``: the frames into whole-file columns where they can be
    (:func:`read_frames`); False: one :func:`contact_snapshot` per frame
    joined by :func:`granstat.dataset.from_snapshots`, always (the same
    dataset, the reference the tests compare with).
    """
    state = ReadState()
    total = sum(os.path.getsize(name) for name in expand_series(config.path)) if columnar else 0
    columns, snapshots, atom_frames = read_frames(config, state, columnar=columnar, total_bytes=total)
    if columns is not None:
        return build_columns_dataset(columns, config, state, source=source, source_options=source_options)
    particles = particle_data(atom_frames) if atom_frames else None
    return build_dataset(snapshots, particles, config, state, source=source, source_options=source_options)
