"""The fitting package's seams (issue 16): public maximizer, the nvarys key, the deprecated names."""

import importlib
import json
import warnings

import numpy as np
import pytest

import granstat as gs
from granstat.fitting import FitResult, failed_result, maximize_likelihood


def _result(**kw):
    return FitResult("q", "mle", {"k": 2.0}, {"k": 0.1}, ("k",), 100, loglik=-50.0, success=True, **kw)


def test_nvarys_is_the_number_of_free_parameters_and_nfree_the_degrees_of_freedom():
    result = _result(nfree=7)
    assert result.nvarys == 1
    obj = result.as_json()
    assert obj["nvarys"] == 1 and obj["nfree"] == 7
    json.dumps(obj)


def test_the_table_and_the_dataset_carry_nvarys():
    f = gs.models.get("q").rvs(400, k=2.0, seed=5)
    report = gs.fit(f / f.mean(), models=["q", "gaussian"])
    table = report.table.set_index("model")
    assert list(table["nvarys"]) == [1, 1]
    # lmfit's meanings: nfree = data points (the pooled bins of chi2) - nvarys, redchi = chisqr / nfree
    assert (table["nfree"] > 0).all()
    np.testing.assert_allclose(table["redchi"], table["chi2"] / table["nfree"])
    assert "chi2_dof" not in table.columns
    ds = report.to_xarray()
    assert ds["nvarys"].attrs["long_name"].startswith("number of free") and int(ds["nvarys"].sum()) == 2
    assert [o["nvarys"] for o in report.to_json()] == [1, 1]


def test_the_old_module_is_gone():
    with pytest.raises(ModuleNotFoundError):
        importlib.import_module("granstat.fitting.core")


def test_the_public_maximizer_and_failed_result():
    model = gs.models.get("mueth")
    f = model.rvs(1500, b=0.75, beta=1.5, seed=7)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        minimum, nll = maximize_likelihood(model, f, ["b", "beta"], {})
    assert minimum.success and minimum.nll == pytest.approx(nll(minimum.values))
    fitted = gs.fitting.fit_sample(model, f)
    assert -minimum.nll == pytest.approx(fitted.loglik, abs=1e-6)
    assert minimum.values["b"] == pytest.approx(fitted.params["b"], rel=1e-6)
    failed = failed_result(model, "mle", 3, ["b", "beta"], {}, "too few")
    assert not failed.success and failed.message == "too few" and np.isnan(failed.params["b"])
    assert failed.stderr == {"b": pytest.approx(np.nan, nan_ok=True), "beta": pytest.approx(np.nan, nan_ok=True)}


def test_fit_sample_and_fit_histogram_take_no_private_keywords():
    import inspect

    for function in (gs.fitting.fit_sample, gs.fitting.fit_histogram, maximize_likelihood):
        assert not [p for p in inspect.signature(function).parameters if p.startswith("_")], function.__name__


def _series_with_an_empty_snapshot():
    rng = np.random.default_rng(3)
    return gs.from_snapshots([{"normal_force": rng.exponential(1.0, 300)}, {"normal_force": np.zeros(0)},
                              {"normal_force": np.zeros(12)}, {"normal_force": rng.exponential(2.0, 300)}],
                             source="test")


def test_every_snapshot_is_fitted_past_one_without_contacts():
    """A series with a snapshot of no contacts (a frame before they form) or of zero forces only was refused whole
    ('snapshot 1 has no contacts to normalize'); now those are failed rows that say why, and the others are fitted.
    Asked for by name, such a snapshot is still refused."""
    ds = _series_with_an_empty_snapshot()
    with pytest.warns(gs.GranstatWarning, match="12 zero forces left out of the fit"):  # zeros="drop"
        table = gs.fit(ds, models=["gaussian", "q"]).table
    by = {k: table[table["snapshot"] == k] for k in range(4)}
    assert by[0]["success"].all() and by[3]["success"].all()
    for k in (1, 2):
        assert not by[k]["success"].any() and (by[k]["message"] == "only 0 forces: fewer than min_forces = 10").all()
    with pytest.raises(gs.InputError, match="snapshot 1 has no contacts to normalize"):
        gs.fit(ds, models=["gaussian"], snapshot=1)
    with pytest.raises(gs.InputError, match="snapshot 2: mean normal force is 0.0"):
        gs.fit(ds, models=["gaussian"], snapshot=2)
