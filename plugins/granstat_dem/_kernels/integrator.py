"""The time integrator of the DEM kernels: velocity Verlet with Cundall's local damping.

Integration: velocity Verlet (kick, drift, force, kick) with time step dt; in
the quasi-static mode Cundall's local non-viscous damping replaces the net
force component ``F`` by ``F - c |F| sign(v)`` (0 <= c < 1).
Each step: first kick and drift of the particles (and rotation with
friction) and of a free piston, a neighbour-list rebuild when a particle has
moved more than 0.4 skin since the last one, the forces
(:func:`granstat_dem._kernels.contact_law.compute_forces_work`), the second kick;
with a FIRE state (``relaxation = "fire"``) FIRE's velocity rule and its own
time step (:mod:`granstat_dem._kernels.fire`).
"""

import numpy as np
from numba import njit

from granstat_dem._kernels.contact_law import BLOCK, N_ROWS, compute_forces_work
from granstat_dem._kernels.fire import F_DT, F_ELAPSED, fire_begin, fire_velocities
from granstat_dem._kernels.layout import (
    D_GRAV_WORK, D_KE, D_KE_MAX, D_OVERLAP_MAX, D_REBUILDS, D_STEPS, NEED_CAPACITY, OK, P_DT, P_GRAVITY,
    P_LOCAL, P_OVERLAP, P_SKIN, UNSTABLE, W_LOAD, W_PFORCE, W_PFREE, W_PISTON, W_PMASS, W_PVEL, W_PWORK,
)
from granstat_dem._kernels.neighbours import rebuild

__all__ = ["cundall_damped", "write_diagnostics", "run"]


@njit(cache=True, inline="always")
def cundall_damped(acceleration, velocity, local):
    """One component of an acceleration under Cundall's local non-viscous damping.

    Returns ``a - c |a| sign(v)`` for the component ``a`` (m/s^2 or rad/s^2)
    of a body moving at ``v`` (m/s or rad/s) along it, ``c = local``
    (0 <= c < 1): the damping opposes the motion and vanishes with the net
    force.  ``a`` itself when ``c = 0`` or ``v = 0``.
    """
    if local > 0.0:
        if velocity > 0.0:
            return acceleration - local * abs(acceleration)
        if velocity < 0.0:
            return acceleration + local * abs(acceleration)
    return acceleration


@njit(cache=True, inline="always")
def write_diagnostics(diag, steps, ke_max, ke, overlap_max, rebuilds, gravity_work):
    """Fill the ``diag`` output of :func:`run` (indices ``D_*``): steps, energies (J), overlap, rebuilds."""
    diag[D_STEPS] = steps
    diag[D_KE_MAX] = ke_max
    diag[D_KE] = ke
    diag[D_OVERLAP_MAX] = overlap_max
    diag[D_REBUILDS] = rebuilds
    diag[D_GRAV_WORK] = gravity_work



@njit(cache=True)
def run(nsteps, pos, vel, omega, force, torque, radius, mass, inv_mass, inv_inertia, params, wall,
        nbr_start, nbr_j, tangential_pair, normal_pair, tangential_wall, normal_wall,
        tmp_start, tmp_j, tmp_t, cell_head, cell_next, pos_ref, diag, piston_x, fire=None):
    """Advance ``nsteps`` velocity-Verlet steps; ``force``/``torque`` must hold F(t) on entry.

    With a ``fire`` state array (:mod:`granstat_dem._kernels.fire`) each step ends with
    FIRE's velocity rule (:func:`~granstat_dem._kernels.fire.fire_velocities`); with None
    (numba compiles that version apart) the steps are plain velocity Verlet with Cundall's damping.

    Returns a status: ``OK``; ``NEED_CAPACITY`` (the neighbour list needs more
    room: the state is at a step boundary, enlarge ``nbr_j``/``tmp_*`` and call
    again); ``UNSTABLE`` (a relative overlap above ``params[P_OVERLAP]`` or a
    non-finite energy: the time step is too large).  ``diag`` receives the
    steps done, the maximum and final kinetic energy (J, particles and piston),
    the maximum relative overlap, the number of rebuilds and the work of
    gravity on the particles (J).
    """
    n = pos.shape[0]
    dt = params[P_DT]
    half = 0.5 * dt
    dt_bound = dt
    if fire is not None:
        fire_begin(dt_bound, fire)
    g = params[P_GRAVITY]
    local = params[P_LOCAL]
    bound = params[P_OVERLAP]
    trigger = 0.4 * params[P_SKIN]
    trigger2 = trigger * trigger
    pfree = wall[W_PFREE] > 0.5
    pmass = wall[W_PMASS]
    ke_max = 0.0
    ke = 0.0
    rel_seen = 0.0
    rebuilds = 0
    grav_work = 0.0
    need_rebuild = False
    diag[D_STEPS] = 0.0
    work = np.empty(N_ROWS * BLOCK)  # the pair law's work arrays (compute_forces_work), once for all steps
    which = np.empty((3, BLOCK), dtype=np.int64)
    for step in range(nsteps):
        if fire is not None:  # FIRE's own step: the contact law reads its dt from params
            dt = fire[F_DT]
            half = 0.5 * dt
            params[P_DT] = dt
            fire[F_ELAPSED] += dt
        if need_rebuild:
            npairs = rebuild(pos, radius, params, nbr_start, nbr_j, tangential_pair, normal_pair,
                             tmp_start, tmp_j, tmp_t, cell_head, cell_next, pos_ref)
            if npairs < 0:
                write_diagnostics(diag, step, ke_max, ke, rel_seen, rebuilds, grav_work)
                params[P_DT] = dt_bound
                return NEED_CAPACITY
            rebuilds += 1
            need_rebuild = False
        # first kick and drift
        disp2 = 0.0
        for i in range(n):
            ax = force[i, 0] * inv_mass[i]
            az = force[i, 1] * inv_mass[i] - g
            vx = vel[i, 0]
            vz = vel[i, 1]
            ax = cundall_damped(ax, vx, local)
            az = cundall_damped(az, vz, local)
            vx += half * ax
            vz += half * az
            vel[i, 0] = vx
            vel[i, 1] = vz
            pos[i, 0] += dt * vx
            pos[i, 1] += dt * vz
            grav_work -= g * mass[i] * vz * dt
            ddx = pos[i, 0] - pos_ref[i, 0]
            ddz = pos[i, 1] - pos_ref[i, 1]
            d2 = ddx * ddx + ddz * ddz
            if d2 > disp2:
                disp2 = d2
        if tangential_pair is not None:
            for i in range(n):
                al = torque[i] * inv_inertia[i]
                w = omega[i]
                al = cundall_damped(al, w, local)
                omega[i] = w + half * al
        if pfree:
            ap = (wall[W_PFORCE] - wall[W_LOAD]) / pmass - g
            vp = wall[W_PVEL]
            ap = cundall_damped(ap, vp, local)
            vp += half * ap
            wall[W_PVEL] = vp
            wall[W_PISTON] += dt * vp
            wall[W_PWORK] -= (pmass * g + wall[W_LOAD]) * vp * dt
        if disp2 > trigger2:
            need_rebuild = True
        rel = compute_forces_work(pos, vel, omega, radius, mass, params, wall, nbr_start, nbr_j,
                                  tangential_pair, normal_pair, tangential_wall, normal_wall, force, torque,
                                  piston_x, work, which)
        if rel > rel_seen:
            rel_seen = rel
        # second kick (repeated on purpose beside the first: that one also drifts and tracks the
        # displacement for the neighbour list, this one sums the kinetic energy)
        ke = 0.0
        for i in range(n):
            ax = force[i, 0] * inv_mass[i]
            az = force[i, 1] * inv_mass[i] - g
            vx = vel[i, 0]
            vz = vel[i, 1]
            ax = cundall_damped(ax, vx, local)
            az = cundall_damped(az, vz, local)
            vx += half * ax
            vz += half * az
            vel[i, 0] = vx
            vel[i, 1] = vz
            ke += mass[i] * (vx * vx + vz * vz)
        if tangential_pair is not None:
            for i in range(n):
                al = torque[i] * inv_inertia[i]
                w = omega[i]
                al = cundall_damped(al, w, local)
                w += half * al
                omega[i] = w
                if inv_inertia[i] > 0.0:
                    ke += w * w / inv_inertia[i]
        if pfree:
            ap = (wall[W_PFORCE] - wall[W_LOAD]) / pmass - g
            vp = wall[W_PVEL]
            ap = cundall_damped(ap, vp, local)
            vp += half * ap
            wall[W_PVEL] = vp
            ke += pmass * vp * vp
        ke *= 0.5
        if ke > ke_max:
            ke_max = ke
        if fire is not None:
            fire_velocities(vel, omega, force, torque, mass, inv_mass, inv_inertia, g, wall, pfree, pmass,
                            tangential_pair is not None, fire)
        if rel_seen > bound or not (ke < np.inf):
            write_diagnostics(diag, step + 1, ke_max, ke, rel_seen, rebuilds, grav_work)
            params[P_DT] = dt_bound
            return UNSTABLE
    if need_rebuild:
        # leave a fresh list behind so that the state between calls is always valid
        npairs = rebuild(pos, radius, params, nbr_start, nbr_j, tangential_pair, normal_pair,
                         tmp_start, tmp_j, tmp_t, cell_head, cell_next, pos_ref)
        if npairs < 0:
            write_diagnostics(diag, nsteps, ke_max, ke, rel_seen, rebuilds, grav_work)
            params[P_DT] = dt_bound
            return NEED_CAPACITY
        rebuilds += 1
    write_diagnostics(diag, nsteps, ke_max, ke, rel_seen, rebuilds, grav_work)
    params[P_DT] = dt_bound
    return OK

