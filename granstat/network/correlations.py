"""Spatial correlations of contact forces and particle stresses, and their correlation length.

For points ``x_a`` carrying values ``v_a`` (normal-force magnitudes at the
contact points, or particle pressures at the particle centres), with mean
``<v>`` and variance ``var(v)`` over all points of the snapshot ::

    C(r) = sum_{a<b: |x_a - x_b| in bin(r)} (v_a - <v>)(v_b - <v>) / (N_pairs(r) var(v))      (1)

over distance bins ``[r_k, r_k + dr)`` from 0 to ``max_distance``: C is the
Pearson correlation of the pairs at distance r (1 for perfectly correlated, 0
for independent values); bins without pairs are NaN.  The correlation length
is the integral of C from 0 to its first zero crossing ::

    xi = int_0^{r_0} C(r) dr,   C(0) = 1                                     (2)

(trapezoidal over the bin centres, from (0, 1)), which is xi for
``C = exp(-r/xi)`` when r_0 and max_distance lie well beyond xi.  Pairs come
from a k-d tree (``scipy.spatial.cKDTree.query_pairs``); with more than
``max_points`` points a random subset of that many (fixed seed) is used, so
the cost stays bounded (the attribute ``points_used`` says how many).

Contact points: the particle's centre plus ``r_i / (r_i + r_j)`` of the branch
vector for a pair (the contact point of touching spheres), the branch's end for
a wall contact (wall contacts are left out unless ``walls=True``).
"""

from __future__ import annotations

import numpy as np
import xarray as xr

from granstat.errors import InputError
from granstat.network import _arguments as check
from granstat.network._common import particle_ids, positions, radii, snapshot_contacts, spatial_axes
from granstat.network.fields import kernel_width

__all__ = ["correlation", "force_correlation", "correlation_length"]


def correlation(points: np.ndarray, values: np.ndarray, edges: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """C(r) of (1) on the bins ``edges`` (m) for (n, d) ``points`` and (n,) ``values``: (C, pairs per bin)."""
    from scipy.spatial import cKDTree

    points = np.asarray(points, dtype=float)
    values = np.asarray(values, dtype=float)
    n_bins = edges.size - 1
    c = np.full(n_bins, np.nan)
    count = np.zeros(n_bins, dtype=np.int64)
    if values.size < 2:
        return c, count
    var = values.var()
    if not var > 0:
        return c, count
    dv = values - values.mean()
    pairs = cKDTree(points).query_pairs(float(edges[-1]), output_type="ndarray")
    if pairs.size == 0:
        return c, count
    r = np.sqrt(np.sum((points[pairs[:, 0]] - points[pairs[:, 1]]) ** 2, axis=1))
    b = np.searchsorted(edges, r, side="right") - 1
    ok = (b >= 0) & (b < n_bins)
    count = np.bincount(b[ok], minlength=n_bins)
    s = np.bincount(b[ok], weights=dv[pairs[ok, 0]] * dv[pairs[ok, 1]], minlength=n_bins)
    with np.errstate(invalid="ignore", divide="ignore"):
        c = np.where(count > 0, s / (count * var), np.nan)
    return c, count


def correlation_length(r: np.ndarray, c: np.ndarray) -> float:
    """xi of (2): the trapezoidal integral of C from (0, 1) over the bin centres ``r`` up to the first C <= 0."""
    r = np.asarray(r, dtype=float)
    c = np.asarray(c, dtype=float)
    ok = np.isfinite(c)
    r, c = r[ok], c[ok]
    if not r.size:
        return np.nan
    xs, ys = [0.0], [1.0]
    for x, y in zip(r, c):
        if y <= 0:  # interpolate to the zero crossing
            x0, y0 = xs[-1], ys[-1]
            xs.append(x0 + (x - x0) * y0 / (y0 - y) if y0 != y else x)
            ys.append(0.0)
            break
        xs.append(x)
        ys.append(y)
    return float(np.trapezoid(ys, xs) if hasattr(np, "trapezoid") else np.trapz(ys, xs))


def _contact_points(ds, k, c, axes):
    pos = positions(ds, k, axes)
    if pos is None:
        raise InputError(f"the force correlation needs the particle positions ({', '.join(axes)})",
                         parameter=axes[0])
    r = radii(ds, k)
    share = np.ones(c.n)
    pair = c.pair
    if r is not None:
        ri, rj = r[c.i[pair]], r[c.j[pair]]
        share[pair] = ri / (ri + rj)
    else:
        share[pair] = 0.5
    return pos[c.i] + share[:, None] * c.branch


def force_correlation(ds: xr.Dataset, *, of: str = "contacts", bin_width: float = 0.5,
                      max_distance: float = 10.0, units: str = "diameter", walls: bool = False,
                      max_points: int = 20000) -> xr.Dataset:
    """C(r) of (1) and xi of (2) for each snapshot.

    ``of="contacts"``: normal-force magnitudes at the contact points;
    ``of="particles"``: particle pressures (trace of the particle stress / d)
    at the centres, particles without contacts left out.  ``bin_width`` and
    ``max_distance`` in mean diameters (``units="diameter"``) or m.  Returns a
    Dataset with ``correlation`` (snapshot, distance), ``pair_count``
    (snapshot, distance), ``correlation_length`` (snapshot, m) and
    ``point_count`` (snapshot); a snapshot with fewer than two points gives
    NaN and counts of 0.
    """
    if of not in ("contacts", "particles"):
        raise InputError(f"of must be 'contacts' or 'particles', got {of!r}", parameter="of")
    dr = kernel_width(ds, bin_width, units)
    rmax = kernel_width(ds, max_distance, units)
    if rmax <= dr:
        raise InputError("max_distance must exceed bin_width", parameter="max_distance")
    if isinstance(max_points, bool) or int(max_points) < 2:
        raise InputError(f"max_points must be >= 2, got {max_points!r}", parameter="max_points")
    check.cells(rmax, dr, "bin_width", "the force correlation")
    edges = np.arange(0.0, rmax + 0.5 * dr, dr)
    centres = 0.5 * (edges[1:] + edges[:-1])
    axes = spatial_axes(ds)
    ids = particle_ids(ds)
    n_s = ds.granstat.n_snapshots
    corr = np.full((n_s, centres.size), np.nan)
    pairs = np.zeros((n_s, centres.size), dtype=np.int64)
    length = np.full(n_s, np.nan)
    npts = np.zeros(n_s, dtype=np.int64)
    rng = np.random.default_rng(0)
    for k in range(n_s):
        if of == "contacts":
            c = snapshot_contacts(ds, k, vectors=True, what="the force correlation", ids=ids, axes=axes)
            keep = np.ones(c.n, dtype=bool) if walls else c.pair
            points = _contact_points(ds, k, c, axes)[keep]
            values = c.fn[keep]
        else:
            from granstat.network.chains import snapshot_particle_stress

            c = snapshot_contacts(ds, k, vectors=True, what="the particle-stress correlation", ids=ids, axes=axes)
            sigma = snapshot_particle_stress(ds, k, c, axes)
            pos = positions(ds, k, axes)
            touched = np.bincount(c.i, minlength=ids.size) + np.bincount(c.j[c.j >= 0], minlength=ids.size) > 0
            points = pos[touched]
            values = np.trace(sigma, axis1=1, axis2=2)[touched] / len(axes)
        ok = np.all(np.isfinite(points), axis=1) & np.isfinite(values)
        points, values = points[ok], values[ok]
        if values.size > max_points:
            pick = np.sort(rng.choice(values.size, size=int(max_points), replace=False))
            points, values = points[pick], values[pick]
        npts[k] = values.size
        corr[k], pairs[k] = correlation(points, values, edges)
        length[k] = correlation_length(centres, corr[k])
    what = "normal-force magnitudes at contact points" if of == "contacts" else "particle pressures"
    return xr.Dataset(
        {"correlation": (("snapshot", "distance"), corr, {"units": "1", "long_name": f"correlation of {what}"}),
         "pair_count": (("snapshot", "distance"), pairs, {"units": "1", "long_name": "pairs in the bin"}),
         "correlation_length": ("snapshot", length, {"units": "m", "long_name": "correlation length xi"}),
         "point_count": ("snapshot", npts, {"units": "1", "long_name": "points used"})},
        coords={"distance": ("distance", centres, {"units": "m", "long_name": "distance (bin centre)"})},
        attrs={"of": of, "bin_width": dr, "max_distance": float(edges[-1]), "max_points": int(max_points),
               "walls": int(bool(walls)), "spatial_axes": " ".join(axes)},
    )
