r"""Unbinned maximum likelihood of one model on one sample of normalized forces: :func:`fit_sample`.

ln L = \sum_i \ln P(f_i; \theta) on the normalized forces f_1..f_n (dimensionless);
AIC = 2k - 2 ln L, BIC = k ln n - 2 ln L with k free parameters and n forces
(:func:`granstat.fitting.result.information_criteria`).  ``method="binned"`` hands the
sample's histogram to :func:`granstat.fitting.binned.fit_histogram`.

Standard errors are the square roots of the diagonal of the inverse Hessian of -ln L at
the optimum; intervals are Wald, profile likelihood or transformed Wald so that every
interval respects the bounds (:mod:`granstat.fitting.uncertainty`).  A fit that cannot be
trusted says so: ``success = False`` with a ``message`` (too few forces, all forces equal,
a likelihood that is zero at every start, an optimizer that failed); a fit whose optimum
lies on a bound succeeds but says which parameter is there and reports no standard error
for it.
"""

from __future__ import annotations

import math

import numpy as np

from granstat.errors import InputError
from granstat.fitting.binned import fit_histogram
from granstat.fitting.optimize import maximize_likelihood, near_bounds
from granstat.fitting.result import FitResult, failed_result, information_criteria
from granstat.fitting.sample import check_intervals, degenerate_reason, free_and_fixed, prepare_sample
from granstat.fitting.uncertainty import finish_fit, intervals_at_optimum
from granstat.models import ForceModel, get as get_model
from granstat.stats import bin_edges

__all__ = ["fit_sample"]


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
    model = get_model(model)
    if method not in ("mle", "binned"):
        raise InputError(f"method must be 'mle' or 'binned', got {method!r}", parameter="method")
    check_intervals(intervals)
    if not 0 < confidence < 1:
        raise InputError(f"confidence must be in (0, 1), got {confidence}", parameter="confidence")
    f, n_zero = prepare_sample(forces, zeros=zeros)
    free, fixed = free_and_fixed(model, fix)
    reason = degenerate_reason(f, min_forces)
    if reason:
        return failed_result(model, method, f.size, free, fixed, reason, n_zero=n_zero)
    # the bins of granstat.stats.force_distribution (same edges, same counts), without the Dataset
    edges = bin_edges(f, bins, spacing)
    counts = np.histogram(f, bins=edges)[0].astype(np.float64)
    if method == "binned":
        result = fit_histogram(model, edges, counts, n_total=f.size, fix=fix, confidence=confidence,
                               sample=f, intervals=intervals)
        result.n_zero = n_zero
        return result
    minimum, curvature_nll = maximize_likelihood(model, f, free, fixed, rng_seed=seed)
    if not minimum.success or not np.isfinite(minimum.nll):
        reason = minimum.message
        if n_zero and zeros == "keep":
            reason += f" (the sample has {n_zero} zero forces, where this density may vanish)"
        return failed_result(model, method, f.size, free, fixed, reason, n_zero=n_zero)
    values = minimum.values
    minimum.at_bound = near_bounds(values, free, {p: model.bounds.get(p, (-np.inf, np.inf)) for p in free})
    exact_nll = minimum.nll if minimum.exact else model.negloglik_factory(f)(values)
    if not np.isfinite(exact_nll):
        return failed_result(model, method, f.size, free, fixed, "the likelihood at the optimum is not finite",
                       n_zero=n_zero)
    loglik = -exact_nll
    n = f.size
    aic, bic = information_criteria(loglik, len(free), n)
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
        tuple(free), n, loglik=loglik, aic=aic, bic=bic,
        success=True, message=message, n_zero=n_zero, likelihood="unbinned",
        info={"n_starts": minimum.n_starts, "distinct_optima": minimum.distinct_optima,
              "at_bound": list(minimum.at_bound), "bins": int(counts.size), "spacing": spacing},
    )
    result = finish_fit(model, result, np.sort(f), edges, counts, f.size, curvature_nll, confidence)
    return intervals_at_optimum(model, result, minimum.at_bound, curvature_nll, fixed, intervals, n)

