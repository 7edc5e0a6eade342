"""The walls' share of the load: stress along each wall, the Janssen fit, P(f) of a wall, the bottom check.

**Stress along a wall.**  The contacts of a wall (ids -1 bottom, -2 top, -3
left, -4 right, -5 other, -6 front, -7 back) are binned by their contact point (the particle's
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
gamma = rho_b g, Janssen's ratio K = sigma_h / sigma_v and a wall that holds
the pack up with a shear stress tau_w = m sigma_n (m the wall's stress
ratio: the friction coefficient mu only where every wall contact slides),
the vertical stress at depth h under a top stress sigma_0 obeys
d sigma_v / dh = gamma - (K m / R_h) sigma_v, so the wall's normal stress is::

    sigma_n(h) = K [gamma lambda + (sigma_0 - gamma lambda) exp(-h / lambda)],
    lambda = R_h / (K m)                                                     (1)

(lambda the saturation length).  :func:`janssen_fit` fits (1) for K,
lambda and sigma_0 by weighted least squares, gamma known, profiling chi^2
over lambda (at fixed lambda (1) is linear in K and K sigma_0); it reports
the wall coupling ``R_h / lambda`` (= K m) and the wall stress ratio
``m = R_h / (K lambda)`` with errors from the covariance (first-order
propagation), the K-lambda correlation and the profile intervals.  lambda is
fitted only where the data bound it: a pack far shorter than lambda shows no
saturation, and then K is reported with lambda -> infinity and sigma_0 given.
:func:`janssen` also gives the side walls' *measured* stress ratio, their
upward friction over their normal load, to set against the fitted m.

**The bottom.**  In a static pack the walls carry what gravity and the
piston put in: ``F_bottom + F_side,up = W + F_piston`` (W the particles'
weight, F_side,up the side walls' upward friction).  :func:`janssen` reports
both sides and the side walls' share ``F_side,up / (W + F_piston)`` (the
Janssen effect: the fraction of the push the side walls take).
"""

from __future__ import annotations


import numpy as np
import xarray as xr

from granstat.dataset import WALL_IDS, n_snapshots
from granstat.errors import InputError
from granstat.network import _arguments as check
from granstat.network.contacts import particle_ids, positions, snapshot_contacts, spatial_axes, up_axis
from granstat.network.fields import box_extent, kernel_width
from granstat.network.volume import cross_sections, pack_bounds, volume_attrs, volume_choice
from granstat.network.walls import walls

__all__ = ["wall_profile", "janssen_fit", "janssen", "wall_force_distribution", "janssen_stress", "G"]

G = 9.81
#: the walls binned by depth: left/right face the first horizontal axis, front/back y (3D)
SIDE_WALLS = ("left", "right", "front", "back")


def janssen_stress(depth, K, saturation_length, top_stress, unit_weight):
    """The wall normal stress (1) at ``depth``: K [gamma lambda + (sigma_0 - gamma lambda) e^(-h/lambda)].

    Parameters
    ----------
    depth : float or numpy.ndarray
        h, the depth below the top of the pack (m).
    K : float
        The Janssen coefficient (dimensionless).
    saturation_length : float
        lambda (m).
    top_stress : float
        sigma_0, the vertical stress at the top (Pa; N/m in 2D).
    unit_weight : float
        gamma = rho_b g (N/m^3; N/m^2 in 2D).

    Returns
    -------
    float or numpy.ndarray
        The wall's normal stress sigma_n (Pa; N/m in 2D), shaped as ``depth``.
    """
    gl = unit_weight * saturation_length
    return K * (gl + (top_stress - gl) * np.exp(-np.asarray(depth, dtype=float) / saturation_length))


#: the saturation lengths the profile is scanned over, in units of the depth span of the data
_LAMBDA_GRID = np.logspace(-2.5, 4.0, 391)
#: a covariance whose correlation matrix has an eigenvalue below this is singular: its directions are not fixed
_CONDITION = 1e-10
FIT_NAMES = ("K", "saturation_length", "top_stress", "wall_coupling", "wall_stress_ratio")


def _saturated_basis(h, lam, unit_weight):
    """(gamma lambda (1 - e^(-h/lambda)), e^(-h/lambda)) per depth and saturation length; lambda = inf: (gamma h, 1)."""
    lam = np.atleast_1d(np.asarray(lam, dtype=float))[:, None]
    with np.errstate(over="ignore", invalid="ignore"):
        x = h[None, :] / lam
        growth = np.where(np.isinf(lam), unit_weight * h[None, :], -unit_weight * lam * np.expm1(-x))
        decay = np.where(np.isinf(lam), 1.0, np.exp(-x))
    return growth, decay


def _profile(h, s, w, lam, unit_weight, top_stress, K=None):
    """chi^2 at each saturation length ``lam``, minimised over the linear parameters; also those parameters.

    sigma_n = K growth + (K sigma_0) decay is linear in K (sigma_0 given) or in
    (K, K sigma_0) (sigma_0 free): variable projection, one weighted least
    squares per lambda.  ``K`` given: only sigma_0 is free (the profile in K).
    Returns (chi2, K, sigma_0) arrays over ``lam``.
    """
    growth, decay = _saturated_basis(h, lam, unit_weight)
    if K is not None:  # the profile in K: sigma_0 the only linear parameter (or none)
        if top_stress is not None:
            model = K * (growth + top_stress * decay)
            return np.sum(w * (s - model) ** 2, axis=1), np.full(len(growth), K), np.full(len(growth), top_stress)
        r = s - K * growth
        a = np.sum(w * decay * decay, axis=1)
        ks0 = np.sum(w * decay * r, axis=1) / a
        chi2 = np.sum(w * (r - ks0[:, None] * decay) ** 2, axis=1)
        return chi2, np.full(len(growth), K), ks0 / K if K else np.full(len(growth), np.nan)
    if top_stress is not None:
        b = growth + top_stress * decay
        bb = np.sum(w * b * b, axis=1)
        with np.errstate(invalid="ignore", divide="ignore"):
            k = np.sum(w * b * s, axis=1) / bb
        chi2 = np.sum(w * (s - k[:, None] * b) ** 2, axis=1)
        return chi2, k, np.full(len(growth), top_stress)
    # two columns: normal equations [[gg, gd], [gd, dd]] (K, K sigma_0) = (gs, ds)
    gg = np.sum(w * growth * growth, axis=1)
    gd = np.sum(w * growth * decay, axis=1)
    dd = np.sum(w * decay * decay, axis=1)
    gs_ = np.sum(w * growth * s, axis=1)
    ds_ = np.sum(w * decay * s, axis=1)
    det = gg * dd - gd * gd
    with np.errstate(invalid="ignore", divide="ignore"):
        k = (dd * gs_ - gd * ds_) / det
        ks0 = (gg * ds_ - gd * gs_) / det
        s0 = ks0 / k
    chi2 = np.sum(w * (s - k[:, None] * growth - ks0[:, None] * decay) ** 2, axis=1)
    chi2 = np.where(np.isfinite(chi2) & (det > 0), chi2, np.inf)
    return chi2, k, s0


def _crossing(f, level, a, b):
    """The point between a and b where f crosses ``level`` (f(a) < level <= f(b)), by bisection in log space."""
    from scipy.optimize import brentq

    return float(np.exp(brentq(lambda t: f(np.exp(t)) - level, np.log(a), np.log(b), xtol=1e-6)))


def _empty_fit(n_points, message):
    out = {}
    for n in FIT_NAMES:
        out[n] = np.nan
        out[f"{n}_stderr"] = np.nan
    out.update(K_interval=(np.nan, np.nan), saturation_length_interval=(np.nan, np.nan),
               K_saturation_length_correlation=np.nan, saturation_length_determined=False,
               chi2=np.nan, dof=0, n_points=int(n_points), success=False, message=message, not_determined={})
    return out


def janssen_fit(depth, stress, stress_err, *, unit_weight: float, hydraulic_radius: float,
                top_stress: float | None = None) -> dict:
    """Fit the Janssen profile (1) to a wall's normal stress against depth.

    The fit profiles chi^2 over the saturation length lambda (the model is
    linear in K and K sigma_0 at fixed lambda: one weighted least squares per
    lambda on a grid from 0.003 to 10^4 depth spans, then refined), so no start
    value divides by anything.  lambda is *determined* when its profile
    interval (chi^2 within 1 of its minimum) is bounded on both sides; a pack
    far shorter than sigma_0 / gamma or lambda shows no curvature, lambda is then
    NaN (``not_determined`` says why) and K is fitted with lambda -> infinity
    (sigma_n = K (sigma_0 + gamma h): no wall support within the errors).  Where
    lambda is determined the errors are the covariance's (Wald), and a
    covariance that is singular or ill-conditioned (scipy gives zero variance
    to directions the data cannot fix) leaves its parameters NaN, never 0.

    Parameters
    ----------
    depth : array_like
        h, depth below the top of the pack (m).
    stress : array_like
        The wall's normal stress at each depth (Pa; N/m in 2D), as many as ``depth``.
    stress_err : array_like
        Its standard errors (> 0), as many.
    unit_weight : float
        gamma = rho_b g (N/m^3; N/m^2 in 2D).
    hydraulic_radius : float
        R_h = A/P (m).
    top_stress : float, optional
        sigma_0 given (0 for a pack under gravity alone), else fitted.

    Returns
    -------
    dict
        ``K``, ``saturation_length`` (m), ``top_stress`` and their
        ``*_stderr``; ``K_interval`` and ``saturation_length_interval`` (the
        profile-likelihood 68 % intervals, chi^2 + 1); ``K_saturation_length_correlation``
        (from the covariance: K and lambda trade off, typically -0.8 to -0.9);
        ``wall_coupling`` = R_h / lambda and ``wall_stress_ratio`` = R_h / (K lambda)
        (the ratio of the wall's shear to normal stress that the fit implies: a
        friction coefficient only where every wall contact slides) with errors;
        ``chi2``, ``dof``, ``n_points``, ``success``, ``message`` and
        ``not_determined`` (name -> reason).  Fewer points than free parameters + 1
        give NaN values and ``success = False``.
    """
    from scipy.optimize import minimize_scalar

    for name, value in (("unit_weight", unit_weight), ("hydraulic_radius", hydraulic_radius)):
        if isinstance(value, bool) or not isinstance(value, (int, float, np.integer, np.floating)):
            raise InputError(f"janssen_fit: {name} must be a number, got {value!r}", parameter=name)
    if not (np.isfinite(unit_weight) and unit_weight >= 0 and np.isfinite(hydraulic_radius) and hydraulic_radius > 0):
        raise InputError("janssen_fit needs unit_weight >= 0 and hydraulic_radius > 0", parameter="unit_weight")
    if top_stress is not None:
        if isinstance(top_stress, bool) or not isinstance(top_stress, (int, float, np.integer, np.floating)) \
                or not np.isfinite(top_stress):
            raise InputError(f"janssen_fit: top_stress must be a finite number or None, got {top_stress!r}",
                             parameter="top_stress")
        top_stress = float(top_stress)
    h = np.asarray(depth, dtype=float)
    s = np.asarray(stress, dtype=float)
    e = np.asarray(stress_err, dtype=float)
    ok = np.isfinite(h) & np.isfinite(s) & np.isfinite(e) & (e > 0)
    h, s, e = h[ok], s[ok], e[ok]
    names = ["K", "saturation_length"] + ([] if top_stress is not None else ["top_stress"])
    if h.size < len(names) + 1:
        return _empty_fit(h.size, f"{h.size} usable point(s) for {len(names)} parameters")
    span = float(np.ptp(h))
    if not span > 0:
        return _empty_fit(h.size, "every point at one depth: no profile to fit")
    w = 1.0 / e**2
    out = _empty_fit(h.size, "")
    grid = span * _LAMBDA_GRID
    chi2_grid, _, _ = _profile(h, s, w, grid, unit_weight, top_stress)
    chi2_inf, k_inf, s0_inf = (v[0] for v in _profile(h, s, w, [np.inf], unit_weight, top_stress))
    best = int(np.argmin(chi2_grid))

    def chi2_of(lam):
        values = _profile(h, s, w, np.atleast_1d(lam), unit_weight, top_stress)[0]
        return values if np.ndim(lam) else float(values[0])

    lo, hi = grid[max(best - 1, 0)], grid[min(best + 1, grid.size - 1)]
    refined = minimize_scalar(lambda t: chi2_of(np.exp(t)), bounds=(np.log(lo), np.log(hi)), method="bounded",
                              options={"xatol": 1e-8})
    lam_best = float(np.exp(refined.x))
    chi2_min = min(float(refined.fun), float(chi2_grid.min()))
    level = chi2_min + 1.0
    upper_bounded = chi2_inf > level and chi2_grid[-1] > level
    lower_bounded = bool(np.any(chi2_grid[:best + 1] > level))
    reasons = {}
    if not (upper_bounded and lower_bounded):
        rise = max(min(chi2_inf, chi2_grid[-1]) - chi2_min, 0.0)
        side = (f"the data cannot exclude lambda -> infinity: chi^2 there exceeds its minimum by {rise:.2g} < 1"
                if not upper_bounded else "the data do not bound lambda from below")
        reasons["saturation_length"] = f"not determined: {side} (depth span {span:.3g} m)"
        reasons["wall_coupling"] = reasons["wall_stress_ratio"] = "not determined: needs the saturation length"
        out["not_determined"] = reasons
        if top_stress is None and unit_weight == 0:
            reasons["K"] = reasons["top_stress"] = "not determined: without weight only K sigma_0 is measured"
            out["message"] = "; ".join(f"{n} {r}" for n, r in reasons.items())
            return out
        # lambda -> infinity: sigma_n = K (sigma_0 + gamma h), linear in K (and K sigma_0)
        growth, decay = _saturated_basis(h, [np.inf], unit_weight)
        design = np.stack([growth[0] + (top_stress if top_stress is not None else 0.0) * decay[0]]
                          + ([] if top_stress is not None else [decay[0]]), axis=1)
        cov = np.linalg.pinv((design * w[:, None]).T @ design)
        out["K"], out["K_stderr"] = float(k_inf), float(np.sqrt(cov[0, 0]))
        if top_stress is None:  # (K, K sigma_0) -> sigma_0 = (K sigma_0) / K
            ks0 = k_inf * s0_inf
            grad = np.array([-ks0 / k_inf**2, 1.0 / k_inf])
            out["top_stress"], out["top_stress_stderr"] = float(s0_inf), float(np.sqrt(grad @ cov @ grad))
        else:
            out["top_stress"], out["top_stress_stderr"] = top_stress, 0.0
        out["K_interval"] = (out["K"] - out["K_stderr"], out["K"] + out["K_stderr"])
        if lower_bounded:  # lambda is at least ...: the lower end of its interval is measured
            out["saturation_length_interval"] = (_interval(chi2_of, level, lam_best, grid)[0], np.inf)
        resid = (s - design @ np.linalg.lstsq(design * np.sqrt(w)[:, None], s * np.sqrt(w), rcond=None)[0]) \
            * np.sqrt(w)
        out["chi2"] = float(resid @ resid)
        out["dof"] = int(h.size - design.shape[1])
        out["success"] = True
        out["message"] = ("fitted K" + ("" if top_stress is not None else ", top_stress")
                          + " with lambda -> infinity; saturation_length " + reasons["saturation_length"])
        return out
    out["saturation_length_determined"] = True
    _, k_best, s0_best = (v[0] for v in _profile(h, s, w, [lam_best], unit_weight, top_stress))

    def model(x, K, lam, s0=top_stress):
        return janssen_stress(x, K, lam, s0, unit_weight)

    popt = np.array([k_best, lam_best] + ([] if top_stress is not None else [s0_best]), dtype=float)
    pcov = _covariance(h, w, popt, unit_weight, top_stress)
    variances = np.diag(pcov)
    singular = not (np.all(np.isfinite(pcov)) and np.all(variances > 0))
    if not singular:
        scale = np.sqrt(variances)
        corr = pcov / np.outer(scale, scale)
        singular = bool(np.linalg.eigvalsh(corr).min() < _CONDITION)
    perr = np.sqrt(variances) if not singular else np.full(len(popt), np.nan)
    for n, v, err in zip(names, popt, perr):
        out[n], out[f"{n}_stderr"] = float(v), float(err)
        if singular:
            reasons[n] = "standard error not determined: the covariance is singular or ill-conditioned"
    if top_stress is not None:
        out["top_stress"], out["top_stress_stderr"] = top_stress, 0.0
    K, lam = float(popt[0]), float(popt[1])
    if not singular:
        out["K_saturation_length_correlation"] = float(pcov[0, 1] / (perr[0] * perr[1]))
    # profile intervals: lambda from chi2(lambda); K from chi2 minimised over lambda at fixed K
    out["saturation_length_interval"] = _interval(chi2_of, level, lam, grid)
    out["K_interval"] = _k_interval(h, s, w, grid, unit_weight, top_stress, K, level,
                                    perr[0] if not singular else 0.1 * K + 1e-12)
    out["wall_coupling"] = hydraulic_radius / lam
    out["wall_stress_ratio"] = out["wall_coupling"] / K if K > 0 else np.nan
    if not singular:
        out["wall_coupling_stderr"] = hydraulic_radius * perr[1] / lam**2
        grad = np.array([-out["wall_stress_ratio"] / K, -out["wall_stress_ratio"] / lam]) if K > 0 else None
        out["wall_stress_ratio_stderr"] = (float(np.sqrt(max(grad @ pcov[:2, :2] @ grad, 0.0))) if grad is not None
                                           else np.nan)
    else:
        reasons["wall_coupling"] = reasons["wall_stress_ratio"] = reasons["saturation_length"]
    resid = (s - model(h, *popt)) / e
    out["chi2"] = float(resid @ resid)
    out["dof"] = int(h.size - len(popt))
    out["success"] = True
    out["not_determined"] = reasons
    out["message"] += "fitted " + ", ".join(names) + ("" if not reasons else "; " + "; ".join(
        f"{n}: {r}" for n, r in reasons.items()))
    return out


def _covariance(h, w, params, unit_weight, top_stress):
    """(J^T W J)^-1 of (1) at ``params`` (K, lambda[, sigma_0]) with the analytic Jacobian; NaN where singular."""
    K, lam = params[0], params[1]
    s0 = top_stress if top_stress is not None else params[2]
    e = np.exp(-h / lam)
    gl = unit_weight * lam
    columns = [gl + (s0 - gl) * e,
               K * (unit_weight * (1.0 - e) + (s0 - gl) * e * h / lam**2)]
    if top_stress is None:
        columns.append(K * e)
    jac = np.stack(columns, axis=1)
    fisher = (jac * w[:, None]).T @ jac
    try:
        cov = np.linalg.inv(fisher)
    except np.linalg.LinAlgError:
        return np.full(fisher.shape, np.nan)
    return cov if np.all(np.isfinite(cov)) else np.full(fisher.shape, np.nan)


def _interval(chi2_of, level, best, grid):
    """(lo, hi) where chi2_of crosses ``level`` on either side of ``best`` (inf / 0 where it does not)."""
    values = chi2_of(grid)
    below, above = grid < best, grid > best
    lo_pts = grid[below & (values > level)]
    hi_pts = grid[above & (values > level)]
    lo = _crossing(lambda x: chi2_of(x), level, best, lo_pts[-1]) if lo_pts.size else 0.0
    hi = _crossing(lambda x: chi2_of(x), level, best, hi_pts[0]) if hi_pts.size else np.inf
    return (lo, hi)


def _k_interval(h, s, w, grid, unit_weight, top_stress, K, level, step):
    """The profile interval of K: chi^2 minimised over lambda (and sigma_0) at fixed K, crossing ``level``."""
    from scipy.optimize import brentq

    from scipy.optimize import minimize_scalar

    def chi2_k(k):
        values = _profile(h, s, w, grid, unit_weight, top_stress, K=k)[0]
        b = int(np.argmin(values))
        lo, hi = grid[max(b - 1, 0)], grid[min(b + 1, grid.size - 1)]
        refined = minimize_scalar(lambda t: float(_profile(h, s, w, [np.exp(t)], unit_weight, top_stress, K=k)[0][0]),
                                  bounds=(np.log(lo), np.log(hi)), method="bounded", options={"xatol": 1e-9})
        return min(float(refined.fun), float(values[b]))

    if not chi2_k(K) < level:
        return (np.nan, np.nan)

    def side(sign):
        width = step
        for _ in range(60):
            x = K + sign * width
            if sign < 0 and x <= 0:
                tiny = 1e-12 * K
                return 0.0 if chi2_k(tiny) <= level else float(brentq(lambda k: chi2_k(k) - level, tiny, K,
                                                                       xtol=1e-9 * K))
            if chi2_k(x) > level:
                a, b = (x, K) if sign < 0 else (K, x)
                return float(brentq(lambda k: chi2_k(k) - level, a, b, xtol=1e-6 * step))
            width *= 2.0
        return -np.inf if sign < 0 else np.inf

    return (side(-1), side(+1))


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

    Side walls (left, right, front, back, other) are binned by depth below the
    top of the pack (coordinate ``position`` = depth, the same bins for every
    side wall), the bottom and top along the first horizontal axis.

    Parameters
    ----------
    ds : xarray.Dataset
        The canonical contact dataset (every snapshot is used).
    wall : {"left", "right", "front", "back", "bottom", "top", "other"}
        The wall (default ``"left"``).
    bin_width : float
        The bins' width, default 2, in ``units``.
    units : {"diameter", "m"}
        Of ``bin_width``: mean diameters (default) or m.
    wall_length : float, optional
        The wall's length out of the plane in 3D (m; default the particles'
        extent along the horizontal axis the wall runs along: y for left/right,
        the first horizontal axis for front/back); 1 m in 2D.

    Returns
    -------
    xarray.Dataset
        (snapshot, position): ``contacts``, ``normal_stress``, ``normal_stress_stderr``,
        ``tangential_stress`` (vertical component of the wall's force for side
        walls, along the wall for bottom/top), ``tangential_stress_stderr``
        (stresses in Pa; N/m in 2D).  A wall with no contacts gives zero contacts
        and NaN stresses.
    """
    if wall not in WALL_IDS:
        raise InputError(f"wall must be one of {', '.join(WALL_IDS)}, got {wall!r}", parameter="wall")
    wid = WALL_IDS[wall]
    axes = spatial_axes(ds)
    d = len(axes)
    up = up_axis(axes)
    horizontal = [a for a in range(d) if a != up]
    dh = kernel_width(ds, bin_width, units)
    lo, hi = _wall_geometry(ds, axes)
    side = wall in SIDE_WALLS or wall == "other"
    along = up if side else horizontal[0]
    if d == 2:
        length = 1.0
    elif wall_length is not None:
        length = check.number(wall_length, "wall_length", minimum=0.0, strict_min=True)
    else:  # left/right walls face x: their length runs along the other horizontal axis (y); front/back face y
        runs = horizontal[0] if wall in ("front", "back") else horizontal[-1]
        length = float(hi[runs] - lo[runs])
    if not length > 0:
        raise InputError("the wall's length out of the plane is unknown: pass wall_length=", parameter="wall_length")
    extent = hi[along] - lo[along]
    n_bins = check.cells(extent, dh, "bin_width", f"the {wall} wall profile")
    edges = np.arange(n_bins + 1) * dh
    ids = particle_ids(ds)
    n_s = n_snapshots(ds)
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


def _side_perimeter(ds, axes, horizontal, widths):
    """3D: the length of the side walls that bound the pack, from the walls its contacts touch.

    Walls -3/-4 (left/right) face the first horizontal axis, each as long as the
    pack's width along the second; -6/-7 (front/back) face the second, each as
    long as the width along the first; "other" walls (-5) count on the faces their
    contacts' branch vectors point to (a periodic axis has none).  Returns
    (perimeter in m, a description).
    """
    ends = np.concatenate([np.asarray(ds["particle_i"].values), np.asarray(ds["particle_j"].values)])
    faces = []
    for wid, name, width in ((-3, "left", widths[1]), (-4, "right", widths[1]),
                             (-6, "front", widths[0]), (-7, "back", widths[0])):
        if np.any(ends == wid):
            faces.append((name, width))
    other = (np.asarray(ds["particle_i"].values) == -5) | (np.asarray(ds["particle_j"].values) == -5)
    if other.any() and all(f"branch_{axes[a]}" in ds.variables for a in horizontal):
        sign = np.where(np.asarray(ds["particle_i"].values)[other] == -5, -1.0, 1.0)
        bx = np.asarray(ds[f"branch_{axes[horizontal[0]]}"].values)[other] * sign
        by = np.asarray(ds[f"branch_{axes[horizontal[1]]}"].values)[other] * sign
        along_second = np.abs(by) > np.abs(bx)
        for mask, name in ((along_second & (by < 0), f"{axes[horizontal[1]]}-low"),
                           (along_second & (by > 0), f"{axes[horizontal[1]]}-high")):
            if mask.any():
                faces.append((name, widths[0]))
    perimeter = float(sum(length for _, length in faces))
    return perimeter, ", ".join(name for name, _ in faces) or "none"


def janssen(ds: xr.Dataset, *, bin_width: float = 2.0, units: str = "diameter", g: float = G,
            top_stress: str | float | None = "load", hydraulic_radius: float | None = None,
            volume=None) -> xr.Dataset:
    """The Janssen fit (1) of the side walls and the bottom's consistency check, per snapshot.

    The side walls' normal stress profiles (:func:`wall_profile`: left and
    right, and front and back where the data has them) are pooled (per bin the
    walls' force over their area, errors in quadrature) and fitted
    (:func:`janssen_fit`) with ``gamma`` = the particles' weight over the volume
    they fill, sigma_0 over the pack's cross-section (the same bounds) and the
    hydraulic radius A/P.

    Parameters
    ----------
    ds : xarray.Dataset
        The canonical contact dataset (every snapshot is used).
    bin_width : float
        The depth bins' width, default 2, in ``units`` (:func:`wall_profile`).
    units : {"diameter", "m"}
        Of ``bin_width``: mean diameters (default) or m.
    g : float
        The gravitational acceleration (m/s^2; default 9.81).
    top_stress : "load", "fit" or float
        ``"load"`` (default: sigma_0 = the top wall's push, or the applied load,
        over the cross-section; 0 under gravity alone), ``"fit"`` (sigma_0 free)
        or a number (Pa; N/m in 2D).
    hydraulic_radius : float, optional
        R_h (m); default 2D: W/2 with W the pack's width; 3D: the horizontal
        area over the length of the side walls the data has, attribute
        ``side_walls``: two facing walls give A/(2 L), four the box's A/(2(Lx + Ly)).
    volume : optional
        The volume gamma divides by, as in :func:`~granstat.network.stress`: default
        the pack's, the walls' box where walls bound it (gamma in N/m^3, N/m^2 in 2D).

    Returns
    -------
    xarray.Dataset
        Along ``snapshot``: ``janssen_K``, ``saturation_length``
        (m), ``top_stress``, ``wall_coupling`` (R_h / lambda) and
        ``wall_stress_ratio`` (R_h / (K lambda)), each with ``*_stderr``;
        ``janssen_K_interval`` and ``saturation_length_interval`` (snapshot,
        bound: profile intervals), ``janssen_K_saturation_length_correlation``,
        ``janssen_not_determined`` (what the fit could not determine and why:
        lambda where the pack is too short to show saturation, then K is fitted
        with sigma_0 given and lambda -> infinity), ``janssen_chi2``,
        ``janssen_dof``; ``side_wall_load`` (N: the side walls' upward friction),
        ``measured_wall_stress_ratio`` (that over their normal load),
        ``side_wall_share`` (of weight + piston),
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
    lo, hi, _ = pack_bounds(ds, 0, axes)
    horizontal = [a for a in range(d) if a != up]
    widths = [hi[a] - lo[a] for a in horizontal]
    crosses = cross_sections(ds, axes)  # the pack's, per snapshot: as the stress and the depth profile
    vol, volume_method, volume_detail = volume_choice(ds, volume, axes)
    cross = float(crosses[0])
    if d == 2:
        perimeter, bounding = 2.0, "2D: both side walls"
    else:
        perimeter, bounding = _side_perimeter(ds, axes, horizontal, widths)
    if hydraulic_radius is None:  # no side walls: nothing to fit (every snapshot has 0 side-wall contacts)
        hydraulic_radius = cross / perimeter if perimeter > 0 else np.nan
    else:
        bounding = "given"
    ends = np.concatenate([np.asarray(ds["particle_i"].values), np.asarray(ds["particle_j"].values)])
    present = [w for w in SIDE_WALLS if np.any(ends == WALL_IDS[w])] or list(SIDE_WALLS[:2])
    profiles = [wall_profile(ds, w, bin_width=bin_width, units=units) for w in present]
    # the walls' bins pooled as force over area: each wall's stress weighted by its area (dh L)
    areas = np.array([p.attrs["bin_width"] * p.attrs["wall_length"] for p in profiles])
    walls_ds = walls(ds)
    n_s = n_snapshots(ds)
    names = FIT_NAMES
    fit = {n: np.full(n_s, np.nan) for n in names}
    reasons = [""] * n_s
    corr = np.full(n_s, np.nan)
    intervals = {n: np.full((n_s, 2), np.nan) for n in ("K", "saturation_length")}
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
    side_normal = walls_ds["normal_load"].sel(wall=list(SIDE_WALLS)).sum("wall").values
    piston = 0.0 - walls_ds[f_name].sel(wall="top").values if have_forces else np.full(n_s, np.nan)  # no -0.0
    applied = np.asarray(ds["applied_load"].values, dtype=float) if "applied_load" in ds.variables else None
    for k in range(n_s):
        m = _weights(ds, k)
        if m is not None:
            weight[k] = float(np.nansum(m)) * g
            gamma[k] = weight[k] / vol[k]
        if have_forces and walls_ds["contacts"].sel(wall="top").values[k] == 0 and applied is not None:
            piston[k] = applied[k] if np.isfinite(applied[k]) else piston[k]
        n = sum(p.contacts.values[k] for p in profiles)
        side_contacts[k] = int(n.sum())
        if not side_contacts[k] or not np.isfinite(gamma[k]):
            continue
        sn = sum(a * np.nan_to_num(p.normal_stress.values[k]) for a, p in zip(areas, profiles)) / areas.sum()
        se = np.sqrt(sum((a * np.nan_to_num(p.normal_stress_stderr.values[k])) ** 2
                         for a, p in zip(areas, profiles))) / areas.sum()
        used = n > 0
        if top_stress == "fit":
            s0 = None
        elif top_stress == "load":
            s0 = piston[k] / crosses[k] if np.isfinite(piston[k]) else None
        else:
            s0 = float(top_stress)
        r = janssen_fit(profiles[0].position.values[used], sn[used], se[used], unit_weight=gamma[k],
                        hydraulic_radius=hydraulic_radius, top_stress=s0)
        for n_ in names:
            fit[n_][k], err[n_][k] = r[n_], r[f"{n_}_stderr"]
        chi2[k], dof[k] = r["chi2"], r["dof"]
        corr[k] = r["K_saturation_length_correlation"]
        for n_ in intervals:
            intervals[n_][k] = r[f"{n_}_interval"]
        reasons[k] = "; ".join(f"{n_}: {why}" for n_, why in r["not_determined"].items()) or (
            "" if r["success"] else r["message"])
    total = weight + piston
    stress_u = "N/m" if d == 2 else "Pa"
    long = {"saturation_length": ("m", "Janssen saturation length lambda = R_h / (K m)"),
            "wall_coupling": ("1", "Janssen wall coupling R_h / lambda (= K m)"),
            "K": ("1", "Janssen ratio K = sigma_h / sigma_v"),
            "wall_stress_ratio": ("1", "wall shear over normal stress implied by the Janssen fit, R_h / (K lambda)"),
            "top_stress": (stress_u, "Janssen top stress sigma_0")}
    data = {}
    for n_ in names:
        key = {"K": "janssen_K"}.get(n_, n_)
        u, text = long[n_]
        data[key] = ("snapshot", fit[n_], {"units": u, "long_name": text})
        data[f"{key}_stderr"] = ("snapshot", err[n_], {"units": u, "long_name": f"standard error of {key}"})
    for n_, (u, text) in (("K", ("1", "profile interval of janssen_K (chi^2 + 1)")),
                          ("saturation_length", ("m", "profile interval of the saturation length (chi^2 + 1)"))):
        key = {"K": "janssen_K"}.get(n_, n_)
        data[f"{key}_interval"] = (("snapshot", "bound"), intervals[n_], {"units": u, "long_name": text})
    data["janssen_K_saturation_length_correlation"] = ("snapshot", corr, {
        "units": "1", "long_name": "correlation of K and lambda in the Janssen fit"})
    data["janssen_not_determined"] = ("snapshot", np.array(reasons, dtype=object), {
        "units": "1", "long_name": "what the Janssen fit could not determine, and why (empty: everything)"})
    with np.errstate(invalid="ignore", divide="ignore"):
        measured = side / side_normal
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
        "measured_wall_stress_ratio": ("snapshot", measured, {
            "units": "1", "long_name": "side walls' upward friction over their normal load (measured)"}),
    })
    return xr.Dataset(data, coords={"bound": ["lower", "upper"]},
                      attrs={"hydraulic_radius": float(hydraulic_radius), "cross_section": float(cross),
                             **volume_attrs(vol, volume_method, volume_detail, d),
                             "side_walls": bounding,
                                   "bin_width": profiles[0].attrs["bin_width"], "g": float(g),
                                   "top_stress": str(top_stress), "spatial_axes": " ".join(axes)})


def wall_force_distribution(ds: xr.Dataset, wall: str = "bottom", *, bins: int = 20) -> xr.Dataset:
    """P(f) of one wall's contacts, f = F_n / <F_n> of that wall (the carbon-paper measurement for the bottom).

    Parameters
    ----------
    ds : xarray.Dataset
        The canonical contact dataset (every snapshot is used).
    wall : str
        The wall (default ``"bottom"``; the names of :func:`wall_profile`).
    bins : int
        The number of equal bins over [0, max f] of all snapshots (default 20).

    Returns
    -------
    xarray.Dataset
        (snapshot, bin): ``pdf`` (probability density of f,
        ``numpy.histogram(density=True)``), ``contacts`` and ``mean_force``
        (snapshot, N); a wall with no contacts gives counts of 0 and NaN densities.
    """
    if wall not in WALL_IDS:
        raise InputError(f"wall must be one of {', '.join(WALL_IDS)}, got {wall!r}", parameter="wall")
    bins = check.whole(bins, "bins", minimum=1, maximum=check.MAX_BINS)
    axes = spatial_axes(ds)
    ids = particle_ids(ds)
    n_s = n_snapshots(ds)
    forces = []
    for k in range(n_s):
        c = snapshot_contacts(ds, k, what="the wall force distribution", ids=ids, axes=axes)
        forces.append(c.fn[c.wall == WALL_IDS[wall]])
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
