"""The walls' share of the load: stress along each wall, the Janssen fit, P(f) of a wall, the bottom check.

**Stress along a wall.**  The contacts of a wall (ids -1 bottom, -2 top, -3
left, -4 right, -5 other) are binned by their contact point (the particle's
centre plus its branch vector): side walls by depth below the top of the pack,
the bottom and top walls along the first horizontal axis.  In a bin of extent
``dh`` on a wall of length ``L`` out of the plane, the normal and tangential
stresses are::

    sigma_n = sum F_n / (dh L),     tau = sum f_t,up / (dh L)

with ``f_t,up`` the component of the wall's force on the particles along the
vertical (side walls; positive when the wall holds the pack up) or along the
wall (bottom, top).  In 2D there is no L (the 2D stress convention: force
per length of wall, N/m); in 3D L is the wall's horizontal length and the unit
is Pa.  The standard error of a bin is ``sqrt(sum F^2) / (dh L)`` (each
contact's force an independent draw).

**Janssen.**  For a column of cross-section A and perimeter P (hydraulic
radius R_h = A/P: W/2 for a 2D column of width W), bulk unit weight
gamma = rho_b g, wall friction mu and Janssen's ratio K = sigma_h / sigma_v,
the vertical stress at depth h under a top stress sigma_0 obeys
d sigma_v / dh = gamma - (K mu / R_h) sigma_v, so the wall's normal stress is::

    sigma_n(h) = K [gamma lambda + (sigma_0 - gamma lambda) exp(-h / lambda)],
    lambda = R_h / (K mu)                                                    (1)

(lambda the saturation length).  :func:`janssen_fit` fits (1) for K,
lambda and sigma_0 by weighted least squares (``scipy.optimize.curve_fit``,
``absolute_sigma=True``), gamma known; it reports ``K mu = R_h / lambda`` and
``mu = K mu / K`` with errors from the covariance (first-order propagation).

**The bottom.**  In a static pack the walls carry what gravity and the
piston put in: ``F_bottom + F_side,up = W + F_piston`` (W the particles'
weight, F_side,up the side walls' upward friction).  :func:`janssen` reports
both sides and the side walls' share ``F_side,up / (W + F_piston)`` (the
Janssen effect: the fraction of the push the side walls take).
"""

from __future__ import annotations

import numpy as np
import xarray as xr

from granstat.errors import InputError
from granstat.network import _arguments as check
from granstat.network._common import WALL_NAMES, particle_ids, positions, snapshot_contacts, spatial_axes, up_axis
from granstat.network.fields import box_extent, kernel_width
from granstat.network.walls import walls

__all__ = ["wall_profile", "janssen_fit", "janssen", "wall_force_distribution", "janssen_stress", "G"]

G = 9.81
_WALL_IDS = {name: wid for wid, name in WALL_NAMES.items()}
SIDE_WALLS = ("left", "right")


def janssen_stress(depth, K, saturation_length, top_stress, unit_weight):
    """The wall normal stress (1) at ``depth`` (m): K [gamma lambda + (sigma_0 - gamma lambda) e^(-h/lambda)]."""
    gl = unit_weight * saturation_length
    return K * (gl + (top_stress - gl) * np.exp(-np.asarray(depth, dtype=float) / saturation_length))


def janssen_fit(depth, stress, stress_err, *, unit_weight: float, hydraulic_radius: float,
                top_stress: float | None = None) -> dict:
    """Fit the Janssen profile (1) to a wall's normal stress against depth.

    ``depth`` (m), ``stress`` and ``stress_err`` (its standard errors, > 0), as
    many; ``unit_weight`` gamma = rho_b g (N/m^3; N/m^2 in 2D); ``hydraulic_radius``
    R_h = A/P (m); ``top_stress`` sigma_0 fixed if given, else fitted.  Returns
    a dict: ``K``, ``saturation_length`` (m), ``top_stress``, their ``*_stderr``,
    ``k_mu`` = R_h / lambda and ``mu`` = k_mu / K with errors, ``chi2``, ``dof``,
    ``n_points``, ``success`` and ``message``.  Fewer points than free
    parameters + 1, or a failed fit, give NaN values and ``success = False``.
    """
    from scipy.optimize import curve_fit

    h = np.asarray(depth, dtype=float)
    s = np.asarray(stress, dtype=float)
    e = np.asarray(stress_err, dtype=float)
    ok = np.isfinite(h) & np.isfinite(s) & np.isfinite(e) & (e > 0)
    h, s, e = h[ok], s[ok], e[ok]
    names = ["K", "saturation_length"] + ([] if top_stress is not None else ["top_stress"])
    out = {n: np.nan for n in ("K", "saturation_length", "top_stress", "k_mu", "mu")}
    out.update({f"{n}_stderr": np.nan for n in ("K", "saturation_length", "top_stress", "k_mu", "mu")})
    out.update(chi2=np.nan, dof=0, n_points=int(h.size), success=False, message="")
    if not (np.isfinite(unit_weight) and unit_weight >= 0 and np.isfinite(hydraulic_radius) and hydraulic_radius > 0):
        raise InputError("janssen_fit needs unit_weight >= 0 and hydraulic_radius > 0", parameter="unit_weight")
    if h.size < len(names) + 1:
        out["message"] = f"{h.size} usable point(s) for {len(names)} parameters"
        return out
    span = max(float(np.ptp(h)), 1e-12)

    def model(x, K, lam, s0=top_stress):
        return janssen_stress(x, K, lam, s0, unit_weight)

    s_top = float(s[np.argmin(h)])
    guess_s0 = top_stress if top_stress is not None else max(abs(s_top), 1e-300) * 2.0
    lam0 = span
    k0 = max(abs(s_top) / max(abs(guess_s0), 1e-300), 1e-3)
    p0 = [k0, lam0] + ([] if top_stress is not None else [guess_s0])
    lower = [0.0, 1e-6 * span] + ([] if top_stress is not None else [0.0])
    upper = [np.inf, 1e6 * span] + ([] if top_stress is not None else [np.inf])
    try:
        popt, pcov = curve_fit(model, h, s, p0=p0, sigma=e, absolute_sigma=True, bounds=(lower, upper),
                               max_nfev=20000)
    except (RuntimeError, ValueError) as error:
        out["message"] = str(error)
        return out
    perr = np.sqrt(np.clip(np.diag(pcov), 0, np.inf)) if np.all(np.isfinite(pcov)) else np.full(len(popt), np.nan)
    for n, v, err in zip(names, popt, perr):
        out[n], out[f"{n}_stderr"] = float(v), float(err)
    if top_stress is not None:
        out["top_stress"], out["top_stress_stderr"] = float(top_stress), 0.0
    K, lam = popt[0], popt[1]
    out["k_mu"] = hydraulic_radius / lam
    out["k_mu_stderr"] = hydraulic_radius * perr[1] / lam**2
    out["mu"] = out["k_mu"] / K if K > 0 else np.nan
    # mu = R_h / (K lambda): gradient (-mu/K, -mu/lambda) over (K, lambda)
    grad = np.array([-out["mu"] / K, -out["mu"] / lam]) if K > 0 else np.full(2, np.nan)
    out["mu_stderr"] = float(np.sqrt(max(grad @ pcov[:2, :2] @ grad, 0.0))) if K > 0 else np.nan
    resid = (s - model(h, *popt)) / e
    out["chi2"] = float(resid @ resid)
    out["dof"] = int(h.size - len(popt))
    out["success"] = True
    out["message"] = "fitted " + ", ".join(names)
    return out


def _wall_geometry(ds, axes):
    lo, hi = box_extent(ds, axes)
    return lo, hi


def _wall_contacts(ds, k, c, axes, wid):
    """Contact points (n, d), normal forces and force vectors of the contacts with wall ``wid``."""
    mask = c.wall == wid
    pos = positions(ds, k, axes)
    if pos is None:
        raise InputError(f"the stress along a wall needs the particle positions ({', '.join(axes)})",
                         parameter=axes[0])
    point = pos[c.i[mask]] + c.branch[mask]
    return point, c.fn[mask], c.force[mask]


def wall_profile(ds: xr.Dataset, wall: str = "left", *, bin_width: float = 2.0, units: str = "diameter",
                 wall_length: float | None = None) -> xr.Dataset:
    """Normal and tangential stress along one wall, binned (module docstring).

    ``wall``: bottom, top, left, right or other; ``bin_width`` in mean
    diameters (``units="diameter"``) or m; ``wall_length``: the wall's length
    out of the plane in 3D (m; default the particles' extent along the third
    axis), 1 m in 2D.  Side walls (left, right, other) are binned by depth
    below the top of the pack (coordinate ``position`` = depth), the bottom
    and top along the first horizontal axis.  Returns a Dataset (snapshot,
    position): ``contacts``, ``normal_stress``, ``normal_stress_stderr``,
    ``tangential_stress`` (vertical component of the wall's force for side
    walls, along the wall for bottom/top), ``tangential_stress_stderr``.  A wall
    with no contacts gives zero contacts and NaN stresses.
    """
    if wall not in _WALL_IDS:
        raise InputError(f"wall must be one of {', '.join(_WALL_IDS)}, got {wall!r}", parameter="wall")
    wid = _WALL_IDS[wall]
    axes = spatial_axes(ds)
    d = len(axes)
    up = up_axis(axes)
    horizontal = [a for a in range(d) if a != up]
    dh = kernel_width(ds, bin_width, units)
    lo, hi = _wall_geometry(ds, axes)
    side = wall in ("left", "right", "other")
    along = up if side else horizontal[0]
    if d == 2:
        length = 1.0
    elif wall_length is not None:
        length = check.number(wall_length, "wall_length", minimum=0.0, strict_min=True)
    else:  # left/right walls face x: their length runs along the other horizontal axis (y), as the bins of bottom/top
        length = float(hi[horizontal[-1]] - lo[horizontal[-1]])
    if not length > 0:
        raise InputError("the wall's length out of the plane is unknown: pass wall_length=", parameter="wall_length")
    extent = hi[along] - lo[along]
    n_bins = check.cells(extent, dh, "bin_width", f"the {wall} wall profile")
    edges = np.arange(n_bins + 1) * dh
    ids = particle_ids(ds)
    n_s = ds.granstat.n_snapshots
    count = np.zeros((n_s, n_bins), dtype=np.int64)
    sn = np.full((n_s, n_bins), np.nan)
    sn_e = np.full((n_s, n_bins), np.nan)
    st = np.full((n_s, n_bins), np.nan)
    st_e = np.full((n_s, n_bins), np.nan)
    area = dh * length
    for k in range(n_s):
        c = snapshot_contacts(ds, k, vectors=True, what="the stress along a wall", ids=ids, axes=axes)
        point, fn, force = _wall_contacts(ds, k, c, axes, wid)
        coordinate = (hi[up] - point[:, up]) if side else (point[:, along] - lo[along])
        b = np.clip(np.floor(coordinate / dh).astype(np.int64), 0, n_bins - 1)
        tang = force[:, up] if side else force[:, along]
        count[k] = np.bincount(b, minlength=n_bins)
        has = count[k] > 0
        sn[k, has] = (np.bincount(b, weights=fn, minlength=n_bins) / area)[has]
        sn_e[k, has] = (np.sqrt(np.bincount(b, weights=fn**2, minlength=n_bins)) / area)[has]
        st[k, has] = (np.bincount(b, weights=tang, minlength=n_bins) / area)[has]
        st_e[k, has] = (np.sqrt(np.bincount(b, weights=tang**2, minlength=n_bins)) / area)[has]
    unit = "N/m" if d == 2 else "Pa"
    pos_name = "depth below the top of the pack" if side else f"{axes[along]} from the pack's edge"
    return xr.Dataset(
        {"contacts": (("snapshot", "position"), count, {"units": "1", "long_name": f"contacts with the {wall} wall"}),
         "normal_stress": (("snapshot", "position"), sn, {"units": unit, "long_name":
                                                          f"normal stress on the {wall} wall"}),
         "normal_stress_stderr": (("snapshot", "position"), sn_e, {"units": unit, "long_name":
                                                                   "standard error of the normal stress"}),
         "tangential_stress": (("snapshot", "position"), st, {"units": unit, "long_name":
                                                              f"tangential stress on the {wall} wall"}),
         "tangential_stress_stderr": (("snapshot", "position"), st_e, {"units": unit, "long_name":
                                                                       "standard error of the tangential stress"})},
        coords={"position": ("position", 0.5 * (edges[1:] + edges[:-1]), {"units": "m", "long_name": pos_name})},
        attrs={"wall": wall, "bin_width": dh, "wall_length": length, "spatial_axes": " ".join(axes)},
    )


def _weights(ds, k):
    if "mass" not in ds.variables:
        return None
    m = ds["mass"]
    return np.asarray(m.isel(snapshot=k).values if "snapshot" in m.dims else m.values, dtype=float)


def janssen(ds: xr.Dataset, *, bin_width: float = 2.0, units: str = "diameter", g: float = G,
            top_stress: str | float | None = "load", hydraulic_radius: float | None = None) -> xr.Dataset:
    """The Janssen fit (1) of the side walls and the bottom's consistency check, per snapshot.

    The left and right walls' normal stress profiles (:func:`wall_profile`)
    are pooled (their bins summed, errors in quadrature, the stress per wall)
    and fitted with ``gamma`` = the particles' weight over the volume they fill
    (m g summed over the extent of the pack; N/m^3, N/m^2 in 2D) and the
    hydraulic radius A/P (2D: W/2 with W the pack's width; 3D: the box's
    horizontal area over its perimeter, or ``hydraulic_radius``).
    ``top_stress``: ``"load"`` (default: sigma_0 = the top wall's push, or the
    applied load, over the cross-section), ``"fit"`` (sigma_0 free) or a number.

    Returns a Dataset along ``snapshot``: ``saturation_length`` (m), ``k_mu``,
    ``janssen_K``, ``wall_mu``, ``top_stress`` with ``*_stderr``,
    ``janssen_chi2``, ``janssen_dof``; ``side_wall_load`` (N: the side walls'
    upward friction), ``side_wall_share`` (of weight + piston),
    ``bottom_load`` (N: the bottom's vertical force on the pack),
    ``weight`` (N), ``piston_load`` (N: the top wall's downward push, else the
    applied load), and ``balance_residual`` = (bottom + side - weight - piston)
    / (weight + piston).  Snapshots whose side walls have no contacts get NaN
    fit values and ``side_wall_contacts`` = 0; without particle masses (``mass``) the fit is
    not made (NaN) and ``weight`` is NaN.
    """
    g = check.number(g, "g", minimum=0.0)
    hydraulic_radius = check.number(hydraulic_radius, "hydraulic_radius", minimum=0.0, strict_min=True,
                                    optional=True)
    axes = spatial_axes(ds)
    d = len(axes)
    up = up_axis(axes)
    lo, hi = box_extent(ds, axes)
    horizontal = [a for a in range(d) if a != up]
    widths = [hi[a] - lo[a] for a in horizontal]
    if hydraulic_radius is None:
        if d == 2:
            width = float(ds.attrs.get("box_width", widths[0]))
            hydraulic_radius = width / 2.0
            cross = width
        else:
            cross = widths[0] * widths[1]
            hydraulic_radius = cross / (2.0 * (widths[0] + widths[1]))
    else:
        cross = float(np.prod(widths))
    height = hi[up] - lo[up]
    profiles = [wall_profile(ds, w, bin_width=bin_width, units=units) for w in SIDE_WALLS]
    walls_ds = walls(ds)
    n_s = ds.granstat.n_snapshots
    names = ("saturation_length", "k_mu", "K", "mu", "top_stress")
    fit = {n: np.full(n_s, np.nan) for n in names}
    err = {n: np.full(n_s, np.nan) for n in names}
    chi2 = np.full(n_s, np.nan)
    dof = np.zeros(n_s, dtype=np.int64)
    side_contacts = np.zeros(n_s, dtype=np.int64)
    weight = np.full(n_s, np.nan)
    gamma = np.full(n_s, np.nan)
    f_name = f"force_{axes[up]}"
    have_forces = f_name in walls_ds
    bottom = walls_ds[f_name].sel(wall="bottom").values if have_forces else np.full(n_s, np.nan)
    side = (walls_ds[f_name].sel(wall=list(SIDE_WALLS)).sum("wall").values if have_forces
            else np.full(n_s, np.nan))
    piston = -walls_ds[f_name].sel(wall="top").values if have_forces else np.full(n_s, np.nan)
    applied = np.asarray(ds["applied_load"].values, dtype=float) if "applied_load" in ds.variables else None
    for k in range(n_s):
        m = _weights(ds, k)
        if m is not None:
            weight[k] = float(np.nansum(m)) * g
            gamma[k] = weight[k] / (cross * height)
        if have_forces and walls_ds["contacts"].sel(wall="top").values[k] == 0 and applied is not None:
            piston[k] = applied[k] if np.isfinite(applied[k]) else piston[k]
        n = sum(p.contacts.values[k] for p in profiles)
        side_contacts[k] = int(n.sum())
        if not side_contacts[k] or not np.isfinite(gamma[k]):
            continue
        sn = sum(np.nan_to_num(p.normal_stress.values[k]) for p in profiles) / len(profiles)
        se = np.sqrt(sum(np.nan_to_num(p.normal_stress_stderr.values[k]) ** 2 for p in profiles)) / len(profiles)
        used = n > 0
        if top_stress == "fit":
            s0 = None
        elif top_stress == "load":
            s0 = piston[k] / cross if np.isfinite(piston[k]) else None
        else:
            s0 = float(top_stress)
        r = janssen_fit(profiles[0].position.values[used], sn[used], se[used], unit_weight=gamma[k],
                        hydraulic_radius=hydraulic_radius, top_stress=s0)
        for n_ in names:
            fit[n_][k], err[n_][k] = r[n_], r[f"{n_}_stderr"]
        chi2[k], dof[k] = r["chi2"], r["dof"]
    total = weight + piston
    stress_u = "N/m" if d == 2 else "Pa"
    long = {"saturation_length": ("m", "Janssen saturation length lambda = R_h / (K mu)"),
            "k_mu": ("1", "Janssen K mu = R_h / lambda"), "K": ("1", "Janssen ratio K = sigma_h / sigma_v"),
            "mu": ("1", "wall friction mu from the Janssen fit"), "top_stress": (stress_u, "Janssen top stress sigma_0")}
    data = {}
    for n_ in names:
        key = {"K": "janssen_K", "mu": "wall_mu"}.get(n_, n_)
        u, text = long[n_]
        data[key] = ("snapshot", fit[n_], {"units": u, "long_name": text})
        data[f"{key}_stderr"] = ("snapshot", err[n_], {"units": u, "long_name": f"standard error of {key}"})
    data.update({
        "janssen_chi2": ("snapshot", chi2, {"units": "1", "long_name": "chi^2 of the Janssen fit"}),
        "janssen_dof": ("snapshot", dof, {"units": "1", "long_name": "degrees of freedom of the Janssen fit"}),
        "side_wall_contacts": ("snapshot", side_contacts, {"units": "1", "long_name": "side-wall contacts"}),
        "side_wall_load": ("snapshot", side, {"units": "N", "long_name": "upward friction of the side walls"}),
        "side_wall_share": ("snapshot", side / total, {"units": "1", "long_name":
                                                      "side walls' share of weight + piston"}),
        "bottom_load": ("snapshot", bottom, {"units": "N", "long_name": "vertical force of the bottom on the pack"}),
        "weight": ("snapshot", weight, {"units": "N", "long_name": "weight of the particles"}),
        "piston_load": ("snapshot", piston, {"units": "N", "long_name": "downward push of the top wall"}),
        "balance_residual": ("snapshot", (bottom + side - total) / total,
                             {"units": "1", "long_name": "(bottom + side - weight - piston) / (weight + piston)"}),
        "unit_weight": ("snapshot", gamma, {"units": "N/m^2" if d == 2 else "N/m^3",
                                            "long_name": "bulk unit weight gamma"}),
    })
    return xr.Dataset(data, attrs={"hydraulic_radius": float(hydraulic_radius), "cross_section": float(cross),
                                   "bin_width": profiles[0].attrs["bin_width"], "g": float(g),
                                   "top_stress": str(top_stress), "spatial_axes": " ".join(axes)})


def wall_force_distribution(ds: xr.Dataset, wall: str = "bottom", *, bins: int = 20) -> xr.Dataset:
    """P(f) of one wall's contacts, f = F_n / <F_n> of that wall (the carbon-paper measurement for the bottom).

    Returns a Dataset (snapshot, bin): ``pdf`` (probability density of f,
    ``numpy.histogram(density=True)`` on ``bins`` equal bins over [0, max f]
    of all snapshots), ``contacts`` and ``mean_force`` (snapshot, N); a wall with
    no contacts gives counts of 0 and NaN densities.
    """
    if wall not in _WALL_IDS:
        raise InputError(f"wall must be one of {', '.join(_WALL_IDS)}, got {wall!r}", parameter="wall")
    bins = check.whole(bins, "bins", minimum=1, maximum=check.MAX_BINS)
    axes = spatial_axes(ds)
    ids = particle_ids(ds)
    n_s = ds.granstat.n_snapshots
    forces = []
    for k in range(n_s):
        c = snapshot_contacts(ds, k, what="the wall force distribution", ids=ids, axes=axes)
        forces.append(c.fn[c.wall == _WALL_IDS[wall]])
    scaled = [f / f.mean() if f.size and f.mean() > 0 else np.zeros(0) for f in forces]
    top = max([float(s.max()) for s in scaled if s.size], default=1.0)
    edges = np.linspace(0.0, top, int(bins) + 1)
    pdf = np.full((n_s, int(bins)), np.nan)
    count = np.zeros(n_s, dtype=np.int64)
    for k, s in enumerate(scaled):
        count[k] = s.size
        if s.size:
            pdf[k] = np.histogram(s, bins=edges, density=True)[0]
    return xr.Dataset(
        {"pdf": (("snapshot", "bin"), pdf, {"units": "1", "long_name": f"P(f) of the {wall} wall's contacts"}),
         "contacts": ("snapshot", count, {"units": "1", "long_name": f"contacts with the {wall} wall"}),
         "mean_force": ("snapshot", np.array([f.mean() if f.size else np.nan for f in forces]),
                        {"units": "N", "long_name": "mean normal force on the wall"})},
        coords={"f": ("bin", 0.5 * (edges[1:] + edges[:-1]), {"units": "1", "long_name": "f = F_n / <F_n>"})},
        attrs={"wall": wall},
    )
