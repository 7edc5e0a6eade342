r"""Numba kernels for the M-Wright function M_nu(x), 0 < nu < 1, x >= 0.

Two accurate float64 methods (no NumPy allocation inside per-point kernels):

* the power series (paper Eq. 7) with per-nu coefficients
  c_n = 1 / (n! Gamma(1 - nu - nu n)) = sin(pi nu (n+1)) Gamma(nu (n+1)) / (pi n!),
  used for x <= SERIES_X_MAX where it loses no digits to cancellation;
* the positive (cancellation-free) integral representation obtained from
  Kanter's/Zolotarev's form of the one-sided stable density through
  M_nu(x) = t^(nu+1) g_nu(t) / nu, t = x^(-1/nu):

  .. math::

      M_\nu(x) = \frac{x^{\nu/(1-\nu)}}{\pi (1-\nu)}
                 \int_0^\pi A(\varphi)\, e^{-A(\varphi)\, y}\,d\varphi,
      \qquad y = x^{1/(1-\nu)},

      A(\varphi) = \Bigl(\frac{\sin \nu\varphi}{\sin\varphi}\Bigr)^{\nu/(1-\nu)}
                   \frac{\sin (1-\nu)\varphi}{\sin\varphi},

  A increasing from A_0 = nu^(nu/(1-nu)) (1-nu) at phi = 0 to infinity at pi.

The integral is computed in the variable zeta = log((A - A_0)/A_0) by the
trapezoidal rule on a fixed lattice zeta_j = j h: in zeta the integrand
A exp(-A_0 y e^zeta) dphi/dzeta has the same (Gumbel) shape of width one for
every y, so one lattice, built once per nu, serves every x (a window of
~350 lattice points around zeta = -log(A_0 y) is summed).  The lattice
inversion phi(zeta) uses D(phi) = log(A/A_0), by its Taylor series
D = sum_k t_k [p (1 - nu^2k) + 1 - (1-nu)^2k] phi^2k (p = nu/(1-nu),
t_k the Taylor coefficients of -log(sin z / z)) for small phi and the closed
form elsewhere, with a safeguarded Newton iteration.  Everything is done in
logarithms, so log M is available far beyond the underflow of M.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

# Taylor coefficients t_k of -log(sin z / z) = sum_k t_k z^(2k), k = 1..14
# (t_k = |B_2k| 2^(2k-1) / (k (2k)!)).
LOGSINC_COEFFS = np.array(
    [
        0.16666666666666666,
        0.005555555555555556,
        0.0003527336860670194,
        2.6455026455026456e-05,
        2.1377799155576935e-06,
        1.803670234005331e-07,
        1.5661391322766983e-08,
        1.3884130493737299e-09,
        1.2504359176004997e-10,
        1.1402575602296091e-11,
        1.0502923908637557e-12,
        9.754877841593701e-14,
        9.123468230859098e-15,
        8.5837197618956095e-16,
    ]
)

SERIES_X_MAX = 0.5  # the series is used for 0 <= x <= SERIES_X_MAX (nu <= 0.99) ...
SERIES_X_MAX_NEAR_ONE = 0.9  # ... and x <= 0.9 for nu > 0.99 (no cancellation there)
SERIES_TERMS = 640  # coefficients kept per nu (x <= 0.9: 0.9^640 ~ 1e-29)
LATTICE_ZETA_CAP = 1500.0  # largest zeta kept (bounds the table for nu -> 1)
LATTICE_STEP = 0.25  # h of the zeta lattice
LATTICE_ZETA_MIN = -740.0  # e^zeta stays a normal double; covers A_0 y up to ~e^650
LATTICE_TAIL_LEFT = 82.0  # window below the peak (the tail decays like e^(zeta/2))
LATTICE_TAIL_RIGHT = 5.5  # window above the peak (double-exponential decay)
TAYLOR_PHI_MAX = 0.6  # D(phi) by Taylor series below this


@njit(cache=True, error_model="numpy")
def sinpi(t):
    """sin(pi t) with exact argument reduction (exact zeros at integers)."""
    r = t - 2.0 * math.floor(0.5 * t + 0.5)  # r in [-1, 1)
    sgn = 1.0
    if r < 0.0:
        r = -r
        sgn = -1.0
    if r > 0.5:
        r = 1.0 - r
    return sgn * math.sin(math.pi * r)


@njit(cache=True, error_model="numpy")
def taylor_coeffs(nu, coeffs, out):
    """out[k-1] = c_2k of D(phi) = log(A/A_0) = sum c_2k phi^2k."""
    p = nu / (1.0 - nu)
    for k in range(1, coeffs.shape[0] + 1):
        out[k - 1] = coeffs[k - 1] * (p * (1.0 - nu ** (2 * k)) + 1.0 - (1.0 - nu) ** (2 * k))


@njit(cache=True, error_model="numpy")
def log_ratio_d(nu, phi, phic, dcoef):
    """D(phi) = log(A(phi)/A_0) and D'(phi); phic = pi - phi given accurately."""
    p = nu / (1.0 - nu)
    if phi <= TAYLOR_PHI_MAX:
        z = phi * phi
        d = 0.0
        dd = 0.0
        zk = 1.0
        for k in range(1, dcoef.shape[0] + 1):
            dd += 2.0 * k * dcoef[k - 1] * zk * phi
            zk *= z
            d += dcoef[k - 1] * zk
        return d, dd
    s = math.sin(phi) if phi <= phic else math.sin(phic)
    cot = math.cos(phi) / s
    snu = math.sin(nu * phi)
    s1 = math.sin((1.0 - nu) * phi)
    d = p * math.log(snu / (nu * s)) + math.log(s1 / ((1.0 - nu) * s))
    dd = p * (nu * math.cos(nu * phi) / snu - cot) + ((1.0 - nu) * math.cos((1.0 - nu) * phi) / s1 - cot)
    return d, dd


@njit(cache=True, error_model="numpy")
def invert_d(nu, target, dcoef):
    """phi (and pi - phi) with D(phi) = target > 0: safeguarded Newton on a bracket.

    Returns (phi, phic, D'(phi)).  Near pi the unknown is pi - phi itself so the
    distance to the end point keeps full relative accuracy.
    """
    # initial guess from the Taylor leading term, clipped into the bracket
    lo = 0.0
    hi = math.pi
    c2 = dcoef[0]
    if target < 1e-12:
        # phi^2 = D/c2 - c4 D^2 / c2^3 + ...
        phi2 = target / c2 - dcoef[1] * target * target / (c2 * c2 * c2)
        phi = math.sqrt(phi2)
        d, dd = log_ratio_d(nu, phi, math.pi - phi, dcoef)
        return phi, math.pi - phi, dd
    mid_d, _ = log_ratio_d(nu, 0.5 * math.pi, 0.5 * math.pi, dcoef)
    if target <= mid_d:
        # unknown phi in (0, pi/2]
        x = min(math.sqrt(target / c2), 0.5 * math.pi)
        lo = 0.0
        hi = 0.5 * math.pi
        for _ in range(200):
            d, dd = log_ratio_d(nu, x, math.pi - x, dcoef)
            f = d - target
            if f > 0.0:
                hi = x
            else:
                lo = x
            step = f / dd if dd > 0.0 else 0.0
            xn = x - step
            if not (xn > lo and xn < hi) or dd <= 0.0:
                xn = 0.5 * (lo + hi)
            if abs(xn - x) <= 1e-16 * x:
                x = xn
                break
            x = xn
        d, dd = log_ratio_d(nu, x, math.pi - x, dcoef)
        return x, math.pi - x, dd
    # unknown eps = pi - phi in (0, pi/2): f(eps) = D(pi - eps) - target decreases
    lo = 0.0
    hi = 0.5 * math.pi
    e = 0.25 * math.pi
    for _ in range(400):
        d, dd = log_ratio_d(nu, math.pi - e, e, dcoef)
        f = d - target
        if f > 0.0:
            lo = e
        else:
            hi = e
        en = e + f / dd if dd > 0.0 else -1.0
        if not (en > lo and en < hi):
            en = 0.5 * (lo + hi)
        if abs(en - e) <= 1e-16 * e:
            e = en
            break
        e = en
    d, dd = log_ratio_d(nu, math.pi - e, e, dcoef)
    return math.pi - e, e, dd


@njit(cache=True, error_model="numpy")
def build_lattice(nu, dcoef, zeta_max, log_weight, exp_zeta):
    """Fill the zeta lattice zeta_j = ZETA_MIN + j h: log of A_j dphi/dzeta h, and e^zeta_j.

    Returns the number of lattice points filled.
    """
    h = LATTICE_STEP
    p = nu / (1.0 - nu)
    log_a0 = p * math.log(nu) + math.log1p(-nu)
    n = log_weight.shape[0]
    count = 0
    for j in range(n):
        zeta = LATTICE_ZETA_MIN + j * h
        if zeta > zeta_max:
            break
        # D = log(A/A_0) = log(1 + e^zeta); dphi/dzeta = (dD/dzeta) / D'(phi),
        # dD/dzeta = 1/(1 + e^-zeta); both written so nothing over/underflows
        if zeta <= 0.0:
            ez = math.exp(zeta)
            target = math.log1p(ez)
            log_dd_dzeta = zeta - math.log1p(ez)
        else:
            ez = math.exp(zeta) if zeta < 709.0 else np.inf
            target = zeta + math.log1p(math.exp(-zeta))
            log_dd_dzeta = -math.log1p(math.exp(-zeta))
        phi, phic, dd = invert_d(nu, target, dcoef)
        log_jac = log_dd_dzeta - math.log(dd)
        log_weight[j] = log_a0 + target + log_jac + math.log(h)
        exp_zeta[j] = ez
        count += 1
    return count


@njit(cache=True, error_model="numpy")
def series_coeffs(nu, out_log_abs, out_sign):
    """log|c_n| and sign(c_n), c_n = 1/(n! Gamma(1 - nu - nu n))."""
    for n in range(out_log_abs.shape[0]):
        z = nu * (n + 1)
        s = sinpi(z)
        if s == 0.0:
            out_log_abs[n] = -np.inf
            out_sign[n] = 0.0
        else:
            out_log_abs[n] = math.lgamma(z) - math.lgamma(n + 1.0) + math.log(abs(s)) - math.log(math.pi)
            out_sign[n] = 1.0 if s > 0.0 else -1.0


@njit(cache=True, error_model="numpy")
def series_value(x, coef_log_abs, coef_sign):
    """sum_n c_n (-x)^n for 0 < x <= 0.9 (plain sum, terms from logs)."""
    lx = math.log(x)
    total = 0.0
    small = 0  # consecutive negligible terms
    for n in range(coef_log_abs.shape[0]):
        if coef_sign[n] == 0.0:
            continue
        t = math.exp(coef_log_abs[n] + n * lx)
        if n % 2 == 1:
            t = -t
        total += coef_sign[n] * t
        # stop after three negligible terms in a row, not one: a coefficient is tiny
        # wherever nu (n + 1) is within rounding of an integer (its sin factor), while
        # the next ones are not (nu = 0.3 + 1 ulp stopped at n = 9 and lost 3e-10)
        if n > 4 and abs(t) < 1e-18 * abs(total):
            small += 1
            if small >= 3:
                break
        else:
            small = 0
    return total


@njit(cache=True, error_model="numpy")
def log_integral(x, nu, log_weight, exp_zeta, count):
    """log M_nu(x) for x > 0 from the zeta-lattice quadrature (see module docstring)."""
    rest, a0y = log_integral_parts(x, nu, log_weight, exp_zeta, count)
    return rest - a0y


@njit(cache=True, error_model="numpy")
def log_integral_parts(x, nu, log_weight, exp_zeta, count):
    """(log M_nu(x) + A_0 y, A_0 y): the smooth remainder and the leading term, separately.

    A_0 y is formed as A_0 * x * x**p (p = nu/(1-nu)); the fast interpolant
    forms it the same way, so the remainder is interpolated free of the
    rounding of the (large) leading term.
    """
    p = nu / (1.0 - nu)
    log_a0 = p * math.log(nu) + math.log1p(-nu)
    lx = math.log(x)
    # A_0 y = A_0 x x^p: the rounded exponent p = nu/(1-nu) costs eps p |log x|
    # (instead of eps |log y| through 1/(1-nu)), which keeps the far tail
    # within its conditioning bound
    a0y = math.exp(log_a0) * x * x**p
    b = math.log(a0y) if a0y > 1e-280 else log_a0 + lx / (1.0 - nu)
    if a0y == np.inf:
        b = log_a0 + lx / (1.0 - nu)
        return 0.0, (np.inf if b > 709.0 else math.exp(b))
    h = LATTICE_STEP
    peak = -b
    j_lo = int(math.floor((peak - LATTICE_TAIL_LEFT - LATTICE_ZETA_MIN) / h))
    j_hi = int(math.ceil((peak + LATTICE_TAIL_RIGHT - LATTICE_ZETA_MIN) / h))
    if j_lo < 0:
        j_lo = 0
    if j_hi > count - 1:
        j_hi = count - 1
    m = -np.inf
    s = 0.0
    tiny = a0y < 1e-280  # then A_0 y e^zeta is formed as exp(zeta + b)
    for j in range(j_lo, j_hi + 1):
        if tiny:
            e = log_weight[j] - math.exp(LATTICE_ZETA_MIN + j * h + b)
        else:
            e = log_weight[j] - a0y * exp_zeta[j]
        if e > m:
            s = s * math.exp(m - e) + 1.0
            m = e
        else:
            s += math.exp(e - m)
    return -math.log(math.pi * (1.0 - nu)) + p * lx + m + math.log(s), a0y


@njit(cache=True, error_model="numpy")
def lattice_covers(x, nu, count):
    """Whether the lattice reaches the quadrature window of x (False only for nu -> 1, x < 1)."""
    p = nu / (1.0 - nu)
    b = p * math.log(nu) + math.log1p(-nu) + math.log(x) / (1.0 - nu)  # log(A_0 y)
    return -b + LATTICE_TAIL_RIGHT <= LATTICE_ZETA_MIN + (count - 1) * LATTICE_STEP


@njit(cache=True, error_model="numpy")
def log_m_direct_scalar(x, nu, coef_log_abs, coef_sign, log_weight, exp_zeta, count, series_x_max):
    """log M_nu(|x|) for one x by the accurate methods (series or lattice quadrature)."""
    x = abs(x)
    if x != x:
        return np.nan
    if x == 0.0:
        return -math.lgamma(1.0 - nu)  # M(0) = 1/Gamma(1 - nu)
    if x == np.inf:
        return -np.inf
    if x <= series_x_max or not lattice_covers(x, nu, count):
        # (the second case: nu within ~1e-4 of 1 and x just below the spike at 1,
        # where the capped lattice ends; the series has positive terms there)
        return math.log(series_value(x, coef_log_abs, coef_sign))
    return log_integral(x, nu, log_weight, exp_zeta, count)


@njit(cache=True, error_model="numpy")
def log_mwright_direct(xs, nu, coef_log_abs, coef_sign, log_weight, exp_zeta, count, series_x_max, out):
    """out[i] = log M_nu(|xs[i]|) by the accurate methods (:func:`log_m_direct_scalar`)."""
    for i in range(xs.shape[0]):
        out[i] = log_m_direct_scalar(xs[i], nu, coef_log_abs, coef_sign, log_weight, exp_zeta, count, series_x_max)


@njit(cache=True, error_model="numpy")
def leading_term(x, nu):
    """A_0 y = A_0 x x^p, p = nu/(1 - nu) (the saddle-point exponent of M_nu)."""
    p = nu / (1.0 - nu)
    return math.exp(p * math.log(nu) + math.log1p(-nu)) * x * x**p


@njit(cache=True, error_model="numpy")
def log_mwright_remainder(xs, nu, coef_log_abs, coef_sign, log_weight, exp_zeta, count, series_x_max, out):
    """out[i] = log M_nu(|xs[i]|) + A_0 y (the remainder interpolated in the far tail)."""
    for i in range(xs.shape[0]):
        x = abs(xs[i])
        if x <= series_x_max or (x > 0.0 and not lattice_covers(x, nu, count)):
            v = -math.lgamma(1.0 - nu) if x == 0.0 else math.log(series_value(x, coef_log_abs, coef_sign))
            out[i] = v + leading_term(x, nu)
        else:
            rest, a0y = log_integral_parts(x, nu, log_weight, exp_zeta, count)
            out[i] = rest
