"""Exponential and stretched-exponential laws: the forms P(f) is commonly compared against.

Exponential: P(f) = exp(-f/s) / s (closed-form MLE s = <f>).
Stretched exponential: P(f) = beta / (s Gamma(1/beta)) exp(-(f/s)^beta); for a
given beta the MLE scale is s = (beta <f^beta>)^(1/beta), so the fit
profiles it out and searches beta alone.
"""

from __future__ import annotations

import math

import numpy as np
from scipy import special as sc

from granstat.models import _pdfs
from granstat.models.base import ForceModel

__all__ = ["ExponentialModel", "StretchedExponentialModel"]


class ExponentialModel(ForceModel):
    """P(f) = exp(-f/s) / s."""

    name = "exponential"
    description = "exponential law"
    equation = "P(f) = exp(-f/s) / s"
    parameters = ("scale",)
    bounds = {"scale": (1e-6, 1e6)}
    defaults = {"scale": 1.0}
    density = staticmethod(_pdfs.exponential)
    log_density = staticmethod(_pdfs.exponential_logpdf)
    cumulative = staticmethod(_pdfs.exponential_cdf)
    quantile = staticmethod(_pdfs.exponential_ppf)

    def initial_guess(self, f):
        return {"scale": float(np.mean(f))}

    def closed_form_mle(self, f):
        """Maximum-likelihood scale: s = <f>."""
        return self.initial_guess(f)

    def sample(self, size, values, rng):
        return rng.exponential(values["scale"], size)

    def tail_index(self, values):
        return math.inf

    def mean_standard(self, values):
        return values["scale"]


class StretchedExponentialModel(ForceModel):
    """P(f) = beta / (s Gamma(1/beta)) exp(-(f/s)^beta) (generalized gamma with d = p)."""

    name = "stretched-exponential"
    description = "stretched (or compressed) exponential law"
    equation = "P(f) = beta / (s Gamma(1/beta)) exp(-(f/s)^beta)"
    parameters = ("beta", "scale")
    bounds = {"beta": (0.05, 20.0), "scale": (1e-6, 1e6)}
    defaults = {"beta": 1.0, "scale": 1.0}
    density = staticmethod(_pdfs.stretched_exponential)
    log_density = staticmethod(_pdfs.stretched_exponential_logpdf)
    cumulative = staticmethod(_pdfs.stretched_exponential_cdf)
    quantile = staticmethod(_pdfs.stretched_exponential_ppf)

    def initial_guess(self, f):
        # match the coefficient of variation: CV^2 = Gamma(1/b) Gamma(3/b) / Gamma(2/b)^2 - 1
        cv2 = np.var(f) / np.mean(f) ** 2
        grid = np.linspace(0.1, 10.0, 400)
        model_cv2 = np.exp(sc.gammaln(1 / grid) + sc.gammaln(3 / grid) - 2 * sc.gammaln(2 / grid)) - 1
        beta = float(grid[np.argmin(np.abs(model_cv2 - cv2))])
        return {"beta": beta, "scale": self.profile_scale(f, beta)}

    @staticmethod
    def profile_scale(f, beta):
        """Maximum-likelihood scale at fixed beta: s = (beta <f^beta>)^(1/beta)."""
        return float((beta * np.mean(np.power(f, beta))) ** (1.0 / beta))

    def sample(self, size, values, rng):
        beta, scale = values["beta"], values["scale"]
        return scale * rng.gamma(1.0 / beta, 1.0, size) ** (1.0 / beta)

    def tail_index(self, values):
        return math.inf

    def mean_standard(self, values):
        """<f> = s Gamma(2/beta) / Gamma(1/beta)."""
        b, s = values["beta"], values["scale"]
        return float(s * np.exp(sc.gammaln(2 / b) - sc.gammaln(1 / b)))
