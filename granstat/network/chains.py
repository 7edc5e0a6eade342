"""Force chains (Peters et al. 2005) and the percolation of strong contacts.

**Force chains.**  After J. F. Peters, M. Muthuswamy, J. Wibowo and A. Tordesillas,
"Characterization of force chains in granular material", Phys. Rev. E 72,
041307 (2005).  For every particle p of a snapshot the particle stress
(:func:`granstat.network.particle_stress`)::

    sigma^p = -(1/V_p) sum_{c in p} r^{pc} (x) f^{pc}          (Pa; N/m in 2D)

is diagonalised; sigma^p_1 is its most compressive principal stress and
``v^p`` the unit principal direction.  A particle is *loaded* when
``sigma^p_1 > s_min``, with ``s_min`` the mean of sigma_1 over all particles
(``min_stress="mean"``, Peters' criterion), a given stress (Pa, N/m in 2D),
or 0 (``min_stress=None``: every particle in compression, as the batch runs
of Force-Chain Finder).  A particle-particle contact c between loaded i and j,
of unit direction ``n_c = l_c / |l_c|``, *links* them when::

    |n_c . v^i| >= cos(angle)  and  |n_c . v^j| >= cos(angle)              (1)

(the contact lies within ``angle`` degrees of both principal directions).
Chains are the connected groups of linked particles with at least
``min_length`` particles (scipy's ``connected_components`` on the link graph:
O(N_p + N_c)).  Walls never link.

For each chain: its ``chain_length`` (particles), its ``chain_extent`` (m):
the span of its particles' centres along its direction (``(n - 1) d`` for a
straight chain of n touching spheres of diameter d), its direction (the
principal axis of the links' fabric ``sum n_c (x) n_c``) and
``chain_orientation``, the angle of that direction from the vertical
(degrees, 0 to 90), and ``chain_force`` (N), the sum of the normal forces of
its links.  Per snapshot: ``n_chains``, the mean length, ``chain_particle_fraction``,
``chain_contact_fraction`` (links among the particle-particle contacts),
``chain_force_fraction`` (their share of sum f_n over particle-particle contacts)
and ``chain_stress_share`` (their share of the trace of the pair virial
``-sum l (x) f``: the fraction of the pressure the chains carry).

**Percolation.**  The simpler criterion: keep the particle-particle contacts
with ``f = F_n / <F_n> > t`` and find the clusters they connect, for every
threshold t at once (union-find over the contacts sorted by force, O(N_c log N_c)):
the size of the largest cluster against t, the number of clusters, and whether a
cluster spans the pack vertically.
"""

from __future__ import annotations

import numpy as np
import xarray as xr
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import connected_components

from granstat.dataset import contact_slice, n_snapshots
from granstat.errors import InputError
from granstat.network import _arguments as check
from granstat.network._chain_kernels import accumulate_particle_moments, most_compressive, percolation_sweep
from granstat.network.contacts import (minimum_image, particle_ids, periods, positions, radii, snapshot_contacts,
                                       spatial_axes, unit_and_length, up_axis)
from granstat.network.stress import lever_arms

__all__ = ["force_chains", "percolation", "snapshot_particle_stress", "chains_of"]


def snapshot_particle_stress(ds: xr.Dataset, k: int, c, axes, lever_arm: str = "contact_point") -> np.ndarray:
    """(N_p, d, d) particle stress of snapshot ``k`` (Pa; N/m in 2D) from a Contacts record with vectors.

    The definition of :func:`granstat.network.particle_stress` (lever arms from
    the centre to the contact point, or ``lever_arm="overlap"``: ``(r -
    overlap/2)`` along the line of centres), for one snapshot.
    """
    r = radii(ds, k)
    if r is None:
        raise InputError("force chains need the particle radii (radius): the particle stress is per volume",
                         parameter="radius")
    d = len(axes)
    n_p = c.ids.size
    sl = contact_slice(ds, k)
    arm_i, arm_j = lever_arms(ds, k, sl, c, r, axes, lever_arm)

    flat = np.empty((n_p, d, d))
    j = np.where(c.pair, c.j, -1)
    accumulate_particle_moments(c.i, j, np.ascontiguousarray(arm_i), np.ascontiguousarray(arm_j),
                                np.ascontiguousarray(c.force), flat)
    vp = (4.0 / 3.0) * np.pi * r**3 if d == 3 else np.pi * r**2
    with np.errstate(invalid="ignore", divide="ignore"):
        return flat / vp[:, None, None]


def _most_compressive(sigma: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """sigma_1 (N_p,) and unit v (N_p, d) of the symmetric part of each (d, d) tensor (closed form, numba).

    2D: the larger root of the characteristic polynomial; 3D: Smith's
    trigonometric formula, the eigenvector from cross products of the rows of
    sigma - sigma_1 I.  Checked against ``numpy.linalg.eigh`` in the tests.
    """
    sigma = np.ascontiguousarray(sigma, dtype=np.float64)
    s1 = np.empty(sigma.shape[0])
    v = np.empty(sigma.shape[:2])
    if sigma.shape[0]:
        most_compressive(sigma, s1, v)
    return s1, v


def _most_compressive_raw(sigma: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """sigma_1 (N_p,) and unit v (N_p, d) of the raw (non-symmetric) tensors, as Force-Chain Finder takes them.

    The eigenvalues of each tensor (LAPACK ``geev``); sigma_1 is the largest
    real one (compression positive: FCF's most negative eigenvalue of its
    tension-positive tensor), v its eigenvector (real, unit).  A tensor with
    no real eigenvalue (2D only) or with NaN entries gives NaN.
    """
    n, d = sigma.shape[0], sigma.shape[-1]
    s1 = np.full(n, np.nan)
    v = np.full((n, d), np.nan)
    finite = np.all(np.isfinite(sigma), axis=(1, 2))
    if finite.any():
        # FCF's tensor is sum f (x) lever arm: the transpose of granstat's lever arm (x) force
        w, vec = np.linalg.eig(np.swapaxes(sigma[finite], -1, -2))
        real = np.abs(w.imag) <= 1e-15  # FCF's epsilon: a real eigenvalue of a real matrix has imag exactly 0
        candidate = np.where(real, w.real, -np.inf)
        best = np.argmax(candidate, axis=1)
        rows = np.arange(best.size)
        value = candidate[rows, best]
        direction = vec[rows, :, best].real
        norm = np.linalg.norm(direction, axis=1)
        with np.errstate(invalid="ignore", divide="ignore"):
            direction = direction / norm[:, None]
        value = np.where(np.isfinite(value), value, np.nan)
        s1[finite] = value
        v[finite] = direction
    return s1, v


TENSORS = ("symmetric", "raw")


def _threshold(s1: np.ndarray, min_stress) -> float:
    if min_stress is None:
        return 0.0
    if isinstance(min_stress, str):
        if min_stress != "mean":
            raise InputError(f"min_stress must be 'mean', a stress (Pa, N/m in 2D) or None, got {min_stress!r}",
                             parameter="min_stress")
        finite = s1[np.isfinite(s1)]
        return float(finite.mean()) if finite.size else 0.0
    value = check.number(min_stress, "min_stress")
    if not np.isfinite(value):
        raise InputError(f"min_stress must be finite, got {min_stress!r}", parameter="min_stress")
    return value


def chains_of(c, s1, v, pos, *, angle: float, s_min: float, min_length: int, up: int, period=None):
    """Peters' chains of one snapshot (arrays in, dict of arrays out): the kernel of :func:`force_chains`.

    ``c``: Contacts with vectors; ``s1``, ``v``: most compressive principal stress
    and direction per particle; ``pos`` (N_p, d) centres or None; ``period``
    (d,) the box's periods (m, 0 along bounded axes): a chain's centres are
    taken at their minimum image from its first particle, so a chain that
    crosses a periodic face keeps its extent (exact for chains shorter than
    half the box).
    """
    n_p = c.ids.size
    loaded = np.isfinite(s1) & (s1 > s_min) & (s1 > 0)
    pair = c.pair & (c.j >= 0)
    link = np.zeros(c.n, dtype=bool)
    if pair.any():
        unit, _ = unit_and_length(c.branch[pair])
        cos_max = np.cos(np.radians(angle))
        i, j = c.i[pair], c.j[pair]
        ok = loaded[i] & loaded[j]
        ci = np.abs(np.einsum("nd,nd->n", unit, np.nan_to_num(v[i])))
        cj = np.abs(np.einsum("nd,nd->n", unit, np.nan_to_num(v[j])))
        link[np.flatnonzero(pair)] = ok & (ci >= cos_max - 1e-12) & (cj >= cos_max - 1e-12)
    li, lj = c.i[link], c.j[link]
    graph = coo_matrix((np.ones(li.size), (li, lj)), shape=(n_p, n_p))
    _, comp = connected_components(graph, directed=False)
    size = np.bincount(comp, minlength=n_p)
    in_chain = size[comp] >= max(int(min_length), 2)
    # relabel chains 0..n-1 by their smallest particle row (deterministic)
    label = np.full(n_p, -1, dtype=np.int64)
    roots = np.unique(comp[in_chain])
    lookup = np.full(comp.max(initial=-1) + 1, -1, dtype=np.int64)
    lookup[roots] = np.arange(roots.size)
    label[in_chain] = lookup[comp[in_chain]]
    n_chains = roots.size
    contact_label = np.full(c.n, -1, dtype=np.int64)
    chain_link = link.copy()
    chain_link[link] = label[li] >= 0
    contact_label[chain_link] = label[c.i[chain_link]]
    d = c.d
    length = np.bincount(label[label >= 0], minlength=n_chains).astype(np.int64)
    force = np.bincount(contact_label[chain_link], weights=c.fn[chain_link], minlength=n_chains)
    direction = np.full((n_chains, d), np.nan)
    extent = np.full(n_chains, np.nan)
    if n_chains:
        unit, _ = unit_and_length(c.branch[chain_link])
        fab = np.zeros((n_chains, d, d))
        for a in range(d):
            for b in range(d):
                fab[:, a, b] = np.bincount(contact_label[chain_link], weights=unit[:, a] * unit[:, b],
                                           minlength=n_chains)
        _, vec = np.linalg.eigh(fab)
        direction = vec[:, :, -1]
        direction *= np.where(direction[:, up] < 0, -1.0, 1.0)[:, None]
        if pos is not None:
            member = label >= 0
            centres = pos[member]
            if period is not None and np.any(period > 0):
                first = np.full(n_chains, -1, dtype=np.int64)
                rows = np.flatnonzero(member)
                first[label[rows[::-1]]] = rows[::-1]  # the lowest row of each chain
                ref = pos[first[label[member]]]
                centres = ref + minimum_image(centres - ref, period)
            proj = np.einsum("nd,nd->n", centres, direction[label[member]])
            hi = np.full(n_chains, -np.inf)
            lo = np.full(n_chains, np.inf)
            np.maximum.at(hi, label[member], proj)
            np.minimum.at(lo, label[member], proj)
            extent = hi - lo
    orientation = np.degrees(np.arccos(np.clip(np.abs(direction[:, up]), 0.0, 1.0))) if n_chains else np.zeros(0)
    pairs = c.pair
    total_f = c.fn[pairs].sum()
    virial = -np.einsum("nd,nd->n", c.branch, c.force)  # trace of -l (x) f per contact
    total_v = virial[pairs].sum()
    return {
        "label": label, "contact_label": contact_label, "n_chains": n_chains, "length": length,
        "extent": extent, "orientation": orientation, "direction": direction, "force": force,
        "loaded": loaded,
        "particle_fraction": float((label >= 0).sum() / n_p) if n_p else np.nan,
        "contact_fraction": float(chain_link.sum() / pairs.sum()) if pairs.any() else np.nan,
        "force_fraction": float(c.fn[chain_link].sum() / total_f) if total_f > 0 else np.nan,
        "stress_share": float(virial[chain_link].sum() / total_v) if total_v != 0 else np.nan,
    }


def _check_chain_arguments(angle, min_length):
    check.number(angle, "angle", minimum=0.0, maximum=90.0)
    check.whole(min_length, "min_length", minimum=2)


def force_chains(ds: xr.Dataset, angle: float = 45.0, min_stress="mean", min_length: int = 3,
                 tensor: str = "symmetric", lever_arm: str = "contact_point") -> xr.Dataset:
    """Force chains of every snapshot after Peters et al. (2005): see the module docstring for the criterion (1).

    Parameters
    ----------
    ds : xarray.Dataset
        The canonical contact dataset (every snapshot is used).
    tensor : {"symmetric", "raw"}
        ``"symmetric"`` (default): diagonalise the symmetric part of each
        particle stress; ``"raw"``: the raw (non-symmetric) tensor, its
        largest real eigenvalue and that eigenvector, as Force-Chain Finder
        does.
    lever_arm : {"contact_point", "overlap"}
        ``"contact_point"`` (default): from the centre to the contact point
        where known, else ``(r - overlap/2)`` along the line of centres;
        ``"overlap"``: always ``(r - overlap/2)`` along the line of centres
        (Force-Chain Finder's lever arm).  With ``tensor="raw"``,
        ``lever_arm="overlap"``, ``min_stress=None`` and ``angle`` = 45, 30
        or 22.5 degrees, the chains of Force-Chain Finder's own periodic
        LIGGGHTS pack are FCF's, particle for particle
        (``tests/network/test_fcf.py``).
    angle : float
        Largest angle (degrees, default 45) between a contact and the most compressive
        principal directions of both its particles for the contact to link them.
    min_stress : "mean", float or None
        ``"mean"`` (default; Peters: only particles whose most compressive principal
        stress exceeds the mean over all particles), a stress (Pa; N/m in 2D)
        or None (every particle in compression).
    min_length : int
        Fewest particles in a chain (>= 2; default 3).

    Returns
    -------
    xarray.Dataset
        ``chain`` (snapshot, particle): the chain label (0, 1, ...; -1 for none),
        coordinate ``particle_id``; ``contact_chain`` (contact): the chain a
        contact belongs to (-1 for none), along the dataset's ``contact``
        dimension; ``n_chains`` (snapshot); per chain, along ``chain_index``
        (padded with -1 / NaN past ``n_chains``): ``chain_length`` (particles),
        ``chain_extent`` (m), ``chain_orientation`` (degrees from the
        vertical), ``chain_force`` (N); per snapshot ``mean_chain_length``
        (particles), ``mean_chain_extent`` (m), ``chain_particle_fraction``,
        ``chain_contact_fraction``, ``chain_force_fraction``,
        ``chain_stress_share`` and ``stress_threshold`` (the s_min used);
        ``chain_length_distribution`` (snapshot, chain_size): number of chains
        of each size.

    Needs force and branch vectors (or positions and frictionless data) and
    radii; otherwise an :class:`InputError` says what is missing.  A snapshot
    with no contacts has ``n_chains = 0``.
    """
    _check_chain_arguments(angle, min_length)
    if tensor not in TENSORS:
        raise InputError(f"tensor must be one of {', '.join(TENSORS)}, got {tensor!r}", parameter="tensor")
    axes = spatial_axes(ds)
    d = len(axes)
    up = up_axis(axes)
    ids = particle_ids(ds)
    n_s = n_snapshots(ds)
    n_p = ids.size
    labels = np.full((n_s, n_p), -1, dtype=np.int64)
    contact_chain = np.full(ds.sizes.get("contact", 0), -1, dtype=np.int64)
    results = []
    thresholds = np.full(n_s, np.nan)
    for k in range(n_s):
        c = snapshot_contacts(ds, k, vectors=True, what="the force chains", ids=ids, axes=axes)
        sigma = snapshot_particle_stress(ds, k, c, axes, lever_arm)
        s1, v = _most_compressive(sigma) if tensor == "symmetric" else _most_compressive_raw(sigma)
        thresholds[k] = _threshold(s1, min_stress)
        res = chains_of(c, s1, v, positions(ds, k, axes), angle=angle, s_min=thresholds[k],
                        min_length=min_length, up=up, period=periods(ds, k, axes))
        labels[k] = res["label"]
        sl = contact_slice(ds, k)
        contact_chain[sl] = res["contact_label"]
        results.append(res)
    n_max = max([r["n_chains"] for r in results], default=0)
    size_max = max([int(r["length"].max(initial=0)) for r in results], default=0)
    length = np.full((n_s, n_max), -1, dtype=np.int64)
    extent = np.full((n_s, n_max), np.nan)
    orient = np.full((n_s, n_max), np.nan)
    force = np.full((n_s, n_max), np.nan)
    dist = np.zeros((n_s, size_max + 1), dtype=np.int64)
    per = {name: np.full(n_s, np.nan) for name in ("mean_length", "mean_extent", "particle_fraction",
                                                   "contact_fraction", "force_fraction", "stress_share")}
    for k, r in enumerate(results):
        m = r["n_chains"]
        length[k, :m], extent[k, :m], orient[k, :m], force[k, :m] = (r["length"], r["extent"],
                                                                     r["orientation"], r["force"])
        dist[k] = np.bincount(r["length"], minlength=size_max + 1)[: size_max + 1]
        if m:
            per["mean_length"][k] = r["length"].mean()
            per["mean_extent"][k] = np.nanmean(r["extent"]) if np.isfinite(r["extent"]).any() else np.nan
        for name in ("particle_fraction", "contact_fraction", "force_fraction", "stress_share"):
            per[name][k] = r[name]
    per_chain = ("snapshot", "chain_index")
    stress_u = "N/m" if d == 2 else "Pa"
    criterion = (f"Peters et al. 2005: contact within {float(angle):g} degrees of both particles' most "
                 f"compressive principal directions; particles with sigma_1 > "
                 f"{'the mean' if min_stress == 'mean' else ('0' if min_stress is None else f'{float(min_stress):g} {stress_u}')};"
                 f" at least {int(min_length)} particles")
    return xr.Dataset(
        {
            "chain": (("snapshot", "particle"), labels, {"units": "1", "long_name": "force chain label (-1: none)"}),
            "contact_chain": ("contact", contact_chain, {"units": "1", "long_name":
                                                         "force chain of the contact (-1: none)"}),
            "n_chains": ("snapshot", np.array([r["n_chains"] for r in results], dtype=np.int64),
                         {"units": "1", "long_name": "number of force chains"}),
            "chain_length": (per_chain, length, {"units": "1", "long_name": "chain length (particles)"}),
            "chain_extent": (per_chain, extent, {"units": "m", "long_name": "chain length along its direction"}),
            "chain_orientation": (per_chain, orient, {"units": "degree", "long_name":
                                                      "chain direction from the vertical"}),
            "chain_force": (per_chain, force, {"units": "N", "long_name": "sum of the normal forces of the chain"}),
            "mean_chain_length": ("snapshot", per["mean_length"], {"units": "1", "long_name":
                                                                   "mean chain length (particles)"}),
            "mean_chain_extent": ("snapshot", per["mean_extent"], {"units": "m", "long_name": "mean chain extent"}),
            "chain_particle_fraction": ("snapshot", per["particle_fraction"],
                                        {"units": "1", "long_name": "fraction of particles in chains"}),
            "chain_contact_fraction": ("snapshot", per["contact_fraction"],
                                       {"units": "1", "long_name": "fraction of particle contacts in chains"}),
            "chain_force_fraction": ("snapshot", per["force_fraction"],
                                     {"units": "1", "long_name": "share of sum F_n carried by the chains"}),
            "chain_stress_share": ("snapshot", per["stress_share"],
                                   {"units": "1", "long_name": "share of the pair pressure carried by the chains"}),
            "stress_threshold": ("snapshot", thresholds, {"units": stress_u, "long_name":
                                                          "least most-compressive principal stress of a chain particle"}),
            "chain_length_distribution": (("snapshot", "chain_size"), dist,
                                          {"units": "1", "long_name": "number of chains of each length"}),
        },
        coords={"particle_id": ("particle", ids, {"units": "1", "long_name": "particle id"}),
                "chain_size": ("chain_size", np.arange(size_max + 1), {"units": "1", "long_name":
                                                                       "chain length (particles)"})},
        attrs={"criterion": criterion, "angle": float(angle), "min_length": int(min_length),
               "min_stress": "none" if min_stress is None else str(min_stress), "spatial_axes": " ".join(axes),
               "tensor": tensor, "lever_arm": lever_arm},
    )


def _largest_clusters(n_p, order, i, j, height, spread, n_thresholds_at):
    """Union-find over the contacts in ``order`` (strongest first); see :func:`percolation`."""
    largest = np.zeros(n_thresholds_at.size, dtype=np.int64)
    clusters = np.zeros(n_thresholds_at.size, dtype=np.int64)
    spanning = np.zeros(n_thresholds_at.size, dtype=np.bool_)
    percolation_sweep(n_p, i[order], j[order], height, spread, n_thresholds_at, largest, clusters, spanning,
                      np.empty(n_p, dtype=np.int64), np.empty(n_p, dtype=np.int64),
                      np.empty(n_p), np.empty(n_p))
    return largest, clusters, spanning


def percolation(ds: xr.Dataset, thresholds=None) -> xr.Dataset:
    """The percolation view of the strong network: clusters of contacts with f = F_n/<F_n> > t.

    For each threshold t the particle-particle contacts with ``f > t``
    (``<F_n>`` over the snapshot's particle-particle contacts) connect particles
    into clusters (walls are not nodes).  One sort and one union-find sweep per
    snapshot (O(N_c log N_c)) gives every threshold.

    Parameters
    ----------
    ds : xarray.Dataset
        The canonical contact dataset (every snapshot is used).
    thresholds : array_like of float, optional
        The thresholds t in f = F_n/<F_n> (dimensionless); default 0 to 3 in
        steps of 0.05.

    Returns
    -------
    xarray.Dataset
        Along (snapshot, threshold): ``largest_cluster`` (particles),
        ``largest_cluster_fraction`` (of all particles), ``cluster_count``
        (clusters of >= 2 particles) and ``spanning`` (a cluster reaches from the
        lowest to the highest particle layer: its centres span at least the pack's
        vertical extent minus one mean diameter).
    """
    t = (np.arange(0.0, 3.0 + 1e-9, 0.05) if thresholds is None else
         np.sort(check.number_list(thresholds, "thresholds", maximum_size=check.MAX_THRESHOLDS)))
    if t.ndim != 1 or t.size == 0 or not np.all(np.isfinite(t)):
        raise InputError("thresholds must be a non-empty list of finite numbers", parameter="thresholds")
    axes = spatial_axes(ds)
    up = up_axis(axes)
    ids = particle_ids(ds)
    n_s = n_snapshots(ds)
    n_p = ids.size
    largest = np.zeros((n_s, t.size), dtype=np.int64)
    count = np.zeros((n_s, t.size), dtype=np.int64)
    spans = np.zeros((n_s, t.size), dtype=bool)
    for k in range(n_s):
        c = snapshot_contacts(ds, k, what="the percolation of strong contacts", ids=ids, axes=axes)
        pair = c.pair & (c.j >= 0)
        pos = positions(ds, k, axes)
        r = radii(ds, k)
        if pos is None:
            height = np.zeros(n_p)
            spread = np.inf
        else:
            height = pos[:, up].copy()
            diameter = 2.0 * float(np.nanmean(r)) if r is not None and n_p else 0.0
            spread = float(np.ptp(height)) - diameter if n_p else np.inf
        if not pair.any():
            largest[k] = 1 if n_p else 0
            continue
        f = c.fn[pair] / c.fn[pair].mean()
        order = np.argsort(-f, kind="stable")
        # contacts with f > t are the first n_at[t] of the strongest-first order
        n_at = np.searchsorted(-f[order], -t, side="left").astype(np.int64)
        largest[k], count[k], spans[k] = _largest_clusters(n_p, order, c.i[pair], c.j[pair], height,
                                                           spread if pos is not None else np.inf, n_at)
    with np.errstate(invalid="ignore", divide="ignore"):
        fraction = largest / n_p if n_p else np.full(largest.shape, np.nan)
    return xr.Dataset(
        {"largest_cluster": (("snapshot", "threshold"), largest, {"units": "1", "long_name":
                                                                  "particles in the largest cluster"}),
         "largest_cluster_fraction": (("snapshot", "threshold"), fraction,
                                      {"units": "1", "long_name": "fraction of particles in the largest cluster"}),
         "cluster_count": (("snapshot", "threshold"), count, {"units": "1", "long_name":
                                                              "clusters of two or more particles"}),
         "spanning": (("snapshot", "threshold"), spans, {"units": "1", "long_name":
                                                         "a cluster spans the pack vertically"})},
        coords={"threshold": ("threshold", t, {"units": "1", "long_name": "force threshold f = F_n / <F_n>"})},
        attrs={"spatial_axes": " ".join(axes)},
    )
