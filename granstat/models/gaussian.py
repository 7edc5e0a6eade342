"""The Gaussian (half-normal) model: the alpha = 2, beta = 1 member of the fractional family.

P(f) = exp(-(f/s)^2 / 4) / (s sqrt(pi)), f >= 0, with s = sqrt(D z); the
paper's Fig. 2a curve (D = z = 1) is half of this density (the symmetric G
on f >= 0).  Maximum likelihood is closed form: s^2 = <f^2> / 2.
"""

from __future__ import annotations

import math

import numpy as np

from granstat.models import _pdfs
from granstat.models.base import ForceModel

__all__ = ["GaussianModel"]


class GaussianModel(ForceModel):
    """Half-normal density with the fractional family's scale (alpha = 2, beta = 1)."""

    name = "gaussian"
    description = "Gaussian (half-normal): the alpha = 2, beta = 1 fractional solution"
    equation = "P(f) = exp(-(f/s)^2/4) / (s sqrt(pi)),  s = sqrt(D z)"
    parameters = ("scale",)
    bounds = {"scale": (1e-6, 1e6)}
    defaults = {"scale": 1.0}
    density = staticmethod(_pdfs.gaussian)
    log_density = staticmethod(_pdfs.gaussian_logpdf)
    cumulative = staticmethod(_pdfs.gaussian_cdf)
    quantile = staticmethod(_pdfs.gaussian_ppf)

    def initial_guess(self, f):
        return {"scale": float(np.sqrt(np.mean(np.square(f)) / 2.0))}

    def closed_form_mle(self, f):
        """Maximum-likelihood scale: s = sqrt(<f^2> / 2)."""
        return self.initial_guess(f)

    def sample(self, size, values, rng):
        return np.abs(rng.normal(0.0, np.sqrt(2.0) * values["scale"], size))

    def tail_index(self, values):
        return math.inf

    def mean_standard(self, values):
        """<f> = 2 s / sqrt(pi)."""
        return 2.0 * values["scale"] / math.sqrt(math.pi)

    def derived(self, values):
        return {"D": values["scale"] ** 2, "alpha": 2.0, "beta": 1.0}

    def paper_curve(self, f, D=1.0, z=1.0):
        """The paper's curve: G(f) = exp(-f^2/(4 D z)) / (2 sqrt(pi D z)), integrating to 1/2 on f >= 0."""
        return 0.5 * _pdfs.gaussian(f, np.sqrt(D * z))
