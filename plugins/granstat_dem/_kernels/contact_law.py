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

With friction the pairs are computed in blocks of :data:`BLOCK` contacts
(:func:`_pairs_blocked`), as the 3D kernels do: the contacts of the list
gathered into the rows of one work array, the law over the block
(:func:`pair_law_block`: the operations above in the same order, the Coulomb
branches as selects, so that LLVM runs it in SIMD lanes without fast-math),
then the forces, torques and springs stored in the list's order.  The
trajectory is that of the contact-by-contact loop, bit for bit, on any CPU.
"""

import math

import numpy as np
from numba import njit

from granstat_dem._kernels.layout import (
    P_ALPHA, P_DT, P_EPP, P_EPW, P_GPP, P_GPW, P_MUPP, P_MUPW, P_TDAMP, P_WALLS, W_BOTTOM, W_LEFT, W_PFORCE,
    W_PISTON, W_PMASS, W_PRADIUS, W_PVEL, W_RIGHT, WALL_BOTTOM, WALL_LEFT, WALL_PISTON, WALL_RIGHT,
)

__all__ = ["clear_wall_history", "compute_forces", "compute_forces_work", "pair_law_block", "BLOCK"]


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


#: contacts per block of the pair law (its work array: ``N_ROWS`` x BLOCK doubles, 20 kB)
BLOCK = 128
# rows of the work array: gathered (the branch vector, |d|^2, radii, masses, v_j - v_i, r_i w_i + r_j w_j, spring) ...
R_DX, R_DZ, R_D2, R_RI, R_RJ, R_MI, R_MJ, R_VX, R_VZ, R_W, R_H = range(11)
# ... and computed by pair_law_block: delta / (r_i + r_j), F_n, the force on i, the torques' shares, the spring
R_REL, R_FN, R_FX, R_FZ, R_TI, R_TJ, R_OH = range(11, 18)
N_ROWS = 18


@njit(cache=True, error_model="numpy")
def pair_law_block(m, work, epp, gpp, mu, alpha, tdamp, dt):
    """The pair law with friction over contacts ``0 .. m - 1`` of ``work`` (row ``R_X`` of contact c at ``R_X * BLOCK + c``).

    The operations of the contact-by-contact loop (module docstring), in the
    same order, its Coulomb branches as selects, with numpy's error model and
    the rows at constant offsets in one flat array, so that LLVM runs it in
    SIMD lanes without fast-math: every lane's result is the scalar code's,
    bit for bit.  Writes the relative overlap, ``F_n``, the force on i
    ``-F_n n + F_t t``, ``r_i F_t``, ``r_j F_t`` and the new spring.
    """
    for c in range(m):
        dx = work[R_DX * BLOCK + c]
        dz = work[R_DZ * BLOCK + c]
        ri = work[R_RI * BLOCK + c]
        rj = work[R_RJ * BLOCK + c]
        mi = work[R_MI * BLOCK + c]
        mj = work[R_MJ * BLOCK + c]
        rvx = work[R_VX * BLOCK + c]
        rvz = work[R_VZ * BLOCK + c]
        dist = math.sqrt(work[R_D2 * BLOCK + c])
        nx = dx / dist
        nz = dz / dist
        rsum = ri + rj
        delta = rsum - dist
        rel = delta / rsum
        reff = ri * rj / rsum
        meff = mi * mj / (mi + mj)
        a = math.sqrt(reff * delta)
        kn = (4.0 / 3.0) * epp * a
        eta = alpha * math.sqrt(meff * kn)
        vn = rvx * nx + rvz * nz
        fn = kn * delta - eta * vn
        fn = 0.0 if fn < 0.0 else fn
        fx = -fn * nx
        fz = -fn * nz
        tx = -nz
        tz = nx
        vt = rvx * tx + rvz * tz - work[R_W * BLOCK + c]
        kt = 8.0 * gpp * a
        spring = work[R_H * BLOCK + c] + kt * vt * dt
        etat = tdamp * eta
        ft = spring + etat * vt
        lim = mu * fn
        # Coulomb: F_t clipped to +-mu F_n, the spring then reset to match
        above = ft > lim
        below = ft < -lim
        clipped = lim if above else -lim
        ft = clipped if (above | below) else ft
        spring = ft - etat * vt if (above | below) else spring
        work[R_REL * BLOCK + c] = rel
        work[R_FN * BLOCK + c] = fn
        work[R_FX * BLOCK + c] = fx + ft * tx
        work[R_FZ * BLOCK + c] = fz + ft * tz
        work[R_TI * BLOCK + c] = ri * ft
        work[R_TJ * BLOCK + c] = rj * ft
        work[R_OH * BLOCK + c] = spring


@njit(cache=True, inline="always")
def _apply_block(m, work, which, epp, gpp, mu, alpha, tdamp, dt, normal_pair, tangential_pair, force, torque,
                 rel_max, row, fxi, fzi):
    """The law over a gathered block (:func:`pair_law_block`), then its forces, torques and springs stored.

    In the order of the list, as the contact-by-contact loop did: the force on
    j subtracted at once, that on i summed over its row (``row``, ``fxi``,
    ``fzi``, carried from block to block) and added when the next row begins.
    Returns ``(rel_max, row, fxi, fzi)``.
    """
    pair_law_block(m, work, epp, gpp, mu, alpha, tdamp, dt)
    for c in range(m):
        i = which[0, c]
        j = which[1, c]
        k = which[2, c]
        if i != row:
            if row >= 0:
                force[row, 0] += fxi
                force[row, 1] += fzi
            row = i
            fxi = 0.0
            fzi = 0.0
        rel = work[R_REL * BLOCK + c]
        if rel > rel_max:
            rel_max = rel
        normal_pair[k] = work[R_FN * BLOCK + c]
        tangential_pair[k] = work[R_OH * BLOCK + c]
        torque[i] += work[R_TI * BLOCK + c]
        torque[j] += work[R_TJ * BLOCK + c]
        fx = work[R_FX * BLOCK + c]
        fz = work[R_FZ * BLOCK + c]
        fxi += fx
        fzi += fz
        force[j, 0] -= fx
        force[j, 1] -= fz
    return rel_max, row, fxi, fzi


@njit(cache=True)
def _pairs_blocked(pos, vel, omega, radius, mass, params, nbr_start, nbr_j, tangential_pair, normal_pair, force,
                   torque, work, which):
    """The pairs with friction, in blocks of :data:`BLOCK` contacts; returns max delta/(r_i + r_j).

    The contacts of the list are gathered into ``work`` (``N_ROWS * BLOCK``
    doubles) and ``which`` (3 x BLOCK: i, j, list entry), the law computed
    over each block (:func:`pair_law_block`) and its results added in the
    list's order (:func:`_apply_block`).  A row with no contact adds 0 to
    ``force[i]``, which cannot change it (it is never -0), and is skipped.
    """
    epp = params[P_EPP]
    gpp = params[P_GPP]
    alpha = params[P_ALPHA]
    tdamp = params[P_TDAMP]
    mu = params[P_MUPP]
    dt = params[P_DT]
    rel_max = 0.0
    row = -1
    fxi = 0.0
    fzi = 0.0
    m = 0
    n = pos.shape[0]
    for i in range(n):
        xi = pos[i, 0]
        zi = pos[i, 1]
        ri = radius[i]
        for k in range(nbr_start[i], nbr_start[i + 1]):
            j = nbr_j[k]
            dx = pos[j, 0] - xi
            dz = pos[j, 1] - zi
            rj = radius[j]
            rsum = ri + rj
            d2 = dx * dx + dz * dz
            if d2 >= rsum * rsum:
                normal_pair[k] = 0.0
                tangential_pair[k] = 0.0
                continue
            which[0, m] = i
            which[1, m] = j
            which[2, m] = k
            work[R_DX * BLOCK + m] = dx
            work[R_DZ * BLOCK + m] = dz
            work[R_D2 * BLOCK + m] = d2
            work[R_RI * BLOCK + m] = ri
            work[R_RJ * BLOCK + m] = rj
            work[R_MI * BLOCK + m] = mass[i]
            work[R_MJ * BLOCK + m] = mass[j]
            work[R_VX * BLOCK + m] = vel[j, 0] - vel[i, 0]
            work[R_VZ * BLOCK + m] = vel[j, 1] - vel[i, 1]
            work[R_W * BLOCK + m] = omega[i] * ri + omega[j] * rj
            work[R_H * BLOCK + m] = tangential_pair[k]
            m += 1
            if m == BLOCK:
                rel_max, row, fxi, fzi = _apply_block(m, work, which, epp, gpp, mu, alpha, tdamp, dt, normal_pair,
                                                      tangential_pair, force, torque, rel_max, row, fxi, fzi)
                m = 0
    if m:
        rel_max, row, fxi, fzi = _apply_block(m, work, which, epp, gpp, mu, alpha, tdamp, dt, normal_pair,
                                              tangential_pair, force, torque, rel_max, row, fxi, fzi)
    if row >= 0:
        force[row, 0] += fxi
        force[row, 1] += fzi
    return rel_max


@njit(cache=True)
def _pairs_frictionless(pos, vel, radius, mass, params, nbr_start, nbr_j, normal_pair, force):
    """The pairs without friction (normal forces only), contact by contact; returns max delta/(r_i + r_j)."""
    epp = params[P_EPP]
    alpha = params[P_ALPHA]
    rel_max = 0.0
    n = pos.shape[0]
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
            fxi += fx
            fzi += fz
            force[j, 0] -= fx
            force[j, 1] -= fz
        force[i, 0] += fxi
        force[i, 1] += fzi
    return rel_max


@njit(cache=True)
def compute_forces(pos, vel, omega, radius, mass, params, wall, nbr_start, nbr_j,
                   tangential_pair, normal_pair, tangential_wall, normal_wall, force, torque, piston_x):
    """Contact forces (N) and torques (N m) on every particle; returns max delta/(r_i + r_j).

    Also sets ``wall[W_PFORCE]``, the particles' upward force on the piston
    (the plate, or the row of spheres at ``piston_x`` when it is not empty).
    Allocates the pair law's work arrays (:func:`compute_forces_work` takes them).
    """
    work = np.empty(N_ROWS * BLOCK)
    which = np.empty((3, BLOCK), dtype=np.int64)
    return compute_forces_work(pos, vel, omega, radius, mass, params, wall, nbr_start, nbr_j, tangential_pair,
                               normal_pair, tangential_wall, normal_wall, force, torque, piston_x, work, which)


@njit(cache=True)
def compute_forces_work(pos, vel, omega, radius, mass, params, wall, nbr_start, nbr_j, tangential_pair,
                        normal_pair, tangential_wall, normal_wall, force, torque, piston_x, work, which):
    """:func:`compute_forces` with the pair law's work arrays given (``N_ROWS * BLOCK`` doubles, 3 x BLOCK ints).

    The pairs with friction in blocks (:func:`_pairs_blocked`), without it
    contact by contact (:func:`_pairs_frictionless`); then the walls.
    """
    n = pos.shape[0]
    for i in range(n):
        force[i, 0] = 0.0
        force[i, 1] = 0.0
    if tangential_pair is not None:
        for i in range(n):
            torque[i] = 0.0
    if tangential_pair is not None:
        rel_max = _pairs_blocked(pos, vel, omega, radius, mass, params, nbr_start, nbr_j, tangential_pair,
                                 normal_pair, force, torque, work, which)
    else:
        rel_max = _pairs_frictionless(pos, vel, radius, mass, params, nbr_start, nbr_j, normal_pair, force)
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

