"""Regression tests for the defects of the independent audit (issue 14), each failing on the code before it."""

import math

import numpy as np
import pytest
from scipy import integrate
from scipy.interpolate import CubicSpline

import granstat as gs
from granstat.fitting.optimize import UniformSpline


def _model(name):
    if name not in gs.models.names():
        pytest.skip(f"{name} unavailable: {gs.models.broken().get(name)}")
    return gs.models.get(name)


# --------------------------------------------------------------------------- (1) spline end point
def test_uniform_spline_is_exact_at_every_knot_including_the_last():
    grid = np.linspace(0.0, 1.0, 11)
    spline = UniformSpline(0.0, 0.1, CubicSpline(grid, grid**2).c)
    np.testing.assert_allclose(spline(grid), grid**2, rtol=0, atol=1e-14)  # t = 1 gave 0.81
    # between the knots it is scipy's spline; beyond the ends it clamps to the end values
    t = np.linspace(0.0, 1.0, 101)
    np.testing.assert_allclose(spline(t), CubicSpline(grid, grid**2)(t), atol=1e-14)
    assert spline(np.array([1.5]))[0] == pytest.approx(1.0) and spline(np.array([-0.5]))[0] == pytest.approx(0.0)


# --------------------------------------------------------------------------- (2) numerical CDF knots
@pytest.mark.parametrize("name,params", [
    ("time-fractional", {"beta": 1.4, "scale": 1.0}),
    ("time-fractional", {"beta": 0.5, "scale": 0.7}),
    ("space-time-fractional", {"alpha": 1.6, "beta": 0.9, "scale": 1.3}),
])
def test_numerical_cdf_near_the_merged_knots(name, params):
    """Around x = 0.1 scale (the knot geometric and linear panels share) and x = 10 scale (its image in
    u = 1/x), the interpolated CDF and sf agree with quadrature of the pdf."""
    model = _model(name)
    values = model.values(params)
    s = values["scale"]
    pdf = lambda t: float(model.pdf(t, values))  # noqa: E731
    x = s * np.array([0.095, 0.0999, 0.1, 0.1001, 0.103])
    direct = np.array([integrate.quad(pdf, 0, xi, epsabs=1e-15, epsrel=1e-13, limit=200)[0] for xi in x])
    np.testing.assert_allclose(model.cdf(x, values), direct, rtol=0, atol=1e-8)
    # the slope of the CDF at the knot is the density (it was off by 8-26 %)
    h = 1e-6 * s
    slope = (model.cdf(0.1 * s + h, values) - model.cdf(0.1 * s - h, values)) / (2 * h)
    assert slope == pytest.approx(pdf(0.1 * s), rel=1e-3)
    x = s * np.array([9.5, 9.99, 10.0, 10.01, 10.3])
    tail = np.array([integrate.quad(pdf, xi, 4 * xi, epsabs=0, epsrel=1e-12, limit=200)[0]
                     + integrate.quad(pdf, 4 * xi, np.inf, epsabs=0, epsrel=1e-12, limit=200)[0] for xi in x])
    measurable = tail > 1e-30  # the light M-Wright tails underflow the sf tables far out
    np.testing.assert_allclose(model.sf(x, values)[measurable], tail[measurable], rtol=1e-4, atol=0)


def test_merge_knots():
    from granstat.models.numeric_cdf import LOWER_EDGES, merge_knots

    assert np.all(np.diff(LOWER_EDGES) > 1e-6 * LOWER_EDGES[1:])
    merged = merge_knots(np.array([0.3, 0.1, 0.09999999999999999, 0.0, 0.2]))
    np.testing.assert_array_equal(merged, [0.0, 0.09999999999999999, 0.2, 0.3])


# --------------------------------------------------------------------------- (3) means that do not exist
@pytest.mark.parametrize("name,params", [
    ("neutral-fractional", {"alpha": 0.8, "scale": 1.0}),   # gave -3.54
    ("neutral-fractional", {"alpha": 1.0, "scale": 1.0}),   # the folded Cauchy law: gave 92.3
    ("space-time-fractional", {"alpha": 0.8, "beta": 0.9, "scale": 1.0}),
])
def test_mean_is_infinite_where_the_tail_makes_it_diverge(name, params):
    model = _model(name)
    assert model.tail_index(model.values(params)) <= 1.0
    assert model.mean(params) == math.inf


@pytest.mark.parametrize("name,params", [
    ("gaussian", {"scale": 0.37}), ("exponential", {"scale": 2.5}),
    ("stretched-exponential", {"beta": 0.6, "scale": 1.3}), ("q", {"k": 0.7}),
    ("mueth", {"b": -2.0, "beta": 0.8}), ("mueth-generalized", {"b": 0.98, "c": 1.1, "d": 1.8}),
    ("neutral-fractional", {"alpha": 1.3, "scale": 2.0}), ("time-fractional", {"beta": 0.5, "scale": 0.7}),
    ("space-time-fractional", {"alpha": 1.8, "beta": 1.5, "scale": 1.2}),
])
def test_finite_means_match_quadrature(name, params):
    model = _model(name)
    values = model.values(params)
    s = model.scale_of(values)
    pieces = [(0, s), (s, 10 * s), (10 * s, 1e3 * s), (1e3 * s, np.inf)]
    direct = sum(integrate.quad(lambda x: x * float(model.pdf(x, values)), a, b, limit=500, epsabs=1e-13,
                                epsrel=1e-12)[0] for a, b in pieces)
    assert model.mean(values) == pytest.approx(direct, rel=1e-7)


def test_default_tail_index_is_estimated_from_the_density():
    from granstat.models import ForceModel

    neutral = _model("neutral-fractional")
    for alpha in (0.7, 1.0, 1.6):
        assert ForceModel.tail_index(neutral, neutral.values(alpha=alpha)) == pytest.approx(alpha, abs=1e-5)
    for name in ("gaussian", "mueth-generalized", "time-fractional"):
        model = _model(name)
        assert ForceModel.tail_index(model, model.values()) == math.inf


def test_fit_table_reports_the_implied_mean():
    f = _model("neutral-fractional").rvs(1500, alpha=0.9, scale=1.0, seed=1)
    report = gs.fit(f, models=["neutral-fractional", "q", "gaussian"])
    table = report.table.set_index("model")
    assert table.loc["neutral-fractional", "mean"] == math.inf  # alpha ~ 0.9
    assert table.loc["q", "mean"] == pytest.approx(1.0)
    gauss = report.result("gaussian")
    assert table.loc["gaussian", "mean"] == pytest.approx(2 * gauss.params["scale"] / math.sqrt(math.pi))
    assert "mean=inf" in report.format()


# --------------------------------------------------------------------------- (4) intervals within the bounds
def test_intervals_never_cross_a_bound():
    """Generalized Mueth near b = 1: Wald upper limits of b past 1 (1.0007-1.006 here) become profile
    limits <= 1; every interval of every parameter lies within its bounds, whatever the method."""
    model = _model("mueth-generalized")
    crossed = 0
    for seed in (10, 11, 15):
        f = model.rvs(1000, b=0.98, c=1.1, d=1.8, seed=seed)
        for intervals in ("wald", "auto"):
            result = gs.fitting.fit_sample(model, f, intervals=intervals)
            b, se = result.params["b"], result.stderr["b"]
            crossed += b + 1.96 * se > 1.0
            # intervals="auto" profiles every parameter of this model below n = 2000
            assert ("profile for b" in result.ci_method) if intervals == "wald" else result.ci_method == "profile"
            for p in result.free:
                low, high = model.bounds[p]
                assert low <= result.ci_low[p] <= result.params[p] <= result.ci_high[p] <= high, (seed, p)
            # the profile limit is where -ln L has risen by chi2_1(0.95)/2 with c, d re-optimized
            assert result.ci_low["b"] < b - 1.96 * se < b
    assert crossed == 6


def test_estimate_on_a_bound_gets_a_one_sided_profile_interval():
    model = _model("time-fractional")
    f = gs.models.get("exponential").rvs(3000, scale=1.0, seed=3)  # beta runs to its lower bound
    result = gs.fitting.fit_sample(model, f)
    assert "at bound: beta" in result.message and math.isnan(result.stderr["beta"])
    assert result.ci_low["beta"] == model.bounds["beta"][0]
    assert model.bounds["beta"][0] < result.ci_high["beta"] < 0.5


def test_transformed_wald_interval_maps_onto_the_bounds():
    from granstat.fitting import FitResult
    from granstat.fitting.uncertainty import transformed_wald

    model = _model("space-time-fractional")
    result = FitResult(model.name, "mle", {"alpha": 1.95, "beta": 1.2, "scale": 1.0},
                       {"alpha": 0.1, "beta": 0.05, "scale": 0.02}, ("alpha", "beta", "scale"), 100)
    transformed_wald(model, result, ["alpha", "scale"])
    assert model.bounds["alpha"][0] < result.ci_low["alpha"] < 1.95 < result.ci_high["alpha"] < 2.0
    # small errors: the plain Wald interval
    assert result.ci_low["scale"] == pytest.approx(1.0 - 1.96 * 0.02, rel=1e-3)
    assert "transformed wald for alpha, scale" in result.ci_method


def test_auto_intervals_follow_the_coverage_study():
    generalized = _model("mueth-generalized")
    assert generalized.interval_method(1000) == "profile" and generalized.interval_method(2000) == "wald"
    assert _model("time-fractional").interval_method(500) == "wald"
    f = generalized.rvs(800, b=0.9, c=2.0, d=1.8, seed=4)
    auto = gs.fitting.fit_sample(generalized, f)
    profile = gs.fitting.fit_sample(generalized, f, intervals="profile")
    assert auto.ci_method == "profile"
    for p in auto.free:
        assert auto.ci_low[p] == pytest.approx(profile.ci_low[p]) and auto.ci_high[p] == pytest.approx(profile.ci_high[p])
