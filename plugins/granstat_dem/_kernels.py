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

Contact law (pair i-j or sphere-wall, the wall being a body of infinite
radius and mass), overlap ``delta = r_i + r_j - |x_j - x_i|`` > 0, unit normal
``n`` from i to j, tangent ``t = (-n_z, n_x)``::

    R* = r_i r_j / (r_i + r_j)          (R* = r_i for a wall)
    m* = m_i m_j / (m_i + m_j)          (m* = m_i for a wall)
    a = sqrt(R* delta)
    F_n = max(0, (4/3) E* a delta - eta_n v_n),   eta_n = alpha(e) sqrt(m* (4/3) E* a)
    k_t = 8 G* a
    F_t,spring += k_t v_t dt            (incremental history, stored per contact)
    F_t = F_t,spring + eta_t v_t,       eta_t = tangential_damping eta_n
    |F_t| <= mu F_n (Coulomb; the spring part is reset to satisfy it)

with ``v_n = (v_j - v_i).n`` (> 0 separating) and ``v_t = (v_j - v_i).t -
(omega_i r_i + omega_j r_j)``.  Particle i receives ``-F_n n + F_t t`` and the
torque ``r_i F_t``; j the opposite force and the torque ``r_j F_t``.

Integration: velocity Verlet (kick, drift, force, kick) with time step dt; in
the quasi-static mode Cundall's local non-viscous damping replaces the net
force component ``F`` by ``F - c |F| sign(v)`` (0 <= c < 1).

A frictionless scene passes ``None`` for the tangential histories
(``tangential_pair``, ``tangential_wall``): numba then compiles a version of
every kernel without tangential forces, torques or rotation.

Neighbour list: a Verlet list of pairs i < j closer than
``r_i + r_j + skin``, in CSR form (``nbr_start``, ``nbr_j``) sorted by j in
each row, rebuilt (from a cell grid) when a particle has moved more than
``skin / 2`` since the last build; the tangential history is carried over to
the new list by a sorted merge.  No array is allocated inside the time loop.

Caching: every kernel is ``@njit(cache=True)``; set ``NUMBA_CACHE_DIR`` to
move the cache (e.g. for a read-only install).
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

# indices into the ``wall`` state array
W_LEFT = 0
W_RIGHT = 1
W_BOTTOM = 2
W_PISTON = 3
W_PVEL = 4
W_PFORCE = 5  # upward force of the particles on the piston (N)
W_PMASS = 6
W_LOAD = 7
W_PFREE = 8
W_PWORK = 9  # work (J) done on the piston by gravity and load, accumulated
W_PRADIUS = 10  # radius (m) of the piston's spheres (with a sphere piston)
N_WALL = 11

# indices into the ``params`` array
P_DT = 0
P_GRAVITY = 1
P_EPP = 2  # E* particle-particle (Pa)
P_GPP = 3  # G* particle-particle (Pa)
P_EPW = 4  # E* particle-wall
P_GPW = 5
P_ALPHA = 6  # Tsuji damping factor alpha(e)
P_TDAMP = 7  # eta_t / eta_n
P_MUPP = 8
P_MUPW = 9
P_SKIN = 10
P_LOCAL = 11  # Cundall local damping coefficient
P_OVERLAP = 12  # bound on delta / (r_i + r_j) beyond which the run is unstable
P_WALLS = 13  # bit mask of active walls: 1 left, 2 right, 4 bottom, 8 piston
N_PARAMS = 14

# indices into the ``diag`` output array
D_STEPS = 0  # steps done in the last call
D_KE_MAX = 1  # maximum kinetic energy over the call (J)
D_KE = 2  # kinetic energy at the end (J)
D_OVERLAP_MAX = 3  # maximum relative overlap delta/(r_i + r_j) seen
D_REBUILDS = 4
D_GRAV_WORK = 5  # work done by gravity on the particles during the call (J)
N_DIAG = 6

# status codes
OK = 0
NEED_CAPACITY = 1
UNSTABLE = 2

WALL_LEFT = 0
WALL_RIGHT = 1
WALL_BOTTOM = 2
WALL_PISTON = 3
#: columns of the per-particle wall histories: the four walls and the second piston-sphere slot
N_WALL_SLOTS = 5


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
def clear_wall_history(i, w, tangential_wall, normal_wall):
    """Particle i does not touch wall column w: its normal force and tangential spring there become 0."""
    normal_wall[i, w] = 0.0
    if tangential_wall is not None:
        tangential_wall[i, w] = 0.0


@njit(cache=True)
def build_neighbours(pos, radius, skin, nbr_start, nbr_j, cell_head, cell_next):
    """Build the CSR Verlet list of pairs i < j with |x_j - x_i| < r_i + r_j + skin.

    Fills ``nbr_start`` (N + 1) and ``nbr_j`` (capacity); rows sorted by j.
    Returns the number of pairs, or -(needed pairs) when ``nbr_j`` is too small
    (``nbr_start`` is then invalid).
    """
    n = pos.shape[0]
    if n == 0:
        nbr_start[0] = 0
        return 0
    rmax = 0.0
    xmin = pos[0, 0]
    xmax = pos[0, 0]
    zmin = pos[0, 1]
    zmax = pos[0, 1]
    for i in range(n):
        if radius[i] > rmax:
            rmax = radius[i]
        x = pos[i, 0]
        z = pos[i, 1]
        if x < xmin:
            xmin = x
        if x > xmax:
            xmax = x
        if z < zmin:
            zmin = z
        if z > zmax:
            zmax = z
    cut = 2.0 * rmax + skin
    ncap = cell_head.shape[0]
    ex = xmax - xmin
    ez = zmax - zmin
    cs = cut
    # enlarge cells until the grid fits in the preallocated head array
    while (int(ex / cs) + 1) * (int(ez / cs) + 1) > ncap:
        cs *= 1.5
    ncx = int(ex / cs) + 1
    ncz = int(ez / cs) + 1
    for c in range(ncx * ncz):
        cell_head[c] = -1
    for i in range(n - 1, -1, -1):
        cx = int((pos[i, 0] - xmin) / cs)
        cz = int((pos[i, 1] - zmin) / cs)
        if cx >= ncx:
            cx = ncx - 1
        if cz >= ncz:
            cz = ncz - 1
        c = cz * ncx + cx
        cell_next[i] = cell_head[c]
        cell_head[c] = i
    cap = nbr_j.shape[0]
    count = 0
    for i in range(n):
        nbr_start[i] = count
        row0 = count
        xi = pos[i, 0]
        zi = pos[i, 1]
        ri = radius[i]
        cx = int((xi - xmin) / cs)
        cz = int((zi - zmin) / cs)
        if cx >= ncx:
            cx = ncx - 1
        if cz >= ncz:
            cz = ncz - 1
        for dz in range(-1, 2):
            czz = cz + dz
            if czz < 0 or czz >= ncz:
                continue
            for dx in range(-1, 2):
                cxx = cx + dx
                if cxx < 0 or cxx >= ncx:
                    continue
                j = cell_head[czz * ncx + cxx]
                while j >= 0:
                    if j > i:
                        ddx = pos[j, 0] - xi
                        ddz = pos[j, 1] - zi
                        lim = ri + radius[j] + skin
                        if ddx * ddx + ddz * ddz < lim * lim:
                            if count < cap:
                                # insertion into the sorted row
                                k = count
                                while k > row0 and nbr_j[k - 1] > j:
                                    nbr_j[k] = nbr_j[k - 1]
                                    k -= 1
                                nbr_j[k] = j
                            count += 1
                    j = cell_next[j]
    nbr_start[n] = count
    if count > cap:
        return -count
    return count


@njit(cache=True)
def merge_history(old_start, old_j, old_t, new_start, new_j, new_t):
    """Carry per-pair values (histories) of pairs present in both lists (rows sorted by j)."""
    n = new_start.shape[0] - 1
    for i in range(n):
        a = old_start[i]
        a_end = old_start[i + 1]
        for k in range(new_start[i], new_start[i + 1]):
            j = new_j[k]
            while a < a_end and old_j[a] < j:
                a += 1
            if a < a_end and old_j[a] == j:
                new_t[k] = old_t[a]
            else:
                new_t[k] = 0.0


@njit(cache=True)
def rebuild(pos, radius, params, nbr_start, nbr_j, tangential_pair, normal_pair,
            tmp_start, tmp_j, tmp_t, cell_head, cell_next, pos_ref):
    """Rebuild the neighbour list in place, keeping the tangential history.

    Returns the number of pairs, or -(needed pairs) if the capacity is too small
    (the current list is then left untouched).
    """
    npairs = build_neighbours(pos, radius, params[P_SKIN], tmp_start, tmp_j, cell_head, cell_next)
    if npairs < 0:
        return npairs
    if tangential_pair is not None:
        merge_history(nbr_start, nbr_j, tangential_pair, tmp_start, tmp_j, tmp_t)
        for k in range(npairs):
            tangential_pair[k] = tmp_t[k]
    merge_history(nbr_start, nbr_j, normal_pair, tmp_start, tmp_j, tmp_t)
    for k in range(npairs):
        normal_pair[k] = tmp_t[k]
    n = pos.shape[0]
    for i in range(n + 1):
        nbr_start[i] = tmp_start[i]
    for k in range(npairs):
        nbr_j[k] = tmp_j[k]
    for i in range(n):
        pos_ref[i, 0] = pos[i, 0]
        pos_ref[i, 1] = pos[i, 1]
    return npairs


@njit(cache=True)
def _wall_contact(i, w, delta, nx, nz, vwx, vwz, reff, meff, pos, vel, omega, radius, mass,
                  params, force, torque, tangential_wall, normal_wall):
    """Hertz-Mindlin contact of particle i with wall w (overlap delta > 0).

    ``n`` points from the particle to the wall, ``(vwx, vwz)`` is the wall's
    velocity (a body that does not rotate), ``reff`` and ``meff`` the R* (m)
    and m* (kg) of the contact (``r_i`` and ``m_i`` for a flat wall), ``w``
    the history column.  Updates the particle's force/torque, the wall's
    histories, and returns the force (fx, fz) exerted *on the wall*.
    """
    r = radius[i]
    estar = params[P_EPW]
    a = math.sqrt(reff * delta)
    kn = (4.0 / 3.0) * estar * a
    eta = params[P_ALPHA] * math.sqrt(meff * kn)
    rvx = vwx - vel[i, 0]
    rvz = vwz - vel[i, 1]
    vn = rvx * nx + rvz * nz
    fn = kn * delta - eta * vn
    if fn < 0.0:
        fn = 0.0
    normal_wall[i, w] = fn
    fx = -fn * nx
    fz = -fn * nz
    if tangential_wall is not None:
        tx = -nz
        tz = nx
        vt = rvx * tx + rvz * tz - omega[i] * r
        kt = 8.0 * params[P_GPW] * a
        dt = params[P_DT]
        spring = tangential_wall[i, w] + kt * vt * dt
        etat = params[P_TDAMP] * eta
        ft = spring + etat * vt
        lim = params[P_MUPW] * fn
        if ft > lim:
            ft = lim
            spring = ft - etat * vt
        elif ft < -lim:
            ft = -lim
            spring = ft - etat * vt
        tangential_wall[i, w] = spring
        fx += ft * tx
        fz += ft * tz
        torque[i] += r * ft
    force[i, 0] += fx
    force[i, 1] += fz
    return -fx, -fz


@njit(cache=True)
def compute_forces(pos, vel, omega, radius, mass, params, wall, nbr_start, nbr_j,
                   tangential_pair, normal_pair, tangential_wall, normal_wall, force, torque, piston_x):
    """Contact forces (N) and torques (N m) on every particle; returns max delta/(r_i + r_j).

    Also sets ``wall[W_PFORCE]``, the particles' upward force on the piston
    (the plate, or the row of spheres at ``piston_x`` when it is not empty).
    """
    n = pos.shape[0]
    for i in range(n):
        force[i, 0] = 0.0
        force[i, 1] = 0.0
    if tangential_pair is not None:
        for i in range(n):
            torque[i] = 0.0
    epp = params[P_EPP]
    gpp = params[P_GPP]
    alpha = params[P_ALPHA]
    tdamp = params[P_TDAMP]
    mu = params[P_MUPP]
    dt = params[P_DT]
    rel_max = 0.0
    for i in range(n):
        xi = pos[i, 0]
        zi = pos[i, 1]
        ri = radius[i]
        mi = mass[i]
        fxi = 0.0
        fzi = 0.0
        for k in range(nbr_start[i], nbr_start[i + 1]):
            j = nbr_j[k]
            dx = pos[j, 0] - xi
            dz = pos[j, 1] - zi
            rsum = ri + radius[j]
            d2 = dx * dx + dz * dz
            if d2 >= rsum * rsum:
                normal_pair[k] = 0.0
                if tangential_pair is not None:
                    tangential_pair[k] = 0.0
                continue
            dist = math.sqrt(d2)
            nx = dx / dist
            nz = dz / dist
            delta = rsum - dist
            rel = delta / rsum
            if rel > rel_max:
                rel_max = rel
            reff = ri * radius[j] / rsum
            meff = mi * mass[j] / (mi + mass[j])
            a = math.sqrt(reff * delta)
            kn = (4.0 / 3.0) * epp * a
            eta = alpha * math.sqrt(meff * kn)
            rvx = vel[j, 0] - vel[i, 0]
            rvz = vel[j, 1] - vel[i, 1]
            vn = rvx * nx + rvz * nz
            fn = kn * delta - eta * vn
            if fn < 0.0:
                fn = 0.0
            normal_pair[k] = fn
            fx = -fn * nx
            fz = -fn * nz
            if tangential_pair is not None:
                tx = -nz
                tz = nx
                vt = rvx * tx + rvz * tz - (omega[i] * ri + omega[j] * radius[j])
                kt = 8.0 * gpp * a
                spring = tangential_pair[k] + kt * vt * dt
                etat = tdamp * eta
                ft = spring + etat * vt
                lim = mu * fn
                if ft > lim:
                    ft = lim
                    spring = ft - etat * vt
                elif ft < -lim:
                    ft = -lim
                    spring = ft - etat * vt
                tangential_pair[k] = spring
                fx += ft * tx
                fz += ft * tz
                torque[i] += ri * ft
                torque[j] += radius[j] * ft
            fxi += fx
            fzi += fz
            force[j, 0] -= fx
            force[j, 1] -= fz
        force[i, 0] += fxi
        force[i, 1] += fzi
    # walls
    mask = int(params[P_WALLS])
    xl = wall[W_LEFT]
    xr = wall[W_RIGHT]
    zb = wall[W_BOTTOM]
    zp = wall[W_PISTON]
    vp = wall[W_PVEL]
    fpiston = 0.0
    for i in range(n):
        r = radius[i]
        x = pos[i, 0]
        z = pos[i, 1]
        if mask & 1:
            delta = r - (x - xl)
            if delta > 0.0:
                _wall_contact(i, WALL_LEFT, delta, -1.0, 0.0, 0.0, 0.0, r, mass[i], pos, vel, omega, radius, mass,
                              params, force, torque, tangential_wall, normal_wall)
                if 0.5 * delta / r > rel_max:
                    rel_max = 0.5 * delta / r
            else:
                clear_wall_history(i, WALL_LEFT, tangential_wall, normal_wall)
        if mask & 2:
            delta = r - (xr - x)
            if delta > 0.0:
                _wall_contact(i, WALL_RIGHT, delta, 1.0, 0.0, 0.0, 0.0, r, mass[i], pos, vel, omega, radius, mass,
                              params, force, torque, tangential_wall, normal_wall)
                if 0.5 * delta / r > rel_max:
                    rel_max = 0.5 * delta / r
            else:
                clear_wall_history(i, WALL_RIGHT, tangential_wall, normal_wall)
        if mask & 4:
            delta = r - (z - zb)
            if delta > 0.0:
                _wall_contact(i, WALL_BOTTOM, delta, 0.0, -1.0, 0.0, 0.0, r, mass[i], pos, vel, omega, radius, mass,
                              params, force, torque, tangential_wall, normal_wall)
                if 0.5 * delta / r > rel_max:
                    rel_max = 0.5 * delta / r
            else:
                clear_wall_history(i, WALL_BOTTOM, tangential_wall, normal_wall)
        if mask & 8 and piston_x.shape[0] > 0:
            fup, rel = _piston_spheres(i, zp, vp, wall[W_PRADIUS], wall[W_PMASS], piston_x, pos, vel, omega,
                                       radius, mass, params, force, torque, tangential_wall, normal_wall)
            fpiston += fup
            if rel > rel_max:
                rel_max = rel
        elif mask & 8:
            delta = r - (zp - z)
            if delta > 0.0:
                fwx, fwz = _wall_contact(i, WALL_PISTON, delta, 0.0, 1.0, 0.0, vp, r, mass[i], pos, vel, omega,
                                         radius, mass, params, force, torque, tangential_wall, normal_wall)
                fpiston += fwz
                if 0.5 * delta / r > rel_max:
                    rel_max = 0.5 * delta / r
            else:
                clear_wall_history(i, WALL_PISTON, tangential_wall, normal_wall)
    wall[W_PFORCE] = fpiston
    return rel_max


@njit(cache=True)
def _piston_spheres(i, zp, vp, rp, pmass, piston_x, pos, vel, omega, radius, mass, params, force, torque,
                    tangential_wall, normal_wall):
    """Contacts of particle i with the piston's spheres (module docstring).

    Returns their upward force on the piston (N) and the largest relative
    overlap ``delta / (r_i + r_p)``.

    The spheres are centred at ``(piston_x[k], zp + rp)`` and move at ``(0, vp)``;
    a slot (history column ``WALL_PISTON + k % 2``) without contact is reset to 0.
    """
    r = radius[i]
    zc = zp + rp
    dz = zc - pos[i, 1]
    used0 = False
    used1 = False
    fup = 0.0
    rel_max = 0.0
    if dz < r + rp:
        rsum = r + rp
        reff = r * rp / rsum
        meff = mass[i] * pmass / (mass[i] + pmass)
        for k in range(piston_x.shape[0]):
            dx = piston_x[k] - pos[i, 0]
            d2 = dx * dx + dz * dz
            if d2 >= rsum * rsum:
                continue
            dist = math.sqrt(d2)
            if (rsum - dist) / rsum > rel_max:
                rel_max = (rsum - dist) / rsum
            slot = WALL_PISTON + (k % 2)
            if slot == WALL_PISTON:
                used0 = True
            else:
                used1 = True
            fwx, fwz = _wall_contact(i, slot, rsum - dist, dx / dist, dz / dist, 0.0, vp, reff, meff, pos, vel,
                                     omega, radius, mass, params, force, torque, tangential_wall, normal_wall)
            fup += fwz
    if not used0:
        clear_wall_history(i, WALL_PISTON, tangential_wall, normal_wall)
    if not used1:
        clear_wall_history(i, WALL_PISTON + 1, tangential_wall, normal_wall)
    return fup, rel_max


@njit(cache=True)
def run(nsteps, pos, vel, omega, force, torque, radius, mass, inv_mass, inv_inertia, params, wall,
        nbr_start, nbr_j, tangential_pair, normal_pair, tangential_wall, normal_wall,
        tmp_start, tmp_j, tmp_t, cell_head, cell_next, pos_ref, diag, piston_x):
    """Advance ``nsteps`` velocity-Verlet steps; ``force``/``torque`` must hold F(t) on entry.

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
    for step in range(nsteps):
        if need_rebuild:
            npairs = rebuild(pos, radius, params, nbr_start, nbr_j, tangential_pair, normal_pair,
                             tmp_start, tmp_j, tmp_t, cell_head, cell_next, pos_ref)
            if npairs < 0:
                write_diagnostics(diag, step, ke_max, ke, rel_seen, rebuilds, grav_work)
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
        rel = compute_forces(pos, vel, omega, radius, mass, params, wall, nbr_start, nbr_j,
                             tangential_pair, normal_pair, tangential_wall, normal_wall, force, torque,
                             piston_x)
        if rel > rel_seen:
            rel_seen = rel
        # second kick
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
        if rel_seen > bound or not (ke < np.inf):
            write_diagnostics(diag, step + 1, ke_max, ke, rel_seen, rebuilds, grav_work)
            return UNSTABLE
    if need_rebuild:
        # leave a fresh list behind so that the state between calls is always valid
        npairs = rebuild(pos, radius, params, nbr_start, nbr_j, tangential_pair, normal_pair,
                         tmp_start, tmp_j, tmp_t, cell_head, cell_next, pos_ref)
        if npairs < 0:
            write_diagnostics(diag, nsteps, ke_max, ke, rel_seen, rebuilds, grav_work)
            return NEED_CAPACITY
        rebuilds += 1
    write_diagnostics(diag, nsteps, ke_max, ke, rel_seen, rebuilds, grav_work)
    return OK
