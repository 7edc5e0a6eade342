r"""The maximum of a likelihood: from a model and a sample to the parameters that maximize ln L.

ln L = sum_i ln P(f_i; theta) over the free parameters theta, with the others
fixed.  One job, in the order a fit runs it:

* **The driver.**  :func:`maximize_likelihood` is the one entry point (the fits,
  the bootstrap and the API call it): a multi-start search
  (:func:`search_maximum`), refinement on the full sample, re-optimization of
  the other parameters where one ends on a bound, and a final check against the
  nested mean-one fit, whose maximum the free one can never lie below.
* **The bounded minimizer.**  The free parameters are moved to a
  better-conditioned coordinate (log for a positive parameter whose bounds span
  more than three decades, the parameter itself otherwise) and -ln L is
  minimized with bounded Nelder-Mead from every start of the model
  (derivative-free: robust where the likelihood is flat, multimodal or has a
  narrow peak), then refined by Newton steps on the numerical Hessian
  (:func:`newton_refine`).  Standard errors come from the inverse of the
  numerical Hessian of the NLL in the natural parameters (central differences,
  :func:`hessian_stderr`).  This part knows no model's equations.
* **The surrogate of a costly density with a scale.**  For P(f) = k(f/s)/s the
  log-likelihood of n forces is

  .. math:: \ln L = \sum_i \ln k(e^{\ln f_i - \ln s}) - n \ln s,

  so one cubic spline of ln k(e^t) on a uniform grid in t = ln x
  (``model.spline_points`` points, :class:`UniformSpline`) gives ln L at any
  scale without evaluating the density again.  It is used to search and refine;
  the reported ln L is the exact one wherever that is affordable, and
  :func:`checked_loglik` otherwise checks the spline against the exact density
  before trusting it.
* **The profiled-scale search** (:func:`profile_search`): for each trial shape
  the standardized log-density is splined once (:func:`log_density_spline`) and
  the best ln(scale) follows from a one-dimensional search that evaluates only
  the spline.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from scipy import optimize

from granstat.errors import InputError
from granstat.models import ForceModel, mean_one

__all__ = ["Minimum", "gradient_hessian", "hessian_stderr", "minimize_nll", "near_bounds", "newton_refine",
           "refine_minimum", "UniformSpline", "log_density_spline", "spline_negloglik", "checked_loglik",
           "profile_search", "SUBSAMPLE_SIZE", "maximize_likelihood", "minimize_one", "scan_minimum", "search_maximum", "starts_for"]


# ---------------------------------------------------------------------- the bounded minimizer and its curvature

_PENALTY = 1e30


@dataclass
class Minimum:
    """Where a multi-start minimization ended."""

    values: dict[str, float]
    nll: float
    success: bool
    message: str
    n_starts: int = 0
    n_converged: int = 0
    distinct_optima: int = 0
    at_bound: list[str] = field(default_factory=list)
    #: whether ``nll`` is the exact likelihood of the full sample (not a surrogate's)
    exact: bool = False


class _Coordinates:
    def __init__(self, names, bounds):
        self.names = list(names)
        self.log = []
        lows, highs = [], []
        for p in self.names:
            low, high = bounds.get(p, (-np.inf, np.inf))
            use_log = low > 0 and (not np.isfinite(high) or high / low > 1e3)
            self.log.append(use_log)
            lows.append(math.log(low) if use_log else low)
            highs.append(math.log(high) if use_log and np.isfinite(high) else high)
        self.log = np.array(self.log)
        self.lows = np.array(lows, dtype=float)
        self.highs = np.array(highs, dtype=float)
        self.nat_low = np.array([bounds.get(p, (-np.inf, np.inf))[0] for p in self.names], dtype=float)
        self.nat_high = np.array([bounds.get(p, (-np.inf, np.inf))[1] for p in self.names], dtype=float)

    def to_internal(self, values: dict) -> np.ndarray:
        x = np.array([values[p] for p in self.names], dtype=float)
        return np.where(self.log, np.log(np.maximum(x, 1e-300)), x)

    def to_natural(self, x: np.ndarray) -> np.ndarray:
        x = np.clip(x, self.lows, self.highs)
        return np.clip(np.where(self.log, np.exp(x), x), self.nat_low, self.nat_high)

    def bounds(self):
        return [(None if not np.isfinite(lo) else lo, None if not np.isfinite(hi) else hi)
                for lo, hi in zip(self.lows, self.highs)]


def minimize_nll(
    nll: Callable[[dict], float],
    free: list[str],
    fixed: dict[str, float],
    bounds: dict[str, tuple[float, float]],
    starts: list[dict],
    *,
    scale: float = 1.0,
    maxiter: int = 500,
    polish: bool = True,
) -> Minimum:
    """Minimize ``nll(values)`` over the ``free`` parameters from each of ``starts``.

    ``scale`` divides the objective (the number of observations) so that the
    optimizer's tolerances are per observation.  ``polish`` restarts
    Nelder-Mead once from its end point.  Returns the best minimum;
    ``distinct_optima`` counts starts that converged to a clearly different
    parameter set with a worse NLL (a multimodal likelihood).
    """
    if not free:
        values = dict(fixed)
        value = nll(values)
        ok = bool(np.isfinite(value))
        return Minimum(values, float(value), ok, "no free parameter" if ok else "likelihood is zero", 1, int(ok))
    coords = _Coordinates(free, bounds)

    def objective(x):
        values = dict(fixed)
        values.update(zip(free, coords.to_natural(x)))
        value = nll(values)
        return value / scale if np.isfinite(value) else _PENALTY

    results = []
    for start in starts:
        x0 = coords.to_internal(start)
        if objective(x0) >= _PENALTY:
            # nudge an infeasible start toward the middle of the box
            mid = np.where(np.isfinite(coords.lows) & np.isfinite(coords.highs), 0.5 * (coords.lows + coords.highs), x0)
            x0 = 0.5 * (x0 + mid)
            if objective(x0) >= _PENALTY:
                continue
        try:
            with np.errstate(all="ignore"):
                res = optimize.minimize(objective, x0, method="Nelder-Mead", bounds=coords.bounds(),
                                        options={"maxiter": maxiter * len(free), "xatol": 1e-7, "fatol": 1e-10,
                                                 "adaptive": len(free) > 2})
                if polish:  # restart once from the end point: Nelder-Mead can stall on a ridge
                    res2 = optimize.minimize(objective, res.x, method="Nelder-Mead", bounds=coords.bounds(),
                                             options={"maxiter": maxiter * len(free), "xatol": 1e-8,
                                                      "fatol": 1e-12, "adaptive": len(free) > 2})
                    if res2.fun <= res.fun:
                        res = res2
        except (ValueError, FloatingPointError, OverflowError) as error:  # pragma: no cover - defensive
            results.append((np.inf, x0, False, str(error)))
            continue
        results.append((float(res.fun), res.x, bool(res.success) or res.fun < _PENALTY, str(res.message)))
    if not results or all(r[0] >= _PENALTY for r in results):
        return Minimum({**fixed, **{p: math.nan for p in free}}, math.inf, False,
                       "the likelihood is zero (or not finite) at every start and nearby", len(starts), 0)
    results.sort(key=lambda r: r[0])
    best_fun, best_x, best_ok, best_msg = results[0]
    converged = [r for r in results if r[0] < _PENALTY]
    distinct = 0
    for fun, x, _, _ in converged[1:]:
        if fun - best_fun > 1e-6 / max(scale, 1) * 10 and np.max(np.abs(x - best_x)) > 1e-3:
            distinct += 1
    natural = coords.to_natural(best_x)
    values = dict(fixed)
    values.update(zip(free, (float(v) for v in natural)))
    at_bound = []
    for p, x, lo, hi in zip(free, best_x, coords.lows, coords.highs):
        span = (hi - lo) if np.isfinite(hi - lo) else max(abs(x), 1.0)
        if (np.isfinite(lo) and x - lo <= 1e-5 * span) or (np.isfinite(hi) and hi - x <= 1e-5 * span):
            at_bound.append(p)
    message = "converged" if best_ok else f"optimizer: {best_msg}"
    return Minimum(values, best_fun * scale, True, message, len(starts), len(converged), distinct, at_bound)


def hessian_stderr(
    nll: Callable[[dict], float], values: dict[str, float], free: list[str], bounds: dict
) -> tuple[np.ndarray, str]:
    """Covariance of the free parameters from the numerical Hessian of ``nll`` at ``values``.

    Central differences with steps 1e-4 of each parameter's magnitude.  A
    parameter closer to a bound than twice its step is held there (row and
    column of the covariance NaN) and the others get the covariance
    conditional on it: a step squeezed into the room left (2e-6 at a beta
    that ran to its bound) would divide the likelihood's own rounding
    (~1e-9 here, interpolated special functions) by its square.  Returns
    (covariance, note); the covariance is NaN where the Hessian is not
    positive definite.
    """
    k = len(free)
    if k == 0:
        return np.zeros((0, 0)), ""
    x_all = np.array([values[p] for p in free], dtype=float)
    steps_all = 1e-4 * np.maximum(np.abs(x_all), 1e-2)
    held = []
    for i, p in enumerate(free):
        lo, hi = bounds.get(p, (-np.inf, np.inf))
        if min(x_all[i] - lo, hi - x_all[i]) < 2 * steps_all[i]:
            held.append(i)
    moving = [i for i in range(k) if i not in held]
    cov_all = np.full((k, k), np.nan)
    note = ""
    if held:
        note = "standard errors with " + ", ".join(free[i] for i in held) + " held at its bound"
    if not moving:
        return cov_all, note or "a parameter sits on its bound: no standard error"
    x0 = x_all[moving]
    steps = steps_all[moving]
    names = [free[i] for i in moving]
    k = len(moving)

    def at(x):
        v = dict(values)
        v.update(zip(names, x))
        return nll(v)

    _, _, hess = gradient_hessian(at, x0, steps)

    def joined(message):
        return "; ".join(m for m in (note, message) if m)

    if not np.all(np.isfinite(hess)):
        return cov_all, joined("the likelihood is not finite around the optimum: no standard errors")
    try:
        eigenvalues = np.linalg.eigvalsh(hess)
        if np.min(eigenvalues) <= 0:
            return cov_all, joined("the Hessian is not positive definite: no standard errors")
        cov_all[np.ix_(moving, moving)] = np.linalg.inv(hess)
        return cov_all, note
    except np.linalg.LinAlgError:
        return cov_all, joined("the Hessian is singular: no standard errors")


def gradient_hessian(at: Callable[[np.ndarray], float], x0: np.ndarray,
                     steps: np.ndarray, f0: float | None = None) -> tuple[float, np.ndarray, np.ndarray]:
    r"""(f(x0), gradient, Hessian) of ``at`` by central differences with ``steps`` h_i.

    ``f0``: f(x0) where the caller has it already (Newton's accepted trial point), not evaluated again.

    g_i = [f(x + h_i e_i) - f(x - h_i e_i)] / (2 h_i),
    H_ii = [f(x + h_i e_i) - 2 f(x) + f(x - h_i e_i)] / h_i^2,
    H_ij = [f(x + h_i e_i + h_j e_j) - f(x + h_i e_i - h_j e_j) - f(x - h_i e_i + h_j e_j)
    + f(x - h_i e_i - h_j e_j)] / (4 h_i h_j): 2k^2 + 1 evaluations.
    """
    k = x0.size
    f0 = at(x0) if f0 is None else f0
    grad = np.empty(k)
    hess = np.empty((k, k))
    for i in range(k):
        ei = np.zeros(k)
        ei[i] = steps[i]
        fp, fm = at(x0 + ei), at(x0 - ei)
        grad[i] = (fp - fm) / (2 * steps[i])
        hess[i, i] = (fp - 2 * f0 + fm) / steps[i] ** 2
        for j in range(i + 1, k):
            ej = np.zeros(k)
            ej[j] = steps[j]
            fpp, fpm = at(x0 + ei + ej), at(x0 + ei - ej)
            fmp, fmm = at(x0 - ei + ej), at(x0 - ei - ej)
            hess[i, j] = hess[j, i] = (fpp - fpm - fmp + fmm) / (4 * steps[i] * steps[j])
    return f0, grad, hess


def newton_refine(
    nll: Callable[[dict], float], minimum: Minimum, free: list[str], bounds: dict, *, max_iter: int = 10,
    tolerance: float = 1e-5,
) -> Minimum:
    """Refine ``minimum`` by damped Newton steps on the numerical gradient and Hessian of ``nll``.

    Used on the full sample after a search on a subsample (or to polish a
    Nelder-Mead end point): a few iterations of 2k^2 + 1 evaluations each.
    Steps stay inside the bounds; a non-positive-definite Hessian or a step
    that does not decrease the NLL ends the refinement at the best point so far,
    as does a predicted or achieved gain below ``tolerance`` (in ln L units).
    """
    if not free or not minimum.success:
        return minimum
    values = dict(minimum.values)
    x = np.array([values[p] for p in free], dtype=float)
    lows = np.array([bounds.get(p, (-np.inf, np.inf))[0] for p in free], dtype=float)
    highs = np.array([bounds.get(p, (-np.inf, np.inf))[1] for p in free], dtype=float)

    def at(vec):
        v = dict(values)
        v.update(zip(free, (float(t) for t in vec)))
        value = nll(v)
        return value if np.isfinite(value) else np.inf

    best = at(x)
    for _ in range(max_iter):
        steps = 1e-4 * np.maximum(np.abs(x), 1e-2)
        if np.any(x - steps <= lows) or np.any(x + steps >= highs):
            break
        f0, grad, hess = gradient_hessian(at, x, steps, f0=best)  # best = at(x): known, not recomputed
        if not (np.all(np.isfinite(grad)) and np.all(np.isfinite(hess))):
            break
        try:
            if np.min(np.linalg.eigvalsh(hess)) <= 0:
                break
            step = -np.linalg.solve(hess, grad)
        except np.linalg.LinAlgError:
            break
        t = 1.0
        improved = False
        while t > 1e-3:
            trial = np.clip(x + t * step, lows + steps, highs - steps)
            if np.array_equal(trial, x):  # clipped back onto x (a step into a bound): ln L is ``best`` there
                t *= 0.5
                continue
            value = at(trial)
            if value < best:
                improved = True
                break
            t *= 0.5
        if not improved:
            break
        moved = np.max(np.abs(trial - x) / np.maximum(np.abs(x), 1e-2))
        gain = best - value
        predicted = 0.5 * float(grad @ np.linalg.solve(hess, grad))
        x, best = trial, value
        # converged when the remaining gain in ln L is far below its statistical noise (~0.5)
        if moved < 1e-9 or gain < tolerance or (t == 1.0 and predicted < tolerance):
            break
    values.update(zip(free, (float(t) for t in x)))
    out = Minimum(values, float(best), True, minimum.message, minimum.n_starts, minimum.n_converged,
                  minimum.distinct_optima, list(minimum.at_bound))
    return out


def refine_minimum(
    nll: Callable[[dict], float], minimum: Minimum, free: list[str], bounds: dict, *, scale: float = 1.0,
) -> Minimum:
    """:func:`newton_refine`, and where it ends with a parameter on a bound, the rest re-optimized there.

    Newton steps stop at a bound, so a parameter that the search left on a bound
    (a time-fractional beta at 0.02, a Mueth b at 1) kept the other values the
    search had found, often on a subsample or a surrogate: the maximum of ln L
    with that parameter on its bound was never sought.  Here the parameters on
    a bound are held, the others are minimized (Nelder-Mead from the current
    point, or :func:`minimize_one` where one is left, then Newton), and a Nelder-Mead of every free parameter from that
    point may still leave the bound; the lowest ``nll`` wins.  ``scale`` is the
    number of observations (the optimizer's tolerances are per observation).
    """
    out = newton_refine(nll, minimum, free, bounds)
    if not out.success:
        return out
    held = near_bounds(out.values, free, bounds)
    others = [p for p in free if p not in held]
    if not held or not others:
        return out
    here = {p: v for p, v in out.values.items() if p not in others}
    start = {p: out.values[p] for p in others}
    candidates = [out]
    if len(others) == 1:  # one parameter left (a two-parameter model): Brent, ~1/3 of Nelder-Mead's evaluations
        sub = minimize_one(nll, others[0], here, bounds, start[others[0]], scale=scale)
    else:
        sub = minimize_nll(nll, others, here, bounds, [start], scale=scale, polish=False)
    if sub.success:
        sub = newton_refine(nll, sub, others, bounds)
        candidates.append(sub)
        if _leaves_bound(nll, sub, held, bounds):  # ln L rises into the box: search every parameter again
            whole = minimize_nll(nll, free, {p: v for p, v in out.values.items() if p not in free}, bounds,
                                 [{p: sub.values[p] for p in free}], scale=scale, polish=False)
            if whole.success:
                candidates.append(newton_refine(nll, whole, free, bounds))
    best = min(candidates, key=lambda m: m.nll if np.isfinite(m.nll) else np.inf)
    if best is out:
        return out
    value = nll(best.values)
    return Minimum(dict(best.values), float(value), bool(np.isfinite(value)), out.message, out.n_starts,
                   out.n_converged, out.distinct_optima, near_bounds(best.values, free, bounds))


def _leaves_bound(nll: Callable[[dict], float], minimum: Minimum, held: list[str], bounds: dict) -> bool:
    """Whether moving a held parameter off its bound (by 1e-3 of its span, or of its value for an open
    box) lowers ``nll``: then the bound is no constrained optimum."""
    for p in held:
        low, high = bounds.get(p, (-np.inf, np.inf))
        x = minimum.values[p]
        if low > 0 and high / low > 1e3:  # a scale-like parameter: a relative step
            inward = 1e-3 * x if x - low <= high - x else -1e-3 * x
        else:
            span = (high - low) if np.isfinite(high - low) else max(abs(x), 1.0)
            inward = 1e-3 * span if x - low <= high - x else -1e-3 * span
        if nll({**minimum.values, p: x + inward}) < minimum.nll:
            return True
    return False


def near_bounds(values: dict, free: list[str], bounds: dict, rtol: float = 1e-5) -> list[str]:
    """Free parameters within ``rtol`` of the span of their bounds (in the optimizer's coordinates)."""
    if not free:
        return []
    coords = _Coordinates(free, bounds)
    x = coords.to_internal(values)
    out = []
    for p, xi, lo, hi in zip(free, x, coords.lows, coords.highs):
        span = (hi - lo) if np.isfinite(hi - lo) else max(abs(xi), 1.0)
        if (np.isfinite(lo) and xi - lo <= rtol * span) or (np.isfinite(hi) and hi - xi <= rtol * span):
            out.append(p)
    return out


# ---------------------------------------------------------------------- the surrogate of a costly density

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


def checked_loglik(model: ForceModel, f: np.ndarray, values: dict, surrogate, full_nll, *,
                   exact_only: bool = False) -> tuple[float | None, str]:
    """(-ln L, note) at ``values``: exact where affordable, else the surrogate checked against the exact
    density at a random subset (estimated total error ``n * mean(abs(error)) <= 0.05``); None if it fails the check.

    With ``exact_only`` a density too costly for an exact evaluation of the sample returns
    (None, "not affordable") without the spline checks; (None, "") always means that the
    affordable exact ln L and the surrogate's differ by more than 0.05."""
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
    if exact_only:
        return None, "not affordable"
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


# ---------------------------------------------------------------------- the profiled-scale search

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


# ---------------------------------------------------------------------- the maximum-likelihood driver

#: Above this many forces the multi-start search runs on a random subsample of
#: this size, and only the best point is refined on the full sample.
SUBSAMPLE_SIZE = 3000


def starts_for(model: ForceModel, sample: np.ndarray, free: list[str], fixed: dict) -> list[dict]:
    """The model's starts (:meth:`~granstat.models.ForceModel.starts`) for the ``free`` parameters,
    inside the bounds (the defaults where the model gives none)."""
    starts = []
    for start in model.starts(sample):
        s = {p: start.get(p, model.defaults.get(p, 1.0)) for p in free}
        starts.append(model.clip_to_bounds(s))
    return starts or [model.clip_to_bounds({p: model.defaults.get(p, 1.0) for p in free})]


def _subsample(f: np.ndarray, rng_seed: int) -> np.ndarray:
    """``f``, or a random subsample of :data:`SUBSAMPLE_SIZE` of its forces when it has more."""
    if f.size <= SUBSAMPLE_SIZE:
        return f
    return f[np.random.default_rng(rng_seed).choice(f.size, SUBSAMPLE_SIZE, replace=False)]


#: grid of :func:`scan_minimum` over a parameter's range (the ends excluded), as in :func:`profile_search`
_SCAN_POINTS = 12


def scan_minimum(nll: Callable[[dict], float], name: str, fixed: dict, bounds: dict, *,
                 scale: float = 1.0) -> Minimum | None:
    """Global minimum of ``nll`` over one parameter with finite bounds: a scan, then Brent.

    ``_SCAN_POINTS`` values evenly spaced inside the bounds (in the optimizer's coordinate: log for a
    range over three decades), then a bounded Brent search (``xatol`` 1e-7, that of
    :func:`minimize_nll`) on the two cells around the lowest: about 30 evaluations, where
    Nelder-Mead from each of a model's starts takes about 50 per start.  None where a bound is
    infinite or no scanned value is finite (the caller falls back to :func:`minimize_nll`).
    """
    coords = _Coordinates([name], bounds)
    low, high = float(coords.lows[0]), float(coords.highs[0])
    if not (np.isfinite(low) and np.isfinite(high)) or not high > low:
        return None

    def objective(x):
        value = nll({**fixed, name: float(coords.to_natural(np.array([x]))[0])})
        return value / scale if np.isfinite(value) else _PENALTY

    grid = np.linspace(low, high, _SCAN_POINTS + 2)[1:-1]
    scanned = np.array([objective(x) for x in grid])
    if not np.any(scanned < _PENALTY):
        return None
    i = int(np.argmin(scanned))
    a = grid[i - 1] if i > 0 else low
    b = grid[i + 1] if i < grid.size - 1 else high
    with np.errstate(all="ignore"):
        res = optimize.minimize_scalar(objective, bounds=(a, b), method="bounded", options={"xatol": 1e-7})
    x, value = (float(res.x), float(res.fun)) if res.fun <= scanned[i] else (float(grid[i]), float(scanned[i]))
    values = {**fixed, name: float(coords.to_natural(np.array([x]))[0])}
    span = high - low
    at_bound = [name] if min(x - low, high - x) <= 1e-5 * span else []
    return Minimum(values, value * scale, True, "converged (scan)", grid.size + 1, 1, 0, at_bound)


def minimize_one(nll: Callable[[dict], float], name: str, fixed: dict, bounds: dict, start: float, *,
                 scale: float = 1.0, width: float = 0.1) -> Minimum:
    """Minimum of ``nll`` over one parameter near ``start``: bounded Brent, Nelder-Mead where it cannot tell.

    Brent (``xatol`` 1e-7, that of :func:`minimize_nll`) on ``start`` +- ``width`` in the optimizer's
    coordinate (log for a range over three decades: +-10 %; else ``width`` times max(``|start|``, 0.01)),
    clipped to the bounds: ~10 evaluations where Nelder-Mead from ``start`` takes 27-47 (the
    profile-likelihood points of a time-fractional fit at 1e5 forces, same minimum to 1e-10 in ln L).
    Where Brent ends on an edge of that bracket that is not a bound, the minimum may lie outside:
    :func:`minimize_nll` from ``start`` then decides (the lower of the two wins).
    """
    coords = _Coordinates([name], bounds)
    x0 = float(coords.to_internal({name: start})[0])
    half = width if coords.log[0] else width * max(abs(x0), 1e-2)
    low, high = max(x0 - half, float(coords.lows[0])), min(x0 + half, float(coords.highs[0]))

    def objective(x):
        value = nll({**fixed, name: float(coords.to_natural(np.array([x]))[0])})
        return value / scale if np.isfinite(value) else _PENALTY

    with np.errstate(all="ignore"):
        res = optimize.minimize_scalar(objective, bounds=(low, high), method="bounded", options={"xatol": 1e-7})
    x, value = float(res.x), float(res.fun)
    edge = 1e-5 * (high - low)
    on_edge = (x - low <= edge and low > coords.lows[0]) or (high - x <= edge and high < coords.highs[0])
    if value < _PENALTY and not on_edge:
        return Minimum({**fixed, name: float(coords.to_natural(np.array([x]))[0])}, value * scale, True,
                       "converged (Brent)", 1, 1)
    wide = minimize_nll(nll, [name], fixed, bounds, [{name: start}], scale=scale, polish=False)
    if value < _PENALTY and value * scale < wide.nll:
        return Minimum({**fixed, name: float(coords.to_natural(np.array([x]))[0])}, value * scale, True,
                       "converged (Brent)", 1, 1)
    return wide


def search_maximum(model: ForceModel, f: np.ndarray, free: list[str], fixed: dict,
                   starts: list[dict] | None = None, rng_seed: int = 0,
                   scan: bool = False) -> tuple[Minimum, Any]:
    """Multi-start MLE from the model's starts (or ``starts``); returns (minimum, NLL used for the curvature).

    Closed form where the model has one; for a costly density with a free ``scale`` the
    profile search on the spline surrogate (:func:`~granstat.fitting.optimize.profile_search`);
    otherwise bounded Nelder-Mead from every start, or with ``scan`` and one free parameter a
    scan of its range (:func:`scan_minimum`; the nested mean-one check).  Above
    :data:`SUBSAMPLE_SIZE` forces the search runs on a random subsample (seeded by ``rng_seed``)
    and the best point is refined on the full sample (:func:`~granstat.fitting.optimize.refine_minimum`).
    """
    n = f.size
    bounds = {p: model.bounds.get(p, (-np.inf, np.inf)) for p in free}
    closed = model.closed_form_mle(f) if not fixed or set(fixed) <= set(model.fixed) else None
    full_nll = model.negloglik_factory(f)
    if closed is not None and set(closed) == set(free):
        values = {**fixed, **model.clip_to_bounds(closed)}
        value = full_nll(values)
        return Minimum(values, value, bool(np.isfinite(value)), "closed form", 1, 1), full_nll
    starts = starts or starts_for(model, f, free, fixed)
    if model.expensive and "scale" in free:
        search = profile_search(model, _subsample(f, rng_seed), free, fixed, starts)
        if not search.success:
            return search, full_nll
        surrogate = spline_negloglik(model, f)
        first, note = checked_loglik(model, f, search.values, surrogate, full_nll, exact_only=True)
        if first is None and not note:
            # the surrogate already misses the affordable exact ln L at the search's end (a floor-clipped
            # tail: beta on its bound for heavy-tailed forces): refining on it first, only to find it
            # failing the same check at the end and refine again on the exact likelihood, repeated the work
            refined = refine_minimum(full_nll, search, free, bounds, scale=n)
            refined.nll, refined.exact = full_nll(refined.values), True
            return refined, full_nll
        refined = refine_minimum(surrogate, search, free, bounds, scale=n)
        exact, note = checked_loglik(model, f, refined.values, surrogate, full_nll)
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
    scanned = scan and len(free) == 1 and not (model.expensive and "scale" in free)
    if n > SUBSAMPLE_SIZE:
        sub = _subsample(f, rng_seed)
        search = scan_minimum(model.negloglik_factory(sub), free[0], fixed, bounds, scale=sub.size) if scanned else None
        if search is None:
            search = minimize_nll(model.negloglik_factory(sub), free, fixed, bounds, starts, scale=sub.size,
                                  polish=False)
        refine_nll = spline_negloglik(model, f) if model.expensive and "scale" in free else full_nll
        if not search.success:
            return minimize_nll(refine_nll, free, fixed, bounds, starts, scale=n), refine_nll
        return refine_minimum(refine_nll, search, free, bounds, scale=n), refine_nll
    best = scan_minimum(full_nll, free[0], fixed, bounds, scale=n) if scanned else None
    if best is None:
        best = minimize_nll(full_nll, free, fixed, bounds, starts, scale=n, polish=False)
    return refine_minimum(full_nll, best, free, bounds, scale=n), full_nll


def maximize_likelihood(model: ForceModel, f: np.ndarray, free: list[str], fixed: dict, *,
                        starts: list[dict] | None = None, rng_seed: int = 0,
                        nested: bool = True) -> tuple[Minimum, Callable[[dict], float]]:
    """Multi-start MLE that ends at least as high as the nested mean-one optimum.

    The mean-one version of the model (:func:`granstat.models.mean_one`) is the
    free model on the surface <f> = 1, so the free maximum of ln L can never lie
    below the mean-one maximum.  With ``nested`` the mean-one version is fitted
    too, and where its optimum (mapped to every parameter) has a lower NLL than
    the free search's end point, the free fit restarts from it.  Returns
    (minimum, NLL used for the curvature).

    Parameters
    ----------
    model : ForceModel
        The model; its ``negloglik_factory``, ``starts``, ``closed_form_mle`` and bounds are used.
    f : ndarray
        Normalized forces f > 0 (dimensionless), already checked
        (:func:`~granstat.fitting.sample.prepare_sample`).
    free : list of str
        The parameters to vary.
    fixed : dict
        Values of the other parameters.
    starts : list of dict, optional
        Starts of the search (default: the model's); a bootstrap refit passes the estimate.
    rng_seed : int
        Seed of the subsample of a large sample.
    nested : bool
        Also fit the mean-one version and restart from its optimum where it lies higher.

    Returns
    -------
    minimum : Minimum
        ``values`` (every parameter), ``nll`` = -ln L, ``success``, ``message``, ``at_bound``;
        ``exact`` says whether ``nll`` is the exact likelihood of the full sample.
    nll : callable
        The -ln L (exact or the spline surrogate) for the curvature at the optimum.
    """
    minimum, nll = search_maximum(model, f, free, fixed, starts, rng_seed)
    if nested:
        minimum = _not_below_mean_one(model, f, free, fixed, minimum, nll, rng_seed)
    return minimum, nll


#: ln L by which the mean-one optimum must beat the free search to restart from it
_NESTED_TOLERANCE = 1e-3


def _not_below_mean_one(model: ForceModel, f: np.ndarray, free: list[str], fixed: dict, minimum: Minimum, nll,
                        rng_seed: int) -> Minimum:
    """The free minimum, restarted from the mean-one optimum where that one lies lower (see
    :func:`maximize_likelihood`)."""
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
    # one nested parameter (the two-parameter models): a scan of its range, not Nelder-Mead from each start
    inner, _ = search_maximum(nested, f, nested_free, nested_fixed, rng_seed=rng_seed, scan=True)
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
