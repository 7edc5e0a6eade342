"""The fractional-diffusion models of the paper (Eqs. 4-12), folded onto f >= 0.

* ``time-fractional`` (alpha = 2, 0 < beta < 2): P(f) = M_nu(f/s) / s, nu = beta/2,
  s = sqrt(D) z^(beta/2) (Eqs. 5-8).
* ``neutral-fractional`` (alpha = beta): P(f) = 2 K(f/s, alpha) / s, s = D^(1/alpha) z
  (Eqs. 9-11); closed-form CDF and quantile.
* ``space-time-fractional`` (alpha, beta): P(f) = 2 G(f/s; alpha, beta) / s,
  s = (D z^beta)^(1/alpha).

Only D z^beta enters one snapshot's curve, so each model is parameterized by
its shape orders and a ``scale``; the paper's D with z = 1 is reported as the
derived value D = scale^alpha.  ``paper_curve(f, ..., D=1, z=1)`` draws the
paper's symmetric, unnormalized curve G (integral 1/2 on f >= 0).

Samplers (no numerical inversion needed):

* time-fractional: X = s (W / A(U))^(1 - nu), nu = beta/2, U ~ U(0, 1),
  W ~ Exp(1), Kanter's representation of the one-sided stable law S_nu,
  since M_nu is the law of S_nu^(-nu) (moments n!/Gamma(nu n + 1));
* neutral: the closed-form quantile;
* space-time, beta <= alpha: the Mellin convolution of the Green function
  (Mainardi, Luchko and Pagnini 2001), X = s R ``|Y|`` with R ~ M_(beta/alpha)
  and ``|Y|`` folded neutral of order alpha; alpha < beta <= 1: the
  subordination X = s tau^(1/alpha) ``|S_alpha|`` with tau ~ M_beta and S_alpha
  symmetric alpha-stable, E exp(i k S) = exp(-``|k|^alpha``) (Chambers,
  Mallows and Stuck).
"""

from __future__ import annotations

import functools
import math

import numpy as np
from scipy import special as sc

from granstat import special
from granstat.models import _pdfs
from granstat.models.base import ForceModel

__all__ = ["TimeFractionalModel", "NeutralFractionalModel", "SpaceTimeFractionalModel", "mwright_variates"]


def mwright_variates(nu: float, size: int, rng: np.random.Generator) -> np.ndarray:
    """Variates with density M_nu(x) on x >= 0, 0 < nu < 1: X = S^(-nu), S one-sided nu-stable.

    Kanter: S = (A(U)/W)^((1-nu)/nu), A(u) = [sin(nu pi u)/sin(pi u)]^(1/(1-nu)) sin((1-nu) pi u)/sin(nu pi u),
    so X = (W / A(U))^(1 - nu), U ~ U(0, 1), W ~ Exp(1).
    """
    u = rng.uniform(size=size)
    w = rng.exponential(size=size)
    log_a = (np.log(np.sin(nu * np.pi * u)) - np.log(np.sin(np.pi * u))) / (1.0 - nu) + np.log(
        np.sin((1.0 - nu) * np.pi * u)) - np.log(np.sin(nu * np.pi * u))
    return np.exp((1.0 - nu) * (np.log(w) - log_a))


def symmetric_stable_variates(alpha: float, size: int, rng: np.random.Generator) -> np.ndarray:
    """Symmetric alpha-stable variates, E exp(i k S) = exp(-|k|^alpha) (Chambers-Mallows-Stuck)."""
    v = rng.uniform(-0.5 * np.pi, 0.5 * np.pi, size)
    w = rng.exponential(size=size)
    if alpha == 2.0:
        return rng.normal(0.0, math.sqrt(2.0), size)
    return np.sin(alpha * v) / np.cos(v) ** (1.0 / alpha) * (np.cos((1.0 - alpha) * v) / w) ** ((1.0 - alpha) / alpha)


def _quantile_ratio_grid(ppf, shapes):
    """q90/q50 of a standardized law over ``shapes`` (for data-driven shape guesses)."""
    return np.array([ppf(0.9, s) / ppf(0.5, s) for s in shapes])


@functools.lru_cache(maxsize=1)
def _neutral_ratio_grid() -> np.ndarray:
    """q90/q50 of the standard neutral law at alpha = linspace(0.1, 1.99, 64) (fixed: computed once)."""
    grid = _quantile_ratio_grid(lambda q, alpha: float(_pdfs.neutral_fractional_ppf(q, alpha, 1.0)),
                                np.linspace(0.1, 1.99, 64))
    grid.setflags(write=False)
    return grid


class TimeFractionalModel(ForceModel):
    """Time-fractional solution (alpha = 2): P(f) = M_{beta/2}(f/s) / s."""

    name = "time-fractional"
    description = "time-fractional diffusion (alpha = 2), M-Wright function"
    equation = "P(f) = M_nu(f/s) / s,  nu = beta/2,  s = sqrt(D) z^(beta/2)"
    parameters = ("beta", "scale")
    bounds = {"beta": (0.02, 1.98), "scale": (1e-6, 1e6)}
    defaults = {"beta": 1.0, "scale": 1.0}
    expensive = True
    density = staticmethod(_pdfs.time_fractional)
    log_density = staticmethod(_pdfs.time_fractional_logpdf)

    def initial_guess(self, f):
        # coefficient of variation of M_nu: CV^2 = 2 Gamma(nu+1)^2 / Gamma(2 nu + 1) - 1
        cv2 = np.var(f) / np.mean(f) ** 2
        nu = np.linspace(0.01, 0.99, 197)
        model_cv2 = 2.0 * np.exp(2 * sc.gammaln(nu + 1) - sc.gammaln(2 * nu + 1)) - 1.0
        best = float(nu[np.argmin(np.abs(model_cv2 - cv2))])
        return {"beta": 2.0 * best, "scale": float(np.mean(f) * math.gamma(best + 1.0))}

    def starts(self, f):
        guess = self.clip_to_bounds(self.initial_guess(f))
        starts = [guess]
        for beta in (0.6, 1.0, 1.5, 1.9):
            if abs(beta - guess["beta"]) > 0.15:
                nu = beta / 2
                starts.append(self.clip_to_bounds({"beta": beta, "scale": float(np.mean(f) * math.gamma(nu + 1.0))}))
        return starts

    def sample(self, size, values, rng):
        nu, scale = 0.5 * values["beta"], values["scale"]
        if nu == 0.5:
            return np.abs(rng.normal(0.0, math.sqrt(2.0), size)) * scale
        return scale * mwright_variates(nu, size, rng)

    def tail_index(self, values):
        return math.inf  # M_nu(x) ~ exp(-c x^(1/(1-nu))): every moment exists

    def mean_standard(self, values):
        """<f> = s / Gamma(nu + 1) (moments of M_nu: n! / Gamma(nu n + 1))."""
        return values["scale"] / math.gamma(0.5 * values["beta"] + 1.0)

    def derived(self, values):
        return {"D": values["scale"] ** 2, "alpha": 2.0, "nu": 0.5 * values["beta"]}

    def paper_curve(self, f, beta=1.0, D=1.0, z=1.0):
        """The paper's G(f, z) = M_nu(f / (sqrt(D) z^(beta/2))) / (2 sqrt(D) z^(beta/2)) (integral 1/2)."""
        return 0.5 * _pdfs.time_fractional(f, beta, math.sqrt(D) * z ** (beta / 2))


class NeutralFractionalModel(ForceModel):
    """Neutral-fractional solution (alpha = beta): P(f) = 2 K(f/s, alpha) / s."""

    name = "neutral-fractional"
    description = "neutral-fractional diffusion (alpha = beta), closed form"
    equation = ("P(f) = (2/(pi s)) zeta^(alpha-1) sin(pi alpha/2) / (1 + 2 zeta^alpha cos(pi alpha/2) "
                "+ zeta^(2 alpha)),  zeta = f/s,  s = D^(1/alpha) z")
    parameters = ("alpha", "scale")
    bounds = {"alpha": (0.02, 1.995), "scale": (1e-6, 1e6)}
    defaults = {"alpha": 1.5, "scale": 1.0}
    density = staticmethod(_pdfs.neutral_fractional)
    log_density = staticmethod(_pdfs.neutral_fractional_logpdf)
    cumulative = staticmethod(_pdfs.neutral_fractional_cdf)
    survival = staticmethod(_pdfs.neutral_fractional_sf)
    quantile = staticmethod(_pdfs.neutral_fractional_ppf)

    def initial_guess(self, f):
        alphas = np.linspace(0.1, 1.99, 64)
        ratio = np.quantile(f, 0.9) / np.quantile(f, 0.5)
        grid = _neutral_ratio_grid()
        alpha = float(alphas[np.argmin(np.abs(np.log(grid / ratio)))])
        # the folded law has median s exactly (the density measure is invariant under x -> 1/x)
        return {"alpha": alpha, "scale": float(np.median(f))}

    def starts(self, f):
        guess = self.clip_to_bounds(self.initial_guess(f))
        starts = [guess]
        for alpha in (0.8, 1.4, 1.9):
            if abs(alpha - guess["alpha"]) > 0.15:
                starts.append(self.clip_to_bounds({"alpha": alpha, "scale": guess["scale"]}))
        return starts

    def negloglik_factory(self, f):
        r"""-ln L = -n ln 2 - sum_i ln K(f_i/s, alpha) + n ln s, with ln f_i and their sum computed once.

        :func:`granstat.special.sum_log_neutral_density` evaluates the sum from ln f_i - ln s (one
        ``expm1`` and one ``log`` a force): ~18x faster than summing the log-density, equal to it to
        ~1e-15 relative.  A sample with a force that is not finite and > 0 uses the generic sum.
        """
        f = np.asarray(f, dtype=np.float64)
        if f.size == 0 or not np.all(np.isfinite(f) & (f > 0)):
            return super().negloglik_factory(f)
        log_f = np.log(f)
        sum_log_f = float(np.sum(log_f))
        n = f.size
        log_two = math.log(2.0)

        def nll(values):
            if not self.constraint_ok(values):
                return np.inf
            alpha, scale = values["alpha"], values["scale"]
            if not (0.0 < alpha < 2.0 and scale > 0.0):
                return np.inf
            log_scale = math.log(scale)
            total = -(n * log_two + special.sum_log_neutral_density(log_f, alpha, log_scale, sum_log_f)
                      - n * log_scale)
            return total if np.isfinite(total) else np.inf

        return nll

    def tail_index(self, values):
        """K(zeta) ~ zeta^(alpha - 1) / zeta^(2 alpha) = zeta^-(1 + alpha): r = alpha."""
        return values["alpha"]

    def mean_standard(self, values):
        """<f> = 2 s / (alpha sin(pi/alpha)) for alpha > 1 (u = zeta^alpha turns the integral into
        int_0^inf u^(1/alpha) du / (1 + 2 u cos(pi alpha/2) + u^2))."""
        alpha = values["alpha"]
        return 2.0 * values["scale"] / (alpha * math.sin(math.pi / alpha))

    def derived(self, values):
        return {"D": values["scale"] ** values["alpha"], "beta": values["alpha"]}

    def paper_curve(self, f, alpha=1.5, D=1.0, z=1.0):
        """The paper's K(f / (D^(1/alpha) z)) / (D^(1/alpha) z) on f >= 0 (integral 1/2)."""
        return 0.5 * _pdfs.neutral_fractional(f, alpha, D ** (1 / alpha) * z)


class SpaceTimeFractionalModel(ForceModel):
    """Space-time fractional solution: P(f) = 2 G(f/s; alpha, beta) / s."""

    name = "space-time-fractional"
    description = "space-time fractional diffusion (alpha, beta), Green function of Eq. 4"
    equation = "P(f) = 2 G_{alpha,beta}(f/s) / s,  s = (D z^beta)^(1/alpha)"
    parameters = ("alpha", "beta", "scale")
    bounds = {"alpha": (0.1, 2.0), "beta": (0.05, 1.98), "scale": (1e-6, 1e6)}
    defaults = {"alpha": 1.5, "beta": 1.0, "scale": 1.0}
    expensive = True
    spline_points = 400  # G is smooth in ln f and costs ~0.1 ms a point
    density = staticmethod(_pdfs.space_time_fractional)
    log_density = staticmethod(_pdfs.space_time_fractional_logpdf)

    #: ``|beta/alpha - 1|`` below this (but not 0) is excluded from fits: within 1e-4 of 1 the
    #: convolution kernel M_(beta/alpha) is a spike that granstat.special refuses (NU_MAX);
    #: the band keeps twice that margin (stfd_green costs ~0.1 ms per point up to it, and
    #: G/K_alpha - 1 is linear in 1 - beta/alpha there).  That corner is the neutral model
    #: (alpha = beta), fitted as such.
    neutral_band = 2e-4

    def constraint_ok(self, values):
        # G is a probability density for beta <= 1, or 1 < beta <= alpha
        alpha, beta = values["alpha"], values["beta"]
        if not (beta <= 1.0 or beta <= alpha):
            return False
        return beta == alpha or abs(beta / alpha - 1.0) >= self.neutral_band

    def notes(self, values):
        """Remarks on a fitted point (the neutral corner), added to the fit's message."""
        if abs(values["beta"] / values["alpha"] - 1.0) <= 1.5 * self.neutral_band:
            return (f"beta/alpha = {values['beta'] / values['alpha']:.4f} is at the edge of the excluded band "
                    f"|beta/alpha - 1| < {self.neutral_band:g}: the data prefer alpha = beta, "
                    f"fit 'neutral-fractional'")
        return ""

    def initial_guess(self, f):
        neutral = NeutralFractionalModel().initial_guess(f)
        return {"alpha": neutral["alpha"], "beta": min(neutral["alpha"], 1.98), "scale": neutral["scale"]}

    def starts(self, f):
        neutral = NeutralFractionalModel().initial_guess(f)
        timef = TimeFractionalModel().initial_guess(f)
        starts = [
            {"alpha": neutral["alpha"], "beta": min(neutral["alpha"], 1.97), "scale": neutral["scale"]},
            {"alpha": 1.99, "beta": min(timef["beta"], 1.97), "scale": timef["scale"]},
        ]
        return [self.clip_to_bounds(s) for s in starts if self.constraint_ok(s)]

    def sample(self, size, values, rng):
        alpha, beta, scale = values["alpha"], values["beta"], values["scale"]
        if beta <= alpha:
            # Mellin convolution G = int M_nu(r) K_alpha(x/r) dr/r, nu = beta/alpha: X = R |Y|,
            # R ~ M_nu (R = 1 for nu = 1), |Y| ~ the folded neutral law (|Y| = 1 for alpha = 2)
            nu = beta / alpha
            radius = np.ones(size) if nu >= 1.0 else mwright_variates(nu, size, rng)
            if alpha >= 2.0:
                return scale * radius
            y = _pdfs.neutral_fractional_ppf(rng.uniform(size=size), alpha, 1.0)
            return scale * radius * y
        if beta < 1.0:  # alpha < beta < 1: subordination X = tau^(1/alpha) S_alpha, tau ~ M_beta
            tau = mwright_variates(beta, size, rng)
            return scale * np.abs(tau ** (1.0 / alpha) * symmetric_stable_variates(alpha, size, rng))
        return scale * np.abs(symmetric_stable_variates(alpha, size, rng))  # beta = 1 > alpha

    def tail_index(self, values):
        """G ~ f^-(1 + alpha) for alpha < 2 (the Riesz derivative's stable tail); alpha = 2: M-Wright tail."""
        return values["alpha"] if values["alpha"] < 2.0 else math.inf

    def mean_standard(self, values):
        """beta <= alpha: X = s R ``|Y|`` (the sampler's Mellin convolution), so <f> = s <R> <``|Y|``> with
        <R> = 1 / Gamma(beta/alpha + 1) (R ~ M_(beta/alpha)) and <``|Y|``> = 2 / (alpha sin(pi/alpha))
        (the folded neutral law; 1 at alpha = 2).  alpha < beta <= 1 has alpha < 1: no mean."""
        alpha, beta = values["alpha"], values["beta"]
        if beta > alpha:
            return None
        return values["scale"] / math.gamma(beta / alpha + 1.0) * 2.0 / (alpha * math.sin(math.pi / alpha))

    def derived(self, values):
        return {"D": values["scale"] ** values["alpha"]}

    def paper_curve(self, f, alpha=1.5, beta=1.0, D=1.0, z=1.0):
        """The paper's symmetric G(f, z) on f >= 0 (integral 1/2)."""
        return 0.5 * _pdfs.space_time_fractional(f, alpha, beta, (D * z**beta) ** (1 / alpha))
