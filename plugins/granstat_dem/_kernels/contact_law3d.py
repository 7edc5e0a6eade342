"""The Hertz-Mindlin contact law in 3D, as LAMMPS's ``pair granular`` ``hertz/material ... tangential mindlin``.

For a contact between sphere i and body j (another sphere, a piston sphere
or a flat wall: a body of infinite radius and mass that does not rotate),
with ``n`` the unit vector from j to i (for a wall: the wall's normal into
the particle), overlap ``delta > 0``, ``v_r = v_i - v_j`` and
``w_r = r_i omega_i + r_j omega_j`` (``r_i omega_i`` for a wall)::

    R* = r_i r_j / (r_i + r_j)   (r_i for a wall),   m* = m_i m_j / (m_i + m_j)   (m_i for a wall)
    a = sqrt(R* delta),  k_n = (4/3) E* a,  eta_n = alpha(e) sqrt(m* k_n)        (Tsuji damping)
    F_n = max(0, k_n delta - eta_n (v_r . n))
    v_t = v_r - (v_r . n) n + n x w_r            (the relative velocity of the contact points)
    k_t = 8 G* a,  eta_t = tangential_damping eta_n
    xi  <- rotated into the plane normal to n (its length kept), then xi += v_t dt
    F_t = -k_t xi - eta_t v_t,   |F_t| <= mu F_n: else F_t scaled to mu F_n and
          xi = -(F_t + eta_t v_t) / k_t     (the slip: LAMMPS's Coulomb rescaling)

``xi`` is the tangential displacement history (m, one vector per contact),
rotated each step as LAMMPS does (``rsht = xi . n``; when
``|rsht| k_t > 1e-10 mu F_n``, ``xi -= rsht n`` rescaled to its former length).
Sphere i receives ``F_n n + F_t`` and the torque ``-(r_i - delta / 2) n x F_t``;
j the opposite force and ``-(r_j - delta / 2) n x F_t``.  A flat wall's E* and G* are
``params[P_EPW]``, ``params[P_GPW]`` and its lever ``r_i - params[P_WALL_LEVER] delta``
(the materials mixed and ``delta / 2``; or LAMMPS's ``fix wall/gran`` values and 0,
:data:`granstat_dem.options.WALL_LAWS`); a piston sphere's are
``params[P_EPS]``, ``params[P_GPS]`` and ``delta / 2``, as a pair.  The normal force is
kept >= 0 (LAMMPS lets the damping pull; it matters only in collisions).

Rolling resistance (``params[P_ROLLING] = mu_r > 0``, off by default): a
torque ``-min(mu_r R* F_n, (2/5) m* R*^2 |w_roll| / (2 dt)) w_roll / |w_roll|`` on i
(the opposite on j), ``w_roll`` the part of ``omega_i - omega_j`` normal to
``n``: the constant-torque model, capped by what stops the relative rolling in
two steps so that a resting contact does not chatter.

``dt = 0`` (a refresh of the forces) leaves the histories as they are.
"""

import math

from numba import njit

from granstat_dem._kernels.layout3d import (
    P_ALPHA, P_BOX_X, P_BOX_Y, P_DT, P_EPP, P_EPW, P_GPP, P_GPW, P_MUPP, P_MUPW, P_PERIODIC, P_ROLLING, P_TDAMP,
    P_WALLS, W_BACK, W_BOTTOM, W_FRONT, W_LEFT, W_PFORCE, W_PISTON, W_PMASS, W_PRADIUS, W_PVEL, W_RIGHT,
    WALL_BACK, WALL_BOTTOM, WALL_FRONT, WALL_LEFT, WALL_PISTON, WALL_RIGHT,
)
from granstat_dem._kernels.layout3d import P_EPS, P_GPS, P_WALL_LEVER
from granstat_dem._kernels.neighbours3d import minimum_image

__all__ = ["hertz_mindlin", "rolling_torque", "compute_forces3d"]


@njit(cache=True, inline="always")
def hertz_mindlin(nx, ny, nz, delta, vrx, vry, vrz, wrx, wry, wrz, reff, meff, estar, gstar, mu, alpha, tdamp,
                  dt, hx, hy, hz):
    """One contact's law (module docstring): ``(F_n, F_t x, y, z, xi x, y, z)`` in N and m."""
    a = math.sqrt(reff * delta)
    kn = (4.0 / 3.0) * estar * a
    eta = alpha * math.sqrt(meff * kn)
    vn = vrx * nx + vry * ny + vrz * nz
    fn = kn * delta - eta * vn
    if fn < 0.0:
        fn = 0.0
    vtx = vrx - vn * nx + (ny * wrz - nz * wry)
    vty = vry - vn * ny + (nz * wrx - nx * wrz)
    vtz = vrz - vn * nz + (nx * wry - ny * wrx)
    kt = 8.0 * gstar * a
    fscrit = mu * fn
    if dt > 0.0:
        rsht = hx * nx + hy * ny + hz * nz
        if abs(rsht) * kt > 1e-10 * fscrit:
            before = hx * hx + hy * hy + hz * hz
            hx -= rsht * nx
            hy -= rsht * ny
            hz -= rsht * nz
            after = hx * hx + hy * hy + hz * hz
            scale = math.sqrt(before / after) if after > 0.0 else 0.0
            hx *= scale
            hy *= scale
            hz *= scale
        hx += vtx * dt
        hy += vty * dt
        hz += vtz * dt
    etat = tdamp * eta
    fsx = -kt * hx - etat * vtx
    fsy = -kt * hy - etat * vty
    fsz = -kt * hz - etat * vtz
    fs2 = fsx * fsx + fsy * fsy + fsz * fsz
    if fs2 > fscrit * fscrit:
        if hx != 0.0 or hy != 0.0 or hz != 0.0:
            ratio = fscrit / math.sqrt(fs2)
            fsx *= ratio
            fsy *= ratio
            fsz *= ratio
            if dt > 0.0:
                hx = -(fsx + etat * vtx) / kt
                hy = -(fsy + etat * vty) / kt
                hz = -(fsz + etat * vtz) / kt
        else:
            fsx = 0.0
            fsy = 0.0
            fsz = 0.0
    return fn, fsx, fsy, fsz, hx, hy, hz


@njit(cache=True, inline="always")
def rolling_torque(nx, ny, nz, rwx, rwy, rwz, fn, reff, meff, mur, dt):
    """Rolling-resistance torque on i (N m) for ``omega_i - omega_j = rw`` (module docstring); 0 when off."""
    if mur <= 0.0 or dt <= 0.0:
        return 0.0, 0.0, 0.0
    dot = rwx * nx + rwy * ny + rwz * nz
    ux = rwx - dot * nx
    uy = rwy - dot * ny
    uz = rwz - dot * nz
    mag = math.sqrt(ux * ux + uy * uy + uz * uz)
    if mag == 0.0:
        return 0.0, 0.0, 0.0
    torque = min(mur * reff * fn, 0.4 * meff * reff * reff * mag / (2.0 * dt))
    return -torque * ux / mag, -torque * uy / mag, -torque * uz / mag


@njit(cache=True, inline="always")
def _body_contact(i, slot, delta, nx, ny, nz, vwz, reff, meff, vel, omega, radius, params, force, torque,
                  tangential_wall, normal_wall, sphere=False):
    """Contact of particle i with a body that does not rotate (a flat wall, a piston sphere) moving at (0, 0, vwz).

    ``n`` from the body into the particle; history column ``slot``.  Adds the
    force and torque to i and returns the force on i (fx, fy, fz).  A flat
    wall (``sphere`` False) has E*, G* = ``params[P_EPW]``, ``params[P_GPW]`` and
    the lever ``r - params[P_WALL_LEVER] delta``; a piston sphere
    ``params[P_EPS]``, ``params[P_GPS]`` and ``r - delta / 2``, as a pair.
    """
    r = radius[i]
    estar = params[P_EPS] if sphere else params[P_EPW]
    gstar = params[P_GPS] if sphere else params[P_GPW]
    fn, fsx, fsy, fsz, hx, hy, hz = hertz_mindlin(
        nx, ny, nz, delta, vel[i, 0], vel[i, 1], vel[i, 2] - vwz, r * omega[i, 0], r * omega[i, 1],
        r * omega[i, 2], reff, meff, estar, gstar, params[P_MUPW], params[P_ALPHA],
        params[P_TDAMP], params[P_DT], tangential_wall[i, slot, 0], tangential_wall[i, slot, 1],
        tangential_wall[i, slot, 2])
    normal_wall[i, slot] = fn
    tangential_wall[i, slot, 0] = hx
    tangential_wall[i, slot, 1] = hy
    tangential_wall[i, slot, 2] = hz
    fx = fn * nx + fsx
    fy = fn * ny + fsy
    fz = fn * nz + fsz
    force[i, 0] += fx
    force[i, 1] += fy
    force[i, 2] += fz
    lever = r - (0.5 if sphere else params[P_WALL_LEVER]) * delta
    torque[i, 0] -= lever * (ny * fsz - nz * fsy)
    torque[i, 1] -= lever * (nz * fsx - nx * fsz)
    torque[i, 2] -= lever * (nx * fsy - ny * fsx)
    tx, ty, tz = rolling_torque(nx, ny, nz, omega[i, 0], omega[i, 1], omega[i, 2], fn, reff, meff,
                                params[P_ROLLING], params[P_DT])
    torque[i, 0] += tx
    torque[i, 1] += ty
    torque[i, 2] += tz
    return fx, fy, fz


@njit(cache=True, inline="always")
def _clear(i, slot, tangential_wall, normal_wall):
    """Particle i does not touch column ``slot``: its normal force and displacement become 0."""
    normal_wall[i, slot] = 0.0
    tangential_wall[i, slot, 0] = 0.0
    tangential_wall[i, slot, 1] = 0.0
    tangential_wall[i, slot, 2] = 0.0


@njit(cache=True, inline="always")
def _piston_spheres(i, pos, vel, omega, radius, mass, params, wall, piston_xy, piston_slot, force, torque,
                    tangential_wall, normal_wall):
    """Contacts of particle i with the piston's spheres; (their upward force on the piston (N), max relative overlap).

    Sphere k is centred at ``(piston_xy[k, 0], piston_xy[k, 1], wall[W_PISTON] + wall[W_PRADIUS])`` and moves
    at ``(0, 0, wall[W_PVEL])``; its contact uses history column ``WALL_PISTON + piston_slot[k]``;
    R* = r_i r_p / (r_i + r_p), m* = m_i M / (m_i + M), M the piston's mass.
    """
    r = radius[i]
    rp = wall[W_PRADIUS]
    dz = pos[i, 2] - (wall[W_PISTON] + rp)
    rsum = r + rp
    used = 0
    fup = 0.0
    rel_max = 0.0
    if -dz < rsum:
        flags = int(params[P_PERIODIC])
        lx = params[P_BOX_X]
        ly = params[P_BOX_Y]
        reff = r * rp / rsum
        pmass = wall[W_PMASS]
        meff = mass[i] * pmass / (mass[i] + pmass)
        for k in range(piston_xy.shape[0]):
            dx = minimum_image(pos[i, 0] - piston_xy[k, 0], lx, (flags & 1) != 0)
            dy = minimum_image(pos[i, 1] - piston_xy[k, 1], ly, (flags & 2) != 0)
            d2 = dx * dx + dy * dy + dz * dz
            if d2 >= rsum * rsum:
                continue
            dist = math.sqrt(d2)
            delta = rsum - dist
            if delta / rsum > rel_max:
                rel_max = delta / rsum
            slot = WALL_PISTON + piston_slot[k]
            used |= 1 << piston_slot[k]
            fx, fy, fz = _body_contact(i, slot, delta, dx / dist, dy / dist, dz / dist, wall[W_PVEL], reff,
                                       meff, vel, omega, radius, params, force, torque, tangential_wall,
                                       normal_wall, True)
            fup -= fz
    for s in range(4):
        if not used & (1 << s):
            _clear(i, WALL_PISTON + s, tangential_wall, normal_wall)
    return fup, rel_max


@njit(cache=True)
def compute_forces3d(pos, vel, omega, radius, mass, params, wall, nbr_start, nbr_j, pair_constants, tangential_pair,
                     normal_pair, tangential_wall, normal_wall, force, torque, piston_xy, piston_slot, candidates):
    """Contact forces (N) and torques (N m) on every particle; returns the largest relative overlap.

    Pairs from the neighbour list (minimum image across periodic sides), then
    the flat walls of ``params[P_WALLS]`` (left x = wall[W_LEFT], right,
    front y = wall[W_FRONT], back, bottom z = wall[W_BOTTOM]) and the piston
    (a plate whose underside is at z = wall[W_PISTON], or the spheres of
    ``piston_xy`` when it is not empty).  ``pair_constants[k]`` holds R* and m*
    of list entry k (:func:`granstat_dem._kernels.neighbours3d.pair_constants3d`,
    set at each rebuild: two divisions a contact fewer).  The flat walls are
    tried only for the particles of ``candidates`` (``candidates[0]`` of them,
    :func:`granstat_dem._kernels.neighbours3d.wall_candidates3d`, set at each
    rebuild), the piston for every particle.  Sets ``wall[W_PFORCE]``, the
    particles' upward force on the piston.  Relative overlaps:
    ``delta / (r_i + r_j)``, ``delta / (2 r_i)`` for a flat wall.
    """
    n = pos.shape[0]
    for i in range(n):
        for c in range(3):
            force[i, c] = 0.0
            torque[i, c] = 0.0
    epp = params[P_EPP]
    gpp = params[P_GPP]
    alpha = params[P_ALPHA]
    tdamp = params[P_TDAMP]
    mu = params[P_MUPP]
    mur = params[P_ROLLING]
    dt = params[P_DT]
    flags = int(params[P_PERIODIC])
    px = (flags & 1) != 0
    py = (flags & 2) != 0
    lx = params[P_BOX_X]
    ly = params[P_BOX_Y]
    rel_max = 0.0
    for i in range(n):
        ri = radius[i]
        mi = mass[i]
        for k in range(nbr_start[i], nbr_start[i + 1]):
            j = nbr_j[k]
            dx = minimum_image(pos[i, 0] - pos[j, 0], lx, px)
            dy = minimum_image(pos[i, 1] - pos[j, 1], ly, py)
            dz = pos[i, 2] - pos[j, 2]
            rj = radius[j]
            rsum = ri + rj
            rsq = dx * dx + dy * dy + dz * dz
            if rsq >= rsum * rsum:
                normal_pair[k] = 0.0
                tangential_pair[k, 0] = 0.0
                tangential_pair[k, 1] = 0.0
                tangential_pair[k, 2] = 0.0
                continue
            dist = math.sqrt(rsq)
            inverse = 1.0 / dist
            nx = dx * inverse
            ny = dy * inverse
            nz = dz * inverse
            delta = rsum - dist
            if delta > rel_max * rsum:  # rel_max < delta / rsum without a division per contact
                rel_max = delta / rsum
            reff = pair_constants[k, 0]
            meff = pair_constants[k, 1]
            fn, fsx, fsy, fsz, hx, hy, hz = hertz_mindlin(
                nx, ny, nz, delta, vel[i, 0] - vel[j, 0], vel[i, 1] - vel[j, 1], vel[i, 2] - vel[j, 2],
                ri * omega[i, 0] + rj * omega[j, 0], ri * omega[i, 1] + rj * omega[j, 1],
                ri * omega[i, 2] + rj * omega[j, 2], reff, meff, epp, gpp, mu, alpha, tdamp, dt,
                tangential_pair[k, 0], tangential_pair[k, 1], tangential_pair[k, 2])
            normal_pair[k] = fn
            tangential_pair[k, 0] = hx
            tangential_pair[k, 1] = hy
            tangential_pair[k, 2] = hz
            fx = fn * nx + fsx
            fy = fn * ny + fsy
            fz = fn * nz + fsz
            force[i, 0] += fx
            force[i, 1] += fy
            force[i, 2] += fz
            force[j, 0] -= fx
            force[j, 1] -= fy
            force[j, 2] -= fz
            t1 = ny * fsz - nz * fsy
            t2 = nz * fsx - nx * fsz
            t3 = nx * fsy - ny * fsx
            li = ri - 0.5 * delta
            lj = rj - 0.5 * delta
            torque[i, 0] -= li * t1
            torque[i, 1] -= li * t2
            torque[i, 2] -= li * t3
            torque[j, 0] -= lj * t1
            torque[j, 1] -= lj * t2
            torque[j, 2] -= lj * t3
            if mur > 0.0:
                tx, ty, tz = rolling_torque(nx, ny, nz, omega[i, 0] - omega[j, 0], omega[i, 1] - omega[j, 1],
                                            omega[i, 2] - omega[j, 2], fn, reff, meff, mur, dt)
                torque[i, 0] += tx
                torque[i, 1] += ty
                torque[i, 2] += tz
                torque[j, 0] -= tx
                torque[j, 1] -= ty
                torque[j, 2] -= tz
    mask = int(params[P_WALLS])
    fpiston = 0.0
    zp = wall[W_PISTON]
    vp = wall[W_PVEL]
    # the flat walls one by one (each has its own overlap, normal and history column), for the particles near one
    for c in range(candidates[0]):
        i = candidates[1 + c]
        r = radius[i]
        x = pos[i, 0]
        y = pos[i, 1]
        z = pos[i, 2]
        if mask & 1:
            delta = r - (x - wall[W_LEFT])
            if delta > 0.0:
                _body_contact(i, WALL_LEFT, delta, 1.0, 0.0, 0.0, 0.0, r, mass[i], vel, omega, radius, params,
                              force, torque, tangential_wall, normal_wall)
                rel_max = max(rel_max, 0.5 * delta / r)
            else:
                _clear(i, WALL_LEFT, tangential_wall, normal_wall)
        if mask & 2:
            delta = r - (wall[W_RIGHT] - x)
            if delta > 0.0:
                _body_contact(i, WALL_RIGHT, delta, -1.0, 0.0, 0.0, 0.0, r, mass[i], vel, omega, radius, params,
                              force, torque, tangential_wall, normal_wall)
                rel_max = max(rel_max, 0.5 * delta / r)
            else:
                _clear(i, WALL_RIGHT, tangential_wall, normal_wall)
        if mask & 16:
            delta = r - (y - wall[W_FRONT])
            if delta > 0.0:
                _body_contact(i, WALL_FRONT, delta, 0.0, 1.0, 0.0, 0.0, r, mass[i], vel, omega, radius, params,
                              force, torque, tangential_wall, normal_wall)
                rel_max = max(rel_max, 0.5 * delta / r)
            else:
                _clear(i, WALL_FRONT, tangential_wall, normal_wall)
        if mask & 32:
            delta = r - (wall[W_BACK] - y)
            if delta > 0.0:
                _body_contact(i, WALL_BACK, delta, 0.0, -1.0, 0.0, 0.0, r, mass[i], vel, omega, radius, params,
                              force, torque, tangential_wall, normal_wall)
                rel_max = max(rel_max, 0.5 * delta / r)
            else:
                _clear(i, WALL_BACK, tangential_wall, normal_wall)
        if mask & 4:
            delta = r - (z - wall[W_BOTTOM])
            if delta > 0.0:
                _body_contact(i, WALL_BOTTOM, delta, 0.0, 0.0, 1.0, 0.0, r, mass[i], vel, omega, radius, params,
                              force, torque, tangential_wall, normal_wall)
                rel_max = max(rel_max, 0.5 * delta / r)
            else:
                _clear(i, WALL_BOTTOM, tangential_wall, normal_wall)
    if not mask & 8:
        wall[W_PFORCE] = 0.0
        return rel_max
    for i in range(n):  # the piston (it moves: every particle is tried)
        r = radius[i]
        z = pos[i, 2]
        if piston_xy.shape[0] > 0:
            fup, rel = _piston_spheres(i, pos, vel, omega, radius, mass, params, wall, piston_xy, piston_slot,
                                       force, torque, tangential_wall, normal_wall)
            fpiston += fup
            rel_max = max(rel_max, rel)
        else:
            delta = r - (zp - z)
            if delta > 0.0:
                fx, fy, fz = _body_contact(i, WALL_PISTON, delta, 0.0, 0.0, -1.0, vp, r, mass[i], vel, omega,
                                           radius, params, force, torque, tangential_wall, normal_wall)
                fpiston -= fz
                rel_max = max(rel_max, 0.5 * delta / r)
            else:
                _clear(i, WALL_PISTON, tangential_wall, normal_wall)
    wall[W_PFORCE] = fpiston
    return rel_max
