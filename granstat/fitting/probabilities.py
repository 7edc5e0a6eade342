r"""Probabilities of bins under a model: p_j = \int_{e_j}^{e_{j+1}} P(f)\,df and E_j = N p_j."""

from __future__ import annotations

import numpy as np

from granstat.models import ForceModel

__all__ = ["bin_probabilities", "expected_counts"]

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

