"""The 3D DEM run: spheres in a column under gravity along -z, with full angular velocity vectors.

:class:`Simulation3D` is :class:`granstat_dem.simulation.Simulation` for a
:class:`granstat_dem.pack3d.Pack3D`: the same options, the same load protocol
(:mod:`granstat_dem.protocol`: settle, place the piston, ramp and hold each
load), the same static criterion (:mod:`granstat_dem.balance`: force and torque
balance of every load-bearing particle, the pack's vertical balance, rest,
the piston's balance) and the same snapshots, with the 3D kernels
(:mod:`granstat_dem._kernels.contact_law3d`: Hertz-Mindlin with LAMMPS's
``mindlin`` tangential displacement rotated into the tangent plane,
:mod:`granstat_dem._kernels.neighbours3d`, :mod:`granstat_dem._kernels.integrator3d`)
and the 3D contacts (:mod:`granstat_dem.contacts3d`, :mod:`granstat_dem.snapshot3d`).

State: ``pos``, ``vel``, ``omega``, ``force``, ``torque`` (N, 3); per pair of
the neighbour list the normal force ``normal_pair`` (N) and the tangential
displacement ``tangential_pair`` (m, 3 components); per particle and wall
column (:data:`granstat_dem._kernels.layout3d.N_WALL_SLOTS3`) ``normal_wall`` and
``tangential_wall`` (N, slots, 3).

Spheres rolling for ever: without rolling resistance (``rolling_friction = 0``,
the default, as LAMMPS's scene), a sphere that rolls on a flat wall with no
other contact keeps its speed.  It has one contact, fewer than the two of the
load-bearing backbone (:func:`granstat_dem.balance.backbone_contacts`), so it is
a rattler: its kinetic energy and imbalance are left out of the static
criterion, as its force on the wall (its weight) does not depend on its speed.
LAMMPS, whose ``fix halt`` sums the kinetic energy of all atoms, needs a quench.
"""

from __future__ import annotations

import numpy as np

from granstat.errors import InputError
from granstat_dem import balance, contacts3d, materials, snapshot3d
from granstat_dem._kernels import contact_law3d, integrator3d, neighbours3d
from granstat_dem._kernels import layout3d as L
from granstat_dem.options import PISTONS, RELAXATION_MODES, WALL_LAWS, check, check_choice
from granstat_dem.pack3d import Pack3D, piston_grid
from granstat_dem.simulation import Simulation

__all__ = ["Simulation3D"]


class Simulation3D(Simulation):
    """A 3D DEM run of a :class:`~granstat_dem.pack3d.Pack3D` (module docstring).

    Parameters as :class:`granstat_dem.simulation.Simulation`, and
    ``rolling_friction`` (mu_r, 0: off; :mod:`granstat_dem._kernels.contact_law3d`) and
    ``gravity_x`` (m/s^2, gravity's component along +x: 0, or an incline of the bottom wall).
    ``wall_law`` (:data:`granstat_dem.options.WALL_LAWS`): ``"hertz"`` mixes the grains'
    and the walls' materials for the flat walls as for a pair, E* = 1 / ((1 - nu^2) / E +
    (1 - nu_w^2) / E_w), G* = 1 / (2 (2 - nu)(1 + nu) / E + 2 (2 - nu_w)(1 + nu_w) / E_w),
    torque lever r - delta / 2; ``"lammps"`` takes LAMMPS 29 Sep 2021's ``fix wall/gran
    granular hertz/material E_w e nu_w tangential mindlin NULL``: E* = E_w / (2 (1 - nu_w)),
    8 G* = E_w (2 - nu_w)(1 + nu_w) / 4 (the wall's material alone), lever r (measured on
    ``tests/data/lammps_3d/contact_law``).  The piston's spheres are mixed as a pair either way.
    The walls are those of the column that are not periodic: ``left``,
    ``right`` (x), ``front``, ``back`` (y), ``bottom`` and the ``piston``.
    """

    dimension = 3

    def __init__(self, pack: Pack3D, *, friction=None, restitution=None, tangential_damping: float = 1.0,
                 gravity: float = 9.81, timestep=None, safety_factor: float = 0.5, contact_safety: float = 0.6,
                 relaxation: str = "quasistatic", local_damping: float = 0.3, ke_threshold: float = 1e-5,
                 force_tolerance=1e-3, balance_tolerance: float = 1e-4, check_interval: int = 500,
                 max_time_per_load: float = 5.0, max_relative_overlap: float = 0.2, skin: float = 0.2,
                 progress: bool = False, wall_friction=None, load_ramp: float = 0.0,
                 rolling_friction: float = 0.0, walls=None, gravity_x: float = 0.0,
                 wall_law: str = "hertz") -> None:
        self.pack = pack
        mat = pack.material
        wmat = pack.wall_material
        self.friction = mat.friction if friction is None else check("friction", friction)
        self.restitution = mat.restitution if restitution is None else check("restitution", restitution)
        self.relaxation = check_choice(relaxation, "relaxation", RELAXATION_MODES)
        check("local_damping", local_damping)
        self.ke_threshold = check("ke_threshold", ke_threshold)
        self.balance_tolerance = check("balance_tolerance", balance_tolerance)
        if check_interval < 1:
            raise InputError(f"check_interval must be >= 1, got {check_interval}", parameter="check_interval")
        self.wall_friction = self.friction if wall_friction is None else check("wall_friction", wall_friction)
        self.rolling_friction = check("rolling_friction", rolling_friction)
        self.load_ramp = check("load_ramp", load_ramp)
        check_choice(pack.piston, "piston", PISTONS)
        self.force_tolerance = None if force_tolerance is None else float(force_tolerance)
        self.check_interval = int(check_interval)
        self.max_time_per_load = float(max_time_per_load)
        self.progress = progress
        self.rayleigh_time = materials.rayleigh_timestep(float(pack.radius.min()), mat.density,
                                                         mat.youngs_modulus, mat.poisson_ratio)
        self.timestep_given = timestep is not None
        if timestep is None:
            timestep = check("safety_factor", safety_factor) * self.rayleigh_time
        self.timestep = check("timestep", timestep)
        self.contact_safety = check("contact_safety", contact_safety)

        n = pack.n_particles
        self.pos = np.array(pack.position, dtype=np.float64, order="C").reshape(n, 3)
        self.vel = np.zeros((n, 3)) if pack.velocity is None else np.array(pack.velocity, dtype=np.float64)
        self.omega = np.zeros((n, 3)) if pack.omega is None else np.array(pack.omega, dtype=np.float64)
        self.radius = np.ascontiguousarray(pack.radius, dtype=np.float64)
        self.mass = np.ascontiguousarray(pack.mass, dtype=np.float64)
        self.inv_mass = 1.0 / self.mass
        self.inv_inertia = 1.0 / (0.4 * self.mass * self.radius**2)
        self.force = np.zeros((n, 3))
        self.torque = np.zeros((n, 3))
        self.frictional = self.friction > 0.0

        lx, ly = (float(v) for v in pack.box)
        periodic = tuple(bool(v) for v in pack.periodic)
        p = np.zeros(L.N_PARAMS3)
        p[L.P_DT] = self.timestep
        p[L.P_GRAVITY] = gravity
        p[L.P_EPP] = materials.effective_youngs_modulus(mat.youngs_modulus, mat.poisson_ratio,
                                                        mat.youngs_modulus, mat.poisson_ratio)
        p[L.P_GPP] = materials.effective_shear_modulus(mat.youngs_modulus, mat.poisson_ratio,
                                                       mat.youngs_modulus, mat.poisson_ratio)
        p[L.P_EPS] = materials.effective_youngs_modulus(mat.youngs_modulus, mat.poisson_ratio,
                                                        wmat.youngs_modulus, wmat.poisson_ratio)
        p[L.P_GPS] = materials.effective_shear_modulus(mat.youngs_modulus, mat.poisson_ratio,
                                                       wmat.youngs_modulus, wmat.poisson_ratio)
        self.wall_law = check_choice(wall_law, "wall_law", WALL_LAWS)
        if self.wall_law == "lammps":
            p[L.P_EPW] = wmat.youngs_modulus / (2.0 * (1.0 - wmat.poisson_ratio))
            p[L.P_GPW] = wmat.youngs_modulus * (2.0 - wmat.poisson_ratio) * (1.0 + wmat.poisson_ratio) / 32.0
            p[L.P_WALL_LEVER] = 0.0
        else:
            p[L.P_EPW] = p[L.P_EPS]
            p[L.P_GPW] = p[L.P_GPS]
            p[L.P_WALL_LEVER] = 0.5
        p[L.P_ALPHA] = 0.0 if self.restitution >= 1.0 else materials.tsuji_damping_factor(self.restitution)
        p[L.P_TDAMP] = tangential_damping
        p[L.P_MUPP] = self.friction
        p[L.P_MUPW] = self.wall_friction
        p[L.P_SKIN] = skin * 2.0 * float(np.mean(self.radius))
        p[L.P_LOCAL] = local_damping if relaxation == "quasistatic" else 0.0
        p[L.P_OVERLAP] = max_relative_overlap
        p[L.P_PERIODIC] = (1 if periodic[0] else 0) | (2 if periodic[1] else 0)
        p[L.P_BOX_X] = lx
        p[L.P_BOX_Y] = ly
        p[L.P_ROLLING] = self.rolling_friction
        p[L.P_GRAVITY_X] = float(gravity_x)
        self.gravity_x = float(gravity_x)
        cut = 2.0 * float(self.radius.max()) + p[L.P_SKIN]
        for axis, length in enumerate((lx, ly)):
            if periodic[axis] and length < 2.0 * cut:
                raise InputError(f"a periodic column must be at least 2 (d_max + skin) = {2 * cut:.3g} m wide "
                                 f"along {'xy'[axis]}, got {length:.3g} m", parameter="periodic")
        if walls is None:
            walls = (["left", "right"] * (not periodic[0]) + ["front", "back"] * (not periodic[1])
                     + ["bottom", "piston"])
        mask = 0
        for name in walls:
            bit = L.WALL_BITS3.get(name)
            if bit is None:
                raise InputError(f"unknown wall {name!r}; available: {', '.join(L.WALL_BITS3)}", parameter="walls")
            mask |= bit
        self.params = p
        self.wall_mask = mask
        self.params[L.P_WALLS] = mask & ~L.WALL_BITS3["piston"]  # the piston comes with the first load

        w = np.zeros(L.N_WALL3)
        w[L.W_RIGHT] = lx
        w[L.W_BACK] = ly
        w[L.W_PISTON] = float(np.max(self.pos[:, 2] + self.radius)) + 2.0 * float(self.radius.max())
        w[L.W_PMASS] = pack.piston_mass
        if pack.piston == "spheres":
            w[L.W_PRADIUS] = float(np.mean(self.radius))
            self.piston_xy, self.piston_slot = piston_grid(lx, ly, 2.0 * w[L.W_PRADIUS], periodic)
        else:
            self.piston_xy, self.piston_slot = np.zeros((0, 2)), np.zeros(0, dtype=np.int64)
        self.wall = w

        self.normal_wall = np.zeros((n, L.N_WALL_SLOTS3))
        self.tangential_wall = np.zeros((n, L.N_WALL_SLOTS3, 3))
        #: the particles near a flat wall (count, then indices), set by every rebuild
        self.wall_candidates = np.zeros(n + 1, dtype=np.int64)
        self._start_clock(n, L.N_DIAG)

    # -- state arrays and the neighbour list ------------------------------------
    def _allocate_pairs(self, capacity, keep=0):
        old = getattr(self, "nbr_j", None)
        self.nbr_j = np.zeros(capacity, dtype=np.int64)
        self.tmp_j = np.zeros(capacity, dtype=np.int64)
        self.tmp_t = np.zeros(capacity)
        self.tmp_h = np.zeros((capacity, 3))
        self.pair_constants = np.zeros((capacity, 2))  # R*, m* of each entry, set by every rebuild
        normal = np.zeros(capacity)
        tangential = np.zeros((capacity, 3))
        if old is not None and keep:
            self.nbr_j[:keep] = old[:keep]
            normal[:keep] = self.normal_pair[:keep]
            tangential[:keep] = self.tangential_pair[:keep]
        self.normal_pair = normal
        self.tangential_pair = tangential

    def rebuild_neighbours(self) -> int:
        """Rebuild the Verlet list (keeping the histories), enlarging it as needed; the pairs in it."""
        while True:
            npairs = neighbours3d.rebuild3d(self.pos, self.radius, self.mass, self.params, self.wall,
                                            self.nbr_start, self.nbr_j, self.pair_constants, self.tangential_pair,
                                            self.normal_pair, self.tmp_start, self.tmp_j, self.tmp_t, self.tmp_h,
                                            self.cell_head, self.cell_next, self.pos_ref, self.wall_candidates)
            if npairs >= 0:
                return npairs
            self._allocate_pairs(int(-npairs * 1.5) + 16, keep=int(self.nbr_start[-1]))

    def compute_forces(self) -> float:
        """Contact forces and torques of the current state (advancing the histories by one step)."""
        return contact_law3d.compute_forces3d(self.pos, self.vel, self.omega, self.radius, self.mass, self.params,
                                              self.wall, self.nbr_start, self.nbr_j, self.pair_constants,
                                              self.tangential_pair, self.normal_pair, self.tangential_wall,
                                              self.normal_wall, self.force, self.torque, self.piston_xy,
                                              self.piston_slot, self.wall_candidates)

    def set_velocities(self, velocity=None, omega=None):
        """Set the particles' velocities (N, 3) (m/s) and angular velocities (N, 3) (rad/s)."""
        super().set_velocities(velocity, omega)

    # -- time stepping -------------------------------------------------------------
    def _run_kernel(self, nsteps: int) -> int:
        return integrator3d.run3d(nsteps, self.pos, self.vel, self.omega, self.force, self.torque, self.radius,
                                  self.mass, self.inv_mass, self.inv_inertia, self.params, self.wall,
                                  self.nbr_start, self.nbr_j, self.pair_constants, self.tangential_pair,
                                  self.normal_pair, self.tangential_wall, self.normal_wall, self.tmp_start,
                                  self.tmp_j, self.tmp_t, self.tmp_h, self.cell_head, self.cell_next, self.pos_ref, self.diag,
                                  self.piston_xy, self.piston_slot, self.wall_candidates)

    # -- energies (J) ------------------------------------------------------------------
    def kinetic_energy(self) -> float:
        """Translational + rotational kinetic energy of the particles and the piston (J)."""
        ke = 0.5 * float(np.sum(self.mass * np.sum(self.vel**2, axis=1)))
        ke += 0.5 * float(np.sum(np.sum(self.omega**2, axis=1) / self.inv_inertia))
        return ke + 0.5 * self.wall[L.W_PMASS] * self.wall[L.W_PVEL] ** 2

    def elastic_energy(self) -> float:
        """Normal elastic energy of all contacts (J): :func:`granstat_dem.contacts3d.elastic_energy`."""
        return contacts3d.elastic_energy(self)

    def potential_energy(self) -> float:
        """Gravitational energy of the particles and the piston plus the load's potential (J)."""
        g = self.params[L.P_GRAVITY]
        e = float(np.sum(self.mass * (g * self.pos[:, 2] - self.gravity_x * self.pos[:, 0])))
        if self.wall[L.W_PFREE] > 0.5:
            e += (self.wall[L.W_PMASS] * g + self.wall[L.W_LOAD]) * self.wall[L.W_PISTON]
        return e

    # -- the protocol, contacts and snapshots --------------------------------------
    def place_piston(self) -> None:
        """Put the piston on top of the pack (touching its highest sphere), at rest, force-controlled."""
        if not self.wall_mask & L.WALL_BITS3["piston"]:
            return
        self.wall[L.W_PISTON] = float(np.max(self.pos[:, 2] + self.radius))
        self.wall[L.W_PVEL] = 0.0
        self.wall[L.W_PFREE] = 1.0
        self.params[L.P_WALLS] = self.wall_mask
        self.refresh_forces()

    def contact_rows(self):
        """``(i, j)``: 0-based rows of every contact, ``j = -1`` for a wall: :func:`granstat_dem.contacts3d.contact_rows`."""
        return contacts3d.contact_rows(self)

    def contacts(self) -> dict:
        """Every contact with forces, ids, points and vectors: :func:`granstat_dem.snapshot3d.contact_table`."""
        return snapshot3d.contact_table(self)

    def snapshot(self) -> dict:
        """The current state as a snapshot mapping: :func:`granstat_dem.snapshot3d.take_snapshot`."""
        return snapshot3d.take_snapshot(self)

    def net_forces(self) -> np.ndarray:
        """(N, 3) net force on each particle including gravity (N)."""
        return balance.net_forces(self)
