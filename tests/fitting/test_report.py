"""The report: table, ranks, xarray/netCDF/CSV/JSON, bootstrap, datasets and the command line."""

import json
import math

import numpy as np
import pandas as pd
import pytest
import xarray as xr

import granstat as gs
from granstat.cli import main
from granstat.fitting import CRITERIA

MODELS = ["gaussian", "q", "q-k3", "mueth", "exponential"]


@pytest.fixture(scope="module")
def dataset():
    rng = np.random.default_rng(9)
    snapshots = [{"normal_force": rng.gamma(3, 1 / 3, 1500) * 20.0, "applied_load": 0.0},
                 {"normal_force": rng.exponential(1.0, 1200) * 50.0, "applied_load": 490.0}]
    return gs.from_snapshots(snapshots, source="test")


@pytest.fixture(scope="module")
def report(dataset):
    return gs.fit(dataset, models=MODELS)


def test_table_ranks_and_directions(report):
    table = report.table
    assert isinstance(table, pd.DataFrame) and len(table) == 2 * len(MODELS)
    for column in ("snapshot", "model", "method", "success", "nobs", "loglik", "aic", "bic", "chi2", "redchi",
                   "ks_stat", "ad_stat", "ks_pvalue", "k", "k_stderr", "scale", "rank_aic", "rank_bic", "message"):
        assert column in table.columns, column
    assert CRITERIA["aic"] == "lower" and CRITERIA["loglik"] == "higher"
    assert table.attrs["criteria"] == CRITERIA and "BIC = k ln n - 2 ln L" in table.attrs["formulas"]
    for _, rows in table.groupby("snapshot"):
        assert sorted(rows["rank_aic"]) == list(range(1, len(MODELS) + 1))
        best = rows.loc[rows["aic"].idxmin()]
        assert best["rank_aic"] == 1
        assert rows.loc[rows["loglik"].idxmax(), "rank_loglik"] == 1
    assert report.best("aic", snapshot=0).model in ("q", "q-k3")
    assert report.best("aic", snapshot=1).model in ("exponential", "q")  # q with k ~ 1 is the exponential
    with pytest.raises(gs.InputError, match="unknown criterion"):
        report.best("r2")


def test_xarray_netcdf_csv_json(report, tmp_path):
    ds = report.to_xarray()
    assert set(ds["value"].dims) == {"snapshot", "model", "param"}
    assert list(ds["model"].values) == MODELS and list(ds["snapshot"].values) == [0, 1]
    assert ds["param_kind"].sel(model="q-k3", param="k").item() == "fixed"
    assert ds["param_kind"].sel(model="q", param="k").item() == "free"
    assert ds["param_kind"].sel(model="mueth", param="a").item() == "derived"
    assert ds["aic"].sel(snapshot=1, model="exponential").item() == pytest.approx(
        report.result("exponential", 1).aic)
    assert ds["rank_aic"].attrs["direction"] == "lower"
    path = tmp_path / "fits.nc"
    report.to_netcdf(path)
    back = xr.open_dataset(path)
    xr.testing.assert_allclose(back["value"], ds["value"])
    assert back["message"].sel(snapshot=0, model="q").item() == ds["message"].sel(snapshot=0, model="q").item()
    back.close()
    report.to_csv(tmp_path / "fits.csv")
    csv = pd.read_csv(tmp_path / "fits.csv")
    assert list(csv["model"]) == list(report.table["model"])
    objects = report.to_json()
    required = {"snapshot", "model", "method", "params", "stderr", "nobs", "chi2", "redchi", "aic", "bic",
                "ks_stat", "ks_pvalue", "success", "message"}
    assert all(required <= set(o) for o in objects)
    json.dumps(objects)  # strictly serializable (NaN -> null)
    assert objects[0]["ks_pvalue"] is None


def test_bootstrap_pvalues_and_intervals():
    f = gs.models.get("q").rvs(400, k=3.0, seed=2)
    report = gs.fit(f, models=["q", "exponential"], bootstrap=40, seed=1)
    q, expo = report.result("q"), report.result("exponential")
    assert q.ci_method == "bootstrap" and q.info["bootstrap"] == 40
    assert q.ci_low["k"] < q.params["k"] < q.ci_high["k"]
    assert q.ks_pvalue > 0.05 and q.ad_pvalue > 0.05       # the right model
    assert expo.ks_pvalue < 0.05 and expo.ad_pvalue < 0.05  # the wrong one, with (1 + 0) / 41 floor
    assert expo.ks_pvalue >= 1 / 41
    with pytest.raises(gs.InputError, match="bootstrap"):
        gs.fit(f, models="q", bootstrap=1)


def test_profile_intervals():
    f = gs.models.get("exponential").rvs(300, scale=2.0, seed=4)
    result = gs.fit(f, models="exponential", intervals="profile").results[0]
    assert result.ci_method == "profile"
    # exact profile interval of the exponential mean from -lnL(s) = n ln s + sum f / s
    n, total = f.size, f.sum()
    nll = lambda s: n * math.log(s) + total / s  # noqa: E731
    best = nll(result.params["scale"])
    for bound in (result.ci_low["scale"], result.ci_high["scale"]):
        assert nll(bound) - best == pytest.approx(0.5 * 3.841458820694124, abs=1e-4)


def test_dataset_snapshots_walls_and_options(dataset):
    one = gs.fit(dataset, models="q", snapshot=1)
    assert one.snapshots == [1] and one.results[0].nobs == 1200
    with pytest.raises(gs.InputError):
        gs.fit(dataset, models="q", snapshot=5)
    with pytest.raises(gs.InputError, match="method"):
        gs.fit(dataset, models="q", method="lsq")
    with pytest.raises(gs.InputError, match="unknown model"):
        gs.fit(dataset, models="q,nope")
    fixed = gs.fit(dataset, models=["q", "mueth"], fix={"q": {"k": 2.0}}, snapshot=0)
    assert fixed.result("q", 0).params["k"] == 2.0 and fixed.result("q", 0).nvarys == 0
    assert set(gs.fitting.resolve_models("paper")) <= set(gs.models.PAPER_MODELS)


def test_cli_fit_json_on_a_csv_dataset(experimental_csv, tmp_path, capsys):
    nc = tmp_path / "forces.nc"
    assert main(["convert", str(experimental_csv), "--source", "csv", "--option", "run_column=run",
                 "--option", "force_column=F", "--option", "units=kN", "-o", str(nc)]) == 0
    capsys.readouterr()
    assert main(["fit", str(nc), "--models", "all", "--format", "json"]) == 0
    objects = json.loads(capsys.readouterr().out)
    models = gs.models.names()
    assert len(objects) == 2 * len(models)
    assert {o["model"] for o in objects} == set(models)
    for snapshot in (0, 1):
        ranks = sorted(o["rank"]["aic"] for o in objects if o["snapshot"] == snapshot and o["success"])
        assert ranks == list(range(1, len(ranks) + 1))
    assert main(["fit", str(nc), "--models", "q,gaussian", "--format", "csv", "--snapshot", "1"]) == 0
    lines = capsys.readouterr().out.strip().splitlines()
    assert lines[0].startswith("snapshot,model,method,success") and len(lines) == 3
    out_csv = tmp_path / "table.csv"
    assert main(["fit", str(nc), "--models", "q", "-o", str(out_csv)]) == 0
    assert "lower is better" in capsys.readouterr().out and out_csv.exists()
    assert main(["fit", str(nc), "--models", "nope", "-o", str(tmp_path / "x.csv")]) == 2
    err = capsys.readouterr().err
    assert "unknown model 'nope'" in err and len(err.strip().splitlines()) == 1
    assert not (tmp_path / "x.csv").exists()


def test_cli_models(capsys):
    assert main(["models", "-v"]) == 0
    out = capsys.readouterr().out
    for name in gs.models.names():
        assert name in out
    assert "P(f) = k^k / Gamma(k) f^(k-1) exp(-k f)" in out and "k in [" in out


def test_report_renders_as_html(report):
    from html.parser import HTMLParser

    text = report._repr_html_()

    class Checker(HTMLParser):
        def __init__(self):
            super().__init__()
            self.stack, self.rows, self.cells = [], 0, []

        def handle_starttag(self, tag, attrs):
            if tag not in ("br",):
                self.stack.append(tag)
            self.rows += tag == "tr"

        def handle_endtag(self, tag):
            assert self.stack and self.stack.pop() == tag, f"unbalanced </{tag}>"

        def handle_data(self, data):
            self.cells.append(data)

    checker = Checker()
    checker.feed(text)
    checker.close()
    assert checker.stack == []  # every tag closed
    # a header row plus one row per (snapshot, model)
    assert checker.rows == len(report.snapshots) + len(report.results)
    data = " ".join(checker.cells)
    for r in report.results:
        assert r.model in data
        if r.success:
            assert f"{r.aic:.5g}" in data
    assert "lower is better" in data and "best by AIC" in data
    # messages are escaped: a model message with markup cannot break the table
    import dataclasses

    marked = gs.fitting.FitReport([dataclasses.replace(report.results[0], message="<script>x</script>")],
                                  attrs=report.attrs)
    assert "<script>" not in marked._repr_html_() and "&lt;script&gt;" in marked._repr_html_()


def test_akaike_weights_and_winners(report):
    table = report.table
    for snapshot, part in table.groupby("snapshot"):
        ok = part[part["success"]]
        np.testing.assert_allclose(ok["delta_aic"], ok["aic"] - ok["aic"].min())
        weights = np.exp(-0.5 * (ok["aic"] - ok["aic"].min()))
        np.testing.assert_allclose(ok["akaike_weight"], weights / weights.sum())
        assert part.loc[~part["success"], "akaike_weight"].isna().all()
    winners = report.winners()
    assert list(winners["snapshot"]) == report.snapshots
    for _, row in winners.iterrows():
        assert row["winner_aic"] == report.best("aic", row["snapshot"]).model
        assert row["winner_bic"] == report.best("bic", row["snapshot"]).model
        assert row["margin_aic"] >= 0 and 0 < row["akaike_weight"] <= 1


def test_ensemble_selection_seed_level_uncertainties():
    rng = np.random.default_rng(3)
    # 6 seeds of a q-model pack (k = 3) whose mean forces differ by 20 % (members normalized by their own)
    members = [rng.gamma(3.0, 1 / 3.0, 400) * scale for scale in (1.0, 1.2, 0.8, 1.1, 0.9, 1.05)]
    out = gs.fitting.ensemble_selection(members, models=["q", "gaussian", "exponential"], n_boot=200, seed=1)
    models = out["models"].set_index("model")
    assert models["p_win_aic"].sum() == pytest.approx(1.0) and models["p_win_bic"].sum() == pytest.approx(1.0)
    assert out["winners"]["winner_aic"].iloc[0] == "q" and models.loc["q", "p_win_aic"] > 0.9
    params = out["params"].set_index(["model", "param"])
    k = params.loc[("q", "k")]
    assert k["seeds"] == 6 and k["seed_sd"] > 0
    assert k["seed_stderr"] == pytest.approx(k["seed_sd"] / np.sqrt(6))
    assert k["ratio_to_wald"] == pytest.approx(k["seed_stderr"] / k["pooled_stderr"])
    # each member is normalized by its own mean: rescaling one member changes nothing
    members[2] = members[2] * 7.0
    again = gs.fitting.ensemble_selection(members, models=["q"], n_boot=10, fit_members=False)
    assert again["params"]["pooled"].iloc[0] == pytest.approx(k["pooled"], rel=1e-6)
    with pytest.raises(gs.InputError, match="at least 2 members"):
        gs.fitting.ensemble_selection(members[:1], models=["q"])


def _model(name):
    if name not in gs.models.names():
        pytest.skip(f"{name} unavailable: {gs.models.broken().get(name)}")
    return gs.models.get(name)


def test_fit_table_reports_the_implied_mean():
    f = _model("neutral-fractional").rvs(1500, alpha=0.9, scale=1.0, seed=1)
    report = gs.fit(f, models=["neutral-fractional", "q", "gaussian"])
    table = report.table.set_index("model")
    assert table.loc["neutral-fractional", "mean"] == math.inf  # alpha ~ 0.9
    assert table.loc["q", "mean"] == pytest.approx(1.0)
    gauss = report.result("gaussian")
    assert table.loc["gaussian", "mean"] == pytest.approx(2 * gauss.params["scale"] / math.sqrt(math.pi))
    assert "mean=inf" in report.format()
