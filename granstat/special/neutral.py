r"""The neutral-fractional density (paper Eqs. 9-11), its CDF and quantile.

The neutral-fractional Green function (alpha = beta in Eq. 4, t = 1) is the
symmetric density on the real line

.. math::

    K_\alpha(x) = \frac{1}{\pi}\,
        \frac{|x|^{\alpha-1}\,\sin(\pi\alpha/2)}
             {1 + 2|x|^\alpha\cos(\pi\alpha/2) + |x|^{2\alpha}},
    \qquad 0 < \alpha \le 2 .

It integrates to 1 over the real line (1/2 over x >= 0); alpha = 1 is the
Cauchy density, alpha -> 2 tends to the wave front (delta(|x| - 1))/2.

Written stably with u = |x|^alpha and w = min(u, 1/u) (the density measure is
invariant under x -> 1/x):

.. math::

    K_\alpha(x) = \frac{\sin(\pi\alpha/2)}{\pi}\,
                  \frac{w/|x|}{(w - 1)^2 + 4 w \cos^2(\pi\alpha/4)},

with ``w - 1 = expm1(-alpha |log x|)`` and ``cos(pi alpha/4)`` evaluated as
``sin(pi (2 - alpha)/4)`` for alpha > 1, so nothing cancels near the narrow
peak at |x| = 1 when alpha -> 2, and nothing overflows for x -> 0 or infinity.

The mass between 0 and |x| (for |x| <= 1), or beyond |x| (for |x| > 1), is

.. math::

    P(w) = \frac{1}{\alpha\pi}\,
           \operatorname{atan2}\bigl(w \sin(\pi\alpha/2),\;
                                     (1 - w) + 2 w \cos^2(\pi\alpha/4)\bigr),

from which the CDF follows without cancellation, and the quantile inverts it
in closed form: for q < 1/2, ``x = -(sin(pi alpha (1/2 - q)) / sin(pi alpha q))**(1/alpha)``.
"""

from __future__ import annotations

import math

import numpy as np

from granstat.special._checks import InputError, as_float_array, check_order, scalar_or_array

__all__ = [
    "neutral_density",
    "log_neutral_density",
    "sum_log_neutral_density",
    "neutral_cdf",
    "neutral_sf",
    "neutral_ppf",
]


def series_constants(alpha: float):
    """(sin(pi a/2), cos(pi a/4)) computed without cancellation near a = 2."""
    if alpha <= 1.0:
        sin_half = math.sin(0.5 * math.pi * alpha)
        cos_quarter = math.cos(0.25 * math.pi * alpha)
    else:
        comp = 2.0 - alpha  # exact (Sterbenz) for 1 <= alpha <= 2
        sin_half = math.sin(0.5 * math.pi * comp)
        cos_quarter = math.sin(0.25 * math.pi * comp)
    return sin_half, cos_quarter


def _check_alpha(alpha) -> float:
    return check_order(alpha, "alpha", 0.0, 2.0, low_open=True, high_open=False)


def _pieces(ax: np.ndarray, alpha: float):
    """w = min(u, 1/u), w - 1 and log|x| for u = |x|**alpha (no warnings)."""
    with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
        log_ax = np.log(ax)
        inside = ax <= 1.0
        w = np.where(inside, ax**alpha, ax ** (-alpha))
        w_minus_1 = np.expm1(-alpha * np.abs(log_ax))
    return inside, w, w_minus_1, log_ax


def neutral_density(x, alpha):
    r"""Neutral-fractional density :math:`K_\alpha(x)` (paper Eq. 10), symmetric in x.

    Parameters
    ----------
    x : array_like
        Real argument (any sign; the function depends on ``|x|``), 1 (dimensionless,
        the similarity variable zeta of Eq. 11).
    alpha : float
        Order, 0 < alpha <= 2.  alpha = 2 returns the wave-front limit:
        0 for ``|x|`` != 1 and +inf at ``|x|`` = 1.

    Returns
    -------
    ndarray or float
        K_alpha(x) >= 0; K(0) is +inf for alpha < 1, 1/pi for alpha = 1 and 0
        for alpha > 1.  Relative error about 1e-15 (the conditioning near the
        narrow peak at ``|x|`` = 1, which grows like 1/(2 - alpha), aside).
    """
    alpha = _check_alpha(alpha)
    xa = as_float_array(x)
    ax = np.abs(xa)
    if alpha == 2.0:
        out = np.where(ax == 1.0, np.inf, 0.0)
        out = np.where(np.isnan(ax), np.nan, out)
        return scalar_or_array(out, x)
    sin_half, cos_quarter = series_constants(alpha)
    inside, w, w_minus_1, _ = _pieces(ax, alpha)
    with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
        # w/|x| = |x|**(alpha -/+ 1), formed as a quotient: the rounded exponent
        # alpha - 1 would cost |log x| ulps far out.  At x = 0 the limit is
        # inf (alpha < 1), 1 (alpha = 1) or 0 (alpha > 1).
        at_zero = np.inf if alpha < 1.0 else (1.0 if alpha == 1.0 else 0.0)
        # Where w underflows inside (|x| tiny, alpha >= 1/2) alpha - 1 is exact.
        w_over_x = np.where(ax == 0.0, at_zero, np.where(inside & (w < 1e-290), ax ** (alpha - 1.0), w / ax))
        denom = w_minus_1 * w_minus_1 + 4.0 * w * (cos_quarter * cos_quarter)
        out = (sin_half / math.pi) * w_over_x / denom
    return scalar_or_array(out, x)


def log_neutral_density(x, alpha):
    r"""Natural log of :math:`K_\alpha(x)` (see :func:`neutral_density`).

    Finite wherever K > 0, also where K itself under- or overflows
    (``|x|`` -> 0 or infinity): log K = log(sin(pi a/2)/pi) + log(w/``|x|``) - log((w-1)^2 + 4w cos^2(pi a/4)).
    For alpha = 2 returns -inf away from ``|x|`` = 1 and +inf at ``|x|`` = 1.
    """
    alpha = _check_alpha(alpha)
    xa = as_float_array(x)
    ax = np.abs(xa)
    if alpha == 2.0:
        out = np.where(ax == 1.0, np.inf, -np.inf)
        out = np.where(np.isnan(ax), np.nan, out)
        return scalar_or_array(out, x)
    sin_half, cos_quarter = series_constants(alpha)
    inside, w, w_minus_1, log_ax = _pieces(ax, alpha)
    c = 2.0 * cos_quarter * cos_quarter - 1.0  # cos(pi alpha/2)
    with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
        log_w_over_x = -alpha * np.abs(log_ax) - log_ax
        at_zero = np.inf if alpha < 1.0 else (0.0 if alpha == 1.0 else -np.inf)
        log_w_over_x = np.where(ax == 0.0, at_zero, log_w_over_x)
        small = w < 0.5
        log_denom = np.where(
            small,
            np.log1p(w * (w + 2.0 * c)),
            np.log(w_minus_1 * w_minus_1 + 4.0 * w * (cos_quarter * cos_quarter)),
        )
        out = math.log(sin_half / math.pi) + log_w_over_x - log_denom
    return scalar_or_array(out, x)


def sum_log_neutral_density(log_x: np.ndarray, alpha: float, shift: float = 0.0,
                            sum_log_x: float | None = None) -> float:
    r"""sum_i log K_alpha(x_i) for x_i = exp(log_x_i - shift), from the logs alone (a likelihood's sum).

    With t_i = log_x_i - shift, w_i = exp(-alpha ``|t_i|``) (the module's w) and c = cos(pi alpha/2),

    .. math::

        \sum_i \log K_\alpha(x_i) = n \log\frac{\sin(\pi\alpha/2)}{\pi}
            - \alpha \sum_i |t_i| - \sum_i t_i - \sum_i \log\bigl((w_i - 1)^2 + 4 w_i \cos^2(\pi\alpha/4)\bigr),

    with ``w - 1 = expm1(-alpha |t|)`` as in :func:`log_neutral_density` (the denominator
    1 + 2 w c + w^2 without cancellation near the peak for alpha -> 2).  Only the last sum needs
    a transcendental per value (one ``expm1``, one ``log``): about 6 NumPy passes over the sample
    instead of the ~20 of ``sum(log_neutral_density(exp(t), alpha))``, which it equals to
    rounding (~1e-16 relative, an absolute ~1e-16 per value; tests/models/test_pdfs.py).

    Parameters
    ----------
    log_x : ndarray
        log ``|x_i|`` (finite; a likelihood's log f, fixed over the fit).
    alpha : float
        Order, 0 < alpha < 2.
    shift : float
        Subtracted from every ``log_x`` (the log of a scale: x_i = f_i / s).
    sum_log_x : float, optional
        sum_i log_x_i where the caller has it (saves a pass).

    Returns
    -------
    float
        The sum (-inf where a term is; NaN for NaN input).
    """
    alpha = _check_alpha(alpha)
    if alpha == 2.0:
        return float(np.sum(log_neutral_density(np.exp(np.asarray(log_x) - shift), alpha)))
    log_x = np.asarray(log_x, dtype=np.float64)
    n = log_x.size
    sin_half, cos_quarter = series_constants(alpha)
    if sum_log_x is None:
        sum_log_x = float(np.sum(log_x))
    with np.errstate(over="ignore", invalid="ignore"):
        t = np.subtract(log_x, shift)
        np.abs(t, out=t)
        sum_abs = float(np.sum(t))
        t *= -alpha
        w_minus_1 = np.expm1(t, out=t)
        four_w_cos2 = w_minus_1 + 1.0
        four_w_cos2 *= 4.0 * cos_quarter * cos_quarter
        w_minus_1 *= w_minus_1
        w_minus_1 += four_w_cos2
        sum_log_denom = float(np.sum(np.log(w_minus_1, out=w_minus_1)))
    return n * math.log(sin_half / math.pi) - alpha * sum_abs - (sum_log_x - n * shift) - sum_log_denom


def _mass(w, w_minus_1, alpha, sin_half, cos_quarter):
    """P(w): mass of (0, |x|) for |x| <= 1, or of (|x|, inf) for |x| > 1."""
    return np.arctan2(w * sin_half, -w_minus_1 + 2.0 * w * cos_quarter * cos_quarter) / (alpha * math.pi)


def neutral_cdf(x, alpha):
    r"""CDF on the real line of the neutral-fractional density (paper Eq. 10).

    .. math::  F(x) = \int_{-\infty}^{x} K_\alpha(t)\,dt,

    closed form through u = ``|x|^alpha`` (module docstring): for 0 <= x <= 1,
    F = 1/2 + P(x^alpha), for x > 1, F = 1 - P(x^-alpha), and symmetrically for
    x < 0, so small tail probabilities keep their relative accuracy.  The
    folded (x >= 0) CDF used by the models is 2 F(x) - 1.  alpha = 2 gives the
    step function of two half-masses at x = -1 and x = +1 (right-continuous).
    """
    alpha = _check_alpha(alpha)
    xa = as_float_array(x)
    ax = np.abs(xa)
    if alpha == 2.0:
        out = np.where(xa < -1.0, 0.0, np.where(xa < 1.0, 0.5, 1.0))
        out = np.where(np.isnan(xa), np.nan, out)
        return scalar_or_array(out, x)
    sin_half, cos_quarter = series_constants(alpha)
    inside, w, w_minus_1, _ = _pieces(ax, alpha)
    with np.errstate(invalid="ignore"):
        p = _mass(w, w_minus_1, alpha, sin_half, cos_quarter)
        positive = xa >= 0
        out = np.where(
            inside,
            np.where(positive, 0.5 + p, 0.5 - p),
            np.where(positive, 1.0 - p, p),
        )
    return scalar_or_array(out, x)


def neutral_sf(x, alpha):
    """Survival function 1 - F(x) = F(-x) of the neutral density (accurate in the upper tail)."""
    return neutral_cdf(-as_float_array(x) if np.ndim(x) else -float(x), alpha)


def _sinpi_pair(a, b):
    """sin(pi a) where a + b = 1 and both a, b in [0, 1] are given accurately."""
    return np.sin(math.pi * np.minimum(a, b))


def neutral_ppf(q, alpha):
    r"""Quantile (inverse CDF) of the neutral-fractional density on the real line.

    For q < 1/2,

    .. math::  x(q) = -\left[\frac{\sin(\pi\alpha(1/2 - q))}{\sin(\pi\alpha q)}\right]^{1/\alpha},

    and x(q) = -x(1 - q) for q > 1/2 (x(1/2) = 0, x(0) = -inf, x(1) = +inf).
    Both sine arguments are reduced as sin(pi t) = sin(pi (1 - t)) with 1 - t
    formed exactly, so the quantile keeps full accuracy for alpha -> 2.

    Parameters
    ----------
    q : array_like
        Probabilities in [0, 1]; anything else (NaN included) raises InputError.
    alpha : float
        Order, 0 < alpha <= 2.
    """
    alpha = _check_alpha(alpha)
    qa = as_float_array(q, "q")
    if not np.all((qa >= 0.0) & (qa <= 1.0)):
        bad = qa[~((qa >= 0.0) & (qa <= 1.0))].ravel()[0]
        raise InputError(f"probabilities must lie in [0, 1], got {bad!r}", parameter="q")
    lower = qa < 0.5
    p = np.where(lower, qa, 1.0 - qa)  # exact for q >= 1/2; p in [0, 1/2]
    half_minus_p = 0.5 - p  # exact for p in [1/4, 1/2], accurate otherwise
    # sin(pi * alpha * (1/2 - p)): argument t = alpha (1/2 - p), 1 - t = (2 - alpha)/2 + alpha p
    t_num = alpha * half_minus_p
    t_num_c = 0.5 * (2.0 - alpha) + alpha * p
    t_den = alpha * p
    t_den_c = 0.5 * (2.0 - alpha) + alpha * half_minus_p
    with np.errstate(divide="ignore", invalid="ignore"):
        num = _sinpi_pair(t_num, t_num_c)
        den = _sinpi_pair(t_den, t_den_c)
        with np.errstate(over="ignore"):
            mag = (num / den) ** (1.0 / alpha)
        out = np.where(lower, -mag, mag)
        out = np.where(p == 0.5, 0.0, out)
    return scalar_or_array(out, q)
