"""The Love-Weber contact stress of a pack and of each particle, and its principal values.

For the contacts c of a snapshot, with ``l_c`` the branch vector (from the
centre of particle i to the centre of j, or to the contact point for a wall)
and ``f_c`` the force on i,

    sigma_ab = -(1/V) sum_c l_c,a f_c,b                                   (1)

compression positive.  This is LAMMPS's pair virial (``compute pressure NULL
pair``: ``sum (x_i - x_j)_a f_b / V``, ``x_i - x_j = -l``): row a is the branch
component, column b the force component.  In 2D, V is the area and sigma is in
N/m.  The pair terms are (1) over particle-particle contacts; with the walls,
(1) also sums the wall contacts with their lever arms, and in a static pack
``sigma V = -sum_walls x_c (x) f_c - sum_p x_p (x) m_p g_vec`` (the moment of the
external forces: the boundary check of ``tests/network/test_network_dem.py``).
"""

from __future__ import annotations

import numpy as np
import xarray as xr

from granstat.dataset import contact_slice, n_snapshots
from granstat.errors import InputError
from granstat.network import _arguments as check
from granstat.network.contacts import (minimum_image, particle_ids, periods, positions, radii, snapshot_contacts,
                                       spatial_axes, stress_units)
from granstat.network.volume import particle_volumes, volume_attrs, volume_choice

__all__ = ["stress", "particle_stress", "principal_stresses", "snapshot_stress"]


def snapshot_stress(c, walls: bool = True) -> np.ndarray:
    """(d, d) ``-sum_c l_c (x) f_c`` (N m; divide by V) of a :class:`~granstat.network.contacts.Contacts`."""
    if walls or c.pair.all():
        return -(c.branch.T @ c.force)
    sel = c.pair
    return -(c.branch[sel].T @ c.force[sel])


def _tensor(values, axes, units, long_name, attrs=None):
    return xr.DataArray(values, dims=("snapshot", "row", "column"), coords={"row": list(axes), "column": list(axes)},
                        attrs={"units": units, "long_name": long_name, **(attrs or {})})


def stress(ds: xr.Dataset, volume=None, walls: bool = True) -> xr.DataArray:
    """The Love-Weber stress tensor (1) of every snapshot: DataArray (snapshot, row, column).

    Needs the force and branch vectors (or what makes them: positions, and
    force vectors unless the data is frictionless), else :class:`InputError`
    says what is missing.

    Parameters
    ----------
    ds : xarray.Dataset
        The canonical contact dataset (every snapshot is used).
    volume : None, "pack", "box", "voronoi", float or array_like
        V (m^3, or the area in m^2 in 2D): default (None or ``"pack"``) the
        volume the particles occupy (the walls' box where walls bound it, per
        axis, else the particles' extent: :mod:`granstat.network.volume`);
        ``"box"``: the source's ``box_volume`` (LAMMPS's pressure divides by it);
        ``"voronoi"``: the sum of the Laguerre cells; a number or one per
        snapshot.  The result's attributes ``volume``, ``volume_method`` and
        ``volume_bounds`` say which.
    walls : bool
        Include the wall contacts (default).  ``walls=False`` is the pair
        virial of LAMMPS's ``compute pressure NULL pair``.

    Returns
    -------
    xarray.DataArray
        (snapshot, row, column), units Pa (N/m in 2D), compression positive;
        ``row``/``column`` are the axes present.  A snapshot without contacts gives NaN.
    """
    axes = spatial_axes(ds)
    d = len(axes)
    ids = particle_ids(ds)
    n_s = n_snapshots(ds)
    out = np.full((n_s, d, d), np.nan)
    for k in range(n_s):  # the moments first: what the data lacks for them is said before the volume
        c = snapshot_contacts(ds, k, vectors=True, what="the stress", ids=ids, axes=axes)
        if c.n == 0 or (not walls and not c.pair.any()):
            continue
        out[k] = snapshot_stress(c, walls)
    vol, method, detail = volume_choice(ds, volume, axes)
    out /= vol[:, None, None]
    return _tensor(out, axes, stress_units(d), "Love-Weber contact stress (compression positive)",
                   {"walls": int(bool(walls)), **volume_attrs(vol, method, detail, d), "spatial_axes": " ".join(axes)})


def particle_stress(ds: xr.Dataset, volume: str = "sphere", lever_arm: str = "contact_point") -> xr.DataArray:
    """Per-particle stress, DataArray (snapshot, particle, row, column) with coordinate ``particle_id``.

        sigma^p_ab = -(1/V_p) sum_{c in p} r^{pc}_a f^{pc}_b

    where ``f^{pc}`` is the force on p at contact c and ``r^{pc}`` the lever arm
    from p's centre to the contact point.  Differences of positions take the
    minimum image across the box's periodic axes.  In a static pack
    ``sum_p V_p sigma^p`` is the pack's ``sigma V`` of (1) with the walls counted
    (the body forces aside): the pair terms of the two particles add up to
    ``-l (x) f``.

    Parameters
    ----------
    ds : xarray.Dataset
        The canonical contact dataset (every snapshot is used).
    volume : {"sphere", "voronoi"}
        V_p: ``"sphere"`` (default) ``4/3 pi r^3`` in 3D, ``pi r^2`` in 2D; or
        ``"voronoi"``, the particle's radical Voronoi cell (then
        ``sum_p V_p sigma^p`` divided by the pack's volume is the pack's stress;
        needs ``granstat[voronoi]``).
    lever_arm : {"contact_point", "overlap"}
        ``"contact_point"`` (default): ``contact_x/y/z - x_p`` where known, else
        ``(r_p - overlap/2) n`` along the line of centres (``n`` towards the
        other body; overlap 0 where unknown); for a wall contact the branch vector.
        ``"overlap"`` takes ``(r_p - overlap/2) n`` always (Force-Chain Finder's
        lever arm).

    Returns
    -------
    xarray.DataArray
        (snapshot, particle, row, column), units Pa, or N/m in 2D; compression
        positive.  Particles without contacts have zero stress.
    """
    axes = spatial_axes(ds)
    d = len(axes)
    ids = particle_ids(ds)
    n_s = n_snapshots(ds)
    n_p = ids.size
    out = np.zeros((n_s, n_p, d, d))
    cells = particle_volumes(ds, "voronoi").values if volume == "voronoi" else None
    if volume not in ("sphere", "voronoi"):
        raise InputError(f"volume must be 'sphere' or 'voronoi', got {volume!r}", parameter="volume")
    for k in range(n_s):
        c = snapshot_contacts(ds, k, vectors=True, what="the particle stress", ids=ids, axes=axes)
        r = radii(ds, k)
        if r is None:
            raise InputError("the particle stress needs the particle radii (radius)", parameter="radius")
        sl = contact_slice(ds, k)
        arm_i, arm_j = lever_arms(ds, k, sl, c, r, axes, lever_arm)
        pair = c.pair
        flat = np.empty((n_p, d, d))
        for a in range(d):
            for b in range(d):
                value = -np.bincount(c.i, weights=arm_i[:, a] * c.force[:, b], minlength=n_p)
                value -= np.bincount(c.j[pair], weights=arm_j[pair, a] * -c.force[pair, b], minlength=n_p)
                flat[:, a, b] = value
        vp = cells[k] if cells is not None else ((4.0 / 3.0) * np.pi * r**3 if d == 3 else np.pi * r**2)
        out[k] = flat / vp[:, None, None]
    return xr.DataArray(out, dims=("snapshot", "particle", "row", "column"),
                        coords={"particle_id": ("particle", ids, {"units": "1", "long_name": "particle id"}),
                                "row": list(axes), "column": list(axes)},
                        attrs={"units": stress_units(d), "long_name": "particle stress (compression positive)",
                               "particle_volume": volume, "spatial_axes": " ".join(axes), "lever_arm": lever_arm})


LEVER_ARMS = ("contact_point", "overlap")


def lever_arms(ds, k, sl, c, r, axes, lever_arm: str = "contact_point"):
    """(n, d) lever arms of i and of j (m; rows of pairs only meaningful for j).

    ``lever_arm="contact_point"``: ``contact - x_p`` (minimum image across
    periodic axes) where the contact points are known, else ``(r_p -
    overlap/2) n``; ``"overlap"``: always ``(r_p - overlap/2) n`` along the line
    of centres, as Force-Chain Finder does.  Wall contacts: the branch vector.
    """
    if lever_arm not in LEVER_ARMS:
        raise InputError(f"lever_arm must be one of {', '.join(LEVER_ARMS)}, got {lever_arm!r}",
                         parameter="lever_arm")
    unit = c.branch / np.linalg.norm(c.branch, axis=1)[:, None]
    names = [f"contact_{a}" for a in axes]
    arm_i = np.full((c.n, len(axes)), np.nan)
    arm_j = np.full((c.n, len(axes)), np.nan)
    pos = positions(ds, k, axes)
    if lever_arm == "contact_point" and pos is not None and all(n in ds.variables for n in names):
        point = np.stack([np.asarray(ds[n].values[sl], dtype=np.float64) for n in names], axis=1)
        period = periods(ds, k, axes)
        arm_i = minimum_image(point - pos[c.i], period)
        pair = c.pair
        arm_j[pair] = minimum_image(point[pair] - pos[c.j[pair]], period)
    overlap = (np.nan_to_num(np.asarray(ds["overlap"].values[sl], dtype=np.float64)) if "overlap" in ds.variables
               else np.zeros(c.n))
    bad_i = ~np.all(np.isfinite(arm_i), axis=1)
    wall = ~c.pair
    arm_i[bad_i & wall] = c.branch[bad_i & wall]
    fill = bad_i & c.pair
    arm_i[fill] = (r[c.i[fill]] - 0.5 * overlap[fill])[:, None] * unit[fill]
    bad_j = c.pair & ~np.all(np.isfinite(arm_j), axis=1)
    arm_j[bad_j] = -(r[c.j[bad_j]] - 0.5 * overlap[bad_j])[:, None] * unit[bad_j]
    arm_j[wall] = 0.0
    return arm_i, arm_j


def principal_stresses(tensor: xr.DataArray) -> xr.Dataset:
    """Principal values and directions, pressure and q/p of a stress DataArray (..., row, column).

    The symmetric part is diagonalised.

    Parameters
    ----------
    tensor : xarray.DataArray
        A stress (..., row, column), as :func:`stress` or :func:`particle_stress` give.

    Returns
    -------
    xarray.Dataset
        ``principal_stress`` (..., principal), sorted from the most compressive
        (``principal = 0``) down, with unit ``principal_direction`` (..., principal,
        component); ``pressure`` p = trace / d; deviatoric ``q`` =
        (sigma_1 - sigma_2)/2 in 2D and sqrt(3/2 s:s) (von Mises) in 3D;
        ``q_over_p``.  Stresses in the tensor's units.
    """
    values = check.tensor(tensor, "tensor")
    d = values.shape[-1]
    sym = 0.5 * (values + np.swapaxes(values, -1, -2))
    finite = np.all(np.isfinite(sym), axis=(-1, -2))
    eigval = np.full(sym.shape[:-1], np.nan)
    eigvec = np.full(sym.shape, np.nan)
    if finite.any():
        w, v = np.linalg.eigh(sym[finite])
        eigval[finite] = w[..., ::-1]
        eigvec[finite] = np.swapaxes(v[..., ::-1], -1, -2)  # [..., principal, component]
    p = np.trace(sym, axis1=-2, axis2=-1) / d
    dev = sym - p[..., None, None] * np.eye(d)
    if d == 2:
        q = 0.5 * (eigval[..., 0] - eigval[..., 1])
    else:
        q = np.sqrt(1.5 * np.einsum("...ab,...ab->...", dev, dev))
    with np.errstate(invalid="ignore", divide="ignore"):
        ratio = q / p
    lead = tensor.dims[:-2]
    axes = list(tensor.coords["row"].values) if "row" in tensor.coords else [str(a) for a in range(d)]
    units = tensor.attrs.get("units", "Pa")
    coords = {name: tensor.coords[name] for name in tensor.coords if set(tensor.coords[name].dims) <= set(lead)}
    return xr.Dataset(
        {
            "principal_stress": (lead + ("principal",), eigval,
                                 {"units": units, "long_name": "principal stress (most compressive first)"}),
            "principal_direction": (lead + ("principal", "component"), eigvec,
                                    {"units": "1", "long_name": "principal direction (unit vector)"}),
            "pressure": (lead, p, {"units": units, "long_name": "pressure p = trace / d"}),
            "deviatoric_stress": (lead, q, {"units": units, "long_name":
                                            "deviatoric stress q" + (" = (s1 - s2)/2" if d == 2 else
                                                                     " = sqrt(3/2 s:s)")}),
            "q_over_p": (lead, ratio, {"units": "1", "long_name": "deviatoric ratio q/p"}),
        },
        coords={**coords, "principal": np.arange(d), "component": axes},
    )
