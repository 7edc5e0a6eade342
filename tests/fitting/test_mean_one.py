"""Mean-one versions of the models: one parameter fixed by <f> = 1 (issue 14, "Mean one")."""

import math

import numpy as np
import pytest
from scipy import integrate

import granstat as gs
from granstat.models import ForceModel, mean_one


def _name(name):
    if name not in gs.models.names():
        pytest.skip(f"{name} unavailable: {gs.models.broken().get(name)}")
    return name


@pytest.mark.parametrize("name,shape,fixed", [
    ("time-fractional", {"beta": 1.4}, "scale"),
    ("neutral-fractional", {"alpha": 1.5}, "scale"),
    ("space-time-fractional", {"alpha": 1.8, "beta": 1.2}, "scale"),
    ("mueth", {"b": 0.75}, "beta"),
    ("mueth-generalized", {"b": 0.9, "c": 2.0}, "d"),
    ("stretched-exponential", {"beta": 1.4}, "scale"),
])
def test_mean_one_version_has_one_parameter_fewer_and_mean_one(name, shape, fixed):
    base = gs.models.get(_name(name))
    model = mean_one(name)
    assert model.name == base.name and model.parameters == tuple(p for p in base.parameters if p != fixed)
    values = model.values(shape)
    full = dict(values, **{fixed: model.derived(values)[fixed]})
    # the density is the base model's at the solved value, and its mean (by quadrature) is 1
    f = np.array([0.1, 0.7, 1.3, 3.0])
    np.testing.assert_allclose(model.pdf(f, values), base.pdf(f, full), rtol=1e-14)
    s = base.scale_of(full)
    pieces = [(0, s), (s, 10 * s), (10 * s, 1e3 * s), (1e3 * s, np.inf)]
    first = sum(integrate.quad(lambda x: x * float(base.pdf(x, full)), a, b, limit=500, epsabs=1e-12)[0]
                for a, b in pieces)
    assert first == pytest.approx(1.0, rel=1e-7)
    assert model.mean(values) == pytest.approx(1.0, rel=1e-9)


def test_models_without_free_shape_fix_their_scale_and_q_is_its_own_version():
    gauss = mean_one("gaussian")
    assert gauss.free_parameters == () and gauss.fixed["scale"] == pytest.approx(math.sqrt(math.pi) / 2)
    assert mean_one("exponential").fixed["scale"] == pytest.approx(1.0)
    assert type(mean_one("q")) is type(gs.models.get("q"))


def test_no_mean_one_version_where_the_mean_is_infinite():
    model = mean_one(_name("neutral-fractional"))
    assert not model.constraint_ok({"alpha": 0.9}) and model.constraint_ok({"alpha": 1.1})
    assert model.mean(alpha=0.9) == math.inf
    assert np.isnan(model.pdf([1.0], alpha=0.9)).all()
    f = gs.models.get("neutral-fractional").rvs(1500, alpha=0.9, scale=1.0, seed=1)
    report = gs.fit(f / f.mean(), models=["neutral-fractional"], mean_one=True)
    result = report.result("neutral-fractional")
    assert result.params["alpha"] > 1.0  # searched only where the mean exists


def test_fit_mean_one_table():
    f = gs.models.get(_name("time-fractional")).rvs(2500, beta=1.4, scale=1.3, seed=2)
    f = f / f.mean()
    models = ["gaussian", "time-fractional", "q", "mueth"]
    free, fixed = gs.fit(f, models=models), gs.fit(f, models=models, mean_one=True)
    a, b = free.table.set_index("model"), fixed.table.set_index("model")
    assert not a["mean_one"].any() and b["mean_one"].all()
    assert list(b["nvarys"]) == [0, 1, 1, 1] and list(a["nvarys"]) == [1, 2, 1, 2]
    np.testing.assert_allclose(b["mean"], 1.0, rtol=1e-8)
    assert a.loc["gaussian", "mean"] != pytest.approx(1.0, rel=1e-3)  # the free Gaussian's mean is not 1
    assert b.loc["q", "loglik"] == pytest.approx(a.loc["q", "loglik"], rel=1e-12)
    # Mueth's MLE matches the sample mean already (d is the natural parameter of exp(-d f)):
    # the mean-one fit reaches the same likelihood with one parameter fewer
    assert b.loc["mueth", "loglik"] == pytest.approx(a.loc["mueth", "loglik"], abs=1e-3)
    assert b.loc["mueth", "aic"] == pytest.approx(a.loc["mueth", "aic"] - 2, abs=2e-3)
    assert b.loc["time-fractional", "loglik"] <= a.loc["time-fractional", "loglik"] + 1e-6
    assert b.loc["time-fractional", "scale"] == pytest.approx(math.gamma(0.5 * b.loc["time-fractional", "beta"] + 1))


def test_a_model_without_a_mean_one_parameter_is_skipped_with_a_reason():
    class Shapeless(ForceModel):
        name = "shapeless"
        parameters = ("k",)
        bounds = {"k": (0.5, 10.0)}
        defaults = {"k": 2.0}
        mean_one_parameter = None
        density = staticmethod(lambda f, k=2.0: k * np.exp(-k * np.asarray(f, dtype=float)))

    with pytest.raises(gs.InputError, match="no mean-one version") as info:
        mean_one(Shapeless)
    assert info.value.parameter == "mean_one"
    report = gs.fit(np.random.default_rng(0).exponential(1.0, 200), models=[Shapeless, "q"], mean_one=True)
    row = report.result("shapeless")
    assert not row.success and "skipped" in row.message and "no mean-one version" in row.message
    assert report.result("q").success
    with pytest.raises(gs.InputError, match="mean_one"):
        gs.fit(np.ones(20), models="q", mean_one="yes")
