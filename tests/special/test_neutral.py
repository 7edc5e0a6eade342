"""Tests of granstat.special.neutral: the neutral-fractional density (paper Eqs. 9-11)."""

import math

import mpmath as mp
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from granstat.errors import InputError
from granstat.special import (
    log_neutral_density,
    neutral_cdf,
    neutral_density,
    neutral_ppf,
    neutral_sf,
    sum_log_neutral_density,
)
from helpers import special_reference

EPS = 2.2e-16


def _peak_condition(x, alpha):
    """|x K'/K| of the density (grows like 1/(2 - alpha) at the narrow peak)."""
    with mp.workdps(30):
        a = mp.mpf(alpha)
        f = lambda t: mp.log(abs(t) ** (a - 1) * mp.sinpi(a / 2) / (1 + 2 * abs(t) ** a * mp.cospi(a / 2) + abs(t) ** (2 * a)))
        return float(abs(mp.mpf(x) * mp.diff(f, mp.mpf(x))))


def test_density_against_mpmath_table():
    data = special_reference("neutral")
    worst = 0.0
    for alpha, x, ref, logref in zip(data["neutral_alpha"], data["neutral_x"], data["neutral_value"], data["neutral_log"]):
        got = neutral_density(x, alpha)
        assert got >= 0 and not math.isnan(got)
        if ref > 1e-300 and math.isfinite(ref):
            tol = max(1e-14, 10 * _peak_condition(x, alpha) * EPS)
            err = abs(got - ref) / ref
            assert err <= tol, (alpha, x, got, ref, err)
            worst = max(worst, err)
        else:
            assert abs(got - ref) < 1e-300 or got == ref
        if math.isfinite(logref):
            lg = log_neutral_density(x, alpha)
            assert abs(lg - logref) <= 1e-14 * max(1.0, abs(logref)) + 10 * _peak_condition(x, alpha) * EPS
    assert worst < 1e-14


def test_cdf_against_mpmath_table():
    data = special_reference("neutral")
    for alpha, x, cn, cp in zip(data["neutral_alpha"], data["neutral_x"], data["neutral_cdf_neg"], data["neutral_cdf_pos"]):
        lo = neutral_cdf(-x, alpha)
        hi = neutral_cdf(x, alpha)
        tol = max(1e-14, 10 * _peak_condition(x, alpha) * EPS)
        assert abs(lo - cn) <= tol * cn, (alpha, x, lo, cn)
        assert abs(hi - cp) <= tol * cp, (alpha, x, hi, cp)
        assert abs(neutral_sf(x, alpha) - cn) <= tol * cn


def _mass(alpha, a, b):
    """integral_a^b K_alpha by scipy's QUADPACK, the x^(alpha-1) singularity at 0 as a weight."""
    import scipy.integrate

    if a == 0:
        f = lambda t: neutral_density(t, alpha) / t ** (alpha - 1) if t > 0 else math.sin(math.pi * alpha / 2) / math.pi
        return scipy.integrate.quad(f, 0, b, weight="alg", wvar=(alpha - 1, 0), epsabs=1e-15, epsrel=1e-13, limit=200)[0]
    return scipy.integrate.quad(lambda t: neutral_density(t, alpha), a, b, epsabs=1e-15, epsrel=1e-13, limit=200, points=[1.0] if a < 1 < b else None)[0]


@pytest.mark.parametrize("alpha", [0.3, 1.0, 1.45, 1.7, 1.95])
def test_closed_form_cdf_matches_quadrature(alpha):
    for x in [0.2, 0.9, 1.3, 4.0]:
        mass = _mass(alpha, 0, min(x, 0.5)) + (_mass(alpha, 0.5, x) if x > 0.5 else 0.0)
        assert abs((neutral_cdf(x, alpha) - 0.5) - mass) < 1e-11


def test_cauchy_case():
    x = np.linspace(-30, 30, 601)
    np.testing.assert_allclose(neutral_density(x, 1.0), 1 / (math.pi * (1 + x**2)), rtol=1e-15)
    np.testing.assert_allclose(neutral_cdf(x, 1.0), 0.5 + np.arctan(x) / math.pi, rtol=1e-14, atol=1e-16)
    q = np.linspace(0.01, 0.99, 99)
    np.testing.assert_allclose(neutral_ppf(q, 1.0), np.tan(math.pi * (q - 0.5)), rtol=1e-13, atol=1e-15)


def test_symmetry_normalization_and_scalars():
    assert isinstance(neutral_density(0.5, 1.7), float)
    x = np.array([[0.1, 2.0], [3.0, 0.7]])
    assert neutral_density(x, 1.3).shape == (2, 2)
    np.testing.assert_array_equal(neutral_density(-x, 1.3), neutral_density(x, 1.3))
    for alpha in [0.4, 1.0, 1.7, 1.95]:
        # mass of (0, inf) = 2 x mass of (0, 1) by the x -> 1/x invariance of K(x) dx
        half = _mass(alpha, 0, 0.5) + _mass(alpha, 0.5, 1.0)
        assert abs(4 * half - 1) < 1e-11, alpha
        assert abs(2 * (_mass(alpha, 1.0, 2.0) + neutral_cdf(-2.0, alpha)) - 0.5) < 1e-11
        assert neutral_cdf(0.0, alpha) == 0.5


def test_limits_at_zero_and_infinity():
    assert neutral_density(0.0, 0.5) == math.inf
    assert neutral_density(0.0, 1.0) == pytest.approx(1 / math.pi)
    assert neutral_density(0.0, 1.5) == 0.0
    assert neutral_density(math.inf, 1.5) == 0.0
    assert neutral_cdf(-math.inf, 1.5) == 0.0 and neutral_cdf(math.inf, 1.5) == 1.0
    assert neutral_ppf(0.0, 1.2) == -math.inf and neutral_ppf(1.0, 1.2) == math.inf
    assert neutral_ppf(0.5, 1.2) == 0.0
    # alpha = 2: the wave front, two half masses at +-1
    assert neutral_density(0.5, 2.0) == 0.0 and neutral_density(1.0, 2.0) == math.inf
    assert neutral_cdf(0.3, 2.0) == 0.5 and neutral_cdf(1.0, 2.0) == 1.0
    assert neutral_ppf(0.2, 2.0) == pytest.approx(-1.0, rel=1e-15)
    # log density where K itself under/overflows
    assert log_neutral_density(1e-300, 0.5) == pytest.approx(math.log(math.sin(math.pi / 4) / math.pi) + 0.5 * 300 * math.log(10), rel=1e-13)
    lg = log_neutral_density(1e200, 1.9)
    assert math.isfinite(lg) and lg == pytest.approx(math.log(math.sin(0.95 * math.pi) / math.pi) - 2.9 * 200 * math.log(10), rel=1e-13)


def test_narrow_peak_no_cancellation():
    # alpha -> 2: the peak at x = 1 of height ~ 1/(pi (2 - alpha) pi/2 ...) stays accurate
    for alpha in [1.99, 1.9999, 1.999999]:
        with mp.workdps(50):
            a = mp.mpf(alpha)
            ref = mp.sinpi(a / 2) / (2 + 2 * mp.cospi(a / 2)) / mp.pi
        assert neutral_density(1.0, alpha) == pytest.approx(float(ref), rel=1e-14)


def test_ppf_inverts_cdf_in_both_tails():
    for alpha in [0.2, 1.0, 1.45, 1.9, 1.999]:
        p = np.array([1e-300, 1e-20, 1e-6, 0.01, 0.2, 0.25, 0.3, 0.49])
        x = neutral_ppf(p, alpha)
        ok = np.isfinite(x) & (x != 0)
        back = neutral_cdf(x[ok], alpha)
        # F o F^-1 is conditioned by |x K / F| (at most alpha in the tail); pow(., 1/alpha) costs |log x| ulps
        tol = 1e-15 * (4 + np.abs(np.log(np.abs(x[ok])))) / min(alpha, 2 - alpha + 1e-3)
        assert np.all(np.abs(back - p[ok]) <= tol * p[ok]), (alpha, back, p)
        dyadic = np.arange(1, 64) / 64.0  # 1 - q exact
        np.testing.assert_array_equal(neutral_ppf(1 - dyadic, alpha), -neutral_ppf(dyadic, alpha))


@pytest.mark.parametrize("bad", [0.0, -1.0, 2.0000001, float("nan"), float("inf"), "x", [1.0, 1.5]])
def test_bad_alpha_raises(bad):
    for fn in (neutral_density, log_neutral_density, neutral_cdf):
        with pytest.raises(InputError) as info:
            fn(1.0, bad)
        assert info.value.parameter == "alpha"
        assert isinstance(info.value, ValueError)


def test_bad_probability_raises():
    with pytest.raises(InputError, match="q"):
        neutral_ppf([0.5, 1.5], 1.2)
    with pytest.raises(InputError):
        neutral_ppf(float("nan"), 1.2)


@settings(max_examples=60, deadline=None)
@given(
    alpha=st.floats(1e-6, 2.0, exclude_max=False),
    x=st.floats(0.0, 1e300, allow_nan=False, allow_infinity=False),
)
def test_stress_edges(alpha, x):
    k = neutral_density(x, alpha)
    assert k >= 0 and not math.isnan(k)
    if 0 < x and alpha < 2:
        assert not math.isinf(k) or alpha < 1
        lg = log_neutral_density(x, alpha)
        assert not math.isnan(lg)
        if 0 < k < math.inf and k > 1e-300:
            assert lg == pytest.approx(math.log(k), abs=1e-12 * max(1, abs(lg)))
    c = neutral_cdf(x, alpha)
    assert 0.5 <= c <= 1.0
    assert neutral_cdf(-x, alpha) == pytest.approx(1 - c, abs=1e-15)


@settings(max_examples=40, deadline=None)
@given(alpha=st.floats(0.05, 1.999), lo=st.floats(1.5, 1e6))
def test_monotone_tails(alpha, lo):
    x = lo * np.array([1.0, 1.5, 3.0, 10.0])
    k = neutral_density(x, alpha)
    assert np.all(np.diff(k) <= 0)
    c = neutral_cdf(x, alpha)
    assert np.all(np.diff(c) >= 0)


@pytest.mark.parametrize("alpha", [0.05, 0.6, 1.0, 1.3, 1.7, 1.95, 1.995])
def test_sum_log_density_equals_the_sum_of_log_densities(alpha):
    """The likelihood's sum from log x equals sum(log K) to rounding, far out in both tails and at
    the narrow peak (alpha -> 2), with and without a shift (the log of a scale)."""
    rng = np.random.default_rng(7)
    x = np.concatenate([np.exp(rng.uniform(-300.0, 300.0, 500)), 1.0 + rng.normal(0.0, 1e-3, 500),
                        np.abs(neutral_ppf(rng.uniform(size=2000), alpha))])
    x = x[x > 0]
    for shift in (0.0, 0.7, -2.5):
        terms = log_neutral_density(x * math.exp(-shift), alpha)
        reference = math.fsum(terms)
        got = sum_log_neutral_density(np.log(x), alpha, shift)
        assert got == pytest.approx(reference, rel=1e-13, abs=1e-10 * x.size)
        assert sum_log_neutral_density(np.log(x), alpha, shift, math.fsum(np.log(x))) == pytest.approx(got, rel=1e-14)
