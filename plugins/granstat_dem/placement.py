"""Initial packings: the hexagonal lattice of a given spacing and box width, and LAMMPS data files.

:func:`hexagonal_sites` lays out the sites of a hexagonal lattice in a box
``width`` (m) wide: rows alternate ``n`` and ``n - 1`` sites at ``spacing``
(m), ``n = floor((width - d) / spacing) + 1`` the most that fit between the
side walls, each row centred in the box, row ``k`` at height
``z_k = spacing / 2 + k spacing sqrt(3) / 2``.  The box width need not be a
whole number of diameters (the LAMMPS user's box is 30.5 d wide with a
spacing of 1.01 d: rows of 30 and 29 sites).

:func:`write_lammps_data` writes spheres as a LAMMPS ``atom_style sphere``
data file (``id type diameter density x y z``), granstat's x-z plane as
LAMMPS's x-y plane, so that the same file starts both codes
(:mod:`granstat_dem.initial` reads it back).
"""

from __future__ import annotations

import math

import numpy as np

__all__ = ["cell_order", "hexagonal_sites", "lattice_rows", "poured_positions", "write_lammps_data"]


def lattice_rows(width: float, diameter: float, spacing: float) -> int:
    """Sites ``n`` of the long rows of a hexagonal lattice of ``spacing`` (m) in a box ``width`` (m).

    ``n = floor((width - diameter) / spacing) + 1`` (with a relative slack of
    1e-9 so that a box exactly ``n`` spacings wide keeps its ``n`` sites).
    """
    return int(math.floor((width - diameter) / spacing * (1.0 + 1e-9) + 1e-9)) + 1


def hexagonal_sites(width: float, diameter: float, spacing: float, sites: int) -> np.ndarray:
    """(M, 2) centres (x, z) (m) of at least ``sites`` lattice sites, whole rows, bottom row first.

    Long rows of ``n`` sites (:func:`lattice_rows`) alternate with short rows
    of ``n - 1`` shifted by half a spacing; every row is centred in the box,
    the first at ``z = spacing / 2``.
    """
    n = lattice_rows(width, diameter, spacing)
    if n < 2:
        raise ValueError(f"a box {width:g} m wide holds fewer than 2 spheres of {diameter:g} m")
    # room left beside a long row's n spacings, split between the two sides (0 when they fill the box;
    # written so that a box of n spacings gives exactly the x = spacing (k + 1/2) of a wall-to-wall row)
    margin = 0.5 * (width - n * spacing)
    xs, zs = [], []
    row = 0
    while len(xs) < sites:
        if row % 2 == 0:
            x_row = margin + 0.5 * spacing + spacing * np.arange(n)
        else:
            x_row = margin + spacing + spacing * np.arange(n - 1)
        count = x_row.size
        xs.extend(x_row.tolist())
        zs.extend([0.5 * spacing + row * spacing * math.sqrt(3.0) / 2.0] * count)
        row += 1
    return np.column_stack([xs, zs])


def write_lammps_data(path, position, radius, mass, width, *, height=None, velocity=None,
                      title="granstat DEM spheres"):
    """Write spheres as a LAMMPS ``atom_style sphere`` data file.

    ``position`` (N, 2) holds (x, z) in m, written as LAMMPS (x, y); the box is
    ``0 width xlo xhi`` and ``0 height ylo yhi`` (default: twice the top of
    the spheres).  The density column is the sphere's ``mass / (4/3 pi r^3)``
    (kg/m^3; in a 2d LAMMPS run set the masses explicitly, since read_data
    takes the density per area there).  ``velocity`` (N, 2), m/s, adds a
    Velocities section.
    """
    position = np.asarray(position, dtype=float)
    radius = np.asarray(radius, dtype=float)
    mass = np.asarray(mass, dtype=float)
    n = radius.size
    if height is None:
        height = 2.0 * float(np.max(position[:, 1] + radius))
    density = mass / (4.0 / 3.0 * np.pi * radius**3)
    with open(path, "w") as f:
        f.write(f"{title}\n\n{n} atoms\n1 atom types\n\n")
        f.write(f"0.0 {width:.17g} xlo xhi\n0.0 {height:.17g} ylo yhi\n-0.5 0.5 zlo zhi\n\n")
        f.write("Atoms # sphere\n\n")
        for i in range(n):
            f.write(f"{i + 1} 1 {2 * radius[i]:.17g} {density[i]:.17g} "
                    f"{position[i, 0]:.17g} {position[i, 1]:.17g} 0.0\n")
        if velocity is not None:
            velocity = np.asarray(velocity, dtype=float)
            f.write("\nVelocities\n\n")
            for i in range(n):
                f.write(f"{i + 1} {velocity[i, 0]:.17g} {velocity[i, 1]:.17g} 0.0 0.0 0.0 0.0\n")


def poured_positions(width: float, radius: np.ndarray, rng, *, fraction: float = 0.3,
                     gap: float = 0.05, max_tries: int = 200) -> np.ndarray:
    """(N, 2) random non-overlapping centres (m) of spheres to be rained into a box ``width`` (m) wide.

    Random sequential addition (seeded ``rng``): each sphere, largest first,
    is put at a uniform random place of the column ``r <= x <= width - r``,
    ``r <= z <= H``, ``H`` chosen so that the spheres cover ``fraction`` of
    the column's area (``sum pi r^2 = fraction width H``), and re-drawn
    (up to ``max_tries`` times, then ``H`` grows by 10 %) while it comes
    closer than ``(1 + gap)(r_i + r_j)`` to a placed sphere.  Released at
    rest, they fall under gravity: the "poured" protocol.
    """
    radius = np.asarray(radius, dtype=float)
    n = radius.size
    height = float(np.sum(np.pi * radius**2)) / (fraction * width) + 2.0 * float(radius.max())
    placed = np.zeros((n, 2))
    order = np.argsort(-radius, kind="stable")
    count = 0
    for k in order:
        r = radius[k]
        tries = 0
        while True:
            x = rng.uniform(r, width - r)
            z = rng.uniform(r, height)
            if count == 0:
                break
            d2 = (placed[order[:count], 0] - x) ** 2 + (placed[order[:count], 1] - z) ** 2
            lim = (1.0 + gap) * (radius[order[:count]] + r)
            if np.all(d2 >= lim * lim):
                break
            tries += 1
            if tries >= max_tries:
                height *= 1.1
                tries = 0
        placed[k] = x, z
        count += 1
    return placed


def cell_order(position: np.ndarray, cell: float) -> np.ndarray:
    """The permutation that sorts centres ``(N, d)`` (m) by square or cubic cells of side ``cell`` (m).

    The last coordinate (z, the height) slowest, the first (x) fastest: row
    by row of cells in 2D, layer by layer in 3D.  Stable: spheres of one cell
    keep their order.  Spheres near one another in space get near indices, so
    that a contact's two spheres are near in memory (the 3D poured column is
    numbered so; the 2D simulation sorts its state so, ``sort_by_cell``).
    """
    cells = np.floor(np.asarray(position) / cell).astype(np.int64)
    return np.lexsort(cells.T)
