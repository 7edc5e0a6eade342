r"""Goodness-of-fit statistics, computed by granstat from a fitted model, and the bins' probabilities.

For a sample x_(1) <= ... <= x_(n) and a model CDF F:

* Kolmogorov-Smirnov: D = max_i max(i/n - F(x_(i)), F(x_(i)) - (i-1)/n).
* Anderson-Darling: A^2 = -n - (1/n) sum_i (2i - 1) [ln F(x_(i)) + ln(1 - F(x_(n+1-i)))],
  with 1 - F taken from the model's survival function (no cancellation in the tail).
* Pearson chi-square on the binned estimate P(f): chi2 = sum_i (O_i - E_i)^2 / E_i over
  the bins with E_i > 0, where O_i are the counts of :func:`granstat.stats.force_distribution`
  and E_i = N p_i, N the number of forces and p_i = \int_{e_i}^{e_{i+1}} P(f)\,df the
  probability of bin i under the model (:func:`bin_probabilities`, :func:`expected_counts`);
  the reduced chi-square is chi2 / nfree, nfree = n_bins - k (lmfit's names), k the number
  of free parameters.

P-values with fitted parameters are *not* the textbook ones (the parameters
were fitted to the same data): granstat only reports them from a parametric
bootstrap (:func:`granstat.fitting.uncertainty.parametric_bootstrap`), and NaN otherwise.
"""

from __future__ import annotations

import numpy as np

from granstat.models import ForceModel

__all__ = ["ks_statistic", "ad_statistic", "pearson_chi2", "pool_bins", "bin_probabilities", "expected_counts"]


# ---------------------------------------------------------------------- the statistics

def ks_statistic(cdf_sorted: np.ndarray) -> float:
    """Kolmogorov-Smirnov statistic from the model CDF at the sorted sample."""
    n = cdf_sorted.size
    if n == 0:
        return float("nan")
    i = np.arange(1, n + 1)
    return float(max(np.max(i / n - cdf_sorted), np.max(cdf_sorted - (i - 1) / n)))


def ad_statistic(cdf_sorted: np.ndarray, sf_sorted: np.ndarray) -> float:
    """Anderson-Darling A^2 from the model CDF and survival function at the sorted sample."""
    n = cdf_sorted.size
    if n == 0:
        return float("nan")
    tiny = 1e-300
    log_cdf = np.log(np.maximum(cdf_sorted, tiny))
    log_sf = np.log(np.maximum(sf_sorted, tiny))[::-1]
    i = np.arange(1, n + 1)
    return float(-n - np.sum((2 * i - 1) * (log_cdf + log_sf)) / n)


def pool_bins(observed: np.ndarray, expected: np.ndarray, minimum: float = 5.0) -> tuple[np.ndarray, np.ndarray]:
    """Merge adjacent bins (left to right) until each group expects at least ``minimum`` counts.

    A trailing group short of ``minimum`` joins the group before it.  This is
    the usual condition for the chi-square approximation; it also keeps
    far-tail bins where the model expects ~0 counts from dominating chi2.
    """
    groups_o, groups_e = [], []
    acc_o = acc_e = 0.0
    for o, e in zip(observed, expected):
        acc_o += o
        acc_e += e
        if acc_e >= minimum:
            groups_o.append(acc_o)
            groups_e.append(acc_e)
            acc_o = acc_e = 0.0
    if acc_e > 0 or acc_o > 0:
        if groups_e:
            groups_o[-1] += acc_o
            groups_e[-1] += acc_e
        else:
            groups_o.append(acc_o)
            groups_e.append(acc_e)
    return np.array(groups_o), np.array(groups_e)


def pearson_chi2(observed: np.ndarray, expected: np.ndarray, n_free: int, *, minimum: float = 5.0
                 ) -> tuple[float, float, int]:
    """(chi2, reduced chi2, degrees of freedom) after pooling bins to expectations >= ``minimum``.

    dof = number of pooled bins - n_free; chi2 is inf where a pooled bin
    with observations has zero expectation.
    """
    observed, expected = pool_bins(np.asarray(observed, dtype=float), np.asarray(expected, dtype=float), minimum)
    use = expected > 0
    chi2 = float(np.sum((observed[use] - expected[use]) ** 2 / expected[use]))
    if np.any(~use & (observed > 0)):
        chi2 = float("inf")
    dof = int(expected.size) - int(n_free)
    return chi2, (chi2 / dof if dof > 0 else float("nan")), dof


# ---------------------------------------------------------------------- probabilities of bins under a model

_GL_NODES, _GL_WEIGHTS = np.polynomial.legendre.leggauss(10)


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


def expected_counts(model: ForceModel, values: dict, edges: np.ndarray, n_total: float) -> np.ndarray:
    """E_j = N p_j: the expected count of each bin for N = ``n_total`` forces."""
    return n_total * bin_probabilities(model, values, edges)
