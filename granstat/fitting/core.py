r"""Fitting one model to one sample (or one binned P(f)): maximum likelihood and binned Poisson.

Likelihoods and information criteria (computed here, from the likelihood,
never from lmfit's scalar-objective statistics):

* Unbinned maximum likelihood (``method="mle"``, the default), on the
  normalized forces f_1..f_n: :math:`\ln L = \sum_i \ln P(f_i; \theta)`.
* Binned Poisson likelihood (``method="binned"``) on the counts O_j of
  bins [e_j, e_{j+1}) with expectations :math:`E_j = N\,p_j(\theta)`,
  :math:`p_j` the model's probability of the bin and N the total count
  (times a free amplitude A with ``free_amplitude=True``):
  :math:`\ln L = \sum_j [O_j \ln E_j - E_j - \ln O_j!]`.
  This is the likelihood of the counts, not a least-squares fit with
  sqrt(N) weights.
* :math:`\mathrm{AIC} = 2k - 2\ln L`, :math:`\mathrm{BIC} = k\ln n - 2\ln L`,
  with k the number of free parameters and n the number of forces (MLE) or
  of counts (binned: n = sum of the counts).  Lower is better for both.

Standard errors are the square roots of the diagonal of the inverse
Hessian of -ln L at the optimum; ``ci_low``/``ci_high`` are Wald intervals
(estimate -/+ z stderr), profile-likelihood intervals
(``intervals="profile"``: where -ln L rises by chi2_1(confidence)/2 with
the other parameters re-optimized) or parametric-bootstrap percentile
intervals (``bootstrap=B``).

A fit that cannot be trusted says so: ``success = False`` with a
``message`` (too few forces, all forces equal, a likelihood that is zero
or unbounded at every start, an optimizer that failed); a fit whose
optimum lies on a bound succeeds but says which parameter is there and
reports no standard error for it.
"""

from __future__ import annotations

import math
import warnings
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from scipy import special as sc
from scipy import stats as st

from granstat.errors import GranstatWarning, InputError
from granstat.fitting import gof
from granstat.fitting._optimize import (Minimum, hessian_stderr, minimize_nll, near_bounds, newton_refine,
                                       refine_minimum)
from granstat.models import ForceModel
from granstat.models import get as get_model

__all__ = ["FitResult", "fit_sample", "fit_histogram", "bin_probabilities", "prepare_sample",
           "SUBSAMPLE_SIZE"]

#: Above this many forces the multi-start search runs on a random subsample of
#: this size, and only the best point is refined on the full sample.
SUBSAMPLE_SIZE = 3000
_GL_NODES, _GL_WEIGHTS = np.polynomial.legendre.leggauss(10)


@dataclass
class FitResult:
    """One model fitted to one sample: parameters, errors and goodness of fit.

    ``params`` holds every parameter (free and fixed), ``stderr`` the free
    ones' standard errors (NaN where unavailable, None for fixed ones).
    """

    model: str
    method: str
    params: dict[str, float]
    stderr: dict[str, float | None]
    free: tuple[str, ...]
    nobs: int
    loglik: float = math.nan
    aic: float = math.nan
    bic: float = math.nan
    chi2: float = math.nan
    redchi: float = math.nan
    chi2_dof: int = 0
    ks_stat: float = math.nan
    ks_pvalue: float = math.nan
    ad_stat: float = math.nan
    ad_pvalue: float = math.nan
    success: bool = False
    message: str = ""
    derived: dict[str, float] = field(default_factory=dict)
    derived_stderr: dict[str, float] = field(default_factory=dict)
    ci_low: dict[str, float] = field(default_factory=dict)
    ci_high: dict[str, float] = field(default_factory=dict)
    ci_method: str = "wald"
    confidence: float = 0.95
    covariance: np.ndarray | None = None
    n_zero: int = 0
    snapshot: int | None = None
    likelihood: str = "unbinned"
    info: dict[str, Any] = field(default_factory=dict)

    @property
    def nfree(self) -> int:
        return len(self.free)

    def as_json(self) -> dict:
        """The ``granstat fit --format json`` object (interfaces.md keys, then extras)."""

        def clean(v):
            if v is None:
                return None
            v = float(v)
            return v if math.isfinite(v) else None

        return {
            "snapshot": self.snapshot,
            "model": self.model,
            "method": self.method,
            "params": {k: clean(v) for k, v in self.params.items()},
            "stderr": {k: clean(v) for k, v in self.stderr.items()},
            "nobs": int(self.nobs),
            "chi2": clean(self.chi2),
            "redchi": clean(self.redchi),
            "aic": clean(self.aic),
            "bic": clean(self.bic),
            "ks_stat": clean(self.ks_stat),
            "ks_pvalue": clean(self.ks_pvalue),
            "success": bool(self.success),
            "message": self.message,
            "loglik": clean(self.loglik),
            "nfree": self.nfree,
            "ad_stat": clean(self.ad_stat),
            "ad_pvalue": clean(self.ad_pvalue),
            "derived": {k: clean(v) for k, v in self.derived.items()},
            "fixed": [p for p in self.params if p not in self.free],
            "ci_low": {k: clean(v) for k, v in self.ci_low.items()},
            "ci_high": {k: clean(v) for k, v in self.ci_high.items()},
            "ci_method": self.ci_method,
            "likelihood": self.likelihood,
        }


# --------------------------------------------------------------------------- data checks
def prepare_sample(forces, *, zeros: str = "drop", parameter: str = "forces") -> tuple[np.ndarray, int]:
    """Validate a sample of normalized forces; returns (sample used, number of zero forces).

    ``zeros``: ``"drop"`` leaves zero forces out of the likelihood (with a
    :class:`~granstat.GranstatWarning`; the count is reported), ``"keep"``
    keeps them (models whose density vanishes at f = 0 then fail), ``"error"``
    refuses them.
    """
    f = np.asarray(forces, dtype=np.float64).reshape(-1)
    if zeros not in ("drop", "keep", "error"):
        raise InputError(f"zeros must be 'drop', 'keep' or 'error', got {zeros!r}", parameter="zeros")
    if not np.all(np.isfinite(f)):
        raise InputError(f"{int(np.sum(~np.isfinite(f)))} forces are not finite", parameter=parameter)
    if np.any(f < 0):
        raise InputError(f"{int(np.sum(f < 0))} forces are negative", parameter=parameter)
    n_zero = int(np.count_nonzero(f == 0))
    if n_zero and zeros == "error":
        raise InputError(f"{n_zero} forces are exactly zero (pass zeros='drop' or 'keep')", parameter=parameter)
    if n_zero and zeros == "drop":
        warnings.warn(f"{n_zero} zero forces left out of the fit (zeros='drop'); reported as n_zero",
                      GranstatWarning, stacklevel=3)
        f = f[f > 0]
    return f, n_zero


def _degenerate_reason(f: np.ndarray, min_forces: int) -> str | None:
    if f.size < min_forces:
        return f"only {f.size} forces: fewer than min_forces = {min_forces}"
    if np.ptp(f) == 0:
        return f"all {f.size} forces are equal ({f[0]:g}): no spread to fit a density to"
    return None


def _failed(model: ForceModel, method: str, nobs: int, free, fixed: dict, reason: str, **kw) -> FitResult:
    params = {p: fixed.get(p, math.nan) for p in model.parameters}
    stderr = {p: (math.nan if p in free else None) for p in model.parameters}
    return FitResult(model.name, method, params, stderr, tuple(free), nobs, success=False, message=reason, **kw)


# --------------------------------------------------------------------------- probabilities
def bin_probabilities(model: ForceModel, values: dict, edges: np.ndarray) -> np.ndarray:
    """Probability of each bin [e_j, e_j+1) under the model.

    CDF differences where the model has a closed-form CDF; otherwise
    10-point Gauss-Legendre quadrature of the density per bin (in ln f for
    positive edges, so log bins are integrated accurately).
    """
    edges = np.asarray(edges, dtype=np.float64)
    if type(model).cumulative is not None:
        cdf = model.cdf(edges, values)
        return np.maximum(np.diff(cdf), 0.0)
    left, right = edges[:-1], edges[1:]
    density = type(model).density
    out = np.empty(left.size)
    positive = left > 0
    if np.any(positive):
        a, b = np.log(left[positive]), np.log(right[positive])
        half = 0.5 * (b - a)
        t = (0.5 * (a + b))[:, None] + half[:, None] * _GL_NODES[None, :]
        x = np.exp(t)
        with np.errstate(invalid="ignore", over="ignore"):
            vals = np.nan_to_num(density(x.ravel(), **values).reshape(x.shape) * x, nan=0.0)
        out[positive] = half * (vals @ _GL_WEIGHTS)
    if np.any(~positive):
        a, b = left[~positive], right[~positive]
        # a bin starting at f = 0 (linear bins): the model's CDF (closed form or its cached table)
        for j, (lo, hi) in zip(np.flatnonzero(~positive), zip(a, b)):
            out[j] = model.cdf(hi, values) - model.cdf(lo, values)
    return np.maximum(out, 0.0)


def _expected_counts(model, values, edges, n_total):
    return n_total * bin_probabilities(model, values, edges)


# --------------------------------------------------------------------------- spline surrogate
#: Points of the spline of the standardized log-density, uniform in ln x over the data's range.
_SPLINE_POINTS = 1500
#: Values below max - _SPLINE_FLOOR are clipped (no ringing from astronomically small tails).
_SPLINE_FLOOR = 200.0


class _UniformSpline:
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


def _log_density_spline(model: ForceModel, shape: dict, t_lo: float, t_hi: float, points: int | None = None):
    """Cubic spline of ln k(e^t) = ln P(e^t; shape, scale = 1) on [t_lo, t_hi] (None if not finite)."""
    from scipy.interpolate import CubicSpline

    points = int(points or getattr(model, "spline_points", _SPLINE_POINTS))
    grid = np.linspace(t_lo, t_hi, points)
    log_density = type(model).log_density or (lambda x, **v: np.log(type(model).density(x, **v)))
    with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
        logk = np.asarray(log_density(np.exp(grid), **dict(shape, scale=1.0)), dtype=float)
    if np.any(np.isnan(logk)) or not np.any(np.isfinite(logk)):
        return None
    top = float(np.max(logk[np.isfinite(logk)]))
    logk = np.maximum(np.where(np.isfinite(logk), logk, -np.inf), top - _SPLINE_FLOOR)
    spline = CubicSpline(grid, logk)
    return _UniformSpline(float(grid[0]), float(grid[1] - grid[0]), spline.c)


def _spline_negloglik(model: ForceModel, f: np.ndarray):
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
        spline = _log_density_spline(model, {p: v for p, v in values.items() if p != "scale"},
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


def _checked_loglik(model, f, values, surrogate, full_nll):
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
    base_points = int(getattr(model, "spline_points", _SPLINE_POINTS))
    for points in (base_points, 4 * base_points):  # a denser spline before giving up
        spline = _log_density_spline(model, shape, float(log_f.min()) - log_scale, float(log_f.max()) - log_scale,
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


def _profile_search(model: ForceModel, f: np.ndarray, free: list[str], fixed: dict, starts: list[dict]) -> Minimum:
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
    search_points = max(200, int(getattr(model, "spline_points", _SPLINE_POINTS)) // 2)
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
        spline = _log_density_spline(model, {p: v for p, v in shape.items() if p != "scale"}, t_lo, t_hi,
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


# --------------------------------------------------------------------------- maximum likelihood
def _starts_for(model: ForceModel, sample: np.ndarray, free: list[str], fixed: dict) -> list[dict]:
    starts = []
    for start in model.starts(sample):
        s = {p: start.get(p, model.defaults.get(p, 1.0)) for p in free}
        starts.append(model.clip_to_bounds(s))
    return starts or [model.clip_to_bounds({p: model.defaults.get(p, 1.0) for p in free})]


def _free_and_fixed(model: ForceModel, fix: dict | None) -> tuple[list[str], dict]:
    fixed = dict(model.fixed)
    for p, v in (fix or {}).items():
        if p not in model.parameters:
            raise InputError(f"model {model.name!r} has no parameter {p!r} to fix; its parameters are: "
                             f"{', '.join(model.parameters)}", parameter="fix")
        fixed[p] = float(model.values({p: v})[p])
    free = [p for p in model.parameters if p not in fixed]
    return free, fixed


def _search(model: ForceModel, f: np.ndarray, free: list[str], fixed: dict,
            starts: list[dict] | None = None, rng_seed: int = 0) -> tuple[Minimum, Any]:
    """Multi-start MLE from the model's starts; returns (minimum, NLL used for the curvature)."""
    n = f.size
    bounds = {p: model.bounds.get(p, (-np.inf, np.inf)) for p in free}
    closed = model.closed_form_mle(f) if not fixed or set(fixed) <= set(model.fixed) else None
    full_nll = model.negloglik_factory(f)
    if closed is not None and set(closed) == set(free):
        values = {**fixed, **model.clip_to_bounds(closed)}
        value = full_nll(values)
        return Minimum(values, value, bool(np.isfinite(value)), "closed form", 1, 1), full_nll
    starts = starts or _starts_for(model, f, free, fixed)
    if model.expensive and "scale" in free:
        if n > SUBSAMPLE_SIZE:
            rng = np.random.default_rng(rng_seed)
            search_sample = f[rng.choice(n, SUBSAMPLE_SIZE, replace=False)]
        else:
            search_sample = f
        search = _profile_search(model, search_sample, free, fixed, starts)
        if not search.success:
            return search, full_nll
        surrogate = _spline_negloglik(model, f)
        refined = refine_minimum(surrogate, search, free, bounds, scale=n)
        exact, note = _checked_loglik(model, f, refined.values, surrogate, full_nll)
        if exact is None and note:  # costly exact likelihood and a surrogate that fails its check
            refined.success = False
            refined.message = f"the likelihood could not be verified: {note}"
            return refined, surrogate
        if exact is None:  # the surrogate disagrees with the (affordable) exact likelihood: refine on it
            refined = refine_minimum(full_nll, refined, free, bounds, scale=n)
            refined.nll, refined.exact = full_nll(refined.values), True
            return refined, full_nll
        refined.nll, refined.exact = exact, True
        if note:
            refined.message = f"{refined.message}; {note}"
        return refined, surrogate
    if n > SUBSAMPLE_SIZE:
        rng = np.random.default_rng(rng_seed)
        sub = f[rng.choice(n, SUBSAMPLE_SIZE, replace=False)]
        search = minimize_nll(model.negloglik_factory(sub), free, fixed, bounds, starts, scale=sub.size,
                              polish=False)
        refine_nll = _spline_negloglik(model, f) if model.expensive and "scale" in free else full_nll
        if not search.success:
            return minimize_nll(refine_nll, free, fixed, bounds, starts, scale=n), refine_nll
        return refine_minimum(refine_nll, search, free, bounds, scale=n), refine_nll
    best = minimize_nll(full_nll, free, fixed, bounds, starts, scale=n, polish=False)
    return refine_minimum(full_nll, best, free, bounds, scale=n), full_nll


def _maximize(model: ForceModel, f: np.ndarray, free: list[str], fixed: dict,
              starts: list[dict] | None = None, rng_seed: int = 0, nested: bool = True) -> tuple[Minimum, Any]:
    """Multi-start MLE that ends at least as high as the nested mean-one optimum.

    The mean-one version of the model (:func:`granstat.models.mean_one`) is the
    free model on the surface <f> = 1, so the free maximum of ln L can never lie
    below the mean-one maximum.  With ``nested`` the mean-one version is fitted
    too, and where its optimum (mapped to every parameter) has a lower NLL than
    the free search's end point, the free fit restarts from it.  Returns
    (minimum, NLL used for the curvature).
    """
    minimum, nll = _search(model, f, free, fixed, starts, rng_seed)
    if nested:
        minimum = _not_below_mean_one(model, f, free, fixed, minimum, nll, rng_seed)
    return minimum, nll


#: ln L by which the mean-one optimum must beat the free search to restart from it
_NESTED_TOLERANCE = 1e-3


def _not_below_mean_one(model: ForceModel, f: np.ndarray, free: list[str], fixed: dict, minimum: Minimum, nll,
                        rng_seed: int) -> Minimum:
    """The free minimum, restarted from the mean-one optimum where that one lies lower (see :func:`_maximize`)."""
    from granstat.models import mean_one

    eliminated = model.mean_one_parameter
    if model.mean_is_one or eliminated is None or eliminated not in free or len(free) < 2:
        return minimum
    if model.expensive and len(free) > 2:
        # the mean-one fit of a costly density with two shape parameters is a search on the exact
        # density without the profiled scale (minutes for the space-time law): not done
        return minimum
    try:
        nested = mean_one(model)
    except InputError:
        return minimum
    nested_free = [p for p in free if p != eliminated]
    nested_fixed = {p: v for p, v in fixed.items() if p in nested.parameters}
    inner, _ = _maximize(nested, f, nested_free, nested_fixed, rng_seed=rng_seed, nested=False)
    if not inner.success or not np.isfinite(inner.nll):
        return minimum
    point = {**fixed, **nested.full_values({p: inner.values[p] for p in nested.parameters})}
    point = {**point, **model.clip_to_bounds({p: point[p] for p in free})}
    here = nll(minimum.values) if minimum.success else math.inf
    there = nll(point)
    if not there < here - _NESTED_TOLERANCE:
        return minimum
    bounds = {p: model.bounds.get(p, (-np.inf, np.inf)) for p in free}
    restart = minimize_nll(nll, free, fixed, bounds, [{p: point[p] for p in free}], scale=f.size)
    restart = refine_minimum(nll, restart, free, bounds, scale=f.size)
    if not restart.success or not restart.nll <= there:
        restart = Minimum(point, there, True, "converged", 1, 1)
    restart.values = {**fixed, **restart.values}
    restart.nll = float(nll(restart.values))
    gain = (here - restart.nll) if np.isfinite(here) else math.inf
    restart.message = (f"{minimum.message if minimum.success else 'converged'}; restarted from the mean-one "
                       f"optimum (ln L higher by {gain:.3g} than the free search's end)")
    restart.n_starts = minimum.n_starts + 1
    restart.n_converged = minimum.n_converged + 1
    restart.distinct_optima = minimum.distinct_optima + 1
    restart.at_bound = near_bounds(restart.values, free, bounds)
    return restart


def derived_values(model: ForceModel, values: dict) -> dict[str, float]:
    """The model's derived values plus ``mean``, the mean of f the fitted law implies (``inf`` where its
    tail makes it diverge, NaN where the values leave the bounds)."""
    out = {k: float(v) for k, v in model.derived(values).items()}
    try:
        out["mean"] = float(model.mean(values))
    except InputError:
        out["mean"] = math.nan
    return out


def _finish(model, result: FitResult, sample_sorted: np.ndarray | None, edges, counts, n_total,
            nll_for_curvature, confidence: float) -> FitResult:
    """Standard errors, derived values, chi2, KS, AD and Wald intervals."""
    values = result.params
    free = list(result.free)
    notes = [result.message] if result.message else []
    bounds = {p: model.bounds.get(p, (-np.inf, np.inf)) for p in free}
    cov, note = hessian_stderr(nll_for_curvature, values, free, bounds)
    if note:
        notes.append(note)
    result.covariance = cov
    for i, p in enumerate(free):
        result.stderr[p] = float(math.sqrt(cov[i, i])) if np.isfinite(cov[i, i]) and cov[i, i] >= 0 else math.nan
    z = st.norm.ppf(0.5 + confidence / 2)
    result.confidence = confidence
    for p in free:
        result.ci_low[p] = values[p] - z * result.stderr[p]
        result.ci_high[p] = values[p] + z * result.stderr[p]
    # derived values (the implied mean among them) and their delta-method errors
    shape = {p: values[p] for p in model.parameters}
    try:
        result.derived = derived_values(model, shape)
        if result.derived and free and np.all(np.isfinite(cov)):
            grads = []
            for p in free:
                h = 1e-6 * max(abs(values[p]), 1e-3)
                up = derived_values(model, {**shape, p: values[p] + h})
                down = derived_values(model, {**shape, p: values[p] - h})
                grads.append({k: (up[k] - down[k]) / (2 * h) for k in result.derived})
            for k in result.derived:
                g = np.array([grads[i][k] for i in range(len(free))])
                variance = float(g @ cov @ g) if np.all(np.isfinite(g)) else math.nan
                result.derived_stderr[k] = math.sqrt(max(variance, 0.0)) if math.isfinite(variance) else math.nan
    except (InputError, ValueError, ZeroDivisionError, OverflowError):
        pass
    if edges is not None and counts is not None:
        expected = _expected_counts(model, values, edges, n_total)
        result.chi2, result.redchi, result.chi2_dof = gof.pearson_chi2(counts, expected, len(free))
    if sample_sorted is not None and sample_sorted.size:
        cdf = model.cdf(sample_sorted, values)
        sf = model.sf(sample_sorted, values)
        result.ks_stat = gof.ks_statistic(cdf)
        result.ad_stat = gof.ad_statistic(cdf, sf)
    result.message = "; ".join(dict.fromkeys(m for m in notes if m))
    return result


def fit_sample(
    model: str | ForceModel,
    forces,
    *,
    method: str = "mle",
    bins: int | np.ndarray = 30,
    spacing: str = "log",
    zeros: str = "drop",
    min_forces: int = 10,
    fix: dict | None = None,
    confidence: float = 0.95,
    intervals: str = "auto",
    seed: int = 0,
    _prepared: tuple[np.ndarray, int] | None = None,
) -> FitResult:
    """Fit one model to a sample of normalized forces.

    Parameters
    ----------
    model
        A registered name or a :class:`~granstat.models.ForceModel`.
    forces
        Normalized forces f = F/<F> >= 0 (dimensionless).
    method
        ``"mle"`` (unbinned maximum likelihood, default) or ``"binned"``
        (Poisson likelihood of the counts of the P(f) estimate).
    bins, spacing
        Bins of the P(f) estimate (for chi2 and for the binned fit), as in
        :func:`granstat.stats.force_distribution`.
    zeros
        What to do with forces that are exactly zero (see :func:`prepare_sample`).
    min_forces
        Fewer forces than this give ``success = False``.
    fix
        ``{parameter: value}`` held fixed in this fit (e.g. ``{"k": 3}``).
    confidence
        Probability of the confidence intervals (0.95).
    intervals
        ``"auto"`` (the model's :meth:`~granstat.models.ForceModel.interval_method` for n forces),
        ``"wald"`` (from the standard errors) or ``"profile"`` (profile likelihood).  Either way a
        Wald interval that would cross a bound, or belongs to an estimate on a bound, is replaced
        by the profile interval, and every interval lies within the bounds.
    seed
        Seed of the subsample used for the multi-start search on large samples.
    """
    from granstat.stats import bin_edges

    model = get_model(model)
    if method not in ("mle", "binned"):
        raise InputError(f"method must be 'mle' or 'binned', got {method!r}", parameter="method")
    if intervals not in ("wald", "profile", "auto"):
        raise InputError(f"intervals must be 'wald', 'profile' or 'auto', got {intervals!r}", parameter="intervals")
    if not 0 < confidence < 1:
        raise InputError(f"confidence must be in (0, 1), got {confidence}", parameter="confidence")
    f, n_zero = _prepared if _prepared is not None else prepare_sample(forces, zeros=zeros)
    free, fixed = _free_and_fixed(model, fix)
    reason = _degenerate_reason(f, min_forces)
    if reason:
        return _failed(model, method, f.size, free, fixed, reason, n_zero=n_zero)
    # the bins of granstat.stats.force_distribution (same edges, same counts), without the Dataset
    edges = bin_edges(f, bins, spacing)
    counts = np.histogram(f, bins=edges)[0].astype(np.float64)
    if method == "binned":
        result = fit_histogram(model, edges, counts, n_total=f.size, fix=fix, confidence=confidence,
                               _sample=f, intervals=intervals)
        result.n_zero = n_zero
        return result
    minimum, curvature_nll = _maximize(model, f, free, fixed, rng_seed=seed)
    if not minimum.success or not np.isfinite(minimum.nll):
        reason = minimum.message
        if n_zero and zeros == "keep":
            reason += f" (the sample has {n_zero} zero forces, where this density may vanish)"
        return _failed(model, method, f.size, free, fixed, reason, n_zero=n_zero)
    values = minimum.values
    minimum.at_bound = near_bounds(values, free, {p: model.bounds.get(p, (-np.inf, np.inf)) for p in free})
    exact_nll = minimum.nll if minimum.exact else model.negloglik_factory(f)(values)
    if not np.isfinite(exact_nll):
        return _failed(model, method, f.size, free, fixed, "the likelihood at the optimum is not finite",
                       n_zero=n_zero)
    loglik = -exact_nll
    k, n = len(free), f.size
    message = minimum.message
    if minimum.at_bound:
        message += f"; at bound: {', '.join(minimum.at_bound)}"
    if minimum.distinct_optima:
        message += f"; {minimum.distinct_optima} of {minimum.n_converged} starts ended at worse local optima"
    note = model.notes(values)
    if note:
        message += f"; {note}"
    result = FitResult(
        model.name, "mle", dict(values), {p: (math.nan if p in free else None) for p in model.parameters},
        tuple(free), n, loglik=loglik, aic=2 * k - 2 * loglik, bic=k * math.log(n) - 2 * loglik,
        success=True, message=message, n_zero=n_zero, likelihood="unbinned",
        info={"n_starts": minimum.n_starts, "distinct_optima": minimum.distinct_optima,
              "at_bound": list(minimum.at_bound), "bins": int(counts.size), "spacing": spacing},
    )
    result = _finish(model, result, np.sort(f), edges, counts, f.size, curvature_nll, confidence)
    for p in minimum.at_bound:
        result.stderr[p] = math.nan
        result.ci_low[p] = result.ci_high[p] = math.nan
    _bounded_intervals(model, result, curvature_nll, fixed, _interval_method(model, intervals, n))
    return result


def _profile_intervals(model: ForceModel, result: FitResult, nll, fixed: dict,
                       only: list[str] | None = None) -> None:
    """Profile-likelihood intervals: where min over the other parameters of -ln L rises by chi2_1/2.

    Searched within the parameter's bounds: where the profile stays below the threshold up to a
    bound, the interval ends at that bound (a one-sided interval for an estimate on or near it).
    ``only``: the parameters to do (the others keep their Wald intervals).
    """
    from scipy.optimize import brentq

    free = list(result.free)
    threshold = 0.5 * st.chi2.ppf(result.confidence, 1)
    best = nll(result.params)
    bounds = {p: model.bounds.get(p, (-np.inf, np.inf)) for p in free}
    todo = free if only is None else [p for p in free if p in only]
    for p in todo:
        others = [q for q in free if q != p]

        def profile(value, p=p, others=others):
            fixed_here = {**fixed, **{q: result.params[q] for q in free if q not in others}, p: value}
            if not others:
                v = nll(fixed_here)
            else:
                start = {q: result.params[q] for q in others}
                v = minimize_nll(nll, others, fixed_here, bounds, [start], scale=result.nobs, polish=False).nll
            return v - best - threshold

        se = result.stderr[p]
        x = result.params[p]
        step = se if np.isfinite(se) and se > 0 else 0.1 * max(abs(x), 1e-2)
        lo_b, hi_b = bounds[p]
        for side, target in (("low", -1), ("high", 1)):
            edge = lo_b if side == "low" else hi_b
            bracket, value = None, math.nan
            for mult in 2.0 ** np.arange(11):  # 1 .. 1024 standard errors (a Hessian near a bound can be far off)
                trial = x + target * mult * step
                if (side == "low" and trial <= edge) or (side == "high" and trial >= edge):
                    if profile(edge) < 0:
                        value = float(edge)  # the data allow every value up to the bound
                    else:
                        bracket = edge
                    break
                if profile(trial) >= 0:
                    bracket = trial
                    break
            if bracket is not None:
                try:
                    value = brentq(profile, min(x, bracket), max(x, bracket), xtol=1e-6 * max(abs(step), 1e-12))
                except ValueError:
                    value = math.nan
            (result.ci_low if side == "low" else result.ci_high)[p] = value
    if set(todo) == set(free):
        result.ci_method = "profile"
    elif todo:
        result.ci_method = f"wald; profile for {', '.join(todo)}"


class _WithBounds:
    """A model seen with extra bounds (the binned fit's free amplitude)."""

    def __init__(self, model, bounds):
        self._model, self.bounds = model, bounds

    def __getattr__(self, name):
        return getattr(self._model, name)


def _interval_method(model: ForceModel, intervals: str, n: int) -> str:
    """``"wald"`` or ``"profile"``: as asked, or (``"auto"``) the model's choice for n forces
    (:meth:`~granstat.models.ForceModel.interval_method`, from the coverage study)."""
    if intervals == "auto":
        return model.interval_method(n)
    return intervals


def _transformed_wald(model: ForceModel, result: FitResult, names: list[str]) -> None:
    """Wald intervals in y = logit((x - low) / (high - low)) (or log(x - low), log(high - x) for one
    finite bound), mapped back: they lie within the bounds.  An estimate on a bound gets the bound
    as one end and no other (NaN)."""
    z = st.norm.ppf(0.5 + result.confidence / 2)
    for p in names:
        x, se = result.params[p], result.stderr.get(p, math.nan)
        low, high = model.bounds.get(p, (-np.inf, np.inf))
        if not (low < x < high) or not np.isfinite(se):
            result.ci_low[p] = float(low) if x - low <= high - x else math.nan
            result.ci_high[p] = float(high) if high - x < x - low else math.nan
            continue
        if np.isfinite(low) and np.isfinite(high):
            u = (x - low) / (high - low)
            y, dy = math.log(u / (1 - u)), 1.0 / ((high - low) * u * (1 - u))
            back = lambda t: low + (high - low) / (1.0 + math.exp(-t))  # noqa: E731
        elif np.isfinite(low):
            y, dy, back = math.log(x - low), 1.0 / (x - low), (lambda t: low + math.exp(t))
        else:
            y, dy, back = math.log(high - x), -1.0 / (high - x), (lambda t: high - math.exp(t))
        ends = sorted((back(y - z * se * abs(dy)), back(y + z * se * abs(dy))))
        result.ci_low[p], result.ci_high[p] = float(ends[0]), float(ends[1])
    result.ci_method = f"wald; transformed wald for {', '.join(names)}"


def _bounded_intervals(model: ForceModel, result: FitResult, nll, fixed: dict, intervals: str) -> None:
    """Make every interval respect the bounds: profile intervals for all parameters
    (``intervals="profile"``) or for those whose Wald interval crosses a bound or whose estimate sits
    on one; then clip to the bounds (a profile endpoint never leaves them; this guards the rest)."""
    free = list(result.free)
    if intervals == "profile":
        _profile_intervals(model, result, nll, fixed)
    else:
        crossing = []
        for p in free:
            low, high = model.bounds.get(p, (-np.inf, np.inf))
            lo, hi = result.ci_low.get(p, math.nan), result.ci_high.get(p, math.nan)
            if p in result.info.get("at_bound", []) or lo < low or hi > high:
                crossing.append(p)
        if crossing and model.expensive and len(free) > 2:
            # each profile point re-optimizes two or more costly parameters (minutes for the space-time
            # law): a Wald interval in a coordinate that maps onto the bounds instead
            _transformed_wald(model, result, crossing)
        elif crossing:
            _profile_intervals(model, result, nll, fixed, only=crossing)
    for p in free:
        low, high = model.bounds.get(p, (-np.inf, np.inf))
        if p in result.ci_low and np.isfinite(result.ci_low[p]):
            result.ci_low[p] = float(min(max(result.ci_low[p], low), high))
        if p in result.ci_high and np.isfinite(result.ci_high[p]):
            result.ci_high[p] = float(min(max(result.ci_high[p], low), high))


# --------------------------------------------------------------------------- binned
def fit_histogram(
    model: str | ForceModel,
    edges,
    counts,
    *,
    n_total: float | None = None,
    fix: dict | None = None,
    free_amplitude: bool = False,
    confidence: float = 0.95,
    intervals: str = "auto",
    _sample: np.ndarray | None = None,
) -> FitResult:
    """Fit a model to binned counts with the Poisson likelihood (see the module docstring).

    ``edges`` (n_bins + 1, increasing) and ``counts`` (n_bins, >= 0, need not
    be integers: a published histogram converted with counts = density *
    width * N is accepted).  ``n_total`` is N in E_j = N p_j (default: the
    sum of the counts).  ``free_amplitude=True`` adds a free amplitude A
    (E_j = A N p_j), the paper's convention for the Mueth forms.
    """
    model = get_model(model)
    if intervals not in ("wald", "profile", "auto"):
        raise InputError(f"intervals must be 'wald', 'profile' or 'auto', got {intervals!r}", parameter="intervals")
    edges = np.asarray(edges, dtype=np.float64).reshape(-1)
    counts = np.asarray(counts, dtype=np.float64).reshape(-1)
    if edges.size != counts.size + 1:
        raise InputError(f"{edges.size} edges for {counts.size} counts: need one edge more than counts",
                         parameter="edges")
    if edges.size < 2 or np.any(np.diff(edges) <= 0) or edges[0] < 0 or not np.all(np.isfinite(edges)):
        raise InputError("bin edges must be finite, >= 0 and strictly increasing", parameter="edges")
    if np.any(counts < 0) or not np.all(np.isfinite(counts)):
        raise InputError("counts must be finite and >= 0", parameter="counts")
    total = float(counts.sum())
    n_total = total if n_total is None else float(n_total)
    free, fixed = _free_and_fixed(model, fix)
    nobs = int(round(total))
    if total <= 0:
        return _failed(model, "binned", nobs, free, fixed, "no counts in any bin", likelihood="poisson")
    if np.count_nonzero(counts) < 2:
        return _failed(model, "binned", nobs, free, fixed,
                       "all counts are in one bin: no shape to fit a density to", likelihood="poisson")
    log_factorial = float(np.sum(sc.gammaln(counts + 1.0)))
    names = free + (["amplitude"] if free_amplitude else [])
    bounds = {p: model.bounds.get(p, (-np.inf, np.inf)) for p in free}
    if free_amplitude:
        bounds["amplitude"] = (1e-6, 1e6)

    def nll(values):
        shape = {p: v for p, v in values.items() if p != "amplitude"}
        if not model.constraint_ok(shape):
            return np.inf
        amplitude = values.get("amplitude", 1.0)
        with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
            expected = amplitude * n_total * bin_probabilities(model, shape, edges)
            if np.any((expected <= 0) & (counts > 0)):
                return np.inf
            value = float(np.sum(expected) - np.sum(sc.xlogy(counts, expected)) + log_factorial)
        return value if np.isfinite(value) else np.inf

    # starts from a pseudo-sample at the bin centres
    centres = np.sqrt(edges[:-1] * edges[1:]) if edges[0] > 0 else 0.5 * (edges[:-1] + edges[1:])
    reps = np.maximum(0, np.round(counts / max(counts.max(), 1) * 2000)).astype(int)
    pseudo = np.repeat(centres, reps)
    if pseudo.size < 2:
        pseudo = centres
    starts = [dict(s, **({"amplitude": 1.0} if free_amplitude else {}))
              for s in _starts_for(model, _sample if _sample is not None else pseudo, free, fixed)]
    minimum = minimize_nll(nll, names, fixed, bounds, starts, scale=max(total, 1.0))
    if not minimum.success or not np.isfinite(minimum.nll):
        return _failed(model, "binned", nobs, free, fixed, minimum.message, likelihood="poisson")
    values = minimum.values
    minimum.at_bound = near_bounds(values, names, bounds)
    loglik = -minimum.nll
    k = len(names)
    message = minimum.message
    if minimum.at_bound:
        message += f"; at bound: {', '.join(minimum.at_bound)}"
    params = {p: values[p] for p in model.parameters}
    if free_amplitude:
        params["amplitude"] = values["amplitude"]
    result = FitResult(
        model.name, "binned", params, {p: (math.nan if p in names else None) for p in params},
        tuple(names), nobs, loglik=loglik, aic=2 * k - 2 * loglik, bic=k * math.log(max(total, 1.0)) - 2 * loglik,
        success=True, message=message, likelihood="poisson",
        info={"n_starts": minimum.n_starts, "at_bound": list(minimum.at_bound), "bins": int(counts.size),
              "n_total": n_total, "free_amplitude": free_amplitude},
    )

    # chi2 with the fitted expectations (amplitude included)
    shape = {p: values[p] for p in model.parameters}
    result = _finish(model, result, np.sort(_sample) if _sample is not None else None, None, None, n_total,
                     nll, confidence)
    expected = values.get("amplitude", 1.0) * n_total * bin_probabilities(model, shape, edges)
    result.chi2, result.redchi, result.chi2_dof = gof.pearson_chi2(counts, expected, k)
    if free_amplitude:
        derived = model.derived(shape)
        if "a" in derived:
            result.derived["a"] = derived["a"] * values["amplitude"]
    for p in minimum.at_bound:
        result.stderr[p] = math.nan
        result.ci_low[p] = result.ci_high[p] = math.nan
    if free_amplitude:  # the amplitude is no parameter of the model: give the model its bound too
        model_bounds = dict(model.bounds, amplitude=bounds["amplitude"])
        _bounded_intervals(_WithBounds(model, model_bounds), result, nll, fixed,
                           _interval_method(model, intervals, nobs))
    else:
        _bounded_intervals(model, result, nll, fixed, _interval_method(model, intervals, nobs))
    return result
