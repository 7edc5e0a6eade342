"""The DEM's options, checked in one place: names, bounds and the refusals of bad values.

Every bound of an option is written once, in :data:`BOUNDS`; :func:`check`
applies it, and :func:`validate_options` checks a whole set of ``dem`` source
options (:class:`granstat_dem.source.DEMSource`) before anything is
allocated.  The builders and the simulation (:class:`granstat_dem.pack.Pack`,
:class:`granstat_dem.simulation.Simulation`), which can be used without the
source, refuse bad arguments through the same :func:`check`, so that a value
is accepted or refused alike whichever way it arrives.  A refusal is a
:class:`granstat.InputError` naming the option (its ``parameter``).

Importing this module is cheap (no numba, no NumPy).
"""

from __future__ import annotations

import math
import os
from dataclasses import dataclass

from granstat.errors import InputError
from granstat_dem.materials import get_material, rayleigh_timestep

__all__ = [
    "RELAXATION_MODES",
    "RELAXATION_MODES_2D",
    "PISTONS",
    "WALL_LAWS",
    "DIMENSIONS",
    "PERIODIC_SIDES",
    "DEFAULT_WIDTH_DIAMETERS",
    "check_periodic",
    "INITIAL_PROTOCOLS",
    "Bound",
    "BOUNDS",
    "check",
    "check_number",
    "check_integer",
    "check_boolean",
    "check_choice",
    "check_initial",
    "check_lattice_fits",
    "parse_loads",
    "memory_estimate",
    "available_memory",
    "validate_options",
]

#: ``relaxation``: Newton's equations with contact damping only, or with Cundall's local damping added
RELAXATION_MODES = ("dynamics", "quasistatic")
#: the 2D kernels also relax with the FIRE minimizer's velocity rule (:mod:`granstat_dem._kernels.fire`)
RELAXATION_MODES_2D = RELAXATION_MODES + ("fire",)
#: ``piston``: a flat rigid plate or a rigid row of spheres
PISTONS = ("plate", "spheres")
#: ``wall_law`` (3D): the flat walls' constants mixed from the grains' and the walls' materials as a pair's
#: (Hertz-Mindlin), or LAMMPS 29 Sep 2021's ``fix wall/gran granular hertz/material ... mindlin NULL`` ones
WALL_LAWS = ("hertz", "lammps")
#: ``dimension``: the paper's one-particle-deep bed in the x-z plane, or a 3D column
DIMENSIONS = (2, 3)
#: ``periodic`` (3D): which side boundaries are periodic instead of walls
PERIODIC_SIDES = ("none", "x", "y", "xy")
#: default ``width_diameters`` per dimension (a 2D box 30 diameters wide; a 3D column 10 x 10)
DEFAULT_WIDTH_DIAMETERS = {2: 30, 3: 10}
#: The most sites a layer of the 3D lattice may have (its sites are built whole: 24 B each, a few copies)
MAX_LAYER_SITES_3D = 10_000_000
#: ``initial`` keywords (anything else is a file: a LAMMPS data file or a granstat dataset)
INITIAL_PROTOCOLS = ("lattice", "poured")


@dataclass(frozen=True)
class Bound:
    """The interval a numeric option must lie in.

    ``minimum``/``maximum`` (None: unbounded) are inclusive unless
    ``strict_min``/``strict_max``; ``optional`` options also accept None
    (the default taken from a preset or computed).  Every bound is also
    finite.
    """

    minimum: float | None = None
    maximum: float | None = None
    strict_min: bool = False
    strict_max: bool = False
    optional: bool = False


#: The bounds of the numeric options, by name (units in :class:`granstat_dem.source.DEMSource`).
BOUNDS: dict[str, Bound] = {
    "friction": Bound(0.0, optional=True),
    "youngs_modulus": Bound(0.0, strict_min=True, optional=True),
    "restitution": Bound(0.0, 1.0, strict_min=True, optional=True),
    "tangential_damping": Bound(0.0),
    "timestep": Bound(0.0, strict_min=True, optional=True),
    "safety_factor": Bound(0.0, strict_min=True),
    "contact_safety": Bound(0.0, strict_min=True),
    "ke_threshold": Bound(0.0, strict_min=True),
    "balance_tolerance": Bound(0.0, strict_min=True),
    "vacancy_fraction": Bound(0.0, 0.9, strict_max=True),
    "size_spread": Bound(0.0, 0.5, strict_max=True),
    "initial_speed": Bound(0.0),
    "width_diameters": Bound(2.0, 1e6),  # a box a million diameters wide (a row of the lattice: 8 MB)
    "lattice_spacing": Bound(1.0, 10.0, strict_max=True),
    "wall_youngs_modulus": Bound(0.0, strict_min=True, optional=True),
    "wall_poisson_ratio": Bound(-1.0, 0.5, strict_min=True, optional=True),
    "wall_friction": Bound(0.0, optional=True),
    "load_ramp": Bound(0.0),
    "piston_mass": Bound(0.0, strict_min=True, optional=True),
    "local_damping": Bound(0.0, 1.0, strict_max=True),
    "max_time_per_load": Bound(0.0, strict_min=True),
    "max_wall_time_per_load": Bound(0.0, strict_min=True, optional=True),
    "poisson_ratio": Bound(-1.0, 0.5, strict_min=True, strict_max=True, optional=True),
    "density": Bound(0.0, strict_min=True, optional=True),
    "lattice_jitter": Bound(0.0, 0.5),
    "rolling_friction": Bound(0.0),
}


def check_number(value, name: str, bound: Bound = Bound()) -> float | None:
    """``value`` as a finite float inside ``bound``; InputError naming ``name`` otherwise.

    A boolean is refused (``true`` is not 1: a TOML or ``--option`` typo);
    None passes only for an optional bound.
    """
    if value is None and bound.optional:
        return None
    if isinstance(value, bool):
        raise InputError(f"{name} must be a number, got {value!r}", parameter=name)
    try:
        number = float(value)
    except (TypeError, ValueError):
        raise InputError(f"{name} must be a number, got {value!r}", parameter=name) from None
    if not math.isfinite(number):
        raise InputError(f"{name} must be finite, got {value!r}", parameter=name)
    low, high = bound.minimum, bound.maximum
    if low is not None and (number < low or (bound.strict_min and number == low)):
        raise InputError(f"{name} must be {'>' if bound.strict_min else '>='} {low:g}, got {value!r}",
                         parameter=name)
    if high is not None and (number > high or (bound.strict_max and number == high)):
        raise InputError(f"{name} must be {'<' if bound.strict_max else '<='} {high:g}, got {value!r}",
                         parameter=name)
    return number


def check(name: str, value) -> float | None:
    """``value`` of the numeric option ``name``, checked against :data:`BOUNDS`."""
    return check_number(value, name, BOUNDS[name])


def check_integer(value, name: str, *, minimum: int) -> int:
    """``value`` as an int >= ``minimum`` (a whole float such as 1e3 is accepted, a boolean is not)."""
    if isinstance(value, bool):
        raise InputError(f"{name} must be an integer, got {value!r}", parameter=name)
    try:
        number = float(value)
        integer = int(number)
    except (TypeError, ValueError, OverflowError):
        raise InputError(f"{name} must be an integer, got {value!r}", parameter=name) from None
    if integer != number or integer < minimum:
        raise InputError(f"{name} must be an integer >= {minimum}, got {value!r}", parameter=name)
    return integer


def check_boolean(value, name: str) -> bool:
    """``value`` as a bool; the strings 1/true/yes/on and 0/false/no/off, the numbers 0 and 1, and None (false)
    are accepted too; any other number (``-1``, ``0.999``: what ``--option KEY=-1`` gives) is refused."""
    if isinstance(value, str):
        text = value.strip().lower()
        if text in ("1", "true", "yes", "on"):
            return True
        if text in ("0", "false", "no", "off"):
            return False
        raise InputError(f"{name} must be true or false, got {value!r}", parameter=name)
    if value is None:
        return False
    try:
        if value == bool(value):  # True, False, numpy's bools, 0, 1, 0.0, 1.0
            return bool(value)
    except (TypeError, ValueError):  # an array, or what has no truth value
        pass
    raise InputError(f"{name} must be true or false, got {value!r}", parameter=name)


def check_choice(value, name: str, choices) -> str:
    """``value`` if it is one of ``choices``; InputError listing them otherwise."""
    if value not in choices:
        raise InputError(f"unknown {name} {value!r}; available: {', '.join(choices)}", parameter=name)
    return value


def check_initial(value) -> str:
    """``"lattice"``, ``"poured"`` or the absolute path of an existing file; InputError otherwise."""
    if value is None:
        return "lattice"
    if isinstance(value, os.PathLike):
        value = os.fspath(value)
    if not isinstance(value, str):
        raise InputError(f"initial must be 'lattice', 'poured' or a file path, got {value!r}", parameter="initial")
    if value in INITIAL_PROTOCOLS:
        return value
    if not os.path.isfile(value):
        raise InputError(f"initial {value!r} is neither 'lattice', 'poured' nor an existing file (a LAMMPS data "
                         f"file or a granstat dataset)", file=value, parameter="initial")
    return os.path.abspath(value)


def check_periodic(value) -> tuple[bool, bool]:
    """``periodic`` ("none", "x", "y", "xy", or None / False for none) as (periodic in x, periodic in y)."""
    if value is None or value is False:
        value = "none"
    if value is True:
        value = "xy"
    text = str(value).strip().lower()
    check_choice(text, "periodic", PERIODIC_SIDES)
    return ("x" in text, "y" in text)


def check_lattice_fits(lattice_spacing: float, width_diameters: float) -> None:
    """A box ``width_diameters`` wide must hold at least 2 lattice sites ``lattice_spacing`` apart."""
    if lattice_spacing + 1.0 > width_diameters:
        raise InputError(f"lattice_spacing {lattice_spacing:g} leaves fewer than 2 sites in a box "
                         f"{width_diameters:g} diameters wide", parameter="lattice_spacing")


def parse_loads(loads) -> list[float]:
    """The load steps (N) as a non-empty list of finite floats >= 0 (a string: comma separated; a number: one load)."""
    if isinstance(loads, (int, float)) and not isinstance(loads, bool):
        loads = [loads]  # ``--option loads=490`` arrives as a number
    if isinstance(loads, str):
        try:
            loads = [float(x) for x in loads.replace(";", ",").split(",") if x.strip()]
        except ValueError:
            raise InputError(f"loads must be numbers separated by commas, got {loads!r}",
                             parameter="loads") from None
    try:
        loads = [float(x) for x in loads]
    except (TypeError, ValueError):
        raise InputError(f"loads must be a sequence of numbers (N), got {loads!r}", parameter="loads") from None
    if not loads:
        raise InputError("loads must hold at least one load (N)", parameter="loads")
    for x in loads:
        if not math.isfinite(x) or x < 0:
            raise InputError(f"loads must be finite and >= 0 N, got {x!r}", parameter="loads")
    return loads


def available_memory() -> int | None:
    """Bytes of memory available to a new allocation (Linux MemAvailable), or None if unknown."""
    try:
        with open("/proc/meminfo", encoding="ascii") as handle:
            for line in handle:
                if line.startswith("MemAvailable:"):
                    return int(line.split()[1]) * 1024
    except (OSError, ValueError, IndexError):
        pass
    try:
        return int(os.sysconf("SC_AVPHYS_PAGES")) * int(os.sysconf("SC_PAGE_SIZE"))
    except (ValueError, OSError, AttributeError):
        return None


def memory_estimate(particles: int, snapshots: int, dimension: int = 2) -> int:
    """Bytes a run of ``particles`` spheres and ``snapshots`` load steps needs (an estimate), linear in N.

    2D, per particle: the state arrays of :class:`granstat_dem.simulation.Simulation` (~232 B),
    the neighbour list at its initial capacity of 8 pairs per particle grown once by 1.5
    (5 arrays of 8 B: ~480 B), the lattice set-up (~150 B); per snapshot the positions
    (16 B) and about 3 contacts of 9 values, twice (the dataset is assembled from them).

    3D (:class:`granstat_dem.simulation3d.Simulation3D`), per particle: six (N, 3) state arrays
    and four (N,) ones (176 B), the cell list (40 B), the list's two row starts and the flat
    walls' candidates (24 B), 9 wall columns of a normal force and a displacement vector
    (288 B), the neighbour list at its initial capacity of 8 entries of 96 B (j twice, the normal
    force, the displacement vector twice, R* and m*, a scratch value: 768 B; a 3D half list holds
    3-4 entries a sphere with the default skin, so it does not grow), the pack's positions,
    radii and masses (40 B): 1336 B; per snapshot the positions (24 B) and 2.5 contacts of 14
    values (280 B), kept and copied once more into the dataset (x 2).  Against the arrays
    measured (``tests/plugins/dem/test_dem3d_memory.py``, settled packs of 300-1500 spheres
    with 2.46 contacts a sphere: the simulation's arrays, the snapshots and the dataset) it
    is within 10 %.
    """
    if dimension == 3:
        per_particle = 176 + 40 + 24 + 288 + 8 * 96 + 40 + snapshots * 2 * (24 + int(2.5 * 14 * 8))
        return int(particles) * per_particle
    per_particle = 232 + int(8 * 1.5 * 5 * 8) + 150 + snapshots * (16 + 2 * 3 * 9 * 8)
    return int(particles) * per_particle


def _check_memory(particles: int, snapshots: int, dimension: int = 2) -> None:
    needed = memory_estimate(particles, snapshots, dimension)
    available = available_memory()
    if available is not None and needed > available:
        raise InputError(f"{particles} particles need about {needed / 2**30:.3g} GiB of memory; "
                         f"{available / 2**30:.3g} GiB are available", parameter="particles")


def _check_steps_per_load(options: dict, preset) -> None:
    """Refuse a run whose ``max_time_per_load`` needs more than ``max_steps_per_load`` steps at its time step."""
    timestep = options["timestep"]
    material = preset.with_options(youngs_modulus=options["youngs_modulus"], friction=options["friction"],
                                   restitution=options["restitution"], poisson_ratio=options.get("poisson_ratio"),
                                   density=options.get("density"))
    culprit = "timestep"
    if timestep is None:
        rmin = 0.5 * material.diameter * (1.0 - options["size_spread"])
        dt = options["safety_factor"] * rayleigh_timestep(rmin, material.density, material.youngs_modulus,
                                                          material.poisson_ratio)
        culprit, cause = _time_step_cause(options, material, preset, dt)
    else:
        dt = timestep
        cause = f"timestep = {dt:.3g} s"
    limit = options["max_steps_per_load"]
    ramp = options.get("load_ramp") or 0.0
    implied = ramp / dt if dt > 0 else math.inf
    if not implied <= limit:  # the ramp of one load alone (ramp_load runs it inside the load's budget)
        raise InputError(f"{cause}: load_ramp = {ramp:g} s would take {implied:.3g} steps, more than "
                         f"max_steps_per_load = {limit}: the ramp of one load must fit in the budget of a load "
                         f"step; lower load_ramp (it is a time in s) or raise max_steps_per_load",
                         parameter="load_ramp")
    implied = options["max_time_per_load"] / dt if dt > 0 else math.inf
    if not implied <= limit:
        parameter = culprit or "max_time_per_load"
        raise InputError(f"{cause}: max_time_per_load = {options['max_time_per_load']:g} s would take "
                         f"{implied:.3g} steps per load, more than max_steps_per_load = {limit}; check the "
                         f"value, or lower max_time_per_load or raise max_steps_per_load", parameter=parameter)


def _time_step_cause(options: dict, material, preset, dt: float) -> tuple[str | None, str]:
    """Of the options given, the one that moved the Rayleigh-bound time step ``dt`` most from the preset's, in words.

    ``safety_factor x pi R sqrt(rho / G) / (0.1631 nu + 0.8766)``: a density
    moves it by ``sqrt(rho / rho_0)``, a Young's modulus by ``sqrt(E_0 / E)``,
    the safety factor by ``s / 0.5``.  ``(None, ...)`` when none of them was
    given (then the budget itself is what to change).
    """
    moved = {}
    if options.get("density") is not None:
        moved["density"] = (math.sqrt(material.density / preset.density),
                            f"density = {material.density:.3g} kg/m^3 (the {preset.name} preset's is "
                            f"{preset.density:.3g} kg/m^3)")
    if options.get("youngs_modulus") is not None:
        moved["youngs_modulus"] = (math.sqrt(preset.youngs_modulus / material.youngs_modulus),
                                   f"youngs_modulus = {material.youngs_modulus:.3g} Pa (the {preset.name} "
                                   f"preset's is {preset.youngs_modulus:.3g} Pa)")
    if options["safety_factor"] != 0.5:
        moved["safety_factor"] = (options["safety_factor"] / 0.5,
                                  f"safety_factor = {options['safety_factor']:.3g} (default 0.5)")
    if not moved:
        return None, f"the {preset.name} preset's time step of {dt:.3g} s"
    name = max(moved, key=lambda key: abs(math.log(moved[key][0])) if moved[key][0] > 0 else math.inf)
    return name, f"{moved[name][1]} gives a time step of {dt:.3g} s"


def validate_options(**options) -> dict:
    """Every option of the ``dem`` source checked and normalised; InputError naming the first bad one.

    Takes the keyword arguments of :class:`granstat_dem.source.DEMSource`
    (all of them) and returns them in canonical form: the preset's name, the
    loads as a list of floats (the preset's when None), integers as int,
    numbers as float (a whole ``width_diameters`` as int), ``initial`` as a
    keyword or an absolute path, ``progress`` as a bool.  Beyond the bounds
    of :data:`BOUNDS` it refuses a run that would not fit in the available
    memory (:func:`memory_estimate`) and one whose ``max_time_per_load``
    needs more than ``max_steps_per_load`` steps at its time step.
    """
    o = dict(options)
    preset = get_material(o["material"])
    o["material"] = preset.name
    if isinstance(o.get("dimension"), str) and o["dimension"].strip() in ("2", "3"):
        o["dimension"] = int(o["dimension"])
    o["dimension"] = check_integer(o.get("dimension", 2), "dimension", minimum=2)
    if o["dimension"] not in DIMENSIONS:
        raise InputError(f"dimension must be 2 or 3, got {o['dimension']!r}", parameter="dimension")
    if o.get("width_diameters") is None:
        o["width_diameters"] = DEFAULT_WIDTH_DIAMETERS[o["dimension"]]
    periodic = check_periodic(o.get("periodic"))
    if o["dimension"] == 2 and any(periodic):
        raise InputError("periodic side boundaries need dimension = 3", parameter="periodic")
    o["periodic"] = "".join(a for a, p in zip("xy", periodic) if p) or "none"
    o["settled_snapshot"] = check_boolean(o.get("settled_snapshot", False), "settled_snapshot")
    if o["dimension"] == 2 and o.get("rolling_friction", 0.0):
        raise InputError("rolling_friction needs dimension = 3 (the 2D kernels have none)",
                         parameter="rolling_friction")
    o["loads"] = parse_loads(preset.loads if o["loads"] is None else o["loads"])
    o["particles"] = check_integer(o["particles"], "particles", minimum=1)
    o["seed"] = check_integer(o["seed"], "seed", minimum=0)
    o["relaxation"] = check_choice(o["relaxation"], "relaxation",
                                   RELAXATION_MODES_2D if o["dimension"] == 2 else RELAXATION_MODES)
    o["piston"] = check_choice(o["piston"], "piston", PISTONS)
    o["wall_law"] = check_choice(o.get("wall_law", "hertz"), "wall_law", WALL_LAWS)
    if o["dimension"] == 2 and o["wall_law"] != "hertz":
        raise InputError("wall_law = 'lammps' needs dimension = 3 (the 2D kernels mix the materials)",
                         parameter="wall_law")
    for name in BOUNDS:
        if name in o:
            o[name] = check(name, o[name])
    if o["width_diameters"] == int(o["width_diameters"]):
        o["width_diameters"] = int(o["width_diameters"])
    if o["dimension"] == 2:
        check_lattice_fits(o["lattice_spacing"], o["width_diameters"])
    elif o["lattice_spacing"] > o["width_diameters"]:
        raise InputError(f"lattice_spacing {o['lattice_spacing']:g} leaves no site in a column "
                         f"{o['width_diameters']:g} diameters wide", parameter="lattice_spacing")
    elif (o["width_diameters"] / o["lattice_spacing"]) ** 2 > MAX_LAYER_SITES_3D:
        raise InputError(f"a 3D column {o['width_diameters']:g} diameters wide has layers of about "
                         f"{(o['width_diameters'] / o['lattice_spacing']) ** 2:.3g} lattice sites, more than "
                         f"{MAX_LAYER_SITES_3D:.0e}: at most {math.sqrt(MAX_LAYER_SITES_3D):.0f} spacings wide",
                         parameter="width_diameters")
    o["initial"] = check_initial(o["initial"])
    o["max_steps_per_load"] = check_integer(o["max_steps_per_load"], "max_steps_per_load", minimum=1)
    o["progress"] = check_boolean(o["progress"], "progress")
    _check_memory(o["particles"], len(o["loads"]) + int(o["settled_snapshot"]), o["dimension"])
    _check_steps_per_load(o, preset)
    return o
