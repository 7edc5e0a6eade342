r"""Symmetric space-time fractional Green function and the Mittag-Leffler function.

The Green function of the space-time fractional diffusion equation (paper
Eq. 4, Caputo order beta in time, Riesz order alpha in space, t = 1, D = 1) is
the symmetric density on the real line with Fourier transform

.. math::  \hat G_{\alpha,\beta}(k) = E_\beta(-|k|^\alpha),

for 0 < alpha <= 2 with 0 < beta <= 1, and for 1 < beta <= alpha <= 2
(Mainardi, Luchko & Pagnini 2001).  It contains the paper's two cases:
alpha = 2 gives M_{beta/2}(|x|)/2 (time-fractional, Eqs. 5-8) and
alpha = beta gives the neutral density K_alpha(x) (Eqs. 9-11).

Its Mellin transform (x > 0) factorizes,

.. math::

    \int_0^\infty x^{s-1} G_{\alpha,\beta}(x)\,dx
      = \frac{\Gamma(s)\cos(\pi s/2)}{\alpha\,\sin(\pi(1-s)/\alpha)\,
              \Gamma(1 - \beta(1-s)/\alpha)}
      = \underbrace{\frac{\Gamma(s)}{\Gamma(1-\nu+\nu s)}}_{M_\nu}\;
        \underbrace{\frac{\cos(\pi s/2)}{\alpha\sin(\pi(1-s)/\alpha)}}_{K_\alpha},
    \qquad \nu = \beta/\alpha,

so that for beta < alpha the Green function is the positive Mellin
convolution G(x) = int_0^inf M_nu(r) K_alpha(x/r) dr/r (computed by adaptive
Gauss-Kronrod quadrature in log r, no cancellation, any tail), and for
alpha < beta <= 1 (heavy tails, G ~ x^(-1-alpha)) it is the Mellin-Barnes
integral along Re s = c, evaluated by the trapezoidal rule with c placed next
to the pole that dominates at the given x (so the integral does not cancel).
"""

from __future__ import annotations

import math

import numpy as np
import scipy.special

from granstat.special import _stfd_kernels as S
from granstat.special._checks import InputError, as_float_array, check_order, scalar_or_array
from granstat.special.m_wright import NU_MAX, check_nu, mwright, mwright_interpolant
from granstat.special.neutral import series_constants as _neutral_constants
from granstat.special.neutral import neutral_density

__all__ = ["stfd_green", "mittag_leffler"]

_REL_TOL = 1e-12


def _check_orders(alpha, beta):
    alpha = check_order(alpha, "alpha", 0.0, 2.0, high_open=False)
    beta = check_order(beta, "beta", 0.0, 2.0, high_open=False)
    if beta > 1.0 and beta > alpha:
        raise InputError(
            f"must satisfy beta <= 1 or beta <= alpha (got alpha={alpha!r}, beta={beta!r})", parameter="beta"
        )
    if beta < alpha and beta / alpha > NU_MAX:
        raise InputError(
            f"beta/alpha = {beta / alpha!r} is within {1 - NU_MAX:.0e} of 1 (but not 1): the M-Wright kernel "
            f"M_(beta/alpha) is a spike not resolved there; beta = alpha is the neutral density",
            parameter="beta",
        )
    return alpha, beta


def _interp_args(nu):
    it = mwright_interpolant(nu)
    return it, (it.lookup, it.inv_cell, it.piece_lo, it.piece_scale, it.coefs, it.x_hi)


def _green_convolution(ax, alpha, beta):
    """beta < alpha: int M_{beta/alpha}(e^u) K_alpha(|x| e^-u) du, per point."""
    nu = beta / alpha
    it, args = _interp_args(nu)
    sin_half, cos_quarter = _neutral_constants(alpha)
    u_hi = math.log(it.x_hi)
    # breakpoints at geometric distances around the peak of K_alpha(x e^-u) at
    # u = log x (half width ~ pi (2 - alpha)/(2 alpha) in u, tiny as alpha -> 2)
    # and around the peak of M_nu(e^u) near u = 0 (a spike as nu -> 1), so that
    # the adaptive rule cannot step over either
    half_width = math.pi * (2.0 - alpha) / (2.0 * alpha)
    offsets_k = []
    w = min(half_width, 1.0)
    while w < 2.0:
        offsets_k += [w, -w]
        w *= 4.0
    offsets_m = [s * 4.0**-k for k in range(0, 12) for s in (1.0, -1.0)]
    out = np.empty_like(ax)
    for i, x in enumerate(ax):
        if math.isnan(x):
            out[i] = np.nan
            continue
        if x == 0.0:
            out[i] = np.inf if alpha <= 1.0 else 1.0 / (alpha * math.sin(math.pi / alpha) * math.gamma(1.0 - nu))
            continue
        if x == np.inf:
            out[i] = 0.0
            continue
        lx = math.log(x)
        # the kernel integrates in v = u - log x (the peak of K at v = 0, that of M at v = -log x)
        v_lo = min(lx, 0.0) - 45.0 / (1.0 + alpha) - 2.0 - lx
        v_hi = u_hi - lx
        cand = [0.0, -lx] + offsets_k + [d - lx for d in offsets_m]
        pts = sorted({v_lo, v_hi, *(p for p in cand if v_lo < p < v_hi)})
        breaks = np.array(pts)
        out[i] = S.adaptive_integral(0, breaks, lx, alpha, sin_half, cos_quarter, *args, _REL_TOL)
    return out


def _log_mellin(s, alpha, beta):
    """log of the Mellin transform G*(s), for Im s >= 0, written without overflow."""
    z1 = 0.5 * np.pi * s  # Im z1 >= 0: cos z1 = e^{-i z1} (1 + e^{2 i z1}) / 2
    log_cos = -1j * z1 - math.log(2.0) + np.log1p(np.exp(2j * z1))
    z2 = np.pi * (1.0 - s) / alpha  # Im z2 <= 0: sin z2 = e^{i z2} (1 - e^{-2 i z2}) / (2 i)
    log_sin = 1j * z2 - (math.log(2.0) + 0.5j * np.pi) + np.log1p(-np.exp(-2j * z2))
    return (
        -math.log(alpha)
        + scipy.special.loggamma(s)
        + log_cos
        - log_sin
        - scipy.special.loggamma(1.0 - beta * (1.0 - s) / alpha)
    )


def _clear_of_removable(c, spread, alpha, beta):
    """Move c (within +-spread) away from removable singularities of G*(s) on the real axis.

    Where a zero of cos(pi s/2) or of 1/Gamma(1 - beta (1-s)/alpha) meets a
    pole (s = 1 - alpha j, or s = -n), the log form of G* is inf - inf at t = 0.
    """
    special = [1.0 - alpha * j for j in range(-1, 40)] + [-float(n) for n in range(0, 40)]
    special += [1.0 - alpha * (1.0 + n) / beta for n in range(0, 40)]  # zeros of 1/Gamma
    best, best_gap = c, -1.0
    for k in (0, 1, -1, 2, -2, 3, -3, 4, -4):
        cand = c + spread * k / 4.0
        gap = min(abs(cand - p) for p in special)
        if gap >= 0.1 * spread:
            return cand
        if gap > best_gap:
            best, best_gap = cand, gap
    return best


def _green_mellin_barnes(ax, alpha, beta):
    """alpha < beta <= 1: (1/pi) int_0^inf Re[G*(c + i t) x^-(c + i t)] dt by the trapezoidal rule."""
    out = np.empty_like(ax)
    kappa = (math.pi / alpha) * (1.0 - 0.5 * beta)  # |G*(c + i t)| ~ exp(-kappa t)
    c_left = 1.0 - alpha if beta < 1.0 else 0.0  # rightmost pole on the left of the strip
    c_right = 1.0 + alpha  # leftmost pole on the right
    for i, x in enumerate(ax):
        if math.isnan(x):
            out[i] = np.nan
            continue
        if x == 0.0:
            out[i] = np.inf if beta < 1.0 else math.gamma(1.0 + 1.0 / alpha) / math.pi
            continue
        if x == np.inf:
            out[i] = 0.0
            continue
        lx = math.log(x)
        if lx <= 0.0:  # G ~ x^(-c_left): contour just right of that pole
            delta = min(0.5 * (1.0 - c_left), 1.0 / max(1.0, -lx))
            c = _clear_of_removable(c_left + delta, 0.5 * delta, alpha, beta)
            d = c - c_left
        else:  # G ~ x^(-1-alpha): contour just left of s = 1 + alpha
            delta = min(0.5 * alpha, 1.0 / lx)
            c = _clear_of_removable(c_right - delta, 0.5 * delta, alpha, beta)
            d = c_right - c
        h = 2.0 * math.pi * d / (42.0 + d * abs(lx))
        t_max = 48.0 / kappa + 10.0 * delta
        t = np.arange(0.0, t_max + h, h)
        s = c + 1j * t
        with np.errstate(all="ignore"):  # x^-c factored out: no overflow for tiny or huge x
            f = np.exp(_log_mellin(s, alpha, beta) - 1j * t * lx).real
        f[~np.isfinite(f)] = 0.0
        f[0] *= 0.5
        total = h * f.sum() / math.pi
        log_g = -c * lx + math.log(total) if total > 0 else -math.inf
        out[i] = math.exp(log_g) if log_g < 709.7 else math.inf
    return out


def stfd_green(x, alpha, beta):
    r"""Symmetric space-time fractional Green function G_{alpha,beta}(x) at t = 1.

    The fundamental solution of paper Eq. 4 (D = 1, t = 1), i.e. the density
    on the real line whose Fourier transform is E_beta(-``|k|^alpha``); the
    similarity form at other t is t^(-beta/alpha) G(x t^(-beta/alpha)).

    Parameters
    ----------
    x : array_like
        Position (the paper's normalized force f), any sign (G is even).
    alpha : float
        Space order, 0 < alpha <= 2.
    beta : float
        Time order, 0 < beta <= 1, or 1 < beta <= alpha.

    Returns
    -------
    ndarray or float
        G >= 0, relative error below 1e-8 where G > 1e-200.

    Notes
    -----
    * alpha = 2: G = M_{beta/2}(``|x|``)/2 (:func:`mwright`); beta = alpha = 2 is the
      wave front (0 for ``|x|`` != 1, +inf at ``|x|`` = 1).
    * beta = alpha: G = K_alpha(x) (:func:`neutral_density`).
    * beta < alpha: positive Mellin convolution of M_{beta/alpha} and K_alpha.
    * alpha < beta <= 1: Mellin-Barnes integral (module docstring).
    * G(0) is +inf for alpha <= 1 when beta < 1 (and for alpha < beta < 1).
    """
    alpha, beta = _check_orders(alpha, beta)
    xa = as_float_array(x)
    ax = np.abs(np.ascontiguousarray(xa, dtype=np.float64)).ravel()
    if alpha == 2.0 and beta == 2.0:
        out = np.where(ax == 1.0, np.inf, 0.0)
        out[np.isnan(ax)] = np.nan
    elif alpha == 2.0:
        out = 0.5 * mwright(ax, 0.5 * beta)
    elif beta == alpha:
        out = neutral_density(ax, alpha)
    elif beta < alpha:
        out = _green_convolution(ax, alpha, beta)
    else:
        out = _green_mellin_barnes(ax, alpha, beta)
    return scalar_or_array(np.asarray(out, dtype=np.float64).reshape(xa.shape), x)


def mittag_leffler(z, beta):
    r"""Mittag-Leffler function E_beta(z) = sum_n z^n / Gamma(beta n + 1) on z <= 0.

    For 0 < beta <= 1, E_beta(-t) (t >= 0) is completely monotone and equals
    the Laplace transform of the M-Wright function,

    .. math::  E_\beta(-t) = \int_0^\infty M_\beta(r)\, e^{-t r}\, dr,

    evaluated here by adaptive quadrature in log r (relative error ~1e-11).
    E_1(-t) = exp(-t), E_1/2(-t) = exp(t^2) erfc(t).

    Parameters
    ----------
    z : array_like
        Non-positive real argument (z > 0 raises InputError).
    beta : float
        Order, 0 < beta <= 1.
    """
    beta = check_order(beta, "beta", 0.0, 1.0, high_open=False)
    if beta != 1.0:
        check_nu(beta, "beta")
    za = as_float_array(z, "z")
    if np.any(za > 0):
        raise InputError("mittag_leffler is implemented for z <= 0 only", parameter="z")
    t = -np.ascontiguousarray(za, dtype=np.float64).ravel()
    if beta == 1.0:
        return scalar_or_array(np.exp(-t).reshape(za.shape), z)
    it, args = _interp_args(beta)
    u_hi = math.log(it.x_hi)
    out = np.empty_like(t)
    for i, tt in enumerate(t):
        if math.isnan(tt):
            out[i] = np.nan
            continue
        if tt == 0.0:
            out[i] = 1.0
            continue
        if tt == np.inf:
            out[i] = 0.0
            continue
        lt = math.log(tt)
        u_lo = min(-lt, 0.0) - 45.0
        u_top = min(u_hi, -lt + math.log(800.0))
        pts = sorted({u_lo, u_top, *(p for p in (-lt, 0.0) if u_lo < p < u_top)})
        out[i] = S.adaptive_integral(1, np.array(pts), tt, 1.0, 0.0, 0.0, *args, _REL_TOL)
    return scalar_or_array(out.reshape(za.shape), z)
