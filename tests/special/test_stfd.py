"""Tests of granstat.special.stfd: the space-time fractional Green function and E_beta."""

import math

import numpy as np
import pytest
import scipy.integrate
import scipy.special
from hypothesis import given, settings
from hypothesis import strategies as st

from granstat.errors import InputError
from granstat.special.m_wright import NU_MAX
from granstat.special import mittag_leffler, mwright, neutral_density, stfd_green
from granstat.special.stfd import _green_convolution, _green_mellin_barnes
from helpers import special_reference



def test_against_mpmath_table():
    data = special_reference("stfd")
    worst = 0.0
    for a, b in sorted(set(zip(data["stfd_alpha"], data["stfd_beta"]))):
        sel = (data["stfd_alpha"] == a) & (data["stfd_beta"] == b)
        x = data["stfd_x"][sel]
        ref = data["stfd_value"][sel]
        got = stfd_green(x, a, b)
        err = np.abs(got - ref) / ref
        assert np.all(err <= 1e-8), (a, b, x[err > 1e-8], err[err > 1e-8])
        worst = max(worst, float(err.max()))
    assert worst < 1e-8


@pytest.mark.parametrize("beta", [0.3, 1.0, 1.4, 1.9])
def test_alpha_two_is_mwright(beta):
    x = np.linspace(-6, 6, 61)
    np.testing.assert_allclose(stfd_green(x, 2.0, beta), 0.5 * mwright(np.abs(x), beta / 2), rtol=1e-15)
    # the convolution route tends to M/2 as alpha -> 2, linearly in 2 - alpha: the
    # differences at 2 - alpha = 1e-3 and 1e-5 must be in ratio 100 (numerical error << 1e-7)
    xs = np.array([0.0001, 0.3, 1.0, 2.0, 3.0])
    lim = 0.5 * mwright(xs, beta / 2)
    d3 = _green_convolution(xs, 2.0 - 1e-3, beta) - lim
    d5 = _green_convolution(xs, 2.0 - 1e-5, beta) - lim
    np.testing.assert_allclose(d3, 100 * d5, rtol=2e-2)
    assert np.all(np.abs(d3) <= 0.1 * lim + 1e-3)


@pytest.mark.parametrize("alpha", [0.35, 0.8, 1.0, 1.45, 1.7, 1.95])
def test_alpha_equal_beta_is_neutral(alpha):
    x = np.array([0.01, 0.5, 0.97, 1.0, 1.03, 2.0, 10.0, 1e3])
    np.testing.assert_array_equal(stfd_green(x, alpha, alpha), neutral_density(x, alpha))
    if alpha < 1:
        # the Mellin-Barnes route (used for alpha < beta <= 1) reproduces K_alpha at beta = alpha
        np.testing.assert_allclose(_green_mellin_barnes(x, alpha, alpha), neutral_density(x, alpha), rtol=1e-10)


def test_stable_density_special_values():
    # beta = 1: the symmetric alpha-stable density; G(0) = Gamma(1 + 1/alpha)/pi; alpha = 1 Cauchy
    for alpha in [0.4, 0.8, 1.3, 1.8]:
        assert stfd_green(0.0, alpha, 1.0) == pytest.approx(math.gamma(1 + 1 / alpha) / math.pi, rel=1e-10)
        assert stfd_green(1e-9, alpha, 1.0) == pytest.approx(math.gamma(1 + 1 / alpha) / math.pi, rel=1e-6)
    x = np.array([0.0, 0.3, 2.0, 40.0])
    np.testing.assert_allclose(stfd_green(x, 1.0, 1.0), 1 / (math.pi * (1 + x**2)), rtol=1e-14)


@pytest.mark.parametrize("alpha,beta", [(1.7, 1.4), (1.45, 0.8), (0.7, 0.9), (0.3, 0.6), (1.9, 0.5)])
def test_normalized(alpha, beta):
    f = lambda t: stfd_green(t, alpha, beta)
    lo = scipy.integrate.quad(f, 0, 1, limit=200, epsabs=1e-13, epsrel=1e-12)[0]
    hi = scipy.integrate.quad(f, 1, np.inf, limit=200, epsabs=1e-13, epsrel=1e-12)[0]
    assert 2 * (lo + hi) == pytest.approx(1.0, abs=2e-9)


def test_power_tail_and_symmetry():
    # G ~ sin(pi alpha/2) Gamma(1 + alpha) / (pi Gamma(1 + beta)) x^(-1-alpha) as x -> inf (alpha < 2)
    for alpha, beta in [(1.5, 0.9), (0.6, 0.8), (1.8, 1.6)]:
        x = 1e6
        lead = math.sin(math.pi * alpha / 2) * math.gamma(1 + alpha) / (math.pi * math.gamma(1 + beta)) * x ** (-1 - alpha)
        assert stfd_green(x, alpha, beta) == pytest.approx(lead, rel=1e-4)
        assert stfd_green(-2.5, alpha, beta) == stfd_green(2.5, alpha, beta)
    assert isinstance(stfd_green(0.7, 1.5, 0.9), float)
    assert stfd_green(np.ones((2, 2)), 1.5, 0.9).shape == (2, 2)


@pytest.mark.parametrize(
    "alpha,beta,name",
    [(1.5, 1.7, "beta"), (0.5, 1.2, "beta"), (0.0, 0.5, "alpha"), (2.5, 0.5, "alpha"), (1.5, 0.0, "beta"), (float("nan"), 0.5, "alpha"), (1.5, 2.1, "beta")],
)
def test_bad_orders_raise(alpha, beta, name):
    with pytest.raises(InputError) as info:
        stfd_green(1.0, alpha, beta)
    assert info.value.parameter == name


@settings(max_examples=25, deadline=None)
@given(
    alpha=st.floats(0.05, 2.0),
    beta_frac=st.floats(0.02, 1.0),
    x=st.floats(0.0, 1e6),
)
def test_stress_edges(alpha, beta_frac, x):
    beta = beta_frac * (alpha if alpha > 1 else 1.0)
    if beta < alpha and beta / alpha > NU_MAX:  # the unresolved band next to beta = alpha
        with pytest.raises(InputError):
            stfd_green(x, alpha, beta)
        return
    g = stfd_green(x, alpha, beta)
    assert g >= 0 and not math.isnan(g)
    if x > 0 and alpha < 2:
        assert math.isfinite(g)


def test_mittag_leffler():
    t = np.array([0.0, 0.01, 0.5, 1.0, 3.0, 10.0, 100.0])
    np.testing.assert_allclose(mittag_leffler(-t, 0.5), scipy.special.erfcx(t), rtol=1e-11)
    np.testing.assert_allclose(mittag_leffler(-t, 1.0), np.exp(-t), rtol=1e-15)
    for beta in [0.3, 0.75, 0.95]:
        for tt in [0.05, 0.4, 1.2]:
            series = math.fsum((-1) ** n * math.exp(n * math.log(tt) - math.lgamma(beta * n + 1)) for n in range(400))
            assert mittag_leffler(-tt, beta) == pytest.approx(series, rel=1e-11)
    # completely monotone: decreasing, positive, ~ t^-1/Gamma(1 - beta) for large t
    v = mittag_leffler(-np.geomspace(0.1, 1e4, 30), 0.6)
    assert np.all(v > 0) and np.all(np.diff(v) < 0)
    assert mittag_leffler(-1e6, 0.6) == pytest.approx(1e-6 / math.gamma(0.4), rel=1e-5)
    with pytest.raises(InputError):
        mittag_leffler(0.5, 0.5)
    with pytest.raises(InputError):
        mittag_leffler(-0.5, 1.5)


def test_kernel_neutral_matches_numpy_reference():
    from granstat.special._stfd_kernels import log_neutral_scalar
    from granstat.special.neutral import log_neutral_density, series_constants

    for alpha in [0.05, 0.7, 1.0, 1.6, 1.999]:
        s, c = series_constants(alpha)
        lz = np.linspace(-700, 700, 2001)
        got = np.array([log_neutral_scalar(v, alpha, s, c) for v in lz])
        want = log_neutral_density(np.exp(lz[np.abs(lz) < 700]), alpha)
        np.testing.assert_allclose(got[np.abs(lz) < 700], want, rtol=1e-13, atol=1e-12)


def test_beta_next_to_alpha_is_refused_or_resolved():
    """|1 - beta/alpha| < 1e-4 (not 0) is refused; just outside, G -> K_alpha linearly in 1 - beta/alpha."""
    for alpha, beta in [(1.5, 1.5 * (1 - 1e-6)), (2.0, 2.0 * (1 - 3e-5)), (0.8, 0.8 * (1 - 5e-5))]:
        with pytest.raises(InputError) as info:
            stfd_green(1.0, alpha, beta)
        assert info.value.parameter == "beta"
    with pytest.raises(InputError) as info:
        mittag_leffler(-1.0, 1 - 1e-5)
    assert info.value.parameter == "beta"
    x = np.linspace(0.2, 3.0, 15)
    k = neutral_density(x, 1.3)
    dev = [stfd_green(x, 1.3, 1.3 * (1 - d)) / k - 1 for d in (2e-4, 4e-4)]
    assert np.max(np.abs(dev[0])) < 1e-2
    big = np.abs(dev[1]) > 1e-5
    np.testing.assert_allclose(dev[1][big] / dev[0][big], 2.0, rtol=0.02)
    # E_beta(-t) -> exp(-t), linearly in 1 - beta
    t = np.array([0.1, 1.0, 5.0])
    e = [mittag_leffler(-t, 1 - d) / np.exp(-t) - 1 for d in (2e-4, 4e-4)]
    np.testing.assert_allclose(e[1] / e[0], 2.0, rtol=0.02)


def test_alpha_next_to_two_is_linear_in_two_minus_alpha():
    """G_(2 - eps, beta) -> M_(beta/2)/2 linearly in eps, down to eps = 1e-11 (the peak of K_alpha,
    of width ~eps, is integrated in a variable centred on it, free of the rounding of log x)."""
    x = np.array([0.1, 0.5, 1.0, 2.0, 3.0])
    for beta in (0.8, 1.4):
        limit = 0.5 * mwright(x, beta / 2)
        slope = (stfd_green(x, 2 - 1e-6, beta) / limit - 1) / 1e-6
        for eps in (1e-8, 1e-10, 1e-11):
            np.testing.assert_allclose((stfd_green(x, 2 - eps, beta) / limit - 1) / eps, slope,
                                       rtol=0, atol=5e-3 * np.max(np.abs(slope)) + 1e-12 / eps)
