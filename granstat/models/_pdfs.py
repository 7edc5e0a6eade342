"""Pure, vectorized, normalized densities on f >= 0 (and their CDFs where closed form).

Every function takes the normalized force ``f`` (dimensionless, f = F/<F>)
first and the model's parameters as defaulted keywords, in the style of
``lmfit.lineshapes``.  Each density integrates to 1 over f >= 0; values at
f < 0 are 0.  The fractional densities are the paper's symmetric Green
functions folded onto f >= 0 (2 G), with the similarity variable
zeta = f / scale, scale = (D z^beta)^(1/alpha) (paper Eqs. 5-12).

Nothing here fits, validates or knows about the registry: these are the
equations, checked against quadrature in ``tests/models/test_pdfs.py``.
"""

from __future__ import annotations

import numpy as np
from scipy import special as sc

from granstat import special

__all__ = [
    "gaussian", "gaussian_logpdf", "gaussian_cdf", "gaussian_ppf",
    "exponential", "exponential_logpdf", "exponential_cdf", "exponential_ppf",
    "stretched_exponential", "stretched_exponential_logpdf", "stretched_exponential_cdf",
    "stretched_exponential_ppf",
    "q_model", "q_model_logpdf", "q_model_cdf", "q_model_ppf",
    "mueth_generalized", "mueth_generalized_logpdf", "mueth_generalized_cdf", "mueth_normalization",
    "gauss_exp_integral",
    "mueth", "mueth_logpdf", "mueth_cdf",
    "time_fractional", "time_fractional_logpdf",
    "neutral_fractional", "neutral_fractional_logpdf", "neutral_fractional_cdf", "neutral_fractional_sf", "neutral_fractional_ppf",
    "space_time_fractional", "space_time_fractional_logpdf",
]

_TINY = np.finfo(np.float64).tiny


def _f(f):
    return np.asarray(f, dtype=np.float64)


def _positive_part(values, f):
    """Zero density where f < 0 (the models live on f >= 0)."""
    return np.where(f >= 0, values, 0.0)


# --------------------------------------------------------------------------- Gaussian
def gaussian(f, scale=1.0):
    """Half-normal density, the alpha = 2, beta = 1 member of the fractional family.

    P(f) = exp(-(f/s)^2 / 4) / (s sqrt(pi)),  f >= 0, s = scale = sqrt(D z)
    (2 G with G = M_1/2(``|f|``/s) / (2 s), M_1/2(x) = exp(-x^2/4)/sqrt(pi)).
    """
    f = _f(f)
    x = f / scale
    return _positive_part(np.exp(-0.25 * x * x) / (scale * np.sqrt(np.pi)), f)


def gaussian_logpdf(f, scale=1.0):
    f = _f(f)
    x = f / scale
    return np.where(f >= 0, -0.25 * x * x - np.log(scale) - 0.5 * np.log(np.pi), -np.inf)


def gaussian_cdf(f, scale=1.0):
    """F(f) = erf(f / (2 s))."""
    return sc.erf(np.maximum(_f(f), 0.0) / (2.0 * scale))


def gaussian_ppf(q, scale=1.0):
    return 2.0 * scale * sc.erfinv(_f(q))


# --------------------------------------------------------------------------- exponential
def exponential(f, scale=1.0):
    """P(f) = exp(-f/s) / s, f >= 0."""
    f = _f(f)
    return _positive_part(np.exp(-f / scale) / scale, f)


def exponential_logpdf(f, scale=1.0):
    f = _f(f)
    return np.where(f >= 0, -f / scale - np.log(scale), -np.inf)


def exponential_cdf(f, scale=1.0):
    return -np.expm1(-np.maximum(_f(f), 0.0) / scale)


def exponential_ppf(q, scale=1.0):
    return -scale * np.log1p(-_f(q))


# --------------------------------------------------------------------------- stretched exponential
def stretched_exponential(f, beta=1.0, scale=1.0):
    """P(f) = beta / (s Gamma(1/beta)) exp(-(f/s)^beta), f >= 0 (beta = 1: exponential, 2: Gaussian)."""
    return np.exp(stretched_exponential_logpdf(f, beta, scale))


def stretched_exponential_logpdf(f, beta=1.0, scale=1.0):
    f = _f(f)
    x = np.maximum(f, 0.0) / scale
    with np.errstate(divide="ignore"):
        value = np.log(beta) - np.log(scale) - sc.gammaln(1.0 / beta) - x**beta
    return np.where(f >= 0, value, -np.inf)


def stretched_exponential_cdf(f, beta=1.0, scale=1.0):
    """F(f) = P(1/beta, (f/s)^beta) (regularized lower incomplete gamma)."""
    x = np.maximum(_f(f), 0.0) / scale
    return sc.gammainc(1.0 / beta, x**beta)


def stretched_exponential_ppf(q, beta=1.0, scale=1.0):
    return scale * sc.gammaincinv(1.0 / beta, _f(q)) ** (1.0 / beta)


# --------------------------------------------------------------------------- q model
def q_model(f, k=3.0):
    """Coppersmith q-model, Eq. 13: P(f) = k^k / Gamma(k) f^(k-1) exp(-k f), mean 1.

    Real k > 0 (the paper's k = 3 gives 27/2 f^2 exp(-3 f)); a gamma law of
    shape k and rate k.
    """
    return np.exp(q_model_logpdf(f, k))


def q_model_logpdf(f, k=3.0):
    f = _f(f)
    with np.errstate(divide="ignore", invalid="ignore"):
        value = k * np.log(k) - sc.gammaln(k) + sc.xlogy(k - 1.0, np.maximum(f, 0.0)) - k * f
    return np.where(f >= 0, value, -np.inf)


def q_model_cdf(f, k=3.0):
    return sc.gammainc(k, k * np.maximum(_f(f), 0.0))


def q_model_ppf(q, k=3.0):
    return sc.gammaincinv(k, _f(q)) / k


# --------------------------------------------------------------------------- Mueth
def gauss_exp_integral(c, d):
    """I(c, d) = int_0^inf exp(-c f^2 - d f) df = sqrt(pi / (4 c)) erfcx(d / (2 sqrt c))."""
    return np.sqrt(np.pi / (4.0 * c)) * sc.erfcx(d / (2.0 * np.sqrt(c)))


def mueth_normalization(b, c, d):
    """Z = int_0^inf (1 - b exp(-c f^2)) exp(-d f) df = 1/d - b I(c, d); the amplitude is a = 1/Z."""
    return 1.0 / d - b * gauss_exp_integral(c, d)


def mueth_generalized(f, b=0.5, c=1.0, d=1.5):
    """Generalized Mueth form, Eq. 15, normalized: P(f) = a (1 - b exp(-c f^2)) exp(-d f), a = 1/Z.

    Positive on f >= 0 for b <= 1, c > 0, d > 0.
    """
    f = _f(f)
    value = (1.0 - b * np.exp(-c * f * f)) * np.exp(-d * f) / mueth_normalization(b, c, d)
    return _positive_part(value, f)


def mueth_generalized_logpdf(f, b=0.5, c=1.0, d=1.5):
    f = _f(f)
    with np.errstate(divide="ignore", invalid="ignore"):
        value = np.log(1.0 - b * np.exp(-c * f * f)) - d * f - np.log(mueth_normalization(b, c, d))
    return np.where(f >= 0, value, -np.inf)


def mueth_generalized_cdf(f, b=0.5, c=1.0, d=1.5):
    """Closed form: [(1 - e^(-d x))/d - b sqrt(pi/(4c)) (erfcx(u0) - erfcx(u1) e^(u0^2 - u1^2))] / Z,

    u0 = d / (2 sqrt c), u1 = sqrt(c) x + u0.
    """
    x = np.maximum(_f(f), 0.0)
    sqrt_c = np.sqrt(c)
    u0 = d / (2.0 * sqrt_c)
    u1 = sqrt_c * x + u0
    gauss_part = np.sqrt(np.pi / (4.0 * c)) * (sc.erfcx(u0) - sc.erfcx(u1) * np.exp((u0 - u1) * (u0 + u1)))
    value = (-np.expm1(-d * x) / d - b * gauss_part) / mueth_normalization(b, c, d)
    return np.clip(value, 0.0, 1.0)


def mueth(f, b=0.75, beta=1.5):
    """Mueth et al. (1998), Eq. 14, normalized: P(f) = a (1 - b exp(-f^2)) exp(-beta f), a = 1/Z."""
    return mueth_generalized(f, b, 1.0, beta)


def mueth_logpdf(f, b=0.75, beta=1.5):
    return mueth_generalized_logpdf(f, b, 1.0, beta)


def mueth_cdf(f, b=0.75, beta=1.5):
    return mueth_generalized_cdf(f, b, 1.0, beta)


# --------------------------------------------------------------------------- fractional family
def _special():
    return special


def time_fractional(f, beta=1.0, scale=1.0):
    """Time-fractional density (alpha = 2), Eqs. 5-8, folded: P(f) = M_nu(f/s) / s, nu = beta/2.

    s = scale = sqrt(D) z^(beta/2); beta = 1 is :func:`gaussian`.
    """
    f = _f(f)
    return _positive_part(_special().mwright(np.abs(f) / scale, 0.5 * beta) / scale, f)


def time_fractional_logpdf(f, beta=1.0, scale=1.0):
    f = _f(f)
    return np.where(f >= 0, _special().log_mwright(np.abs(f) / scale, 0.5 * beta) - np.log(scale), -np.inf)


def neutral_fractional(f, alpha=1.5, scale=1.0):
    """Neutral-fractional density (alpha = beta), Eqs. 9-11, folded: P(f) = 2 K(f/s, alpha) / s,

    K(zeta) = zeta^(alpha-1) sin(pi alpha/2) / (pi (1 + 2 zeta^alpha cos(pi alpha/2) + zeta^(2 alpha))),
    s = scale = D^(1/alpha) z.
    """
    f = _f(f)
    return _positive_part(2.0 * _special().neutral_density(np.abs(f) / scale, alpha) / scale, f)


def neutral_fractional_logpdf(f, alpha=1.5, scale=1.0):
    f = _f(f)
    value = np.log(2.0) + _special().log_neutral_density(np.abs(f) / scale, alpha) - np.log(scale)
    return np.where(f >= 0, value, -np.inf)


def neutral_fractional_cdf(f, alpha=1.5, scale=1.0):
    """Folded CDF 2 F_sym(f/s) - 1 of the symmetric neutral law (closed form, u = zeta^alpha)."""
    x = np.maximum(_f(f), 0.0) / scale
    return np.clip(2.0 * _special().neutral_cdf(x, alpha) - 1.0, 0.0, 1.0)


def neutral_fractional_sf(f, alpha=1.5, scale=1.0):
    """Folded survival function 2 (1 - F_sym(f/s)), accurate in the power-law tail."""
    x = np.maximum(_f(f), 0.0) / scale
    return np.clip(2.0 * _special().neutral_sf(x, alpha), 0.0, 1.0)


def neutral_fractional_ppf(q, alpha=1.5, scale=1.0):
    return scale * _special().neutral_ppf(0.5 * (1.0 + _f(q)), alpha)


def space_time_fractional(f, alpha=1.5, beta=1.0, scale=1.0):
    """Space-time fractional density, Eq. 4's symmetric Green function folded: P(f) = 2 G(f/s; alpha, beta) / s,

    s = scale = (D z^beta)^(1/alpha).
    """
    f = _f(f)
    return _positive_part(2.0 * _special().stfd_green(np.abs(f) / scale, alpha, beta) / scale, f)


def space_time_fractional_logpdf(f, alpha=1.5, beta=1.0, scale=1.0):
    with np.errstate(divide="ignore"):
        return np.log(space_time_fractional(f, alpha, beta, scale))
