"""Start a DEM run from a given state: a LAMMPS data file or a granstat dataset.

:func:`read_initial` returns the positions, radii, masses (and velocities)
of the spheres and the box width, from

* a LAMMPS data file (``read_data`` format) with ``atom_style sphere``
  (``Atoms # sphere`` lines ``id type diameter density x y z [nx ny nz]``;
  the density is the sphere's, kg/m^3, ``m = rho pi d^3 / 6``), an optional
  ``Velocities`` section (``id vx vy vz wx wy wz``; velocities are zero
  otherwise); LAMMPS's 2D x-y plane is granstat's x-z plane (``z = y``,
  ``omega = w_z``).  The side walls are at ``xlo`` and ``xhi`` and the
  bottom wall at ``ylo`` (granstat puts them at x = 0, x = width, z = 0:
  positions are shifted by ``(xlo, ylo)``); the box may be any width.
* a granstat contact dataset (netCDF, as written by ``granstat simulate`` or
  :func:`granstat.dataset.save`) with the particle variables ``radius``,
  ``x``, ``z`` (and ``mass``, else from the material's density) and the
  attribute ``box_width``: the last snapshot's positions, velocities zero.

Refused with :class:`granstat.InputError` naming the file (and line): an
atom style other than ``sphere``, a malformed or missing section or header,
box bounds that are not finite or not lo < hi, an atom whose centre lies
outside them (LAMMPS's own rule; also where the walls leave the top open),
coordinates and diameters from :data:`LENGTH_LIMIT`,
spheres that cross a wall by more than ``tolerance`` of their diameter,
pairs of spheres overlapping by more than ``tolerance`` of ``r_i + r_j``,
and a 3D data file (``z`` not 0 for every atom).
"""

from __future__ import annotations

import gzip
import math
import os
import re
from dataclasses import dataclass

import numpy as np

from granstat.dataset import load_dataset
from granstat.errors import InputError
from granstat.sources.ids import integer_ids
from granstat_dem.materials import WALL_STEEL
from granstat_dem.pack import Pack

__all__ = ["InitialState", "read_initial", "pack_from_state", "read_lammps_data", "parse_lammps_data", "check_inside",
           "read_dataset_state", "OVERLAP_TOLERANCE", "LENGTH_LIMIT"]

#: default bound on overlaps (relative to r_i + r_j for pairs, to the diameter for walls)
OVERLAP_TOLERANCE = 1e-3

_HEADER = re.compile(r"^\s*([-+0-9.eE]+)\s+([-+0-9.eE]+)\s+(xlo xhi|ylo yhi|zlo zhi)\s*$")
_COUNT = re.compile(r"^\s*(\d+)\s+(atoms|atom types)\s*$")
_SECTIONS = ("Atoms", "Velocities", "Masses", "Bonds", "Angles", "Dihedrals", "Impropers", "Ellipsoids",
             "Lines", "Triangles", "Bodies", "Pair Coeffs", "PairIJ Coeffs", "Bond Coeffs", "Angle Coeffs")


@dataclass
class InitialState:
    """Spheres read from a file: (x, z) positions (m), radii (m), masses (kg), the box.

    ``velocity`` (N, 2) m/s and ``omega`` (N,) rad/s are None when the file
    has none; ``ids`` are the file's ids (rows sorted by id); ``source`` the file.
    """
    position: np.ndarray
    radius: np.ndarray
    mass: np.ndarray
    width: float
    velocity: np.ndarray | None
    omega: np.ndarray | None
    ids: np.ndarray
    source: str


def _error(message, path, line=None):
    return InputError(message, file=str(path), line=line, parameter="initial")


def read_initial(path, *, density=None, tolerance: float = OVERLAP_TOLERANCE) -> InitialState:
    """Read a LAMMPS data file or a granstat dataset (netCDF, by its magic bytes or suffix)."""
    path = os.fspath(path)
    if not os.path.isfile(path):
        raise _error(f"no such file: {path!r} (initial is a LAMMPS data file, a granstat dataset, "
                     f"'lattice' or 'poured')", path)
    with open(path, "rb") as f:
        magic = f.read(4)
    if magic[:3] == b"CDF" or magic == b"\x89HDF" or path.endswith((".nc", ".nc4")):
        return read_dataset_state(path, density=density, tolerance=tolerance)
    return read_lammps_data(path, tolerance=tolerance)


def _open_text(path):
    """The text of ``path``, gzip-compressed or not, as UTF-8 with undecodable bytes (Latin-1 comments)
    replaced: a byte that is not a number's is then refused with its line, never a UnicodeDecodeError."""
    with open(path, "rb") as f:
        magic = f.read(2)
    if magic == b"\x1f\x8b":
        return gzip.open(path, "rt", encoding="utf-8", errors="replace")
    return open(path, encoding="utf-8", errors="replace")


def read_lammps_data(path, *, tolerance: float = OVERLAP_TOLERANCE) -> InitialState:
    """Read an ``atom_style sphere`` LAMMPS data file (module docstring)."""
    path = os.fspath(path)
    box, table, lines, ids, velocities = parse_lammps_data(path)
    flat = np.flatnonzero(table[:, 6] != 0.0)
    if flat.size:
        raise _error(f"atom {ids[flat[0]]} has z = {table[flat[0], 6]:g}: initial reads 2D packs (z = 0)",
                     path, int(lines[flat[0]]))
    check_inside(box, table, lines, path, axes=("x", "y"))
    (xlo, xhi), (ylo, _) = box["xlo xhi"], box["ylo yhi"]
    diameter, density = table[:, 2], table[:, 3]
    radius = 0.5 * diameter
    position = np.column_stack([table[:, 4] - xlo, table[:, 5] - ylo])
    velocity = omega = None
    if velocities:
        velocity = np.zeros((ids.size, 2))
        omega = np.zeros(ids.size)
        for row, values in velocities.items():
            velocity[row] = values[0], values[1]
            omega[row] = values[5]
    mass = density * math.pi / 6.0 * diameter**3
    _check_geometry(position, radius, xhi - xlo, path, lines, tolerance)
    return InitialState(position=position, radius=radius, mass=mass, width=float(xhi - xlo),
                        velocity=velocity, omega=omega, ids=ids, source=path)


def parse_lammps_data(path):
    """The sections of an ``atom_style sphere`` data file: ``(box, table, lines, ids, velocities)``.

    ``box`` maps ``"xlo xhi"`` (and ``"ylo yhi"``, ``"zlo zhi"`` where given)
    to bounds; ``table`` (N, 7) the Atoms rows ``id type diameter density x y z``
    sorted by id, ``lines`` their line numbers, ``ids`` the ids; ``velocities``
    maps a row of ``table`` to its ``vx vy vz wx wy wz``.  Refuses (InputError
    naming the file and line) what :func:`read_lammps_data` refuses, but a 3D pack.
    """
    box, natoms = {}, None
    atoms, atom_lines, velocities = [], [], {}
    section, style = None, None
    with _open_text(path) as f:
        first = True
        for lineno, raw in enumerate(f, start=1):
            if first:  # the title line
                first = False
                continue
            text, _, comment = raw.partition("#")
            text = text.strip()
            if not text:
                continue
            name = next((s for s in _SECTIONS if text == s), None)
            if name is not None:
                section = name
                if name == "Atoms":
                    style = comment.strip().split()[0] if comment.strip() else None
                    if style not in (None, "sphere"):
                        raise _error(f"atom style {style!r} is not supported: initial reads atom_style sphere "
                                     f"(id type diameter density x y z)", path, lineno)
                continue
            if section is None:
                m = _HEADER.match(text)
                if m:
                    box[m.group(3)] = (float(m.group(1)), float(m.group(2)))
                    continue
                m = _COUNT.match(text)
                if m:
                    if m.group(2) == "atoms":
                        natoms = int(m.group(1))
                    continue
                if re.match(r"^\s*[-+0-9.eE]+(\s+[-+0-9.eE]+)*\s+[a-z ]+$", text):
                    continue  # other header keywords (bonds, xy xz yz, ...)
                raise _error(f"cannot read header line {text!r}", path, lineno)
            fields = text.split()
            if section == "Atoms":
                if len(fields) not in (7, 10):
                    raise _error(f"an atom_style sphere line has 7 (or 10 with image flags) columns "
                                 f"'id type diameter density x y z', got {len(fields)}: unknown atom style",
                                 path, lineno)
                try:
                    atoms.append([float(v) for v in fields[:7]])
                except ValueError:
                    raise _error(f"not a number in atom line {text!r}", path, lineno) from None
                atom_lines.append(lineno)
            elif section == "Velocities":
                if len(fields) != 7:
                    raise _error(f"a sphere Velocities line has 7 columns 'id vx vy vz wx wy wz', got "
                                 f"{len(fields)}", path, lineno)
                try:
                    atom, values = int(fields[0]), [float(v) for v in fields[1:]]
                except ValueError:
                    raise _error(f"not a number in velocity line {text!r}", path, lineno) from None
                if not all(math.isfinite(v) for v in values):
                    raise _error(f"a velocity that is not finite in line {text!r}", path, lineno)
                if atom in velocities:
                    raise _error(f"a second velocity of atom {atom} (the first in line {velocities[atom][1]})",
                                 path, lineno)
                velocities[atom] = (values, lineno)
    for key in ("xlo xhi", "ylo yhi"):
        if key not in box:
            raise _error(f"the header has no '{key}' line (the walls come from the box)", path)
    if not atoms:
        raise _error("no Atoms section", path)
    if natoms is not None and natoms != len(atoms):
        raise _error(f"the header says {natoms} atoms, the Atoms section has {len(atoms)}", path)
    table = np.asarray(atoms)
    lines = np.asarray(atom_lines)
    order = np.argsort(table[:, 0], kind="stable")
    table, lines = table[order], lines[order]
    try:
        ids = integer_ids(table[:, 0], "atom-ID", file=path, lines=lines, what="an atom id")
    except InputError as error:  # the initial file's error, as every other of this reader
        raise _error(error.message, path, error.line) from None
    dup = np.flatnonzero(np.diff(ids) == 0)
    if dup.size:
        raise _error(f"atom id {ids[dup[0]]} appears twice", path, int(lines[dup[0] + 1]))
    diameter, density = table[:, 2], table[:, 3]
    bad = np.flatnonzero(~((diameter > 0) & (density > 0) & np.isfinite(table).all(axis=1)))
    if bad.size:
        raise _error("diameter and density must be positive finite numbers", path, int(lines[bad[0]]))
    _check_box(box, table, lines, path)
    rows = {}
    if velocities:
        missing = [int(a) for a in ids if int(a) not in velocities]
        if missing:  # a section cut short: the missing velocities would silently be zero
            last = max(line for _, line in velocities.values())
            raise _error(f"the Velocities section gives {len(velocities)} of {ids.size} atoms: atom {missing[0]}"
                         f"{f' and {len(missing) - 1} more' if len(missing) > 1 else ''} have none (a file cut "
                         f"short?); give every atom a velocity, or leave the section out", path, last)
        index = {int(a): k for k, a in enumerate(ids)}
        for atom, (values, lineno) in velocities.items():
            if atom not in index:
                raise _error(f"velocity of atom {atom}, which is not in the Atoms section", path, lineno)
            rows[index[atom]] = values
    return box, table, lines, ids, rows


#: Lengths (m) from which a data file is refused: the neighbour search squares distances, which overflow beyond
#: about 1e154 m, and no pack is a tenth of that.
LENGTH_LIMIT = 1e100


def _check_box(box: dict, table: np.ndarray, lines: np.ndarray, path) -> None:
    """The box's bounds are finite with lo < hi, and no coordinate or diameter reaches :data:`LENGTH_LIMIT`."""
    for key in ("xlo xhi", "ylo yhi", "zlo zhi"):
        if key in box:
            lo, hi = box[key]
            if not (math.isfinite(lo) and math.isfinite(hi) and lo < hi and max(abs(lo), abs(hi)) < LENGTH_LIMIT):
                raise _error(f"the box's '{key}' must be finite bounds lo < hi within {LENGTH_LIMIT:g} m, got "
                             f"{lo:g} {hi:g}", path)
    big = np.flatnonzero((np.abs(table[:, 4:7]) >= LENGTH_LIMIT).any(axis=1) | (table[:, 2] >= LENGTH_LIMIT))
    if big.size:
        raise _error(f"atom {table[big[0], 0]:.0f}: a length of {np.abs(table[big[0], 2:7]).max():g} m (lengths from "
                     f"{LENGTH_LIMIT:g} m are refused)", path, int(lines[big[0]]))


def check_inside(box: dict, table: np.ndarray, lines: np.ndarray, path, axes=("x", "y", "z")) -> None:
    """Every atom's centre inside the box along ``axes`` (those with walls; along a periodic axis LAMMPS maps an
    atom outside back in): LAMMPS's own rule for a data file, which keeps a stray coordinate from being read as a
    sphere far above an open top."""
    for column, key in ((4, "xlo xhi"), (5, "ylo yhi"), (6, "zlo zhi")):
        if key not in box or key[0] not in axes:
            continue
        lo, hi = box[key]
        outside = np.flatnonzero((table[:, column] < lo) | (table[:, column] > hi))
        if outside.size:
            k = int(outside[0])
            raise _error(f"atom {table[k, 0]:.0f} is outside the box: {key[0]} = {table[k, column]:.6g} m, the box "
                         f"{lo:.6g} to {hi:.6g} m (LAMMPS keeps every atom inside it)", path, int(lines[k]))


def read_dataset_state(path, *, density=None, tolerance: float = OVERLAP_TOLERANCE) -> InitialState:
    """The last snapshot's spheres of a granstat dataset (module docstring)."""
    path = os.fspath(path)
    ds = load_dataset(path)
    try:
        missing = [v for v in ("radius", "x", "z") if v not in ds.variables]
        if missing:
            raise _error(f"the dataset has no particle variable(s) {', '.join(missing)} (initial needs "
                         f"positions x, z and radius)", path)
        width = ds.attrs.get("box_width")
        if width is None:
            raise _error("the dataset has no 'box_width' attribute (the side walls)", path)

        def last(name):
            values = np.asarray(ds[name].values, dtype=float)
            return values[-1] if values.ndim == 2 else values

        radius, x, z = last("radius"), last("x"), last("z")
        if "mass" in ds.variables:
            mass = last("mass")
        elif density is not None:
            mass = density * 4.0 / 3.0 * np.pi * radius**3
        else:
            raise _error("the dataset has no 'mass' variable", path)
        ids = (np.asarray(ds["particle_id"].values, dtype=np.int64) if "particle_id" in ds.variables
               else np.arange(1, radius.size + 1))
    finally:
        ds.close()
    position = np.column_stack([x, z])
    _check_geometry(position, radius, float(width), path, None, tolerance)
    return InitialState(position=position, radius=radius, mass=mass, width=float(width), velocity=None,
                        omega=None, ids=ids, source=path)


def _check_geometry(position, radius, width, path, lines, tolerance):
    """Spheres inside the box (walls at x = 0, width and z = 0) and no overlap beyond ``tolerance``."""
    from scipy.spatial import cKDTree

    def where(k):
        return None if lines is None else int(lines[k])

    if not width > 0:
        raise _error(f"the box width must be > 0, got {width:g} m", path)
    x, z = position[:, 0], position[:, 1]
    slack = tolerance * 2.0 * radius
    out = np.flatnonzero((x - radius < -slack) | (x + radius > width + slack) | (z - radius < -slack))
    if out.size:
        k = out[0]
        raise _error(f"sphere {k + 1} (x = {x[k]:.6g} m, z = {z[k]:.6g} m, r = {radius[k]:.6g} m) is outside "
                     f"the box (walls at x = 0 and {width:.6g} m, z = 0, after the shift to xlo, ylo)",
                     path, where(k))
    tree = cKDTree(position)
    pairs = tree.query_pairs(2.0 * float(radius.max()), output_type="ndarray")
    if pairs.size:
        i, j = pairs[:, 0], pairs[:, 1]
        rsum = radius[i] + radius[j]
        rel = (rsum - np.hypot(*(position[i] - position[j]).T)) / rsum
        bad = np.flatnonzero(rel > tolerance)
        if bad.size:
            k = bad[np.argmin(np.maximum(i[bad], j[bad]))]  # the pair completed first in the file
            a, b = sorted((int(i[k]), int(j[k])))
            raise _error(f"spheres {a + 1} and {b + 1} overlap by {rel[k]:.3g} of r_i + r_j (tolerance "
                         f"{tolerance:g})", path, where(b))


def pack_from_state(state: InitialState, material, *, wall_material=None, piston="plate", piston_mass=None):
    """A :class:`granstat_dem.pack.Pack` of the state's spheres, box and velocities.

    ``material`` gives the contact law (the file's masses are kept);
    the default piston mass is one layer of spheres, ``floor(width / d)``
    times the mean mass (``d`` the mean diameter).
    """
    if piston_mass is None:
        layer = int(math.floor(state.width / (2.0 * float(np.mean(state.radius))) * (1.0 + 1e-9)))
        piston_mass = max(layer, 1) * float(np.mean(state.mass))
    return Pack(position=np.ascontiguousarray(state.position), radius=np.ascontiguousarray(state.radius),
                mass=np.ascontiguousarray(state.mass), width=state.width, material=material,
                wall_material=wall_material or WALL_STEEL, piston_mass=float(piston_mass),
                velocity=state.velocity, piston=piston, omega=state.omega)

