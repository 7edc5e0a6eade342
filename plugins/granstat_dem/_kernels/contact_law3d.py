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

The pairs are computed in blocks of :data:`BLOCK` contacts (:func:`compute_forces3d`):
their geometry, velocities and histories gathered from the neighbour list into the
rows of one work array, the law over the block (:func:`pair_law_block`: the same
operations as :func:`hertz_mindlin`, its branches as selects, so that LLVM runs it
in SIMD lanes: no fast-math, every lane's result is the scalar code's, bit for bit),
then the forces and torques added to the particles in the list's order.  The
trajectory is that of the contact-by-contact loop, bit for bit, on any CPU.
"""

import math

import numpy as np
from numba import njit

from granstat_dem._kernels.layout3d import (
    P_ALPHA, P_BOX_X, P_BOX_Y, P_DT, P_EPP, P_EPW, P_GPP, P_GPW, P_MUPP, P_MUPW, P_PERIODIC, P_ROLLING, P_TDAMP,
    P_WALLS, W_BACK, W_BOTTOM, W_FRONT, W_LEFT, W_PFORCE, W_PISTON, W_PMASS, W_PRADIUS, W_PVEL, W_RIGHT,
    WALL_BACK, WALL_BOTTOM, WALL_FRONT, WALL_LEFT, WALL_PISTON, WALL_RIGHT,
)
from granstat_dem._kernels.layout3d import P_EPS, P_GPS, P_WALL_LEVER
from granstat_dem._kernels.neighbours3d import minimum_image

__all__ = ["hertz_mindlin", "rolling_torque", "pair_law_block", "rolling_block", "compute_forces3d", "BLOCK"]

#: contacts per block of the pair law (its work array: ``N_ROWS`` x BLOCK doubles, 40 kB)
BLOCK = 128
# rows of the work array: gathered (the geometry, velocities, constants, history) ...
R_DX, R_DY, R_DZ, R_RSQ, R_RI, R_RJ, R_VX, R_VY, R_VZ, R_WX, R_WY, R_WZ, R_REFF, R_MEFF, R_HX, R_HY, R_HZ = range(17)
# ... and computed by pair_law_block: the normal, overlap, normal force, force on i, torques on i and j, history
(R_NX, R_NY, R_NZ, R_DELTA, R_FN, R_FX, R_FY, R_FZ, R_TIX, R_TIY, R_TIZ, R_TJX, R_TJY, R_TJZ, R_OHX, R_OHY,
 R_OHZ) = range(17, 34)
# ... and for rolling resistance: omega_i - omega_j (gathered), the rolling torque on i (computed)
R_RWX, R_RWY, R_RWZ, R_RTX, R_RTY, R_RTZ = range(34, 40)
N_ROWS = 40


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


@njit(cache=True, error_model="numpy")
def pair_law_block(m, work, estar, gstar, mu, alpha, tdamp, dt):
    """The pair law over contacts ``0 .. m - 1`` of ``work`` (row ``R_X`` of contact c at ``R_X * BLOCK + c``).

    What :func:`hertz_mindlin` computes, for a block of gathered contacts.

    Reads the branch vector ``(dx, dy, dz)`` from j to i, ``|d|^2``, the radii,
    ``v_r``, ``w_r = r_i omega_i + r_j omega_j``, R*, m* and the history; writes
    ``n``, ``delta``, ``F_n``, the force on i ``F_n n + F_t``, the torques
    ``(r_i - delta / 2) n x F_t`` and ``(r_j - delta / 2) n x F_t`` (both
    subtracted by the caller) and the new history.  Branch-free (selects) with
    numpy's error model (no ZeroDivisionError check) and rows at constant offsets
    in one flat array (LLVM then proves the rows independent without run-time
    checks), so that LLVM vectorizes it; every operation is the one
    :func:`hertz_mindlin` does, in the same order.
    """
    advance = dt > 0.0
    for c in range(m):
        dist = math.sqrt(work[R_RSQ * BLOCK + c])
        inverse = 1.0 / dist
        nx = work[R_DX * BLOCK + c] * inverse
        ny = work[R_DY * BLOCK + c] * inverse
        nz = work[R_DZ * BLOCK + c] * inverse
        ri = work[R_RI * BLOCK + c]
        rj = work[R_RJ * BLOCK + c]
        delta = (ri + rj) - dist
        vrx = work[R_VX * BLOCK + c]
        vry = work[R_VY * BLOCK + c]
        vrz = work[R_VZ * BLOCK + c]
        wrx = work[R_WX * BLOCK + c]
        wry = work[R_WY * BLOCK + c]
        wrz = work[R_WZ * BLOCK + c]
        hx = work[R_HX * BLOCK + c]
        hy = work[R_HY * BLOCK + c]
        hz = work[R_HZ * BLOCK + c]
        a = math.sqrt(work[R_REFF * BLOCK + c] * delta)
        kn = (4.0 / 3.0) * estar * a
        eta = alpha * math.sqrt(work[R_MEFF * BLOCK + c] * kn)
        vn = vrx * nx + vry * ny + vrz * nz
        fn = kn * delta - eta * vn
        fn = 0.0 if fn < 0.0 else fn
        vtx = vrx - vn * nx + (ny * wrz - nz * wry)
        vty = vry - vn * ny + (nz * wrx - nx * wrz)
        vtz = vrz - vn * nz + (nx * wry - ny * wrx)
        kt = 8.0 * gstar * a
        fscrit = mu * fn
        # the history rotated into the tangent plane (its length kept), then advanced: hertz_mindlin's branches
        rsht = hx * nx + hy * ny + hz * nz
        rotate = advance & (abs(rsht) * kt > 1e-10 * fscrit)
        before = hx * hx + hy * hy + hz * hz
        px = hx - rsht * nx
        py = hy - rsht * ny
        pz = hz - rsht * nz
        after = px * px + py * py + pz * pz
        scale = math.sqrt(before / after)
        scale = scale if after > 0.0 else 0.0
        px = px * scale
        py = py * scale
        pz = pz * scale
        px = px if rotate else hx
        py = py if rotate else hy
        pz = pz if rotate else hz
        hx = px + vtx * dt if advance else hx
        hy = py + vty * dt if advance else hy
        hz = pz + vtz * dt if advance else hz
        etat = tdamp * eta
        fsx = -kt * hx - etat * vtx
        fsy = -kt * hy - etat * vty
        fsz = -kt * hz - etat * vtz
        fs2 = fsx * fsx + fsy * fsy + fsz * fsz
        # Coulomb: scaled to mu F_n (the history to match) where it slips and has a history, 0 where it has none
        slip = fs2 > fscrit * fscrit
        held = (hx != 0.0) | (hy != 0.0) | (hz != 0.0)
        ratio = fscrit / math.sqrt(fs2)
        gx = fsx * ratio if held else 0.0
        gy = fsy * ratio if held else 0.0
        gz = fsz * ratio if held else 0.0
        reset = held & advance
        qx = -(gx + etat * vtx) / kt
        qy = -(gy + etat * vty) / kt
        qz = -(gz + etat * vtz) / kt
        qx = qx if reset else hx
        qy = qy if reset else hy
        qz = qz if reset else hz
        fsx = gx if slip else fsx
        fsy = gy if slip else fsy
        fsz = gz if slip else fsz
        hx = qx if slip else hx
        hy = qy if slip else hy
        hz = qz if slip else hz
        t1 = ny * fsz - nz * fsy
        t2 = nz * fsx - nx * fsz
        t3 = nx * fsy - ny * fsx
        li = ri - 0.5 * delta
        lj = rj - 0.5 * delta
        work[R_NX * BLOCK + c] = nx
        work[R_NY * BLOCK + c] = ny
        work[R_NZ * BLOCK + c] = nz
        work[R_DELTA * BLOCK + c] = delta
        work[R_FN * BLOCK + c] = fn
        work[R_FX * BLOCK + c] = fn * nx + fsx
        work[R_FY * BLOCK + c] = fn * ny + fsy
        work[R_FZ * BLOCK + c] = fn * nz + fsz
        work[R_TIX * BLOCK + c] = li * t1
        work[R_TIY * BLOCK + c] = li * t2
        work[R_TIZ * BLOCK + c] = li * t3
        work[R_TJX * BLOCK + c] = lj * t1
        work[R_TJY * BLOCK + c] = lj * t2
        work[R_TJZ * BLOCK + c] = lj * t3
        work[R_OHX * BLOCK + c] = hx
        work[R_OHY * BLOCK + c] = hy
        work[R_OHZ * BLOCK + c] = hz


@njit(cache=True, error_model="numpy")
def rolling_block(m, work, mur, dt):
    """The rolling torque on i (:func:`rolling_torque`) of contacts ``0 .. m - 1`` of ``work``, after :func:`pair_law_block`.

    Reads ``n``, ``F_n``, R*, m* and ``omega_i - omega_j``; writes the rows
    ``R_RTX .. R_RTZ``.  A loop of its own (run only with ``mur > 0`` and ``dt > 0``)
    so that the pair law's loop carries none of it; branch-free, as :func:`pair_law_block`.
    """
    for c in range(m):
        nx = work[R_NX * BLOCK + c]
        ny = work[R_NY * BLOCK + c]
        nz = work[R_NZ * BLOCK + c]
        fn = work[R_FN * BLOCK + c]
        rwx = work[R_RWX * BLOCK + c]
        rwy = work[R_RWY * BLOCK + c]
        rwz = work[R_RWZ * BLOCK + c]
        reff = work[R_REFF * BLOCK + c]
        dot = rwx * nx + rwy * ny + rwz * nz
        ux = rwx - dot * nx
        uy = rwy - dot * ny
        uz = rwz - dot * nz
        mag = math.sqrt(ux * ux + uy * uy + uz * uz)
        cap = 0.4 * work[R_MEFF * BLOCK + c] * reff * reff * mag / (2.0 * dt)
        limit = mur * reff * fn
        roll = min(limit, cap)
        turning = mag != 0.0
        work[R_RTX * BLOCK + c] = -roll * ux / mag if turning else 0.0
        work[R_RTY * BLOCK + c] = -roll * uy / mag if turning else 0.0
        work[R_RTZ * BLOCK + c] = -roll * uz / mag if turning else 0.0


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


@njit(cache=True, inline="always")
def _add_pair(vectors, i, j, x, y, z):
    """``vectors[i] += (x, y, z)``, then ``vectors[j] -= (x, y, z)``: a contact's equal and opposite share."""
    vectors[i, 0] += x
    vectors[i, 1] += y
    vectors[i, 2] += z
    vectors[j, 0] -= x
    vectors[j, 1] -= y
    vectors[j, 2] -= z


@njit(cache=True, inline="always")
def _apply_block(m, work, which, epp, gpp, mu, alpha, tdamp, dt, mur, omega, normal_pair, tangential_pair, force,
                 torque, rel_max):
    """The law over a gathered block (:func:`pair_law_block`), then its forces, torques and histories stored.

    In the order of the list, as the contact-by-contact loop did; returns the largest relative overlap so far.
    """
    pair_law_block(m, work, epp, gpp, mu, alpha, tdamp, dt)
    if mur > 0.0 and dt > 0.0:
        rolling_block(m, work, mur, dt)
    for c in range(m):
        i = which[0, c]
        j = which[1, c]
        k = which[2, c]
        delta = work[R_DELTA * BLOCK + c]
        rsum = work[R_RI * BLOCK + c] + work[R_RJ * BLOCK + c]
        if delta > rel_max * rsum:  # rel_max < delta / rsum without a division per contact
            rel_max = delta / rsum
        fn = work[R_FN * BLOCK + c]
        normal_pair[k] = fn
        tangential_pair[k, 0] = work[R_OHX * BLOCK + c]
        tangential_pair[k, 1] = work[R_OHY * BLOCK + c]
        tangential_pair[k, 2] = work[R_OHZ * BLOCK + c]
        _add_pair(force, i, j, work[R_FX * BLOCK + c], work[R_FY * BLOCK + c], work[R_FZ * BLOCK + c])
        torque[i, 0] -= work[R_TIX * BLOCK + c]
        torque[i, 1] -= work[R_TIY * BLOCK + c]
        torque[i, 2] -= work[R_TIZ * BLOCK + c]
        torque[j, 0] -= work[R_TJX * BLOCK + c]
        torque[j, 1] -= work[R_TJY * BLOCK + c]
        torque[j, 2] -= work[R_TJZ * BLOCK + c]
        if mur > 0.0:  # rolling_torque's value (0 for a refresh, dt = 0), added as the contact loop did
            tx = work[R_RTX * BLOCK + c] if dt > 0.0 else 0.0
            ty = work[R_RTY * BLOCK + c] if dt > 0.0 else 0.0
            tz = work[R_RTZ * BLOCK + c] if dt > 0.0 else 0.0
            _add_pair(torque, i, j, tx, ty, tz)
    return rel_max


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
    work = np.empty(N_ROWS * BLOCK)  # row R_X of contact c at R_X * BLOCK + c
    which = np.empty((3, BLOCK), dtype=np.int64)  # i, j and the list entry of each contact of the block
    m = 0
    for i in range(n):
        ri = radius[i]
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
            which[0, m] = i
            which[1, m] = j
            which[2, m] = k
            work[R_DX * BLOCK + m] = dx
            work[R_DY * BLOCK + m] = dy
            work[R_DZ * BLOCK + m] = dz
            work[R_RSQ * BLOCK + m] = rsq
            work[R_RI * BLOCK + m] = ri
            work[R_RJ * BLOCK + m] = rj
            work[R_VX * BLOCK + m] = vel[i, 0] - vel[j, 0]
            work[R_VY * BLOCK + m] = vel[i, 1] - vel[j, 1]
            work[R_VZ * BLOCK + m] = vel[i, 2] - vel[j, 2]
            work[R_WX * BLOCK + m] = ri * omega[i, 0] + rj * omega[j, 0]
            work[R_WY * BLOCK + m] = ri * omega[i, 1] + rj * omega[j, 1]
            work[R_WZ * BLOCK + m] = ri * omega[i, 2] + rj * omega[j, 2]
            work[R_REFF * BLOCK + m] = pair_constants[k, 0]
            work[R_MEFF * BLOCK + m] = pair_constants[k, 1]
            work[R_HX * BLOCK + m] = tangential_pair[k, 0]
            work[R_HY * BLOCK + m] = tangential_pair[k, 1]
            work[R_HZ * BLOCK + m] = tangential_pair[k, 2]
            if mur > 0.0:
                work[R_RWX * BLOCK + m] = omega[i, 0] - omega[j, 0]
                work[R_RWY * BLOCK + m] = omega[i, 1] - omega[j, 1]
                work[R_RWZ * BLOCK + m] = omega[i, 2] - omega[j, 2]
            m += 1
            if m == BLOCK:
                rel_max = _apply_block(m, work, which, epp, gpp, mu, alpha, tdamp, dt, mur, omega, normal_pair,
                                       tangential_pair, force, torque, rel_max)
                m = 0
    if m:
        rel_max = _apply_block(m, work, which, epp, gpp, mu, alpha, tdamp, dt, mur, omega, normal_pair,
                               tangential_pair, force, torque, rel_max)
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
