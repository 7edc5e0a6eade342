"""Each model's density, CDF, quantile and sampler against quadrature and each other."""

import math

import numpy as np
import pytest
from scipy import integrate, stats

import granstat as gs
from granstat.models import _pdfs

#: (model, parameters) cases, including the paper's orders where a model has them.
CASES = [
    ("gaussian", {"scale": 1.0}),
    ("gaussian", {"scale": 0.37}),
    ("q", {"k": 3.0}),
    ("q", {"k": 0.7}),
    ("q-k3", {}),
    ("mueth", {"b": 0.75, "beta": 1.5}),
    ("mueth", {"b": -2.0, "beta": 0.8}),
    ("mueth-generalized", {"b": 0.98, "c": 1.1, "d": 1.8}),
    ("mueth-generalized", {"b": 1.0, "c": 2.0, "d": 3.0}),
    ("exponential", {"scale": 2.5}),
    ("stretched-exponential", {"beta": 0.6, "scale": 1.3}),
    ("stretched-exponential", {"beta": 3.0, "scale": 0.8}),
    ("neutral-fractional", {"alpha": 1.7, "scale": 1.0}),
    ("neutral-fractional", {"alpha": 0.6, "scale": 2.0}),
    ("neutral-fractional", {"alpha": 1.95, "scale": 1.0}),
    ("time-fractional", {"beta": 1.4, "scale": 1.0}),
    ("time-fractional", {"beta": 0.5, "scale": 0.7}),
    ("time-fractional", {"beta": 1.9, "scale": 1.0}),
    ("space-time-fractional", {"alpha": 1.5, "beta": 0.8, "scale": 1.0}),
    ("space-time-fractional", {"alpha": 1.8, "beta": 1.5, "scale": 1.0}),
    ("space-time-fractional", {"alpha": 0.8, "beta": 0.9, "scale": 1.0}),
]

def _cases():
    return [pytest.param(name, params, id=f"{name}-{i}") for i, (name, params) in enumerate(CASES)]


def _model(name):
    """The registered model; a model the registry lost is a failure, never a skip."""
    assert name in gs.models.available(), f"{name} is not usable: {gs.models.broken().get(name, 'not registered')}"
    return gs.models.get(name)


def _integral(func, points):
    """int_0^inf func, split at ``points`` (each piece adaptive, tight tolerances)."""
    edges = [0.0, *sorted(points), np.inf]
    total, error = 0.0, 0.0
    for a, b in zip(edges[:-1], edges[1:]):
        value, err = integrate.quad(func, a, b, limit=500, epsabs=1e-14, epsrel=1e-13)
        total, error = total + value, error + err
    return total, error


@pytest.mark.parametrize("name,params", _cases())
def test_density_integrates_to_one(name, params):
    model = _model(name)
    values = model.values(params)
    s = model.scale_of(values)
    total, error = _integral(lambda x: float(model.pdf(x, values)), [1e-3 * s, 0.5 * s, s, 2 * s, 20 * s])
    assert error < 1e-10
    assert abs(total - 1.0) < 1e-10, total


@pytest.mark.parametrize("name,params", _cases())
def test_negative_log_likelihood_is_the_sum_of_log_densities(name, params):
    """A model's ``negloglik_factory`` (precomputed statistics, sums from ln f) is -sum ln P(f_i),
    here and at nearby parameter values (a cache of a last value must follow a change), also for
    its mean-one version."""
    model = _model(name)
    values = model.values(params)
    f = model.rvs(300 if model.expensive else 4000, values, seed=11)  # the space-time law: ~0.2 ms a force
    f = np.concatenate([f, [1e-12, 1e-6, 50.0 * model.scale_of(values)]])
    nll = model.negloglik_factory(f)
    for factor in (1.0, 1.003, 1.0, 0.97, 1.01, 1.003, 1.0):  # four values of each: a cache evicts
        trial = {p: (v * factor if p not in model.fixed else v) for p, v in values.items()}
        trial = model.clip_to_bounds(trial)
        reference = -math.fsum(model.logpdf(f, trial))
        assert nll(trial) == pytest.approx(reference, rel=1e-12, abs=1e-9), (trial, nll(trial), reference)
    if model.mean_one_parameter is not None and not model.mean_is_one and len(model.free_parameters) > 1:
        nested = gs.models.mean_one(model)
        nested_values = {p: values[p] for p in nested.parameters}
        if nested.constraint_ok(nested_values):
            reference = -math.fsum(nested.logpdf(f, nested_values))
            assert nested.negloglik_factory(f)(nested_values) == pytest.approx(reference, rel=1e-12, abs=1e-9)


@pytest.mark.parametrize("name,params", _cases())
def test_cdf_matches_quadrature_and_ppf_inverts_it(name, params):
    model = _model(name)
    values = model.values(params)
    s = model.scale_of(values)
    x = s * np.array([0.05, 0.4, 1.0, 1.7, 4.0])
    direct = [integrate.quad(lambda t: float(model.pdf(t, values)), 0, xi, limit=500, epsabs=1e-13,
                             points=[xi / 2])[0] for xi in x]
    cdf = model.cdf(x, values)
    tolerance = 1e-9 if type(model).cumulative is not None else 1e-6
    np.testing.assert_allclose(cdf, direct, atol=tolerance)
    np.testing.assert_allclose(model.sf(x, values), 1 - np.asarray(direct), atol=tolerance)
    assert np.all(np.diff(model.cdf(np.linspace(0, 10 * s, 200), values)) >= -1e-12)
    q = np.array([0.01, 0.2, 0.5, 0.8, 0.99])
    np.testing.assert_allclose(model.cdf(model.ppf(q, values), values), q, atol=1e-8)


@pytest.mark.parametrize("name,params", CASES, ids=[f"{n}-{i}" for i, (n, _) in enumerate(CASES)])
def test_sampler_follows_the_density(name, params):
    model = _model(name)
    values = model.values(params)
    sample = model.rvs(3000, values, seed=11)
    assert sample.shape == (3000,) and np.all(sample >= 0)
    result = stats.kstest(sample, lambda x: model.cdf(x, values))
    assert result.pvalue > 1e-3, (name, params, result)


def test_paper_functions_and_special_cases():
    f = np.linspace(0.0, 6.0, 61)
    # q-model with k = 3 is 27/2 f^2 exp(-3 f)
    np.testing.assert_allclose(_pdfs.q_model(f, 3.0), 13.5 * f**2 * np.exp(-3 * f), rtol=1e-13, atol=1e-300)
    # Mueth amplitude from normalization, against quadrature
    mueth = gs.models.get("mueth-generalized")
    a = mueth.derived({"b": 0.98, "c": 1.1, "d": 1.8})["a"]
    raw = integrate.quad(lambda x: mueth.paper_curve(x, a=1.0, b=0.98, c=1.1, d=1.8), 0, np.inf)[0]
    assert a == pytest.approx(1 / raw, rel=1e-12)
    # the paper's unnormalized Gaussian (D = z = 1) integrates to 1/2 on f >= 0
    gauss = gs.models.get("gaussian")
    assert integrate.quad(lambda x: gauss.paper_curve(x), 0, np.inf)[0] == pytest.approx(0.5, abs=1e-12)
    assert gauss.derived({"scale": 0.5})["D"] == 0.25
    assert np.all(_pdfs.gaussian(-1.0) == 0) and np.all(_pdfs.mueth(-0.1) == 0)


def test_fractional_members_agree():
    gaussian = _model("gaussian")
    f = np.linspace(0.0, 5.0, 51)
    tf = _model("time-fractional")
    np.testing.assert_allclose(tf.pdf(f, beta=1.0, scale=0.8), gaussian.pdf(f, scale=0.8), rtol=1e-10)
    nf = _model("neutral-fractional")
    # alpha = 1 is the half-Cauchy
    np.testing.assert_allclose(nf.pdf(f, alpha=1.0, scale=1.0), 2 / (np.pi * (1 + f**2)), rtol=1e-12)
    assert nf.paper_curve(1.0, alpha=1.7, D=1.0) == pytest.approx(0.5 * nf.pdf(1.0, alpha=1.7, scale=1.0))
    assert nf.derived({"alpha": 1.7, "scale": 2.0})["D"] == pytest.approx(2.0**1.7)
    st_model = _model("space-time-fractional")
    g = np.linspace(0.1, 4.0, 12)
    np.testing.assert_allclose(st_model.pdf(g, alpha=1.6, beta=1.6, scale=1.0),
                               nf.pdf(g, alpha=1.6, scale=1.0), rtol=1e-6)


def test_rv_continuous_wrapper_and_lmfit_model():
    model = gs.models.get("q")
    rv = model.rv(k=2.0)
    assert rv.mean() == pytest.approx(1.0, rel=1e-6)
    assert rv.cdf(1.0) == pytest.approx(float(model.cdf(1.0, k=2.0)))
    assert rv.ppf(0.5) == pytest.approx(stats.gamma(2.0, scale=0.5).ppf(0.5), rel=1e-9)
    assert rv.rvs(size=5, random_state=1).shape == (5,)
    # the lmfit side: evaluation, hints and a least-squares fit of a density curve
    f = np.linspace(0.05, 4, 60)
    pars = model.guess(model.pdf(f, k=4.0), f=f)
    assert pars["k"].min == model.bounds["k"][0]
    fitted = model.fit(model.pdf(f, k=4.0), pars, f=f)
    assert fitted.params["k"].value == pytest.approx(4.0, rel=1e-6)
    fixed = gs.models.get("q-k3").make_params()
    assert fixed["k"].vary is False and fixed["k"].value == 3.0


def test_values_are_validated():
    model = gs.models.get("mueth")
    with pytest.raises(gs.InputError, match="no parameter 'gamma'"):
        model.pdf(1.0, gamma=1.0)
    with pytest.raises(gs.InputError) as info:
        model.pdf(1.0, b=2.0)
    assert info.value.parameter == "b"
    with pytest.raises(gs.InputError):
        model.ppf(1.5)
    assert math.isinf(float(model.ppf(1.0)))


def test_distribution_is_vectorized_over_shape_parameters():
    q = _model("q")
    dist = q.rv(k=1.0).dist
    # one x, two values of k: each element with its own k (not the first k twice)
    np.testing.assert_allclose(dist.pdf([0.5, 0.5], [1, 3]), [q.pdf(0.5, k=1.0), q.pdf(0.5, k=3.0)], rtol=1e-14)
    # broadcasting a column of shapes against a row of forces, every method
    nf = _model("neutral-fractional")
    ndist = nf.rv(alpha=1.5, scale=1.0).dist
    alpha = np.array([[0.6], [1.2], [1.9]])
    x = np.array([0.3, 1.0, 4.0])
    scale = np.array([1.0, 2.0, 0.5])
    for method, reference in (("pdf", nf.pdf), ("logpdf", nf.logpdf), ("cdf", nf.cdf), ("sf", nf.sf)):
        got = getattr(ndist, method)(x, alpha, scale=scale)  # the model's scale is scipy's scale
        expected = np.array([[reference(x[j], alpha=a, scale=scale[j]) for j in range(3)] for a in alpha[:, 0]])
        np.testing.assert_allclose(got, expected, rtol=1e-12, err_msg=method)
    p = np.array([0.1, 0.5, 0.9])
    expected = np.array([[nf.ppf(p[j], alpha=a, scale=1.0) for j in range(3)] for a in alpha[:, 0]])
    np.testing.assert_allclose(ndist.ppf(p, alpha), expected, rtol=1e-12)
    # a model with a numerical CDF (no closed form), two shape values in one call
    tf = _model("time-fractional")
    tdist = tf.rv(beta=1.0, scale=1.0).dist
    np.testing.assert_allclose(tdist.cdf([1.0, 1.0], [0.5, 1.5]),
                               [tf.cdf(1.0, beta=0.5, scale=1.0), tf.cdf(1.0, beta=1.5, scale=1.0)], rtol=1e-12)
    # out-of-bounds shape values are nan element by element (scipy's badvalue), the others computed
    out = dist.pdf([0.5, 0.5], [3.0, -1.0])
    assert out[0] == pytest.approx(float(q.pdf(0.5, k=3.0))) and np.isnan(out[1])
    # sampling with one k per column follows each k (variance 1/k of the gamma law with mean 1)
    draws = dist.rvs([1.0, 50.0], size=(20000, 2), random_state=np.random.default_rng(5))
    assert draws.shape == (20000, 2)
    np.testing.assert_allclose(draws.var(axis=0), [1.0, 1 / 50.0], rtol=0.08)
    np.testing.assert_allclose(draws.mean(axis=0), [1.0, 1.0], rtol=0.03)


def test_distribution_uses_only_public_scipy_mechanisms():
    from granstat.models import distribution

    dist = _model("space-time-fractional").rv(alpha=1.5, beta=0.8, scale=1.0).dist
    assert dist.shapes == "alpha, beta" and dist.numargs == 2
    assert "_shape_info" not in vars(type(dist)) and "_ShapeInfo" not in vars(distribution)
    # the constraint beta <= 1 or beta <= alpha is part of the argument check
    assert np.isnan(dist.pdf(1.0, 1.2, 1.5)) and np.isfinite(dist.pdf(1.0, 1.5, 1.2))
    with pytest.raises(ValueError, match="not yet supported"):
        stats.fit(dist, np.ones(10))


@pytest.mark.parametrize("name,params", [("gaussian", {"scale": 2.0}), ("exponential", {"scale": 0.5}),
                                         ("neutral-fractional", {"alpha": 1.6, "scale": 1.7}),
                                         ("mueth", {"b": 0.75, "beta": 1.5}), ("q-k3", {})])
def test_frozen_distribution_matches_the_model(name, params):
    """Every model freezes (a parameter named scale is scipy's scale) and agrees with itself."""
    model = _model(name)
    values = model.values(params)
    rv = model.rv(values)
    x = np.array([0.1, 0.8, 2.5])
    np.testing.assert_allclose(rv.pdf(x), model.pdf(x, values), rtol=1e-12)
    np.testing.assert_allclose(rv.logpdf(x), model.logpdf(x, values), rtol=1e-12)
    np.testing.assert_allclose(rv.cdf(x), model.cdf(x, values), rtol=1e-9)
    np.testing.assert_allclose(rv.sf(x), model.sf(x, values), rtol=1e-9)
    np.testing.assert_allclose(rv.ppf([0.2, 0.7]), model.ppf([0.2, 0.7], values), rtol=1e-8)
    if math.isfinite(model.mean(values)):
        assert rv.mean() == pytest.approx(model.mean(values), rel=1e-6)
    assert rv.rvs(size=(4, 3), random_state=2).shape == (4, 3)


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
