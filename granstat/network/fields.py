"""Coarse-grained density and contact stress fields (Weinhart, Thornton, Luding, Bokhove; Goldhirsch).

The continuum fields of a discrete pack, after I. Goldhirsch, Granular Matter
12, 239 (2010) and T. Weinhart et al., Granular Matter 14, 289 (2012) (the
method of MercuryCG), with a coarse-graining kernel phi of width w
(integral 1)::

    rho(r)      = sum_p m_p phi(r - r_p)                                      (1)
    sigma(r)_ab = -sum_c l_c,a f_c,b  int_0^1 phi(r - r_i - s l_c) ds          (2)

(kg/m^3 and Pa in 3D; kg/m^2 and N/m in 2D), with ``l_c`` the branch vector
from the centre of particle i to that of j (or to the contact point for a wall
contact: the wall's share of the stress then ends at the wall) and ``f_c`` the
force on i; compression positive, the sign and index order of
:func:`granstat.network.stress`.  Integrated over all space, (2) is the
Love-Weber sum ``-sum_c l_c (x) f_c = sigma V``: the tests check it to rounding.

Kernels (``width`` w is the standard deviation along each axis, so both
kernels smooth alike):

* ``"gaussian"``: ``phi = (2 pi w^2)^(-d/2) exp(-|r|^2 / 2 w^2)``, cut at
  ``4 w`` and renormalised;
* ``"lucy"`` (Lucy 1977, MercuryCG's default): ``phi = C (1 + 3 r/c)(1 - r/c)^3``
  for r < c, with ``C = 5/(4 c)``, ``5/(pi c^2)``, ``105/(16 pi c^3)`` in 1, 2, 3
  dimensions and the cutoff ``c = w sqrt(21/2)``, ``w sqrt(56/5)``, ``w sqrt(12)``
  (the cutoff whose variance per axis is w^2).

**On a grid** (:func:`fields`): the line integrals (2) are sampled at
Gauss-Legendre nodes along each branch (at most w/2 apart), each
sample shared among the 2^d nearest grid nodes (cloud-in-cell), and the grid
convolved with the kernel sampled on the grid and normalised to a discrete
integral of 1 (FFT).  The sum over cells times the cell volume is then exactly
the sum over contacts; the effective kernel is phi convolved with the
cloud-in-cell tent (variance h^2/6 more per axis, h the spacing: 4 % of w^2 at
the default h = w/2).  O(N_c + M log M) for M cells.

**Along depth** (:func:`depth_profile`): the fields averaged over the
horizontal cross-section A, with a 1D kernel along the vertical and the line
integral done through the kernel's CDF Phi (tabulated at 4097 points, ~1e-8):
``l_z int_0^1 phi(z - z_i - s l_z) ds = Phi(z - z_i) - Phi(z - z_j)``.  So in a
static pack ``sigma_zz(z) A`` is exactly what the contacts above z carry: the
load on the top plus the weight above, minus the share taken by side-wall
friction (the Janssen effect), each smoothed by Phi.
"""

from __future__ import annotations

import math

import numpy as np
import xarray as xr

from granstat.errors import InputError
from granstat.network import _arguments as check
from granstat.network._common import (particle_ids, positions, radii, snapshot_contacts, spatial_axes,
                                      stress_units, up_axis)

__all__ = ["fields", "depth_profile", "KERNELS", "kernel_width", "cross_section"]

KERNELS = ("gaussian", "lucy")
#: Lucy's cutoff over its standard deviation per axis, by dimension
LUCY_CUTOFF = {1: math.sqrt(21.0 / 2.0), 2: math.sqrt(56.0 / 5.0), 3: math.sqrt(12.0)}
GAUSS_CUTOFF = 4.0


def _check_kernel(kernel):
    if kernel not in KERNELS:
        raise InputError(f"kernel must be one of {', '.join(KERNELS)}, got {kernel!r}", parameter="kernel")
    return KERNELS.index(kernel)


def mean_diameter(ds: xr.Dataset) -> float:
    if "radius" not in ds.variables:
        raise InputError("a width in particle diameters needs the radii (radius); give units='m'",
                         parameter="radius")
    r = np.asarray(ds["radius"].values, dtype=float)
    r = r[np.isfinite(r) & (r > 0)]
    if not r.size:
        raise InputError("a width in particle diameters needs positive radii; give units='m'", parameter="radius")
    return 2.0 * float(r.mean())


def kernel_width(ds: xr.Dataset, width, units: str = "diameter") -> float:
    """The kernel's standard deviation w in m: ``width`` in mean particle diameters (default) or in m."""
    value = check.number(width, "width")
    if value <= 0:
        raise InputError(f"the kernel width must be > 0, got {width!r}", parameter="width")
    if units == "m":
        return value
    if units != "diameter":
        raise InputError(f"units must be 'diameter' or 'm', got {units!r}", parameter="units")
    return value * mean_diameter(ds)


def _cutoff(kernel_id: int, w: float, d: int) -> float:
    return GAUSS_CUTOFF * w if kernel_id == 0 else LUCY_CUTOFF[d] * w


def _discrete_kernel(kernel_id: int, w: float, h: float, d: int) -> np.ndarray:
    """The kernel sampled at the grid offsets within its cutoff, normalised to sum(K) h^d = 1."""
    c = _cutoff(kernel_id, w, d)
    m = int(math.ceil(c / h))
    offsets = np.arange(-m, m + 1) * h
    grids = np.meshgrid(*([offsets] * d), indexing="ij")
    r = np.sqrt(sum(g * g for g in grids))
    if kernel_id == 0:
        k = np.where(r < c, np.exp(-0.5 * (r / w) ** 2), 0.0)
    else:
        t = r / c
        k = np.where(t < 1.0, (1 + 3 * t) * (1 - t) ** 3, 0.0)
    return k / (k.sum() * h**d)


def box_extent(ds, axes):
    """Per axis (lo, hi) of the particles (centre -/+ radius) over every snapshot."""
    lo = np.full(len(axes), np.inf)
    hi = np.full(len(axes), -np.inf)
    for k in range(ds.granstat.n_snapshots):
        pos = positions(ds, k, axes)
        if pos is None:
            raise InputError(f"coarse-grained fields need the particle positions ({', '.join(axes)})",
                             parameter=axes[0])
        r = radii(ds, k)
        r = np.zeros(pos.shape[0]) if r is None else np.nan_to_num(r)
        ok = np.all(np.isfinite(pos), axis=1)
        if ok.any():
            lo = np.minimum(lo, (pos[ok] - r[ok, None]).min(axis=0))
            hi = np.maximum(hi, (pos[ok] + r[ok, None]).max(axis=0))
    return lo, hi


def _gauss_legendre(n):
    x, w = np.polynomial.legendre.leggauss(n)
    return 0.5 * (x + 1.0), 0.5 * w


class _Convolution:
    """Convolution of (padded grid..., values) arrays with one kernel, its FFT made once.

    The grid is padded by more than the kernel's half-width, so a circular
    convolution of the grid's own size (``scipy.fft.next_fast_len``) is the
    linear one on the unpadded cells ``pad .. pad + n_cells``, which are kept:
    the wrap-around only reaches the padding.
    """

    def __init__(self, kern, shape, pad, n_cells):
        from scipy import fft

        half = kern.shape[0] // 2
        if pad < half:
            raise ValueError("the padding must exceed the kernel's half-width")
        self.fft = fft
        self.d = kern.ndim
        self.size = [fft.next_fast_len(int(s), real=True) for s in shape]
        self.axes = tuple(range(self.d))
        wrapped = np.zeros(self.size)
        offsets = np.arange(-half, half + 1)
        index = np.ix_(*[offsets % n for n in self.size])
        wrapped[index] = kern  # the kernel's centre at index 0
        self.kernel = fft.rfftn(wrapped, axes=self.axes)[..., None]
        self.crop = tuple(slice(pad, pad + n) for n in n_cells)

    def __call__(self, cube):
        out = np.zeros(tuple(s.stop - s.start for s in self.crop) + (cube.shape[-1],))
        live = np.flatnonzero(np.any(cube.reshape(-1, cube.shape[-1]) != 0, axis=0))
        if live.size:
            spectrum = self.fft.rfftn(cube[..., live], s=self.size, axes=self.axes) * self.kernel
            out[..., live] = self.fft.irfftn(spectrum, s=self.size, axes=self.axes)[self.crop]
        return out


def _line_sources(c, pos, walls: bool):
    """Starts (particle i's centre), branch vectors and the d*d values -l_a f_b of the contacts kept."""
    keep = np.ones(c.n, dtype=bool) if walls else c.pair.copy()
    start = pos[c.i[keep]]
    branch = c.branch[keep]
    values = -(branch[:, :, None] * c.force[keep][:, None, :]).reshape(int(keep.sum()), -1)
    return start, branch, values


def fields(ds: xr.Dataset, kernel: str = "gaussian", width: float = 2.0, *, units: str = "diameter",
           spacing: float | None = None, bounds=None, walls: bool = True) -> xr.Dataset:
    """Coarse-grained density (1) and contact stress (2) on a regular grid, per snapshot.

    Parameters
    ----------
    kernel
        ``"gaussian"`` or ``"lucy"`` (module docstring).
    width
        The kernel's standard deviation w, in mean particle diameters
        (``units="diameter"``, default) or in m (``units="m"``); > 0.
    spacing
        Cell size h (same units as ``width``); default w/2.
    bounds
        ``[(lo, hi), ...]`` per axis (m): the region of the grid; default the
        particles' extent (centres -/+ radii) over all snapshots.  Sources
        outside it still count (the grid is padded by the kernel's cutoff),
        and the field is given on its cells only.
    walls
        Include the wall contacts (with their lever arm to the contact point).

    Returns
    -------
    xarray.Dataset
        ``stress`` (snapshot, <axes>, row, column) in Pa (N/m in 2D),
        ``pressure`` (snapshot, <axes>) = trace/d, and ``density`` (kg/m^3;
        kg/m^2 in 2D) where the dataset has particle masses; coordinates the
        cell centres (m).  Attributes: kernel, width (m), spacing (m),
        cell_volume, and ``dropped``: line samples outside the padded grid
        (0 with the default bounds).
    """
    kernel_id = _check_kernel(kernel)
    axes = spatial_axes(ds)
    d = len(axes)
    w = kernel_width(ds, width, units)
    h = w / 2.0 if spacing is None else kernel_width(ds, spacing, units)
    if bounds is None:
        lo, hi = box_extent(ds, axes)
    else:
        b = np.asarray(bounds, dtype=float)
        if b.shape != (d, 2) or not np.all(np.isfinite(b)):
            raise InputError(f"bounds must be {d} pairs (lo, hi) in m, one per axis {', '.join(axes)}",
                             parameter="bounds")
        lo, hi = b[:, 0], b[:, 1]
    if not (np.isfinite(lo).all() and np.isfinite(hi).all()) or np.any(hi <= lo):
        raise InputError(f"the grid has no cells: bounds {list(zip(lo.tolist(), hi.tolist()))} with spacing "
                         f"{h:g} m", parameter="bounds")
    with np.errstate(over="ignore"):
        total = float(np.prod((hi - lo) / h))
    check.cells(total * h, h, "spacing", "the grid")  # the product of the cells along every axis, capped
    n_cells = np.array([check.cells(b - a, h, "spacing", "the grid") for a, b in zip(lo, hi)], dtype=np.int64)
    if int(np.prod(n_cells)) > check.MAX_CELLS:
        raise InputError(f"the grid would have {int(np.prod(n_cells))} cells: choose a larger spacing",
                         parameter="spacing")
    from granstat.network._chain_kernels import deposit_lines

    kern = _discrete_kernel(kernel_id, w, h, d)
    pad = kern.shape[0] // 2 + 1
    shape = n_cells + 2 * pad
    origin = lo - pad * h + 0.5 * h  # the first node (a cell centre of the padded grid)
    ids = particle_ids(ds)
    n_s = ds.granstat.n_snapshots
    stress = np.zeros((n_s, *n_cells, d, d))
    has_mass = "mass" in ds.variables
    density = np.zeros((n_s, *n_cells)) if has_mass else None
    dropped = np.zeros(1, dtype=np.int64)
    convolve = _Convolution(kern, shape, pad, n_cells)
    for k in range(n_s):
        c = snapshot_contacts(ds, k, vectors=True, what="the coarse-grained stress", ids=ids, axes=axes)
        pos = positions(ds, k, axes)
        if pos is None:
            raise InputError(f"the coarse-grained stress needs the particle positions ({', '.join(axes)})",
                             parameter=axes[0])
        grid = np.zeros((int(np.prod(shape)), d * d))
        if c.n:
            start, branch, values = _line_sources(c, pos, walls)
            lmax = float(np.sqrt((branch**2).sum(axis=1)).max(initial=0.0))
            nodes, weights = _gauss_legendre(int(min(64, max(2, math.ceil(2.0 * lmax / w)))))
            deposit_lines(origin, h, shape, np.ascontiguousarray(start), np.ascontiguousarray(branch),
                          np.ascontiguousarray(values), nodes, weights, grid, dropped)
        stress[k] = convolve(grid.reshape(*shape, d * d)).reshape(*n_cells, d, d)
        if has_mass:
            m = np.asarray(ds["mass"].isel(snapshot=k).values if "snapshot" in ds["mass"].dims
                           else ds["mass"].values, dtype=float)
            ok = np.isfinite(m) & np.all(np.isfinite(pos), axis=1)
            mgrid = np.zeros((int(np.prod(shape)), 1))
            deposit_lines(origin, h, shape, np.ascontiguousarray(pos[ok]), np.zeros((int(ok.sum()), d)),
                          np.ascontiguousarray(m[ok, None]), np.zeros(1), np.ones(1), mgrid, dropped)
            density[k] = convolve(mgrid.reshape(*shape, 1))[..., 0]
    centres = {a: (a, lo[n] + (np.arange(n_cells[n]) + 0.5) * h, {"units": "m", "long_name": f"{a} (cell centre)"})
               for n, a in enumerate(axes)}
    dims = ("snapshot",) + axes
    su = stress_units(d)
    data = {
        "stress": (dims + ("row", "column"), stress, {"units": su, "long_name":
                                                      "coarse-grained contact stress (compression positive)"}),
        "pressure": (dims, np.trace(stress, axis1=-2, axis2=-1) / d,
                     {"units": su, "long_name": "coarse-grained pressure trace/d"}),
    }
    if has_mass:
        data["density"] = (dims, density, {"units": "kg/m^3" if d == 3 else "kg/m^2",
                                           "long_name": "coarse-grained mass density"})
    return xr.Dataset(data, coords={**centres, "row": list(axes), "column": list(axes)},
                      attrs={"kernel": kernel, "width": w, "width_units": "m", "spacing": h,
                             "cell_volume": h**d, "walls": int(bool(walls)), "dropped": int(dropped[0]),
                             "spatial_axes": " ".join(axes)})


def cross_section(ds: xr.Dataset, axes, area=None) -> float:
    """The horizontal cross-section A (m; m^2 in 3D): ``area``, else ``box_width`` (2D), else the particles' extent."""
    d = len(axes)
    if area is not None:
        value = float(area)
        if not np.isfinite(value) or value <= 0:
            raise InputError(f"area must be > 0, got {area!r}", parameter="area")
        return value
    if d == 2 and "box_width" in ds.attrs:
        return float(ds.attrs["box_width"])
    up = up_axis(axes)
    lo, hi = box_extent(ds, axes)
    side = [hi[a] - lo[a] for a in range(d) if a != up]
    value = float(np.prod(side))
    if not value > 0:
        raise InputError("the cross-section is unknown: pass area=", parameter="area")
    return value


def depth_profile(ds: xr.Dataset, kernel: str = "gaussian", width: float = 1.0, *, units: str = "diameter",
                  spacing: float | None = None, walls: bool = True, area=None) -> xr.Dataset:
    """The fields (1), (2) averaged over the horizontal cross-section A, against height and depth.

    ``width``, ``units``, ``spacing`` as in :func:`fields` (default spacing w/4),
    1D kernel along the vertical (z, or y of a 2D x-y pack); the line integrals
    are done through the kernel's CDF (module docstring).  ``area``: A in m^2 (m in 2D); default the
    DEM's ``box_width`` or the particles' horizontal extent.

    Returns a Dataset along the vertical axis (cell centres, m, from the
    lowest particle bottom to the highest particle top) with coordinate
    ``depth`` (m below the highest particle top): ``stress`` (snapshot, <up>,
    row, column), ``vertical_stress`` (its <up><up> component) in Pa (N/m
    in 2D), ``vertical_load`` = vertical_stress * A (N: what the contacts
    across that height carry), and ``density`` (kg/m^3; kg/m^2 in 2D) with
    masses.  Attribute ``area``.
    """
    kernel_id = _check_kernel(kernel)
    axes = spatial_axes(ds)
    d = len(axes)
    up = up_axis(axes)
    w = kernel_width(ds, width, units)
    h = w / 4.0 if spacing is None else kernel_width(ds, spacing, units)
    a_cs = cross_section(ds, axes, area)
    lo, hi = box_extent(ds, axes)
    n_z = check.cells(hi[up] - lo[up], h, "spacing", "the depth profile") if hi[up] > lo[up] else 0
    if n_z < 1:
        raise InputError("the depth profile has no cells: the particles have no vertical extent",
                         parameter="spacing")
    z = lo[up] + (np.arange(n_z) + 0.5) * h
    from granstat.network._chain_kernels import cdf_table, line_profile

    kw = w if kernel_id == 0 else LUCY_CUTOFF[1] * w
    cutoff = _cutoff(kernel_id, w, 1)
    cdf = np.empty(4097)
    pdf = np.empty(4097)
    cdf_table(kw, kernel_id, cutoff, cdf.size, cdf, pdf)
    ids = particle_ids(ds)
    n_s = ds.granstat.n_snapshots
    out = np.zeros((n_s, n_z, d * d))
    dens = np.zeros((n_s, n_z, 1))
    has_mass = "mass" in ds.variables
    for k in range(n_s):
        c = snapshot_contacts(ds, k, vectors=True, what="the stress depth profile", ids=ids, axes=axes)
        pos = positions(ds, k, axes)
        if pos is None:
            raise InputError(f"the stress depth profile needs the particle positions ({', '.join(axes)})",
                             parameter=axes[up])
        if c.n:
            start, branch, values = _line_sources(c, pos, walls)
            line_profile(z, h, kw, cutoff, cdf, pdf, np.ascontiguousarray(start[:, up]),
                         np.ascontiguousarray(branch[:, up]), np.ascontiguousarray(values), out[k])
        if has_mass:
            m = np.asarray(ds["mass"].isel(snapshot=k).values if "snapshot" in ds["mass"].dims
                           else ds["mass"].values, dtype=float)
            ok = np.isfinite(m) & np.isfinite(pos[:, up])
            line_profile(z, h, kw, cutoff, cdf, pdf, np.ascontiguousarray(pos[ok, up]), np.zeros(int(ok.sum())),
                         np.ascontiguousarray(m[ok, None]), dens[k])
    out /= a_cs
    dens /= a_cs
    tensor = out.reshape(n_s, n_z, d, d)
    name = axes[up]
    su = stress_units(d)
    data = {
        "stress": (("snapshot", name, "row", "column"), tensor,
                   {"units": su, "long_name": "coarse-grained contact stress, cross-section average"}),
        "vertical_stress": (("snapshot", name), tensor[:, :, up, up],
                            {"units": su, "long_name": f"vertical stress sigma_{name}{name}"}),
        "vertical_load": (("snapshot", name), tensor[:, :, up, up] * a_cs,
                          {"units": "N", "long_name": "vertical load across the height"}),
    }
    if has_mass:
        data["density"] = (("snapshot", name), dens[:, :, 0], {"units": "kg/m^3" if d == 3 else "kg/m^2",
                                                               "long_name": "coarse-grained mass density"})
    return xr.Dataset(data, coords={name: (name, z, {"units": "m", "long_name": f"height {name}"}),
                                    "depth": (name, hi[up] - z, {"units": "m", "long_name":
                                                                 "depth below the top of the pack"}),
                                    "row": list(axes), "column": list(axes)},
                      attrs={"kernel": kernel, "width": w, "spacing": h, "area": a_cs,
                             "area_units": "m" if d == 2 else "m^2", "walls": int(bool(walls)),
                             "spatial_axes": " ".join(axes)})
