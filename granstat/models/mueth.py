"""The Mueth et al. (1998) form, Eq. 14, and its generalization used by Blair et al., Eq. 15.

P(f) = a (1 - b exp(-c f^2)) exp(-d f); Eq. 14 is c = 1, d = beta.  In a
likelihood fit the amplitude follows from normalization,

    a = 1 / Z,  Z = 1/d - b sqrt(pi/(4c)) erfcx(d / (2 sqrt c)),

and is reported as a derived value.  b <= 1 keeps P(f) >= 0 at f = 0.
``paper_curve`` draws the unnormalized form with the paper's own a.
"""

from __future__ import annotations

import math

import numpy as np

from granstat.models import _pdfs
from granstat.models.base import ForceModel

__all__ = ["MuethModel", "MuethGeneralizedModel"]


def _moment_start(f):
    """A start with an exponential tail of the data's slope beyond the mean."""
    tail = f[f > np.mean(f)]
    d = 1.0 / max(np.mean(tail) - np.mean(f), 1e-3) if tail.size > 2 else 1.5
    return float(np.clip(d, 0.05, 50.0))


class MuethGeneralizedModel(ForceModel):
    """P(f) = a (1 - b exp(-c f^2)) exp(-d f), normalized (Eq. 15)."""

    name = "mueth-generalized"
    description = "generalized Mueth form (Blair et al.), normalized"
    equation = "P(f) = a (1 - b exp(-c f^2)) exp(-d f),  a = 1/Z from normalization"
    parameters = ("b", "c", "d")
    bounds = {"b": (-20.0, 1.0), "c": (1e-3, 1e3), "d": (1e-3, 100.0)}
    defaults = {"b": 0.5, "c": 1.0, "d": 1.5}
    density = staticmethod(_pdfs.mueth_generalized)
    log_density = staticmethod(_pdfs.mueth_generalized_logpdf)
    cumulative = staticmethod(_pdfs.mueth_generalized_cdf)
    mean_one_parameter = "d"  # the exponential decay rate: <f> falls as d grows
    #: below 2000 forces the Wald error of d is too small (pull s.d. 1.21-1.32, coverage 89.5-92.5 %)
    #: and profile intervals cover 95.0-96.7 % on the same samples (docs/fitting.md, fit_coverage.py)
    profile_below = 2000

    def _bcd(self, values):
        return values["b"], values["c"], values["d"]

    def initial_guess(self, f):
        return {"b": 0.7, "c": 1.0, "d": _moment_start(f)}

    def starts(self, f):
        d = _moment_start(f)
        return [self.clip_to_bounds(s) for s in (
            {"b": 0.7, "c": 1.0, "d": d},
            {"b": 0.95, "c": 2.0, "d": d},
            {"b": 0.3, "c": 0.5, "d": d},
            {"b": -1.0, "c": 1.0, "d": d},
        )]

    def negloglik_factory(self, f):
        """NLL with sum f precomputed and exp(-c f^2) kept for the last three c (Eq. 14's c = 1: always
        reused; the generalized form: a finite-difference Newton step evaluates c and c +- h only)."""
        sum_f = float(np.sum(f))
        f2 = f * f
        n = f.size
        gauss = {}  # c -> exp(-c f^2), the three last used

        def nll(values):
            b, c, d = self._bcd(values)
            z = _pdfs.mueth_normalization(b, c, d)
            if not z > 0:
                return np.inf
            e = gauss.pop(c, None)
            if e is None:
                e = np.exp(-c * f2)
                if len(gauss) >= 3:
                    del gauss[next(iter(gauss))]  # the least recently used
            gauss[c] = e
            with np.errstate(divide="ignore", invalid="ignore"):
                # 1 - b e <= 0 somewhere (b > 1 out of the bounds): log gives -inf or NaN, the NLL inf
                total = float(-np.sum(np.log(1.0 - b * e)) + d * sum_f + n * np.log(z))
            return total if np.isfinite(total) else np.inf

        return nll

    def sample(self, size, values, rng):
        b, c, d = self._bcd(values)
        if b >= 0:  # rejection from Exp(d): accept with 1 - b exp(-c f^2) <= 1
            out = np.empty(0)
            while out.size < size:
                draw = rng.exponential(1.0 / d, 2 * (size - out.size) + 16)
                keep = rng.uniform(size=draw.size) < 1.0 - b * np.exp(-c * draw * draw)
                out = np.concatenate([out, draw[keep]])
            return out[:size]
        return self.ppf(rng.uniform(size=size), values)

    def tail_index(self, values):
        return math.inf

    def mean_standard(self, values):
        """<f> = [1/d^2 - b (1 - d I(c, d)) / (2 c)] / Z, I(c, d) = int_0^inf exp(-c f^2 - d f) df."""
        b, c, d = self._bcd(values)
        integral = _pdfs.gauss_exp_integral(c, d)
        z = 1.0 / d - b * integral  # _pdfs.mueth_normalization(b, c, d), its I(c, d) not computed twice
        return float((1.0 / d**2 - b * (1.0 - d * integral) / (2.0 * c)) / z)

    def scale_of(self, values):
        return 1.0 / self._bcd(values)[2]

    def derived(self, values):
        b, c, d = self._bcd(values)
        return {"a": float(1.0 / _pdfs.mueth_normalization(b, c, d))}

    def paper_curve(self, f, a=1.0, b=0.5, c=1.0, d=1.5):
        """The paper's unnormalized curve a (1 - b exp(-c f^2)) exp(-d f)."""
        f = np.asarray(f, dtype=np.float64)
        return a * (1.0 - b * np.exp(-c * f * f)) * np.exp(-d * f)


class MuethModel(MuethGeneralizedModel):
    """P(f) = a (1 - b exp(-f^2)) exp(-beta f), normalized (Eq. 14)."""

    name = "mueth"
    description = "Mueth et al. (1998) form, normalized"
    equation = "P(f) = a (1 - b exp(-f^2)) exp(-beta f),  a = 1/Z from normalization"
    parameters = ("b", "beta")
    bounds = {"b": (-20.0, 1.0), "beta": (1e-3, 100.0)}
    defaults = {"b": 0.75, "beta": 1.5}
    density = staticmethod(_pdfs.mueth)
    log_density = staticmethod(_pdfs.mueth_logpdf)
    cumulative = staticmethod(_pdfs.mueth_cdf)
    mean_one_parameter = "beta"
    profile_below = 0  # not inherited from the generalized form: its coverage was not measured

    def _bcd(self, values):
        return values["b"], 1.0, values["beta"]

    def initial_guess(self, f):
        return {"b": 0.7, "beta": _moment_start(f)}

    def starts(self, f):
        d = _moment_start(f)
        return [self.clip_to_bounds(s) for s in ({"b": 0.7, "beta": d}, {"b": 0.95, "beta": d}, {"b": -1.0, "beta": d})]

    def paper_curve(self, f, a=1.0, b=0.75, beta=1.5):
        """The paper's unnormalized curve a (1 - b exp(-f^2)) exp(-beta f)."""
        return super().paper_curve(f, a=a, b=b, c=1.0, d=beta)
