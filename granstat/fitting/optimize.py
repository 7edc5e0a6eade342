"""Bounded multi-start minimization of a negative log-likelihood and its curvature.

The free parameters are moved to a better-conditioned coordinate (log for
a positive parameter whose bounds span more than three decades, the
parameter itself otherwise) and minimized with bounded Nelder-Mead from
every start of the model (derivative-free: robust where the likelihood is
flat, multimodal or has a narrow peak), then refined by Newton steps on the
numerical Hessian (:func:`newton_refine`).  Standard errors come from the
inverse of the numerical Hessian of the NLL in the natural parameters
(central differences).  Nothing here knows a model's equations.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np
from scipy import optimize

__all__ = ["Minimum", "gradient_hessian", "hessian_stderr", "minimize_nll", "near_bounds", "newton_refine",
           "refine_minimum"]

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
                     steps: np.ndarray) -> tuple[float, np.ndarray, np.ndarray]:
    r"""(f(x0), gradient, Hessian) of ``at`` by central differences with ``steps`` h_i.

    g_i = [f(x + h_i e_i) - f(x - h_i e_i)] / (2 h_i),
    H_ii = [f(x + h_i e_i) - 2 f(x) + f(x - h_i e_i)] / h_i^2,
    H_ij = [f(x + h_i e_i + h_j e_j) - f(x + h_i e_i - h_j e_j) - f(x - h_i e_i + h_j e_j)
    + f(x - h_i e_i - h_j e_j)] / (4 h_i h_j): 2k^2 + 1 evaluations.
    """
    k = x0.size
    f0 = at(x0)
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
        f0, grad, hess = gradient_hessian(at, x, steps)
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
    point, then Newton), and a Nelder-Mead of every free parameter from that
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
