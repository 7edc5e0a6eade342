"""Binned fits: the Poisson likelihood of P(f) counts, from raw forces, a P(f) dataset or published arrays."""

import math

import numpy as np
import pytest
from scipy import special as sc

import granstat as gs
from granstat.fitting import bin_probabilities, fit_histogram


@pytest.fixture(scope="module")
def mueth_sample():
    return gs.models.get("mueth-generalized").rvs(20000, b=0.9, c=2.0, d=1.8, seed=1)


def test_binned_fit_of_a_force_distribution(mueth_sample):
    dist = gs.force_distribution(mueth_sample, bins=30)
    report = gs.fit(dist, models=["mueth-generalized", "q"], method="binned")
    best = report.best("aic")
    assert best.model == "mueth-generalized" and best.method == "binned" and best.likelihood == "poisson"
    for p, v in {"b": 0.9, "c": 2.0, "d": 1.8}.items():
        assert abs(best.params[p] - v) < 4.5 * best.stderr[p]
    # lnL is the Poisson likelihood of the counts; AIC/BIC use n = sum of counts
    counts = dist["count"].values
    edges = np.append(dist["bin_left"].values, dist["bin_right"].values[-1])
    expected = dist.attrs["n_total"] * bin_probabilities(gs.models.get(best.model), best.params, edges)
    loglik = np.sum(sc.xlogy(counts, expected) - expected - sc.gammaln(counts + 1))
    assert best.loglik == pytest.approx(loglik, rel=1e-10)
    assert best.nobs == counts.sum()
    assert best.aic == pytest.approx(2 * 3 - 2 * loglik)
    assert best.bic == pytest.approx(3 * math.log(counts.sum()) - 2 * loglik)
    assert 0.3 < best.redchi < 2.5
    assert math.isnan(best.ks_stat)  # no raw forces: no KS
    assert report.attrs["method"] == "binned"


def test_published_histogram_arrays_and_free_amplitude(mueth_sample):
    dist = gs.force_distribution(mueth_sample, bins=25)
    edges = np.append(dist["bin_left"].values, dist["bin_right"].values[-1])
    density = dist["density"].values  # a published curve: densities, not counts
    counts = density * np.diff(edges) * mueth_sample.size
    report = gs.fit((edges, counts), models="mueth-generalized", free_amplitude=True)
    result = report.results[0]
    assert result.success and result.nvarys == 4 and "amplitude" in result.params
    assert result.params["amplitude"] == pytest.approx(1.0, abs=5 * result.stderr["amplitude"])
    assert result.derived["a"] == pytest.approx(4.0, rel=0.1)


def test_raw_forces_binned_agree_with_mle():
    f = gs.models.get("q").rvs(8000, k=2.0, seed=3)
    binned = gs.fit(f, models="q", method="binned").results[0]
    mle = gs.fit(f, models="q").results[0]
    assert binned.params["k"] == pytest.approx(mle.params["k"], abs=3 * mle.stderr["k"])
    assert np.isfinite(binned.ks_stat)  # raw forces were available


def test_bin_probabilities_by_quadrature_match_the_cdf():
    model = gs.models.get("stretched-exponential")
    values = {"beta": 0.7, "scale": 1.2}
    edges = np.geomspace(1e-3, 30, 21)
    by_cdf = np.diff(model.cdf(edges, values))

    class NoCDF(type(model)):
        name = "stretched-no-cdf"
        cumulative = None

    np.testing.assert_allclose(bin_probabilities(NoCDF(), values, edges), by_cdf, rtol=1e-9, atol=1e-14)


def test_bad_histograms_are_refused_or_fail():
    with pytest.raises(gs.InputError, match="one edge more"):
        fit_histogram("q", [0.1, 1, 2], [1, 2, 3])
    with pytest.raises(gs.InputError, match="increasing"):
        fit_histogram("q", [0.1, 1, 0.5], [1, 2])
    with pytest.raises(gs.InputError, match="counts"):
        fit_histogram("q", [0.1, 1, 2], [1, -2])
    one_bin = fit_histogram("q", [0.1, 1, 2], [0, 50])
    assert not one_bin.success and "one bin" in one_bin.message
    empty = fit_histogram("q", [0.1, 1, 2], [0, 0])
    assert not empty.success and "no counts" in empty.message
