"""Numba kernels of the DEM: neighbour list, Hertz-Mindlin contact law, walls, integrator.

Geometry: spheres whose centres move in the vertical x-z plane (the paper's
one-particle-deep bed), rotating about the y axis.  Positions ``pos[i] =
(x, z)`` (m), velocities ``vel`` (m/s), angular velocity ``omega`` (rad/s,
counter-clockwise seen with x to the right and z up), gravity along -z.

Walls: left ``x = wall[W_LEFT]``, right ``x = wall[W_RIGHT]``, bottom
``z = wall[W_BOTTOM]`` (fixed) and the top piston ``z = wall[W_PISTON]``,
a rigid plate of mass ``wall[W_PMASS]`` moving vertically under gravity, the
applied load ``wall[W_LOAD]`` (N, downwards) and the particles' contact
forces when ``wall[W_PFREE] = 1`` (force control), fixed when 0.

The piston is either that plate or, when ``piston_x`` is not empty, a rigid
row of spheres of radius ``wall[W_PRADIUS]`` centred at ``(piston_x[k],
wall[W_PISTON] + wall[W_PRADIUS])``: ``wall[W_PISTON]`` is then the lowest
point of the row, and the spheres move with the piston (vertically, no
rotation), as a LAMMPS ``fix rigid`` row constrained to vertical motion.  A
particle-piston-sphere contact follows the pair law below with the wall
material's moduli and friction (``P_EPW``, ``P_GPW``, ``P_MUPW``),
``R* = r_i r_p / (r_i + r_p)`` and ``m* = m_i M / (m_i + M)`` (``M`` the
piston's mass, as LAMMPS uses the rigid body's mass); its histories live in
columns ``WALL_PISTON + k % 2`` of ``normal_wall``/``tangential_wall`` (a
sphere touches at most two neighbouring piston spheres, of different
parity), the plate uses column ``WALL_PISTON`` only.

A frictionless scene passes ``None`` for the tangential histories
(``tangential_pair``, ``tangential_wall``): numba then compiles a version of
every kernel without tangential forces, torques or rotation.

The kernels, one job per module (every name is re-exported here, so that
``from granstat_dem import _kernels as K`` reaches them all):

- :mod:`granstat_dem._kernels.layout`: the indices into the ``wall``,
  ``params`` and ``diag`` arrays, the status codes and the wall numbers;
- :mod:`granstat_dem._kernels.neighbours`: the Verlet neighbour list;
- :mod:`granstat_dem._kernels.contact_law`: the Hertz-Mindlin contact law
  with the walls and the piston;
- :mod:`granstat_dem._kernels.integrator`: velocity Verlet with Cundall's
  local damping (:func:`run`);
- :mod:`granstat_dem._kernels.fire`: the FIRE minimizer's velocity rule and
  time step (``relaxation = "fire"``).

They take arrays and scalars only and allocate nothing inside the time loop.

Caching: every kernel is ``@njit(cache=True)``; set ``NUMBA_CACHE_DIR`` to
move the cache (e.g. for a read-only install).
"""

from granstat_dem._kernels import layout
from granstat_dem._kernels.contact_law import clear_wall_history, compute_forces
from granstat_dem._kernels.integrator import cundall_damped, run, write_diagnostics
from granstat_dem._kernels.layout import *  # noqa: F401,F403  the indices: K.W_LOAD, K.P_DT, ...
from granstat_dem._kernels.neighbours import build_neighbours, merge_history, rebuild, renumber_pairs

__all__ = ["build_neighbours", "merge_history", "rebuild", "renumber_pairs", "clear_wall_history", "compute_forces",
           "cundall_damped", "write_diagnostics", "run", *layout.__all__]
