"""The ``dem`` source: the paper's numerical compression test, simulated.

``gs.open_source("dem", material="steel", loads=[0, 490, 2000], seed=1).read()``
builds a hexagonal lattice of ``particles`` spheres in a box 30 diameters
wide, settles it under gravity, loads it through a force-controlled piston and
returns one snapshot per load with every contact (particle pairs and the walls:
-1 bottom, -2 piston, -3 left, -4 right).  The options are checked by
:mod:`granstat_dem.options`; the pack is built by :class:`granstat_dem.pack.Pack`
(a lattice or a poured column, laid out by :mod:`granstat_dem.placement`) or
:mod:`granstat_dem.initial` (a given state), run by :mod:`granstat_dem.simulation` through the load
protocol of :mod:`granstat_dem.protocol`; physics and defaults:
:mod:`granstat_dem._kernels`, :mod:`granstat_dem.balance` (the static
criterion), :mod:`granstat_dem.materials`.

Importing this module is cheap: the numba kernels are imported (and, the
first time, compiled and cached) when a simulation runs.
"""

from __future__ import annotations

import warnings

import numpy as np

from granstat.dataset import from_snapshots
from granstat.errors import GranstatWarning
from granstat.sources import SteppedSource
from granstat_dem.materials import WALL_STEEL, get_material
from granstat_dem.options import INITIAL_PROTOCOLS, check_periodic, memory_estimate, validate_options

__all__ = ["DEMSource", "memory_estimate"]


def _settle_attrs(sim) -> dict:
    """The settle's outcome (:func:`granstat_dem.protocol.settle`) as dataset attributes, -1 where there was none.

    ``settle_converged`` 1 when the settled pack met the static criterion, 0 when the settle stopped at
    ``max_time_per_load``; ``settle_steps``; ``settle_time`` (s of simulated time).
    """
    return {"settle_converged": int(getattr(sim, "settle_converged", -1)),
            "settle_steps": int(getattr(sim, "settle_steps", -1)),
            "settle_time": float(getattr(sim, "settle_time", -1.0))}


class DEMSource(SteppedSource):
    """Soft-sphere DEM of the paper's compression test (Hertz-Mindlin, walls, piston).

    Options
    -------
    material : {"steel", "elastomer"}
        Table I preset (density, Poisson ratio, Young's modulus, friction,
        restitution, diameter 1 cm; see :mod:`granstat_dem.materials`).
    loads : sequence of float, optional
        Loads on the piston (N), one snapshot each, applied in order.
        Default: the material's sequence (steel 0, 490, 2000; elastomer 0, 0.5, 3).
    particles : int
        Number of spheres (default 1032).
    seed : int
        Seed of the removed lattice sites (and radii with ``size_spread``).
    friction : float, optional
        Coulomb coefficient, overriding the preset; 0 runs frictionless kernels.
    youngs_modulus : float, optional
        Particles' Young's modulus (Pa), overriding the preset.
    relaxation : {"quasistatic", "dynamics", "fire"}
        ``"quasistatic"`` (default) adds Cundall local damping so that each
        load step comes to rest quickly; ``"dynamics"`` integrates the
        undamped Newtonian motion with contact damping only; ``"fire"``
        (2D only) steers and freezes the velocities with the FIRE minimizer
        (:mod:`granstat_dem._kernels.fire`; on the paper's steel packs it
        takes more steps to static than ``"quasistatic"``: docs/benchmarks/dem.md).
    restitution : float, optional
        Normal coefficient of restitution (Tsuji damping), default the preset's 0.5.
    tangential_damping : float
        eta_t / eta_n, the tangential damping relative to the normal one
        (LAMMPS ``mindlin`` damping factor); default 1.
    timestep : float, optional
        s; default ``safety_factor`` x the Rayleigh time.
    safety_factor : float
        Default 0.5 (see benchmarks/dem_accuracy.py).
    ke_threshold : float
        A load step is at rest when the kinetic energy of its load-bearing
        particles (rattlers excluded) is below this fraction of the work done
        in the step (or of the stored elastic energy). Default 1e-5.
    balance_tolerance : float
        A load step is static only when, in addition, the net force on every
        load-bearing particle (rattlers left out) is below this fraction of
        the force the pack carries per particle, (weight + piston force) / N
        (default 1e-4: it bounds the pack's vertical force balance to the same
        fraction; :mod:`granstat_dem.balance`).  Each snapshot records
        ``converged``, ``max_force_imbalance``, ``unbalanced_force_ratio`` and
        ``vertical_force_residual``.
    vacancy_fraction : float
        Fraction of lattice sites left empty (default 0.1).
    size_spread : float
        Relative half-width of a uniform radius distribution (default 0: monodisperse).
    initial_speed : float
        m/s; random initial velocities (seeded) that break the lattice's
        symmetry so that the pack settles faster (default 0.02; 0: at rest).
    width_diameters : float
        Box width in (largest) diameters, not necessarily whole (default 30).
    lattice_spacing : float
        Spacing of the lattice's sites in (largest) diameters (default 1:
        rows of ``width_diameters`` spheres touching wall to wall; the LAMMPS
        user's lattice has 1.01 in a box 30.5 wide).
    initial : str
        ``"lattice"`` (default: the hexagonal lattice above), ``"poured"``
        (``particles`` spheres placed at random in a tall column, seeded,
        released at rest and settled: :meth:`granstat_dem.pack.Pack.poured`),
        or the path of a LAMMPS data file (``atom_style sphere``) or a granstat
        dataset whose spheres, box and velocities start the run
        (:mod:`granstat_dem.initial`; ``particles``, ``seed``,
        ``vacancy_fraction``, ``size_spread``, ``width_diameters``,
        ``lattice_spacing`` and ``initial_speed`` are then not used).
    wall_youngs_modulus, wall_poisson_ratio : float, optional
        The walls' (and piston's) material, Pa and 1; default steel
        (2e11 Pa, 0.29).
    wall_friction : float, optional
        Particle-wall Coulomb coefficient; default the particles' ``friction``.
    piston : {"plate", "spheres"}
        A flat rigid plate (default) or a rigid row of spheres of the grains'
        diameter spanning the box, moving vertically only, as LAMMPS users
        build it with ``fix rigid`` (:mod:`granstat_dem._kernels`).
    piston_mass : float, optional
        kg; default one layer of particles.
    load_ramp : float
        s; each load is approached linearly from the previous one over this
        time before the static criterion is checked (default 0: at once;
        :mod:`granstat_dem.protocol`).
    local_damping : float
        Cundall coefficient of the quasi-static mode (default 0.3).
    max_time_per_load : float
        Simulated seconds after which an unfinished load step is stopped
        with a warning (default 5).
    max_steps_per_load : int
        Steps one load step (or the settling) may take; beyond it the run is
        stopped with an :class:`InputError` naming the option, like LAMMPS's
        ``fix halt`` (default 50 000 000).  A run whose ``max_time_per_load``
        needs more steps than this at its time step (an absurd modulus or
        time step) is refused before it starts.
    max_wall_time_per_load : float, optional
        Wall-clock seconds one load step may take before the run is stopped
        (default: no bound).
    progress : bool
        A tqdm bar over the stages (settling, then each load), showing the worst force imbalance
        against ``balance_tolerance`` (default False; ``granstat simulate`` shows it in a terminal).
    dimension : {2, 3}
        2 (default): the paper's one-particle-deep bed in the x-z plane; 3: spheres
        in a rectangular column with four side walls (x = 0, L; y = 0, L) and a
        bottom, gravity along -z (:mod:`granstat_dem.simulation3d`).  In 3D
        ``initial="lattice"`` is a loose simple-cubic lattice with vacancies and
        jitter, ``width_diameters`` (default 10) is the side of the square column,
        the sphere piston is a square grid of spheres, and the walls are named
        bottom, piston (top), left, right, front, back (ids -1, -2, -3, -4, -6, -7).
    poisson_ratio, density : float, optional
        The grains' Poisson ratio (1) and density (kg/m^3), overriding the preset;
        a LAMMPS data file's per-atom density wins over ``density``.
    settled_snapshot : bool
        First snapshot of the settled pack before the piston is placed (as a
        LAMMPS user takes it; default False: the first snapshot is that of the
        first load, with the piston's weight on the pack).  Either way the dataset's
        attributes ``settle_converged`` (1 static, 0 stopped at ``max_time_per_load``),
        ``settle_steps`` and ``settle_time`` (s) record how the settle ended.
    periodic : {"none", "x", "y", "xy"}
        3D: side boundaries that are periodic instead of walls (default none).
    lattice_jitter : float
        3D lattice: each centre moves by up to this fraction of the largest
        diameter along each axis (at most half the gap between sites; default 0.05).
    rolling_friction : float
        3D: rolling-resistance coefficient mu_r (default 0: none, as LAMMPS's
        scene; :mod:`granstat_dem._kernels.contact_law3d`).
    wall_law : {"hertz", "lammps"}
        3D: the flat walls' contact constants: ``"hertz"`` (default) mixes the
        grains' and the walls' materials as for a pair; ``"lammps"`` takes those
        of LAMMPS 29 Sep 2021's ``fix wall/gran granular hertz/material``
        (:class:`granstat_dem.simulation3d.Simulation3D`), to compare with it.

    Notes
    -----
    The memory a run needs (:func:`memory_estimate`) is checked against the
    available memory before anything is allocated.
    """

    name = "dem"
    description = "built-in numba soft-sphere DEM of the paper's compression test (Hertz-Mindlin)"
    url = ""
    file_extensions = ()
    requires_path = False
    option_help = {
        "material": "material preset (steel, elastomer)",
        "loads": "load steps in N, comma separated (default: the material's, steel 0,490,2000, elastomer 0,0.5,3)",
        "particles": "number of spheres",
        "seed": "random seed of the packing",
        "friction": "friction coefficient (default: the material's; 0 runs frictionless kernels)",
        "youngs_modulus": "Young's modulus in Pa (default: the material's)",
        "relaxation": '"quasistatic" (Cundall local damping), "dynamics" (physical damping only) or "fire" '
                      '(the FIRE minimizer, 2D)',
        "dimension": "2 (a bed in the x-z plane) or 3 (a column of spheres)",
        "settled_snapshot": "true: a first snapshot of the settled pack before the piston",
    }

    def __init__(
        self,
        path=None,
        *,
        material: str = "steel",
        loads: list[float] | None = None,
        particles: int = 1032,
        seed: int = 1,
        friction: float | None = None,
        youngs_modulus: float | None = None,
        relaxation: str = "quasistatic",
        restitution: float | None = None,
        tangential_damping: float = 1.0,
        timestep: float | None = None,
        safety_factor: float = 0.5,
        ke_threshold: float = 1e-5,
        balance_tolerance: float = 1e-4,
        vacancy_fraction: float = 0.1,
        size_spread: float = 0.0,
        initial_speed: float = 0.02,
        width_diameters: float | None = None,
        piston_mass: float | None = None,
        local_damping: float = 0.3,
        max_time_per_load: float = 5.0,
        max_steps_per_load: int = 50_000_000,
        max_wall_time_per_load: float | None = None,
        progress: bool = False,
        initial: str = "lattice",
        wall_youngs_modulus: float | None = None,
        wall_poisson_ratio: float | None = None,
        wall_friction: float | None = None,
        piston: str = "plate",
        load_ramp: float = 0.0,
        lattice_spacing: float = 1.0,
        dimension: int = 2,
        poisson_ratio: float | None = None,
        density: float | None = None,
        settled_snapshot: bool = False,
        periodic: str = "none",
        lattice_jitter: float = 0.05,
        rolling_friction: float = 0.0,
        wall_law: str = "hertz",
    ):
        super().__init__(path, **validate_options(
            material=material, loads=loads, particles=particles, seed=seed, friction=friction,
            youngs_modulus=youngs_modulus, relaxation=relaxation, restitution=restitution,
            tangential_damping=tangential_damping, timestep=timestep, safety_factor=safety_factor,
            ke_threshold=ke_threshold, balance_tolerance=balance_tolerance, vacancy_fraction=vacancy_fraction,
            size_spread=size_spread, initial_speed=initial_speed, width_diameters=width_diameters,
            piston_mass=piston_mass, local_damping=local_damping, max_time_per_load=max_time_per_load,
            max_steps_per_load=max_steps_per_load, max_wall_time_per_load=max_wall_time_per_load,
            progress=progress, initial=initial, wall_youngs_modulus=wall_youngs_modulus,
            wall_poisson_ratio=wall_poisson_ratio, wall_friction=wall_friction, piston=piston,
            load_ramp=load_ramp, lattice_spacing=lattice_spacing, dimension=dimension, poisson_ratio=poisson_ratio,
            density=density, settled_snapshot=settled_snapshot, periodic=periodic, lattice_jitter=lattice_jitter,
            rolling_friction=rolling_friction, wall_law=wall_law))

    def _material(self):
        """The grains' material: the preset with the options' overrides."""
        o = self.options
        return get_material(o["material"]).with_options(
            youngs_modulus=o["youngs_modulus"], friction=o["friction"], restitution=o["restitution"],
            poisson_ratio=o.get("poisson_ratio"), density=o.get("density"))

    def _pack3d(self, material, wall):
        """The 3D :class:`granstat_dem.pack3d.Pack3D` of the options."""
        from granstat_dem.pack3d import Pack3D  # the numba DEM: as in pack()

        o = self.options
        periodic = check_periodic(o["periodic"])
        common = dict(piston_mass=o["piston_mass"], wall_material=wall, piston=o["piston"])
        if o["initial"] == "lattice":
            return Pack3D.lattice(material, o["particles"], seed=o["seed"], width_diameters=o["width_diameters"],
                                  vacancy_fraction=o["vacancy_fraction"], size_spread=o["size_spread"],
                                  lattice_spacing=o["lattice_spacing"], jitter=o["lattice_jitter"],
                                  initial_speed=o["initial_speed"], periodic=periodic, **common)
        if o["initial"] == "poured":
            return Pack3D.poured(material, o["particles"], seed=o["seed"], width_diameters=o["width_diameters"],
                                 size_spread=o["size_spread"], periodic=periodic, **common)
        from granstat_dem.initial3d import pack3d_from_state, read_lammps_data3d  # the numba DEM: as in pack()

        state = read_lammps_data3d(o["initial"], periodic=periodic)
        return pack3d_from_state(state, material, periodic=periodic, **common)

    def pack(self):
        """The :class:`granstat_dem.pack.Pack` the options describe: a lattice, a poured column or a file's state."""
        from granstat_dem.pack import Pack  # the numba DEM loads when a pack is built, not with the source class

        o = self.options
        material = self._material()
        wall = WALL_STEEL.with_options(youngs_modulus=o.get("wall_youngs_modulus"),
                                       poisson_ratio=o.get("wall_poisson_ratio"))
        if o.get("dimension", 2) == 3:
            return self._pack3d(material, wall)
        initial = o.get("initial", "lattice")
        piston = o.get("piston", "plate")
        if initial == "lattice":
            return Pack.hexagonal(
                material,
                o["particles"],
                seed=o["seed"],
                width_diameters=o["width_diameters"],
                vacancy_fraction=o["vacancy_fraction"],
                size_spread=o["size_spread"],
                initial_speed=o["initial_speed"],
                piston_mass=o["piston_mass"],
                wall_material=wall,
                lattice_spacing=o.get("lattice_spacing", 1.0),
                piston=piston,
            )
        if initial == "poured":
            return Pack.poured(material, o["particles"], seed=o["seed"], width_diameters=o["width_diameters"],
                               size_spread=o["size_spread"], piston_mass=o["piston_mass"], wall_material=wall,
                               piston=piston)

        from granstat_dem.initial import pack_from_state, read_initial  # the numba DEM: as above

        state = read_initial(initial, density=material.density)
        return pack_from_state(state, material, wall_material=wall, piston=piston, piston_mass=o["piston_mass"])

    def simulation(self):
        """The configured :class:`granstat_dem.simulation.Simulation` (``Simulation3D`` in 3D; before any step)."""
        o = self.options
        extra = {}
        if o.get("dimension", 2) == 3:
            from granstat_dem.simulation3d import Simulation3D as Simulation  # the numba DEM: as above

            extra["rolling_friction"] = o["rolling_friction"]
            extra["wall_law"] = o["wall_law"]
        else:
            from granstat_dem.simulation import Simulation  # the numba DEM: as above
        sim = Simulation(
            self.pack(),
            tangential_damping=o["tangential_damping"],
            timestep=o["timestep"],
            safety_factor=o["safety_factor"],
            relaxation=o["relaxation"],
            local_damping=o["local_damping"],
            ke_threshold=o["ke_threshold"],
            balance_tolerance=o["balance_tolerance"],
            max_time_per_load=o["max_time_per_load"],
            progress=o["progress"],
            wall_friction=o.get("wall_friction"),
            load_ramp=o.get("load_ramp", 0.0),
            **extra,
        )
        sim.max_steps_per_load = o.get("max_steps_per_load", sim.max_steps_per_load)
        sim.max_wall_time_per_load = o.get("max_wall_time_per_load")
        return sim

    def _read(self):
        from granstat_dem.protocol import SimulationInterrupted  # the numba DEM: as above

        sim = self.simulation()
        interrupted = False
        try:
            snapshots = sim.run_protocol(self.options["loads"], settled=self.options.get("settled_snapshot", False))
        except SimulationInterrupted as stop:
            snapshots = stop.snapshots
            interrupted = True
            if not snapshots:
                raise KeyboardInterrupt from None
            warnings.warn(
                f"DEM run interrupted: keeping the {len(snapshots)} finished snapshot(s) of "
                f"{len(self.options['loads'])}",
                GranstatWarning,
                stacklevel=2,
            )
        return self._dataset(sim, snapshots, sim.positions[: len(snapshots)], interrupted)

    #: options that name a file (scenes resolve them from the scene's folder and hash the file),
    #: except for these keywords
    file_options = ("initial",)
    option_keywords = {"initial": INITIAL_PROTOCOLS}

    #: the option whose entries are the load steps: a scene runs (and resumes) them one by one
    #: through :meth:`iter_steps` (:class:`granstat.SteppedSource`), bit for bit as one
    #: uninterrupted :meth:`read` would.  A state is :meth:`Simulation.get_state`'s dict of
    #: arrays and scalars and ``load_index``, never a pickled object.
    steps_option = "loads"
    state_index_key = "load_index"

    def simulator(self):
        return self.simulation()

    def begin(self, sim) -> list:
        """Settle the pack under gravity before the first load.

        With ``settled_snapshot`` the settled pack's snapshot, taken before the piston is placed
        (:func:`granstat_dem.protocol.settled_snapshot`), is returned: it leads the first load's
        dataset (one dataset per load, as scenes step) and :meth:`read`'s.
        """
        sim.start_budget("settle")
        if self.options.get("settled_snapshot", False):
            from granstat_dem.protocol import settled_snapshot  # the numba DEM: as in _read

            return [settled_snapshot(sim)]
        sim.settle()
        return []

    def advance(self, sim, load):
        sim.start_budget(f"load {load:g} N")
        return sim.load_step(float(load))

    def dataset(self, sim, snapshots):
        return self._dataset(sim, snapshots, sim.positions[-len(snapshots):], False)

    def _dataset(self, sim, snapshots, positions, interrupted):
        positions = np.stack(positions)
        pack = sim.pack
        if positions.shape[-1] == 3:
            return self._dataset3d(sim, snapshots, positions, interrupted)
        particles = {
            "particle_id": np.arange(1, pack.n_particles + 1),
            "radius": pack.radius,
            "mass": pack.mass,
            "x": positions[:, :, 0],
            "y": np.zeros(pack.n_particles),
            "z": positions[:, :, 1],
            # every particle is a grain: the piston (a plate, or spheres: piston="spheres") is the top wall (-2)
            "particle_role": np.full(pack.n_particles, "grain"),
        }
        mat = pack.material
        attrs = {
            "material": mat.name,
            "youngs_modulus": mat.youngs_modulus,
            "poisson_ratio": mat.poisson_ratio,
            "density": mat.density,
            "friction": sim.friction,
            "restitution": sim.restitution,
            "base_dt": sim.timestep,  # s; each snapshot's variable dt is the step actually used
            "box_width": pack.width,
            "piston_mass": pack.piston_mass,
            "piston": pack.piston,
            "wall_youngs_modulus": pack.wall_material.youngs_modulus,
            "wall_poisson_ratio": pack.wall_material.poisson_ratio,
            "wall_friction": sim.wall_friction,
            "relaxation": sim.relaxation,
            "interrupted": int(interrupted),
            "geometry": "spheres in the vertical x-z plane (one particle deep), rotation about y",
            "spatial_axes": "x z",
            **_settle_attrs(sim),
        }
        return from_snapshots(snapshots, particles=particles, source=self.name,
                              source_options=self.options, attrs=attrs)

    def _dataset3d(self, sim, snapshots, positions, interrupted):
        """The dataset of a 3D run: positions x, y, z per snapshot, the column's geometry in the attributes."""
        pack = sim.pack
        particles = {"particle_id": np.arange(1, pack.n_particles + 1), "radius": pack.radius, "mass": pack.mass,
                     "x": positions[:, :, 0], "y": positions[:, :, 1], "z": positions[:, :, 2],
                     # every particle is a grain: the piston (a plate, or a grid of spheres) is the top wall (-2)
                     "particle_role": np.full(pack.n_particles, "grain")}
        mat = pack.material
        attrs = {
            "material": mat.name, "youngs_modulus": mat.youngs_modulus, "poisson_ratio": mat.poisson_ratio,
            "density": mat.density, "friction": sim.friction, "restitution": sim.restitution,
            "rolling_friction": sim.rolling_friction, "base_dt": sim.timestep,
            "box_width": float(pack.box[0]), "box_depth": float(pack.box[1]),
            "periodic": self.options.get("periodic", "none"), "piston_mass": pack.piston_mass, "piston": pack.piston,
            "wall_youngs_modulus": pack.wall_material.youngs_modulus,
            "wall_poisson_ratio": pack.wall_material.poisson_ratio, "wall_friction": sim.wall_friction,
            "wall_law": sim.wall_law,
            "relaxation": sim.relaxation, "interrupted": int(interrupted), "dimension": 3,
            "geometry": "spheres in a rectangular column (side walls x = 0, box_width and y = 0, box_depth unless "
                        "periodic; bottom z = 0), gravity along -z",
            "spatial_axes": "x y z",
            **_settle_attrs(sim),
        }
        return from_snapshots(snapshots, particles=particles, source=self.name, source_options=self.options,
                              attrs=attrs)
