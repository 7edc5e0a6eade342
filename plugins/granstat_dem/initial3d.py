"""Start a 3D DEM run from a LAMMPS data file (``atom_style sphere``), as the LAMMPS scene's ``gen_pack3d.py`` writes it.

``Atoms # sphere`` lines ``id type diameter density x y z`` (density in
kg/m^3: each sphere's mass is ``rho pi d^3 / 6``, the file's density winning
over the ``density`` option), an optional ``Velocities`` section (``id vx vy
vz wx wy wz``).  The side walls are at ``xlo``, ``xhi``, ``ylo``, ``yhi`` and
the bottom at ``zlo`` (0 when the header has no ``zlo zhi`` line); granstat
puts them at x = 0, L_x, y = 0, L_y and z = 0, shifting the positions.
Refused with :class:`granstat.InputError` naming the file and line: what the
2D reader refuses (:func:`granstat_dem.initial.parse_lammps_data`), a sphere
crossing a wall or the bottom by more than ``tolerance`` of its diameter
(along a periodic axis the centres are wrapped into the box instead), and
pairs overlapping by more than ``tolerance`` of ``r_i + r_j``.
"""

from __future__ import annotations

import math
import os
from dataclasses import dataclass

import numpy as np

from granstat.errors import InputError
from granstat_dem.initial import OVERLAP_TOLERANCE, check_inside, parse_lammps_data
from granstat_dem.materials import WALL_STEEL
from granstat_dem.pack3d import Pack3D

__all__ = ["InitialState3D", "read_lammps_data3d", "pack3d_from_state"]


@dataclass
class InitialState3D:
    """Spheres read from a file: centres (N, 3), radii, masses, the column's lengths, velocities or None."""

    position: np.ndarray
    radius: np.ndarray
    mass: np.ndarray
    box: tuple
    velocity: np.ndarray | None
    omega: np.ndarray | None
    ids: np.ndarray
    source: str


def _error(message, path, line=None):
    return InputError(message, file=str(path), line=line, parameter="initial")


def read_lammps_data3d(path, *, periodic=(False, False), tolerance: float = OVERLAP_TOLERANCE) -> InitialState3D:
    """Read a 3D ``atom_style sphere`` data file (module docstring)."""
    from scipy.spatial import cKDTree

    path = os.fspath(path)
    box, table, lines, ids, velocities = parse_lammps_data(path)
    check_inside(box, table, lines, path, axes=[a for a, wrapped in zip("xyz", (*periodic, False)) if not wrapped])
    (xlo, xhi), (ylo, yhi) = box["xlo xhi"], box["ylo yhi"]
    zlo = box.get("zlo zhi", (0.0, 0.0))[0]
    lengths = (float(xhi - xlo), float(yhi - ylo))
    if not min(lengths) > 0:
        raise _error(f"the box must have positive lengths, got {lengths[0]:g} x {lengths[1]:g} m", path)
    diameter, density = table[:, 2], table[:, 3]
    radius = 0.5 * diameter
    position = np.column_stack([table[:, 4] - xlo, table[:, 5] - ylo, table[:, 6] - zlo])
    slack = tolerance * diameter
    for axis, length in enumerate(lengths):
        if periodic[axis]:
            position[:, axis] -= length * np.floor(position[:, axis] / length)
            continue
        out = np.flatnonzero((position[:, axis] - radius < -slack) | (position[:, axis] + radius > length + slack))
        if out.size:
            k = out[0]
            raise _error(f"sphere {ids[k]} crosses a side wall ({'xy'[axis]} = {position[k, axis]:.6g} m after the "
                         f"shift, r = {radius[k]:.6g} m, walls at 0 and {length:.6g} m)", path, int(lines[k]))
    below = np.flatnonzero(position[:, 2] - radius < -slack)
    if below.size:
        k = below[0]
        raise _error(f"sphere {ids[k]} crosses the bottom (z = {position[k, 2]:.6g} m after the shift to zlo, "
                     f"r = {radius[k]:.6g} m)", path, int(lines[k]))
    boxsize = None
    if any(periodic):  # toroidal along the periodic axes; a length far beyond the pack along the others
        far = 4.0 * float(np.abs(position).max() + radius.max()) + 1.0
        boxsize = [lengths[0] if periodic[0] else far, lengths[1] if periodic[1] else far, far]
    tree = cKDTree(position, boxsize=boxsize)
    pairs = tree.query_pairs(2.0 * float(radius.max()), output_type="ndarray")
    if pairs.size:
        i, j = pairs[:, 0], pairs[:, 1]
        d = position[i] - position[j]
        for axis, length in enumerate(lengths):
            if periodic[axis]:
                d[:, axis] -= length * np.round(d[:, axis] / length)
        rsum = radius[i] + radius[j]
        rel = (rsum - np.sqrt(np.sum(d * d, axis=1))) / rsum
        bad = np.flatnonzero(rel > tolerance)
        if bad.size:
            k = bad[np.argmin(np.maximum(i[bad], j[bad]))]
            a, b = sorted((int(i[k]), int(j[k])))
            raise _error(f"spheres {ids[a]} and {ids[b]} overlap by {rel[k]:.3g} of r_i + r_j (tolerance "
                         f"{tolerance:g})", path, int(lines[b]))
    velocity = omega = None
    if velocities:
        velocity = np.zeros((ids.size, 3))
        omega = np.zeros((ids.size, 3))
        for row, values in velocities.items():
            velocity[row] = values[:3]
            omega[row] = values[3:6]
    mass = density * math.pi / 6.0 * diameter**3
    return InitialState3D(position=np.ascontiguousarray(position), radius=radius, mass=mass, box=lengths,
                          velocity=velocity, omega=omega, ids=ids, source=path)


def pack3d_from_state(state: InitialState3D, material, *, periodic=(False, False), wall_material=None,
                      piston="plate", piston_mass=None):
    """A :class:`granstat_dem.pack3d.Pack3D` of the state's spheres (the file's masses kept).

    Default piston mass: one layer, ``floor(L_x / d) floor(L_y / d)`` spheres of
    the mean diameter ``d`` and mean mass.
    """
    if piston_mass is None:
        d = 2.0 * float(np.mean(state.radius))
        layer = max(int(math.floor(state.box[0] / d * (1 + 1e-9))), 1) * max(
            int(math.floor(state.box[1] / d * (1 + 1e-9))), 1)
        piston_mass = layer * float(np.mean(state.mass))
    return Pack3D(position=state.position, radius=np.ascontiguousarray(state.radius),
                  mass=np.ascontiguousarray(state.mass), box=state.box, periodic=tuple(bool(p) for p in periodic),
                  material=material, wall_material=wall_material or WALL_STEEL, piston_mass=float(piston_mass),
                  velocity=state.velocity, omega=state.omega, piston=piston)
