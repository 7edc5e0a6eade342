"""The finish of a fit at its optimum: standard errors (inverse Hessian), the delta method for
derived values, Wald intervals and the goodness-of-fit statistics (chi2, KS, AD)."""

from __future__ import annotations

import math

import numpy as np
from scipy import stats as st

from granstat.errors import InputError
from granstat.fitting import gof
from granstat.fitting.optimize import hessian_stderr
from granstat.fitting.probabilities import expected_counts
from granstat.fitting.result import FitResult
from granstat.models import ForceModel

__all__ = ["derived_values", "finish_fit"]


def derived_values(model: ForceModel, values: dict) -> dict[str, float]:
    """The model's derived values plus ``mean``, the mean of f the fitted law implies (``inf`` where its
    tail makes it diverge, NaN where the values leave the bounds)."""
    out = {k: float(v) for k, v in model.derived(values).items()}
    try:
        out["mean"] = float(model.mean(values))
    except InputError:
        out["mean"] = math.nan
    return out


def finish_fit(model: ForceModel, result: FitResult, sample_sorted: np.ndarray | None, edges, counts, n_total,
               nll_for_curvature, confidence: float) -> FitResult:
    r"""Standard errors, derived values, chi2, KS, AD and Wald intervals of a fit at its optimum (in place).

    Covariance C = H^{-1}, H the numerical Hessian of -ln L (``nll_for_curvature``) at the optimum
    in the free parameters; stderr_p = sqrt(C_pp); Wald interval x_p -/+ z stderr_p with
    z = Phi^{-1}((1 + confidence)/2).  Derived values g (the model's, and the implied mean) get the
    delta-method error sqrt(grad g^T C grad g).  chi2 needs ``edges`` and ``counts`` (Pearson, with
    the expected counts of ``n_total`` forces); KS and AD need the sorted sample.
    """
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
        expected = expected_counts(model, values, edges, n_total)
        result.chi2, result.redchi, result.nfree = gof.pearson_chi2(counts, expected, len(free))
    if sample_sorted is not None and sample_sorted.size:
        cdf = model.cdf(sample_sorted, values)
        sf = model.sf(sample_sorted, values)
        result.ks_stat = gof.ks_statistic(cdf)
        result.ad_stat = gof.ad_statistic(cdf, sf)
    result.message = "; ".join(dict.fromkeys(m for m in notes if m))
    return result

