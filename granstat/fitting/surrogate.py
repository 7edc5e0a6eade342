r"""A fast stand-in of -ln L for costly densities with a ``scale``: a spline of the log-density.

For a density P(f) = k(f/s)/s the log-likelihood of n forces is

.. math:: \ln L = \sum_i \ln k(e^{\ln f_i - \ln s}) - n \ln s,

so one cubic spline of ln k(e^t) on a uniform grid in t = ln x (``model.spline_points``
points, :class:`UniformSpline`) gives ln L at any scale without evaluating the
density again.  It is used to search and refine; the reported ln L is the exact
one wherever that is affordable, and :func:`checked_loglik` otherwise checks the
spline against the exact density before trusting it.
"""

from __future__ import annotations

import math

import numpy as np

from granstat.models import ForceModel

__all__ = ["UniformSpline", "log_density_spline", "spline_negloglik", "checked_loglik"]

#: Values below max - _SPLINE_FLOOR are clipped (no ringing from astronomically small tails).
_SPLINE_FLOOR = 200.0


class UniformSpline:
    """A natural cubic spline on a uniform grid, evaluated with O(1) indexing (fast for 1e5 points)."""

    def __init__(self, t0: float, step: float, coefficients: np.ndarray):
        self.t0, self.step = t0, step
        self.c = np.ascontiguousarray(coefficients)
        #: number of intervals; position ``last`` is the last knot t_hi
        self.last = coefficients.shape[1]

    def __call__(self, t: np.ndarray) -> np.ndarray:
        position = (t - self.t0) * (1.0 / self.step)
        if position.min() < 0 or position.max() > self.last:  # outside the grid: clamp (extrapolate)
            position = np.clip(position, 0.0, float(self.last))
        # the last knot (position == last) is the right end of the last interval, d = step there:
        # indexing a repeated interval at d = 0 returned the value of the knot before
        index = np.minimum(position.astype(np.int64), self.last - 1)
        d = (position - index) * self.step
        c0, c1, c2, c3 = self.c
        return ((c0[index] * d + c1[index]) * d + c2[index]) * d + c3[index]


def log_density_spline(model: ForceModel, shape: dict, t_lo: float, t_hi: float, points: int | None = None):
    """Cubic spline of ln k(e^t) = ln P(e^t; shape, scale = 1) on [t_lo, t_hi] (None if not finite)."""
    from scipy.interpolate import CubicSpline

    points = int(points or model.spline_points)
    grid = np.linspace(t_lo, t_hi, points)
    log_density = type(model).log_density or (lambda x, **v: np.log(type(model).density(x, **v)))
    with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
        logk = np.asarray(log_density(np.exp(grid), **dict(shape, scale=1.0)), dtype=float)
    if np.any(np.isnan(logk)) or not np.any(np.isfinite(logk)):
        return None
    top = float(np.max(logk[np.isfinite(logk)]))
    logk = np.maximum(np.where(np.isfinite(logk), logk, -np.inf), top - _SPLINE_FLOOR)
    spline = CubicSpline(grid, logk)
    return UniformSpline(float(grid[0]), float(grid[1] - grid[0]), spline.c)


def spline_negloglik(model: ForceModel, f: np.ndarray):
    """A fast ``values -> -ln L`` for costly densities with a ``scale``: a cubic spline of the
    standardized log-density in ln x on a grid covering the data, evaluated at the data.

    An approximation used to search and refine; the report's ln L is always
    the exact one, and a fit whose surrogate and exact ln L disagree is
    refined again on the exact likelihood.
    """
    log_f = np.log(f)
    t_min, t_max = float(log_f.min()), float(log_f.max())
    n = f.size

    def nll(values):
        if not model.constraint_ok(values):
            return np.inf
        log_scale = math.log(values["scale"])
        spline = log_density_spline(model, {p: v for p, v in values.items() if p != "scale"},
                                     t_min - log_scale, t_max - log_scale)
        if spline is None:
            return np.inf
        value = -(float(np.sum(spline(log_f - log_scale))) - n * log_scale)
        return value if np.isfinite(value) else np.inf

    return nll


#: Above this estimated cost (s) of one exact evaluation on the full sample, ln L is
#: taken from the spline surrogate after checking it against the exact density.
_EXACT_BUDGET_SECONDS = 1.0
_CHECK_POINTS = 1000
#: Largest accepted estimated error of the surrogate's ln L.
_SURROGATE_TOLERANCE = 0.05


def checked_loglik(model: ForceModel, f: np.ndarray, values: dict, surrogate, full_nll) -> tuple[float | None, str]:
    """(-ln L, note) at ``values``: exact where affordable, else the surrogate checked against the exact
    density at a random subset (estimated total error n * mean |error| <= 0.05); None if it fails the check."""
    import time

    n = f.size
    rng = np.random.default_rng(12345)
    check = f[rng.choice(n, min(n, _CHECK_POINTS), replace=False)] if n > _CHECK_POINTS else f
    start = time.perf_counter()
    with np.errstate(divide="ignore", invalid="ignore"):
        exact_part = np.asarray(model.logpdf(check, values), dtype=float)
    cost = (time.perf_counter() - start) * n / check.size
    if cost <= _EXACT_BUDGET_SECONDS or n <= _CHECK_POINTS:
        exact = full_nll(values)
        if not np.isfinite(exact) or abs(exact - surrogate(values)) > _SURROGATE_TOLERANCE:
            return None, ""
        return exact, ""
    shape = {p: v for p, v in values.items() if p != "scale"}
    log_f = np.log(f)
    log_scale = math.log(values["scale"])
    if not np.all(np.isfinite(exact_part)):
        return None, "the exact density is not finite at some forces"
    base_points = int(model.spline_points)
    for points in (base_points, 4 * base_points):  # a denser spline before giving up
        spline = log_density_spline(model, shape, float(log_f.min()) - log_scale, float(log_f.max()) - log_scale,
                                     points=points)
        if spline is None:
            return None, "the log-density spline is not finite"
        approx_part = spline(np.log(check) - log_scale) - log_scale
        error = float(n * np.mean(np.abs(approx_part - exact_part)))
        if np.isfinite(error) and error <= _SURROGATE_TOLERANCE:
            value = -(float(np.sum(spline(log_f - log_scale))) - n * log_scale)
            return value, (f"ln L from a {points}-point log-density spline (checked against the exact density "
                           f"at {check.size} forces: estimated error {error:.1e})")
    if not np.isfinite(error) or error > _SURROGATE_TOLERANCE:
        return None, (f"the log-density spline differs from the exact density by an estimated {error:.2g} "
                      f"in ln L (> {_SURROGATE_TOLERANCE}) and an exact evaluation of all {n} forces would "
                      f"take ~{cost:.0f} s")
    return None, "unreachable"  # pragma: no cover

