r"""Binned Poisson likelihood of one model on histogram counts: :func:`fit_histogram`.

On the counts O_j of bins [e_j, e_{j+1}) with expectations :math:`E_j = N\,p_j(\theta)`,
:math:`p_j` the model's probability of the bin (:func:`~granstat.fitting.gof.bin_probabilities`)
and N the total count (times a free amplitude A with ``free_amplitude=True``):

.. math:: \ln L = \sum_j [O_j \ln E_j - E_j - \ln O_j!]

This is the likelihood of the counts, not a least-squares fit with sqrt(N) weights.
AIC = 2k - 2 ln L, BIC = k ln n - 2 ln L with n = sum of the counts.
"""

from __future__ import annotations

import math

import numpy as np
from scipy import special as sc

from granstat.errors import InputError
from granstat.fitting import gof
from granstat.fitting.gof import bin_probabilities
from granstat.fitting.optimize import minimize_nll, near_bounds, starts_for
from granstat.fitting.result import FitResult, failed_result, information_criteria
from granstat.fitting.sample import check_intervals, free_and_fixed
from granstat.fitting.uncertainty import finish_fit, intervals_at_optimum
from granstat.models import ForceModel, get as get_model

__all__ = ["fit_histogram"]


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
    sample: np.ndarray | None = None,
) -> FitResult:
    """Fit a model to binned counts with the Poisson likelihood (see the module docstring).

    ``edges`` (n_bins + 1, increasing) and ``counts`` (n_bins, >= 0, need not
    be integers: a published histogram converted with counts = density *
    width * N is accepted).  ``n_total`` is N in E_j = N p_j (default: the
    sum of the counts).  ``free_amplitude=True`` adds a free amplitude A
    (E_j = A N p_j), the paper's convention for the Mueth forms.

    ``sample``: the normalized forces the counts were binned from, where they are known
    (:func:`~granstat.fitting.mle.fit_sample` with ``method="binned"``): the search starts
    from the model's starts for them (else for a pseudo-sample at the bin centres) and KS
    and AD are computed against them (else NaN).
    """
    model = get_model(model)
    check_intervals(intervals)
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
    free, fixed = free_and_fixed(model, fix)
    nobs = int(round(total))
    if total <= 0:
        return failed_result(model, "binned", nobs, free, fixed, "no counts in any bin", likelihood="poisson")
    if np.count_nonzero(counts) < 2:
        return failed_result(model, "binned", nobs, free, fixed,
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

    # starts from a pseudo-sample at the bin centres (not stats.geometric_bin_centres on purpose: with
    # linear bins from 0 every bin, not only the first, takes its arithmetic centre, as the starts always did)
    centres = np.sqrt(edges[:-1] * edges[1:]) if edges[0] > 0 else 0.5 * (edges[:-1] + edges[1:])
    reps = np.maximum(0, np.round(counts / max(counts.max(), 1) * 2000)).astype(int)
    pseudo = np.repeat(centres, reps)
    if pseudo.size < 2:
        pseudo = centres
    starts = [dict(s, **({"amplitude": 1.0} if free_amplitude else {}))
              for s in starts_for(model, sample if sample is not None else pseudo, free, fixed)]
    minimum = minimize_nll(nll, names, fixed, bounds, starts, scale=max(total, 1.0))
    if not minimum.success or not np.isfinite(minimum.nll):
        return failed_result(model, "binned", nobs, free, fixed, minimum.message, likelihood="poisson")
    values = minimum.values
    minimum.at_bound = near_bounds(values, names, bounds)
    loglik = -minimum.nll
    k = len(names)
    aic, bic = information_criteria(loglik, k, total)
    message = minimum.message
    if minimum.at_bound:
        message += f"; at bound: {', '.join(minimum.at_bound)}"
    params = {p: values[p] for p in model.parameters}
    if free_amplitude:
        params["amplitude"] = values["amplitude"]
    result = FitResult(
        model.name, "binned", params, {p: (math.nan if p in names else None) for p in params},
        tuple(names), nobs, loglik=loglik, aic=aic, bic=bic,
        success=True, message=message, likelihood="poisson",
        info={"n_starts": minimum.n_starts, "at_bound": list(minimum.at_bound), "bins": int(counts.size),
              "n_total": n_total, "free_amplitude": free_amplitude},
    )

    # chi2 with the fitted expectations (amplitude included)
    shape = {p: values[p] for p in model.parameters}
    result = finish_fit(model, result, np.sort(sample) if sample is not None else None, None, None, n_total,
                        nll, confidence)
    expected = values.get("amplitude", 1.0) * n_total * bin_probabilities(model, shape, edges)
    result.chi2, result.redchi, result.nfree = gof.pearson_chi2(counts, expected, k)
    if free_amplitude:
        derived = model.derived(shape)
        if "a" in derived:
            result.derived["a"] = derived["a"] * values["amplitude"]
    extra = {"amplitude": bounds["amplitude"]} if free_amplitude else None  # no parameter of the model
    return intervals_at_optimum(model, result, minimum.at_bound, nll, fixed, intervals, nobs, extra_bounds=extra)
