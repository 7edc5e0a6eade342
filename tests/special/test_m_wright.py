"""Tests of granstat.special.mwright: the M-Wright (Mainardi) function (paper Eq. 7)."""

import math

import numpy as np
import pytest
import scipy.integrate
import scipy.special
from hypothesis import given, settings
from hypothesis import strategies as st

from granstat.errors import InputError
from granstat.special import log_mwright, mwright

from granstat.special.m_wright import mwright_tables
from helpers import special_reference

EPS = 2.2e-16


def _tolerance(nu, log_ref):
    """1e-12, or 10 x cond x 2.2e-16 where the condition number Y/(1 - nu) exceeds 1e3 (M ~ e^-Y)."""
    cond = max(-log_ref, 1.0) / (1.0 - nu)
    return max(1e-12, 10 * cond * EPS)


def test_against_mpmath_table():
    data = special_reference("mwright")
    nus = data["mwright_nu"]
    for nu in np.unique(nus):
        sel = nus == nu
        x = data["mwright_x"][sel]
        ref = data["mwright_value"][sel]
        logref = data["mwright_log"][sel]
        got = mwright(x, nu)
        tol = np.array([_tolerance(nu, lr) for lr in logref])
        err = np.abs(got - ref) / ref
        assert np.all(err <= tol), (nu, x[err > tol], err[err > tol])
        lgot = log_mwright(x, nu)
        assert np.all(np.abs(lgot - logref) <= tol * np.maximum(1.0, 0.0) + tol), (nu, x)


def test_gaussian_case():
    x = np.linspace(0, 38, 2000)
    ref = np.exp(-(x**2) / 4) / math.sqrt(math.pi)
    got = mwright(x, 0.5)
    tol = np.maximum(1e-12, 10 * (x**2 / 4 / 0.5) * EPS)
    assert np.all(np.abs(got - ref) <= tol * ref)
    x = np.array([50.0, 100.0, 1e3, 1e5])
    np.testing.assert_allclose(log_mwright(x, 0.5), -(x**2) / 4 - 0.5 * math.log(math.pi), rtol=1e-14)


def test_airy_case():
    nu = 1.0 / 3.0
    x = np.linspace(0, 40, 800)
    ai = scipy.special.airy(x / 3 ** (1 / 3))[0]
    ref = 3 ** (2 / 3) * ai
    keep = ref > 1e-290
    got = mwright(x[keep], nu)
    y = -np.log(ref[keep])
    tol = np.maximum(1e-12, 10 * np.maximum(y, 1) / (1 - nu) * EPS) + 2e-14  # scipy's Ai ~ 1e-14
    assert np.all(np.abs(got - ref[keep]) <= tol * ref[keep])


@pytest.mark.parametrize("nu", [0.05, 0.3, 0.5, 0.75, 0.9])
def test_moments(nu):
    # integral_0^inf x^n M_nu(x) dx = n! / Gamma(nu n + 1)
    a0 = nu ** (nu / (1 - nu)) * (1 - nu)
    x_end = (750 / a0) ** (1 - nu)
    edges = np.concatenate([[0.0, 0.5, 1.0], np.geomspace(1.5, x_end, 40)])
    for n in range(4):
        total = 0.0
        for a, b in zip(edges[:-1], edges[1:]):
            xs, ws = np.polynomial.legendre.leggauss(40)
            xx = 0.5 * (b - a) * xs + 0.5 * (b + a)
            total += 0.5 * (b - a) * np.sum(ws * xx**n * mwright(xx, nu))
        expected = math.factorial(n) / math.gamma(nu * n + 1)
        assert total == pytest.approx(expected, rel=1e-11), (nu, n)


def test_special_points_and_limits():
    for nu in [0.01, 0.3, 0.5, 0.99]:
        assert mwright(0.0, nu) == pytest.approx(1 / math.gamma(1 - nu), rel=1e-15)
    # nu -> 0: exp(-x) (M_nu = exp(-x) + O(nu))
    x = np.linspace(0, 20, 41)
    np.testing.assert_allclose(mwright(x, 1e-7), np.exp(-x), rtol=1e-5)
    # nu -> 1: a spike at x = 1, mass one
    m = scipy.integrate.quad(lambda t: mwright(t, 0.999), 0, 1.02, points=[0.9, 0.98, 1.0], limit=200)[0]
    assert m == pytest.approx(1.0, abs=1e-6)
    xs = np.linspace(0, 1.1, 2001)
    assert abs(xs[np.argmax(mwright(xs, 0.999))] - 1.0) < 0.01
    # symmetric convenience: |x|
    assert mwright(-1.3, 0.4) == mwright(1.3, 0.4)
    assert isinstance(mwright(1.3, 0.4), float)
    assert mwright(np.ones((2, 3)), 0.4).shape == (2, 3)
    assert mwright(np.inf, 0.4) == 0.0 and log_mwright(np.inf, 0.4) == -np.inf
    assert np.isnan(mwright(np.nan, 0.4))


def test_underflow_region_log_is_finite():
    for nu in [0.01, 0.5, 0.9, 0.99]:
        a0 = nu ** (nu / (1 - nu)) * (1 - nu)
        x = (np.array([800.0, 5e3, 1e6]) / a0) ** (1 - nu)
        lg = log_mwright(x, nu)
        assert np.all(np.isfinite(lg)) and np.all(np.diff(lg) < 0)
        # leading saddle-point behaviour: log M = -A0 y + O(log y)
        y = x ** (1 / (1 - nu))
        assert np.all(np.abs(lg + a0 * y) < 0.02 * a0 * y)
        assert np.all(mwright(x, nu) == 0.0)


def test_log_matches_log_of_value():
    rng = np.random.default_rng(5)
    for nu in [0.02, 0.27, 0.5, 0.73, 0.97]:
        a0 = nu ** (nu / (1 - nu)) * (1 - nu)
        x = rng.uniform(0, (600 / a0) ** (1 - nu), 300)
        v = mwright(x, nu)
        assert np.all(v > 0)
        np.testing.assert_allclose(log_mwright(x, nu), np.log(v), rtol=1e-13, atol=1e-13)


@pytest.mark.parametrize("bad", [0.0, 1.0, -0.2, 1.5, float("nan"), float("inf"), None, "a", [0.5]])
def test_bad_nu_raises(bad):
    for fn in (mwright, log_mwright):
        with pytest.raises(InputError) as info:
            fn(1.0, bad)
        assert info.value.parameter == "nu"
        assert isinstance(info.value, ValueError)


def test_tables_are_cached_per_nu():
    a = mwright_tables(0.4321)
    assert mwright_tables(0.4321) is a


@settings(max_examples=50, deadline=None)
@given(nu=st.floats(1e-4, 1 - 1e-4), x=st.floats(0.0, 1e4, allow_nan=False))
def test_stress_edges(nu, x):
    lg = log_mwright(x, nu)
    assert not math.isnan(lg) and lg < math.inf
    v = mwright(x, nu)
    assert v >= 0 and math.isfinite(v)
    if v > 1e-300:
        assert lg == pytest.approx(math.log(v), abs=1e-12 * max(1.0, abs(lg)))


@settings(max_examples=40, deadline=None)
@given(nu=st.floats(0.005, 0.995), depth=st.floats(1.0, 1e5))
def test_monotone_tail_and_positive(nu, depth):
    # unimodal: beyond the mode log M decreases, down to log M ~ -depth
    a0 = nu ** (nu / (1 - nu)) * (1 - nu)
    x_end = (depth / a0) ** (1 - nu)
    x = np.linspace(0.0, x_end, 400)
    lg = log_mwright(x, nu)
    assert np.all(np.isfinite(lg))
    mode = int(np.argmax(lg))
    tail = lg[mode + 1 :]
    assert np.all(np.diff(tail) <= 1e-12 * np.maximum(1, np.abs(tail[1:])))
    if nu <= 1 / 3:
        assert mode == 0


# ---------------------------------------------------------------- the fast (interpolated) path
from granstat.special import _mwright_fast as F  # noqa: E402
from granstat.special.m_wright import FAST_MIN_SIZE, mwright_interpolant  # noqa: E402


@pytest.mark.parametrize("nu", [0.01, 0.15, 1 / 3, 0.5, 0.7, 0.9, 0.99])
def test_interpolant_matches_accurate_method(nu):
    interp = mwright_interpolant(nu)
    x = np.linspace(0.0, interp.x_hi * 0.9999, 6001)
    slow = mwright_tables(nu).log_direct(x)
    fast = interp.evaluate(x, log=True)
    allowed = np.maximum(1e-12, 10 * np.maximum(-slow, 1) / (1 - nu) * EPS)
    # half the bound: the float64 evaluation of log M ~ -500 alone costs a few ulps
    # (measured <= 0.38 of it at nu = 0.01), and the accurate method's own error
    # (<= 0.12 of it against mpmath) must still fit in the other half
    assert np.all(np.abs(fast - slow) <= 0.5 * allowed)
    beyond = np.array([interp.x_hi * 1.01, interp.x_hi * 3])
    assert np.all(interp.evaluate(beyond, log=False) == 0.0)
    np.testing.assert_array_equal(interp.evaluate(beyond, log=True), mwright_tables(nu).log_direct(beyond))


def test_interpolant_against_mpmath_table():
    data = special_reference("mwright")
    nus = data["mwright_nu"]
    for nu in np.unique(nus):
        sel = nus == nu
        x = data["mwright_x"][sel]
        logref = data["mwright_log"][sel]
        got = mwright_interpolant(nu).evaluate(np.ascontiguousarray(x), log=True)
        tol = np.array([_tolerance(nu, lr) for lr in logref])
        assert np.all(np.abs(got - logref) <= tol * np.maximum(1.0, np.abs(logref)) * 0 + tol), (nu, x)


def test_large_arrays_take_the_fast_path_and_agree():
    nu = 0.62
    x = np.linspace(0, 20, FAST_MIN_SIZE + 1)
    fast = mwright(x, nu)  # builds the interpolant
    assert nu in __import__("granstat.special.m_wright", fromlist=["_interp_cache"])._interp_cache
    slow = np.exp(mwright_tables(nu).log_direct(x))
    pos = slow > 1e-300
    np.testing.assert_allclose(fast[pos], slow[pos], rtol=2e-12)
    assert np.all(fast[~pos] < 1e-300)


@pytest.mark.parametrize("nu", [0.05, 0.5, 0.9, 0.99])
def test_fast_path_edges(nu):
    """Large arrays with NaN, +-inf, -0, negative x and the ends x_cut, x_hi of the pieces."""
    interp = mwright_interpolant(nu)
    ends = [interp.x_cut, np.nextafter(interp.x_cut, 0), interp.x_hi, np.nextafter(interp.x_hi, 0)]
    grid = np.linspace(0.0, 1.2 * interp.x_hi, 1001)
    x = np.concatenate([grid, -grid, ends, [-0.0, np.nan, np.inf, -np.inf]])
    value, log_value = mwright(x, nu), log_mwright(x, nu)
    nan = np.isnan(x)
    assert np.all(np.isnan(value[nan])) and np.all(np.isnan(log_value[nan]))
    finite = np.isfinite(x)
    direct = mwright_tables(nu).log_direct(np.abs(x[finite]))
    allowed = np.maximum(1e-12, 10 * np.maximum(-direct, 1) / (1 - nu) * EPS)
    assert np.all(np.abs(log_value[finite] - direct) <= allowed)
    v = value[finite]
    assert np.all(v >= 0) and np.all(np.isfinite(v))
    # exactly 0 from x_cut on (M < exp(-707) there), the accurate value before
    beyond = np.abs(x[finite]) >= interp.x_cut
    assert np.all(v[beyond] == 0.0) and np.all(direct[beyond] < -706.9)
    np.testing.assert_allclose(np.log(v[~beyond]), direct[~beyond], rtol=0, atol=float(np.max(allowed)))
    assert np.all(value[np.isinf(x)] == 0.0) and np.all(log_value[np.isinf(x)] == -np.inf)
    np.testing.assert_array_equal(value[:1001], value[1001:2002])  # symmetric in x


def test_nu_next_to_one():
    """1 - nu < 1e-4 is refused; just outside, arrays use the degree-16 pieces where degree 6 fails."""
    for fn in (mwright, log_mwright):
        with pytest.raises(InputError) as info:
            fn(np.ones(3), 1 - 1e-5)
        assert info.value.parameter == "nu"
    for nu in (0.9995, 1 - 1e-4):
        interp = mwright_interpolant(nu)
        assert not interp.converged  # the degree-6 pieces stop at their finest level there
        x = np.linspace(0.0, interp.x_hi * 0.9999, 20001)
        slow = mwright_tables(nu).log_direct(x)
        allowed = np.maximum(1e-12, 10 * np.maximum(-slow, 1) / (1 - nu) * EPS)
        assert np.all(np.abs(log_mwright(x, nu) - slow) <= 0.5 * allowed)
        # mass and mean of the spike (a probability density on x >= 0, mean 1/Gamma(1 + nu))
        grid = np.concatenate([np.linspace(0.0, 0.99, 20001)[:-1], np.linspace(0.99, 1.0 + 40 * (1 - nu), 200001)])
        m = mwright(grid, nu)
        assert np.trapezoid(m, grid) == pytest.approx(1.0, abs=1e-6)
        assert np.trapezoid(grid * m, grid) == pytest.approx(1 / math.gamma(1 + nu), abs=1e-6)
    assert mwright_interpolant(0.99).converged


@settings(max_examples=60, deadline=None)
@given(nu=st.floats(0.01, 0.99))
def test_methods_meet_at_the_series_limit(nu):
    """The series and the quadrature agree where they hand over (x = 0.5), also for nu one ulp
    off a value with nu (n + 1) an integer (a near-zero coefficient once stopped the series)."""
    for v in (nu, np.nextafter(nu, 1.0), np.nextafter(min(max(round(nu, 1), 0.1), 0.9), 1.0)):
        tables = mwright_tables(float(v))
        s = tables.series_x_max
        below, above = tables.log_direct(np.array([s, np.nextafter(s, 1.0)]))
        assert abs(above - below) <= 1e-13 * max(1.0, abs(below)), (v, above - below)


@settings(max_examples=30, deadline=None)
@given(nu=st.floats(0.01, 0.99), seed=st.integers(0, 2**16))
def test_fast_path_matches_accurate_method_for_any_nu(nu, seed):
    """Both interpolants against the accurate method on random x, for random orders."""
    interp = mwright_interpolant(nu)
    x = np.random.default_rng(seed).uniform(0.0, interp.x_hi, 2000)
    slow = mwright_tables(nu).log_direct(x)
    allowed = np.maximum(1e-12, 10 * np.maximum(-slow, 1) / (1 - nu) * EPS)
    assert np.all(np.abs(interp.evaluate(x, log=True) - slow) <= 0.5 * allowed)
    value = interp.evaluate(x, log=False)
    inside = np.abs(x) < interp.x_cut
    np.testing.assert_allclose(value[inside], np.exp(slow[inside]), rtol=float(np.max(allowed)), atol=0)
    assert np.all(value[~inside] == 0.0) and np.all(slow[~inside] < -706.9)
    degree16 = np.array([F.log_m_scalar(v, interp.lookup, interp.inv_cell, interp.piece_lo, interp.piece_scale,
                                        interp.coefs, interp.x_hi) for v in x[:200]])
    assert np.all(np.abs(degree16 - slow[:200]) <= 0.5 * allowed[:200])
