"""Parametric bootstrap: goodness-of-fit p-values and parameter intervals with fitted parameters.

For a model fitted to n forces with parameters theta_hat, each of B
replicates draws n forces from the model at theta_hat, refits the model by
the same maximum likelihood and recomputes the KS and Anderson-Darling
statistics.  The p-values are (1 + #{T_b >= T}) / (B + 1) (the
``scipy.stats.goodness_of_fit`` recipe: valid with fitted parameters, unlike
the textbook KS p-value), and the ``confidence`` percentile interval of the
refitted parameters is the bootstrap confidence interval.
"""

from __future__ import annotations


import numpy as np

from granstat.errors import InputError
from granstat.fitting import gof
from granstat.fitting.maximize import maximize_likelihood
from granstat.fitting.result import FitResult
from granstat.models import ForceModel

__all__ = ["parametric_bootstrap"]


def parametric_bootstrap(model: ForceModel, result: FitResult, n_replicates: int, *,
                         seed=None, confidence: float | None = None, on_replicate=None) -> FitResult:
    """Add bootstrap ``ks_pvalue``, ``ad_pvalue`` and percentile intervals to an MLE ``result`` (in place).

    ``on_replicate``, if given, is called with no argument after each replicate (a progress bar's update).
    """
    if isinstance(n_replicates, bool) or int(n_replicates) != n_replicates or n_replicates < 2:
        raise InputError(f"bootstrap must be an integer >= 2 (or 0), got {n_replicates!r}", parameter="bootstrap")
    if not result.success or result.method != "mle":
        return result
    confidence = result.confidence if confidence is None else confidence
    rng = np.random.default_rng(seed)
    free = list(result.free)
    fixed = {p: v for p, v in result.params.items() if p not in free}
    start = {p: result.params[p] for p in free}
    n = result.nobs
    ks, ad = [], []
    draws = {p: [] for p in free}
    failures = 0
    for b in range(int(n_replicates)):
        if on_replicate is not None and b:
            on_replicate()
        sample = model.rvs(n, result.params, seed=rng)
        sample = sample[sample > 0]  # a continuous law: exact zeros only from underflow
        if free:
            # from the estimate, without the nested mean-one fit (it would multiply the cost of a replicate
            # of the generalized Mueth form by five; a replicate starts next to its own maximum)
            minimum, _ = maximize_likelihood(model, sample, free, fixed, starts=[start], rng_seed=b, nested=False)
            if not minimum.success or not np.isfinite(minimum.nll):
                failures += 1
                continue
            values = minimum.values
        else:
            values = dict(result.params)
        x = np.sort(sample)
        cdf, sf = model.cdf(x, values), model.sf(x, values)
        ks.append(gof.ks_statistic(cdf))
        ad.append(gof.ad_statistic(cdf, sf))
        for p in free:
            draws[p].append(values[p])
    if on_replicate is not None:
        on_replicate()
    done = len(ks)
    if done < 2:
        result.message += f"; bootstrap: {failures} of {n_replicates} refits failed"
        return result
    ks, ad = np.array(ks), np.array(ad)
    result.ks_pvalue = float((1 + np.sum(ks >= result.ks_stat)) / (done + 1))
    result.ad_pvalue = float((1 + np.sum(ad >= result.ad_stat)) / (done + 1))
    tail = (1 - confidence) / 2
    for p in free:
        low, high = np.quantile(draws[p], [tail, 1 - tail])
        result.ci_low[p], result.ci_high[p] = float(low), float(high)
    result.ci_method = "bootstrap"
    result.confidence = confidence
    result.info["bootstrap"] = int(done)
    if failures:
        result.message += f"; bootstrap: {failures} of {n_replicates} refits failed and were left out"
    return result
