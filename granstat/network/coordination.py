"""Coordination numbers and rattlers.

A particle's coordination number z is its number of contacts, wall contacts
included (every contact the dataset lists counts, as LAMMPS ``compute
contact/atom`` counts overlaps).  Rattlers are found iteratively: every
particle with fewer than ``zmin`` contacts is removed with its contacts, which
lowers its neighbours' z, and so on until no particle is left below ``zmin``
(a peeling of the contact graph, O(N_p + N_c) in :mod:`granstat.network._rattler_kernels`).
Walls are never removed.  The backbone is what remains.

Default ``zmin``, per snapshot: ``d + 1`` for frictionless data (no
tangential force known, or all zero: a frictionless particle needs d + 1
contacts to be stable), ``2`` with friction (the usual criterion for
frictional packs: a particle with one contact cannot be loaded in
equilibrium).  The choice changes a lot: see ``docs/paper.md``.
"""

from __future__ import annotations

import numpy as np
import xarray as xr

from granstat.dataset import contact_slice, n_snapshots
from granstat.errors import InputError
from granstat.network import _arguments as check
from granstat.network import _rattler_kernels
from granstat.network.contacts import dimension_known, particle_ids, snapshot_contacts, spatial_axes

__all__ = ["coordination", "rattler_mask", "backbone", "default_zmin", "criterion_text"]


def default_zmin(ds: xr.Dataset, k: int, d: int) -> int:
    """d + 1 for frictionless snapshot ``k`` (tangential forces absent, NaN or all zero), else 2.

    A frictionless dataset that does not say its dimension (no ``spatial_axes``,
    vectors or positions) is an :class:`InputError` asking for ``zmin``.
    """
    frictional = False
    if "tangential_force" in ds.variables:
        ft = np.asarray(ds["tangential_force"].values[contact_slice(ds, k)])
        frictional = bool(np.any(np.nan_to_num(ft) > 0))
    if frictional:
        return 2
    if not dimension_known(ds):
        raise InputError("the default rattler criterion of frictionless data is d + 1, but the dataset does not "
                         "say its dimension (no positions, branch vectors or spatial_axes attribute): give zmin",
                         parameter="zmin")
    return d + 1


def criterion_text(zmin: int, default: bool, d: int) -> str:
    why = (" (default: d + 1 for frictionless data)" if zmin == d + 1 else " (default: 2 with friction)") \
        if default else " (given)"
    return f"iterative removal of particles with fewer than zmin = {zmin} contacts, walls counted{why}"


#: The largest rattler criterion: more contacts than any particle of a pack can have (a 3D sphere has at most
#: 12 touching neighbours of its size; a polydisperse pack's large ones a few dozen).
MAX_ZMIN = 10_000


def check_zmin(zmin):
    """``zmin`` as an int in [0, MAX_ZMIN], None passing; an InputError naming it otherwise (never a numba error)."""
    if zmin is None:
        return None
    return check.whole(zmin, "zmin", minimum=0, maximum=MAX_ZMIN)


def peel(c, zmin):
    """``(contacts, backbone, rattler, keep)`` of snapshot record ``c``; a particle not of this snapshot
    (:attr:`~granstat.network.contacts.Contacts.present` False) is no rattler."""
    contacts, backbone, rattler, keep = _peel_rows(c.ids.size, c.i, c.j, zmin)
    if c.present is not None:
        rattler &= c.present
    return contacts, backbone, rattler, keep


def _peel_rows(n_p, i, j, zmin):
    n_c = i.size
    contacts = np.zeros(n_p, dtype=np.int64)
    backbone = np.zeros(n_p, dtype=np.int64)
    rattler = np.zeros(n_p, dtype=np.bool_)
    keep = np.zeros(n_c, dtype=np.bool_)
    _rattler_kernels.remove_rattlers(n_p, i, j, zmin, contacts, backbone, rattler, keep,
                             np.empty(n_p, dtype=np.int64), np.empty(n_p + 1, dtype=np.int64),
                             np.empty(2 * n_c, dtype=np.int64), np.empty(n_p, dtype=np.int64))
    return contacts, backbone, rattler, keep


def find_rattlers(n_particles: int, particle_i, particle_j, zmin: int):
    """Iterative rattler removal on bare arrays: ``(rattler per particle, backbone mask per contact)``.

    A particle with fewer than ``zmin`` contacts is removed with its
    contacts, which may leave a neighbour below ``zmin``; this repeats until no
    particle is left below it.  O(N_p + N_c) (numba).  For simulations that
    check their own state (the DEM's stop criterion) without building a
    dataset; :func:`coordination` is the same on a dataset.

    Parameters
    ----------
    n_particles : int
        N_p, the number of particles.
    particle_i, particle_j : array_like of int
        The 0-based particle rows of each contact's two bodies, ``particle_j = -1``
        for a wall (a wall counts as a contact and is never removed).
    zmin : int
        The least number of contacts a backbone particle has.

    Returns
    -------
    rattler : numpy.ndarray of bool
        True for each rattler, one per particle.
    backbone : numpy.ndarray of bool
        True for each contact the backbone keeps, one per contact.
    """
    i = np.ascontiguousarray(particle_i, dtype=np.int64)
    j = np.ascontiguousarray(particle_j, dtype=np.int64)
    if i.shape != j.shape or i.ndim != 1:
        raise InputError("particle_i and particle_j must be 1-D arrays of the same length", parameter="particle_i")
    if i.size and (i.min() < 0 or i.max() >= n_particles or j.max() >= n_particles or j.min() < -1):
        raise InputError(f"particle rows must lie in [0, {n_particles}) (particle_j = -1 for a wall)",
                         parameter="particle_i")
    _, _, rattler, keep = _peel_rows(int(n_particles), i, j, int(zmin))
    return rattler, keep


def rattler_mask(ds: xr.Dataset, k: int, zmin: int | None = None):
    """Snapshot ``k``: ``(rattler per particle, backbone mask per contact, zmin used, criterion text)``.

    Parameters
    ----------
    ds : xarray.Dataset
        The canonical contact dataset.
    k : int
        The snapshot's position (0-based).
    zmin : int, optional
        The rattler criterion: a particle with fewer contacts is a rattler; default
        d + 1 frictionless, 2 frictional (:func:`coordination`).

    Returns
    -------
    rattler : numpy.ndarray of bool
        True for each rattler, one per particle.
    backbone : numpy.ndarray of bool
        One per contact: True for contacts between two backbone particles or a
        backbone particle and a wall (the contacts :func:`backbone` keeps).
    zmin : int
        The zmin used.
    criterion : str
        The criterion in words (the results' ``rattler_criterion``).
    """
    zmin = check_zmin(zmin)
    axes = spatial_axes(ds)
    c = snapshot_contacts(ds, k, what="the rattler search", axes=axes)
    z = default_zmin(ds, c.k, len(axes)) if zmin is None else zmin
    _, _, rattler, keep = peel(c, z)
    return rattler, keep, z, criterion_text(z, zmin is None, len(axes))


def backbone(ds: xr.Dataset, zmin: int | None = None) -> xr.Dataset:
    """The backbone's contact dataset: ``ds`` without the contacts of its rattlers, every snapshot.

    ``gs.fit(gs.network.backbone(ds))`` fits P(f) of the backbone, normalized by
    the backbone's own mean force, and says how many contacts it kept of how many
    (a warning, the table's ``n_total``, the report).

    Parameters
    ----------
    ds : xarray.Dataset
        The canonical contact dataset (every snapshot is used).
    zmin : int, optional
        The rattler criterion (:func:`coordination`; default d + 1 frictionless,
        2 frictional, per snapshot).

    Returns
    -------
    xarray.Dataset
        The contacts of :func:`rattler_mask` (between two backbone particles, or a
        backbone particle and a wall); ``contact_count`` follows, the particle data
        stay.  The attribute ``rattler_criterion`` says which criterion ran (per
        snapshot where they differ); the variables ``contact_count_with_rattlers``
        and ``rattler_zmin`` (snapshot) keep each snapshot's contacts before the
        removal and the zmin it used.
    """
    n = n_snapshots(ds)
    keep = np.zeros(int(ds.sizes.get("contact", 0)), dtype=bool)
    counts = np.zeros(n, dtype=np.int64)
    zmins = np.zeros(n, dtype=np.int64)
    texts = {}
    for k in range(n):
        _, mask, zmins[k], texts[k] = rattler_mask(ds, k, zmin)
        keep[contact_slice(ds, k)] = mask
        counts[k] = int(np.count_nonzero(mask))
    before = ds["contact_count"].values.astype(np.int64)
    out = ds.isel(contact=np.flatnonzero(keep))
    out["contact_count"] = out["contact_count"].copy(data=counts)
    if "contact_count_with_rattlers" not in ds:  # a backbone of a backbone keeps the first count
        out["contact_count_with_rattlers"] = (("snapshot",), before, {
            "units": "1", "long_name": "contacts of the snapshot before its rattlers' were left out"})
    out["rattler_zmin"] = (("snapshot",), zmins, {
        "units": "1", "long_name": "zmin of the rattler removal: particles with fewer contacts are rattlers"})
    unique = set(texts.values())
    out.attrs["rattler_criterion"] = unique.pop() if len(unique) == 1 else "; ".join(
        f"snapshot {k}: {text}" for k, text in texts.items())
    return out


def coordination(ds: xr.Dataset, zmin: int | None = None) -> xr.Dataset:
    """Contacts per particle, rattlers and the mean coordination of every snapshot.

    A snapshot without contacts gives NaN means and zero counts.

    Parameters
    ----------
    ds : xarray.Dataset
        The canonical contact dataset (every snapshot is used).
    zmin : int, optional
        The rattler criterion: particles with fewer contacts are removed, iteratively
        (see the module docstring).  Default d + 1 frictionless, 2 frictional, per
        snapshot; the criterion is in each variable's ``rattler_criterion`` attribute.

    Returns
    -------
    xarray.Dataset
        With coordinate ``particle_id``:

        * ``contacts`` (snapshot, particle): z_p, contacts of each particle, walls included;
        * ``pair_contacts`` (snapshot, particle): its particle-particle contacts only, what LAMMPS's
          ``compute contact/atom`` counts (it does not see ``fix wall/gran`` contacts);
        * ``backbone_contacts`` (snapshot, particle): its contacts left after the rattler removal (0 for rattlers);
        * ``rattler`` (snapshot, particle): True for rattlers;
        * ``z_mean`` (snapshot): Z = (1/N_p) sum_p z_p = (2 N_pp + N_pw) / N_p over all particles;
        * ``z_backbone`` (snapshot): the same over the backbone (its particles and contacts);
        * ``rattler_fraction`` (snapshot): N_rattlers / N_p;
        * ``rattler_contact_fraction`` (snapshot): share of the contacts that touch a rattler;
        * ``coordination_distribution`` (snapshot, coordination_number): P(z), the fraction of particles with z contacts;
        * ``particle_count``, ``zmin`` (snapshot).
    """
    zmin_given = check_zmin(zmin)
    axes = spatial_axes(ds)
    d = len(axes)
    ids = particle_ids(ds)
    n_s = n_snapshots(ds)
    n_p = ids.size
    contacts = np.zeros((n_s, n_p), dtype=np.int64)
    pair_contacts = np.zeros((n_s, n_p), dtype=np.int64)
    backbone = np.zeros((n_s, n_p), dtype=np.int64)
    rattler = np.zeros((n_s, n_p), dtype=bool)
    z_mean = np.full(n_s, np.nan)
    z_back = np.full(n_s, np.nan)
    r_frac = np.full(n_s, np.nan)
    rc_frac = np.full(n_s, np.nan)
    zmins = np.zeros(n_s, dtype=np.int64)
    n_here = np.zeros(n_s, dtype=np.int64)  # the particles of each snapshot (a pooled sweep's differ)
    presents: list = []
    criteria = []
    for k in range(n_s):
        c = snapshot_contacts(ds, k, what="coordination", ids=ids, axes=axes)
        z = default_zmin(ds, k, d) if zmin_given is None else zmin_given
        zmins[k] = z
        criteria.append(criterion_text(z, zmin_given is None, d))
        contacts[k], backbone[k], rattler[k], keep = peel(c, z)
        if n_p and c.pair.any():
            pair_contacts[k] = np.bincount(np.concatenate([c.i[c.pair], c.j[c.pair]]), minlength=n_p)
        n_here[k] = c.n_particles
        presents.append(c.present)
        if n_here[k]:
            z_mean[k] = contacts[k].sum() / n_here[k]
            r_frac[k] = rattler[k].sum() / n_here[k]
            alive = ~rattler[k] if c.present is None else c.present & ~rattler[k]
            if alive.any():
                z_back[k] = backbone[k][alive].sum() / alive.sum()
        if c.n:
            rc_frac[k] = float(np.count_nonzero(~keep)) / c.n
    zmax = int(contacts.max(initial=0))
    dist = np.full((n_s, zmax + 1), np.nan)
    for k in range(n_s):
        if n_here[k]:
            counted = contacts[k] if presents[k] is None else contacts[k][presents[k]]
            dist[k] = np.bincount(counted, minlength=zmax + 1)[: zmax + 1] / n_here[k]
    criterion = criteria[0] if len(set(criteria)) == 1 else "; ".join(
        f"snapshot {k}: {text}" for k, text in enumerate(criteria))
    common = {"rattler_criterion": criterion}
    return xr.Dataset(
        {
            "contacts": (("snapshot", "particle"), contacts,
                         {"units": "1", "long_name": "contacts per particle (walls included)"}),
            "pair_contacts": (("snapshot", "particle"), pair_contacts,
                              {"units": "1", "long_name": "particle-particle contacts per particle (LAMMPS "
                               "compute contact/atom)"}),
            "backbone_contacts": (("snapshot", "particle"), backbone,
                                  {"units": "1", "long_name": "contacts per particle in the backbone", **common}),
            "rattler": (("snapshot", "particle"), rattler, {"units": "1", "long_name": "rattler", **common}),
            "z_mean": ("snapshot", z_mean, {"units": "1", "long_name": "mean coordination number Z"}),
            "z_backbone": ("snapshot", z_back, {"units": "1", "long_name": "mean coordination of the backbone",
                                                **common}),
            "rattler_fraction": ("snapshot", r_frac, {"units": "1", "long_name": "fraction of rattlers", **common}),
            "rattler_contact_fraction": ("snapshot", rc_frac, {"units": "1", "long_name":
                                                               "fraction of contacts touching a rattler", **common}),
            "coordination_distribution": (("snapshot", "coordination_number"), dist,
                                          {"units": "1", "long_name": "fraction of particles with z contacts P(z)"}),
            "particle_count": ("snapshot", n_here,
                               {"units": "1", "long_name": "number of particles"}),
            "zmin": ("snapshot", zmins, {"units": "1", "long_name": "rattler criterion: fewest contacts kept",
                                         **common}),
        },
        coords={"particle_id": ("particle", ids, {"units": "1", "long_name": "particle id"}),
                "coordination_number": ("coordination_number", np.arange(zmax + 1), {"units": "1", "long_name": "coordination number z"})},
        attrs={"rattler_criterion": criterion, "spatial_axes": " ".join(axes)},
    )
