r"""Numba kernels for the space-time fractional Green function and Mittag-Leffler function.

Both are positive integrals over the M-Wright function, evaluated in the
variable u = log r by adaptive Gauss-Kronrod (7/15) quadrature:

* for beta < alpha (Mellin convolution of the M-Wright function with the
  neutral density, nu = beta/alpha):

  .. math::  G_{\alpha,\beta}(x) = \int_0^\infty M_\nu(r)\,K_\alpha(x/r)\,\frac{dr}{r}
             = \int_{-\infty}^{\infty} M_\nu(x e^v)\,K_\alpha(e^{-v})\,dv
             \quad (v = u - \log x) ;

* the Mittag-Leffler function as the Laplace transform of M_beta:

  .. math::  E_\beta(-t) = \int_0^\infty M_\beta(r)\,e^{-t r}\,dr .

M_nu comes from its per-nu degree-16 Chebyshev interpolant (:mod:`._mwright_fast`).
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from granstat.special._mwright_fast import log_m_scalar

# Gauss-Kronrod 7/15 nodes (on [-1, 1], non-negative half) and weights
_XGK = np.array(
    [
        0.991455371120812639206854697526329,
        0.949107912342758524526189684047851,
        0.864864423359769072789712788640926,
        0.741531185599394439863864773280788,
        0.586087235467691130294144845693013,
        0.405845151377397166906606412076961,
        0.207784955007898467600689403773245,
        0.000000000000000000000000000000000,
    ]
)
_WGK = np.array(
    [
        0.022935322010529224963732008058970,
        0.063092092629978553290700663189204,
        0.104790010322250183839876322541518,
        0.140653259715525918745189590510238,
        0.169004726639267902826583426598550,
        0.190350578064785409913256402421014,
        0.204432940075298892414161999234649,
        0.209482141084727828012999174891714,
    ]
)
_WG = np.array(
    [
        0.129484966168869693270611432679082,
        0.279705391489276667901467771423780,
        0.381830050505118944950369775488975,
        0.417959183673469387755102040816327,
    ]
)
XGK = _XGK
WGK = _WGK
WG = _WG


@njit(cache=True, error_model="numpy")
def log_neutral_scalar(lz, alpha, sin_half, cos_quarter):
    """log K_alpha(z) from log z (no under/overflow of z itself; alpha < 2)."""
    a = abs(lz)
    w = math.exp(-alpha * a)  # min(z^alpha, z^-alpha)
    wm1 = math.expm1(-alpha * a)
    if w < 0.5:
        log_denom = math.log1p(w * (w + 2.0 * (2.0 * cos_quarter * cos_quarter - 1.0)))
    else:
        log_denom = math.log(wm1 * wm1 + 4.0 * w * cos_quarter * cos_quarter)
    return math.log(sin_half / math.pi) - alpha * a - lz - log_denom


@njit(cache=True, error_model="numpy")
def _integrand(kind, u, x, alpha, sin_half, cos_quarter, lookup, inv_cell, piece_lo, piece_scale, coefs, x_hi):
    # kind 0, G_{alpha,beta}(x): ``x`` holds log x and ``u`` the variable v = u - log x,
    # M(x e^v) K(e^-v), centred on the peak of K, whose width ~ pi (2 - alpha)/(2 alpha)
    # shrinks to nothing as alpha -> 2: written as u - log x its nodes would carry the
    # rounding of log x (1e-16 against a width of 1e-10: ~1e-6 of K per node).
    # kind 1, Mittag-Leffler E_beta(-x): M(e^u) exp(-x e^u) e^u.
    log_r = x + u if kind == 0 else u
    r = math.exp(log_r)
    lm = log_m_scalar(r, lookup, inv_cell, piece_lo, piece_scale, coefs, x_hi)
    if lm == -np.inf:
        return 0.0
    if kind == 0:
        return math.exp(lm + log_neutral_scalar(-u, alpha, sin_half, cos_quarter))
    return math.exp(lm - x * r + u)


@njit(cache=True, error_model="numpy")
def _gk15(kind, a, b, x, alpha, sin_half, cos_quarter, lookup, inv_cell, piece_lo, piece_scale, coefs, x_hi):
    c = 0.5 * (a + b)
    hw = 0.5 * (b - a)
    fc = _integrand(kind, c, x, alpha, sin_half, cos_quarter, lookup, inv_cell, piece_lo, piece_scale, coefs, x_hi)
    resk = fc * WGK[7]
    resg = fc * WG[3]
    for j in range(7):
        dx = hw * XGK[j]
        f1 = _integrand(kind, c - dx, x, alpha, sin_half, cos_quarter, lookup, inv_cell, piece_lo, piece_scale, coefs, x_hi)
        f2 = _integrand(kind, c + dx, x, alpha, sin_half, cos_quarter, lookup, inv_cell, piece_lo, piece_scale, coefs, x_hi)
        resk += WGK[j] * (f1 + f2)
        if j % 2 == 1:
            resg += WG[j // 2] * (f1 + f2)
    return resk * hw, abs((resk - resg) * hw)


@njit(cache=True, error_model="numpy")
def adaptive_integral(kind, breaks, x, alpha, sin_half, cos_quarter, lookup, inv_cell, piece_lo, piece_scale, coefs, x_hi, rel_tol):
    """Globally adaptive GK15 over the panels given by sorted ``breaks``.

    Bisects the panel with the largest error estimate until the summed error
    estimate is below rel_tol * |integral| (or 4000 panels).
    """
    cap = 4000
    lo = np.empty(cap)
    hi = np.empty(cap)
    val = np.empty(cap)
    err = np.empty(cap)
    n = 0
    for k in range(breaks.shape[0] - 1):
        if breaks[k + 1] > breaks[k]:
            lo[n] = breaks[k]
            hi[n] = breaks[k + 1]
            val[n], err[n] = _gk15(kind, lo[n], hi[n], x, alpha, sin_half, cos_quarter, lookup, inv_cell, piece_lo, piece_scale, coefs, x_hi)
            n += 1
    while True:
        total = 0.0
        etot = 0.0
        worst = 0
        for k in range(n):
            total += val[k]
            etot += err[k]
            if err[k] > err[worst]:
                worst = k
        if etot <= rel_tol * abs(total) or n + 1 >= cap or etot == 0.0:
            return total
        a = lo[worst]
        b = hi[worst]
        m = 0.5 * (a + b)
        if not (m > a and m < b):  # cannot split further
            return total
        hi[worst] = m
        val[worst], err[worst] = _gk15(kind, a, m, x, alpha, sin_half, cos_quarter, lookup, inv_cell, piece_lo, piece_scale, coefs, x_hi)
        lo[n] = m
        hi[n] = b
        val[n], err[n] = _gk15(kind, m, b, x, alpha, sin_half, cos_quarter, lookup, inv_cell, piece_lo, piece_scale, coefs, x_hi)
        n += 1
