"""The contacts of a 3D simulation's state: which bodies touch, by how much, and their elastic energy.

Functions of a :class:`granstat_dem.simulation3d.Simulation3D` ``sim`` (they
read its arrays and change nothing), as :mod:`granstat_dem.contacts` in 2D:

- :func:`overlapping_pairs`: the overlapping pairs of the neighbour list (minimum image);
- :func:`wall_overlaps`: each particle's overlap with the flat walls, by history column;
- :func:`piston_sphere_contacts`: the contacts with a sphere piston's grid;
- :func:`contact_rows`: who touches whom, walls included (``sim.contact_counts()`` counts them with
  :func:`granstat_dem.contacts.contact_counts`);
- :func:`contact_normals`: the normal of every contact, seen from each particle it touches;
- :func:`elastic_energy`: the Hertz energy stored in all of them.
"""

from __future__ import annotations

import numpy as np

from granstat_dem._kernels import layout3d as L

__all__ = ["FLAT_WALL_SLOTS", "minimum_image", "overlapping_pairs", "wall_overlaps", "piston_sphere_contacts",
           "contact_rows", "contact_normals", "elastic_energy"]

#: the flat walls' history columns and their unit normals into the particle (left, right, bottom, plate, front, back)
FLAT_WALL_SLOTS = np.array([L.WALL_LEFT, L.WALL_RIGHT, L.WALL_BOTTOM, L.WALL_PISTON, L.WALL_FRONT, L.WALL_BACK])
_BITS = (1, 2, 4, 8, 16, 32)
#: the axis of each flat wall's normal, in the order of :func:`wall_overlaps`' columns
_WALL_AXES = np.array([[1.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, 1.0], [0.0, 0.0, 1.0], [0.0, 1.0, 0.0],
                       [0.0, 1.0, 0.0]])


def minimum_image(sim, d: np.ndarray) -> np.ndarray:
    """Differences of positions ``d`` (M, 3 or 2 for x, y) with the minimum image along periodic axes."""
    d = np.array(d, dtype=float)
    flags = int(sim.params[L.P_PERIODIC])
    for axis, (bit, key) in enumerate(((1, L.P_BOX_X), (2, L.P_BOX_Y))):
        if flags & bit:
            length = sim.params[key]
            d[:, axis] -= length * np.floor(d[:, axis] / length + 0.5)
    return d


def overlapping_pairs(sim):
    """``(k, i, j, delta, n)``: list rows, 0-based i < j, overlaps (m), unit vectors (M, 3) from j to i."""
    npairs = sim.n_pairs
    i = np.repeat(np.arange(sim.pack.n_particles), np.diff(sim.nbr_start))
    j = sim.nbr_j[:npairs]
    d = minimum_image(sim, sim.pos[i] - sim.pos[j])
    dist = np.sqrt(np.sum(d * d, axis=1))
    delta = sim.radius[i] + sim.radius[j] - dist
    k = np.flatnonzero(delta > 0)
    return k, i[k], j[k], delta[k], d[k] / dist[k, None]


def wall_overlaps(sim) -> np.ndarray:
    """(N, 6) overlaps (m) with the left, right, bottom walls, the piston plate, the front and back walls.

    Walls not active (periodic sides, the piston before the first load) and a sphere piston give -1.
    """
    r = sim.radius
    x, y, z = sim.pos[:, 0], sim.pos[:, 1], sim.pos[:, 2]
    w = sim.wall
    ov = np.column_stack([r - (x - w[L.W_LEFT]), r - (w[L.W_RIGHT] - x), r - (z - w[L.W_BOTTOM]),
                          r - (w[L.W_PISTON] - z), r - (y - w[L.W_FRONT]), r - (w[L.W_BACK] - y)])
    mask = int(sim.params[L.P_WALLS])
    for column, bit in enumerate(_BITS):
        if not mask & bit:
            ov[:, column] = -1.0
    if sim.piston_xy.shape[0]:
        ov[:, 3] = -1.0
    return ov


def piston_sphere_contacts(sim):
    """``(i, k, delta, n)``: particles i touching piston spheres k, overlaps (m), unit vectors from the sphere to i."""
    if not sim.piston_xy.shape[0] or not int(sim.params[L.P_WALLS]) & 8:
        return np.zeros(0, dtype=np.int64), np.zeros(0, dtype=np.int64), np.zeros(0), np.zeros((0, 3))
    rp = sim.wall[L.W_PRADIUS]
    zc = sim.wall[L.W_PISTON] + rp
    near = np.flatnonzero(zc - sim.pos[:, 2] < sim.radius + rp)
    i = np.repeat(near, sim.piston_xy.shape[0])
    k = np.tile(np.arange(sim.piston_xy.shape[0]), near.size)
    dxy = minimum_image(sim, sim.pos[i, :2] - sim.piston_xy[k])
    d = np.column_stack([dxy, sim.pos[i, 2] - zc])
    dist = np.sqrt(np.sum(d * d, axis=1))
    delta = sim.radius[i] + rp - dist
    keep = delta > 0
    return i[keep], k[keep], delta[keep], d[keep] / dist[keep, None]


def contact_rows(sim):
    """``(i, j)``: 0-based rows of every contact, ``j = -1`` for a wall (a piston sphere is the top wall)."""
    _, i, j, _, _ = overlapping_pairs(sim)
    rows, _ = np.nonzero(wall_overlaps(sim) > 0)
    rows = np.concatenate([rows, piston_sphere_contacts(sim)[0]])
    return np.concatenate([i, rows]), np.concatenate([j, np.full(rows.size, -1)])


def contact_normals(sim):
    """``(rows, normals)``: for every contact, the row of a particle it touches and the unit normal (M, 3).

    A pair gives two entries, one for each of its particles; a flat wall and a
    piston sphere one.  The normals' signs differ between these entries and are of
    no use here: only their axes are (:func:`granstat_dem.balance.free_spin_axes`).
    """
    _, i, j, _, n = overlapping_pairs(sim)
    rows, columns = np.nonzero(wall_overlaps(sim) > 0)
    piston_rows, _, _, piston_n = piston_sphere_contacts(sim)
    return (np.concatenate([i, j, rows, piston_rows]).astype(np.int64),
            np.concatenate([n, n, _WALL_AXES[columns], piston_n]).reshape(-1, 3))


def elastic_energy(sim) -> float:
    """Normal elastic energy ``sum (8/15) E* sqrt(R*) delta^(5/2)`` of all contacts (J)."""
    _, i, j, delta, _ = overlapping_pairs(sim)
    reff = sim.radius[i] * sim.radius[j] / (sim.radius[i] + sim.radius[j])
    u = float(np.sum(8.0 / 15.0 * sim.params[L.P_EPP] * np.sqrt(reff) * delta**2.5))
    ov = np.clip(wall_overlaps(sim), 0.0, None)
    u += float(np.sum(8.0 / 15.0 * sim.params[L.P_EPW] * np.sqrt(sim.radius)[:, None] * ov**2.5))
    pi, _, pdelta, _ = piston_sphere_contacts(sim)
    if pi.size:
        rp = sim.wall[L.W_PRADIUS]
        reff = sim.radius[pi] * rp / (sim.radius[pi] + rp)
        u += float(np.sum(8.0 / 15.0 * sim.params[L.P_EPS] * np.sqrt(reff) * pdelta**2.5))
    return u
