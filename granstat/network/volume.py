"""The volume a stress divides by: the pack's (default), the box's, a number, or Voronoi/Laguerre cells.

A stress is a force moment over a volume, and the volume a user expects is
the one the particles occupy, not the simulation box (a LAMMPS box is often
several times the pack: empty space above the piston).  Per axis, the pack's
bounds are

* the walls' positions where walls bound it on that side (the median contact
  point of the wall's contacts along the axis it faces: -1 bottom / -2 top
  along the vertical, -3 left / -4 right along the first horizontal axis,
  -6 front / -7 back along y in 3D);
* the box's bounds along a periodic axis, where the dataset carries its box
  (:func:`box_bounds`, the one place that reads it);
* else the particles' extent, min(x - r) and max(x + r),

and the pack's volume is their product (an area in 2D).  A snapshot with no
wall contacts at all is held by periodic boundaries: while the dataset does
not carry the box's bounds, its ``box_volume`` is then the pack's volume.  ``volume="box"``
takes the source's ``box_volume``; ``volume="hull"`` the convex hull of the
particles (a free-standing heap or a pile without walls: :func:`hull_volume`); a
number (or one per snapshot) is used as given.  Every result records the choice (attributes ``volume``,
``volume_method``, ``volume_bounds``), and :func:`granstat.network.stress`,
:func:`~granstat.network.summary`, :func:`~granstat.network.janssen` and
:func:`~granstat.network.depth_profile` all take it from here.

``particle_volumes`` gives each particle's radical (Laguerre) Voronoi cell in
the pack's bounds, periodic along the box's periodic axes, from voro++ through
the ``pyvoro-rimoli`` package (the optional extra ``granstat[voronoi]``), as
YADE and LAMMPS ``compute voronoi/atom radius`` users expect; the cells tile
the bounds, so their sum is the pack's volume.
"""

from __future__ import annotations

import numpy as np
import xarray as xr

from granstat.dataset import contact_slice, n_snapshots, snapshot_box
from granstat.dataset.schema import BOX_AXES
from granstat.errors import InputError
from granstat.network import _arguments as check
from granstat.network.contacts import (particle_ids, positions, radii, snapshot_contacts, spatial_axes,
                                       up_axis, volume_units)

__all__ = ["VOLUME_METHODS", "box_bounds", "pack_bounds", "volume_choice", "particle_volumes", "cross_sections",
           "hull_volume"]

VOLUME_METHODS = ("pack", "box", "voronoi", "hull")
#: directions each particle's surface is sampled in for its convex hull (2D, 3D): the hull of the samples is
#: inside the particles' hull by at most r (1 - cos(pi / 64)) = 1.2e-3 r in 2D (about 5e-3 r in 3D)
HULL_DIRECTIONS = {2: 64, 3: 256}
#: wall id -> (which axis: "up" or the first horizontal, side: 0 low / 1 high)
_WALL_SIDES = {-1: ("up", 0), -2: ("up", 1), -3: ("first", 0), -4: ("first", 1), -6: ("y", 0), -7: ("y", 1)}


def box_bounds(ds: xr.Dataset, k: int, axes) -> tuple[np.ndarray, np.ndarray, np.ndarray] | None:
    """(lower, upper, periodic) per axis of snapshot ``k``'s box, or None where the dataset has no box.

    From :func:`granstat.dataset.snapshot_box` (the variables ``box_lower``,
    ``box_upper``, ``box_periodic`` per snapshot and axis); bounds are NaN
    where the source does not know them.  The one place the volumes read the box.
    """
    box = snapshot_box(ds, k)
    if box is None:
        return None
    rows = [BOX_AXES.index(a) for a in axes]
    return box.lower[rows].copy(), box.upper[rows].copy(), box.periodic[rows].copy()


def _wall_axis(which: str, axes) -> int | None:
    """The axis a wall faces: the vertical, the first horizontal axis (left/right), or y (front/back, 3D)."""
    up = up_axis(axes)
    if which == "up":
        return up
    if which == "first":
        return next(a for a in range(len(axes)) if a != up)
    # front/back face y: only in a 3D pack where y is horizontal
    a = axes.index("y") if "y" in axes else None
    return a if len(axes) == 3 and a is not None and a != up else None


def pack_bounds(ds: xr.Dataset, k: int, axes=None, contacts=None) -> tuple[np.ndarray, np.ndarray, str]:
    """(lo, hi) per axis (m) of the region the particles of snapshot ``k`` occupy, and how each was found.

    Module docstring: walls where they bound a side, the box along a
    periodic axis, else the particles' extent.

    Parameters
    ----------
    ds : xarray.Dataset
        The canonical contact dataset.
    k : int
        The snapshot's position (0-based).
    axes : tuple of str, optional
        The axes (default :func:`~granstat.network.spatial_axes`).
    contacts : Contacts, optional
        The snapshot's :class:`~granstat.network.contacts.Contacts` with vectors, if already made.

    Returns
    -------
    lo, hi : numpy.ndarray
        The bounds per axis (m).
    how : str
        How each was found.
    """
    axes = spatial_axes(ds) if axes is None else tuple(axes)
    d = len(axes)
    pos = positions(ds, k, axes)
    if pos is None:
        raise InputError(f"the pack's volume needs the particle positions ({', '.join(axes)}); pass volume= "
                         "(a number, or 'box')", parameter="volume")
    r = radii(ds, k)
    r = np.zeros(pos.shape[0]) if r is None else np.nan_to_num(r)
    ok = np.all(np.isfinite(pos), axis=1)
    if not ok.any():
        raise InputError(f"snapshot {k}: no particle has a finite position, so the pack's volume is unknown",
                         parameter="volume")
    lo = (pos[ok] - r[ok, None]).min(axis=0)
    hi = (pos[ok] + r[ok, None]).max(axis=0)
    how = [["particles", "particles"] for _ in range(d)]
    box = box_bounds(ds, k, axes)
    if box is not None:
        for a in np.flatnonzero(box[2] & np.isfinite(box[0]) & np.isfinite(box[1])):
            lo[a], hi[a] = box[0][a], box[1][a]
            how[a] = ["periodic box", "periodic box"]
    if "particle_i" in ds.variables:
        c = contacts
        if c is None:
            c = snapshot_contacts(ds, k, vectors=True, what="the pack's volume", axes=axes)
        for wid, (which, side) in _WALL_SIDES.items():
            mask = c.wall == wid
            if not mask.any():
                continue
            a = _wall_axis(which, axes)
            if a is None:
                continue
            point = pos[c.i[mask], a] + c.branch[mask, a]
            point = point[np.isfinite(point)]
            if point.size:
                (lo if side == 0 else hi)[a] = float(np.median(point))
                how[a][side] = "wall"
    text = "; ".join(f"{axes[a]}: {how[a][0]}" + ("" if how[a][0] == how[a][1] else f"/{how[a][1]}")
                     for a in range(d))
    for a in range(d):
        if not hi[a] > lo[a]:  # walls found where their contacts put them, on the wrong sides of each other
            raise InputError(f"snapshot {k}: the pack's bounds along {axes[a]} are not in order (lower {lo[a]:.6g} "
                             f"m from the {how[a][0]}, upper {hi[a]:.6g} m from the {how[a][1]}): the wall contacts "
                             f"disagree with the positions (wall ids of other walls?); pass volume= (a number, or "
                             f"'box')", parameter="volume")
    return lo, hi, text


def _has_walls(ds: xr.Dataset, k: int) -> bool:
    if "particle_i" not in ds.variables:
        return False
    sl = contact_slice(ds, k)
    return bool(np.any(np.asarray(ds["particle_i"].values[sl]) < 0)
                or np.any(np.asarray(ds["particle_j"].values[sl]) < 0))


def _sphere_directions(d: int) -> np.ndarray:
    """HULL_DIRECTIONS[d] unit vectors spread evenly: a circle's angles, or a Fibonacci sphere in 3D."""
    n = HULL_DIRECTIONS[d]
    if d == 2:
        angle = 2.0 * np.pi * np.arange(n) / n
        return np.column_stack([np.cos(angle), np.sin(angle)])
    k = np.arange(n) + 0.5
    polar = np.arccos(1.0 - 2.0 * k / n)
    azimuth = np.pi * (1.0 + 5.0 ** 0.5) * k
    return np.column_stack([np.sin(polar) * np.cos(azimuth), np.sin(polar) * np.sin(azimuth), np.cos(polar)])


def hull_volume(ds: xr.Dataset, k: int, axes=None) -> float:
    """The volume (m^3; area in m^2 in 2D) of the convex hull of snapshot ``k``'s particles.

    The hull of the disks or spheres themselves, not of their centres: each
    particle near the hull of the centres (within twice the largest radius of
    one of its faces) is sampled on its surface in :data:`HULL_DIRECTIONS`
    directions and the hull of those points is taken (``scipy.spatial.ConvexHull``,
    Qhull).  For a pack without walls (a heap, a pile) this is the volume the
    particles occupy; a walled pack's hull is its walls' box, less its rounded
    corners.
    """
    from scipy.spatial import ConvexHull, QhullError

    axes = spatial_axes(ds) if axes is None else tuple(axes)
    d = len(axes)
    pos = positions(ds, k, axes)
    if pos is None:
        raise InputError(f"volume='hull' needs the particle positions ({', '.join(axes)})", parameter="volume")
    r = radii(ds, k)
    r = np.zeros(pos.shape[0]) if r is None else np.nan_to_num(r)
    ok = np.all(np.isfinite(pos), axis=1)
    pos, r = pos[ok], r[ok]
    try:
        centres = ConvexHull(pos)
        # distance inside every face of the centres' hull (equations: n . x + b <= 0 inside, |n| = 1)
        depth = -(pos @ centres.equations[:, :-1].T + centres.equations[:, -1]).max(axis=1)
        near = depth <= 2.0 * r.max()
    except (QhullError, ValueError):  # fewer than d + 1 centres, or all in a line or plane: sample them all
        near = np.ones(pos.shape[0], dtype=bool)
    points = (pos[near, None, :] + r[near, None, None] * _sphere_directions(d)[None]).reshape(-1, d)
    try:
        return float(ConvexHull(points).volume)
    except (QhullError, ValueError) as error:  # no particle, or points with no extent
        raise InputError(f"snapshot {k}: the particles have no convex hull in {d}D ({str(error).splitlines()[0]}): "
                         "pass volume= (a number, 'pack' or 'box')", parameter="volume") from None


def volume_choice(ds: xr.Dataset, volume=None, axes=None) -> tuple[np.ndarray, str, str]:
    """One volume per snapshot (m^3; m^2 in 2D), the method and how its bounds were found.

    Parameters
    ----------
    ds : xarray.Dataset
        The canonical contact dataset.
    volume : None, "pack", "box", "voronoi", "hull", float or array_like
        None or ``"pack"`` (default: :func:`pack_bounds`), ``"box"``
        (the source's ``box_volume``), ``"voronoi"`` (the sum of the particles'
        Laguerre cells: the pack's bounds tiled), ``"hull"`` (the particles'
        convex hull, :func:`hull_volume`), or a number / one per snapshot.
    axes : tuple of str, optional
        The axes (default :func:`~granstat.network.spatial_axes`).

    Returns
    -------
    volume : numpy.ndarray
        One per snapshot (m^3; m^2 in 2D).
    method : str
        The method used.
    bounds : str
        How its bounds were found.
    """
    axes = spatial_axes(ds) if axes is None else tuple(axes)
    n_s = n_snapshots(ds)
    if isinstance(volume, str):
        if volume not in VOLUME_METHODS:
            raise InputError(f"volume must be a number, one per snapshot, or one of {', '.join(VOLUME_METHODS)}; "
                             f"got {volume!r}", parameter="volume")
        method = volume
    elif volume is None:
        method = "pack"
    else:
        method = "given"
    if method == "box":
        if "box_volume" not in ds.variables:
            raise InputError("volume='box' needs the source's box (box_volume); the dataset has none",
                             parameter="volume")
        values = np.asarray(ds["box_volume"].values, dtype=np.float64).reshape(-1)
        detail = "the source's box_volume"
        if np.any(np.isnan(values)):
            raise InputError(f"box_volume is unknown (NaN) for snapshot(s) "
                             f"{', '.join(map(str, np.flatnonzero(np.isnan(values))[:5]))}: pass volume=",
                             parameter="volume")
    elif method == "given":
        check.number_list(volume, "volume", maximum_size=max(n_s, 1))  # numbers, finite, at most one per snapshot
        array = np.asarray(volume, dtype=np.float64)
        values = np.broadcast_to(array, (n_s,)).copy() if array.ndim == 0 else array
        if values.shape != (n_s,):
            raise InputError(f"volume must be one number or one per snapshot ({n_s}), got shape {values.shape}",
                             parameter="volume")
        detail = "given"
    elif method == "hull":
        values = np.array([hull_volume(ds, k, axes) for k in range(n_s)], dtype=np.float64)
        detail = "the convex hull of the particles"
    else:
        values = np.full(n_s, np.nan)
        texts = []
        box_volume = (np.asarray(ds["box_volume"].values, dtype=np.float64).reshape(-1)
                      if "box_volume" in ds.variables else None)
        for k in range(n_s):
            if (box_volume is not None and np.isfinite(box_volume[k]) and box_bounds(ds, k, axes) is None
                    and not _has_walls(ds, k)):
                # no walls hold the pack: periodic boundaries do, and the box is its volume
                values[k] = box_volume[k]
                texts.append("no walls: the periodic box (box_volume)")
                continue
            lo, hi, text = pack_bounds(ds, k, axes)
            values[k] = float(np.prod(hi - lo))
            texts.append(text)
        detail = texts[0] if len(set(texts)) <= 1 else "; ".join(f"snapshot {k}: {t}" for k, t in enumerate(texts))
        if method == "voronoi":  # the Laguerre cells tile the pack's bounds: their sum is its volume
            cells = particle_volumes(ds)
            values = np.nansum(cells.values, axis=1)
            detail = "sum of the Laguerre cells in " + detail
    if not np.all(np.isfinite(values) & (values > 0)):
        bad = values[~(np.isfinite(values) & (values > 0))][0]
        raise InputError(f"the volume must be > 0 and finite, got {bad} ({method}"
                         f"{': ' + detail if method != 'given' else ''})", parameter="volume")
    return values, method, detail


def cross_sections(ds: xr.Dataset, axes=None, area=None) -> np.ndarray:
    """The horizontal cross-section A per snapshot (m in 2D, m^2 in 3D): ``area``, else the pack's bounds'.

    The bounds of :func:`pack_bounds` (the side walls' positions, else the
    particles' extent), so that the Janssen fit and the depth profile divide
    by the same region the stress does.
    """
    axes = spatial_axes(ds) if axes is None else tuple(axes)
    n_s = n_snapshots(ds)
    if area is not None:
        try:
            value = float(area)
        except (TypeError, ValueError):
            raise InputError(f"area must be a number, got {area!r}", parameter="area") from None
        if isinstance(area, bool) or not np.isfinite(value) or value <= 0:
            raise InputError(f"area must be > 0, got {area!r}", parameter="area")
        return np.full(n_s, value)
    up = up_axis(axes)
    out = np.full(n_s, np.nan)
    for k in range(n_s):
        lo, hi, _ = pack_bounds(ds, k, axes)
        out[k] = float(np.prod([hi[a] - lo[a] for a in range(len(axes)) if a != up]))
    if not np.all(out > 0):
        raise InputError("the cross-section is unknown (the pack has no horizontal extent): pass area=",
                         parameter="area")
    return out


def volume_attrs(values: np.ndarray, method: str, detail: str, d: int) -> dict:
    """The attributes a result records its volume with."""
    return {"volume": values if values.size != 1 else float(values[0]), "volume_units": volume_units(d),
            "volume_method": method, "volume_bounds": detail}


def _voronoi_module():
    try:
        import pyvoro
    except ImportError:
        raise InputError("Voronoi/Laguerre volumes need voro++ through the pyvoro-rimoli package: "
                         "pip install 'granstat[voronoi]'", parameter="volume") from None
    return pyvoro


def _largest_diameter(r: np.ndarray) -> float:
    """The largest diameter of ``r`` (0 where no radius is known): how far a centre may stand past a wall."""
    return float(2.0 * np.nanmax(r)) if np.isfinite(r).any() else 0.0


def _bounds_text(lo, hi, axes) -> str:
    return ", ".join(f"{a} {low:.6g} to {high:.6g} m" for a, low, high in zip(axes, lo, hi))


def _tessellate(pyvoro, k: int, d: int, points, limits, spread: float, radii, periodic) -> list:
    """voro++'s cells of snapshot ``k``'s points; a tessellation that loses cells (pyvoro's own
    ``VoronoiPlusPlusError``, after voro++ prints the missing cells from C++) is an InputError naming the snapshot."""
    try:
        if d == 3:
            return pyvoro.compute_voronoi(points.tolist(), limits, spread, radii=radii.tolist(), periodic=periodic)
        return pyvoro.compute_2d_voronoi(points.tolist(), limits, spread, radii=radii.tolist(), periodic=periodic)
    except Exception as error:
        if type(error).__name__ != "VoronoiPlusPlusError":
            raise
        raise InputError(f"snapshot {k}: voro++ found fewer Voronoi cells than particles ({error}): centres that "
                         f"coincide, or a cell swallowed by larger neighbours; check the positions, or use "
                         f"volume='pack'", parameter="volume") from None


def particle_volumes(ds: xr.Dataset, method: str = "voronoi") -> xr.DataArray:
    """Each particle's radical (Laguerre) Voronoi cell, DataArray (snapshot, particle), m^3 (m^2 in 2D).

    The cells of the particle centres weighted by their radii (voro++'s
    radical tessellation, as LAMMPS ``compute voronoi/atom radius`` and YADE's
    ``TesselationWrapper``), clipped to the pack's bounds (:func:`pack_bounds`)
    and periodic along the box's periodic axes.  Needs ``granstat[voronoi]``.

    Parameters
    ----------
    ds : xarray.Dataset
        The canonical contact dataset (every snapshot is used).
    method : {"voronoi", "sphere"}
        ``"voronoi"`` (default, the only tessellation), or ``"sphere"``:
        4/3 pi r^3 (pi r^2 in 2D).

    Returns
    -------
    xarray.DataArray
        (snapshot, particle), m^3 (m^2 in 2D); particles without a finite position get NaN.
    """
    if method not in ("voronoi", "sphere"):
        raise InputError(f"method must be 'voronoi' or 'sphere', got {method!r}", parameter="method")
    axes = spatial_axes(ds)
    d = len(axes)
    ids = particle_ids(ds)
    n_s = n_snapshots(ds)
    out = np.full((n_s, ids.size), np.nan)
    pyvoro = _voronoi_module() if method == "voronoi" else None
    for k in range(n_s):
        r = radii(ds, k)
        if r is None:
            raise InputError("particle volumes need the radii (radius)", parameter="radius")
        if method == "sphere":
            out[k] = (4.0 / 3.0) * np.pi * r**3 if d == 3 else np.pi * r**2
            continue
        pos = positions(ds, k, axes)
        lo, hi, _ = pack_bounds(ds, k, axes)
        box = box_bounds(ds, k, axes)
        periodic = ([bool(p and np.isfinite(a) and np.isfinite(b)) for a, b, p in zip(*box)] if box is not None
                    else [False] * d)
        ok = np.all(np.isfinite(pos), axis=1) & np.isfinite(r)
        points = pos[ok]
        if any(periodic):  # a centre past a periodic face is its image inside the box
            points = snapshot_box(ds, k).wrap(points, axes)
        margin = _largest_diameter(r)
        outside = int(np.count_nonzero(np.any((points < lo - margin) | (points > hi + margin), axis=1)))
        points = np.clip(points, lo, hi)  # a centre pressed a hair into a wall stays in the cell container
        if outside:  # far outside, pressed onto the bounds: voro++ would lose the cells of centres that coincide
            raise InputError(f"snapshot {k}: {outside} particle centre(s) lie more than a diameter outside the pack's "
                             f"bounds ({_bounds_text(lo, hi, axes)}): check the positions and the wall contacts, or "
                             f"use volume='pack'", parameter="volume")
        limits = [[float(a), float(b)] for a, b in zip(lo, hi)]
        spread = float(4.0 * np.nanmax(r)) if np.isfinite(r).any() else float(np.max(hi - lo))
        cells = _tessellate(pyvoro, k, d, points, limits, spread, r[ok], periodic)
        out[k, ok] = [cell["volume"] for cell in cells]
    units = volume_units(d)
    return xr.DataArray(out, dims=("snapshot", "particle"),
                        coords={"particle_id": ("particle", ids, {"units": "1", "long_name": "particle id"})},
                        attrs={"units": units, "long_name": "radical Voronoi (Laguerre) cell" if method == "voronoi"
                               else "particle volume", "method": method, "spatial_axes": " ".join(axes)})
