"""Figures: P(f) with every fitted curve and residuals (Agg, no window)."""

import numpy as np
import pytest
from matplotlib.figure import Figure

import granstat as gs
from granstat.cli import main


@pytest.fixture(scope="module")
def report():
    rng = np.random.default_rng(1)
    ds = gs.from_snapshots([{"normal_force": rng.gamma(3, 1 / 3, 800)}, {"normal_force": rng.exponential(1, 600)}],
                           source="test")
    return gs.fit(ds, models=["q", "exponential", "gaussian"])


def test_report_plot(report, tmp_path):
    fig = report.plot(path=tmp_path / "fit.png")
    assert isinstance(fig, Figure) and (tmp_path / "fit.png").stat().st_size > 10_000
    axes = fig.axes
    assert len(axes) == 6  # 2 snapshots x (log-log, semilog, residuals)
    assert axes[0].get_xscale() == "log" and axes[0].get_yscale() == "log"
    assert axes[1].get_xscale() == "linear" and axes[1].get_yscale() == "log"
    assert "normalized force" in axes[0].get_xlabel() and axes[0].get_ylabel() == "P(f)"
    labels = [t.get_text() for t in axes[0].get_legend().get_texts()]
    assert any(label.startswith("q (AIC") for label in labels) and "data" in labels
    assert len(axes[0].lines) >= 3  # one curve per model
    one = report.plot(snapshot=1, models=["q"],
                      paper_curves=[("gaussian", {"D": 1.0, "z": 1.0}), ("mueth-generalized",
                                                                         {"a": 2.2, "b": 0.98, "c": 1.1, "d": 1.8})])
    assert len(one.axes) == 3
    labels = [t.get_text() for t in one.axes[0].get_legend().get_texts()]
    assert any("gaussian, paper convention (D=1, z=1)" == label for label in labels)
    dashed = [line for line in one.axes[0].lines if line.get_linestyle() == "--"]
    assert len(dashed) == 2  # the two paper curves
    with pytest.raises(gs.InputError, match="no snapshot 7"):
        report.plot(snapshot=7)


def test_binned_report_plot_and_distribution(tmp_path):
    f = gs.models.get("q").rvs(2000, k=3.0, seed=0)
    dist = gs.force_distribution(f, bins=20)
    fig = gs.fit(dist, models=["q"], method="binned").plot()
    assert len(fig.axes) == 3
    ax = gs.plot.plot_distribution(f)
    assert ax.get_xscale() == "log"


def test_cli_plot(experimental_csv, tmp_path, capsys):
    out = tmp_path / "fig.png"
    assert main(["plot", str(experimental_csv), "--source", "csv", "--option", "run_column=run",
                 "--option", "force_column=F", "--models", "q,gaussian", "-o", str(out)]) == 0
    assert out.stat().st_size > 10_000
    assert main(["plot", str(experimental_csv), "--source", "csv", "--models", "nope", "-o",
                 str(tmp_path / "bad.png")]) == 2
    assert not (tmp_path / "bad.png").exists()


def test_report_plot_draws_an_unregistered_model_class(rng):
    import granstat as gs
    from granstat.models.exponential import ExponentialModel

    class ShiftedName(ExponentialModel):
        name = "my-unregistered-exponential"

    report = gs.fit(rng.exponential(size=500), models=[ShiftedName, "exponential"])
    figure = report.plot()
    labels = [line.get_label() for line in figure.axes[0].get_lines()]
    assert any(label.startswith("my-unregistered-exponential") for label in labels)
