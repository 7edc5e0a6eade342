"""The 3D time integrator: velocity Verlet of spheres with full angular velocity vectors.

As :mod:`granstat_dem._kernels.integrator` (kick, drift, force, kick;
Cundall's local damping ``F - c |F| sign(v)`` per component in the
quasi-static mode; a force-controlled piston moving along z) with
positions, velocities, angular velocities and torques of shape (N, 3),
gravity along -z, the moment of inertia ``(2/5) m r^2`` of a solid sphere
(a sphere's angular momentum is ``I omega``, so no gyroscopic term), and
positions wrapped into ``[0, L)`` along periodic axes; ``params[P_GRAVITY_X]``
adds a component of gravity along +x (an incline).  The list is rebuilt
when a particle has moved more than 0.4 skin (minimum image) since the last
build (:func:`granstat_dem._kernels.neighbours3d.rebuild3d`).  LAMMPS's
``fix nve/sphere`` integrates the same way.
"""

import math

import numpy as np
from numba import njit

from granstat_dem._kernels.contact_law3d import compute_forces3d
from granstat_dem._kernels.integrator import write_diagnostics
from granstat_dem._kernels.layout3d import (
    D_STEPS, NEED_CAPACITY, OK, P_BOX_X, P_BOX_Y, P_DT, P_GRAVITY, P_GRAVITY_X, P_LOCAL, P_OVERLAP, P_PERIODIC, P_SKIN, UNSTABLE,
    W_LOAD, W_PFORCE, W_PFREE, W_PISTON, W_PMASS, W_PVEL, W_PWORK,
)
from granstat_dem._kernels.neighbours3d import minimum_image, rebuild3d

__all__ = ["run3d"]


@njit(cache=True, inline="always")
def cundall_damped3d(acceleration, velocity, local):
    """:func:`granstat_dem._kernels.integrator.cundall_damped` as selects, not branches: the same value, bit for bit.

    ``a - c |a| sign(v)``; the sign of a settled pack's velocities flips at random, so
    that branches on it are mispredicted about half the time (a fifth of a step's cost).
    """
    if local <= 0.0:  # the dynamics: the same for every call, predicted
        return acceleration
    d = local * abs(acceleration)
    value = acceleration - d if velocity > 0.0 else acceleration
    return acceleration + d if velocity < 0.0 else value


@njit(cache=True)
def run3d(nsteps, pos, vel, omega, force, torque, radius, mass, inv_mass, inv_inertia, params, wall,
          nbr_start, nbr_j, pair_constants, tangential_pair, normal_pair, tangential_wall, normal_wall,
          tmp_start, tmp_j, tmp_t, tmp_h, cell_head, cell_next, pos_ref, diag, piston_xy, piston_slot,
          candidates):
    """Advance ``nsteps`` steps; ``force``/``torque`` must hold F(t) on entry.

    Returns ``OK``, ``NEED_CAPACITY`` (enlarge the list and call again: the
    state is at a step boundary) or ``UNSTABLE`` (a relative overlap above
    ``params[P_OVERLAP]`` or a non-finite energy); ``diag`` as in 2D.
    """
    n = pos.shape[0]
    dt = params[P_DT]
    half = 0.5 * dt
    g = params[P_GRAVITY]
    gx = params[P_GRAVITY_X]
    local = params[P_LOCAL]
    bound = params[P_OVERLAP]
    trigger = 0.4 * params[P_SKIN]
    trigger2 = trigger * trigger
    flags = int(params[P_PERIODIC])
    px = (flags & 1) != 0
    py = (flags & 2) != 0
    lx = params[P_BOX_X]
    ly = params[P_BOX_Y]
    pfree = wall[W_PFREE] > 0.5
    pmass = wall[W_PMASS]
    ke_max = 0.0
    ke = 0.0
    rel_seen = 0.0
    rebuilds = 0
    grav_work = 0.0
    need_rebuild = False
    diag[D_STEPS] = 0.0
    for step in range(nsteps):
        if need_rebuild:
            npairs = rebuild3d(pos, radius, mass, params, wall, nbr_start, nbr_j, pair_constants,
                               tangential_pair, normal_pair, tmp_start, tmp_j, tmp_t, tmp_h, cell_head, cell_next,
                               pos_ref, candidates)
            if npairs < 0:
                write_diagnostics(diag, step, ke_max, ke, rel_seen, rebuilds, grav_work)
                return NEED_CAPACITY
            rebuilds += 1
            need_rebuild = False
        disp2 = 0.0
        for i in range(n):
            for c in range(3):
                a = force[i, c] * inv_mass[i]
                if c == 2:
                    a -= g
                elif c == 0:
                    a += gx
                v = vel[i, c] + half * cundall_damped3d(a, vel[i, c], local)
                vel[i, c] = v
                pos[i, c] += dt * v
            grav_work += mass[i] * (gx * vel[i, 0] - g * vel[i, 2]) * dt
            if px:
                pos[i, 0] -= lx * math.floor(pos[i, 0] / lx)
            if py:
                pos[i, 1] -= ly * math.floor(pos[i, 1] / ly)
            ddx = minimum_image(pos[i, 0] - pos_ref[i, 0], lx, px)
            ddy = minimum_image(pos[i, 1] - pos_ref[i, 1], ly, py)
            ddz = pos[i, 2] - pos_ref[i, 2]
            d2 = ddx * ddx + ddy * ddy + ddz * ddz
            if d2 > disp2:
                disp2 = d2
            for c in range(3):
                al = torque[i, c] * inv_inertia[i]
                omega[i, c] += half * cundall_damped3d(al, omega[i, c], local)
        if pfree:
            ap = (wall[W_PFORCE] - wall[W_LOAD]) / pmass - g
            vp = wall[W_PVEL]
            vp += half * cundall_damped3d(ap, vp, local)
            wall[W_PVEL] = vp
            wall[W_PISTON] += dt * vp
            wall[W_PWORK] -= (pmass * g + wall[W_LOAD]) * vp * dt
        if disp2 > trigger2:
            need_rebuild = True
        rel = compute_forces3d(pos, vel, omega, radius, mass, params, wall, nbr_start, nbr_j, pair_constants,
                               tangential_pair, normal_pair, tangential_wall, normal_wall, force, torque, piston_xy,
                               piston_slot, candidates)
        if rel > rel_seen:
            rel_seen = rel
        # the second kick (repeated on purpose beside the first: that one also drifts, wraps and tracks the
        # displacement for the neighbour list; this one sums the kinetic energy)
        ke = 0.0
        for i in range(n):
            for c in range(3):
                a = force[i, c] * inv_mass[i]
                if c == 2:
                    a -= g
                elif c == 0:
                    a += gx
                v = vel[i, c] + half * cundall_damped3d(a, vel[i, c], local)
                vel[i, c] = v
                ke += mass[i] * v * v
                al = torque[i, c] * inv_inertia[i]
                w = omega[i, c] + half * cundall_damped3d(al, omega[i, c], local)
                omega[i, c] = w
                ke += w * w / inv_inertia[i]
        if pfree:
            ap = (wall[W_PFORCE] - wall[W_LOAD]) / pmass - g
            vp = wall[W_PVEL]
            vp += half * cundall_damped3d(ap, vp, local)
            wall[W_PVEL] = vp
            ke += pmass * vp * vp
        ke *= 0.5
        if ke > ke_max:
            ke_max = ke
        if rel_seen > bound or not (ke < np.inf):
            write_diagnostics(diag, step + 1, ke_max, ke, rel_seen, rebuilds, grav_work)
            return UNSTABLE
    if need_rebuild:
        npairs = rebuild3d(pos, radius, mass, params, wall, nbr_start, nbr_j, pair_constants, tangential_pair,
                           normal_pair, tmp_start, tmp_j, tmp_t, tmp_h, cell_head, cell_next, pos_ref, candidates)
        if npairs < 0:
            write_diagnostics(diag, nsteps, ke_max, ke, rel_seen, rebuilds, grav_work)
            return NEED_CAPACITY
        rebuilds += 1
    write_diagnostics(diag, nsteps, ke_max, ke, rel_seen, rebuilds, grav_work)
    return OK
