"""Figures: P(f) with every fitted curve and residuals, styles, formats, the atomic writer (Agg, no window)."""

import os

import matplotlib as mpl
import numpy as np
import pytest
from matplotlib.figure import Figure

import granstat as gs
from granstat.cli import main
from granstat.plot import figure_format, save_figure
from granstat.plot.fit_report import draw_residuals
from granstat.plot.style import MODEL_STYLES, PAPER_CURVE, STYLES, model_style, style_context


@pytest.fixture(scope="module")
def report():
    rng = np.random.default_rng(1)
    ds = gs.from_snapshots([{"normal_force": rng.gamma(3, 1 / 3, 800)}, {"normal_force": rng.exponential(1, 600)}],
                           source="test")
    return gs.fit(ds, models=["q", "exponential", "gaussian"])


def _render(fig):
    from matplotlib.backends.backend_agg import FigureCanvasAgg

    canvas = FigureCanvasAgg(fig)
    canvas.draw()
    return canvas.get_renderer()


def _legend_labels(fig, row=0):
    return [t.get_text() for t in fig.axes[3 * row + 2].get_legend().get_texts()]


def test_report_plot(report, tmp_path):
    fig = report.plot(path=tmp_path / "fit.png")
    assert isinstance(fig, Figure) and (tmp_path / "fit.png").stat().st_size > 10_000
    axes = fig.axes
    assert len(axes) == 6  # 2 snapshots x (log-log, semilog, residuals)
    assert axes[0].get_xscale() == "log" and axes[0].get_yscale() == "log"
    assert axes[1].get_xscale() == "linear" and axes[1].get_yscale() == "log"
    assert "normalized force" in axes[0].get_xlabel() and axes[0].get_ylabel() == "P(f)"
    labels = _legend_labels(fig)
    assert any(label.startswith("q  ΔAIC") for label in labels) and "data (68 % Poisson)" in labels
    # the best model of the row has ΔAIC 0
    best = report.best("aic", snapshot=0).model
    assert f"{best}  ΔAIC 0.0" in labels
    assert len(axes[0].lines) >= 3  # one curve per model
    one = report.plot(snapshot=1, models=["q"],
                      paper_curves=[("gaussian", {"D": 1.0, "z": 1.0}), ("mueth-generalized",
                                                                         {"a": 2.2, "b": 0.98, "c": 1.1, "d": 1.8})])
    assert len(one.axes) == 3
    labels = _legend_labels(one)
    assert "gaussian, paper's\nconvention (D=1, z=1)" in labels
    bands = [line for line in one.axes[0].lines if line.get_alpha() == PAPER_CURVE["alpha"]]
    assert len(bands) == 2  # the two paper curves, as pale bands of their model's colour
    assert mpl.colors.same_color(bands[0].get_color(), model_style("gaussian")["color"])
    with pytest.raises(gs.InputError, match="no snapshot 7"):
        report.plot(snapshot=7)
    with pytest.raises(gs.InputError, match="no fit of nope"):
        report.plot(models=["nope"])


def test_legend_stands_outside_every_data_panel(report):
    fig = report.plot()
    renderer = _render(fig)
    for row in range(2):
        legend = fig.axes[3 * row + 2].get_legend().get_window_extent(renderer)
        for ax in fig.axes:
            assert not legend.overlaps(ax.get_window_extent(renderer)), "a legend covers a panel"


def test_model_colours_are_the_same_in_every_figure(rng):
    f = rng.gamma(3, 1 / 3, 600)
    a = gs.fit(f, models=["gaussian", "q", "exponential"]).plot()
    b = gs.fit(f, models=["exponential", "q"]).plot()  # other models, other order

    def colours(fig):
        return {line.get_label().split("  ")[0]: line.get_color() for line in fig.axes[0].lines
                if "ΔAIC" in line.get_label()}

    ca, cb = colours(a), colours(b)
    assert set(ca) == {"gaussian", "q", "exponential"} and set(cb) == {"q", "exponential"}
    for name in cb:
        assert mpl.colors.same_color(ca[name], cb[name])
        assert mpl.colors.same_color(ca[name], MODEL_STYLES[name]["color"])
    # and the line styles, the second channel for grey print, differ between models
    styles = {line.get_label(): str(line._unscaled_dash_pattern) for line in a.axes[0].lines
              if "ΔAIC" in line.get_label()}
    assert len(set(styles.values())) == 3


def test_model_styles_are_distinct_and_fixed_for_unknown_names():
    pairs = {(s["color"], str(s["linestyle"])) for s in MODEL_STYLES.values()}
    assert len(pairs) == len(MODEL_STYLES)
    assert model_style("my-model") == model_style("my-model")  # the same in every run (crc32, not hash())
    assert mpl.colors.is_color_like(model_style("my-model")["color"])
    gs.plot.style.register_model_style("my-model", color="#123456", linestyle=":", marker="s")
    try:
        assert model_style("my-model") == {"color": "#123456", "linestyle": ":", "marker": "s"}
    finally:
        del MODEL_STYLES["my-model"]
    with pytest.raises(gs.InputError, match="colour"):
        gs.plot.style.register_model_style("x", color="not-a-colour")
    with pytest.raises(gs.InputError, match="name"):
        model_style("")


def test_residuals_are_points_with_a_robust_range_and_the_band():
    fig = Figure()
    ax = fig.subplots()
    rng = np.random.default_rng(0)
    r = rng.normal(size=30)
    r[7] = 60.0  # one bin far off
    r[12] = np.nan  # an empty model bin
    edges = np.geomspace(0.01, 10, 31)
    centres = np.sqrt(edges[:-1] * edges[1:])
    draw_residuals(ax, centres, edges, [(model_style("q"), r)], 0.9)
    low, high = ax.get_ylim()
    assert low == -high and 3 <= high <= 5  # the outlier does not set the range
    points = [line for line in ax.lines if line.get_marker() not in ("None", "", None)]
    assert points and all(line.get_linestyle() == "None" for line in points)
    assert sum(np.size(line.get_xdata()) for line in points) == 29  # every finite residual, the outlier clipped
    clipped = [line for line in ax.lines if line.get_marker() == "^"]
    assert len(clipped) == 1 and clipped[0].get_ydata()[0] == high  # drawn at the edge
    assert any(np.isclose(p.get_y(), -2) and np.isclose(p.get_height(), 4) for p in ax.patches)  # the +-2 band


def test_one_model_far_off_does_not_set_the_residual_range():
    fig = Figure()
    ax = fig.subplots()
    rng = np.random.default_rng(0)
    edges = np.geomspace(0.01, 10, 31)
    centres = np.sqrt(edges[:-1] * edges[1:])
    good = [(model_style(name), rng.normal(size=30)) for name in ("q", "gaussian")]
    bad = (model_style("q-k3"), 80 + rng.normal(size=30))
    limit, clipped = draw_residuals(ax, centres, edges, good + [bad], 0.9)
    assert limit <= 5 and clipped and ax.get_ylim() == (-limit, limit)
    limit, _ = draw_residuals(Figure().subplots(), centres, edges, good[:1] + [bad], 0.9)
    assert limit <= 5  # of two models, the one far off does not set the range either


def test_report_residuals_are_not_joined_by_lines(report):
    fig = report.plot(snapshot=0)
    res = fig.axes[2]
    points = [line for line in res.lines if np.size(line.get_xdata()) > 1 and line.get_marker() not in ("None", "")]
    assert len(points) >= 3 and all(line.get_linestyle() == "None" for line in points)


def test_semilog_starts_where_the_data_have_mass_and_says_what_it_left_out(rng):
    f = np.concatenate([np.full(3, 1e-3), rng.uniform(1.0, 3.0, 997)])
    fig = gs.fit(f, models=["exponential"]).plot()
    semi = fig.axes[1]
    assert semi.get_xlim()[0] == pytest.approx(1.0, abs=0.11)  # linear bins of 0.1 from 0: bin 10
    labels = _legend_labels(fig)
    assert "semilog: 0.3 % of contacts at f < 1" in labels, labels
    assert not semi.texts  # said in the legend, not written over the data
    # without the gap nothing is left out and nothing is said
    fig = gs.fit(rng.exponential(size=1000), models=["exponential"]).plot()
    assert fig.axes[1].get_xlim()[0] == 0 and not any("semilog:" in t for t in _legend_labels(fig))


def test_log_panel_marks_empty_and_single_count_bins(rng):
    f = np.concatenate([rng.gamma(3, 1 / 3, 1000), [20.0]])  # a far outlier: empty bins, then one count
    fig = gs.fit(f, models=["exponential"], bins=30).plot()
    labels = _legend_labels(fig)
    assert "empty bin" in labels and "1 contact in bin" in labels
    assert any(label.startswith("residual beyond ±") for label in labels)  # the outlier bin is clipped
    log = fig.axes[0]
    empty = [line for line in log.lines if line.get_label() == "empty bin"][0]
    assert empty.get_marker() == "v" and np.all(empty.get_ydata() == 0)  # on the bottom edge (axes coords)
    # no data point falls off the log axis: every lower error bar end is positive
    for container in log.containers:
        segments = container.lines[2][0].get_segments()
        assert all(seg[0][1] > 0 for seg in segments)
    full = gs.fit(rng.uniform(0.5, 1.5, 20000), models=["gaussian"], bins=10).plot()
    assert "empty bin" not in _legend_labels(full) and "1 contact in bin" not in _legend_labels(full)


def test_zero_forces_are_counted_in_the_log_panel(rng):
    f = np.concatenate([np.zeros(10), rng.exponential(size=990)])
    with pytest.warns(gs.GranstatWarning):
        report = gs.fit(f, models=["exponential"])
    fig = report.plot()
    assert "10 zero forces (1 %) not on log axes" in _legend_labels(fig)
    fig = gs.plot.plot_distribution(f)
    assert "10 zero forces (1 %) not on the log axis" in fig.axes[0].get_legend_handles_labels()[1]


def test_axes_argument_draws_into_the_users_figure(report):
    mine = Figure(figsize=(9, 3))
    axes = mine.subplots(1, 3)
    fig = report.plot(snapshot=0, axes=axes)
    assert fig is mine and axes[0].get_yscale() == "log" and axes[2].get_legend() is not None
    sub = Figure().subfigures(1, 2)[1]
    fig = report.plot(snapshot=0, axes=sub.subplots(1, 3))
    assert isinstance(fig, Figure) and fig is sub.get_figure(root=True)
    with pytest.raises(gs.InputError, match="axes"):
        report.plot(axes=axes)  # two snapshots need two rows
    fig = gs.plot.plot_distribution(np.random.default_rng(0).exponential(size=300), ax=axes[1])
    assert fig is mine


def test_plot_distribution_and_binned_report(tmp_path):
    f = gs.models.get("q").rvs(2000, k=3.0, seed=0)
    dist = gs.force_distribution(f, bins=20)
    fig = gs.fit(dist, models=["q"], method="binned").plot()
    assert len(fig.axes) == 3
    # only counts kept: the semilog panel merges the log bins (no stack of narrow bins at f = 0)
    semi = fig.axes[1]
    x = np.sort(np.concatenate([c.lines[0].get_xdata() for c in semi.containers]))
    edges = np.append(dist["bin_left"].values, dist["bin_right"].values[-1])
    assert x.size < 20 and np.all(np.diff(x) >= 0.5 * (edges[-1] - edges[0]) / 20)
    fig = gs.plot.plot_distribution(f, path=tmp_path / "d.svg")
    assert isinstance(fig, Figure) and fig.axes[0].get_xscale() == "log"
    assert (tmp_path / "d.svg").read_text().lstrip().startswith("<?xml")


@pytest.mark.parametrize("suffix, magic", [("png", b"\x89PNG"), ("pdf", b"%PDF"), ("svg", b"<?xml")])
def test_save_figure_formats(report, tmp_path, suffix, magic):
    def draw():
        return gs.plot.plot_distribution(np.random.default_rng(0).exponential(size=300))

    path = save_figure(draw(), tmp_path / f"f.{suffix}")
    assert open(path, "rb").read(5).startswith(magic)
    # the format from format= (no suffix), and the same bytes twice (no dates in the file)
    save_figure(draw(), tmp_path / "noext", format=suffix)
    save_figure(draw(), tmp_path / "noext2", format=suffix)
    assert (tmp_path / "noext").read_bytes() == (tmp_path / "noext2").read_bytes()
    assert sorted(os.listdir(tmp_path)) == sorted([f"f.{suffix}", "noext", "noext2"])  # no temporary left
    umask = os.umask(0)
    os.umask(umask)
    assert os.stat(path).st_mode & 0o777 == 0o666 & ~umask  # not mkstemp's 0600
    os.chmod(path, 0o640)
    save_figure(draw(), path)
    assert os.stat(path).st_mode & 0o777 == 0o640  # a replaced file keeps its mode


def test_bad_figure_names_are_refused_before_any_work(report, tmp_path, monkeypatch):
    import granstat.plot.fit_report as plot

    def boom(*args, **kwargs):
        raise AssertionError("drew before checking the path")

    monkeypatch.setattr(plot, "_plot_row", boom)
    with pytest.raises(gs.InputError, match=r"fig.jpg: unknown figure format \(suffix .jpg\)"):
        report.plot(path=tmp_path / "fig.jpg")
    with pytest.raises(gs.InputError, match="contradicts"):
        report.plot(path=tmp_path / "fig.png", format="pdf")
    with pytest.raises(gs.InputError, match="format"):
        figure_format(tmp_path / "fig", "tiff")
    with pytest.raises(gs.InputError, match="no suffix"):
        figure_format(tmp_path / "fig")
    with pytest.raises(gs.InputError, match="style"):
        report.plot(style="no-such-style")
    assert not list(tmp_path.iterdir())


def test_save_figure_is_atomic_and_cleans_up(tmp_path, monkeypatch):
    fig = gs.plot.plot_distribution(np.random.default_rng(0).exponential(size=300))
    target = tmp_path / "keep.png"
    target.write_bytes(b"old figure")

    def fail(*args, **kwargs):
        with open(args[0], "wb") as handle:  # half a file, then the failure
            handle.write(b"partial")
        raise RuntimeError("disk full")

    monkeypatch.setattr(fig, "savefig", fail)
    with pytest.raises(RuntimeError, match="disk full"):
        save_figure(fig, target)
    assert target.read_bytes() == b"old figure" and os.listdir(tmp_path) == ["keep.png"]
    with pytest.raises(gs.InputError, match="folder"):
        save_figure(fig, tmp_path / "missing" / "f.png")


def test_styles_paper_talk_and_any_matplotlib_style(report, tmp_path):
    paper = report.plot(snapshot=0, style="paper", path=tmp_path / "p.pdf")
    talk = report.plot(snapshot=0, style="talk")
    assert paper.get_size_inches()[0] == pytest.approx(STYLES["paper"]["figure.figsize"][0])
    size = lambda fig: fig.axes[0].xaxis.label.get_fontsize()  # noqa: E731
    assert size(paper) == STYLES["paper"]["axes.labelsize"] and size(talk) == STYLES["talk"]["axes.labelsize"]
    pdf = (tmp_path / "p.pdf").read_bytes()
    assert b"/FontFile2" in pdf and b"/Type3" not in pdf  # TrueType fonts (pdf.fonttype 42), editable text
    assert mpl.rcParams["pdf.fonttype"] == 3  # the style did not leak out
    report.plot(snapshot=0, style="paper", path=tmp_path / "p.svg")
    assert "<text" in (tmp_path / "p.svg").read_text()  # svg.fonttype none: text stays text
    grey = report.plot(snapshot=0, style="grayscale")  # a matplotlib style
    assert grey.axes[0].get_facecolor() is not None
    mine = report.plot(snapshot=0, style={"axes.labelsize": 13.0})
    assert size(mine) == 13.0
    style_file = tmp_path / "my.mplstyle"
    style_file.write_text("axes.labelsize: 11\n")
    assert size(report.plot(snapshot=0, style=str(style_file))) == 11
    with pytest.raises(gs.InputError, match="not rcParams"):
        report.plot(style={"axes.nonsense": 1})


@pytest.fixture(scope="module")
def narrow_report():
    """Forces within 1.5 decades: the log axes then label minor ticks too."""
    return gs.fit(np.random.default_rng(2).gamma(20, 1 / 20, 500), models=["gaussian", "q"])


@pytest.mark.parametrize("style", [None, "paper", "talk"])
@pytest.mark.parametrize("which", ["report", "narrow_report"])
def test_tick_labels_do_not_collide(request, which, style):
    fig = request.getfixturevalue(which).plot(style=style)
    renderer = _render(fig)
    for ax in fig.axes:
        for axis in (ax.xaxis, ax.yaxis):
            low, high = sorted(axis.get_view_interval())
            ticks = [t for t in axis.get_major_ticks() + axis.get_minor_ticks()
                     if low <= t.get_loc() <= high and t.label1.get_visible() and t.label1.get_text()]
            boxes = sorted((t.label1.get_window_extent(renderer) for t in ticks), key=lambda b: (b.x0, b.y0))
            for a, b in zip(boxes, boxes[1:]):
                assert not a.overlaps(b), f"{style}: tick labels {axis.__name__} collide on {ax.get_title(loc='left')!r}"
            if axis.get_scale() == "log":
                assert len(boxes) >= 2, f"{style}: fewer than 2 tick labels on a log axis of {ax.get_title()!r}"
    titles = [ax.title.get_window_extent(renderer) for ax in fig.axes]
    for i, a in enumerate(titles):
        for b in titles[i + 1:]:
            assert not a.overlaps(b), f"{style}: panel titles collide"


def test_style_context_refuses_unknown_styles():
    with pytest.raises(gs.InputError, match="unknown style 'nope'"):
        with style_context("nope"):
            pass
    with pytest.raises(gs.InputError, match="style"):
        with style_context(42):
            pass


def test_cli_plot(experimental_csv, tmp_path, capsys):
    out = tmp_path / "fig.png"
    assert main(["plot", str(experimental_csv), "--source", "csv", "--option", "run_column=run",
                 "--option", "force_column=F", "--models", "q,gaussian", "-o", str(out)]) == 0
    assert out.stat().st_size > 10_000
    assert main(["plot", str(experimental_csv), "--source", "csv", "--models", "nope", "-o",
                 str(tmp_path / "bad.png")]) == 2
    assert not (tmp_path / "bad.png").exists()


def test_cli_plot_pdf_paper_style_and_format(experimental_csv, tmp_path, capsys):
    out = tmp_path / "fig.pdf"
    args = ["plot", str(experimental_csv), "--source", "csv", "--option", "run_column=run", "--option",
            "force_column=F", "--models", "q,gaussian"]
    assert main(args + ["-o", str(out), "--style", "paper"]) == 0
    assert out.read_bytes().startswith(b"%PDF") and b"/FontFile2" in out.read_bytes()
    assert "style paper" in capsys.readouterr().out
    assert main(args + ["-o", str(tmp_path / "fig"), "--format", "svg"]) == 0
    assert (tmp_path / "fig").read_text().lstrip().startswith("<?xml")
    capsys.readouterr()
    assert main(args + ["-o", str(tmp_path / "fig.jpg")]) == 2
    err = capsys.readouterr().err
    assert "fig.jpg" in err and "unknown figure format (suffix .jpg)" in err
    assert main(args + ["-o", str(tmp_path / "x.png"), "--style", "nope"]) == 2
    assert "unknown style 'nope'" in capsys.readouterr().err
    assert sorted(p.name for p in tmp_path.iterdir() if p.suffix != ".csv") == ["fig", "fig.pdf"]


def test_report_plot_draws_an_unregistered_model_class(rng):
    from granstat.models.exponential import ExponentialModel

    class ShiftedName(ExponentialModel):
        name = "my-unregistered-exponential"

    report = gs.fit(rng.exponential(size=500), models=[ShiftedName, "exponential"])
    figure = report.plot()
    labels = [line.get_label() for line in figure.axes[0].get_lines()]
    assert any(label.startswith("my-unregistered-exponential") for label in labels)
    colour = [line.get_color() for line in figure.axes[0].get_lines() if line.get_label().startswith("my-")][0]
    assert mpl.colors.same_color(colour, model_style("my-unregistered-exponential")["color"])


def test_force_network_returns_the_figure_and_takes_a_style(tmp_path):
    ds = _network_dataset()
    fig = gs.plot.force_network(ds, 0, style="paper", path=tmp_path / "net.pdf")
    assert isinstance(fig, Figure) and (tmp_path / "net.pdf").read_bytes().startswith(b"%PDF")
    widths = fig.axes[0].collections[-1].get_linewidths()
    assert max(widths) == pytest.approx(3 * STYLES["paper"]["lines.linewidth"])
    assert fig.axes[0].get_xlabel() == "x [m]"


def _network_dataset():
    """Four particles on a square, five contacts (one with the bottom wall)."""
    import xarray as xr

    x = np.array([0.0, 0.01, 0.0, 0.01])
    z = np.array([0.0, 0.0, 0.01, 0.01])
    pi = np.array([0, 0, 1, 2, 0])
    pj = np.array([1, 2, 3, 3, -1])
    force = np.array([1.0, 2.0, 0.5, 3.0, 4.0])
    ds = gs.from_snapshots([{"normal_force": force, "particle_i": pi, "particle_j": pj}], source="test")
    ds = ds.assign(
        x=xr.DataArray(x, dims="particle", attrs={"units": "m", "long_name": "x"}),
        z=xr.DataArray(z, dims="particle", attrs={"units": "m", "long_name": "z"}),
        radius=xr.DataArray(np.full(4, 0.005), dims="particle", attrs={"units": "m", "long_name": "radius"}),
        contact_x=xr.DataArray(np.array([0, 0, 0, 0, 0.0]), dims="contact", attrs={"units": "m"}),
        contact_z=xr.DataArray(np.array([0, 0, 0, 0, -0.005]), dims="contact", attrs={"units": "m"}),
    )
    return ds


def test_each_row_says_its_load_where_the_dataset_has_one():
    rng = np.random.default_rng(2)
    ds = gs.from_snapshots([{"normal_force": rng.gamma(3, 1 / 3, 400), "applied_load": 490.0},
                            {"normal_force": rng.exponential(1, 400), "applied_load": 2000.0}], source="test")
    fig = gs.fit(ds, models=["exponential"]).plot()
    titles = [ax.get_title(loc="left") for ax in fig.axes]
    assert titles[:3] == ["log-log, load 490 N", "semilog, load 490 N", "residuals (±2 shaded), load 490 N"]
    assert titles[3] == "log-log, load 2000 N"
    assert fig.axes[5].get_legend().get_title().get_text().startswith("snapshot 1, load 2000 N, n = 400")
    bare = gs.fit(rng.exponential(size=300), models=["exponential"]).plot()  # no load: nothing said
    assert bare.axes[0].get_title(loc="left") == "log-log"


def test_a_snapshot_without_a_positive_force_is_left_out_of_the_figure_with_a_warning():
    rng = np.random.default_rng(4)
    ds = gs.from_snapshots([{"normal_force": rng.exponential(1.0, 200)}, {"normal_force": np.zeros(0)},
                            {"normal_force": rng.exponential(1.0, 200)}], source="test")
    report = gs.fit(ds, models=["gaussian"])
    with pytest.warns(gs.GranstatWarning, match=r"snapshot\(s\) 1 have no positive force: not drawn"):
        fig = gs.plot.plot_fit(report)
    assert len(fig.axes) == 6  # two rows of three panels
    with pytest.raises(gs.InputError, match="no positive forces to plot"):
        gs.plot.plot_fit(report, snapshot=1)
