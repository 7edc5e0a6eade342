"""When a DEM run must slow down or stop: the contact time-step bound, instabilities, budgets.

Stability: the time step is ``safety_factor`` times the Rayleigh time
``pi R sqrt(rho/G) / (0.1631 nu + 0.8766)`` unless given, and never more
than ``contact_safety / omega_max`` of the most deformed contact
(:func:`contact_timestep`: the Hertz stiffness grows with the overlap; this
matters for soft, strongly deformed particles such as the elastomer).  A run
whose relative overlap exceeds ``max_relative_overlap`` or whose kinetic
energy exceeds twice all the energy ever put in raises
:class:`granstat.InputError` naming the option most likely at fault
(:func:`instability_cause`: ``timestep``, ``safety_factor``, ``youngs_modulus``,
``loads``, ``initial_speed``...)
and produces no snapshot.

Budgets (LAMMPS users know them as ``fix halt``): a settle or load step that
takes more than ``max_steps_per_load`` steps or ``max_wall_time_per_load``
seconds of wall-clock time is stopped (:func:`check_budget`).
"""

from __future__ import annotations

import math
import time

import numpy as np

from granstat.errors import InputError
from granstat_dem import _kernels as K
from granstat_dem import contacts
from granstat_dem import contacts3d
from granstat_dem import materials

__all__ = ["contact_timestep", "instability_cause", "unstable_error", "check_budget"]


def contact_timestep(sim, relative_overlap: float) -> float:
    """``contact_safety / omega_max`` (s) for contacts of the given relative overlap.

    omega_max is the largest of the normal (``2 E* a / m*``) and the
    tangential-rotational (``3.5 * 8 G* a / m*``) contact frequencies of
    the smallest particle of ``sim``, for pairs (m* = m/2, R* = r/2) and walls
    (m* = m, R* = r), with ``a = sqrt(R* delta)`` and
    ``delta = relative_overlap * 2 r``.  The Rayleigh criterion ignores
    that Hertz contacts stiffen as they deform (a ~ delta^(1/2)); soft
    particles deformed by several percent need this bound.  ``inf`` for no overlap.
    """
    if relative_overlap <= 0:
        return math.inf
    r = float(sim.radius.min())
    m = float(sim.mass.min())
    delta = relative_overlap * 2.0 * r
    p = sim.params
    omega2 = 0.0
    for estar, gstar, reff, meff in ((p[K.P_EPP], p[K.P_GPP], 0.5 * r, 0.5 * m),
                                     (p[K.P_EPW], p[K.P_GPW], r, m)):
        a = math.sqrt(reff * delta)
        omega2 = max(omega2, 2.0 * estar * a / meff)
        if sim.frictional:
            omega2 = max(omega2, 3.5 * 8.0 * gstar * a / meff)
    if not omega2 > 0.0:  # no frequency (it underflowed: a density or mass beyond any material's): no bound
        return math.inf
    return sim.contact_safety / math.sqrt(omega2)


#: The bodies of :func:`wall_overlaps`' columns, 2D (left, right, bottom, piston) and 3D (then front, back).
_WALL_NAMES = ("the left wall", "the right wall", "the bottom wall", "the piston", "the front wall", "the back wall")


def deepest_overlap(sim) -> tuple[float, str, int] | None:
    """The deepest contact of ``sim`` now: ``(relative overlap, the body it is with, particle row)``, or None.

    Relative as the kernel's bound: ``delta / (r_i + r_j)`` for a pair, ``delta / (2 r)`` for a wall
    (the piston plate and the piston spheres included).  None when nothing overlaps or the state is not
    finite (an exploded pack).
    """
    best: tuple[float, str, int] | None = None
    module = contacts3d if np.ndim(sim.pos) == 2 and np.shape(sim.pos)[1] == 3 else contacts
    try:
        _, i, j, delta, _ = module.overlapping_pairs(sim)
        if len(delta):
            rel = delta / (sim.radius[i] + sim.radius[j])
            k = int(np.nanargmax(rel)) if np.isfinite(rel).any() else -1
            if k >= 0:
                best = (float(rel[k]), f"particle {int(j[k])}", int(i[k]))
        walls = module.wall_overlaps(sim)
        rel = 0.5 * walls / sim.radius[:, None]
        rel[~np.isfinite(rel)] = -1.0
        row, col = np.unravel_index(int(np.argmax(rel)), rel.shape)
        if rel[row, col] > 0 and (best is None or rel[row, col] > best[0]):
            best = (float(rel[row, col]), _WALL_NAMES[col], int(row))
        rows, _, d, _ = module.piston_sphere_contacts(sim)  # none without a piston of spheres
        if len(d):
            rel = 0.5 * d / sim.radius[rows]
            k = int(np.argmax(rel))
            if best is None or rel[k] > best[0]:
                best = (float(rel[k]), "the piston", int(rows[k]))
    except (ValueError, IndexError, FloatingPointError):
        return None
    return best if best is not None and math.isfinite(best[0]) and best[0] > 0 else None


def _overlap_cause(sim, dt: float) -> tuple[str, str] | None:
    """An overlap past the bound, with which body, and the option behind it; None if there is none."""
    found = deepest_overlap(sim)
    bound = float(sim.params[K.P_OVERLAP])
    if found is None or found[0] <= bound:
        return None
    rel, body, row = found
    what = f"particle {row} overlaps {body} by {rel:.3g} of its size (bound max_relative_overlap = {bound:.3g})"
    mat = sim.pack.material
    if body in _WALL_NAMES:  # the side walls, the bottom and the piston: bodies of the wall material
        wall_e = getattr(getattr(sim.pack, "wall_material", None), "youngs_modulus", None)
        if wall_e is not None and wall_e < 1e-2 * mat.youngs_modulus:
            return (f"{what}: the wall is soft (wall_youngs_modulus = {wall_e:.3g} Pa, the particles' "
                    f"{mat.youngs_modulus:.3g} Pa): the particles sink into it; raise wall_youngs_modulus",
                    "wall_youngs_modulus")
    weight = float(np.sum(sim.mass)) * float(sim.params[K.P_GRAVITY])
    pmass = float(sim.wall[K.W_PMASS])
    piston_weight = pmass * float(sim.params[K.P_GRAVITY])
    load = float(sim.wall[K.W_LOAD])
    if sim.wall[K.W_PFREE] > 0.5 and piston_weight > max(10.0 * weight, load):
        return (f"{what}: the piston's weight ({pmass:.3g} kg, {piston_weight:.3g} N) is far above the "
                f"pack's ({weight:.3g} N) and the load ({load:g} N); lower piston_mass", "piston_mass")
    if body == "the piston":
        try:
            preset = materials.get_material(mat.name)
            top = max([float(x) for x in preset.loads] + [0.0])
        except Exception:  # a material that is not a preset
            preset, top = None, 0.0
        beyond = (f" (far above the {preset.name} preset's range, up to {top:g} N)"
                  if preset is not None and top > 0 and load > 100 * top else "")
        if preset is not None and not beyond and mat.youngs_modulus < 1e-2 * preset.youngs_modulus:
            return (f"{what}: youngs_modulus = {mat.youngs_modulus:.3g} Pa, far below the {preset.name} preset's "
                    f"{preset.youngs_modulus:.3g} Pa, is too soft for the load {load:g} N, which is in the "
                    f"preset's range (up to {top:g} N); raise youngs_modulus or lower the load", "youngs_modulus")
        return (f"{what}: the load {load:g} N{beyond} presses the piston deeper than the contact law can "
                f"follow; lower the load or raise youngs_modulus", "loads")
    return None


def instability_cause(sim) -> tuple[str, str]:
    """What most likely made ``sim`` unstable, in words, and the option to change.

    In order: a time step set above the stability limit; an overlap past
    ``max_relative_overlap``, naming the particle and the body (a particle, a
    wall, the piston) and what drives it (a soft wall, a heavy piston, the
    load, a Young's modulus too soft for a load in the preset's range); a
    Young's modulus, a density or a load far outside the preset's; a
    ``safety_factor`` above the stability limit (the contacts' bound caps the
    step only once they overlap); a free piston far
    lighter than a sphere; a tangential damping far above LAMMPS's; initial
    velocities whose head-on Hertz impact overlaps past the bound
    (:func:`_impact_overlap`); else the time step, said to be above the bound
    only where it is.
    """
    dt = sim.current_timestep
    limit = 0.5 * sim.rayleigh_time
    if sim.timestep_given and dt > limit:
        return (f"The time step {dt:.3g} s you set is above the stability limit: the Rayleigh time is "
                f"{sim.rayleigh_time:.3g} s, use a time step below ~{limit:.3g} s", "timestep")
    with np.errstate(all="ignore"):
        overlap = _overlap_cause(sim, dt)
    if overlap is not None:
        return overlap
    mat = sim.pack.material
    try:
        preset = materials.get_material(mat.name)
    except Exception:  # a material that is not a preset: nothing to compare with
        preset = None
    if preset is not None:
        ratio = mat.youngs_modulus / preset.youngs_modulus
        if not 1e-2 <= ratio <= 1e2:
            return (f"youngs_modulus = {mat.youngs_modulus:.3g} Pa is far outside the {preset.name} preset's "
                    f"{preset.youngs_modulus:.3g} Pa (x{ratio:.3g}): the pack deforms beyond what the contact "
                    f"law and the time step ({dt:.3g} s) can follow", "youngs_modulus")
        ratio = mat.density / preset.density
        if not 1e-2 <= ratio <= 1e2:
            return (f"density = {mat.density:.3g} kg/m^3 is far outside the {preset.name} preset's "
                    f"{preset.density:.3g} kg/m^3 (x{ratio:.3g}): the spheres' weight and inertia are beyond what "
                    f"the contact law and the time step ({dt:.3g} s) can follow", "density")
        load = float(sim.wall[K.W_LOAD])
        top = max([float(x) for x in preset.loads] + [0.0])
        if top > 0 and load > 100 * top:
            return (f"the load {load:g} N is far above the {preset.name} preset's range (up to {top:g} N): "
                    f"the particles overlap beyond what the contact law can follow", "loads")
    if not sim.timestep_given and sim.timestep > limit * (1.0 + 1e-9):
        factor = sim.timestep / sim.rayleigh_time
        return (f"The time step {sim.timestep:.3g} s (safety_factor = {factor:.3g} times the Rayleigh time "
                f"{sim.rayleigh_time:.3g} s) is above the stability limit of ~0.5 of it; the contacts' own bound "
                f"(contact_safety) caps it only once they overlap: lower safety_factor", "safety_factor")
    pmass = float(sim.wall[K.W_PMASS])
    if sim.wall[K.W_PFREE] > 0.5 and pmass < 1e-3 * float(sim.mass.min()):
        return (f"the piston's mass {pmass:.3g} kg is far below a sphere's ({float(sim.mass.min()):.3g} kg): its "
                f"contacts vibrate faster than the time step {dt:.3g} s can follow; raise piston_mass (default: "
                f"a layer of spheres)", "piston_mass")
    tdamp = float(sim.params[K.P_TDAMP])
    if tdamp > 100.0:
        return (f"tangential_damping = {tdamp:.3g} (eta_t / eta_n; LAMMPS's mindlin default is 1) damps the "
                f"tangential springs faster than the time step {dt:.3g} s can follow; lower tangential_damping",
                "tangential_damping")
    impact = _impact_overlap(sim)
    bound = float(sim.params[K.P_OVERLAP])
    if impact is not None and impact[0] > bound:
        return (f"the initial velocities (up to {impact[1]:.3g} m/s) make spheres collide head-on with a Hertz "
                f"overlap of {impact[0]:.3g} of their size (bound max_relative_overlap = {bound:.3g}); lower "
                f"initial_speed", "initial_speed")
    parameter = "timestep" if sim.timestep_given else "safety_factor"
    if dt > limit:
        return (f"The time step {dt:.3g} s is above the stability limit; the Rayleigh time is "
                f"{sim.rayleigh_time:.3g} s, use a time step below ~0.5 of it", parameter)
    return (f"no option stands out: the time step {dt:.3g} s is {dt / sim.rayleigh_time:.3g} of the Rayleigh time "
            f"{sim.rayleigh_time:.3g} s (the bound is ~0.5); lower {parameter} or contact_safety, or check the "
            f"options that put energy into the pack (loads, piston_mass, initial_speed)", parameter)


def _impact_overlap(sim) -> tuple[float, float] | None:
    """The relative overlap ``delta / (2 r)`` of a head-on Hertz impact at twice the largest initial speed, and that speed.

    Two of the smallest spheres meeting at ``v = 2 max |v_0|`` (the pack's initial
    velocities) compress to ``delta = (15 m* v^2 / (16 E* sqrt(R*)))^(2/5)``
    (Hertz's impact, no damping), ``m* = m/2``, ``R* = r/2`` and the pairs' ``E*``.
    None when the pack started at rest.
    """
    velocity = getattr(sim.pack, "velocity", None)
    if velocity is None or not np.size(velocity):
        return None
    with np.errstate(all="ignore"):
        speed = float(np.max(np.sqrt(np.sum(np.square(np.asarray(velocity, dtype=np.float64)), axis=-1))))
    estar = float(sim.params[K.P_EPP])
    if speed == math.inf or (math.isnan(speed) and not np.isfinite(velocity).all()):
        return math.inf, speed  # velocities beyond any float: any impact overlaps past the bound
    if not (math.isfinite(speed) and speed > 0 and estar > 0):
        return None
    r = float(sim.radius.min())
    m = float(sim.mass.min())
    delta = (15.0 * 0.5 * m * (2.0 * speed) ** 2 / (16.0 * estar * math.sqrt(0.5 * r))) ** 0.4
    return delta / (2.0 * r), speed


def unstable_error(sim, what: str) -> InputError:
    """The InputError of a run that became unstable (``what``: the symptom), naming the likely cause."""
    cause, parameter = instability_cause(sim)
    return InputError(
        f"the DEM run became unstable at step {sim.step_count} (t = {sim.time:.4g} s): {what}. "
        f"{cause} (no snapshot of the exploded pack is kept)",
        parameter=parameter,
    )


def check_budget(sim, label: str, step0: int, clock0: float | None) -> None:
    """Stop ``sim`` (InputError) when the step begun at ``step0`` (``time.monotonic()`` ``clock0``) is over budget.

    The budgets are ``sim.max_steps_per_load`` steps and
    ``sim.max_wall_time_per_load`` seconds of wall-clock time (None: no bound).
    """
    used = int(sim.step_count) - int(step0)
    limit = sim.max_steps_per_load
    where = (f"at step {sim.step_count} (t = {sim.time:.4g} s, time step {sim.current_timestep:.3g} s, "
             f"Rayleigh time {sim.rayleigh_time:.3g} s)")
    if limit is not None and used >= limit:
        raise InputError(
            f"DEM {label} stopped: {used} steps without reaching the static criterion, the budget of "
            f"max_steps_per_load = {limit} {where}; raise max_steps_per_load, lower max_time_per_load, "
            f"or check youngs_modulus and timestep", parameter="max_steps_per_load")
    wall = sim.max_wall_time_per_load
    if wall is not None and clock0 is not None and used > 0 and time.monotonic() - clock0 > wall:
        raise InputError(
            f"DEM {label} stopped: more than max_wall_time_per_load = {wall:g} s of wall-clock time "
            f"({used} steps) {where}; raise max_wall_time_per_load, or check youngs_modulus and timestep",
            parameter="max_wall_time_per_load")
