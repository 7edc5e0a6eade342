"""Spatial correlations of contact forces and particle stresses, and their correlation length.

For points ``x_a`` carrying values ``v_a`` (normal-force magnitudes at the
contact points, or particle pressures at the particle centres), with mean
``<v>`` and variance ``var(v)`` over all points of the snapshot ::

    C(r) = sum_{a<b: |x_a - x_b| in bin(r)} (v_a - <v>)(v_b - <v>) / (N_pairs(r) var(v))      (1)

over distance bins ``[r_k, r_k + dr)`` from 0 to ``max_distance``: C is the
Pearson correlation of the pairs at distance r (1 for perfectly correlated, 0
for independent values); bins without pairs are NaN.  For independent values
the pair products are uncorrelated, so C of a bin with N pairs has the
standard error 1/sqrt(N) about 0: a bin is *correlated* when
C > 2/sqrt(N).  The correlation length is made from the measured bins only
(no anchor at C(0) = 1, which the data does not show: the first bin of a real
pack holds 0.08-0.23)::

    xi = int_0^{r_0} C(r) dr                                                 (2)

with C constant over each bin (the midpoint rule), the first measured bin's C
taken down to r = 0, and r_0 the lower edge of the first bin with C <= 0 (the
first zero; C averaged with the next bin by pair counts, so that a bin of a
few pairs cannot end it alone); xi = 0 when none of those bins is correlated (nothing above the
noise of independent values, which then give xi = 0).  ``C = exp(-r/xi)``
gives xi to O(dr^2/xi^2) plus the tail beyond r_0.  ``method="exponential"``
instead fits ln C = ln A - r/xi to the correlated bins before r_0 (weights
N C^2, the inverse variance of ln C), which
needs two of them (else NaN; none: 0).  Pairs come
from a k-d tree (``scipy.spatial.cKDTree.query_pairs``); with more than
``max_points`` points a random subset of that many (fixed seed) is used, so
the cost stays bounded (the variable ``point_count`` says how many).

Contact points: the particle's centre plus ``r_i / (r_i + r_j)`` of the branch
vector for a pair (the contact point of touching spheres), the branch's end for
a wall contact (wall contacts are left out unless ``walls=True``).
"""

from __future__ import annotations

import numpy as np
import xarray as xr

from granstat.dataset import n_snapshots
from granstat.errors import InputError
from granstat.network import _arguments as check
from granstat.network.chains import snapshot_particle_stress
from granstat.network.contacts import (minimum_image, particle_ids, periods, positions, radii, snapshot_contacts,
                                       spatial_axes)
from granstat.network.fields import kernel_width

__all__ = ["correlation", "force_correlation", "correlation_length", "correlated_bins", "CORRELATION_METHODS"]


def correlation(points: np.ndarray, values: np.ndarray, edges: np.ndarray,
                period: np.ndarray | None = None) -> tuple[np.ndarray, np.ndarray]:
    """C(r) of (1) on the bins ``edges`` (m) for (n, d) ``points`` and (n,) ``values``: (C, pairs per bin).

    ``period`` (d,): the box's periods (m; 0 along a bounded axis): distances
    are then minimum-image distances (the k-d tree's toroidal ``boxsize``).
    """
    from scipy.spatial import cKDTree

    points = np.asarray(points, dtype=float)
    boxsize = None
    if period is not None and np.any(np.asarray(period) > 0) and points.shape[0]:
        period = np.asarray(period, dtype=float)
        lo = points.min(axis=0)
        points = points - lo
        # periodic axes: fold into [0, L); bounded ones: a torus wider than the points plus the largest distance
        boxsize = np.where(period > 0, period, np.ptp(points, axis=0) + 2.0 * float(edges[-1]) + 1.0)
        points = np.mod(points, boxsize)
        points[points >= boxsize] = 0.0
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
    pairs = cKDTree(points, boxsize=boxsize).query_pairs(float(edges[-1]), output_type="ndarray")
    if pairs.size == 0:
        return c, count
    delta = points[pairs[:, 0]] - points[pairs[:, 1]]
    if boxsize is not None:
        delta = minimum_image(delta, np.where(period > 0, boxsize, 0.0))
    r = np.sqrt(np.sum(delta**2, axis=1))
    b = np.searchsorted(edges, r, side="right") - 1
    ok = (b >= 0) & (b < n_bins)
    count = np.bincount(b[ok], minlength=n_bins)
    s = np.bincount(b[ok], weights=dv[pairs[ok, 0]] * dv[pairs[ok, 1]], minlength=n_bins)
    with np.errstate(invalid="ignore", divide="ignore"):
        c = np.where(count > 0, s / (count * var), np.nan)
    return c, count


CORRELATION_METHODS = ("integral", "exponential")
#: a bin is correlated when C exceeds this many standard errors 1/sqrt(N_pairs) of independent values
SIGNIFICANCE = 2.0


def correlated_bins(c: np.ndarray, pairs: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The bins of (2): from the first measured bin up to the first zero, and which of them are correlated.

    The first zero is the first bin at which C, averaged with the next
    measured bin (weighted by their pair counts), is <= 0: a bin of a few
    pairs (the shortest distances hold few) cannot end the run alone.
    Returns (indices of the run, mask of the run's bins with C > 2/sqrt(N)).
    """
    c = np.asarray(c, dtype=float)
    pairs = np.asarray(pairs, dtype=float)
    measured = np.flatnonzero(np.isfinite(c) & (pairs > 0))
    run = []
    for n, b in enumerate(measured):
        both = measured[n:n + 2]
        if not np.sum(c[both] * pairs[both]) > 0:
            break
        run.append(b)
    run = np.asarray(run, dtype=np.int64)
    return run, c[run] > SIGNIFICANCE / np.sqrt(pairs[run])


def correlation_length(edges: np.ndarray, c: np.ndarray, pairs: np.ndarray, method: str = "integral") -> float:
    """xi (m) of (2) from C on the bins ``edges`` (m) with ``pairs`` pairs per bin (module docstring).

    Parameters
    ----------
    edges : numpy.ndarray
        The distance bins' edges (m), one more than the bins.
    c : numpy.ndarray
        The correlation C(r) of (1) per bin (dimensionless).
    pairs : numpy.ndarray
        The number of pairs in each bin.
    method : {"integral", "exponential"}
        ``"integral"`` (default): the integral of the measured C up to its first
        zero; ``"exponential"``: the decay length of a weighted fit of ln C to the
        correlated bins before it (NaN with fewer than two).

    Returns
    -------
    float
        xi (m).  No bin correlated before the first zero gives 0; no bin measured, NaN.
    """
    if method not in CORRELATION_METHODS:
        raise InputError(f"method must be one of {', '.join(CORRELATION_METHODS)}, got {method!r}",
                         parameter="method")
    edges = np.asarray(edges, dtype=float)
    c = np.asarray(c, dtype=float)
    pairs = np.asarray(pairs, dtype=float)
    if edges.size != c.size + 1 or pairs.size != c.size:
        raise InputError("correlation_length needs one more edge than bins and a pair count per bin",
                         parameter="edges")
    if not np.any(np.isfinite(c) & (pairs > 0)):
        return np.nan
    run, correlated = correlated_bins(c, pairs)
    if not correlated.any():
        return 0.0
    if method == "integral":
        widths = np.diff(edges)[run]
        widths[0] = edges[run[0] + 1]  # the first measured bin's C down to r = 0
        return float(max(np.sum(c[run] * widths), 0.0))
    run = run[correlated]
    if run.size < 2:
        return np.nan
    r = 0.5 * (edges[run] + edges[run + 1])
    weight = pairs[run] * c[run] ** 2
    slope = np.polyfit(r, np.log(c[run]), 1, w=np.sqrt(weight))[0]
    return float(-1.0 / slope) if slope < 0 else np.inf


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
                      max_points: int = 20000, method: str = "integral") -> xr.Dataset:
    """C(r) of (1) and xi of (2) for each snapshot.

    Parameters
    ----------
    ds : xarray.Dataset
        The canonical contact dataset (every snapshot is used).
    of : {"contacts", "particles"}
        ``"contacts"`` (default): normal-force magnitudes at the contact points;
        ``"particles"``: particle pressures (trace of the particle stress / d)
        at the centres, particles without contacts left out.
    bin_width : float
        The width of the distance bins, default 0.5, in ``units``.
    max_distance : float
        The largest distance, default 10, in ``units``.
    units : {"diameter", "m"}
        Of ``bin_width`` and ``max_distance``: mean diameters (default) or m.
    walls : bool
        Include the wall contacts (default False).
    max_points : int
        The most points per snapshot (default 20000): beyond it a random subset of
        that many (fixed seed) is used.
    method : {"integral", "exponential"}
        How xi is made from C (:func:`correlation_length`, module docstring).

    Returns
    -------
    xarray.Dataset
        ``correlation`` (snapshot, distance), ``pair_count`` (snapshot, distance),
        ``correlation_length`` (snapshot, m) and ``point_count`` (snapshot); a
        snapshot with fewer than two points gives NaN and counts of 0.
    """
    if method not in CORRELATION_METHODS:
        raise InputError(f"method must be one of {', '.join(CORRELATION_METHODS)}, got {method!r}",
                         parameter="method")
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
    n_s = n_snapshots(ds)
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
        corr[k], pairs[k] = correlation(points, values, edges, periods(ds, k, axes))
        length[k] = correlation_length(edges, corr[k], pairs[k], method)
    what = "normal-force magnitudes at contact points" if of == "contacts" else "particle pressures"
    return xr.Dataset(
        {"correlation": (("snapshot", "distance"), corr, {"units": "1", "long_name": f"correlation of {what}"}),
         "pair_count": (("snapshot", "distance"), pairs, {"units": "1", "long_name": "pairs in the bin"}),
         "correlation_length": ("snapshot", length, {"units": "m", "long_name": "correlation length xi",
                                                       "method": method}),
         "point_count": ("snapshot", npts, {"units": "1", "long_name": "points used"})},
        coords={"distance": ("distance", centres, {"units": "m", "long_name": "distance (bin centre)"})},
        attrs={"of": of, "bin_width": dr, "max_distance": float(edges[-1]), "max_points": int(max_points),
               "walls": int(bool(walls)), "spatial_axes": " ".join(axes), "method": method,
               "significance": f"a bin is correlated when C > {SIGNIFICANCE:g}/sqrt(pairs in the bin)"},
    )
