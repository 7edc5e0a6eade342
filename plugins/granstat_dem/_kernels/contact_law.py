"""The Hertz-Mindlin contact law of the DEM kernels: pairs, flat walls, the piston's spheres.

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

A flat wall is a body of infinite radius and mass; a piston sphere follows
the pair law with the wall material (:mod:`granstat_dem._kernels`).
"""

import math

from numba import njit

from granstat_dem._kernels.layout import (
    P_ALPHA, P_DT, P_EPP, P_EPW, P_GPP, P_GPW, P_MUPP, P_MUPW, P_TDAMP, P_WALLS, W_BOTTOM, W_LEFT, W_PFORCE,
    W_PISTON, W_PMASS, W_PRADIUS, W_PVEL, W_RIGHT, WALL_BOTTOM, WALL_LEFT, WALL_PISTON, WALL_RIGHT,
)

__all__ = ["clear_wall_history", "compute_forces"]


@njit(cache=True)
def clear_wall_history(i, w, tangential_wall, normal_wall):
    """Particle i does not touch wall column w: its normal force and tangential spring there become 0."""
    normal_wall[i, w] = 0.0
    if tangential_wall is not None:
        tangential_wall[i, w] = 0.0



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
    # the walls stay written out one by one (repeated on purpose): each has its own overlap
    # formula, outward normal and id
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

