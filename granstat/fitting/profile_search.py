"""Global search of the likelihood of a costly density with a ``scale``: the scale profiled out.

For each trial shape the standardized log-density is splined once
(:func:`granstat.fitting.surrogate.log_density_spline`) and the best ln(scale)
follows from a one-dimensional search that evaluates only the spline.
"""

from __future__ import annotations

import math

import numpy as np

from granstat.fitting.optimize import Minimum
from granstat.fitting.surrogate import log_density_spline
from granstat.models import ForceModel

__all__ = ["profile_search"]


def profile_search(model: ForceModel, f: np.ndarray, free: list[str], fixed: dict, starts: list[dict]) -> Minimum:
    """Global search for costly densities with a ``scale``: the scale is profiled out.

    For each trial shape (the free parameters other than ``scale``) the
    standardized log-density is splined once on a grid in ln x, and the
    best ln(scale) follows from a bounded one-dimensional search that only
    evaluates the spline.  One shape parameter: a scan over its bounds (12
    values) then a bounded Brent search around the best; several: Nelder-Mead
    on the profile from every start.
    """
    from scipy.optimize import minimize_scalar

    shapes = [p for p in free if p != "scale"]
    log_f = np.log(f)
    n = f.size
    # the search needs the optimum's neighbourhood, not its last digit: a coarser spline
    search_points = max(200, int(model.spline_points) // 2)
    low_s, high_s = model.bounds.get("scale", (1e-300, np.inf))
    centre = float(np.median([math.log(s["scale"]) for s in starts]))
    u_lo = max(centre - 4.0, math.log(low_s))
    u_hi = min(centre + 4.0, math.log(high_s)) if np.isfinite(high_s) else centre + 4.0
    t_lo, t_hi = float(log_f.min()) - u_hi, float(log_f.max()) - u_lo

    def profile(shape_vector):
        shape = dict(fixed, **dict(zip(shapes, (float(v) for v in shape_vector))))
        check = dict(shape, scale=1.0)
        if not model.in_bounds(check):
            return np.inf, centre
        spline = log_density_spline(model, {p: v for p, v in shape.items() if p != "scale"}, t_lo, t_hi,
                                     points=search_points)
        if spline is None:
            return np.inf, centre

        def g(u):
            return -float(np.sum(spline(log_f - u))) + n * u

        res = minimize_scalar(g, bounds=(u_lo, u_hi), method="bounded", options={"xatol": 1e-6})
        return (float(res.fun) if np.isfinite(res.fun) else np.inf), float(res.x)

    def as_minimum(shape_vector, value, u, message):
        values = dict(fixed, **dict(zip(shapes, (float(v) for v in shape_vector))), scale=math.exp(u))
        return Minimum(values, value, bool(np.isfinite(value)), message, len(starts), 1)

    if len(shapes) == 1:
        p = shapes[0]
        low, high = model.bounds[p]
        grid = np.linspace(low, high, 14)[1:-1]
        scanned = [profile([v])[0] for v in grid]
        if not np.any(np.isfinite(scanned)):
            return Minimum({**fixed, **{q: math.nan for q in free}}, math.inf, False,
                           "the likelihood is zero (or not finite) across the parameter range", len(grid), 0)
        i = int(np.nanargmin(scanned))
        a = grid[i - 1] if i > 0 else low + 1e-6 * (high - low)
        b = grid[i + 1] if i < grid.size - 1 else high - 1e-6 * (high - low)
        res = minimize_scalar(lambda v: profile([v])[0], bounds=(a, b), method="bounded", options={"xatol": 1e-7})
        value, u = profile([res.x])
        local = sum(1 for j in range(1, len(scanned) - 1)
                    if scanned[j] < scanned[j - 1] and scanned[j] < scanned[j + 1] and j != i)
        out = as_minimum([res.x], value, u, "converged (profile search)")
        out.distinct_optima = local
        out.n_starts = len(grid)
        return out
    from scipy.optimize import minimize

    best = None
    for start in starts:
        x0 = np.array([start[p] for p in shapes])
        res = minimize(lambda v: min(profile(v)[0], 1e300), x0, method="Nelder-Mead",
                       bounds=[model.bounds[p] for p in shapes], options={"xatol": 1e-4, "fatol": 1e-4,
                                                                         "maxiter": 300})
        value, u = profile(res.x)
        if best is None or value < best[0]:
            best = (value, res.x, u)
    if best is None or not np.isfinite(best[0]):
        return Minimum({**fixed, **{q: math.nan for q in free}}, math.inf, False,
                       "the likelihood is zero (or not finite) at every start", len(starts), 0)
    return as_minimum(best[1], best[0], best[2], "converged (profile search)")

