"""The ``lammps`` source: LAMMPS and LIGGGHTS granular ``dump local`` files.

Reads the contacts written by

* LAMMPS ``compute pair/local`` (+ ``compute property/local patom1 patom2``)
  for the granular pair styles (``granular``, ``gran/hooke``,
  ``gran/hooke/history``, ``gran/hertz/history``), dumped with ``dump local``;
* LIGGGHTS ``compute pair/gran/local``, dumped with ``dump local``;

optionally joined, by timestep, with a companion ``dump custom`` atom file
(``atoms=``: ``id``, ``x y z``, ``radius``, ``mass`` and the per-atom wall
contacts of ``fix wall/gran ... contacts`` (LAMMPS: 8 columns per wall, in
contact flag, force, contact point, radius) or the wall force stored by
LIGGGHTS ``fix wall/gran ... store_force yes`` (3 columns ``f_force_ID[1..3]``)).

The modules, in the order the data flow through them:

* :mod:`granstat_lammps.stream`, :mod:`granstat_lammps.rows` and
  :mod:`granstat_lammps.dump`: the bytes of the files, the rows of a frame,
  and the item-driven parser of the text dumps over them;
* :mod:`granstat_lammps.columns`: what each column means (keyword lists,
  presets, ``dump_modify colname`` names, or ``columns=``);
* :mod:`granstat_lammps.options`: presets, keyword lists, walls, units, checked once;
* :mod:`granstat_lammps.atoms`: the atom file joined by timestep, and
  :mod:`granstat_lammps.walls` its wall contacts;
* :mod:`granstat_lammps.contacts`: the contacts of one frame (forces, branch
  vectors, overlaps, walls), in SI units;
* :mod:`granstat_lammps.reader`: the walk over the frames and the dataset
  they make, in memory; :mod:`granstat_lammps.lazy`: the same dataset, dask-backed.

``applied_load`` is the sum of the normal forces on the top wall (the piston)
and ``piston_position`` the mean height of its contact points, in snapshots
that have top-wall contacts.
"""

from __future__ import annotations

import dataclasses
import os
import re

from granstat.errors import InputError
from granstat.sources import ForceSource
from granstat_lammps.lazy import read_lazy
from granstat_lammps.options import CHUNKS_CHOICES, DEFAULT_PROPERTY_LOCAL, UNIT_SYSTEMS, reader_config
from granstat_lammps.parallel import check_workers, default_workers, parallel_possible, read_parallel
from granstat_lammps.reader import read_eager
from granstat_lammps.stream import expand_series, open_binary

__all__ = ["LammpsSource", "UNIT_SYSTEMS"]

_SNIFF = re.compile(rb"^\s*ITEM:\s*(TIMESTEP|UNITS|TIME)\b")


class LammpsSource(ForceSource):
    """Contact forces from LAMMPS / LIGGGHTS ``dump local`` files (see the module docstring).

    Options
    -------
    pair_local : str or list, optional
        The keyword list of LAMMPS ``compute pair/local`` as typed in the
        input script, e.g. ``"dist force fx fy fz p1 p2 p3 p4"``.
    property_local : str or list or None
        The keyword list of ``compute property/local`` (default
        ``"patom1 patom2"``, or the preset's), used when a compute of that
        many columns is in the header; None: no such compute.
    pair_gran_local : str or list, optional
        The LIGGGHTS ``compute pair/gran/local`` groups (``"pos id force delta"``);
        their order does not matter (the compute writes a fixed order).
    columns : dict, optional
        Explicit map header name (or 1-based number) -> keyword or field; wins.
    preset : str, optional
        A named recipe (:data:`granstat_lammps.columns.PRESETS`) setting the
        above where they are not given: an option given wins over the preset.
    pair_style : str
        Which pair style wrote the file, for the meaning of ``pN``
        (``granular``, ``gran/hooke/history``, ``gran/hertz/history``,
        ``gran/hooke``).  Default ``granular``.
    atoms : str, optional
        Companion ``dump custom`` file (or ``*`` series), joined by timestep.
    walls : dict or str, optional
        Which wall each wall fix of the atom file is: ``"wb=bottom wt=top"``
        or ``{"wb": -1}``.  Default: found from the wall normals.
    units : str, optional
        LAMMPS unit system of the files (si, cgs, micro, nano); default the
        file's ``ITEM: UNITS`` or ``si``.  Values are converted to SI.
    truncated : {"raise", "drop"}
        A truncated last frame is an error, or (``"drop"``) dropped with a warning.
    tensile : {"clip", "drop", "raise"}
        Contacts whose normal force is negative (attractive, or damping while
        separating): set to 0 and counted (default), dropped and counted, or an error.
    chunks : {None, "snapshot"}
        ``None`` (default): read everything into memory.  ``"snapshot"``: a
        lazy dataset, the same canonical dataset with dask arrays of one chunk
        per snapshot (:func:`granstat_lammps.lazy.read_lazy`): opening reads
        the files once, one snapshot at a time, keeping only the per-snapshot
        counts and scalars; each chunk is read again from its offset when
        computed.  ``gs.save`` / ``granstat convert`` then write it snapshot
        by snapshot, in memory bounded by a few snapshots.
    workers : int, optional
        Threads that read the frames side by side (the in-memory read), each
        a byte range of whole frames: 1 reads serially; None (default) one
        per 32 MB of text (:data:`granstat_lammps.parallel.PARALLEL_BYTES`),
        at most 2 and the CPUs the process may use, so a file under 64 MB is
        read serially.  The dataset is the serial read's, value for value,
        and so is every error.  Compressed files, an atom file (``atoms=``),
        ``chunks="snapshot"`` and a read from a thread other than the main
        one are read serially (:mod:`granstat_lammps.parallel`).  Not part of
        the provenance (``source_options``): it does not change the result.
    roles : dict or str, optional
        Which atom types are bodies rather than grains: ``"piston=2"`` or
        ``{"piston": [2, 3]}``.  The dataset's ``particle_type`` is the atom
        type (the atom file's ``type`` column, else ``ptype1 ptype2`` of
        ``compute property/local``) and ``particle_role`` is the role of its
        type, "grain" for the types not named.  The network and the fits then
        take the grains alone, the piston's contacts counting as the top
        wall's (:func:`granstat.dataset.grains_only`).
    """

    name = "lammps"
    description = "LAMMPS compute pair/local and LIGGGHTS compute pair/gran/local dump files"
    url = "https://docs.lammps.org/compute_pair_local.html"
    file_extensions = (".dump", ".lammpstrj", ".local", ".dump.gz", ".lammpstrj.gz", ".local.gz",
                       ".dump.zst", ".lammpstrj.zst", ".local.zst")
    file_options = ("atoms",)

    def __init__(
        self,
        path=None,
        *,
        pair_local=None,
        property_local=DEFAULT_PROPERTY_LOCAL,
        pair_gran_local=None,
        columns=None,
        preset: str | None = None,
        pair_style: str | None = None,
        atoms: str | None = None,
        walls=None,
        units: str | None = None,
        truncated: str = "raise",
        tensile: str = "clip",
        chunks: str | None = None,
        roles=None,
        workers: int | None = None,
    ) -> None:
        config = reader_config(None, pair_local=pair_local,
                               property_local=property_local, pair_gran_local=pair_gran_local, columns=columns,
                               preset=preset, pair_style=pair_style, atoms=atoms, walls=walls, units=units,
                               truncated=truncated, tensile=tensile, roles=roles)
        recipe = config.recipe
        if chunks not in CHUNKS_CHOICES:
            raise InputError(f"chunks must be None (read into memory) or 'snapshot' (lazy, one dask chunk per "
                             f"snapshot), got {chunks!r}", parameter="chunks")
        super().__init__(
            path,
            pair_local=recipe.pair_local,
            property_local=recipe.property_local,
            pair_gran_local=recipe.pair_gran_local,
            columns=dict(columns) if columns is not None else None,
            preset=preset,
            pair_style=recipe.pair_style,
            atoms=atoms,
            walls=walls,
            units=units,
            truncated=truncated,
            tensile=tensile,
            chunks=chunks,
            roles=roles,
        )
        #: Reader processes (``workers=``, checked; None: :func:`granstat_lammps.parallel.default_workers`).
        self.workers = check_workers(workers)
        expand_series(self.path)
        if atoms is not None:
            expand_series(os.fspath(atoms))
        #: The checked options the readers take (:class:`granstat_lammps.options.ReaderConfig`).
        self.config = dataclasses.replace(config, path=self.path)

    @classmethod
    def guess_can_open(cls, path) -> bool:
        text = os.fspath(path)
        base = os.path.basename(text).lower()
        if base.endswith(".nc"):
            return False
        try:
            files = expand_series(text)
        except InputError:
            return False
        try:
            with open_binary(files[0]) as handle:
                head = handle.read(256)
        except Exception:
            return super().guess_can_open(text) or base.startswith("dump.")
        return bool(_SNIFF.match(head))

    def _read(self):
        if self.options["chunks"] is not None:
            return read_lazy(self)
        workers = self.workers if self.workers is not None else default_workers(self.config)
        if workers > 1 and parallel_possible(self.config):
            return read_parallel(self.config, workers, source=self.name, source_options=self.options)
        return read_eager(self.config, source=self.name, source_options=self.options)
