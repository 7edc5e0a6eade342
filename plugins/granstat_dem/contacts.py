"""The contacts of a simulation's current state: which bodies touch, by how much, and their elastic energy.

Functions of a :class:`granstat_dem.simulation.Simulation` ``sim`` (they read
its arrays and change nothing):

- :func:`overlapping_pairs`: the particle pairs that overlap, from the
  neighbour list;
- :func:`wall_overlaps`: each particle's overlap with the side walls, the
  bottom and the piston plate;
- :func:`piston_sphere_contacts`: the contacts with a sphere piston's spheres;
- :func:`contact_rows`, :func:`contact_counts`: who touches whom, walls
  included (a piston sphere counts as the top wall);
- :func:`elastic_energy`: the Hertz energy stored in all of them.

Overlaps are ``delta = r_i + r_j - |x_j - x_i|`` for a pair and
``delta = r_i - d`` for a wall at distance ``d`` from the centre (m); a
contact has ``delta > 0``.
"""

from __future__ import annotations

import numpy as np

from granstat_dem import _kernels as K

__all__ = ["overlapping_pairs", "wall_overlaps", "piston_sphere_contacts", "contact_rows", "contact_counts",
           "elastic_energy"]


def overlapping_pairs(sim):
    """Arrays ``(k, i, j, delta, n)`` of the overlapping pairs of the neighbour list.

    ``k`` the pairs' rows in the list (as in ``sim.normal_pair``), ``i < j``
    the 0-based particle rows, ``delta`` (m) the overlaps and ``n`` (M, 2)
    the unit vectors from i to j.
    """
    npairs = sim.n_pairs
    counts = np.diff(sim.nbr_start)
    i = np.repeat(np.arange(sim.pack.n_particles), counts)
    j = sim.nbr_j[:npairs]
    d = sim.pos[j] - sim.pos[i]
    dist = np.hypot(d[:, 0], d[:, 1])
    delta = sim.radius[i] + sim.radius[j] - dist
    contact = delta > 0
    k = np.flatnonzero(contact)
    return k, i[k], j[k], delta[k], d[k] / dist[k, None]


def wall_overlaps(sim) -> np.ndarray:
    """(N, 4) overlaps (m) with the left, right, bottom walls and the piston plate; <= 0: no contact.

    Walls not active (the piston before the first load step) and a sphere
    piston (:func:`piston_sphere_contacts`) give -1.
    """
    r = sim.radius
    x = sim.pos[:, 0]
    z = sim.pos[:, 1]
    ov = np.column_stack([r - (x - sim.wall[K.W_LEFT]), r - (sim.wall[K.W_RIGHT] - x),
                          r - (z - sim.wall[K.W_BOTTOM]), r - (sim.wall[K.W_PISTON] - z)])
    mask = int(sim.params[K.P_WALLS])
    for b in range(4):
        if not mask & (1 << b):
            ov[:, b] = -1.0
    if sim.piston_x.size:
        ov[:, K.WALL_PISTON] = -1.0
    return ov


def piston_sphere_contacts(sim):
    """Arrays ``(i, k, delta, n)`` of the contacts of particles i with the piston's spheres k.

    ``n`` (unit, from the particle to the sphere) and the overlap ``delta``
    (m); empty for a plate or a piston not yet placed.
    """
    if not sim.piston_x.size or not int(sim.params[K.P_WALLS]) & 8:
        return (np.zeros(0, dtype=np.int64), np.zeros(0, dtype=np.int64), np.zeros(0), np.zeros((0, 2)))
    rp = sim.wall[K.W_PRADIUS]
    dx = sim.piston_x[None, :] - sim.pos[:, :1]
    dz = np.broadcast_to((sim.wall[K.W_PISTON] + rp) - sim.pos[:, 1:2], dx.shape)
    dist = np.hypot(dx, dz)
    delta = sim.radius[:, None] + rp - dist
    i, k = np.nonzero(delta > 0)
    d = dist[i, k]
    return i, k, delta[i, k], np.column_stack([dx[i, k] / d, dz[i, k] / d])


def contact_rows(sim):
    """``(i, j)``: 0-based particle rows of every contact, ``j = -1`` for a wall (a piston sphere is the top wall)."""
    _, i, j, _, _ = overlapping_pairs(sim)
    wall_rows, _ = np.nonzero(wall_overlaps(sim) > 0)
    wall_rows = np.concatenate([wall_rows, piston_sphere_contacts(sim)[0]])
    return np.concatenate([i, wall_rows]), np.concatenate([j, np.full(wall_rows.size, -1)])


def contact_counts(sim) -> np.ndarray:
    """(N,) number of contacts of each particle, walls included."""
    n = sim.pack.n_particles
    i, j = sim.contact_rows()
    return np.bincount(i, minlength=n) + np.bincount(j[j >= 0], minlength=n)


def elastic_energy(sim) -> float:
    """Normal elastic energy ``sum (8/15) E* sqrt(R*) delta^(5/2)`` of all contacts (J).

    ``E*`` the pair or particle-wall effective modulus, ``R*`` the pair's
    ``r_i r_j / (r_i + r_j)``, ``r_i`` for a flat wall and ``r_i r_p / (r_i + r_p)``
    for a piston sphere of radius ``r_p``.
    """
    k, i, j, delta, _ = overlapping_pairs(sim)
    reff = sim.radius[i] * sim.radius[j] / (sim.radius[i] + sim.radius[j])
    u = float(np.sum(8.0 / 15.0 * sim.params[K.P_EPP] * np.sqrt(reff) * delta**2.5))
    ov = wall_overlaps(sim)
    ov = np.where(ov > 0, ov, 0.0)
    u += float(np.sum(8.0 / 15.0 * sim.params[K.P_EPW] * np.sqrt(sim.radius)[:, None] * ov**2.5))
    pi, _, pdelta, _ = piston_sphere_contacts(sim)
    if pi.size:
        rp = sim.wall[K.W_PRADIUS]
        reff = sim.radius[pi] * rp / (sim.radius[pi] + rp)
        u += float(np.sum(8.0 / 15.0 * sim.params[K.P_EPW] * np.sqrt(reff) * pdelta**2.5))
    return u
