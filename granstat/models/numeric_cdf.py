"""Numerical CDF of a density on f >= 0 that has no closed form: Gauss-Legendre panels, interpolated.

A model without a ``cumulative`` function gets its CDF, survival function and
(by bisection) quantile from :class:`NumericCDF`, built once per parameter
values and cached by the model.  Heavy power-law tails are integrated to
infinity through the substitution u = 1/x,

.. math::

    F(x) = \\int_0^x p(t)\\,dt \\quad (x \\le 1), \\qquad
    1 - F(x) = \\int_0^{1/x} p(1/u)\\,u^{-2}\\,du \\quad (x > 1),

with x = f / s in units of the model's scale s (dimensionless).  The
cumulative integrals at the panel edges are interpolated by :class:`LogHermite`
(a cubic Hermite spline of ln C with the exact slopes C'/C), so the relative
accuracy of a light tail matches that of the bulk.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

__all__ = ["merge_knots", "panel_integrals", "LogHermite", "NumericCDF", "LOWER_EDGES", "UPPER_EDGES"]

#: Twelve-point Gauss-Legendre rule on [-1, 1] (nodes, weights), used on every panel.
GL_NODES, GL_WEIGHTS = np.polynomial.legendre.leggauss(12)


def merge_knots(knots: np.ndarray, rtol: float = 1e-6) -> np.ndarray:
    """Sorted knots with near-duplicates merged.

    Parameters
    ----------
    knots : array_like
        Knot positions (any order, dimensionless).
    rtol : float, optional
        A knot within ``rtol`` (relative) of the knot kept before it is dropped.

    Returns
    -------
    numpy.ndarray
        The sorted, merged knots.

    Notes
    -----
    ``np.unique`` keeps 0.09999999999999999 and 0.1 (geometric and linear grids meeting): a
    panel of width 1.4e-17 whose end values differ by the quadrature's rounding gives a
    monotone interpolant a near-infinite slope there (CDF errors of 1e-4 around the knot).
    """
    knots = np.sort(np.asarray(knots, dtype=np.float64).ravel())
    if knots.size == 0:
        return knots
    kept = [knots[0]]
    for x in knots[1:]:
        if x - kept[-1] > rtol * max(abs(x), abs(kept[-1])):
            kept.append(x)
    return np.array(kept)


def panel_edges() -> np.ndarray:
    """Panel edges on [0, 1]: geometric from 1e-10 (the small-x end), dense and linear around 1."""
    near = np.geomspace(1e-10, 1.0, 161)
    bulk = np.linspace(0.01, 1.0, 199)
    return merge_knots(np.concatenate([[0.0], near, bulk]))


#: Panel edges in x = f/scale on [0, 1].
LOWER_EDGES = panel_edges()
#: Panel edges in u = 1/x on [0, 1] (x from infinity down to 1).
UPPER_EDGES = panel_edges()


def panel_integrals(func: Callable[[np.ndarray], np.ndarray], edges: np.ndarray) -> np.ndarray:
    """Cumulative Gauss-Legendre integrals of ``func`` at ``edges``.

    Parameters
    ----------
    func : callable
        Vectorized integrand; NaN and +inf values count as 0.
    edges : numpy.ndarray
        Increasing panel edges.

    Returns
    -------
    numpy.ndarray
        ``int_{edges[0]}^{edges[i]} func`` for every i (first value 0).
    """
    left, right = edges[:-1], edges[1:]
    half = 0.5 * (right - left)
    nodes = (0.5 * (left + right))[:, None] + half[:, None] * GL_NODES[None, :]
    values = np.nan_to_num(func(nodes.ravel()).reshape(nodes.shape), nan=0.0, posinf=0.0)
    return np.concatenate([[0.0], np.cumsum(half * (values @ GL_WEIGHTS))])


class LogHermite:
    """Interpolant of a nondecreasing cumulative integral C(x) >= 0 from its values and exact slopes.

    A cubic Hermite spline of ln C with slopes C'/C (the integrand over the integral): fourth-order
    accurate, and relative rather than absolute, so a steep light tail (sf ~ exp(-x^(4/3))) is as
    accurate as the bulk; a monotone PCHIP of C itself, which estimates the slopes from the values,
    was off by 1e-2 relative there.  Below the first knot where C > 0 it is continued as a power
    law with the exponent x C'/C of that knot.  Where the integrand is not finite at a knot (a
    density with a pole at 0) the PCHIP slope of ln C stands in.

    Parameters
    ----------
    knots : numpy.ndarray
        Increasing abscissae.
    values : numpy.ndarray
        C at the knots (>= 0).
    slopes : numpy.ndarray
        C' at the knots (the integrand).
    """

    def __init__(self, knots: np.ndarray, values: np.ndarray, slopes: np.ndarray):
        from scipy.interpolate import CubicHermiteSpline, PchipInterpolator

        positive = values > 0
        self.knots = knots[positive]
        log_values = np.log(values[positive])
        with np.errstate(divide="ignore", invalid="ignore"):
            log_slopes = np.asarray(slopes, dtype=np.float64)[positive] / values[positive]
        bad = ~np.isfinite(log_slopes) | (log_slopes < 0)
        if np.any(bad) and self.knots.size > 1:
            log_slopes = np.where(bad, PchipInterpolator(self.knots, log_values).derivative()(self.knots),
                                  log_slopes)
        self.first_value = float(values[positive][0])
        self.exponent = max(float(self.knots[0] * log_slopes[0]), 0.0) if self.knots.size else 0.0
        self.top = float(self.knots[-1]) if self.knots.size else 0.0
        self.spline = CubicHermiteSpline(self.knots, log_values, log_slopes) if self.knots.size > 1 else None

    def __call__(self, x: np.ndarray) -> np.ndarray:
        """C(x): the spline inside the knots, the power law below the first, 0 at x <= 0."""
        x = np.asarray(x, dtype=np.float64)
        if self.spline is None:
            return np.zeros(x.shape)
        inside = x >= self.knots[0]
        with np.errstate(divide="ignore", over="ignore", invalid="ignore", under="ignore"):
            head = self.first_value * np.power(np.maximum(x, 0.0) / self.knots[0], self.exponent)
            body = np.exp(self.spline(np.clip(x, self.knots[0], self.top)))
        return np.where(inside, body, np.where(x > 0, head, 0.0))


class NumericCDF:
    """CDF of a density on [0, inf) by Gauss-Legendre panels, interpolated monotonically.

    Parameters
    ----------
    standard_pdf : callable
        The density of x = f / s (dimensionless), vectorized.

    Attributes
    ----------
    total : float
        The integral of ``standard_pdf`` over [0, inf): 1 for a normalized density (the
        normalization check).  The interpolants are divided by it, so F runs exactly from 0 to 1.
    """

    def __init__(self, standard_pdf: Callable[[np.ndarray], np.ndarray]):
        lower = panel_integrals(standard_pdf, LOWER_EDGES)

        def tail_integrand(u):
            with np.errstate(divide="ignore", over="ignore", invalid="ignore"):
                return np.where(u > 0, standard_pdf(1.0 / np.where(u > 0, u, 1.0)) / np.where(u > 0, u * u, 1.0), 0.0)

        upper = panel_integrals(tail_integrand, UPPER_EDGES)
        self.total = float(lower[-1] + upper[-1])
        with np.errstate(all="ignore"):
            self.lower = LogHermite(LOWER_EDGES, lower / self.total, standard_pdf(LOWER_EDGES) / self.total)
            self.upper = LogHermite(UPPER_EDGES, upper / self.total, tail_integrand(UPPER_EDGES) / self.total)

    @staticmethod
    def _inverse(x: np.ndarray) -> np.ndarray:
        with np.errstate(divide="ignore"):
            return np.where(x > 1, 1.0 / np.where(x > 1, x, 1.0), 1.0)

    def cdf(self, x: np.ndarray) -> np.ndarray:
        """F(x) in [0, 1] at x = f / s (negative x count as 0)."""
        x = np.maximum(np.asarray(x, dtype=np.float64), 0.0)
        return np.clip(np.where(x <= 1, self.lower(np.minimum(x, 1.0)), 1.0 - self.upper(self._inverse(x))), 0.0, 1.0)

    def sf(self, x: np.ndarray) -> np.ndarray:
        """1 - F(x), from the tail integral itself beyond x = 1 (no cancellation)."""
        x = np.maximum(np.asarray(x, dtype=np.float64), 0.0)
        return np.clip(np.where(x <= 1, 1.0 - self.lower(np.minimum(x, 1.0)), self.upper(self._inverse(x))), 0.0, 1.0)
