r"""Confidence intervals that respect the bounds: profile likelihood and transformed Wald.

* Profile: the interval of a parameter p is where
  :math:`\min_{\theta_{-p}} [-\ln L(p, \theta_{-p})] - (-\ln L_{max}) \le \chi^2_1(c)/2`,
  the other parameters re-optimized at each p; searched within the bounds, so it
  ends at a bound where the data allow every value up to it.
* Transformed Wald: the Wald interval in y = logit((x - low)/(high - low)) (or the log
  of the distance to one finite bound), mapped back, so it lies within the bounds.

:func:`bounded_intervals` picks them per parameter (a Wald interval that crosses a
bound, or an estimate on one); :func:`intervals_at_optimum` is the step every fit ends with.
"""

from __future__ import annotations

import math

import numpy as np
from scipy import stats as st

from granstat.fitting.optimize import minimize_nll
from granstat.fitting.result import FitResult
from granstat.models import ForceModel

__all__ = ["WithBounds", "bounded_intervals", "interval_method", "intervals_at_optimum", "profile_intervals",
           "transformed_wald"]


def profile_intervals(model: ForceModel, result: FitResult, nll, fixed: dict,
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


class WithBounds:
    """A model seen with extra bounds (the binned fit's free amplitude)."""

    def __init__(self, model: ForceModel, bounds: dict):
        self.model, self.bounds = model, bounds

    def __getattr__(self, name):
        return getattr(self.model, name)


def interval_method(model: ForceModel, intervals: str, n: int) -> str:
    """``"wald"`` or ``"profile"``: as asked, or (``"auto"``) the model's choice for n forces
    (:meth:`~granstat.models.ForceModel.interval_method`, from the coverage study)."""
    if intervals == "auto":
        return model.interval_method(n)
    return intervals


def transformed_wald(model: ForceModel, result: FitResult, names: list[str]) -> None:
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


def bounded_intervals(model: ForceModel, result: FitResult, nll, fixed: dict, intervals: str) -> None:
    """Make every interval respect the bounds: profile intervals for all parameters
    (``intervals="profile"``) or for those whose Wald interval crosses a bound or whose estimate sits
    on one; then clip to the bounds (a profile endpoint never leaves them; this guards the rest)."""
    free = list(result.free)
    if intervals == "profile":
        profile_intervals(model, result, nll, fixed)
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
            transformed_wald(model, result, crossing)
        elif crossing:
            profile_intervals(model, result, nll, fixed, only=crossing)
    for p in free:
        low, high = model.bounds.get(p, (-np.inf, np.inf))
        if p in result.ci_low and np.isfinite(result.ci_low[p]):
            result.ci_low[p] = float(min(max(result.ci_low[p], low), high))
        if p in result.ci_high and np.isfinite(result.ci_high[p]):
            result.ci_high[p] = float(min(max(result.ci_high[p], low), high))



def intervals_at_optimum(model: ForceModel, result: FitResult, at_bound: list[str], nll, fixed: dict,
                         intervals: str, n: int, extra_bounds: dict | None = None) -> FitResult:
    """The tail shared by the sample and the histogram fits: no standard error or Wald interval
    for a parameter on a bound, then every interval made to respect the bounds
    (:func:`bounded_intervals`, with :func:`interval_method` for n observations).

    ``extra_bounds``: bounds of parameters that are no parameters of the model (the binned
    fit's free amplitude).  Returns ``result`` (changed in place).
    """
    for p in at_bound:
        result.stderr[p] = math.nan
        result.ci_low[p] = result.ci_high[p] = math.nan
    seen = WithBounds(model, dict(model.bounds, **extra_bounds)) if extra_bounds else model
    bounded_intervals(seen, result, nll, fixed, interval_method(model, intervals, n))
    return result
