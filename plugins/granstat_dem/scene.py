"""Scene set-up and the Python orchestration of the DEM runs.

:class:`Scene` holds the particles and the box: a hexagonal lattice as wide as
the box (``width_diameters`` particle diameters) with randomly removed sites,
deterministic for a seed.  :class:`Simulation` owns the state arrays, the
neighbour list and the contact histories, runs the numba kernels of
:mod:`granstat_dem._kernels` in chunks, detects instabilities, decides when a
load step is static and gathers snapshots.

The paper's protocol (:meth:`Simulation.run_protocol`):

1. *settle*: the lattice falls under gravity onto the bottom wall, the piston
   held out of the way;
2. for each load ``F`` (N): the piston (a rigid plate of mass ``M``, or with
   ``Scene.piston = "spheres"`` a rigid row of spheres moving vertically) is
   put on top of the pack (first step) and pushed down by ``F + M g``, the load
   approached linearly from the previous one over ``load_ramp`` seconds
   (:func:`granstat_dem.protocol.ramp_load`; 0: at once); each step continues
   from the previous state and runs until it is *static* (below), then one
   snapshot is taken.

The particles start from a lattice (:meth:`Scene.hexagonal`), a poured
column (:func:`granstat_dem.packing.poured_scene`) or a given state
(:mod:`granstat_dem.initial`: a LAMMPS data file or a granstat dataset).

A step is static when, at two consecutive checks (``check_interval`` steps
apart), all of these hold:

- **force balance**: the net force (contacts and gravity) on every
  load-bearing particle is below ``balance_tolerance`` times the force the
  pack carries per particle, ``F_ref = (W + F_p) / N`` (``W`` the particles'
  weight, ``F_p`` the load plus the piston's weight, ``N`` the number of
  particles; the mean contact force where there is neither), and with
  friction its net torque below ``balance_tolerance F_ref r_i``.  The
  load-bearing particles are those left with at least ``zmin`` contacts
  (walls included) after the iterative removal of rattlers
  (:func:`granstat.network.find_rattlers`): the
  fewest that can hold a disk in place, d + 1 = 3 without friction, 2 with.
  The others (*rattlers*) carry at most their own weight: a frictionless
  sphere on two others may creep for a long time before it balances, and a
  sphere on one contact, rolling without slip, oscillates for ever (the
  contact law has no rolling resistance).  A load-bearing particle that is
  still sliding (in ``"dynamics"``, a sphere squeezed between two neighbours
  can slide down between them for seconds) keeps the step going until
  ``max_time_per_load``, and the snapshot says so (``converged = 0``);
- **pack balance**: the residual of the pack's vertical force balance,
  ``|bottom + side-wall friction - weight - piston| / (W + F_p)``
  (:meth:`Simulation.vertical_force_residual`, which includes the rattlers),
  is below ``balance_tolerance`` too;
- **rest**: the kinetic energy of the load-bearing particles and of the
  piston is below ``ke_threshold`` times the reference
  energy ``E_ref = max(W, U)``, where ``W`` is the work done by gravity and
  the load during the step and ``U`` the elastic energy stored in the
  contacts;
- **piston**: the piston's contact force balances ``F + M g`` within
  ``force_tolerance``.

The snapshot records what was reached: ``converged``, ``max_force_imbalance``,
``unbalanced_force_ratio`` (YADE's), ``vertical_force_residual`` and the
kinetic energy.

Relaxation modes: ``"dynamics"`` integrates Newton's equations with the
contact damping only; ``"quasistatic"`` adds Cundall's local non-viscous
damping (every component of the net force ``F`` of a body becomes
``F - c |F| sign(v)``, ``c = local_damping``), which vanishes in a static
state, so the static states and the tangential histories (accumulated from
the actual relative displacements) are those of a physical path, but the
oscillations die in a few periods.

Stability: the time step is ``safety_factor`` times the Rayleigh time
``pi R sqrt(rho/G) / (0.1631 nu + 0.8766)`` unless given, and never more
than ``contact_safety / omega_max`` of the most deformed contact (the Hertz
stiffness grows with the overlap; this matters for soft, strongly deformed
particles such as the elastomer).  A run whose
relative overlap exceeds ``max_relative_overlap`` or whose kinetic energy
exceeds twice all the energy ever put in raises :class:`granstat.InputError`
(parameter ``timestep``) and produces no snapshot.
"""

from __future__ import annotations

import math
import warnings
from dataclasses import dataclass

import numpy as np

from granstat_dem import materials as _materials

__all__ = ["Scene", "Simulation", "SimulationInterrupted", "RELAXATION_MODES", "PISTONS", "piston_sphere_positions"]

RELAXATION_MODES = ("dynamics", "quasistatic")

#: Wall ids of the canonical dataset, indexed by the kernels' wall numbers
#: (left, right, bottom, piston).
WALL_ID = np.array([-3, -4, -1, -2], dtype=np.int64)


class SimulationInterrupted(Exception):
    """Raised (with ``snapshots``) when a run was stopped by KeyboardInterrupt."""

    def __init__(self, snapshots):
        super().__init__(f"DEM run interrupted after {len(snapshots)} finished snapshot(s)")
        self.snapshots = snapshots


def _input_error(message, parameter):
    from granstat.errors import InputError

    return InputError(message, parameter=parameter)


@dataclass
class Scene:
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
    piston_mass : float
        Mass of the piston (kg).
    piston : {"plate", "spheres"}
        The piston: a flat rigid plate, or a rigid row of ``floor(width / d)``
        spheres of the grains' mean diameter ``d`` spanning the box (centres
        from ``d/2`` to ``width - d/2``), moving vertically only
        (:func:`piston_sphere_positions`; contacts with either are contacts
        with the top wall, id -2).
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
        return int(self.radius.size)

    @classmethod
    def hexagonal(
        cls,
        material: _materials.Material,
        particles: int = 1032,
        *,
        seed: int = 0,
        width_diameters: int = 30,
        vacancy_fraction: float = 0.1,
        size_spread: float = 0.0,
        piston_mass: float | None = None,
        wall_material: _materials.Material | None = None,
        initial_speed: float = 0.02,
        lattice_spacing: float = 1.0,
        piston: str = "plate",
    ) -> "Scene":
        """A hexagonal lattice of the box width with random sites removed.

        The box is ``width_diameters`` largest diameters ``D = d (1 +
        size_spread)`` wide (any positive length, not necessarily whole); the
        rows, at a spacing ``lattice_spacing D``, alternate ``n`` and ``n - 1``
        sites, ``n`` the most that fit (:func:`granstat_dem.packing.hexagonal_sites`:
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
        """
        if particles < 1:
            raise _input_error(f"particles must be >= 1, got {particles}", "particles")
        if not 0.0 <= vacancy_fraction < 0.9:
            raise _input_error(f"vacancy_fraction must be in [0, 0.9), got {vacancy_fraction}",
                               "vacancy_fraction")
        if not 0.0 <= size_spread < 0.5:
            raise _input_error(f"size_spread must be in [0, 0.5), got {size_spread}", "size_spread")
        if not (initial_speed >= 0.0 and math.isfinite(initial_speed)):
            raise _input_error(f"initial_speed must be >= 0 m/s, got {initial_speed}", "initial_speed")
        if not width_diameters >= 2:
            raise _input_error(f"width_diameters must be >= 2, got {width_diameters}", "width_diameters")
        if not (1.0 <= lattice_spacing < 10.0):
            raise _input_error(f"lattice_spacing must be in [1, 10) diameters, got {lattice_spacing}",
                               "lattice_spacing")
        if lattice_spacing + 1.0 > width_diameters:
            raise _input_error(f"a box {width_diameters:g} diameters wide holds fewer than 2 lattice sites of "
                               f"spacing {lattice_spacing:g}", "lattice_spacing")
        from granstat_dem.packing import hexagonal_sites

        rng = np.random.default_rng(seed)
        d = material.diameter
        dmax = d * (1.0 + size_spread)
        width = width_diameters * dmax
        sites_needed = int(math.ceil(particles / (1.0 - vacancy_fraction)))
        sites = hexagonal_sites(width, dmax, lattice_spacing * dmax, sites_needed)
        keep = np.sort(rng.choice(sites.shape[0], size=particles, replace=False))
        position = np.ascontiguousarray(sites[keep])
        if size_spread > 0.0:
            radius = 0.5 * d * rng.uniform(1.0 - size_spread, 1.0 + size_spread, size=particles)
        else:
            radius = np.full(particles, 0.5 * d)
        mass = material.density * 4.0 / 3.0 * np.pi * radius**3
        if piston_mass is None:
            piston_mass = width_diameters * material.density * 4.0 / 3.0 * np.pi * (0.5 * d) ** 3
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


PISTONS = ("plate", "spheres")


def piston_sphere_positions(width: float, diameter: float) -> np.ndarray:
    """x (m) of the ``floor(width / diameter)`` spheres of a sphere piston spanning a box ``width`` (m) wide.

    Centres evenly spaced from ``diameter / 2`` to ``width - diameter / 2``
    (a box 30.5 d wide gets 30 spheres 1.017 d apart).
    """
    count = int(math.floor(width / diameter * (1.0 + 1e-9)))
    if count < 2:
        raise _input_error(f"a box {width:g} m wide holds fewer than 2 piston spheres of {diameter:g} m", "piston")
    return 0.5 * diameter + (width - diameter) * np.arange(count) / (count - 1)


class Simulation:
    """A DEM run of a :class:`Scene`: state, neighbour list, histories and the protocol.

    Parameters
    ----------
    scene : Scene
    friction : float, optional
        Coulomb coefficient (particle-particle and particle-wall); default the
        material's.  ``0`` selects the frictionless kernels (no tangential
        history, no rotation).
    restitution : float, optional
        Coefficient of restitution of the Tsuji damping; default the material's.
    tangential_damping : float
        eta_t / eta_n (LAMMPS ``mindlin`` damping factor), default 1.
    gravity : float
        m/s^2, along -z.
    timestep : float, optional
        s; default ``safety_factor`` times the Rayleigh time.
    safety_factor : float
        Fraction of the Rayleigh time used as time step (default 0.5, chosen in benchmarks/dem_accuracy.py).
    contact_safety : float
        With the default time step, the step is also kept below
        ``contact_safety / omega_max`` of the current contacts
        (:meth:`contact_timestep`; default 0.6).
    relaxation : {"dynamics", "quasistatic"}
    local_damping : float
        Cundall's coefficient c in the quasi-static mode (default 0.3).
    ke_threshold : float
        Kinetic energy of the load-bearing particles and the piston over the
        reference energy below which a step is at rest (default 1e-5).
    force_tolerance : float or None
        The piston's contact force must equal the load plus its weight within
        this relative tolerance (None: not checked).  Default 1e-3.
    balance_tolerance : float
        Largest net force on a load-bearing particle of a static step, in units
        of the force the pack carries per particle ``(W + F_p) / N`` (and net
        torque in units of that force times the radius), and largest residual
        of the pack's vertical force balance relative to ``W + F_p``; default
        1e-4 (module docstring).  The criterion holds by construction in the
        snapshot, whatever floating-point path (CPU, compiler) led to it.
    check_interval : int
        Steps between two checks of the criterion (the KE is maximised over it).
    max_time_per_load : float
        s of simulated time after which an unfinished step is stopped with a warning.
    max_relative_overlap : float
        Bound on delta / (r_i + r_j) beyond which the run is declared unstable.
    skin : float
        Neighbour-list skin in particle diameters.
    wall_friction : float, optional
        Coulomb coefficient of particle-wall contacts (side walls, bottom,
        piston); default the particles' ``friction``.  Needs ``friction > 0``
        (the frictionless kernels have no tangential forces).
    load_ramp : float
        s; each load step approaches its load linearly from the previous one
        over this time (:func:`granstat_dem.protocol.ramp_load`) before the
        static criterion is checked; 0 (default) applies it at once.
    walls : sequence of str
        Active walls among "left", "right", "bottom", "piston".
    progress : bool
        Show a tqdm bar per load step (with the kinetic energy).
    """

    def __init__(
        self,
        scene: Scene,
        *,
        friction: float | None = None,
        restitution: float | None = None,
        tangential_damping: float = 1.0,
        gravity: float = 9.81,
        timestep: float | None = None,
        safety_factor: float = 0.5,
        contact_safety: float = 0.6,
        relaxation: str = "quasistatic",
        local_damping: float = 0.3,
        ke_threshold: float = 1e-5,
        force_tolerance: float | None = 1e-3,
        balance_tolerance: float = 1e-4,
        check_interval: int = 500,
        max_time_per_load: float = 5.0,
        max_relative_overlap: float = 0.2,
        skin: float = 0.2,
        walls=("left", "right", "bottom", "piston"),
        progress: bool = False,
        wall_friction: float | None = None,
        load_ramp: float = 0.0,
    ) -> None:
        from granstat_dem import _kernels as K

        self._K = K
        self.scene = scene
        mat = scene.material
        wmat = scene.wall_material
        self.friction = mat.friction if friction is None else float(friction)
        self.restitution = mat.restitution if restitution is None else float(restitution)
        if self.friction < 0:
            raise _input_error(f"friction must be >= 0, got {self.friction}", "friction")
        if not 0.0 < self.restitution <= 1.0:
            raise _input_error(f"restitution must be in (0, 1], got {self.restitution}", "restitution")
        if relaxation not in RELAXATION_MODES:
            raise _input_error(
                f"unknown relaxation {relaxation!r}; available: {', '.join(RELAXATION_MODES)}",
                "relaxation",
            )
        if not 0.0 <= local_damping < 1.0:
            raise _input_error(f"local_damping must be in [0, 1), got {local_damping}", "local_damping")
        if ke_threshold <= 0:
            raise _input_error(f"ke_threshold must be > 0, got {ke_threshold}", "ke_threshold")
        if not (balance_tolerance > 0 and math.isfinite(balance_tolerance)):
            raise _input_error(f"balance_tolerance must be a positive number, got {balance_tolerance}",
                               "balance_tolerance")
        if check_interval < 1:
            raise _input_error(f"check_interval must be >= 1, got {check_interval}", "check_interval")
        self.wall_friction = self.friction if wall_friction is None else float(wall_friction)
        if not (self.wall_friction >= 0 and math.isfinite(self.wall_friction)):
            raise _input_error(f"wall_friction must be >= 0, got {wall_friction}", "wall_friction")
        if self.wall_friction > 0 and self.friction == 0:
            raise _input_error("wall_friction > 0 needs friction > 0 (frictionless kernels have no tangential "
                               "forces)", "wall_friction")
        if not (load_ramp >= 0 and math.isfinite(load_ramp)):
            raise _input_error(f"load_ramp must be >= 0 s, got {load_ramp}", "load_ramp")
        self.load_ramp = float(load_ramp)
        if scene.piston not in PISTONS:
            raise _input_error(f"unknown piston {scene.piston!r}; available: {', '.join(PISTONS)}", "piston")
        self.relaxation = relaxation
        self.ke_threshold = float(ke_threshold)
        self.force_tolerance = None if force_tolerance is None else float(force_tolerance)
        self.balance_tolerance = float(balance_tolerance)
        self.check_interval = int(check_interval)
        self.max_time_per_load = float(max_time_per_load)
        self.progress = progress
        rmin = float(scene.radius.min())
        self.rayleigh_time = _materials.rayleigh_timestep(
            rmin, mat.density, mat.youngs_modulus, mat.poisson_ratio
        )
        self.timestep_given = timestep is not None
        if timestep is None:
            if not 0 < safety_factor:
                raise _input_error(f"safety_factor must be > 0, got {safety_factor}", "safety_factor")
            timestep = safety_factor * self.rayleigh_time
        if not (timestep > 0 and math.isfinite(timestep)):
            raise _input_error(f"timestep must be a positive number of seconds, got {timestep}", "timestep")
        self.timestep = float(timestep)
        if not contact_safety > 0:
            raise _input_error(f"contact_safety must be > 0, got {contact_safety}", "contact_safety")
        self.contact_safety = float(contact_safety)

        n = scene.n_particles
        self.pos = np.array(scene.position, dtype=np.float64, order="C")
        self.vel = np.zeros((n, 2)) if scene.velocity is None else np.array(scene.velocity, dtype=np.float64)
        omega0 = None if scene.omega is None else np.array(scene.omega, dtype=np.float64)
        self.radius = np.ascontiguousarray(scene.radius, dtype=np.float64)
        self.mass = np.ascontiguousarray(scene.mass, dtype=np.float64)
        self.inv_mass = 1.0 / self.mass
        inertia = 0.4 * self.mass * self.radius**2
        self.inv_inertia = 1.0 / inertia
        self.force = np.zeros((n, 2))
        self.frictional = self.friction > 0.0
        self.omega = np.zeros(n) if omega0 is None or not self.frictional else omega0
        self.torque = np.zeros(n)

        p = np.zeros(K.N_PARAMS)
        p[K.P_DT] = self.timestep
        p[K.P_GRAVITY] = gravity
        p[K.P_EPP] = _materials.effective_youngs_modulus(
            mat.youngs_modulus, mat.poisson_ratio, mat.youngs_modulus, mat.poisson_ratio)
        p[K.P_GPP] = _materials.effective_shear_modulus(
            mat.youngs_modulus, mat.poisson_ratio, mat.youngs_modulus, mat.poisson_ratio)
        p[K.P_EPW] = _materials.effective_youngs_modulus(
            mat.youngs_modulus, mat.poisson_ratio, wmat.youngs_modulus, wmat.poisson_ratio)
        p[K.P_GPW] = _materials.effective_shear_modulus(
            mat.youngs_modulus, mat.poisson_ratio, wmat.youngs_modulus, wmat.poisson_ratio)
        p[K.P_ALPHA] = 0.0 if self.restitution >= 1.0 else _materials.tsuji_damping_factor(self.restitution)
        p[K.P_TDAMP] = tangential_damping
        p[K.P_MUPP] = self.friction
        p[K.P_MUPW] = self.wall_friction
        p[K.P_SKIN] = skin * 2.0 * float(np.mean(self.radius))
        p[K.P_LOCAL] = local_damping if relaxation == "quasistatic" else 0.0
        p[K.P_OVERLAP] = max_relative_overlap
        mask = 0
        for name in walls:
            bit = {"left": 1, "right": 2, "bottom": 4, "piston": 8}.get(name)
            if bit is None:
                raise _input_error(f"unknown wall {name!r}", "walls")
            mask |= bit
        p[K.P_WALLS] = mask
        self.params = p
        self.wall_mask = mask

        w = np.zeros(K.N_WALL)
        w[K.W_LEFT] = 0.0
        w[K.W_RIGHT] = scene.width
        w[K.W_BOTTOM] = 0.0
        w[K.W_PISTON] = float(np.max(self.pos[:, 1] + self.radius)) + 2.0 * float(self.radius.max())
        w[K.W_PMASS] = scene.piston_mass
        w[K.W_PFREE] = 0.0
        if scene.piston == "spheres":
            w[K.W_PRADIUS] = float(np.mean(self.radius))
            self.piston_x = piston_sphere_positions(scene.width, 2.0 * w[K.W_PRADIUS])
        else:
            self.piston_x = np.zeros(0)
        self.wall = w
        # piston disabled until the first load step
        self.params[K.P_WALLS] = mask & ~8

        self.normal_wall = np.zeros((n, K.N_WALL_SLOTS))
        self.tangential_wall = np.zeros((n, K.N_WALL_SLOTS)) if self.frictional else None
        self.cell_next = np.zeros(n, dtype=np.int64)
        self.cell_head = np.zeros(max(64, 4 * n), dtype=np.int64)
        self.pos_ref = self.pos.copy()
        self.nbr_start = np.zeros(n + 1, dtype=np.int64)
        self.tmp_start = np.zeros(n + 1, dtype=np.int64)
        self._allocate_pairs(max(16, 8 * n))
        self.diag = np.zeros(K.N_DIAG)
        self.step_count = 0
        self.time = 0.0
        self.rebuilds = 0
        # energy book-keeping for the blow-up check (J)
        self.gravity_work = 0.0
        #: particle positions (N, 2) at each snapshot taken
        self.positions = []
        self._initial_rebuild()

    # -- state management -------------------------------------------------
    def _allocate_pairs(self, capacity, keep=0):
        old = getattr(self, "nbr_j", None)
        self.nbr_j = np.zeros(capacity, dtype=np.int64)
        self.tmp_j = np.zeros(capacity, dtype=np.int64)
        self.tmp_t = np.zeros(capacity)
        new_normal = np.zeros(capacity)
        new_tangential = np.zeros(capacity) if self.frictional else None
        if old is not None and keep:
            self.nbr_j[:keep] = old[:keep]
            new_normal[:keep] = self.normal_pair[:keep]
            if self.frictional:
                new_tangential[:keep] = self.tangential_pair[:keep]
        self.normal_pair = new_normal
        self.tangential_pair = new_tangential

    def _rebuild(self):
        K = self._K
        while True:
            npairs = K.rebuild(self.pos, self.radius, self.params, self.nbr_start, self.nbr_j,
                               self.tangential_pair, self.normal_pair, self.tmp_start, self.tmp_j,
                               self.tmp_t, self.cell_head, self.cell_next, self.pos_ref)
            if npairs >= 0:
                return npairs
            self._allocate_pairs(int(-npairs * 1.5) + 16, keep=int(self.nbr_start[-1]))

    def _initial_rebuild(self):
        self._rebuild()
        self.max_overlap_seen = self._compute_forces()
        self.initial_energy = self.kinetic_energy() + self.elastic_energy()

    def _compute_forces(self):
        return self._K.compute_forces(self.pos, self.vel, self.omega, self.radius, self.mass, self.params,
                                      self.wall, self.nbr_start, self.nbr_j, self.tangential_pair,
                                      self.normal_pair, self.tangential_wall, self.normal_wall,
                                      self.force, self.torque, self.piston_x)

    def set_velocities(self, velocity=None, omega=None):
        """Set the particles' velocities (N, 2) (m/s) and angular velocities (rad/s)."""
        if velocity is not None:
            self.vel[:] = velocity
        if omega is not None:
            self.omega[:] = omega
        self._compute_forces_keeping_history()
        self.initial_energy = self.kinetic_energy() + self.elastic_energy()

    @property
    def n_pairs(self) -> int:
        return int(self.nbr_start[-1])

    def advance(self, nsteps: int):
        """Run ``nsteps`` steps; raise InputError(parameter='timestep') if the run blows up.

        Returns the maximum kinetic energy (J) seen during these steps.
        """
        K = self._K
        done = 0
        ke_max = 0.0
        while done < nsteps:
            self._check_budget()
            self._limit_timestep()
            dt = self.params[K.P_DT]
            status = K.run(nsteps - done, self.pos, self.vel, self.omega, self.force, self.torque,
                           self.radius, self.mass, self.inv_mass, self.inv_inertia, self.params, self.wall,
                           self.nbr_start, self.nbr_j, self.tangential_pair, self.normal_pair,
                           self.tangential_wall, self.normal_wall, self.tmp_start, self.tmp_j, self.tmp_t,
                           self.cell_head, self.cell_next, self.pos_ref, self.diag, self.piston_x)
            steps = int(self.diag[K.D_STEPS])
            done += steps
            self.step_count += steps
            self.time += steps * dt
            self.max_overlap_seen = self.diag[K.D_OVERLAP_MAX]
            self.rebuilds += int(self.diag[K.D_REBUILDS])
            self.gravity_work += self.diag[K.D_GRAV_WORK]
            ke_max = max(ke_max, self.diag[K.D_KE_MAX])
            if status == K.UNSTABLE:
                self._unstable(f"a relative overlap of {self.diag[K.D_OVERLAP_MAX]:.3g} "
                               f"(bound {self.params[K.P_OVERLAP]:.3g}) or a non-finite energy")
            if status == K.NEED_CAPACITY:
                self._rebuild()
        budget = self.initial_energy + max(self.gravity_work, 0.0) + max(self.wall[K.W_PWORK], 0.0)
        ke = self.diag[K.D_KE]
        if not math.isfinite(ke) or ke > 2.0 * budget + 1e-300:
            self._unstable(f"a kinetic energy of {ke:.3g} J, more than twice the {budget:.3g} J put in")
        self.last_ke = ke
        return ke_max

    # -- the budget of a load step (LAMMPS users know it as fix halt) ------
    #: steps one load step (or the settling) may take before the run is stopped; None: no bound
    max_steps_per_load: int | None = 50_000_000
    #: wall-clock seconds one load step may take before the run is stopped; None: no bound
    max_wall_time_per_load: float | None = None

    def start_budget(self, label: str = "load step") -> None:
        """Start the budget of steps and wall-clock time of the next settle or load step."""
        import time as _time

        self._budget_label = str(label)
        self._budget_step0 = int(self.step_count)
        self._budget_clock0 = _time.monotonic()

    def _check_budget(self) -> None:
        import time as _time

        label = getattr(self, "_budget_label", "run")
        used = int(self.step_count) - int(getattr(self, "_budget_step0", 0))
        limit = self.max_steps_per_load
        where = (f"at step {self.step_count} (t = {self.time:.4g} s, time step {self.current_timestep:.3g} s, "
                 f"Rayleigh time {self.rayleigh_time:.3g} s)")
        if limit is not None and used >= limit:
            raise _input_error(
                f"DEM {label} stopped: {used} steps without reaching the static criterion, the budget of "
                f"max_steps_per_load = {limit} {where}; raise max_steps_per_load, lower max_time_per_load, "
                f"or check youngs_modulus and timestep", "max_steps_per_load")
        wall = self.max_wall_time_per_load
        clock0 = getattr(self, "_budget_clock0", None)
        if wall is not None and clock0 is not None and used > 0 and _time.monotonic() - clock0 > wall:
            raise _input_error(
                f"DEM {label} stopped: more than max_wall_time_per_load = {wall:g} s of wall-clock time "
                f"({used} steps) {where}; raise max_wall_time_per_load, or check youngs_modulus and timestep",
                "max_wall_time_per_load")

    def contact_timestep(self, relative_overlap: float) -> float:
        """``contact_safety / omega_max`` (s) for contacts of the given relative overlap.

        omega_max is the largest of the normal (``2 E* a / m*``) and the
        tangential-rotational (``3.5 * 8 G* a / m*``) contact frequencies of
        the smallest particle, for pairs (m* = m/2, R* = r/2) and walls
        (m* = m, R* = r), with ``a = sqrt(R* delta)`` and
        ``delta = relative_overlap * 2 r``.  The Rayleigh criterion ignores
        that Hertz contacts stiffen as they deform (a ~ delta^(1/2)); soft
        particles deformed by several percent need this bound.
        """
        K = self._K
        if relative_overlap <= 0:
            return math.inf
        r = float(self.radius.min())
        m = float(self.mass.min())
        delta = relative_overlap * 2.0 * r
        p = self.params
        omega2 = 0.0
        for estar, gstar, reff, meff in ((p[K.P_EPP], p[K.P_GPP], 0.5 * r, 0.5 * m),
                                         (p[K.P_EPW], p[K.P_GPW], r, m)):
            a = math.sqrt(reff * delta)
            omega2 = max(omega2, 2.0 * estar * a / meff)
            if self.frictional:
                omega2 = max(omega2, 3.5 * 8.0 * gstar * a / meff)
        return self.contact_safety / math.sqrt(omega2)

    def _limit_timestep(self):
        """With the default time step, cap it by :meth:`contact_timestep` of the current overlaps."""
        if self.timestep_given:
            return
        K = self._K
        self.params[K.P_DT] = min(self.timestep, self.contact_timestep(1.2 * self.max_overlap_seen))

    @property
    def current_timestep(self) -> float:
        """The time step (s) of the last steps."""
        return float(self.params[self._K.P_DT])

    def _unstable(self, what):
        dt = self.current_timestep
        cause, parameter = self._instability_cause()
        raise _input_error(
            f"the DEM run became unstable at step {self.step_count} (t = {self.time:.4g} s): {what}. "
            f"{cause} (no snapshot of the exploded pack is kept)",
            parameter,
        )

    def _instability_cause(self) -> tuple[str, str]:
        """What most likely made the run unstable, in words, and the option to change."""
        K = self._K
        dt = self.current_timestep
        limit = 0.5 * self.rayleigh_time
        if self.timestep_given and dt > limit:
            return (f"The time step {dt:.3g} s you set is above the stability limit: the Rayleigh time is "
                    f"{self.rayleigh_time:.3g} s, use a time step below ~{limit:.3g} s", "timestep")
        mat = self.scene.material
        try:
            preset = _materials.get_material(mat.name)
        except Exception:  # a material that is not a preset: nothing to compare with
            preset = None
        if preset is not None:
            ratio = mat.youngs_modulus / preset.youngs_modulus
            if not 1e-2 <= ratio <= 1e2:
                return (f"youngs_modulus = {mat.youngs_modulus:.3g} Pa is far outside the {preset.name} preset's "
                        f"{preset.youngs_modulus:.3g} Pa (x{ratio:.3g}): the pack deforms beyond what the contact "
                        f"law and the time step ({dt:.3g} s) can follow", "youngs_modulus")
            load = float(self.wall[K.W_LOAD])
            top = max([float(x) for x in preset.loads] + [0.0])
            if top > 0 and load > 100 * top:
                return (f"the load {load:g} N is far above the {preset.name} preset's range (up to {top:g} N): "
                        f"the particles overlap beyond what the contact law can follow", "loads")
        return (f"The time step {dt:.3g} s is above the stability limit; the Rayleigh time is "
                f"{self.rayleigh_time:.3g} s, use a time step below ~0.5 of it", "timestep")

    # -- energies and diagnostics ------------------------------------------
    def kinetic_energy(self) -> float:
        """Translational + rotational kinetic energy of the particles and the piston (J)."""
        K = self._K
        ke = 0.5 * float(np.sum(self.mass * np.sum(self.vel**2, axis=1)))
        ke += 0.5 * float(np.sum(self.omega**2 / self.inv_inertia))
        ke += 0.5 * self.wall[K.W_PMASS] * self.wall[K.W_PVEL] ** 2
        return ke

    def _pairs(self):
        """Arrays (i, j, delta, n_x, n_z, dist) of the overlapping pairs."""
        npairs = self.n_pairs
        counts = np.diff(self.nbr_start)
        i = np.repeat(np.arange(self.scene.n_particles), counts)
        j = self.nbr_j[:npairs]
        d = self.pos[j] - self.pos[i]
        dist = np.hypot(d[:, 0], d[:, 1])
        delta = self.radius[i] + self.radius[j] - dist
        contact = delta > 0
        k = np.flatnonzero(contact)
        return k, i[k], j[k], delta[k], d[k] / dist[k, None]

    def _wall_overlaps(self):
        """(N, 4) overlaps with the left, right, bottom walls and the piston (m, <= 0: none)."""
        K = self._K
        r = self.radius
        x = self.pos[:, 0]
        z = self.pos[:, 1]
        ov = np.column_stack([r - (x - self.wall[K.W_LEFT]), r - (self.wall[K.W_RIGHT] - x),
                              r - (z - self.wall[K.W_BOTTOM]), r - (self.wall[K.W_PISTON] - z)])
        mask = int(self.params[K.P_WALLS])
        for b in range(4):
            if not mask & (1 << b):
                ov[:, b] = -1.0
        if self.piston_x.size:
            ov[:, K.WALL_PISTON] = -1.0  # the piston's spheres: _piston_contacts
        return ov

    def _piston_contacts(self):
        """Arrays (i, k, delta, n) of the contacts of particles i with the piston's spheres k.

        ``n`` (unit, from the particle to the sphere) and the overlap ``delta``
        (m); empty for a plate or a piston not yet placed.
        """
        K = self._K
        if not self.piston_x.size or not int(self.params[K.P_WALLS]) & 8:
            return (np.zeros(0, dtype=np.int64), np.zeros(0, dtype=np.int64), np.zeros(0), np.zeros((0, 2)))
        rp = self.wall[K.W_PRADIUS]
        dx = self.piston_x[None, :] - self.pos[:, :1]
        dz = np.broadcast_to((self.wall[K.W_PISTON] + rp) - self.pos[:, 1:2], dx.shape)
        dist = np.hypot(dx, dz)
        delta = self.radius[:, None] + rp - dist
        i, k = np.nonzero(delta > 0)
        d = dist[i, k]
        return i, k, delta[i, k], np.column_stack([dx[i, k] / d, dz[i, k] / d])

    def elastic_energy(self) -> float:
        """Normal elastic energy sum (8/15) E* sqrt(R*) delta^(5/2) of all contacts (J)."""
        K = self._K
        k, i, j, delta, _ = self._pairs()
        reff = self.radius[i] * self.radius[j] / (self.radius[i] + self.radius[j])
        u = float(np.sum(8.0 / 15.0 * self.params[K.P_EPP] * np.sqrt(reff) * delta**2.5))
        ov = self._wall_overlaps()
        ov = np.where(ov > 0, ov, 0.0)
        u += float(np.sum(8.0 / 15.0 * self.params[K.P_EPW] * np.sqrt(self.radius)[:, None] * ov**2.5))
        pi, _, pdelta, _ = self._piston_contacts()
        if pi.size:
            rp = self.wall[K.W_PRADIUS]
            reff = self.radius[pi] * rp / (self.radius[pi] + rp)
            u += float(np.sum(8.0 / 15.0 * self.params[K.P_EPW] * np.sqrt(reff) * pdelta**2.5))
        return u

    def potential_energy(self) -> float:
        """Gravitational energy of the particles and the piston plus the load's potential (J)."""
        K = self._K
        g = self.params[K.P_GRAVITY]
        e = g * float(np.sum(self.mass * self.pos[:, 1]))
        if self.wall[K.W_PFREE] > 0.5:
            e += (self.wall[K.W_PMASS] * g + self.wall[K.W_LOAD]) * self.wall[K.W_PISTON]
        return e

    def total_energy(self) -> float:
        return self.kinetic_energy() + self.elastic_energy() + self.potential_energy()

    # -- the protocol ------------------------------------------------------
    def _relax(self, label):
        """Run until the step is static (module docstring); return a dict of diagnostics."""
        K = self._K
        grav0 = self.gravity_work
        piston0 = self.wall[K.W_PWORK]
        t_end = self.time + self.max_time_per_load
        steps = 0
        bar = None
        if self.progress:
            from tqdm.auto import tqdm

            bar = tqdm(total=int(math.ceil(self.max_time_per_load / self.timestep)), desc=label, unit="step",
                       leave=False, mininterval=0.5)
        converged = False
        static_checks = 0
        try:
            while self.time < t_end:
                n = self.check_interval
                self.advance(n)
                steps += n
                work = (self.gravity_work - grav0) + (self.wall[K.W_PWORK] - piston0)
                ref = max(abs(work), self.elastic_energy())
                rattler = self.rattlers()
                ke = self.load_bearing_kinetic_energy(rattler)
                imbalance = self.max_force_imbalance(rattler)
                if bar is not None:
                    bar.update(n)
                    bar.set_postfix(ke=f"{ke:.3g} J", imbalance=f"{imbalance:.2g}", refresh=False)
                static = (ref > 0 and ke < self.ke_threshold * ref
                          and imbalance < self.balance_tolerance
                          and self.vertical_force_residual() < self.balance_tolerance
                          and self._piston_balanced())
                static_checks = static_checks + 1 if static else 0
                if static_checks >= 2:
                    converged = True
                    break
        finally:
            if bar is not None:
                bar.set_postfix(ke=f"{getattr(self, 'last_ke', 0.0):.3g} J", static=converged)  # final state
                bar.close()
        if not converged:
            from granstat.errors import GranstatWarning

            warnings.warn(
                f"DEM {label} not static after {self.max_time_per_load:g} s of simulated time "
                f"(largest net force on a load-bearing particle {self.max_force_imbalance():.3g} of the "
                f"force per particle, vertical balance {self.vertical_force_residual():.3g}, "
                f"tolerance {self.balance_tolerance:g}; kinetic energy {self.last_ke:.3g} J); "
                f"the snapshot is taken anyway, marked converged = 0",
                GranstatWarning,
                stacklevel=3,
            )
        return {"steps": steps, "converged": converged}

    def _piston_balanced(self) -> bool:
        """|F_contacts - (load + M g)| <= force_tolerance (load + M g) for a free piston."""
        K = self._K
        if self.wall[K.W_PFREE] < 0.5 or self.force_tolerance is None:
            return True
        target = self.wall[K.W_LOAD] + self.wall[K.W_PMASS] * self.params[K.P_GRAVITY]
        return abs(self.wall[K.W_PFORCE] - target) <= self.force_tolerance * abs(target)

    def settle(self):
        """Let the pack fall under gravity onto the bottom wall (piston held away)."""
        return self._relax("settle")

    def place_piston(self):
        """Put the piston on top of the pack, at rest, and make it force-controlled."""
        K = self._K
        if not self.wall_mask & 8:
            return
        self.wall[K.W_PISTON] = float(np.max(self.pos[:, 1] + self.radius))
        self.wall[K.W_PVEL] = 0.0
        self.wall[K.W_PFREE] = 1.0
        self.params[K.P_WALLS] = self.wall_mask
        self._compute_forces_keeping_history()

    def _compute_forces_keeping_history(self):
        # recompute forces after a change of walls without advancing the tangential springs
        dt = self.params[self._K.P_DT]
        self.params[self._K.P_DT] = 0.0
        try:
            self._compute_forces()
        finally:
            self.params[self._K.P_DT] = dt

    def load_step(self, load: float) -> dict:
        """Apply ``load`` (N) on the piston, relax, and return the snapshot."""
        K = self._K
        if load < 0 or not math.isfinite(load):
            raise _input_error(f"loads must be finite and >= 0 N, got {load}", "loads")
        if self.wall[K.W_PFREE] < 0.5:
            self.place_piston()
        from granstat_dem.protocol import ramp_load

        ramp_load(self, float(load), self.load_ramp)
        info = self._relax(f"load {load:g} N")
        snap = self.snapshot()
        snap["converged"] = (np.int8(info["converged"]), {"units": "1", "long_name": "load step reached the static criterion"})
        snap["max_force_imbalance"] = (self.max_force_imbalance(), {
            "units": "1", "long_name": "largest net force on a load-bearing particle over (weight + piston force) / N"})
        snap["unbalanced_force_ratio"] = (self.unbalanced_force_ratio(), {
            "units": "1", "long_name": "mean net force on the load-bearing particles over the mean contact force"})
        snap["vertical_force_residual"] = (self.vertical_force_residual(), {
            "units": "1", "long_name": "|bottom + side walls - weight - piston| / (weight + piston)"})
        return snap

    # -- the state as plain arrays and numbers (scene resume: stored as .npz, never pickled) --
    #: attributes rebuilt from the options, not stored in a state
    _CONFIGURATION = ("_K", "scene", "progress")

    def get_state(self) -> dict:
        """Every evolving attribute as arrays and scalars: ``{name: value}``.

        Arrays are copied; scalars keep their Python or NumPy type and lists of
        arrays (the snapshots' positions) stay lists, so that
        :meth:`set_state` on a simulation built from the same options continues
        bit for bit.  The scene and the kernels module are configuration: they
        come from the options, not from the state.
        """
        state = {}
        for name, value in self.__dict__.items():
            if name in self._CONFIGURATION:
                continue
            if isinstance(value, np.ndarray):
                state[name] = value.copy()
            elif value is None or isinstance(value, (bool, int, float, str, np.generic)):
                state[name] = value
            elif isinstance(value, list) and all(isinstance(v, np.ndarray) for v in value):
                state[name] = [v.copy() for v in value]
            elif isinstance(value, tuple) and all(isinstance(v, str) for v in value):
                continue  # configuration tuples (e.g. wall names) come from the options
            else:
                raise TypeError(f"Simulation.{name} ({type(value).__name__}) has no array form for a state")
        return state

    def set_state(self, state: dict) -> None:
        """Continue from :meth:`get_state` of a simulation built with the same options."""
        n = self.scene.n_particles
        pos = state.get("pos")
        if not isinstance(pos, np.ndarray) or pos.shape != (n, 2):
            raise _input_error(f"the stored state does not match this scene ({n} particles)", "particles")
        for name, value in state.items():
            if name in self._CONFIGURATION:
                continue
            if isinstance(value, np.ndarray):
                value = np.ascontiguousarray(value)
            setattr(self, name, value)

    # -- pickling: a simulation's state carries over between processes (scene resume) --
    def __getstate__(self):
        state = self.__dict__.copy()
        state.pop("_K", None)  # the kernels module: re-imported on unpickling
        return state

    def __setstate__(self, state):
        from granstat_dem import _kernels as K

        self.__dict__.update(state)
        self._K = K

    def run_protocol(self, loads, *, settle=True) -> list:
        """Settle, then one load step per entry of ``loads``; returns the snapshots.

        Ctrl-C (KeyboardInterrupt) stops the run: :class:`SimulationInterrupted`
        is raised carrying the snapshots finished so far.
        """
        snapshots = []
        try:
            if settle:
                self.start_budget("settle")
                self.settle()
            for load in loads:
                self.start_budget(f"load {float(load):g} N")
                snapshots.append(self.load_step(float(load)))
        except KeyboardInterrupt:
            raise SimulationInterrupted(snapshots) from None
        return snapshots

    # -- output ------------------------------------------------------------
    def contacts(self) -> dict:
        """Every contact (pairs first, then walls) with forces (N), ids, contact points and vectors (m).

        The vectors live in the x-z plane (``force_y = branch_y = 0``).  With ``n`` the unit vector
        from particle i to j (or from i towards the wall) and ``t = (-n_z, n_x)``, the total force on
        i is ``F = -f_n n + f_t t``: ``f_n`` the normal force and ``f_t`` the signed tangential
        spring of the history (the kernels' ``F_t = spring + eta_t v_t``, whose damping part
        vanishes in a static pack).  The branch vector runs from the centre of i to the centre of
        j, or to the contact point for a wall.  Per particle, the force vectors plus gravity sum to
        the net force (0 in a settled pack).
        """
        K = self._K
        k, i, j, delta, nvec = self._pairs()
        fn = self.normal_pair[k]
        ft_signed = self.tangential_pair[k] if self.frictional else np.zeros(k.size)
        ft = np.abs(ft_signed)
        ri = self.radius[i]
        cpx = self.pos[i, 0] + (ri - 0.5 * delta) * nvec[:, 0]
        cpz = self.pos[i, 1] + (ri - 0.5 * delta) * nvec[:, 1]
        rel = delta / (ri + self.radius[j])
        ov = self._wall_overlaps()
        wi, ww = np.nonzero(ov > 0)
        wdelta = ov[wi, ww]
        normals = np.array([[-1.0, 0.0], [1.0, 0.0], [0.0, -1.0], [0.0, 1.0]])
        wr = self.radius[wi]
        wfn = self.normal_wall[wi, ww]
        wft_signed = self.tangential_wall[wi, ww] if self.frictional else np.zeros(wi.size)
        wft = np.abs(wft_signed)
        wcx = self.pos[wi, 0] + (wr - 0.5 * wdelta) * normals[ww, 0]
        wcz = self.pos[wi, 1] + (wr - 0.5 * wdelta) * normals[ww, 1]
        wn = normals[ww]
        wrel = wdelta / (2.0 * wr)
        pi, pk, pdelta, pn = self._piston_contacts()
        if pi.size:  # the piston's spheres: history column WALL_PISTON + k % 2, n from the particle to the sphere
            slot = K.WALL_PISTON + pk % 2
            pr = self.radius[pi]
            pft_signed = self.tangential_wall[pi, slot] if self.frictional else np.zeros(pi.size)
            wi = np.concatenate([wi, pi])
            ww = np.concatenate([ww, np.full(pi.size, K.WALL_PISTON)])
            wdelta = np.concatenate([wdelta, pdelta])
            wfn = np.concatenate([wfn, self.normal_wall[pi, slot]])
            wft_signed = np.concatenate([wft_signed, pft_signed])
            wft = np.abs(wft_signed)
            wcx = np.concatenate([wcx, self.pos[pi, 0] + (pr - 0.5 * pdelta) * pn[:, 0]])
            wcz = np.concatenate([wcz, self.pos[pi, 1] + (pr - 0.5 * pdelta) * pn[:, 1]])
            wn = np.concatenate([wn, pn])
            wrel = np.concatenate([wrel, pdelta / (pr + self.wall[K.W_PRADIUS])])
        # F = -f_n n + f_t t, t = (-n_z, n_x): as the kernels add it to the particle
        fx = np.concatenate([-fn * nvec[:, 0] - ft_signed * nvec[:, 1], -wfn * wn[:, 0] - wft_signed * wn[:, 1]])
        fz = np.concatenate([-fn * nvec[:, 1] + ft_signed * nvec[:, 0], -wfn * wn[:, 1] + wft_signed * wn[:, 0]])
        d = self.pos[j] - self.pos[i]
        bx = np.concatenate([d[:, 0], wcx - self.pos[wi, 0]])
        bz = np.concatenate([d[:, 1], wcz - self.pos[wi, 1]])
        return {
            "normal_force": np.concatenate([fn, wfn]),
            "tangential_force": np.concatenate([ft, wft]),
            "particle_i": np.concatenate([i + 1, wi + 1]).astype(np.int64),
            "particle_j": np.concatenate([j + 1, WALL_ID[ww]]).astype(np.int64),
            "contact_x": np.concatenate([cpx, wcx]),
            "contact_y": np.zeros(k.size + wi.size),
            "contact_z": np.concatenate([cpz, wcz]),
            "overlap": np.concatenate([delta, wdelta]),
            "force_x": fx,
            "force_y": np.zeros(k.size + wi.size),
            "force_z": fz,
            "branch_x": bx,
            "branch_y": np.zeros(k.size + wi.size),
            "branch_z": bz,
            "relative_overlap": np.concatenate([rel, wrel]),
        }

    def snapshot(self) -> dict:
        """The current state as a snapshot mapping for :func:`granstat.dataset.from_snapshots`.

        The relative overlap ("degree of deformation") of a contact is
        ``delta / (r_i + r_j)`` for a pair and ``delta / (2 r_i)`` for a wall;
        ``mean_relative_overlap`` and ``max_relative_overlap`` are over all
        contacts of the snapshot.
        """
        K = self._K
        c = self.contacts()
        rel = c.pop("relative_overlap")
        snap = dict(c)
        snap.update(
            applied_load=float(self.wall[K.W_LOAD]),
            timestep=int(self.step_count),
            time=float(self.time),
            piston_position=float(self.wall[K.W_PISTON]) if self.wall[K.W_PFREE] > 0.5 else float("nan"),
            mean_relative_overlap=float(rel.mean()) if rel.size else 0.0,
            max_relative_overlap=float(rel.max()) if rel.size else 0.0,
        )
        if self.wall[K.W_PFREE] > 0.5:  # the box the particles are in: width x (piston - bottom), an area
            area = self.scene.width * (self.wall[K.W_PISTON] - self.wall[K.W_BOTTOM])
            snap["box_volume"] = (float(area), {"units": "m^2", "long_name": "area of the box in the x-z plane "
                                                "(walls to the piston)"})
        snap["dt"] = (self.current_timestep, {"units": "s", "long_name": "integration time step"})
        snap["kinetic_energy"] = (float(self.kinetic_energy()), {"units": "J", "long_name": "kinetic energy of particles and piston"})
        self.positions.append(self.pos.copy())
        return snap

    # -- static checks -----------------------------------------------------
    def _contact_rows(self):
        """(i, j): 0-based particle rows of every contact, ``j = -1`` for a wall (a piston sphere is the top wall)."""
        _, i, j, _, _ = self._pairs()
        wall_rows, _ = np.nonzero(self._wall_overlaps() > 0)
        wall_rows = np.concatenate([wall_rows, self._piston_contacts()[0]])
        return np.concatenate([i, wall_rows]), np.concatenate([j, np.full(wall_rows.size, -1)])

    def contact_counts(self) -> np.ndarray:
        """(N,) number of contacts of each particle, walls included."""
        n = self.scene.n_particles
        i, j = self._contact_rows()
        return np.bincount(i, minlength=n) + np.bincount(j[j >= 0], minlength=n)

    @property
    def backbone_contacts(self) -> int:
        """zmin of the static criterion: d + 1 = 3 contacts without friction, 2 with."""
        return 2 if self.frictional else 3

    def rattlers(self) -> np.ndarray:
        """(N,) bool: the particles left out of the force criterion.

        :func:`granstat.network.find_rattlers` (iterative removal, walls never
        removed) with ``zmin`` = :attr:`backbone_contacts`.
        """
        from granstat.network import find_rattlers

        i, j = self._contact_rows()
        return find_rattlers(self.scene.n_particles, i, j, self.backbone_contacts)[0]

    def load_bearing_kinetic_energy(self, rattler=None) -> float:
        """Kinetic energy (J) of the particles that are not rattlers, and of the piston.

        ``rattler``: :meth:`rattlers`, when the caller has it already.
        """
        K = self._K
        keep = ~(self.rattlers() if rattler is None else rattler)
        ke = 0.5 * float(np.sum(self.mass[keep] * np.sum(self.vel[keep] ** 2, axis=1)))
        ke += 0.5 * float(np.sum(self.omega[keep] ** 2 / self.inv_inertia[keep]))
        return ke + 0.5 * self.wall[K.W_PMASS] * self.wall[K.W_PVEL] ** 2

    def _mean_contact_force(self) -> float:
        """Mean magnitude (N) of the contact forces (pairs and walls), 0 without contacts."""
        fn = self.normal_pair[: self.n_pairs]
        fn = fn[fn > 0]
        wall = self.normal_wall[self.normal_wall > 0]
        count = fn.size + wall.size
        return float(fn.sum() + wall.sum()) / count if count else 0.0

    def reference_force(self) -> float:
        """``F_ref = (W + F_p) / N`` (N): the force the pack carries per particle.

        ``W`` is the particles' weight and ``F_p`` the load plus the piston's
        weight once the piston is on; the mean contact force when both are 0
        (no gravity, no load), and 0 without any contact either.
        """
        K = self._K
        g = abs(self.params[K.P_GRAVITY])
        total = float(self.mass.sum()) * g
        if self.wall[K.W_PFREE] > 0.5:
            total += self.wall[K.W_LOAD] + self.wall[K.W_PMASS] * g
        if total > 0:
            return total / self.scene.n_particles
        return self._mean_contact_force()

    def force_imbalance(self) -> np.ndarray:
        """(N,) net force on each particle (contacts and gravity) over :meth:`reference_force`.

        With friction, the larger of that and the net torque over
        ``F_ref r_i``.  0 for every particle of a static pack.
        """
        unit = self.reference_force()
        net = np.hypot(*self.net_forces().T)
        if self.frictional:
            net = np.maximum(net, np.abs(self.torque) / self.radius)
        if unit > 0:
            return net / unit
        return np.where(net > 0, np.inf, 0.0)

    def max_force_imbalance(self, rattler=None) -> float:
        """The largest :meth:`force_imbalance` of a load-bearing particle (the static criterion's measure).

        ``rattler``: :meth:`rattlers`, when the caller has it already.
        """
        ratio = self.force_imbalance()[~(self.rattlers() if rattler is None else rattler)]
        return float(ratio.max()) if ratio.size else 0.0

    def unbalanced_force_ratio(self) -> float:
        """YADE's unbalanced force: mean |F_net| of the load-bearing particles over the mean contact force.

        Rattlers (:meth:`rattlers`) are left out of the mean; ``inf`` without
        contacts.  0 in a static pack.
        """
        keep = ~self.rattlers()
        mean_contact = self._mean_contact_force()
        if not keep.any() or mean_contact == 0:
            return math.inf
        net = np.hypot(*self.net_forces()[keep].T)
        return float(net.mean()) / mean_contact

    def vertical_force_residual(self) -> float:
        """``|sum_i F_net,z,i| / (weight + piston force)``: the pack's vertical force balance.

        The pair forces cancel in the sum, which is therefore the bottom
        wall's force plus the side walls' vertical friction minus the weight
        and the piston's force on the pack.
        """
        K = self._K
        weight = float(self.mass.sum()) * self.params[K.P_GRAVITY]
        piston = float(self.wall[K.W_PFORCE]) if self.wall[K.W_PFREE] > 0.5 else 0.0
        total = weight + piston
        return abs(float(self.net_forces()[:, 1].sum())) / total if total > 0 else 0.0

    def net_forces(self) -> np.ndarray:
        """(N, 2) net force on each particle including gravity (N)."""
        K = self._K
        f = self.force.copy()
        f[:, 1] -= self.mass * self.params[K.P_GRAVITY]
        return f
