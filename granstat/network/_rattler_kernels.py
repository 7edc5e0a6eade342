"""Numba kernels of :mod:`granstat.network` (arrays and scalars only, no allocation inside loops)."""

from __future__ import annotations

import numpy as np
from numba import njit


@njit(cache=True)
def remove_rattlers(n_particles, i, j, zmin, contacts, backbone, rattler, keep, queue, start, nbr, cursor):
    """Iterative rattler removal in O(N_p + N_c): a peeling of the contact graph.

    ``i``, ``j``: particle rows of each contact (``j = -1`` for a wall, which
    counts as a contact and is never removed).  Outputs (preallocated):
    ``contacts`` (contacts per particle, walls included), ``backbone`` (the same
    after the removal), ``rattler`` (a particle with fewer than ``zmin``
    contacts, found again after each removal, until none is left), ``keep``
    (contacts between backbone particles or a backbone particle and a wall).
    Work arrays: ``queue`` (n_particles), ``start`` (n_particles + 1),
    ``nbr`` (2 n_contacts: contact index per particle), ``cursor`` (n_particles).
    """
    n_contacts = i.size
    for p in range(n_particles):
        contacts[p] = 0
        rattler[p] = False
        cursor[p] = 0
    for c in range(n_contacts):
        contacts[i[c]] += 1
        if j[c] >= 0:
            contacts[j[c]] += 1
        keep[c] = True
    start[0] = 0
    for p in range(n_particles):
        start[p + 1] = start[p] + contacts[p]
        backbone[p] = contacts[p]
    for c in range(n_contacts):
        a = i[c]
        nbr[start[a] + cursor[a]] = c
        cursor[a] += 1
        b = j[c]
        if b >= 0:
            nbr[start[b] + cursor[b]] = c
            cursor[b] += 1
    head = 0
    tail = 0
    for p in range(n_particles):
        if backbone[p] < zmin:
            rattler[p] = True
            queue[tail] = p
            tail += 1
    while head < tail:
        p = queue[head]
        head += 1
        for s in range(start[p], start[p + 1]):
            c = nbr[s]
            if not keep[c]:
                continue
            keep[c] = False
            q = j[c] if i[c] == p else i[c]
            if q < 0:
                continue
            backbone[q] -= 1
            if not rattler[q] and backbone[q] < zmin:
                rattler[q] = True
                queue[tail] = q
                tail += 1
    for p in range(n_particles):
        if rattler[p]:
            backbone[p] = 0
    return tail


def remove_rattlers_reference(n_particles, i, j, zmin):
    """The definition, in plain NumPy (O(N_c) per sweep): sweep until no particle is below ``zmin``."""
    keep = np.ones(i.size, dtype=bool)
    rattler = np.zeros(n_particles, dtype=bool)
    while True:
        z = np.bincount(i[keep], minlength=n_particles) + np.bincount(j[keep & (j >= 0)], minlength=n_particles)
        new = (z < zmin) & ~rattler
        if not new.any():
            return rattler, keep
        rattler |= new
        keep &= ~rattler[i] & ~np.where(j >= 0, rattler[np.maximum(j, 0)], False)
