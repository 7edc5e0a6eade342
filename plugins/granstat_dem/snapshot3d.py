"""A 3D simulation's state as a snapshot: the contact table with 3D vectors, and the snapshot's scalars.

As :mod:`granstat_dem.snapshot` in 2D: pairs first, then walls, in the
canonical dataset's variables, wall ids from :data:`granstat.dataset.WALL_IDS`
(bottom -1, piston -2, left -3, right -4, front -6, back -7).
"""

from __future__ import annotations

import numpy as np

from granstat.dataset import WALL_IDS
from granstat_dem._kernels import layout3d as L
from granstat_dem.contacts3d import FLAT_WALL_SLOTS, overlapping_pairs, piston_sphere_contacts, wall_overlaps

__all__ = ["SLOT_WALL_IDS", "contact_table", "take_snapshot"]

#: dataset wall id of each history column of the 3D kernels
SLOT_WALL_IDS = np.full(L.N_WALL_SLOTS3, WALL_IDS["top"], dtype=np.int64)
SLOT_WALL_IDS[[L.WALL_LEFT, L.WALL_RIGHT, L.WALL_BOTTOM, L.WALL_FRONT, L.WALL_BACK]] = [
    WALL_IDS["left"], WALL_IDS["right"], WALL_IDS["bottom"], WALL_IDS["front"], WALL_IDS["back"]]
_INWARD = np.array([[1.0, 0, 0], [-1.0, 0, 0], [0, 0, 1.0], [0, 0, -1.0], [0, 1.0, 0], [0, -1.0, 0]])


def _tangential(sim, h, reff, delta, gstar):
    """The spring part of the tangential force, ``-8 G* sqrt(R* delta) xi`` (N, (M, 3)); G* (Pa) per row or one."""
    return -(8.0 * gstar * np.sqrt(reff * delta))[:, None] * h


def contact_table(sim) -> dict:
    """Every contact (pairs first, then walls) with forces (N), ids, contact points and vectors (m).

    With ``n`` the unit vector from body j (the wall) to particle i, the
    force on i is ``F = f_n n + F_t``, ``F_t = -k_t xi`` the spring part of the
    tangential force (its damping part vanishes in a static pack);
    ``force_x/y/z`` are F, ``tangential_force`` is ``|F_t|``.  Branch vectors
    run from the centre of i to the centre of j (minimum image), or to the contact
    point for a wall; contact points lie ``r_i - delta / 2`` from i's centre.
    """
    k, i, j, delta, n = overlapping_pairs(sim)
    fn = sim.normal_pair[k]
    reff = sim.radius[i] * sim.radius[j] / (sim.radius[i] + sim.radius[j])
    ft = _tangential(sim, sim.tangential_pair[k], reff, delta, sim.params[L.P_GPP])
    lever = (sim.radius[i] - 0.5 * delta)[:, None]
    point = sim.pos[i] - lever * n
    branch = -(sim.radius[i] + sim.radius[j] - delta)[:, None] * n
    rel = delta / (sim.radius[i] + sim.radius[j])
    ov = wall_overlaps(sim)
    wi, wc = np.nonzero(ov > 0)
    wdelta = ov[wi, wc]
    wslot = FLAT_WALL_SLOTS[wc]
    wn = _INWARD[wc]
    wreff = sim.radius[wi]
    wrel = wdelta / (2.0 * sim.radius[wi])
    pi, pk, pdelta, pn = piston_sphere_contacts(sim)
    if pi.size:
        rp = sim.wall[L.W_PRADIUS]
        wi = np.concatenate([wi, pi])
        wslot = np.concatenate([wslot, L.WALL_PISTON + sim.piston_slot[pk]])
        wdelta = np.concatenate([wdelta, pdelta])
        wn = np.concatenate([wn, pn])
        wreff = np.concatenate([wreff, sim.radius[pi] * rp / (sim.radius[pi] + rp)])
        wrel = np.concatenate([wrel, pdelta / (sim.radius[pi] + rp)])
    wfn = sim.normal_wall[wi, wslot]
    wgstar = np.full(wdelta.size, sim.params[L.P_GPW])  # flat walls; the piston's spheres have their own
    wgstar[wdelta.size - pi.size:] = sim.params[L.P_GPS]
    wft = _tangential(sim, sim.tangential_wall[wi, wslot], wreff, wdelta, wgstar)
    wpoint = sim.pos[wi] - (sim.radius[wi] - 0.5 * wdelta)[:, None] * wn
    force = np.concatenate([fn[:, None] * n + ft, wfn[:, None] * wn + wft])
    branch = np.concatenate([branch, wpoint - sim.pos[wi]])
    point = np.concatenate([point, wpoint])
    return {
        "normal_force": np.concatenate([fn, wfn]),
        "tangential_force": np.concatenate([np.sqrt(np.sum(ft * ft, axis=1)), np.sqrt(np.sum(wft * wft, axis=1))]),
        "particle_i": np.concatenate([i + 1, wi + 1]).astype(np.int64),
        "particle_j": np.concatenate([j + 1, SLOT_WALL_IDS[wslot]]).astype(np.int64),
        "contact_x": point[:, 0].copy(),
        "contact_y": point[:, 1].copy(),
        "contact_z": point[:, 2].copy(),
        "overlap": np.concatenate([delta, wdelta]),
        "force_x": force[:, 0].copy(),
        "force_y": force[:, 1].copy(),
        "force_z": force[:, 2].copy(),
        "branch_x": branch[:, 0].copy(),
        "branch_y": branch[:, 1].copy(),
        "branch_z": branch[:, 2].copy(),
        "relative_overlap": np.concatenate([rel, wrel]),
    }


def take_snapshot(sim) -> dict:
    """The current state as a snapshot mapping (:func:`granstat_dem.snapshot.take_snapshot` in 3D).

    ``box_volume`` is the column's volume walls to piston (m^3) once the piston is on; the box
    (``box_lower``, ``box_upper``: x in [0, L_x], y in [0, L_y], z from the bottom to the piston, NaN
    before it is placed; ``box_periodic``: the periodic sides).
    """
    c = contact_table(sim)
    rel = c.pop("relative_overlap")
    snap = dict(c)
    on = sim.wall[L.W_PFREE] > 0.5
    snap.update(
        applied_load=float(sim.wall[L.W_LOAD]),
        timestep=int(sim.step_count),
        time=float(sim.time),
        piston_position=float(sim.wall[L.W_PISTON]) if on else float("nan"),
        mean_relative_overlap=float(rel.mean()) if rel.size else 0.0,
        max_relative_overlap=float(rel.max()) if rel.size else 0.0,
    )
    if on:
        volume = sim.params[L.P_BOX_X] * sim.params[L.P_BOX_Y] * (sim.wall[L.W_PISTON] - sim.wall[L.W_BOTTOM])
        snap["box_volume"] = (float(volume), {"units": "m^3", "long_name": "volume of the column (bottom to the "
                                              "piston)"})
    # the box: the column x in [0, L_x], y in [0, L_y] (walls or periodic sides), z from the bottom to the
    # piston (unknown before it is placed)
    flags = int(sim.params[L.P_PERIODIC])
    snap["box_lower"] = np.array([0.0, 0.0, float(sim.wall[L.W_BOTTOM])])
    snap["box_upper"] = np.array([float(sim.params[L.P_BOX_X]), float(sim.params[L.P_BOX_Y]),
                                  float(sim.wall[L.W_PISTON]) if on else np.nan])
    snap["box_periodic"] = np.array([bool(flags & 1), bool(flags & 2), False])
    snap["dt"] = (sim.current_timestep, {"units": "s", "long_name": "integration time step"})
    snap["kinetic_energy"] = (float(sim.kinetic_energy()), {"units": "J",
                                                            "long_name": "kinetic energy of particles and piston"})
    sim.positions.append(sim.pos.copy())
    return snap
