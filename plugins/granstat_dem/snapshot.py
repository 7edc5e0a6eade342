"""A simulation's state as a snapshot: the contact table with forces and vectors, and the snapshot's scalars.

:func:`contact_table` lists every contact of a
:class:`granstat_dem.simulation.Simulation` (pairs first, then walls) in the
variables of the canonical contact dataset (:mod:`granstat.dataset`; wall ids
from :data:`granstat.dataset.WALL_IDS`); :func:`take_snapshot` adds the
snapshot's scalars (load, time, piston position, overlaps, energy) for
:func:`granstat.dataset.from_snapshots`.
"""

from __future__ import annotations

import numpy as np

from granstat.dataset import WALL_IDS
from granstat_dem import _kernels as K
from granstat_dem.contacts import overlapping_pairs, piston_sphere_contacts, wall_overlaps

__all__ = ["KERNEL_WALL_IDS", "contact_table", "take_snapshot"]

#: Wall ids of the canonical dataset, indexed by the kernels' wall numbers (left, right, bottom, piston)
KERNEL_WALL_IDS = np.array([WALL_IDS["left"], WALL_IDS["right"], WALL_IDS["bottom"], WALL_IDS["top"]],
                           dtype=np.int64)
#: outward unit normals (x, z) of the left, right, bottom walls and the piston plate
_WALL_NORMALS = np.array([[-1.0, 0.0], [1.0, 0.0], [0.0, -1.0], [0.0, 1.0]])


def contact_table(sim) -> dict:
    """Every contact (pairs first, then walls) with forces (N), ids, contact points and vectors (m).

    The vectors live in the x-z plane (``force_y = branch_y = 0``).  With ``n`` the unit vector
    from particle i to j (or from i towards the wall) and ``t = (-n_z, n_x)``, the total force on
    i is ``F = -f_n n + f_t t``: ``f_n`` the normal force and ``f_t`` the signed tangential
    spring of the history (the kernels' ``F_t = spring + eta_t v_t``, whose damping part
    vanishes in a static pack).  The branch vector runs from the centre of i to the centre of
    j, or to the contact point for a wall.  Per particle, the force vectors plus gravity sum to
    the net force (0 in a settled pack).  ``relative_overlap`` is ``delta / (r_i + r_j)``
    (``delta / (2 r_i)`` for a flat wall, ``delta / (r_i + r_p)`` for a piston sphere).
    """
    k, i, j, delta, nvec = overlapping_pairs(sim)
    fn = sim.normal_pair[k]
    ft_signed = sim.tangential_pair[k] if sim.frictional else np.zeros(k.size)
    ft = np.abs(ft_signed)
    ri = sim.radius[i]
    cpx = sim.pos[i, 0] + (ri - 0.5 * delta) * nvec[:, 0]
    cpz = sim.pos[i, 1] + (ri - 0.5 * delta) * nvec[:, 1]
    rel = delta / (ri + sim.radius[j])
    ov = wall_overlaps(sim)
    wi, ww = np.nonzero(ov > 0)
    wdelta = ov[wi, ww]
    wr = sim.radius[wi]
    wfn = sim.normal_wall[wi, ww]
    wft_signed = sim.tangential_wall[wi, ww] if sim.frictional else np.zeros(wi.size)
    wft = np.abs(wft_signed)
    wcx = sim.pos[wi, 0] + (wr - 0.5 * wdelta) * _WALL_NORMALS[ww, 0]
    wcz = sim.pos[wi, 1] + (wr - 0.5 * wdelta) * _WALL_NORMALS[ww, 1]
    wn = _WALL_NORMALS[ww]
    wrel = wdelta / (2.0 * wr)
    pi, pk, pdelta, pn = piston_sphere_contacts(sim)
    if pi.size:  # the piston's spheres: history column WALL_PISTON + k % 2, n from the particle to the sphere
        slot = K.WALL_PISTON + pk % 2
        pr = sim.radius[pi]
        pft_signed = sim.tangential_wall[pi, slot] if sim.frictional else np.zeros(pi.size)
        wi = np.concatenate([wi, pi])
        ww = np.concatenate([ww, np.full(pi.size, K.WALL_PISTON)])
        wdelta = np.concatenate([wdelta, pdelta])
        wfn = np.concatenate([wfn, sim.normal_wall[pi, slot]])
        wft_signed = np.concatenate([wft_signed, pft_signed])
        wft = np.abs(wft_signed)
        wcx = np.concatenate([wcx, sim.pos[pi, 0] + (pr - 0.5 * pdelta) * pn[:, 0]])
        wcz = np.concatenate([wcz, sim.pos[pi, 1] + (pr - 0.5 * pdelta) * pn[:, 1]])
        wn = np.concatenate([wn, pn])
        wrel = np.concatenate([wrel, pdelta / (pr + sim.wall[K.W_PRADIUS])])
    # F = -f_n n + f_t t, t = (-n_z, n_x): as the kernels add it to the particle
    fx = np.concatenate([-fn * nvec[:, 0] - ft_signed * nvec[:, 1], -wfn * wn[:, 0] - wft_signed * wn[:, 1]])
    fz = np.concatenate([-fn * nvec[:, 1] + ft_signed * nvec[:, 0], -wfn * wn[:, 1] + wft_signed * wn[:, 0]])
    d = sim.pos[j] - sim.pos[i]
    bx = np.concatenate([d[:, 0], wcx - sim.pos[wi, 0]])
    bz = np.concatenate([d[:, 1], wcz - sim.pos[wi, 1]])
    zeros = np.zeros(k.size + wi.size)
    return {
        "normal_force": np.concatenate([fn, wfn]),
        "tangential_force": np.concatenate([ft, wft]),
        "particle_i": np.concatenate([i + 1, wi + 1]).astype(np.int64),
        "particle_j": np.concatenate([j + 1, KERNEL_WALL_IDS[ww]]).astype(np.int64),
        "contact_x": np.concatenate([cpx, wcx]),
        "contact_y": zeros,
        "contact_z": np.concatenate([cpz, wcz]),
        "overlap": np.concatenate([delta, wdelta]),
        "force_x": fx,
        "force_y": zeros.copy(),
        "force_z": fz,
        "branch_x": bx,
        "branch_y": zeros.copy(),
        "branch_z": bz,
        "relative_overlap": np.concatenate([rel, wrel]),
    }


def take_snapshot(sim) -> dict:
    """The current state as a snapshot mapping for :func:`granstat.dataset.from_snapshots`.

    :func:`contact_table` (less ``relative_overlap``) plus ``applied_load``
    (N), ``timestep`` (the step count), ``time`` (s), ``piston_position`` (m,
    NaN before the piston is placed), ``mean_relative_overlap`` and
    ``max_relative_overlap`` over all contacts, ``box_volume`` (m^2, the box's
    area walls to piston, once the piston is on), the box (``box_lower``,
    ``box_upper``: x between the side walls, z from the bottom to the piston,
    y unknown; ``box_periodic``: none), ``dt`` (s) and
    ``kinetic_energy`` (J).  Also appends the positions to ``sim.positions``.
    """
    c = contact_table(sim)
    rel = c.pop("relative_overlap")
    snap = dict(c)
    snap.update(
        applied_load=float(sim.wall[K.W_LOAD]),
        timestep=int(sim.step_count),
        time=float(sim.time),
        piston_position=float(sim.wall[K.W_PISTON]) if sim.wall[K.W_PFREE] > 0.5 else float("nan"),
        mean_relative_overlap=float(rel.mean()) if rel.size else 0.0,
        max_relative_overlap=float(rel.max()) if rel.size else 0.0,
    )
    if sim.wall[K.W_PFREE] > 0.5:  # the box the particles are in: width x (piston - bottom), an area
        area = sim.pack.width * (sim.wall[K.W_PISTON] - sim.wall[K.W_BOTTOM])
        snap["box_volume"] = (float(area), {"units": "m^2", "long_name": "area of the box in the x-z plane "
                                            "(walls to the piston)"})
    # the box: x between the side walls, z from the bottom to the piston (unknown before it is placed); the
    # pack is one particle deep in y (no bounds); no axis is periodic
    piston = float(sim.wall[K.W_PISTON]) if sim.wall[K.W_PFREE] > 0.5 else float("nan")
    snap["box_lower"] = np.array([float(sim.wall[K.W_LEFT]), np.nan, float(sim.wall[K.W_BOTTOM])])
    snap["box_upper"] = np.array([float(sim.wall[K.W_RIGHT]), np.nan, piston])
    snap["box_periodic"] = np.zeros(3, dtype=bool)
    snap["dt"] = (sim.current_timestep, {"units": "s", "long_name": "integration time step"})
    snap["kinetic_energy"] = (float(sim.kinetic_energy()), {"units": "J",
                                                            "long_name": "kinetic energy of particles and piston"})
    sim.positions.append(sim.pos.copy())
    return snap
