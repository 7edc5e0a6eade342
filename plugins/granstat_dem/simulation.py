"""The Python orchestration of a DEM run: state arrays, neighbour list, time stepping.

:class:`Simulation` owns the state of a run of a :class:`granstat_dem.pack.Pack`
(positions, velocities, forces, the neighbour list and the contact
histories), advances it with the numba kernels of :mod:`granstat_dem._kernels`
in chunks, bounds the time step and detects instabilities.  What it computes
from that state lives apart, as functions of the simulation:

- :mod:`granstat_dem.contacts`: the contacts of the current state (pairs,
  walls, piston spheres) and their elastic energy;
- :mod:`granstat_dem.balance`: the static criterion's measures (rattlers,
  force imbalance, vertical force balance);
- :mod:`granstat_dem.protocol`: the paper's protocol (settle, place the
  piston, ramp and hold each load until static);
- :mod:`granstat_dem.snapshot`: the contact table and snapshot of a state;
- :mod:`granstat_dem.stability`: the time-step bound, instabilities and budgets;
- :mod:`granstat_dem.state`: the state as plain arrays, for scene resume.

The methods of the same names below call them, so that a simulation reads as
one object (``sim.settle()``, ``sim.load_step(490.0)``, ``sim.snapshot()``).

Relaxation modes: ``"dynamics"`` integrates Newton's equations with the
contact damping only; ``"quasistatic"`` adds Cundall's local non-viscous
damping (every component of the net force ``F`` of a body becomes
``F - c |F| sign(v)``, ``c = local_damping``), which vanishes in a static
state, so the static states and the tangential histories (accumulated from
the actual relative displacements) are those of a physical path, but the
oscillations die in a few periods; ``"fire"`` runs the contact damping only and
ends each step with the FIRE minimizer's velocity rule
(:mod:`granstat_dem._kernels.fire`: velocities steered towards the net forces,
all frozen when their power turns negative, the time step shrinking on a freeze
and growing back to the simulation's bound), restarted at each stage.  Every mode
ends a stage on the same static criterion (:mod:`granstat_dem.balance`).
"""

from __future__ import annotations

import math
import time

import numpy as np

from granstat.errors import InputError
from granstat_dem import _kernels as K
from granstat_dem import balance, contacts, materials, placement, protocol, snapshot, stability
from granstat_dem import state as state_module
from granstat_dem._kernels.fire import F_ELAPSED, fire_restart, fire_state
from granstat_dem.options import PISTONS, RELAXATION_MODES_2D, check, check_choice
from granstat_dem.pack import Pack, piston_sphere_positions
from granstat_dem.protocol import SimulationInterrupted

__all__ = ["Simulation", "SimulationInterrupted", "WALL_BITS"]

#: bit of each wall in the kernels' mask of active walls (``params[P_WALLS]``)
WALL_BITS = {"left": 1, "right": 2, "bottom": 4, "piston": 8}



#: The most steps one kernel call runs: the budgets of a load step (max_steps_per_load,
#: max_wall_time_per_load) are checked between calls, so also inside a long ramp or relaxation.
#: A call ends with a valid state (a pending neighbour rebuild done), so a run cut into calls is the
#: same run.
CHUNK_STEPS = 100_000
#: the fewest steps of a kernel call that ``sort_by_cell`` renumbers the particles for (a shorter call runs as numbered)
SORT_MIN_STEPS = 64

class Simulation:
    """A DEM run of a :class:`~granstat_dem.pack.Pack`: state, neighbour list, histories and the protocol.

    Parameters
    ----------
    pack : Pack
        The particles and the box; the simulation copies the arrays it evolves.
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
    relaxation : {"dynamics", "quasistatic", "fire"}
        Module docstring.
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
        1e-4 (:mod:`granstat_dem.balance`).  The criterion holds by construction in the
        snapshot, whatever floating-point path (CPU, compiler) led to it.
    check_interval : int
        Steps between two checks of the criterion (the KE is maximised over it).
    max_time_per_load : float
        s of simulated time after which an unfinished step is stopped with a warning.
    max_relative_overlap : float
        Bound on delta / (r_i + r_j) beyond which the run is declared unstable.
    skin : float
        Neighbour-list skin in particle diameters.
    walls : sequence of str
        Active walls among "left", "right", "bottom", "piston".
    progress : bool
        Show a tqdm bar per load step (with the kinetic energy).
    wall_friction : float, optional
        Coulomb coefficient of particle-wall contacts (side walls, bottom,
        piston); default the particles' ``friction``.  Needs ``friction > 0``
        (the frictionless kernels have no tangential forces).
    load_ramp : float
        s; each load step approaches its load linearly from the previous one
        over this time (:func:`granstat_dem.protocol.ramp_load`) before the
        static criterion is checked; 0 (default) applies it at once.
    sort_by_cell : bool
        Run each kernel call on the particles renumbered in the order of
        their cells (:meth:`_run_kernel`), so that the spheres of a contact
        sit near each other in memory however the pack has mixed; every array
        outside the kernel call, and so every output, stays in the pack's order.
        The trajectory differs from an unsorted run's in the last bits only
        (the forces are summed in another order).  Default False.

    Bad arguments raise :class:`granstat.InputError` naming them, with the
    bounds of :data:`granstat_dem.options.BOUNDS`.
    """

    def __init__(
        self,
        pack: Pack,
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
        sort_by_cell: bool = False,
    ) -> None:
        self.pack = pack
        mat = pack.material
        wmat = pack.wall_material
        self.friction = mat.friction if friction is None else check("friction", friction)
        self.restitution = mat.restitution if restitution is None else check("restitution", restitution)
        self.relaxation = check_choice(relaxation, "relaxation", RELAXATION_MODES_2D)
        check("local_damping", local_damping)
        self.ke_threshold = check("ke_threshold", ke_threshold)
        self.balance_tolerance = check("balance_tolerance", balance_tolerance)
        if check_interval < 1:
            raise InputError(f"check_interval must be >= 1, got {check_interval}", parameter="check_interval")
        self.wall_friction = self.friction if wall_friction is None else check("wall_friction", wall_friction)
        if self.wall_friction > 0 and self.friction == 0:
            raise InputError("wall_friction > 0 needs friction > 0 (frictionless kernels have no tangential "
                             "forces)", parameter="wall_friction")
        self.load_ramp = check("load_ramp", load_ramp)
        self.sort_by_cell = bool(sort_by_cell)
        check_choice(pack.piston, "piston", PISTONS)
        self.force_tolerance = None if force_tolerance is None else float(force_tolerance)
        self.check_interval = int(check_interval)
        self.max_time_per_load = float(max_time_per_load)
        self.progress = progress
        rmin = float(pack.radius.min())
        self.rayleigh_time = materials.rayleigh_timestep(
            rmin, mat.density, mat.youngs_modulus, mat.poisson_ratio
        )
        self.timestep_given = timestep is not None
        if timestep is None:
            timestep = check("safety_factor", safety_factor) * self.rayleigh_time
        self.timestep = check("timestep", timestep)
        self.contact_safety = check("contact_safety", contact_safety)

        n = pack.n_particles
        self.pos = np.array(pack.position, dtype=np.float64, order="C")
        self.vel = np.zeros((n, 2)) if pack.velocity is None else np.array(pack.velocity, dtype=np.float64)
        omega0 = None if pack.omega is None else np.array(pack.omega, dtype=np.float64)
        self.radius = np.ascontiguousarray(pack.radius, dtype=np.float64)
        self.mass = np.ascontiguousarray(pack.mass, dtype=np.float64)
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
        p[K.P_EPP] = materials.effective_youngs_modulus(
            mat.youngs_modulus, mat.poisson_ratio, mat.youngs_modulus, mat.poisson_ratio)
        p[K.P_GPP] = materials.effective_shear_modulus(
            mat.youngs_modulus, mat.poisson_ratio, mat.youngs_modulus, mat.poisson_ratio)
        p[K.P_EPW] = materials.effective_youngs_modulus(
            mat.youngs_modulus, mat.poisson_ratio, wmat.youngs_modulus, wmat.poisson_ratio)
        p[K.P_GPW] = materials.effective_shear_modulus(
            mat.youngs_modulus, mat.poisson_ratio, wmat.youngs_modulus, wmat.poisson_ratio)
        p[K.P_ALPHA] = 0.0 if self.restitution >= 1.0 else materials.tsuji_damping_factor(self.restitution)
        p[K.P_TDAMP] = tangential_damping
        p[K.P_MUPP] = self.friction
        p[K.P_MUPW] = self.wall_friction
        p[K.P_SKIN] = skin * 2.0 * float(np.mean(self.radius))
        p[K.P_LOCAL] = local_damping if relaxation == "quasistatic" else 0.0
        p[K.P_OVERLAP] = max_relative_overlap
        mask = 0
        for name in walls:
            bit = WALL_BITS.get(name)
            if bit is None:
                raise InputError(f"unknown wall {name!r}; available: {', '.join(WALL_BITS)}", parameter="walls")
            mask |= bit
        p[K.P_WALLS] = mask
        self.params = p
        self.wall_mask = mask

        w = np.zeros(K.N_WALL)
        w[K.W_LEFT] = 0.0
        w[K.W_RIGHT] = pack.width
        w[K.W_BOTTOM] = 0.0
        w[K.W_PISTON] = float(np.max(self.pos[:, 1] + self.radius)) + 2.0 * float(self.radius.max())
        w[K.W_PMASS] = pack.piston_mass
        w[K.W_PFREE] = 0.0
        if pack.piston == "spheres":
            w[K.W_PRADIUS] = float(np.mean(self.radius))
            self.piston_x = piston_sphere_positions(pack.width, 2.0 * w[K.W_PRADIUS])
        else:
            self.piston_x = np.zeros(0)
        self.wall = w
        # piston disabled until the first load step
        self.params[K.P_WALLS] = mask & ~WALL_BITS["piston"]

        #: the FIRE minimizer's state (relaxation = "fire"; :mod:`granstat_dem._kernels.fire`), else None
        self.fire = fire_state() if self.relaxation == "fire" else None
        self.normal_wall = np.zeros((n, K.N_WALL_SLOTS))
        self.tangential_wall = np.zeros((n, K.N_WALL_SLOTS)) if self.frictional else None
        self._start_clock(n, K.N_DIAG)

    def _start_clock(self, n: int, n_diag: int) -> None:
        """The cell list, the neighbour list, the counters and the first forces of a new state (2D and 3D)."""
        self.cell_next = np.zeros(n, dtype=np.int64)
        self.cell_head = np.zeros(max(64, 4 * n), dtype=np.int64)
        self.pos_ref = self.pos.copy()
        self.nbr_start = np.zeros(n + 1, dtype=np.int64)
        self.tmp_start = np.zeros(n + 1, dtype=np.int64)
        self._allocate_pairs(max(16, 8 * n))
        self.diag = np.zeros(n_diag)
        self.step_count = 0
        self.time = 0.0
        self.rebuilds = 0
        # energy book-keeping for the blow-up check (J)
        self.gravity_work = 0.0
        #: particle positions at each snapshot taken
        self.positions = []
        self.rebuild_neighbours()
        self.max_overlap_seen = self.compute_forces()
        self.initial_energy = self.kinetic_energy() + self.elastic_energy()

    # -- state arrays and the neighbour list --------------------------------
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

    def rebuild_neighbours(self) -> int:
        """Rebuild the Verlet list (keeping the histories), enlarging it as needed; returns the pairs in it."""
        while True:
            npairs = K.rebuild(self.pos, self.radius, self.params, self.nbr_start, self.nbr_j,
                               self.tangential_pair, self.normal_pair, self.tmp_start, self.tmp_j,
                               self.tmp_t, self.cell_head, self.cell_next, self.pos_ref)
            if npairs >= 0:
                return npairs
            self._allocate_pairs(int(-npairs * 1.5) + 16, keep=int(self.nbr_start[-1]))

    def compute_forces(self) -> float:
        """Contact forces and torques of the current state (advancing the springs by one step); max delta/(r_i + r_j)."""
        return K.compute_forces(self.pos, self.vel, self.omega, self.radius, self.mass, self.params,
                                self.wall, self.nbr_start, self.nbr_j, self.tangential_pair,
                                self.normal_pair, self.tangential_wall, self.normal_wall,
                                self.force, self.torque, self.piston_x)

    def refresh_forces(self) -> None:
        """Recompute the forces after a change of walls or velocities without advancing the tangential springs."""
        dt = self.params[K.P_DT]
        self.params[K.P_DT] = 0.0
        try:
            self.compute_forces()
        finally:
            self.params[K.P_DT] = dt

    def set_velocities(self, velocity=None, omega=None):
        """Set the particles' velocities (N, 2) (m/s) and angular velocities (rad/s)."""
        if velocity is not None:
            self.vel[:] = velocity
        if omega is not None:
            self.omega[:] = omega
        self.refresh_forces()
        self.initial_energy = self.kinetic_energy() + self.elastic_energy()

    @property
    def n_pairs(self) -> int:
        """Number of pairs in the neighbour list (touching or not)."""
        return int(self.nbr_start[-1])

    # -- time stepping --------------------------------------------------------
    def advance(self, nsteps: int):
        """Run ``nsteps`` steps; raise InputError(parameter='timestep') if the run blows up.

        Returns the maximum kinetic energy (J) seen during these steps.
        """
        done = 0
        ke_max = 0.0
        chunked = False  # the last kernel call stopped at CHUNK_STEPS only: the time step is the same
        while done < nsteps:
            self._check_budget()  # also inside a long run: the kernel runs CHUNK_STEPS at most per call
            if not chunked:
                self.limit_timestep()
            dt = self.params[K.P_DT]
            chunk = min(nsteps - done, CHUNK_STEPS)
            try:
                status = self._run_kernel(chunk)
            except ZeroDivisionError:  # numba's kernels raise it where a value underflowed to 0: an extreme option
                self._unstable("a division by zero in the kernels (a value beyond double precision)")
            steps = int(self.diag[K.D_STEPS])
            done += steps
            self.step_count += steps
            self.time += steps * dt if self.fire is None else self.fire[F_ELAPSED]
            self.max_overlap_seen = self.diag[K.D_OVERLAP_MAX]
            self.rebuilds += int(self.diag[K.D_REBUILDS])
            self.gravity_work += self.diag[K.D_GRAV_WORK]
            ke_max = max(ke_max, self.diag[K.D_KE_MAX])
            if status == K.UNSTABLE:
                self._unstable(f"a relative overlap of {self.diag[K.D_OVERLAP_MAX]:.3g} "
                               f"(bound {self.params[K.P_OVERLAP]:.3g}) or a non-finite energy")
            if status == K.NEED_CAPACITY:
                self.rebuild_neighbours()
            chunked = status == K.OK and steps == chunk and done < nsteps
        budget = self.initial_energy + max(self.gravity_work, 0.0) + max(self.wall[K.W_PWORK], 0.0)
        ke = self.diag[K.D_KE]
        if not math.isfinite(ke) or ke > 2.0 * budget + 1e-300:
            self._unstable(f"a kinetic energy of {ke:.3g} J, more than twice the {budget:.3g} J put in")
        self.last_ke = ke
        return ke_max

    def _run_kernel(self, nsteps: int) -> int:
        """The time loop's kernel on the state arrays (:func:`granstat_dem._kernels.run`): its status.

        With ``sort_by_cell`` the kernel runs on the particles renumbered in
        the order of their cells (:meth:`_renumber`), and they are numbered
        back in the pack's order when it returns.
        """
        if not self.sort_by_cell or nsteps < SORT_MIN_STEPS:
            return self._run_kernel_now(nsteps)
        order = placement.cell_order(self.pos, 2.0 * float(self.radius.max()) + self.params[K.P_SKIN])
        back = np.empty_like(order)
        back[order] = np.arange(order.size)
        self._renumber(order, back)
        try:
            return self._run_kernel_now(nsteps)
        finally:
            self._renumber(back, order)

    #: the per-particle state arrays (rows in particle order) that :meth:`_renumber` permutes
    PARTICLE_ARRAYS = ("pos", "vel", "omega", "force", "torque", "radius", "mass", "inv_mass", "inv_inertia",
                       "pos_ref", "normal_wall", "tangential_wall")

    def _renumber(self, order: np.ndarray, new_index: np.ndarray) -> None:
        """Particle ``order[k]`` becomes particle ``k`` (``new_index`` the inverse): rows, list and histories."""
        for name in self.PARTICLE_ARRAYS:
            array = getattr(self, name)
            if array is not None:
                array[...] = array[order]
        K.renumber_pairs(new_index, self.nbr_start, self.nbr_j, self.tangential_pair, self.normal_pair,
                         self.tmp_start, self.tmp_j, self.tmp_t, np.empty_like(self.normal_pair))

    def _run_kernel_now(self, nsteps: int) -> int:
        """:func:`granstat_dem._kernels.run` on the state arrays as they are numbered: its status."""
        return K.run(nsteps, self.pos, self.vel, self.omega, self.force, self.torque, self.radius, self.mass,
                     self.inv_mass, self.inv_inertia, self.params, self.wall, self.nbr_start, self.nbr_j,
                     self.tangential_pair, self.normal_pair, self.tangential_wall, self.normal_wall, self.tmp_start,
                     self.tmp_j, self.tmp_t, self.cell_head, self.cell_next, self.pos_ref, self.diag, self.piston_x,
                     self.fire)

    #: the FIRE minimizer's state (set per instance with relaxation = "fire"; None: no minimizer, e.g. in 3D)
    fire: np.ndarray | None = None

    # -- the budget of a load step (LAMMPS users know it as fix halt) ------
    #: steps one load step (or the settling) may take before the run is stopped; None: no bound
    max_steps_per_load: int | None = 50_000_000
    #: wall-clock seconds one load step may take before the run is stopped; None: no bound
    max_wall_time_per_load: float | None = None

    def start_budget(self, label: str = "load step") -> None:
        """Start the budget of steps and wall-clock time of the next settle or load step."""
        self._budget_label = str(label)
        self._budget_step0 = int(self.step_count)
        self._budget_clock0 = time.monotonic()

    def _check_budget(self) -> None:
        stability.check_budget(self, getattr(self, "_budget_label", "run"), getattr(self, "_budget_step0", 0),
                               getattr(self, "_budget_clock0", None))

    # -- the time step and stability ----------------------------------------
    def contact_timestep(self, relative_overlap: float) -> float:
        """``contact_safety / omega_max`` (s): :func:`granstat_dem.stability.contact_timestep`."""
        return stability.contact_timestep(self, relative_overlap)

    def limit_timestep(self) -> None:
        """With the default time step, cap it by :meth:`contact_timestep` of the current overlaps."""
        if self.timestep_given:
            return
        self.params[K.P_DT] = min(self.timestep, self.contact_timestep(1.2 * self.max_overlap_seen))

    @property
    def current_timestep(self) -> float:
        """The time step (s) of the last steps."""
        return float(self.params[K.P_DT])

    def _unstable(self, what):
        raise stability.unstable_error(self, what)

    # -- energies (J) ----------------------------------------------------------
    def kinetic_energy(self) -> float:
        """Translational + rotational kinetic energy of the particles and the piston (J)."""
        ke = 0.5 * float(np.sum(self.mass * np.sum(self.vel**2, axis=1)))
        ke += 0.5 * float(np.sum(self.omega**2 / self.inv_inertia))
        ke += 0.5 * self.wall[K.W_PMASS] * self.wall[K.W_PVEL] ** 2
        return ke

    def elastic_energy(self) -> float:
        """Normal elastic energy of all contacts (J): :func:`granstat_dem.contacts.elastic_energy`."""
        return contacts.elastic_energy(self)

    def potential_energy(self) -> float:
        """Gravitational energy of the particles and the piston plus the load's potential (J)."""
        g = self.params[K.P_GRAVITY]
        e = g * float(np.sum(self.mass * self.pos[:, 1]))
        if self.wall[K.W_PFREE] > 0.5:
            e += (self.wall[K.W_PMASS] * g + self.wall[K.W_LOAD]) * self.wall[K.W_PISTON]
        return e

    def total_energy(self) -> float:
        """Kinetic, elastic and potential energy (J)."""
        return self.kinetic_energy() + self.elastic_energy() + self.potential_energy()

    # -- the state as plain arrays and numbers (scene resume: stored as .npz, never pickled) --
    def get_state(self) -> dict:
        """Every evolving attribute as arrays and scalars: :func:`granstat_dem.state.simulation_state`."""
        return state_module.simulation_state(self)

    def set_state(self, state: dict) -> None:
        """Continue from :meth:`get_state` of a simulation built with the same options."""
        state_module.restore_state(self, state)

    # -- the protocol (granstat_dem.protocol) -----------------------------------
    def _restart_minimizer(self) -> None:
        """A new stage (settling, a load step) starts FIRE afresh (``alpha = alpha_start``); nothing otherwise."""
        if self.fire is not None:
            fire_restart(self.fire)

    def settle(self) -> dict:
        """Let the pack fall under gravity onto the bottom wall (piston held away): :func:`~granstat_dem.protocol.settle`."""
        self._restart_minimizer()
        return protocol.settle(self)

    def place_piston(self) -> None:
        """Put the piston on top of the pack, at rest, force-controlled: :func:`~granstat_dem.protocol.place_piston`."""
        protocol.place_piston(self)

    def load_step(self, load: float) -> dict:
        """Apply ``load`` (N), relax, return the snapshot: :func:`~granstat_dem.protocol.load_step`."""
        self._restart_minimizer()
        return protocol.load_step(self, load)

    def run_protocol(self, loads, *, settle=True, settled=False) -> list:
        """Settle (``settled``: with a snapshot of the settled pack), then one load step per load; the snapshots.

        :func:`~granstat_dem.protocol.run_protocol`.
        """
        return protocol.run_protocol(self, loads, settle=settle, settled=settled)

    # -- contacts and snapshots (granstat_dem.contacts, granstat_dem.snapshot) --
    def contacts(self) -> dict:
        """Every contact with forces, ids, points and vectors: :func:`granstat_dem.snapshot.contact_table`."""
        return snapshot.contact_table(self)

    def snapshot(self) -> dict:
        """The current state as a snapshot mapping: :func:`granstat_dem.snapshot.take_snapshot`."""
        return snapshot.take_snapshot(self)

    def contact_counts(self) -> np.ndarray:
        """(N,) number of contacts of each particle, walls included."""
        return contacts.contact_counts(self)

    def contact_rows(self):
        """``(i, j)``: 0-based rows of every contact, ``j = -1`` for a wall: :func:`granstat_dem.contacts.contact_rows`."""
        return contacts.contact_rows(self)

    # -- the static criterion (granstat_dem.balance) -----------------------------
    @property
    def backbone_contacts(self) -> int:
        """zmin of the static criterion: d + 1 = 3 contacts without friction, 2 with."""
        return balance.backbone_contacts(self.frictional)

    def rattlers(self) -> np.ndarray:
        """(N,) bool: the particles left out of the force criterion (:func:`granstat_dem.balance.rattlers`)."""
        return balance.rattlers(self)

    def load_bearing_kinetic_energy(self, rattler=None) -> float:
        """Kinetic energy (J) of the load-bearing particles and the piston (:mod:`granstat_dem.balance`)."""
        return balance.load_bearing_kinetic_energy(self, rattler)

    def reference_force(self) -> float:
        """``F_ref = (W + F_p) / N`` (N): :func:`granstat_dem.balance.reference_force`."""
        return balance.reference_force(self)

    def net_forces(self) -> np.ndarray:
        """(N, 2) net force on each particle including gravity (N)."""
        return balance.net_forces(self)

    def force_imbalance(self) -> np.ndarray:
        """(N,) net force over :meth:`reference_force` (:func:`granstat_dem.balance.force_imbalance`)."""
        return balance.force_imbalance(self)

    def max_force_imbalance(self, rattler=None) -> float:
        """The largest :meth:`force_imbalance` of a load-bearing particle."""
        return balance.max_force_imbalance(self, rattler)

    def unbalanced_force_ratio(self) -> float:
        """YADE's unbalanced force ratio (:func:`granstat_dem.balance.unbalanced_force_ratio`)."""
        return balance.unbalanced_force_ratio(self)

    def vertical_force_residual(self) -> float:
        """The pack's vertical force balance (:func:`granstat_dem.balance.vertical_force_residual`)."""
        return balance.vertical_force_residual(self)
