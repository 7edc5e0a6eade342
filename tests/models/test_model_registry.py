"""The model registry: built-ins, lookup errors, broken and third-party plugins."""

import json
import os
import subprocess
import sys
import textwrap
import warnings

import pytest

import granstat as gs
from granstat import _plugins
from conftest import pip_install_throwaway
from granstat.models import registry


def test_builtins_listed_in_order():
    names = gs.models.names()
    for name in ("gaussian", "q", "q-k3", "mueth", "mueth-generalized", "exponential", "stretched-exponential"):
        assert name in names
    order = [n for n in registry.BUILTIN_MODELS if n in names]
    assert names[: len(order)] == order
    assert gs.models.available() == names
    for name in names:
        cls = gs.models.get_model(name)
        assert cls.name == name and cls.equation and cls.parameters
        assert issubclass(cls, gs.models.ForceModel)


def test_models_and_sources_are_listed_the_same_way():
    """available() names, get_source/get_model classes, get/open_source instances, broken() reasons."""
    for listing in (gs.models.available(), gs.sources.available()):
        assert isinstance(listing, list) and listing and all(isinstance(n, str) for n in listing)
    for registry_module in (gs.models, gs.sources):
        assert isinstance(registry_module.broken(), dict) and callable(registry_module.refresh)
    assert gs.models.get_model("q") is gs.models.get_model(gs.models.get("q"))
    source_cls = gs.sources.get_source("csv")
    assert isinstance(source_cls, type) and gs.sources.get_source(source_cls) is source_cls
    model = gs.models.get("q", prefix="a_")
    assert model.prefix == "a_" and "a_k" in model.make_params()
    with pytest.raises(gs.InputError, match="with a model instance"):
        gs.models.get(model, prefix="b_")


def test_available_models_is_gone():
    assert not hasattr(gs.models, "available_models")


def test_lookup_accepts_names_classes_and_instances():
    model = gs.models.get("q")
    assert gs.models.get(model) is model
    assert isinstance(gs.models.get(type(model)), type(model))
    with pytest.raises(gs.InputError, match="unknown model 'nope'; available: gaussian"):
        gs.models.get("nope")
    with pytest.raises(gs.InputError):
        gs.models.get(int)


def test_broken_and_duplicate_plugins_warn(monkeypatch):
    class FakeEP:
        def __init__(self, name, value, target=None, error=None):
            self.name, self.value, self._target, self._error = name, value, target, error

        def load(self):
            if self._error:
                raise self._error
            return self._target

    fakes = [FakeEP("zzz", "zzz:Z", error=RuntimeError("boom")), FakeEP("q", "other:Q", object),
             FakeEP("notamodel", "x:Y", int)]
    monkeypatch.setattr(_plugins, "entry_points", lambda group: fakes)
    registry.refresh()
    try:
        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always")
            names = gs.models.names()
        text = " | ".join(str(w.message) for w in caught)
        assert "zzz" in text and "boom" in text and "registered twice" in text and "notamodel" in text
        assert "zzz" not in names and "notamodel" not in names
        with pytest.raises(gs.InputError, match="installed but cannot be used.*boom"):
            gs.models.get("zzz")
        assert "zzz" in gs.models.broken()
    finally:
        monkeypatch.undo()
        registry.refresh()


PLUGIN_SETUP = """
[build-system]
requires = ["setuptools"]
build-backend = "setuptools.build_meta"

[project]
name = "lognormal-model-test"
version = "0.1"

[project.entry-points."granstat.models"]
lognormal = "lognormal_model_test.models:LogNormal"
"""

PLUGIN_SOURCE = '''
import numpy as np
from scipy import special as sc
from granstat.models import ForceModel


def lognormal_pdf(f, mu=0.0, sigma=1.0):
    f = np.asarray(f, dtype=float)
    with np.errstate(divide="ignore"):
        z = (np.log(f) - mu) / sigma
        return np.where(f > 0, np.exp(-0.5 * z * z) / (f * sigma * np.sqrt(2 * np.pi)), 0.0)


def lognormal_cdf(f, mu=0.0, sigma=1.0):
    f = np.maximum(np.asarray(f, dtype=float), 1e-300)
    return 0.5 * sc.erfc(-(np.log(f) - mu) / (sigma * np.sqrt(2)))


class LogNormal(ForceModel):
    name = "lognormal"
    description = "log-normal law (third-party test plugin)"
    equation = "P(f) = exp(-(ln f - mu)^2 / (2 sigma^2)) / (f sigma sqrt(2 pi))"
    parameters = ("mu", "sigma")
    bounds = {"mu": (-5.0, 5.0), "sigma": (1e-3, 10.0)}
    defaults = {"mu": 0.0, "sigma": 1.0}
    density = staticmethod(lognormal_pdf)
    cumulative = staticmethod(lognormal_cdf)

    def initial_guess(self, f):
        return {"mu": float(np.mean(np.log(f))), "sigma": float(np.std(np.log(f)))}
'''


@pytest.fixture(scope="module")
def model_plugin_site(tmp_path_factory):
    """pip-install (offline, --target) a throwaway package that registers a model."""
    return pip_install_throwaway(tmp_path_factory.mktemp("modelplugin"), PLUGIN_SETUP, "lognormal_model_test",
                                 {"models": PLUGIN_SOURCE})


def test_third_party_model_is_listed_and_fits(model_plugin_site, tmp_path):
    script = textwrap.dedent(
        """
        import json, numpy as np, warnings
        warnings.simplefilter("ignore")
        import granstat as gs
        rng = np.random.default_rng(3)
        f = rng.lognormal(-0.2, 0.5, 4000)
        report = gs.fit(f, models=["lognormal", "gaussian"])
        r = report.result("lognormal")
        print(json.dumps({"names": gs.models.names(), "params": r.params, "stderr": r.stderr,
                          "success": r.success, "rank": report.table.set_index("model")["rank_aic"].to_dict()}))
        """
    )
    env = dict(os.environ, PYTHONPATH=str(model_plugin_site))
    out = subprocess.run([sys.executable, "-c", script], env=env, capture_output=True, text=True, check=True)
    result = json.loads(out.stdout.strip().splitlines()[-1])
    assert "lognormal" in result["names"] and result["names"][0] == "gaussian"
    assert result["success"]
    assert abs(result["params"]["mu"] - (-0.2)) < 4 * result["stderr"]["mu"] + 1e-3
    assert abs(result["params"]["sigma"] - 0.5) < 4 * result["stderr"]["sigma"] + 1e-3
    assert result["rank"] == {"lognormal": 1.0, "gaussian": 2.0}
    # the CLI lists it too
    out = subprocess.run([sys.executable, "-m", "granstat.cli", "models"], env=env, capture_output=True,
                         text=True, check=True)
    assert "lognormal" in out.stdout and "mu, sigma" in out.stdout


def test_every_model_meets_the_fitting_protocol_and_fitting_calls_only_it():
    """What granstat.fitting calls on a model is declared in granstat.models.hooks.Fittable."""
    import pathlib
    import re

    from granstat.models.hooks import Fittable

    for name in gs.models.available():
        assert isinstance(gs.models.get(name), Fittable), name
    assert isinstance(gs.models.mean_one("neutral-fractional"), Fittable)
    declared = {n for klass in Fittable.__mro__ for n in vars(klass)} | set(Fittable.__annotations__)
    fitting = pathlib.Path(gs.__file__).parent / "fitting"
    called = set()
    for path in fitting.glob("*.py"):
        text = path.read_text()
        called |= set(re.findall(r"\bmodel\.(\w+)", text)) | set(re.findall(r"type\(model\)\.(\w+)", text))
        called |= set(re.findall(r"getattr\(model, \"(\w+)\"", text))
    assert called, "no model calls found in granstat/fitting: the scan is broken"
    assert called <= declared, f"granstat.fitting calls undeclared model members: {sorted(called - declared)}"
