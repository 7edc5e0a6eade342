"""granstat.fitting.uncertainty: intervals that respect the bounds, chosen as the coverage study says."""

import math

import numpy as np
import pytest

import granstat as gs


def _model(name):
    if name not in gs.models.names():
        pytest.skip(f"{name} unavailable: {gs.models.broken().get(name)}")
    return gs.models.get(name)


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
