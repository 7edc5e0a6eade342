"""Unbinned maximum likelihood: recovery, information criteria, failure reporting."""

import math

import numpy as np
import pytest
from scipy import stats

import granstat as gs
from granstat.fitting import fit_sample
from granstat.fitting import gof

RECOVERY = [
    ("gaussian", {"scale": 0.8}),
    ("q", {"k": 2.5}),
    ("mueth", {"b": 0.7, "beta": 1.6}),
    ("mueth-generalized", {"b": 0.9, "c": 2.0, "d": 1.8}),
    ("exponential", {"scale": 1.2}),
    ("stretched-exponential", {"beta": 1.4, "scale": 1.1}),
    ("neutral-fractional", {"alpha": 1.7, "scale": 1.0}),
    ("neutral-fractional", {"alpha": 1.95, "scale": 1.0}),
    ("time-fractional", {"beta": 1.4, "scale": 1.0}),
    ("time-fractional", {"beta": 1.85, "scale": 1.0}),
]


def _model(name):
    if name not in gs.models.names():
        pytest.skip(f"{name} unavailable: {gs.models.broken().get(name)}")
    return gs.models.get(name)


@pytest.mark.parametrize("name,true", RECOVERY, ids=[f"{n}-{i}" for i, (n, _) in enumerate(RECOVERY)])
def test_recovers_parameters_within_errors(name, true):
    model = _model(name)
    f = model.rvs(6000, true, seed=5)
    result = fit_sample(model, f)
    assert result.success, result.message
    for p, v in true.items():
        se = result.stderr[p]
        assert np.isfinite(se) and se > 0, (p, result.message)
        assert abs(result.params[p] - v) < 4.5 * se, (p, result.params[p], v, se)
        assert result.ci_low[p] < result.params[p] < result.ci_high[p]
    # granstat's own criteria: AIC = 2k - 2 lnL, BIC = k ln n - 2 lnL, lnL = sum ln P(f_i)
    k = len(true)
    loglik = float(np.sum(model.logpdf(f, result.params)))
    assert result.loglik == pytest.approx(loglik, rel=1e-12)
    assert result.aic == pytest.approx(2 * k - 2 * loglik)
    assert result.bic == pytest.approx(k * math.log(f.size) - 2 * loglik)
    assert result.nobs == f.size and result.nvarys == k
    # the statistics are those of scipy on the fitted CDF
    ks = stats.kstest(f, lambda x: model.cdf(x, result.params)).statistic
    assert result.ks_stat == pytest.approx(ks, rel=1e-6, abs=1e-9)
    assert math.isnan(result.ks_pvalue)  # no naive KS p-value with fitted parameters
    assert 0 < result.redchi < 3


def test_mle_is_the_maximum_and_matches_scipy():
    rng = np.random.default_rng(2)
    f = rng.gamma(2.2, 1 / 2.2, 3000)
    result = fit_sample("q", f)
    shape, _, scale = stats.gamma.fit(f, floc=0)
    # scipy's gamma has a free scale; the q-model's mean is 1, so compare likelihoods instead:
    assert result.loglik <= np.sum(stats.gamma.logpdf(f, shape, scale=scale)) + 1e-6
    for dk in (-1e-3, 1e-3):
        worse = np.sum(gs.models.get("q").logpdf(f, k=result.params["k"] + dk))
        assert worse < result.loglik
    expo = fit_sample("exponential", f)
    assert expo.params["scale"] == pytest.approx(f.mean())
    assert expo.stderr["scale"] == pytest.approx(f.mean() / math.sqrt(f.size), rel=1e-3)


def test_large_sample_uses_subsample_search_and_full_refinement():
    model = gs.models.get("mueth-generalized")
    f = model.rvs(30000, b=0.9, c=2.0, d=1.8, seed=8)
    result = fit_sample(model, f)
    assert result.success
    # the refined point is the maximum of the full-sample likelihood
    nll = model.negloglik_factory(f)
    best = nll(result.params)
    assert -best == pytest.approx(result.loglik, rel=1e-12)
    for p in ("b", "c", "d"):
        for sign in (-1, 1):
            moved = dict(result.params, **{p: result.params[p] + sign * 0.05 * result.stderr[p]})
            if model.in_bounds(moved):
                assert nll(moved) > best - 1e-9


def test_fixed_parameters():
    f = gs.models.get("q").rvs(2000, k=3.0, seed=1)
    fixed = fit_sample("q", f, fix={"k": 3.0})
    builtin = fit_sample("q-k3", f)
    assert fixed.free == () and fixed.loglik == pytest.approx(builtin.loglik)
    assert fixed.aic == pytest.approx(-2 * fixed.loglik)
    with pytest.raises(gs.InputError, match="no parameter 'z'"):
        fit_sample("q", f, fix={"z": 1})


def test_degenerate_samples_fail_with_a_reason():
    all_equal = fit_sample("gaussian", np.ones(50))
    assert not all_equal.success and "all 50 forces are equal" in all_equal.message
    three = fit_sample("mueth", [0.5, 1.0, 1.5])
    assert not three.success and "only 3 forces" in three.message
    assert all(math.isnan(v) for v in three.params.values())
    report = gs.fit(np.ones(40), models=["gaussian", "q", "mueth-generalized"])
    assert not report.table["success"].any()
    assert report.table["rank_aic"].isna().all()


def test_zero_forces():
    rng = np.random.default_rng(4)
    f = np.append(rng.gamma(3, 1 / 3, 500), 0.0)
    with pytest.warns(gs.GranstatWarning, match="1 zero forces left out"):
        dropped = fit_sample("q", f)
    assert dropped.success and dropped.n_zero == 1 and dropped.nobs == 500
    kept_q = fit_sample("q", f, zeros="keep")
    assert not kept_q.success and "zero forces" in kept_q.message
    kept_gauss = fit_sample("gaussian", f, zeros="keep")  # positive density at f = 0
    assert kept_gauss.success and kept_gauss.nobs == 501
    with pytest.raises(gs.InputError, match="exactly zero"):
        fit_sample("q", f, zeros="error")
    with pytest.raises(gs.InputError, match="negative"):
        fit_sample("q", [-1.0, 1.0, 2.0])
    with pytest.raises(gs.InputError, match="not finite"):
        fit_sample("q", [np.nan, 1.0, 2.0])


def test_optimum_on_a_bound_is_reported():
    # exponential data: the Mueth b -> its bound region is not forced, but a q-model with k pinned
    # at the upper bound is: near-constant forces
    rng = np.random.default_rng(0)
    f = 1.0 + 1e-4 * rng.standard_normal(400)
    result = fit_sample("q", f)
    assert result.success and "at bound: k" in result.message
    assert math.isnan(result.stderr["k"])


def test_gof_statistics_by_hand():
    cdf = np.array([0.1, 0.4, 0.5, 0.9])
    assert gof.ks_statistic(cdf) == pytest.approx(0.25)
    u = np.sort(np.random.default_rng(0).uniform(size=200))
    i = np.arange(1, 201)
    manual = -200 - np.sum((2 * i - 1) * (np.log(u) + np.log(1 - u[::-1]))) / 200
    assert gof.ad_statistic(u, 1 - u) == pytest.approx(manual)
    chi2, red, dof = gof.pearson_chi2(np.array([10, 20, 30, 1]), np.array([12.0, 18.0, 28.0, 3.0]), 1)
    # the last bin (E = 3 < 5) is pooled with the one before
    assert dof == 2 and chi2 == pytest.approx(4 / 12 + 4 / 18 + 0 / 31)
    assert red == pytest.approx(chi2 / 2)


def test_wrong_model_at_a_bound_says_so():
    if "time-fractional" not in gs.models.names():
        pytest.skip("time-fractional unavailable")
    # exponential forces: the time-fractional optimum runs to beta -> 0 (M_nu -> exp(-x))
    f = gs.models.get("exponential").rvs(3000, scale=1.0, seed=3)
    result = fit_sample("time-fractional", f)
    assert result.success and "at bound: beta" in result.message
    assert math.isnan(result.stderr["beta"]) and np.isfinite(result.stderr["scale"])


def test_hessian_holds_a_parameter_at_its_bound():
    """A parameter within two steps of its bound is held; the others get the conditional covariance."""
    from granstat.fitting.optimize import hessian_stderr

    def nll(v):  # Gaussian in (a, b) with correlation: conditional variance of a given b is 1/4
        a, b = v["a"] - 1.0, v["b"] - 0.5
        return 0.5 * (4.0 * a * a + 2.0 * a * b + 3.0 * b * b)

    cov, note = hessian_stderr(nll, {"a": 1.0, "b": 0.5}, ["a", "b"], {"b": (0.0, 1.0)})
    np.testing.assert_allclose(cov, np.linalg.inv([[4.0, 1.0], [1.0, 3.0]]), rtol=1e-6)
    assert note == ""
    cov, note = hessian_stderr(nll, {"a": 1.0, "b": 1e-7}, ["a", "b"], {"b": (0.0, 1.0)})
    assert cov[0, 0] == pytest.approx(0.25, rel=1e-6) and np.isnan(cov[1, 1]) and np.isnan(cov[0, 1])
    assert "b held at its bound" in note
