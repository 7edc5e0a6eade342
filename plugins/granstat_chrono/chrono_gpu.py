"""The ``chrono`` source: Chrono::GPU contact-info CSVs (``ChSystemGpu::WriteContactInfoFile``).

The header is comma **and space** separated: ``bi, bj, n_mag`` then
``, fx, fy, fz`` (when the friction mode is not frictionless, which
``WriteContactInfoFile`` requires) and ``, mx, my, mz`` (with rolling
resistance).  One row per sphere-sphere pair with ``bi < bj``; no wall,
boundary or mesh contact is written.  ``n_mag`` is the magnitude of the
normal force, ``fx, fy, fz`` the sliding friction force **on bi** and ``mx,
my, mz`` the rolling-friction torque, in the user's units (the demos: CGS,
forces in dyn).  The direction of the normal force is not written: it is the
line of centres, the force on bi along ``p_bi - p_bj`` (Chrono's own unit test
asserts it), so positions (``particles=``, the ``WriteParticleFile`` CSV
``x,y,z,...`` of the same frame) give the force vectors, branch vectors and
overlaps; Chrono::GPU's spheres share one radius (``radius=``, file units).

In the dataset ``particle_i`` is bi + 1, ``particle_j`` bj + 1 (granstat's ids are positive); the normal force is
``n_mag``, the tangential force ``|(fx, fy, fz)|``, the force on bi
``n_mag (p_bi - p_bj)/|p_bi - p_bj| + (fx, fy, fz)``, the branch vector
``p_bj - p_bi`` and the overlap ``2 r - |p_bj - p_bi|``.
"""

from __future__ import annotations

import numpy as np

from granstat.errors import InputError
from granstat.sources import ForceSource
from granstat.sources.contacts import apply_tensile, check_tensile, lengths, refuse_repeated_pair
from granstat.sources.boxes import BOX_ATTRIBUTE, NO_BOX, OPTION_BOX, box_option
from granstat.sources.series import existing_files, file_token, pair_by_step, series_dataset
from granstat.sources.tables import RowLines, read_table
from granstat_chrono.deme import particles_of
from granstat_chrono.files import (ID_OFFSET, UNITS, body_ids, check_units, expand, first_line_starts, header_of,
                                   read_spheres, step_of)

__all__ = ["ChronoSource", "HEADERS", "chrono_snapshot"]

#: The headers WriteContactInfoFile writes (friction; friction and rolling resistance).
HEADERS = (("bi", "bj", "n_mag", "fx", "fy", "fz"), ("bi", "bj", "n_mag", "fx", "fy", "fz", "mx", "my", "mz"))


def chrono_snapshot(path: str, particles: dict | None, *, units: str, tensile: str) -> dict:
    """One snapshot of a Chrono::GPU contact file (see the module docstring), in SI units."""
    length, force_unit = UNITS[units]
    names = tuple(header_of(path))
    if names not in HEADERS and names != ("bi", "bj", "n_mag"):
        raise InputError(f"not a Chrono::GPU contact file: the header is {', '.join(names)}, expected "
                         f"'bi, bj, n_mag, fx, fy, fz[, mx, my, mz]'", file=path, line=1)
    table = read_table(path, names, delimiter=",", skip_lines=1, skip_columns=("mx", "my", "mz"))  # torques: unused
    bi = body_ids(path, table["bi"], "bi")
    bj = body_ids(path, table["bj"], "bj")
    lines = RowLines(path, bi.size, skip_lines=1)
    same = bi == bj
    if same.any():
        k = int(np.flatnonzero(same)[0])
        raise InputError(f"sphere {int(bi[k])} in contact with itself", file=path, line=int(lines[k]), column="bj")
    refuse_repeated_pair(bi, bj, file=path, lines=lines)
    magnitude = table["n_mag"] * force_unit
    keep, normal, _ = apply_tensile(magnitude, tensile, file=path, lines=lines)
    if keep.all():
        keep = slice(None)  # every row: views, not copies
    snap = {"normal_force": normal, "particle_i": bi[keep] + ID_OFFSET, "particle_j": bj[keep] + ID_OFFSET}
    friction = (np.column_stack([table["fx"], table["fy"], table["fz"]]) * force_unit if "fx" in table else None)
    if friction is not None:
        snap["tangential_force"] = lengths(friction)[keep]
    if particles is not None:
        n_spheres = particles["radius"].size
        for ids, name in ((bi, "bi"), (bj, "bj")):
            if (ids >= n_spheres).any():
                k = int(np.flatnonzero(ids >= n_spheres)[0])
                raise InputError(f"sphere {int(ids[k])} is not in the particle file ({n_spheres} spheres)",
                                 file=path, line=int(lines[k]), column=name)
        xyz = np.column_stack([particles["x"], particles["y"], particles["z"]])
        branch = xyz.take(bj, axis=0) - xyz.take(bi, axis=0)  # take: fancy indexing's rows, faster
        distance = lengths(branch)
        snap.update(branch_x=branch[keep, 0], branch_y=branch[keep, 1], branch_z=branch[keep, 2],
                    overlap=(particles["radius"][bi] + particles["radius"][bj] - distance)[keep])
        if friction is not None:
            unit = -branch / distance[:, None]  # from bj to bi: the normal force on bi
            force = friction + np.where(magnitude < 0, 0.0, magnitude)[:, None] * unit if tensile == "clip" else \
                friction + magnitude[:, None] * unit
            snap.update(force_x=force[keep, 0], force_y=force[keep, 1], force_z=force[keep, 2])
    step = step_of(path)
    if step is not None:
        snap["timestep"] = step
    return snap


class ChronoSource(ForceSource):
    """Chrono::GPU contact-info CSVs (see the module docstring).

    Options
    -------
    units : {"cgs", "si"}
        The units of the files: required (Chrono::GPU's demos work in CGS).
    particles : str, optional
        The ``WriteParticleFile`` CSV of the same frame (``x,y,z,...``), or a
        ``*`` pattern with one per contact file.
    radius : float, optional
        The spheres' radius (file units), needed with ``particles``.
    tensile : {"clip", "drop", "raise"}
        Negative ``n_mag`` values (never written by Chrono::GPU; refused or clipped).
    chunks : {None, "snapshot"}
        A lazy dataset, one dask chunk per file of a series.
    box : list of float or str, optional
        The simulation domain, ``xmin xmax ymin ymax zmin zmax`` in the files'
        units (``nan`` where unknown): the files do not carry it.  Default: no box.
    periodic : str
        The periodic axes of ``box`` (``"xy"``); default none.
    """

    name = "chrono"
    description = "Chrono::GPU contact-info CSV files (WriteContactInfoFile) with their particle files"
    url = "https://api.projectchrono.org/group__gpu__physics.html"
    file_extensions = (".csv",)
    file_options = ("particles",)
    list_options = ("box",)
    option_help = {"box": "the domain xmin xmax ymin ymax zmin zmax (files' units): not in the files",
                   "units": "units of the files: cgs (the demos) or si; required",
                   "particles": "the WriteParticleFile CSV of the same frame (positions)",
                   "radius": "the spheres' common radius, in the files' units"}

    def __init__(self, path=None, *, units: str | None = None, particles: str | None = None,
                 radius: float | None = None, tensile: str = "clip", chunks: str | None = None,
                 box: list[float] | None = None, periodic: str = "") -> None:
        check_units(units, required=True)
        self._box = box_option(box, periodic, length=UNITS[units][0])
        if radius is not None and not _positive_number(radius):
            raise InputError(f"radius must be a positive length, got {radius!r}", parameter="radius")
        if particles is not None and radius is None:
            raise InputError("Chrono::GPU's particle file has no radii: pass radius= (file units) with particles=",
                             parameter="radius")
        if chunks not in (None, "snapshot"):
            raise InputError(f"chunks must be None or 'snapshot', got {chunks!r}", parameter="chunks")
        super().__init__(path, units=units, particles=particles, radius=radius, tensile=check_tensile(tensile),
                         chunks=chunks, box=box, periodic=periodic)
        files = expand(self.path)
        if particles is None:
            self._frames = [(f, None) for f in files]
        else:
            self._frames = pair_by_step(files, existing_files(particles, "particles"), parameter="particles")

    @classmethod
    def guess_can_open(cls, path) -> bool:
        return first_line_starts(path, "bi, bj, n_mag")

    def _particles(self, path):
        if path is None:
            return None
        cache = self.__dict__.setdefault("_particle_cache", {})  # particles_of and the snapshots read each file
        if path not in cache:
            cache[path] = read_spheres(path, length=UNITS[self.options["units"]][0], radius=self.options["radius"])
        return cache[path]

    def _read_one(self, frame):
        path, particles = frame
        snap = chrono_snapshot(path, self._particles(particles), units=self.options["units"],
                               tensile=self.options["tensile"])
        return {**snap, **self._box} if self._box else snap

    def _read(self):
        self.__dict__.pop("_particle_cache", None)
        return series_dataset(self._frames, self._read_one, source=self.name, source_options=self.options,
                              particles=particles_of(self._frames, self._particles),
                              attrs={"chrono_force_convention": "n_mag along p_bi - p_bj and (fx, fy, fz) on bi",
                                     "particle_id_offset": ID_OFFSET,
                                     BOX_ATTRIBUTE: OPTION_BOX if self._box else NO_BOX},
                              lazy=self.options["chunks"] == "snapshot",
                              token=file_token([f for pair in self._frames for f in pair if f]))


def _positive_number(value) -> bool:
    """Whether ``value`` is a finite number > 0 (not a bool, a word or a list)."""
    if isinstance(value, bool):
        return False
    try:
        number = float(value)
    except (TypeError, ValueError):
        return False
    return bool(np.isfinite(number) and number > 0)
