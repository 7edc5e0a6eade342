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

What each column means is set by :mod:`granstat_lammps.columns` (keyword
lists, presets, ``dump_modify colname`` names, or ``columns=``); the file
parsing is :mod:`granstat_lammps.dump`.

Derived quantities (vectors are forces on particle i, ``b = x_i - x_j`` the
branch vector, ``n = b / |b|``):

* ``normal_force`` = the ``force`` column (pair/local), else ``F_n . n`` of a
  normal force vector, else ``F . n`` of the total force vector (LIGGGHTS
  ``force``) projected on the branch vector, which comes from the ``p10..p12``
  columns (pair_style granular), the LIGGGHTS ``pos`` group, or the atom
  positions (minimum image across periodic boundaries);
* ``tangential_force`` = ``p4``, else ``|F_t|``, else ``|F - (F . n) n|``;
* contact point ``x_i - n (r_i - overlap / 2)`` and ``overlap = r_i + r_j - |b|``
  when radii are known;
* the extra contact variables ``force_x/y/z``: the total contact force on
  particle i (N), where it can be made (it makes force-balance checks possible);
* wall contacts: particle_i is the atom, particle_j the wall id
  (-1 bottom, -2 top/piston, -3 left, -4 right, -5 other); the wall normal is
  the unit vector from the contact point to the atom centre (LAMMPS), or the
  axis of the wall's summed force (LIGGGHTS, force only); the wall a fix
  stands for is given by ``walls=`` or found from that normal (pointing up:
  bottom; down: top; +x: left; -x: right; "up" is y in 2D, z in 3D);
* ``applied_load`` = the sum of the normal forces on the top wall (the piston)
  and ``piston_position`` the mean height of its contact points, in
  snapshots that have top-wall contacts.
"""

from __future__ import annotations

import math
import os
import re
import warnings
from collections.abc import Mapping

import numpy as np

from granstat.dataset import WALL_IDS, from_snapshots
from granstat.errors import GranstatWarning, InputError
from granstat.sources import ForceSource
from granstat_lammps import _kernels
from granstat_lammps import columns as _columns
from granstat_lammps.dump import TRUNCATED_CHOICES, Frame, expand_series, iter_frames

__all__ = ["LammpsSource", "UNIT_SYSTEMS"]

#: LAMMPS unit systems -> (metres per length unit, newtons per force unit, kg per mass unit, s per time unit).
UNIT_SYSTEMS: dict[str, tuple[float, float, float, float]] = {
    "si": (1.0, 1.0, 1.0, 1.0),
    "cgs": (1.0e-2, 1.0e-5, 1.0e-3, 1.0),
    "micro": (1.0e-6, 1.0e-9, 1.0e-15, 1.0e-6),
    "nano": (1.0e-9, 1.0e-12, 1.0e-21, 1.0e-9),
}
_WALL_NAMES = {**WALL_IDS, "piston": -2}
_SNIFF = re.compile(rb"^\s*ITEM:\s*(TIMESTEP|UNITS|TIME)\b")


def _parse_walls(value) -> dict[str, int]:
    """``walls`` option -> {fix id: wall id}."""
    if value is None:
        return {}
    if isinstance(value, str):
        pairs = [p for p in re.split(r"[\s,]+", value.strip()) if p]
        items = []
        for pair in pairs:
            key, sep, name = pair.partition("=")
            if not sep:
                raise InputError(f"walls: expected FIX=WALL pairs (e.g. 'wb=bottom wt=top'), got {pair!r}",
                                 parameter="walls")
            items.append((key, name))
    elif isinstance(value, Mapping):
        items = list(value.items())
    else:
        raise InputError("walls must be a mapping or a 'FIX=WALL ...' string", parameter="walls")
    out = {}
    for key, name in items:
        key = str(key)
        key = key[2:] if key.startswith("f_") else key
        if isinstance(name, (int, np.integer)) or (isinstance(name, str) and re.fullmatch(r"-?\d+", name)):
            wall = int(name)
        elif str(name).lower() in _WALL_NAMES:
            wall = _WALL_NAMES[str(name).lower()]
        else:
            raise InputError(f"walls: unknown wall {name!r}; use bottom, top, piston, left, right, other or -1..-5",
                             parameter="walls")
        if not -5 <= wall <= -1:
            raise InputError(f"walls: wall ids are -1..-5, got {wall}", parameter="walls")
        out[key] = wall
    return out


class LammpsSource(ForceSource):
    """Contact forces from LAMMPS / LIGGGHTS ``dump local`` files (see the module docstring).

    Options
    -------
    pair_local : str or list, optional
        The keyword list of LAMMPS ``compute pair/local`` as typed in the
        input script, e.g. ``"dist force fx fy fz p1 p2 p3 p4"``.
    property_local : str or list
        The keyword list of ``compute property/local`` (default
        ``"patom1 patom2"``), used when a compute of that many columns is in
        the header.
    pair_gran_local : str or list, optional
        The LIGGGHTS ``compute pair/gran/local`` groups (``"pos id force delta"``);
        their order does not matter (the compute writes a fixed order).
    columns : dict, optional
        Explicit map header name (or 1-based number) -> keyword or field; wins.
    preset : str, optional
        A named recipe (:data:`granstat_lammps.columns.PRESETS`) setting the above.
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
    """

    name = "lammps"
    description = "LAMMPS compute pair/local and LIGGGHTS compute pair/gran/local dump files"
    url = "https://docs.lammps.org/compute_pair_local.html"
    file_extensions = (".dump", ".lammpstrj", ".local", ".dump.gz", ".lammpstrj.gz", ".local.gz",
                       ".dump.zst", ".lammpstrj.zst", ".local.zst")

    def __init__(
        self,
        path=None,
        *,
        pair_local=None,
        property_local="patom1 patom2",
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
    ) -> None:
        if preset is not None:
            if preset not in _columns.PRESETS:
                raise InputError(f"unknown preset {preset!r}; known: {', '.join(_columns.PRESETS)}",
                                 parameter="preset")
            recipe = _columns.PRESETS[preset]
            pair_local = pair_local if pair_local is not None else recipe.get("pair_local")
            if "property_local" in recipe and property_local == "patom1 patom2":
                property_local = recipe["property_local"]
            pair_gran_local = pair_gran_local if pair_gran_local is not None else recipe.get("pair_gran_local")
            pair_style = pair_style if pair_style is not None else recipe.get("pair_style")
        if pair_style is None:
            pair_style = "granular"
        if pair_style not in _columns.PAIR_STYLE_EXTRAS:
            raise InputError(f"unknown pair_style {pair_style!r}; known: {', '.join(_columns.PAIR_STYLE_EXTRAS)}",
                             parameter="pair_style")
        self._pair_local = _columns.split_keywords(pair_local, "pair_local") if pair_local is not None else None
        self._property_local = (_columns.split_keywords(property_local, "property_local")
                                if property_local is not None else None)
        self._pair_gran_local = (_columns.split_keywords(pair_gran_local, "pair_gran_local")
                                 if pair_gran_local is not None else None)
        if self._pair_local:
            _columns.pair_local_fields(self._pair_local, pair_style)
        if self._property_local:
            _columns.property_local_fields(self._property_local)
        if self._pair_gran_local:
            bad = [w for w in self._pair_gran_local if w not in _columns.PAIR_GRAN_LOCAL_GROUPS]
            if bad:
                raise InputError(f"unknown compute pair/gran/local group(s) {', '.join(bad)}; known: "
                                 f"{', '.join(_columns.PAIR_GRAN_LOCAL_GROUPS)}", parameter="pair_gran_local")
        if self._pair_local and self._pair_gran_local:
            raise InputError("give pair_local (LAMMPS) or pair_gran_local (LIGGGHTS), not both",
                             parameter="pair_gran_local")
        if columns is not None and not isinstance(columns, Mapping):
            raise InputError("columns must be a mapping {header name or number: keyword or field}",
                             parameter="columns")
        self._walls = _parse_walls(walls)
        if units is not None and units not in UNIT_SYSTEMS:
            raise InputError(f"unknown units {units!r}; known: {', '.join(UNIT_SYSTEMS)}", parameter="units")
        if truncated not in TRUNCATED_CHOICES:
            raise InputError(f"truncated must be one of {', '.join(TRUNCATED_CHOICES)}, got {truncated!r}",
                             parameter="truncated")
        if tensile not in ("clip", "drop", "raise"):
            raise InputError(f"tensile must be 'clip', 'drop' or 'raise', got {tensile!r}", parameter="tensile")
        if chunks not in (None, "snapshot"):
            raise InputError(f"chunks must be None (read into memory) or 'snapshot' (lazy, one dask chunk per "
                             f"snapshot), got {chunks!r}", parameter="chunks")
        super().__init__(
            path,
            pair_local=pair_local,
            property_local=property_local,
            pair_gran_local=pair_gran_local,
            columns=dict(columns) if columns is not None else None,
            preset=preset,
            pair_style=pair_style,
            atoms=atoms,
            walls=walls,
            units=units,
            truncated=truncated,
            tensile=tensile,
            chunks=chunks,
        )
        expand_series(self.path)
        if atoms is not None:
            expand_series(os.fspath(atoms))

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
        first = files[0]
        try:
            from granstat_lammps.dump import open_binary

            with open_binary(first) as handle:
                head = handle.read(256)
        except Exception:
            return super().guess_can_open(text) or base.startswith("dump.")
        return bool(_SNIFF.match(head))

    # ------------------------------------------------------------------
    def _walk(self, state: dict):
        """Yield ``(frame, mapping, atoms, units)`` for each snapshot, the atom frame joined by timestep.

        One frame (and one atom frame) at a time: memory is bounded by a snapshot.
        """
        opts = self.options
        truncated = opts["truncated"]
        atoms_iter = None
        if opts["atoms"] is not None:
            atoms_iter = iter_frames(os.fspath(opts["atoms"]), truncated=truncated)
        pending_atoms: Frame | None = None
        mapping_cache: dict[tuple, dict[str, int]] = {}
        unit_name = opts["units"]
        for frame in iter_frames(self.path, truncated=truncated):
            key = tuple(frame.columns)
            if key not in mapping_cache:
                mapping_cache[key] = _columns.resolve_columns(
                    frame.columns,
                    pair_local=self._pair_local,
                    property_local=self._property_local,
                    pair_gran_local=self._pair_gran_local,
                    explicit=opts["columns"],
                    pair_style=opts["pair_style"],
                    file=frame.file,
                )
            mapping = mapping_cache[key]
            previous = state.get("previous_timestep")
            if previous is not None and frame.timestep <= previous:
                what = "the same frame twice?" if frame.timestep == previous else "timesteps go backwards:"
                raise InputError(f"timestep {frame.timestep} follows timestep {previous} ({what} frames must "
                                 f"come in increasing timesteps; a restart that resets the step counter belongs "
                                 f"in a file of its own)", file=frame.file, line=frame.line, timestep=frame.timestep)
            state["previous_timestep"] = frame.timestep
            if unit_name is not None and frame.units is not None and frame.units != unit_name \
                    and not state.get("units_warned"):
                state["units_warned"] = True
                warnings.warn(f"{frame.file}:{frame.line}: the file says ITEM: UNITS {frame.units} but units="
                              f"{unit_name!r} was given: the option wins (values read as {unit_name!r})",
                              GranstatWarning, stacklevel=4)
            units = unit_name or frame.units or "si"
            state["units_used"].add(units)
            if units not in UNIT_SYSTEMS:
                raise InputError(f"ITEM: UNITS {units!r} is not supported ({', '.join(UNIT_SYSTEMS)})",
                                 file=frame.file, line=frame.line, timestep=frame.timestep)
            atoms = None
            if atoms_iter is not None:
                while pending_atoms is None or pending_atoms.timestep < frame.timestep:
                    last = pending_atoms
                    pending_atoms = next(atoms_iter, None)
                    if last is not None and pending_atoms is not None and pending_atoms.timestep <= last.timestep:
                        raise InputError(f"timestep {pending_atoms.timestep} follows timestep {last.timestep} in the "
                                         f"atom file (frames must come in increasing timesteps)",
                                         file=pending_atoms.file, line=pending_atoms.line,
                                         timestep=pending_atoms.timestep, parameter="atoms")
                    if pending_atoms is None:
                        raise InputError(
                            f"the atom file {opts['atoms']} has no frame of timestep {frame.timestep}",
                            file=frame.file, line=frame.line, timestep=frame.timestep, parameter="atoms")
                if pending_atoms.timestep != frame.timestep:
                    raise InputError(
                        f"the atom file {opts['atoms']} has no frame of timestep {frame.timestep} "
                        f"(next one is {pending_atoms.timestep})",
                        file=frame.file, line=frame.line, timestep=frame.timestep, parameter="atoms")
                atoms = _AtomFrame(pending_atoms, UNIT_SYSTEMS[units])
            yield frame, mapping, atoms, UNIT_SYSTEMS[units]

    @staticmethod
    def _new_state() -> dict:
        return {"counters": {"tensile": 0, "zero": 0, "duplicates": 0}, "wall_info": {}, "units_used": set()}

    def _finish(self, snapshots: list, particles, state: dict, stacklevel: int = 4):
        """The dataset of the snapshots: provenance attributes, the tensile warning, from_snapshots."""
        opts = self.options
        if not snapshots:
            raise InputError("no frames in the file", file=self.path)
        if any("applied_load" in s for s in snapshots):
            for s in snapshots:
                s.setdefault("applied_load", 0.0)
        counters, wall_info = state["counters"], state["wall_info"]
        attrs = {
            "lammps_pair_style": opts["pair_style"],
            "lammps_tensile_contacts": counters["tensile"],
            "lammps_tensile_handling": opts["tensile"],
            "lammps_zero_force_rows_dropped": counters["zero"],
            "lammps_duplicate_pairs_dropped": counters["duplicates"],
            "lammps_units": ", ".join(sorted(state["units_used"])),
        }
        if wall_info:
            attrs["lammps_walls"] = {k: v["wall"] for k, v in wall_info.items()}
        if counters["tensile"]:
            warnings.warn(
                f"{self.path}: {counters['tensile']} contact(s) had a negative (tensile) normal force; "
                f"tensile={opts['tensile']!r} {'set them to 0' if opts['tensile'] == 'clip' else 'dropped them'}",
                GranstatWarning, stacklevel=stacklevel)
        # validated once, by ForceSource.read (which calls _read), not here and again there
        return from_snapshots(snapshots, particles=particles, source=self.name, source_options=opts, attrs=attrs,
                              check=False)

    def _read(self):
        if self.options["chunks"] is not None:
            from granstat_lammps.lazy import read_lazy

            return read_lazy(self)
        state = self._new_state()
        snapshots = []
        particle_frames = []
        for frame, mapping, atoms, units in self._walk(state):
            if atoms is not None:
                particle_frames.append(atoms)
            snapshots.append(self._snapshot(frame, mapping, atoms, units, state["counters"], state["wall_info"]))
        particles = _particles(particle_frames) if particle_frames else None
        return self._finish(snapshots, particles, state)

    # ------------------------------------------------------------------
    def _snapshot(self, frame: Frame, mapping: dict[str, int], atoms, units, counters, wall_info) -> dict:
        length, force_unit, _mass, time_unit = units
        data = frame.data
        where = {"file": frame.file, "line": frame.data_line, "timestep": frame.timestep}

        def col(name):
            return data[:, mapping[name]] if name in mapping else None

        def vec(prefix):
            names = [prefix + c for c in ("x", "y", "z")]
            if all(n in mapping for n in names):
                first = mapping[names[0]]
                if [mapping[n] for n in names] == [first, first + 1, first + 2]:
                    return data[:, first:first + 3]  # adjacent columns (the usual case): a view, no copy
                return np.stack([data[:, mapping[n]] for n in names], axis=1)
            return None

        def scaled(values, factor):
            return values if factor == 1.0 else values * factor

        n = data.shape[0]
        ids_i, ids_j = col("particle_i"), col("particle_j")
        if ids_i is None or ids_j is None:
            raise InputError(
                "no particle ids among the columns (property/local patom1 patom2, LIGGGHTS id, or columns=); "
                f"header: {' '.join(frame.columns)}", **where, parameter="property_local")
        ids_i = _ids(ids_i, "particle_i", frame, mapping)
        ids_j = _ids(ids_j, "particle_j", frame, mapping)
        itself = ids_i == ids_j
        if itself.any():
            k = int(np.flatnonzero(itself)[0])
            raise InputError(f"row {k + 1} is a contact of atom {int(ids_i[k])} with itself (are the id columns "
                             f"right?)", file=frame.file, line=frame.data_line + k, timestep=frame.timestep,
                             column=frame.columns[mapping["particle_j"]])

        # branch vector b = x_i - x_j (m)
        branch = vec("branch_")
        if branch is not None:
            branch = scaled(branch, length)
        else:
            pos_i, pos_j = vec_pair(data, mapping, "_i"), vec_pair(data, mapping, "_j")
            if pos_i is not None and pos_j is not None:
                branch = (pos_i - pos_j) * length
                if atoms is not None:
                    branch = atoms.minimum_image(branch)
            elif atoms is not None:
                branch = atoms.position(ids_i, frame) - atoms.position(ids_j, frame)
                branch = atoms.minimum_image(branch)
        lazy: dict = {}

        def branch_norm():  # |b| and the unit vector n = b / |b|, made only where needed
            if "unit" not in lazy:
                lazy["norm"] = lazy["unit"] = None
                if branch is not None:
                    norm = np.sqrt(np.einsum("ij,ij->i", branch, branch))
                    with np.errstate(invalid="ignore", divide="ignore"):
                        lazy["unit"] = branch / norm[:, None]
                    lazy["norm"] = norm
            return lazy["norm"], lazy["unit"]

        def distance():
            d = col("distance")
            return scaled(d, length) if d is not None else branch_norm()[0]

        fn_signed = col("normal_force")
        fn_vec = vec("normal_force_")
        f_total = vec("force_")
        ft_vec = vec("tangential_force_")
        ft_mag = col("tangential_force")
        if fn_signed is not None:
            normal = scaled(fn_signed, force_unit)
            if fn_vec is None and ft_vec is not None and branch is not None:
                fn_vec = normal[:, None] * branch_norm()[1] / force_unit
        elif fn_vec is not None:
            unit = branch_norm()[1]
            normal = (np.einsum("ij,ij->i", fn_vec, unit) if unit is not None
                      else np.linalg.norm(fn_vec, axis=1)) * force_unit
        elif f_total is not None:
            unit = branch_norm()[1]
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
            tangential = scaled(ft_mag, force_unit)
        elif ft_vec is not None:
            tangential = np.linalg.norm(ft_vec, axis=1) * force_unit
        else:
            tangential = None
        if f_total is None and fn_vec is None and branch is not None and ft_mag is not None and not ft_mag.any():
            fn_vec = normal[:, None] * branch_norm()[1] / force_unit
        if f_total is None and fn_vec is not None and ft_vec is not None:
            f_total = fn_vec + ft_vec
        elif f_total is None and fn_vec is not None and ft_mag is not None and not ft_mag.any():
            f_total = fn_vec

        # one pass (numba): non-finite forces, zero rows (neighbour pairs not in contact), tensile rows
        keep = np.empty(n, dtype=np.bool_)
        normal_out = np.empty(n, dtype=np.float64)
        mode = self.options["tensile"]
        first_bad, zeros, tensile, first_tensile = _kernels.classify_contacts(
            normal, tangential if tangential is not None else normal, tangential is not None,
            {"clip": 0, "drop": 1, "raise": 2}[mode], keep, normal_out)
        if first_bad >= 0:
            k = first_bad
            which, value = ("normal", normal[k]) if not np.isfinite(normal[k]) else ("tangential", tangential[k])
            raise InputError(f"non-finite {which} force ({value}) in row {k + 1}", file=frame.file,
                             line=frame.data_line + k, timestep=frame.timestep)
        counters["zero"] += zeros
        counters["tensile"] += tensile
        if tensile and mode == "raise":
            k = first_tensile
            raise InputError(f"negative (tensile) normal force {normal[k]:g} N in row {k + 1} "
                             "(tensile='clip' or 'drop' to accept)", file=frame.file,
                             line=frame.data_line + k, timestep=frame.timestep, parameter="tensile")
        normal = normal_out
        # duplicate pairs (a pair listed twice, either order)
        lo, hi = np.minimum(ids_i, ids_j), np.maximum(ids_i, ids_j)
        pair_key = lo * (int(hi.max(initial=0)) + 1) + hi
        ordered = np.sort(pair_key)
        if ordered.size > 1 and (ordered[1:] == ordered[:-1]).any():  # rare: find and drop the repeats
            _, first = np.unique(pair_key, return_index=True)
            unique = np.zeros(n, dtype=bool)
            unique[first] = True
            counters["duplicates"] += int((~unique & keep).sum())
            keep &= unique

        sel = slice(None) if keep.all() else keep  # no copies when every row is kept
        snap: dict = {
            "normal_force": normal[sel],
            "particle_i": ids_i[sel],
            "particle_j": ids_j[sel],
            "timestep": frame.timestep,
        }
        if tangential is not None:
            snap["tangential_force"] = tangential[sel]
        if frame.time is not None:
            snap["time"] = frame.time * time_unit
        overlap = col("overlap")
        if overlap is not None:
            overlap = overlap * length
        elif atoms is not None and distance() is not None:
            overlap = atoms.radius(ids_i, frame) + atoms.radius(ids_j, frame) - distance()
        extras = {}
        if f_total is not None:
            extras["force"] = scaled(f_total, force_unit)
        if overlap is not None:
            snap["overlap"] = overlap[sel]
        point_given = vec("contact_")
        if point_given is not None:  # LIGGGHTS contactPoint
            extras["contact"] = scaled(point_given, length)
        elif atoms is not None and branch is not None and overlap is not None:
            r_i = atoms.radius(ids_i, frame)
            point = atoms.position(ids_i, frame) - branch_norm()[1] * (r_i - overlap / 2)[:, None]
            extras["contact"] = point
        if atoms is not None:
            r_sum = atoms.radius(ids_i, frame) + atoms.radius(ids_j, frame)
            if overlap is not None:
                _check_overlaps(overlap[sel], r_sum[sel], frame, mapping, np.flatnonzero(keep)
                                if sel is not slice(None) else None)
                rel = overlap[sel] / r_sum[sel]
                if rel.size:
                    snap["mean_relative_overlap"] = float(np.mean(rel))
                    snap["max_relative_overlap"] = float(np.max(rel))
        # wall contacts from the atom file
        walls = atoms.wall_contacts(self._walls, wall_info, frame) if atoms is not None else None
        # the dataset's branch vector runs from i to j: -b
        pieces = {"force": extras.get("force"), "contact": extras.get("contact"),
                  "branch": -branch if branch is not None else None}
        if walls is not None and walls["normal_force"].size:
            w_keep = np.ones(walls["normal_force"].size, dtype=bool)
            w_tensile = walls["normal_force"] < 0
            if w_tensile.any():
                counters["tensile"] += int(w_tensile.sum())
                if self.options["tensile"] == "raise":
                    raise InputError("negative normal force on a wall contact", file=atoms.frame.file,
                                     line=atoms.frame.line, timestep=frame.timestep, parameter="tensile")
                if self.options["tensile"] == "drop":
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
        else:
            for key in ("force", "contact", "branch"):
                if pieces[key] is not None:
                    pieces[key] = pieces[key][sel]
        if pieces["force"] is not None:
            for axis, c in enumerate("xyz"):
                snap[f"force_{c}"] = (pieces["force"][:, axis],
                                      {"units": "N", "long_name": f"contact force on particle_i, {c} component"})
        if pieces["contact"] is not None:
            for axis, c in enumerate("xyz"):
                snap[f"contact_{c}"] = pieces["contact"][:, axis]
        if pieces["branch"] is not None:
            for axis, c in enumerate("xyz"):
                snap[f"branch_{c}"] = pieces["branch"][:, axis]
        if frame.box is not None:
            extent = np.diff(frame.box[:, :2], axis=1)[:, 0] * length
            if atoms is not None:
                two_d = atoms.vertical == 1  # every atom at the same z: dimension 2, in x-y
            else:
                two_d = branch is not None and branch.shape[0] > 0 and not branch[:, 2].any()
            if two_d:  # the box's area
                snap["box_volume"] = (float(extent[0] * extent[1]),
                                      {"units": "m^2", "long_name": "area of the simulation box (x-y)"})
            else:
                snap["box_volume"] = (float(np.prod(extent)), {"units": "m^3",
                                                               "long_name": "volume of the simulation box"})
        # keep no views of the frame: it would stay in memory until the dataset is built
        for key, value in snap.items():
            values, attrs = value if isinstance(value, tuple) else (value, None)
            if isinstance(values, np.ndarray) and np.may_share_memory(values, data):
                values = values.copy()
                snap[key] = values if attrs is None else (values, attrs)
        return snap


#: the share of contacts (with a force) whose particles do not overlap beyond which the columns are wrong
NEGATIVE_OVERLAP_SHARE = 0.5


def _check_overlaps(overlap, r_sum, frame: Frame, mapping, rows) -> None:
    """Refuse a frame where most contacts with a force have particles apart (swapped columns, wrong radii)."""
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


def vec_pair(data, mapping, suffix):
    names = [c + suffix for c in ("x", "y", "z")]
    if all(n in mapping for n in names):
        return np.stack([data[:, mapping[n]] for n in names], axis=1)
    return None


def _ids(values: np.ndarray, name: str, frame: Frame, mapping) -> np.ndarray:
    """Particle ids from a float column (LIGGGHTS writes them as decimals), one numba pass."""
    out = np.empty(values.size, dtype=np.int64)
    k = _kernels.whole_ids(values, out)
    if k >= 0:
        raise InputError(
            f"{name} is not a positive whole number: {values[k]!r} in row {k + 1} (LIGGGHTS: write ids "
            "with %.10g, its %d prints garbage)", file=frame.file, line=frame.data_line + k,
            column=frame.columns[mapping[name]], timestep=frame.timestep)
    return out


class _AtomFrame:
    """A ``dump custom`` frame, indexed by atom id, in SI units."""

    def __init__(self, frame: Frame, units):
        length, force_unit, mass_unit, _ = units
        self.frame = frame
        self.length, self.force_unit = length, force_unit
        cols = frame.columns
        where = {"file": frame.file, "line": frame.line, "timestep": frame.timestep}
        if "id" not in cols:
            raise InputError(f"the atom file needs an 'id' column; header: {' '.join(cols)}", **where,
                             parameter="atoms")
        ids = frame.column("id")
        self.ids = _ids(ids, "id", frame, {"id": cols.index("id")})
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
        # 2D if every atom has the same z and the box is thin in z
        if self.xyz is not None and self.xyz.shape[0] and np.ptp(self.xyz[:, 2]) == 0:
            self.vertical = 1
        else:
            self.vertical = 2

    def _rows(self, ids: np.ndarray, frame: Frame) -> np.ndarray:
        k = np.searchsorted(self.sorted_ids, ids)
        k = np.clip(k, 0, max(self.sorted_ids.size - 1, 0))
        missing = self.sorted_ids.size == 0 or np.any(self.sorted_ids[k] != ids)
        if missing:
            bad = ids[self.sorted_ids[k] != ids] if self.sorted_ids.size else ids
            raise InputError(f"contact names atom {int(bad[0])}, which is not in the atom file at this timestep",
                             file=frame.file, line=frame.line, timestep=frame.timestep, parameter="atoms")
        return self.order[k]

    def position(self, ids, frame):
        if self.xyz is None:
            raise InputError("the atom file has no x y z columns", file=self.frame.file, line=self.frame.line,
                             timestep=self.frame.timestep, parameter="atoms")
        return self.xyz[self._rows(ids, frame)]

    def radius(self, ids, frame):
        if self.radii is None:
            raise InputError("the atom file has no radius (or diameter) column", file=self.frame.file,
                             line=self.frame.line, timestep=self.frame.timestep, parameter="atoms")
        return self.radii[self._rows(ids, frame)]

    def minimum_image(self, branch):
        if self.box is None:
            return branch
        for axis, periodic in enumerate(self.periodic[:3]):
            if periodic:
                size = self.box[axis, 1] - self.box[axis, 0]
                branch[:, axis] -= size * np.rint(branch[:, axis] / size)
        return branch

    # walls -------------------------------------------------------------
    def wall_groups(self) -> dict[str, tuple[str, list[int]]]:
        """Wall fixes in the header: fix id -> (layout, column positions)."""
        groups: dict[str, list[tuple[int, int]]] = {}
        for position, name in enumerate(self.frame.columns):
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

    def wall_contacts(self, walls_option: dict[str, int], wall_info: dict, frame: Frame):
        groups = self.wall_groups()
        unknown = sorted(set(walls_option) - set(groups))
        if unknown:
            raise InputError(
                f"walls names fix(es) {', '.join(unknown)} that are not in the atom file as wall contacts "
                f"(LAMMPS fix wall/gran ... contacts: f_ID[1..8]; LIGGGHTS store_force: f_force_ID[1..3]); "
                f"found: {', '.join(groups) or 'none'}", file=self.frame.file, line=self.frame.line,
                timestep=self.frame.timestep, parameter="walls")
        if not groups:
            return None
        data = self.frame.data
        parts = {k: [] for k in ("normal_force", "tangential_force", "particle_i", "particle_j", "force",
                                  "contact", "overlap", "branch")}
        for fix, (layout, positions) in groups.items():
            block = data[:, positions]
            if layout == "lammps-contacts":
                in_contact = block[:, 0] != 0
                force = block[in_contact, 1:4] * self.force_unit
                point = block[in_contact, 4:7] * self.length
                centre = self.xyz[in_contact]
                towards = centre - point
                dist = np.linalg.norm(towards, axis=1)
                with np.errstate(invalid="ignore", divide="ignore"):
                    normal = towards / dist[:, None]
                radius = block[in_contact, 7] * self.length
                overlap = radius - dist
            else:
                force_all = block * self.force_unit
                in_contact = np.any(force_all != 0, axis=1)
                force = force_all[in_contact]
                # the wall's axis: the one the forces push along most; each contact's own sign says which
                # side (one fix for both side walls, as xplane 0.0 0.305 writes them, has two)
                axis = int(np.argmax(np.abs(force).sum(axis=0))) if force.size else self.vertical
                normal = np.zeros(force.shape)
                normal[:, axis] = np.where(force[:, axis] >= 0, 1.0, -1.0)
                radius = self.radii[in_contact] if self.radii is not None else np.zeros(force.shape[0])
                centre = self.xyz[in_contact]
                point = centre - normal * radius[:, None]
                overlap = np.full(force.shape[0], np.nan)
            if fix in walls_option:
                wall = np.full(force.shape[0], walls_option[fix], dtype=np.int64)
            elif force.shape[0]:
                wall = _walls_from_normals(normal, self.vertical)  # each contact by its own normal
            else:
                continue
            seen = set(wall_info.get(fix, {}).get("walls", ())) | {int(w) for w in np.unique(wall)}
            wall_info[fix] = {"wall": min(seen) if len(seen) == 1 else sorted(seen), "walls": sorted(seen),
                              "layout": layout}
            fn = np.einsum("ij,ij->i", force, normal)
            ft = np.linalg.norm(force - fn[:, None] * normal, axis=1)
            parts["normal_force"].append(fn)
            parts["tangential_force"].append(ft)
            parts["particle_i"].append(self.ids[in_contact])
            parts["particle_j"].append(wall)
            parts["force"].append(force)
            parts["contact"].append(point)
            parts["overlap"].append(overlap)
            parts["branch"].append(point - centre)  # centre to the contact point
        if not parts["normal_force"]:
            return {"normal_force": np.zeros(0)}
        return {k: np.concatenate(v) for k, v in parts.items()}


def _walls_from_normals(normals: np.ndarray, vertical: int) -> np.ndarray:
    """Wall id of each contact from its unit normal (wall into the pack): bottom/top, left/right, other."""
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


def _wall_from_normal(normal: np.ndarray, vertical: int) -> int:
    """Wall id from the mean unit normal pointing from the wall into the pack."""
    axis = int(np.argmax(np.abs(normal)))
    if not math.isfinite(float(normal[axis])) or abs(normal[axis]) < 0.9:
        return WALL_IDS["other"]
    up = normal[axis] > 0
    if axis == vertical:
        return WALL_IDS["bottom"] if up else WALL_IDS["top"]
    if axis == 0:
        return WALL_IDS["left"] if up else WALL_IDS["right"]
    return WALL_IDS["other"]


def _particles(frames: list[_AtomFrame]) -> dict:
    first = frames[0]
    ids = first.sorted_ids
    for f in frames[1:]:
        if not np.array_equal(f.sorted_ids, ids):
            raise InputError("the atom file holds different atoms at different timesteps; granstat needs the "
                             "same particles in every snapshot", file=f.frame.file, line=f.frame.line,
                             timestep=f.frame.timestep, parameter="atoms")
    out: dict = {"particle_id": ids}
    if first.radii is not None:
        out["radius"] = first.radii[first.order]
    if first.masses is not None:
        out["mass"] = first.masses[first.order]
    if first.xyz is not None:
        xyz = np.stack([f.xyz[f.order] for f in frames])
        out["x"], out["y"], out["z"] = xyz[..., 0], xyz[..., 1], xyz[..., 2]
    return out
