"""The pack: spheres in a box with side walls, a bottom wall and a piston, before any step.

:class:`Pack` holds the particles (centres, radii, masses, optional
velocities) and the box (its width, the walls' material, the piston); it is
what a :class:`granstat_dem.simulation.Simulation` starts from.  Packs come
from :meth:`Pack.hexagonal` (a hexagonal lattice with random vacancies),
:meth:`Pack.poured` (spheres rained into the box) or
:func:`granstat_dem.initial.pack_from_state` (a LAMMPS data file or a
granstat dataset).

The box: walls at ``x = 0``, ``x = width`` and ``z = 0``; the piston on top
is a flat rigid plate or a rigid row of spheres (:func:`piston_sphere_positions`).
The DEM's spheres move in the vertical x-z plane (:mod:`granstat_dem._kernels`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from granstat.errors import InputError
from granstat_dem import materials as _materials
from granstat_dem.options import PISTONS, check, check_choice, check_lattice_fits
from granstat_dem.placement import hexagonal_sites, poured_positions

__all__ = ["Pack", "PISTONS", "piston_sphere_positions", "sphere_sizes", "layer_mass"]


@dataclass
class Pack:
    """Particles in a box of width ``width`` (m) with walls at x = 0, x = width, z = 0.

    Attributes
    ----------
    position : (N, 2) float array
        Centres (x, z) in m.
    radius, mass : (N,) float arrays
        m and kg.
    width : float
        Box width (m).
    material, wall_material : Material
        The particles' and the walls' (and piston's) material.
    piston_mass : float
        Mass of the piston (kg).
    velocity : (N, 2) float array or None
        Initial velocities (m/s); None: at rest.
    piston : {"plate", "spheres"}
        The piston: a flat rigid plate, or a rigid row of ``floor(width / d)``
        spheres of the grains' mean diameter ``d`` spanning the box (centres
        from ``d/2`` to ``width - d/2``), moving vertically only
        (:func:`piston_sphere_positions`; contacts with either are contacts
        with the top wall, id -2).
    omega : (N,) float array or None
        Initial angular velocities (rad/s); None: not rotating.
    """

    position: np.ndarray
    radius: np.ndarray
    mass: np.ndarray
    width: float
    material: _materials.Material
    wall_material: _materials.Material
    piston_mass: float
    velocity: np.ndarray | None = None
    piston: str = "plate"
    omega: np.ndarray | None = None

    @property
    def n_particles(self) -> int:
        """Number of particles N."""
        return int(self.radius.size)

    @classmethod
    def hexagonal(
        cls,
        material: _materials.Material,
        particles: int = 1032,
        *,
        seed: int = 0,
        width_diameters: float = 30,
        vacancy_fraction: float = 0.1,
        size_spread: float = 0.0,
        piston_mass: float | None = None,
        wall_material: _materials.Material | None = None,
        initial_speed: float = 0.02,
        lattice_spacing: float = 1.0,
        piston: str = "plate",
    ) -> "Pack":
        """A hexagonal lattice of the box width with random sites removed.

        The box is ``width_diameters`` largest diameters ``D = d (1 +
        size_spread)`` wide (any length of at least 2, not necessarily whole); the
        rows, at a spacing ``lattice_spacing D``, alternate ``n`` and ``n - 1``
        sites, ``n`` the most that fit (:func:`granstat_dem.placement.hexagonal_sites`:
        each row centred, the first at half a spacing above the bottom wall;
        with the defaults, rows of ``width_diameters`` sites wall to wall);
        rows are added until the lattice has
        at least ``particles / (1 - vacancy_fraction)`` sites, then exactly
        ``particles`` sites are kept at random (``numpy.random.default_rng(seed)``).
        Radii are ``d/2`` or, with ``size_spread = s > 0``, uniform in
        ``d/2 (1 - s, 1 + s)``.  The default piston mass is that of one layer
        of particles, ``width_diameters`` times a particle's mass.
        ``initial_speed`` (m/s, default 0.02, i.e. 6 % of sqrt(g d) for
        d = 1 cm; 0 for none) gives every particle a random initial
        velocity (normal components of standard deviation
        ``initial_speed / sqrt(2)``, same generator): it breaks the lattice's
        symmetry, so that spheres that fall exactly onto another one do not
        balance there for a long time.

        Bad arguments raise :class:`granstat.InputError` naming them, with the
        bounds of :data:`granstat_dem.options.BOUNDS`.
        """
        if particles < 1:
            raise InputError(f"particles must be >= 1, got {particles}", parameter="particles")
        for name, value in (("vacancy_fraction", vacancy_fraction), ("size_spread", size_spread),
                            ("initial_speed", initial_speed), ("width_diameters", width_diameters),
                            ("lattice_spacing", lattice_spacing)):
            check(name, value)
        check_lattice_fits(lattice_spacing, width_diameters)
        check_choice(piston, "piston", PISTONS)
        rng = np.random.default_rng(seed)
        d = material.diameter
        dmax = d * (1.0 + size_spread)
        width = width_diameters * dmax
        sites_needed = int(math.ceil(particles / (1.0 - vacancy_fraction)))
        sites = hexagonal_sites(width, dmax, lattice_spacing * dmax, sites_needed)
        keep = np.sort(rng.choice(sites.shape[0], size=particles, replace=False))
        position = np.ascontiguousarray(sites[keep])
        radius, mass = sphere_sizes(material, particles, size_spread, rng)
        if piston_mass is None:
            piston_mass = layer_mass(material, width_diameters)
        velocity = None
        if initial_speed > 0.0:
            velocity = rng.normal(0.0, initial_speed / math.sqrt(2.0), size=(particles, 2))
        return cls(
            velocity=velocity,
            position=position,
            radius=radius,
            mass=mass,
            width=float(width),
            material=material,
            wall_material=wall_material or _materials.WALL_STEEL,
            piston_mass=float(piston_mass),
            piston=piston,
        )


    @classmethod
    def poured(cls, material: _materials.Material, particles: int, *, seed: int = 0, width_diameters: float = 30,
               size_spread: float = 0.0, piston_mass: float | None = None,
               wall_material: _materials.Material | None = None, piston: str = "plate") -> "Pack":
        """``particles`` spheres placed at random in a tall column (:func:`granstat_dem.placement.poured_positions`), at rest.

        The box is ``width_diameters`` largest diameters wide, radii as in
        :meth:`hexagonal` (``numpy.random.default_rng(seed)`` draws the radii,
        then the positions); the pack forms when the simulation's settle step
        lets the spheres fall.  Default piston mass: ``width_diameters``
        spheres (:func:`layer_mass`).
        """
        rng = np.random.default_rng(seed)
        d = material.diameter
        width = width_diameters * d * (1.0 + size_spread)
        radius, mass = sphere_sizes(material, particles, size_spread, rng)
        position = poured_positions(width, radius, rng)
        if piston_mass is None:
            piston_mass = layer_mass(material, width_diameters)
        return cls(position=position, radius=radius, mass=mass, width=float(width), material=material,
                   wall_material=wall_material or _materials.WALL_STEEL, piston_mass=float(piston_mass),
                   piston=piston)

def sphere_sizes(material: _materials.Material, particles: int, size_spread: float, rng):
    """Radii (m) and masses (kg) of ``particles`` spheres of the material.

    Radii ``d/2`` or, with ``size_spread = s > 0``, uniform in ``d/2 (1 - s, 1 + s)``
    (drawn from ``rng``); masses ``rho (4/3) pi r^3``.
    """
    d = material.diameter
    if size_spread > 0.0:
        radius = 0.5 * d * rng.uniform(1.0 - size_spread, 1.0 + size_spread, size=particles)
    else:
        radius = np.full(particles, 0.5 * d)
    return radius, material.density * 4.0 / 3.0 * np.pi * radius**3


def layer_mass(material: _materials.Material, width_diameters: float) -> float:
    """Mass (kg) of one layer of the box's width: ``width_diameters`` spheres of the material's diameter.

    The default piston mass, ``width_diameters rho (4/3) pi (d/2)^3``.
    """
    return width_diameters * material.density * 4.0 / 3.0 * np.pi * (0.5 * material.diameter) ** 3


def piston_sphere_positions(width: float, diameter: float) -> np.ndarray:
    """x (m) of the ``floor(width / diameter)`` spheres of a sphere piston spanning a box ``width`` (m) wide.

    Centres evenly spaced from ``diameter / 2`` to ``width - diameter / 2``
    (a box 30.5 d wide gets 30 spheres 1.017 d apart).
    """
    count = int(math.floor(width / diameter * (1.0 + 1e-9)))
    if count < 2:
        raise InputError(f"a box {width:g} m wide holds fewer than 2 piston spheres of {diameter:g} m",
                         parameter="piston")
    return 0.5 * diameter + (width - diameter) * np.arange(count) / (count - 1)
