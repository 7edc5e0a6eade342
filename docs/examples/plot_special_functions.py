"""
The special functions: accuracy and speed
=========================================

The fractional models rest on two functions of :mod:`granstat.special`: the
M-Wright (Mainardi) function M_nu(x) of the time-fractional solution (paper
Eqs. 5-8) and the neutral-fractional density K_alpha(x) (Eqs. 9-11). This
example checks ``special.mwright`` against its closed forms (nu = 1/2 is a
Gaussian, nu = 1/3 an Airy function), shows the neutral density for several
orders, and compares accuracy and speed with the power series the paper
writes down (Eq. 7), which is exact on paper and fails in floating point.
granstat has no figure of its own for these curves: they are drawn on
:func:`granstat.plot.figures.new_figure` in granstat's style
(:func:`granstat.plot.style.style_context`, the colours and markers of
:func:`granstat.plot.style.series_style`), so they look like its other figures.
"""

import time

import numpy as np
from scipy import special as sc

from granstat import special
from granstat.plot.figures import new_figure
from granstat.plot.style import series_style, style_context

# %%
# The series of Eq. 7, summed naively
# -----------------------------------
# M_nu(x) = sum_n (-x)^n / (n! Gamma(1 - nu - nu n)). Its terms alternate in
# sign and, summed in magnitude, grow about as fast as M_nu decays, so a
# float64 sum cancels catastrophically. For nu = 1/2 the terms are those of
# exp(-x^2/4) = sum_m (-x^2/4)^m / m!, whose magnitudes add up to
# exp(+x^2/4): the sum loses about x^2 / (2 ln 10) = 0.22 x^2 digits, all 16
# of them near x = 8.6.


def mwright_series(x, nu, terms=160):
    """Eq. 7 summed term by term in float64 (the naive way)."""
    x = np.asarray(x, dtype=float)
    total = np.zeros_like(x)
    power = np.ones_like(x)  # (-x)^n / n!
    for n in range(terms):
        total += power * sc.rgamma(1.0 - nu - nu * n)
        power *= -x / (n + 1)
    return total


x = np.linspace(0.0, 20.0, 401)
exact = {
    0.5: np.exp(-(x**2) / 4) / np.sqrt(np.pi),                       # Gaussian
    1 / 3: 3 ** (2 / 3) * sc.airy(x / 3 ** (1 / 3))[0],              # Airy
}
fig = new_figure((10, 4))
with style_context():
    ax1, ax2 = fig.subplots(1, 2)
    for n, (nu, reference) in enumerate(exact.items()):
        ok = reference > 1e-300
        with np.errstate(divide="ignore", invalid="ignore"):
            err_granstat = np.abs(special.mwright(x, nu) / reference - 1)
            err_series = np.abs(mwright_series(x, nu) / reference - 1)
        label = "1/2" if nu == 0.5 else "1/3"
        colour = series_style(n)["color"]
        ax1.semilogy(x[ok], np.maximum(err_granstat[ok], 1e-17), color=colour, label=f"special.mwright, nu = {label}")
        ax1.semilogy(x[ok], np.maximum(err_series[ok], 1e-17), "--", color=colour, label=f"naive series, nu = {label}")
        worst = float(np.max(err_granstat[ok]))
        fails = x[ok][np.argmax(err_series[ok] > 1e-6)]
        print(f"nu = {label}: special.mwright max relative error {worst:.1e} on x in [0, 20]; "
              f"the series is off by more than 1e-6 from x = {fails:.2f} on")
    ax1.set(ylim=(1e-17, 1e3), xlabel="x", ylabel="relative error", title="against the closed forms")
    ax1.axhline(1e-12, color="0.4", lw=0.6, label="1e-12")
    ax1.legend(fontsize=7)
    for n, nu in enumerate((0.1, 0.25, 0.5, 0.75, 0.9)):
        ax2.semilogy(x[:201], special.mwright(x[:201], nu), color=series_style(n)["color"], label=f"nu = {nu}")
    ax2.set(ylim=(1e-12, 10), xlabel="x", ylabel="M_nu(x)", title="M-Wright functions")
    ax2.legend(fontsize=8)

# %%
# Moments: integral_0^inf x^n M_nu(x) dx = n! / Gamma(nu n + 1), checked by
# the trapezoidal rule on a fine grid.
grid = np.linspace(0.0, 60.0, 200001)
for nu in (0.25, 0.6):
    m = special.mwright(grid, nu)
    moments = [np.trapezoid(grid**k * m, grid) for k in range(3)]
    expected = [sc.factorial(k) / sc.gamma(nu * k + 1) for k in range(3)]
    print(f"nu = {nu}: moments 0..2 {np.round(moments, 8)}, expected {np.round(expected, 8)}")

# %%
# The neutral-fractional density
# ------------------------------
# ``K_alpha(x) = sin(pi alpha/2) |x|^(alpha-1) / (pi (1 + 2 |x|^alpha cos(pi alpha/2) + |x|^(2 alpha)))``:
# alpha = 1 is the Cauchy density; as alpha -> 2 it narrows to a peak at
# ``|x| = 1`` (the wave front); its tail falls like ``|x|^(-1-alpha)``.
xs = np.geomspace(1e-3, 1e3, 600)
fig = new_figure((5, 4))
with style_context():
    ax = fig.subplots()
    for n, alpha in enumerate((0.5, 1.0, 1.5, 1.8, 1.95)):
        ax.loglog(xs, special.neutral_density(xs, alpha), color=series_style(n)["color"], label=f"alpha = {alpha}")
    ax.loglog(xs, 1 / (np.pi * (1 + xs**2)), color="0.2", ls=":", lw=2, label="Cauchy")
    ax.set(xlabel="x", ylabel="K_alpha(x)", ylim=(1e-10, 30), title="neutral-fractional density")
    ax.legend(fontsize=8)
cauchy = np.max(np.abs(special.neutral_density(xs, 1.0) * np.pi * (1 + xs**2) - 1))
print(f"alpha = 1 against Cauchy: max relative difference {cauchy:.1e}")
for alpha in (0.5, 1.5, 1.95):
    mass = special.neutral_cdf(np.inf, alpha) - special.neutral_cdf(-np.inf, alpha)
    median = special.neutral_ppf(0.75, alpha)
    print(f"alpha = {alpha}: total mass {mass:.15f}, F(ppf(0.75)) = {special.neutral_cdf(median, alpha):.15f}")

# %%
# The general Green function of Eq. 4, ``special.stfd_green(x, alpha, beta)``,
# contains both (alpha = 2 is ``M_{beta/2}(|x|)/2``, alpha = beta is K_alpha) and
# everything between; it is a density on the real line (mass 1/2 on x > 0).
xg = np.array([0.1, 0.5, 1.0, 2.0, 4.0])
print("alpha = 2, beta = 1.4 against M_0.7/2:", special.stfd_green(xg, 2.0, 1.4) / (special.mwright(xg, 0.7) / 2))
print("alpha = beta = 1.7 against K_1.7:     ", special.stfd_green(xg, 1.7, 1.7) / special.neutral_density(xg, 1.7))
xl = np.geomspace(1e-6, 1e4, 4000)
mass = np.trapezoid(special.stfd_green(xl, 1.8, 0.9) * xl, np.log(xl))
print(f"alpha = 1.8, beta = 0.9: mass on x > 0 = {mass:.6f} (the tail beyond 1e4 holds ~1e-7)")

# %%
# Speed
# -----
# ``special.mwright`` builds per-order tables once (cached), and for arrays of
# 500 points or more piecewise polynomial interpolants of log M_nu (degree 16
# Chebyshev, re-expanded into degree-6 pieces for arrays); later calls with
# the same order only evaluate. The naive series costs its number
# of terms per point, whatever the accuracy it delivers. Timings on this
# machine (noisy: best of 3):


def best_of(function, repeat=3):
    times = []
    for _ in range(repeat):
        start = time.perf_counter()
        function()
        times.append(time.perf_counter() - start)
    return min(times)


points = np.linspace(0.0, 10.0, 100_000)
nu = 0.37  # an order no earlier call has used
start = time.perf_counter()
special.mwright(points, nu)
first = time.perf_counter() - start
t_granstat = best_of(lambda: special.mwright(points, nu))
t_series = best_of(lambda: mwright_series(points, nu))
print(f"special.mwright, 1e5 points: first call {first * 1e3:.0f} ms (builds the tables), "
      f"then {t_granstat * 1e3:.1f} ms")
print(f"naive series (160 terms):  {t_series * 1e3:.1f} ms  -> special.mwright is {t_series / t_granstat:.1f}x "
      f"the speed of the series, and accurate where the series is not")
