"""The static criterion's measures: rattlers, force balance, rest.

A load step is static when, at two consecutive checks (``check_interval``
steps apart; :func:`granstat_dem.protocol.relax`), all of these hold:

- **force balance**: the net force (contacts and gravity) on every
  load-bearing particle is below ``balance_tolerance`` times the force the
  pack carries per particle, ``F_ref = (W + F_p) / N`` (:func:`reference_force`:
  ``W`` the particles' weight, ``F_p`` the load plus the piston's weight,
  ``N`` the number of particles; the mean contact force where there is
  neither), and with friction its net torque below
  ``balance_tolerance F_ref r_i`` (:func:`max_force_imbalance`).  The
  load-bearing particles are those left with at least ``zmin`` contacts
  (walls included) after the iterative removal of rattlers
  (:func:`rattlers`, :func:`granstat.network.find_rattlers`): the fewest
  that can hold a disk in place, d + 1 = 3 without friction, 2 with
  (:func:`backbone_contacts`).  The others (*rattlers*) carry at most their
  own weight: a frictionless sphere on two others may creep for a long time
  before it balances, and a sphere on one contact, rolling without slip,
  oscillates for ever (the contact law has no rolling resistance).  A
  load-bearing particle that is still sliding (in ``"dynamics"``, a sphere
  squeezed between two neighbours can slide down between them for seconds)
  keeps the step going until ``max_time_per_load``, and the snapshot says so
  (``converged = 0``);
- **pack balance**: the residual of the pack's vertical force balance,
  ``|bottom + side-wall friction - weight - piston| / (W + F_p)``
  (:func:`vertical_force_residual`, which includes the rattlers), is below
  ``balance_tolerance`` too;
- **rest**: the kinetic energy of the load-bearing particles and of the
  piston (:func:`load_bearing_kinetic_energy`; in 3D without a sphere's spin
  about the one axis all its contact normals lie on, a motion no contact
  resists, damps or feels: :func:`free_spin_axes`) is below ``ke_threshold``
  times the reference energy ``E_ref = max(W, U)``, where ``W`` is the work
  done by gravity and the load during the step and ``U`` the elastic energy
  stored in the contacts;
- **piston**: the piston's contact force balances ``F + M g`` within
  ``force_tolerance`` (:func:`piston_balanced`).

The snapshot records what was reached: ``converged``, ``max_force_imbalance``,
``unbalanced_force_ratio`` (YADE's), ``vertical_force_residual`` and the
kinetic energy.  Every function takes a
:class:`granstat_dem.simulation.Simulation` ``sim`` and changes nothing.
"""

from __future__ import annotations

import math

import numpy as np

from granstat.network import find_rattlers
from granstat_dem import _kernels as K
from granstat_dem import contacts3d

__all__ = ["backbone_contacts", "rattlers", "load_bearing_kinetic_energy", "free_spin_axes", "mean_contact_force",
           "reference_force", "net_forces", "force_imbalance", "max_force_imbalance", "unbalanced_force_ratio",
           "vertical_force_residual", "piston_balanced"]


def _magnitudes(vectors: np.ndarray) -> np.ndarray:
    """|v| of each row of (N, 2) (``np.hypot``, as the 2D criterion always computed it) or (N, 3) vectors."""
    if vectors.shape[1] == 2:
        return np.hypot(*vectors.T)
    return np.sqrt(np.sum(vectors * vectors, axis=1))


def backbone_contacts(frictional: bool) -> int:
    """zmin of the static criterion: d + 1 = 3 contacts without friction, 2 with."""
    return 2 if frictional else 3


def rattlers(sim) -> np.ndarray:
    """(N,) bool: the particles left out of the force criterion.

    :func:`granstat.network.find_rattlers` (iterative removal, walls never
    removed) with ``zmin`` = :func:`backbone_contacts`.
    """
    i, j = sim.contact_rows()
    return find_rattlers(sim.pack.n_particles, i, j, backbone_contacts(sim.frictional))[0]


def load_bearing_kinetic_energy(sim, rattler=None) -> float:
    """Kinetic energy (J) of the particles that are not rattlers, and of the piston.

    In 3D a sphere's spin about the axis of :func:`free_spin_axes` is left
    out: no contact resists it, so nothing damps it, and no force depends on
    it (a sphere between the floor and the piston, spinning about the
    vertical, spins for ever at a static state).
    ``rattler``: :func:`rattlers`, when the caller has it already.
    """
    keep = ~(rattlers(sim) if rattler is None else rattler)
    ke = 0.5 * float(np.sum(sim.mass[keep] * np.sum(sim.vel[keep] ** 2, axis=1)))
    omega = sim.omega
    if omega.ndim == 2:  # 3D: angular velocity vectors, less their free spin
        axes = free_spin_axes(sim)
        free = np.flatnonzero(np.any(axes != 0.0, axis=1))
        if free.size:
            omega = omega.copy()
            omega[free] -= np.sum(omega[free] * axes[free], axis=1)[:, None] * axes[free]
    spin = omega[keep] ** 2
    if spin.ndim == 2:
        spin = np.sum(spin, axis=1)
    ke += 0.5 * float(np.sum(spin / sim.inv_inertia[keep]))
    return ke + 0.5 * sim.wall[K.W_PMASS] * sim.wall[K.W_PVEL] ** 2


#: Contact normals this close to parallel (|cos| above it, an angle below 4.5e-5 rad) share one axis.
COLLINEAR = 1.0 - 1e-9


def free_spin_axes(sim) -> np.ndarray:
    """(N, 3): the unit axis about which each sphere of a 3D ``sim`` spins freely, zeros where none.

    A sphere's rotation about a unit axis ``a`` through its centre moves the
    point of a contact of normal ``n`` at ``omega R (a x n)``: not at all where
    ``n`` is parallel to ``a``.  So a sphere whose contact normals all lie on one
    axis (one contact, or two facing ones: the floor and the piston, a sphere
    above and one below) can spin about it with no tangential force, no torque
    and no damping.  That axis is returned (the first contact's normal), for
    spheres with at least one contact.
    """
    n = sim.pack.n_particles
    axes = np.zeros((n, 3))
    rows, normals = contacts3d.contact_normals(sim)
    if not rows.size:
        return axes
    order = np.argsort(rows, kind="stable")
    rows, normals = rows[order], normals[order]
    touched, first = np.unique(rows, return_index=True)
    reference = np.zeros((n, 3))
    reference[touched] = normals[first]
    collinear = np.abs(np.sum(normals * reference[rows], axis=1)) >= COLLINEAR
    other = np.bincount(rows[~collinear], minlength=n) > 0
    free = touched[~other[touched]]
    axes[free] = reference[free]
    return axes


def mean_contact_force(sim) -> float:
    """Mean magnitude (N) of the contact forces (pairs and walls), 0 without contacts."""
    fn = sim.normal_pair[: sim.n_pairs]
    fn = fn[fn > 0]
    wall = sim.normal_wall[sim.normal_wall > 0]
    count = fn.size + wall.size
    return float(fn.sum() + wall.sum()) / count if count else 0.0


def reference_force(sim) -> float:
    """``F_ref = (W + F_p) / N`` (N): the force the pack carries per particle.

    ``W`` is the particles' weight and ``F_p`` the load plus the piston's
    weight once the piston is on; the mean contact force when both are 0
    (no gravity, no load), and 0 without any contact either.
    """
    g = abs(sim.params[K.P_GRAVITY])
    total = float(sim.mass.sum()) * g
    if sim.wall[K.W_PFREE] > 0.5:
        total += sim.wall[K.W_LOAD] + sim.wall[K.W_PMASS] * g
    if total > 0:
        return total / sim.pack.n_particles
    return mean_contact_force(sim)


def net_forces(sim) -> np.ndarray:
    """(N, 2) or (N, 3) net force (N) on each particle, contacts and gravity (along the last axis, z)."""
    f = sim.force.copy()
    f[:, -1] -= sim.mass * sim.params[K.P_GRAVITY]
    gravity_x = getattr(sim, "gravity_x", 0.0)
    if gravity_x:
        f[:, 0] += sim.mass * gravity_x
    return f


def force_imbalance(sim) -> np.ndarray:
    """(N,) net force on each particle (contacts and gravity) over :func:`reference_force`.

    With friction, the larger of that and the net torque over
    ``F_ref r_i``.  0 for every particle of a static pack.
    """
    unit = reference_force(sim)
    net = _magnitudes(net_forces(sim))
    if sim.frictional:
        net = np.maximum(net, (np.abs(sim.torque) if sim.torque.ndim == 1 else _magnitudes(sim.torque)) / sim.radius)
    if unit > 0:
        return net / unit
    return np.where(net > 0, np.inf, 0.0)


def max_force_imbalance(sim, rattler=None) -> float:
    """The largest :func:`force_imbalance` of a load-bearing particle (the static criterion's measure).

    ``rattler``: :func:`rattlers`, when the caller has it already.
    """
    ratio = force_imbalance(sim)[~(rattlers(sim) if rattler is None else rattler)]
    return float(ratio.max()) if ratio.size else 0.0


def unbalanced_force_ratio(sim) -> float:
    """YADE's unbalanced force: mean |F_net| of the load-bearing particles over the mean contact force.

    Rattlers (:func:`rattlers`) are left out of the mean; ``inf`` without
    contacts.  0 in a static pack.
    """
    keep = ~rattlers(sim)
    mean_contact = mean_contact_force(sim)
    if not keep.any() or mean_contact == 0:
        return math.inf
    net = _magnitudes(net_forces(sim)[keep])
    return float(net.mean()) / mean_contact


def vertical_force_residual(sim) -> float:
    """``|sum_i F_net,z,i| / (weight + piston force)``: the pack's vertical force balance.

    The pair forces cancel in the sum, which is therefore the bottom
    wall's force plus the side walls' vertical friction minus the weight
    and the piston's force on the pack.
    """
    weight = float(sim.mass.sum()) * sim.params[K.P_GRAVITY]
    piston = float(sim.wall[K.W_PFORCE]) if sim.wall[K.W_PFREE] > 0.5 else 0.0
    total = weight + piston
    return abs(float(net_forces(sim)[:, -1].sum())) / total if total > 0 else 0.0


def piston_balanced(sim) -> bool:
    """``|F_contacts - (load + M g)| <= force_tolerance (load + M g)`` for a free piston (True otherwise)."""
    if sim.wall[K.W_PFREE] < 0.5 or sim.force_tolerance is None:
        return True
    target = sim.wall[K.W_LOAD] + sim.wall[K.W_PMASS] * sim.params[K.P_GRAVITY]
    return abs(sim.wall[K.W_PFORCE] - target) <= sim.force_tolerance * abs(target)
