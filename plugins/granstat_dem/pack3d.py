"""The 3D pack: spheres in a rectangular column (four side walls or periodic sides, a bottom, a piston).

:class:`Pack3D` holds the spheres (centres (x, y, z), radii, masses, optional
velocities and angular velocities) and the column (its lengths ``L_x``,
``L_y``, which sides are periodic, the walls' material, the piston); it is what
a :class:`granstat_dem.simulation3d.Simulation3D` starts from.  Packs come from
:meth:`Pack3D.lattice` (a loose simple-cubic lattice with random vacancies and
jitter), :meth:`Pack3D.poured` (spheres placed at random in a tall column and
rained in) or :func:`granstat_dem.initial3d.pack3d_from_state` (a LAMMPS data file).

The column: side walls at ``x = 0``, ``x = L_x``, ``y = 0``, ``y = L_y`` (absent
along a periodic axis), the bottom at ``z = 0``; the piston on top is a flat
plate or a square grid of touching spheres of the grains' mean diameter
(:func:`piston_grid`), as LAMMPS users build it with ``fix rigid``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from granstat.errors import InputError
from granstat_dem import materials as _materials
from granstat_dem.options import PISTONS, check, check_choice
from granstat_dem.pack import sphere_sizes
from granstat_dem.placement import cell_order

__all__ = ["Pack3D", "piston_grid", "cubic_sites", "poured_positions3d", "cell_order"]


@dataclass
class Pack3D:
    """Spheres in a column ``box = (L_x, L_y)`` (m) with a bottom at z = 0.

    Attributes
    ----------
    position : (N, 3) float array
        Centres (m).
    radius, mass : (N,) float arrays
        m and kg.
    box : (float, float)
        The column's lengths along x and y (m).
    periodic : (bool, bool)
        Periodic along x, along y (no side walls there).
    material, wall_material : Material
        The grains' and the walls' (and piston's) material.
    piston_mass : float
        kg.
    velocity, omega : (N, 3) float arrays or None
        Initial velocities (m/s) and angular velocities (rad/s); None: at rest.
    piston : {"plate", "spheres"}
        A flat plate or a square grid of spheres of the mean diameter (:func:`piston_grid`).
    """

    position: np.ndarray
    radius: np.ndarray
    mass: np.ndarray
    box: tuple
    periodic: tuple
    material: _materials.Material
    wall_material: _materials.Material
    piston_mass: float
    velocity: np.ndarray | None = None
    omega: np.ndarray | None = None
    piston: str = "plate"

    @property
    def n_particles(self) -> int:
        """Number of particles N."""
        return int(self.radius.size)

    @property
    def width(self) -> float:
        """L_x (m), the 2D pack's name for it."""
        return float(self.box[0])

    @classmethod
    def lattice(cls, material, particles: int, *, seed: int = 0, width_diameters: float = 10,
                vacancy_fraction: float = 0.1, size_spread: float = 0.0, lattice_spacing: float = 1.0,
                jitter: float = 0.05, initial_speed: float = 0.02, periodic=(False, False),
                piston_mass: float | None = None, wall_material=None, piston: str = "plate") -> "Pack3D":
        """A loose simple-cubic lattice with random vacancies and jitter in a square column.

        The column is ``width_diameters`` largest diameters ``D = d (1 + size_spread)``
        wide along x and y; sites ``lattice_spacing D`` apart (:func:`cubic_sites`),
        layers added until there are at least ``particles / (1 - vacancy_fraction)``
        sites, of which ``particles`` are kept at random
        (``numpy.random.default_rng(seed)``: the kept sites, then the radii, the
        jitter and the velocities).  Each centre moves by a uniform jitter of up to
        ``jitter D`` along each axis, at most half the gap between sites (none when
        the sites touch).  Initial velocities as in 2D (normal components of
        standard deviation ``initial_speed / sqrt(3)``).  Default piston mass: one
        layer, ``floor(width_diameters)^2`` spheres of the mean diameter.
        """
        if particles < 1:
            raise InputError(f"particles must be >= 1, got {particles}", parameter="particles")
        for name, value in (("vacancy_fraction", vacancy_fraction), ("size_spread", size_spread),
                            ("initial_speed", initial_speed), ("width_diameters", width_diameters),
                            ("lattice_spacing", lattice_spacing), ("lattice_jitter", jitter)):
            check(name, value)
        check_choice(piston, "piston", PISTONS)
        rng = np.random.default_rng(seed)
        dmax = material.diameter * (1.0 + size_spread)
        width = width_diameters * dmax
        spacing = lattice_spacing * dmax
        if spacing > width:
            raise InputError(f"lattice_spacing {lattice_spacing:g} leaves no site in a column {width_diameters:g} "
                             f"diameters wide", parameter="lattice_spacing")
        needed = int(math.ceil(particles / (1.0 - vacancy_fraction)))
        sites = cubic_sites(width, width, dmax, spacing, needed)
        keep = np.sort(rng.choice(sites.shape[0], size=particles, replace=False))
        radius, mass = sphere_sizes(material, particles, size_spread, rng)
        amplitude = min(jitter * dmax, 0.5 * (spacing - dmax))
        position = sites[keep] + rng.uniform(-amplitude, amplitude, size=(particles, 3)) if amplitude > 0 \
            else sites[keep].copy()
        velocity = (rng.normal(0.0, initial_speed / math.sqrt(3.0), size=(particles, 3))
                    if initial_speed > 0 else None)
        if piston_mass is None:
            piston_mass = _layer_mass3d(material, width_diameters)
        return cls(position=np.ascontiguousarray(position), radius=radius, mass=mass, box=(width, width),
                   periodic=tuple(bool(p) for p in periodic), material=material,
                   wall_material=wall_material or _materials.WALL_STEEL, piston_mass=float(piston_mass),
                   velocity=velocity, piston=piston)

    @classmethod
    def poured(cls, material, particles: int, *, seed: int = 0, width_diameters: float = 10,
               size_spread: float = 0.0, periodic=(False, False), piston_mass: float | None = None,
               wall_material=None, piston: str = "plate") -> "Pack3D":
        """``particles`` spheres at random in a tall square column (:func:`poured_positions3d`), at rest.

        ``numpy.random.default_rng(seed)`` draws the radii, then the positions;
        the pack forms when the settle step lets them fall.  The spheres are
        numbered in the order of their cells (:func:`cell_order`): they fall
        together, so that neighbours in the pack stay near in memory (a 10,000-sphere
        column in the drawing's order cost 3x the time a step of one in layer order).
        """
        if particles < 1:
            raise InputError(f"particles must be >= 1, got {particles}", parameter="particles")
        check_choice(piston, "piston", PISTONS)
        rng = np.random.default_rng(seed)
        width = width_diameters * material.diameter * (1.0 + size_spread)
        radius, mass = sphere_sizes(material, particles, size_spread, rng)
        position = poured_positions3d(width, width, radius, rng)
        order = cell_order(position, 2.0 * float(radius.max()))
        position, radius, mass = np.ascontiguousarray(position[order]), radius[order], mass[order]
        if piston_mass is None:
            piston_mass = _layer_mass3d(material, width_diameters)
        return cls(position=position, radius=radius, mass=mass, box=(width, width),
                   periodic=tuple(bool(p) for p in periodic), material=material,
                   wall_material=wall_material or _materials.WALL_STEEL, piston_mass=float(piston_mass),
                   piston=piston)


def _layer_mass3d(material, width_diameters: float) -> float:
    """kg of one layer of the column: ``floor(width_diameters)^2`` spheres of the material's diameter."""
    count = max(int(math.floor(width_diameters * (1.0 + 1e-9))), 1) ** 2
    return count * material.density * math.pi / 6.0 * material.diameter**3


def cubic_sites(length_x: float, length_y: float, diameter: float, spacing: float, sites: int) -> np.ndarray:
    """(M, 3) sites of a simple-cubic lattice in a column ``length_x`` x ``length_y`` (m), M >= ``sites``.

    ``floor((L - diameter) / spacing) + 1`` sites along each side, centred, the
    first layer at ``diameter / 2 + (spacing - diameter) / 2`` above the bottom,
    layers added until there are at least ``sites``; z fastest last (layer by layer).
    """
    nx = int(math.floor((length_x - diameter) / spacing * (1.0 + 1e-12))) + 1
    ny = int(math.floor((length_y - diameter) / spacing * (1.0 + 1e-12))) + 1
    x = 0.5 * length_x + spacing * (np.arange(nx) - 0.5 * (nx - 1))
    y = 0.5 * length_y + spacing * (np.arange(ny) - 0.5 * (ny - 1))
    layers = int(math.ceil(sites / (nx * ny)))
    z = 0.5 * diameter + 0.5 * (spacing - diameter) + spacing * np.arange(layers)
    zz, yy, xx = np.meshgrid(z, y, x, indexing="ij")
    return np.column_stack([xx.ravel(), yy.ravel(), zz.ravel()])


def poured_positions3d(length_x: float, length_y: float, radius: np.ndarray, rng, *, fraction: float = 0.2,
                       gap: float = 0.05, max_tries: int = 200) -> np.ndarray:
    """(N, 3) random non-overlapping centres (m) of spheres to rain into a column ``length_x`` x ``length_y``.

    Random sequential addition (seeded ``rng``), largest sphere first, each
    drawn uniformly in ``r <= x <= L_x - r``, ``r <= y <= L_y - r``,
    ``r <= z <= H`` with ``H`` such that the spheres fill ``fraction`` of the
    column's volume, and re-drawn while closer than ``(1 + gap)(r_i + r_j)`` to
    a placed one (after ``max_tries`` draws ``H`` grows by 10 %).  A grid of
    cells one largest diameter wide keeps each test local (O(N) in all).
    """
    radius = np.asarray(radius, dtype=float)
    n = radius.size
    rmax = float(radius.max())
    height = float(np.sum(4.0 / 3.0 * np.pi * radius**3)) / (fraction * length_x * length_y) + 2.0 * rmax
    cell = 2.0 * rmax * (1.0 + gap)
    grid: dict = {}
    placed = np.zeros((n, 3))
    for k in np.argsort(-radius, kind="stable"):
        r = radius[k]
        tries = 0
        while True:
            p = np.array([rng.uniform(r, length_x - r), rng.uniform(r, length_y - r), rng.uniform(r, height)])
            c = np.floor(p / cell).astype(int)
            near = [m for a in (-1, 0, 1) for b in (-1, 0, 1) for e in (-1, 0, 1)
                    for m in grid.get((c[0] + a, c[1] + b, c[2] + e), ())]
            if not near or np.all(np.sum((placed[near] - p) ** 2, axis=1)
                                  >= ((1.0 + gap) * (radius[near] + r)) ** 2):
                break
            tries += 1
            if tries >= max_tries:
                height *= 1.1
                tries = 0
        placed[k] = p
        grid.setdefault(tuple(c), []).append(k)
    return placed


def piston_grid(length_x: float, length_y: float, diameter: float, periodic=(False, False)):
    """The sphere piston's centres ``(K, 2)`` (x, y in m) and parity slots ``(K,)`` in a column L_x x L_y.

    ``floor(L / diameter)`` spheres along each side: between walls, centres
    evenly from ``diameter / 2`` to ``L - diameter / 2`` (the LAMMPS scene's
    10 x 10 grid at ``(i - 0.5) d``); along a periodic axis at ``(i + 1/2) L / count``.
    Sphere ``(a, b)`` gets slot ``a % 2 + 2 (b % 2)``: a grain under the grid
    touches at most one sphere of each parity.
    """
    axes = []
    for length, wrap in ((length_x, periodic[0]), (length_y, periodic[1])):
        count = int(math.floor(length / diameter * (1.0 + 1e-9)))
        if count < 2:
            raise InputError(f"a column {length:g} m wide holds fewer than 2 piston spheres of {diameter:g} m",
                             parameter="piston")
        if wrap:
            if count % 2:
                count -= 1  # an even count keeps the parity slots distinct across the periodic seam
            axes.append((np.arange(count) + 0.5) * length / count)
        else:
            axes.append(0.5 * diameter + (length - diameter) * np.arange(count) / (count - 1))
    b, a = np.meshgrid(np.arange(axes[1].size), np.arange(axes[0].size), indexing="ij")
    xy = np.column_stack([axes[0][a.ravel()], axes[1][b.ravel()]])
    slot = (a.ravel() % 2 + 2 * (b.ravel() % 2)).astype(np.int64)
    return np.ascontiguousarray(xy), slot
