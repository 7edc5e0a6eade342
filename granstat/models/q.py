"""The Coppersmith q-model, Eq. 13: P(f) = k^k / Gamma(k) f^(k-1) exp(-k f).

A gamma law of shape k and rate k (mean 1, variance 1/k) for real k > 0;
the paper uses k = 3 (``q-k3``).  The likelihood depends on the data only
through <f> and <ln f>, so the fit is a one-dimensional search.
"""

from __future__ import annotations

import math

import numpy as np
from scipy import special as sc

from granstat.models import _pdfs
from granstat.models.base import ForceModel

__all__ = ["QModel", "QModelK3"]


class QModel(ForceModel):
    """q-model with real k > 0 (gamma law with shape k and rate k)."""

    name = "q"
    description = "Coppersmith q-model, real k (the paper: k = 3)"
    equation = "P(f) = k^k / Gamma(k) f^(k-1) exp(-k f)"
    parameters = ("k",)
    bounds = {"k": (0.05, 500.0)}
    defaults = {"k": 3.0}
    density = staticmethod(_pdfs.q_model)
    log_density = staticmethod(_pdfs.q_model_logpdf)
    cumulative = staticmethod(_pdfs.q_model_cdf)
    quantile = staticmethod(_pdfs.q_model_ppf)
    mean_is_one = True  # a gamma law of shape k and rate k

    def initial_guess(self, f):
        # moments of the gamma law with mean 1: var = 1/k (on the data's own scale)
        mean = np.mean(f)
        var = np.var(f) / mean**2 if mean > 0 else 1.0
        return {"k": float(1.0 / var) if var > 0 else 500.0}

    def negloglik_factory(self, f):
        """NLL(k) from the sufficient statistics n, sum f, sum ln f (f > 0)."""
        n = f.size
        sum_f = float(np.sum(f))
        with np.errstate(divide="ignore"):
            sum_log = float(np.sum(np.log(f)))

        def nll(values):
            k = values["k"]
            value = -(n * (k * np.log(k) - sc.gammaln(k)) + (k - 1.0) * sum_log - k * sum_f)
            return value if np.isfinite(value) else np.inf

        return nll

    def sample(self, size, values, rng):
        k = values["k"]
        return rng.gamma(k, 1.0 / k, size)

    def tail_index(self, values):
        return math.inf

    def mean_standard(self, values):
        """<f> = 1 for every k (a gamma law of shape k and rate k)."""
        return 1.0

    def derived(self, values):
        return {"variance": 1.0 / values["k"]}


class QModelK3(QModel):
    """The paper's q-model, k = 3 fixed: P(f) = 27/2 f^2 exp(-3 f)."""

    name = "q-k3"
    description = "Coppersmith q-model with the paper's k = 3 (no free parameter)"
    equation = "P(f) = (27/2) f^2 exp(-3 f)"
    fixed = {"k": 3.0}
