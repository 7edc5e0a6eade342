"""Figures and tables of the paper reproduction, from the results of the paper scene.

    granstat run docs/examples/scenes/paper.toml      # the study (DEM ensembles + fits), then this script
    python tools/paper_figures.py docs/examples/scenes/results/paper   # or by hand, on its results

Writes, each as PNG (the docs page) and PDF (vector, for print), drawn with
``style="paper"`` (:mod:`granstat.plot.style`: the models keep their colours
across all four figures): ``docs/_static/paper_fig1`` (force networks),
``paper_fig2_steel``, ``paper_fig2_steel_soft``, ``paper_fig3_elastomer`` (pooled
P(f) per load with the maximum-likelihood fits and, as a pale band of the model's
colour, the paper's own curve with D = z = 1), ``paper_fig4`` (q, Mueth
generalized and fractional models at the largest load) and
``docs/paper_tables.md`` (the tables included by docs/paper.md): the ``post/figures`` step of
the paper scene.  Nothing here
is typed in by hand except the paper's published orders (``PAPER`` below, from
shared/paper.md).
"""

from __future__ import annotations

import argparse
import json
import pathlib
import sys

import numpy as np
import pandas as pd
from matplotlib.figure import Figure

import granstat as gs
from granstat.plot.style import style_context

ROOT = pathlib.Path(__file__).resolve().parents[1]
STATIC = ROOT / "docs" / "_static"
#: The page figures are drawn in the paper style (7 in wide, 8 pt text); PNG for the docs, PDF for print.
STYLE = "paper"
PNG_DPI = 200

#: The paper's fits by eye (Figs. 2-4): load -> (model, parameters of its own convention).
PAPER = {
    "steel": {0: ("gaussian", {"D": 1.0, "z": 1.0}),
              490: ("time-fractional", {"beta": 1.4, "D": 1.0, "z": 1.0}),
              2000: ("neutral-fractional", {"alpha": 1.7, "D": 1.0, "z": 1.0})},
    "elastomer": {0: ("time-fractional", {"beta": 1.5, "D": 1.0, "z": 1.0}),
                  0.5: ("neutral-fractional", {"alpha": 1.85, "D": 1.0, "z": 1.0}),
                  3: ("neutral-fractional", {"alpha": 1.95, "D": 1.0, "z": 1.0})},
}
PAPER_MUETH = {"steel": {"a": 2.2, "b": 0.98, "c": 1.1, "d": 1.8}, "elastomer": {"a": 4.0, "b": 1.09, "c": 2.0, "d": 3.0}}
PAPER_TEXT = {
    "steel": {0: "Gaussian (alpha = 2, beta = 1)", 490: "time-fractional, beta = 1.4", 2000: "neutral, alpha = beta = 1.7"},
    "elastomer": {0: "time-fractional, beta = 1.5", 0.5: "neutral, alpha = beta = 1.85", 3: "neutral, alpha = beta = 1.95"},
}
#: scene cases -> the material whose paper values they are compared with
CASES = {"steel": "steel", "steel-soft": "steel", "elastomer": "elastomer"}
MODELS = ["gaussian", "time-fractional", "neutral-fractional", "q", "mueth", "mueth-generalized"]


def _fmt(value, error=None, digits=3):
    if value is None or (isinstance(value, float) and np.isnan(value)):
        return "-"
    text = f"{value:.{digits}g}"
    if error is not None and np.isfinite(error) and error > 0:
        text += f" ± {error:.2g}"
    return text


def _save(fig, folder: pathlib.Path, name: str) -> None:
    """The page figure as PNG (for the docs page) and PDF (vector, for a paper), through the atomic writer."""
    gs.plot.save_figure(fig, folder / f"{name}.png", dpi=PNG_DPI, style=STYLE)
    gs.plot.save_figure(fig, folder / f"{name}.pdf", style=STYLE)


def figure_networks(results: pathlib.Path, folder: pathlib.Path) -> None:
    with style_context(STYLE):
        fig = Figure(figsize=(7.0, 5.2), layout="constrained")
        axes = fig.subplots(2, 3)
        for row, material in enumerate(("steel", "elastomer")):
            ds = gs.load_dataset(results / "data" / f"{material}_seed-1.nc")
            for k in range(ds.granstat.n_snapshots):
                load = float(ds["applied_load"].values[k])
                gs.plot.force_network(ds, k, ax=axes[row, k], title=f"{material}, {load:g} N (seed 1)", style=STYLE)
                if k:
                    axes[row, k].set_ylabel("")
            for k in range(ds.granstat.n_snapshots, 3):
                axes[row, k].set_axis_off()
    _save(fig, folder, "paper_fig1")


def figure_pooled(results: pathlib.Path, case: str, folder: pathlib.Path) -> tuple[pd.DataFrame, object]:
    material = CASES[case]
    ds = gs.load_dataset(results / "pooled" / f"{case}.nc")
    report = gs.fit(ds, models=MODELS, method="mle")
    n = ds.granstat.n_snapshots
    with style_context(STYLE):
        fig = Figure(figsize=(7.0, 2.45 * n), layout="constrained")
        for k, sub in enumerate(np.atleast_1d(fig.subfigures(n, 1))):
            load = float(ds["applied_load"].values[k])
            key = _load_key(material, load)
            model, params = PAPER[material][key]
            gs.plot.plot_fit(report, snapshot=k, axes=sub.subplots(1, 3), paper_curves=[(model, params)], style=STYLE)
            sub.suptitle(f"{case}, {load:g} N, pooled seeds; pale band: the paper's {PAPER_TEXT[material][key]}",
                         x=0.01, ha="left", fontsize="medium")
    name = {"steel": "paper_fig2_steel", "steel-soft": "paper_fig2_steel_soft", "elastomer": "paper_fig3_elastomer"}[case]
    _save(fig, folder, name)
    return report.table, report


def figure_largest_load(reports: dict, folder: pathlib.Path) -> None:
    from granstat.plot.style import model_style, paper_curve_style

    with style_context(STYLE):
        fig = Figure(figsize=(7.0, 2.9), layout="constrained")
        axes = fig.subplots(1, 2, sharey=True)
        handles = {}
        for ax, material in zip(axes, ("steel", "elastomer")):
            report = reports[material]
            k = max(report.snapshots)
            entry = report.data[k]
            gs.plot.plot_distribution(entry["forces"], bins=30, ax=ax, label="DEM, pooled seeds", style=STYLE)
            positive = entry["forces"][entry["forces"] > 0]
            f = np.geomspace(positive.min(), max(positive.max(), 5), 400)  # the curves span the data
            for name in ("q", "mueth-generalized", "neutral-fractional", "time-fractional"):
                result = report.result(name, k)
                if not result.success:
                    continue
                model = gs.models.get(name)
                st = model_style(name)
                ax.plot(f, model.pdf(f, {p: result.params[p] for p in model.parameters}), color=st["color"],
                        ls=st["linestyle"], label=f"{name} (MLE)")
            if "q-k3" in gs.models.names():
                st = model_style("q-k3")
                ax.plot(f, gs.models.get("q-k3").pdf(f, {}), color=st["color"], ls=st["linestyle"],
                        label="q, k = 3 (paper)")
            mueth = gs.models.get("mueth-generalized")
            ax.plot(f, mueth.paper_curve(f, **PAPER_MUETH[material]), label="mueth-generalized (paper's values)",
                    **paper_curve_style("mueth-generalized"))
            load = list(PAPER[material])[-1]
            model, params = PAPER[material][load]
            ax.plot(f, gs.models.get(model).paper_curve(f, **params), label=f"{model} (paper's values)",
                    **paper_curve_style(model))
            ax.set_ylim(bottom=1e-4)  # the top stays the data's: no point is cut off
            ax.set_title(f"{material}, largest load ({load:g} N)")
            for handle, label in zip(*ax.get_legend_handles_labels()):
                handles.setdefault(label, handle)
        axes[1].set_ylabel("")
        data = ("DEM", "1 contact", "empty", "zero")
        data_first = sorted(handles, key=lambda label: next((i for i, d in enumerate(data) if label.startswith(d)),
                                                            len(data)))
        fig.legend([handles[label] for label in data_first], data_first, loc="outside right upper")
    _save(fig, folder, "paper_fig4")


def _load_key(material, load):
    keys = list(PAPER[material])
    return min(keys, key=lambda key: abs(key - load))


def tables(results: pathlib.Path, pooled: dict) -> str:
    members = pd.read_csv(results / "gof.csv")
    out = []
    out.append("### Table 1: fitted orders, seed by seed (mean ± standard deviation over the seeds) and pooled\n")
    out.append("| case | load (N) | paper (by eye, D = z = 1) | time-fractional beta: seeds | pooled | "
               "neutral alpha: seeds | pooled | seeds where beta hit its bound |")
    out.append("|---|---|---|---|---|---|---|---|")
    for case, material in CASES.items():
        table = pooled[case]
        for k, load in enumerate(PAPER[material]):
            rows = members[(members["case"] == case) & (members["snapshot"] == k)]
            tf = rows[rows["model"] == "time-fractional"]
            nf = rows[rows["model"] == "neutral-fractional"]
            p_tf = table[(table["snapshot"] == k) & (table["model"] == "time-fractional")].iloc[0]
            p_nf = table[(table["snapshot"] == k) & (table["model"] == "neutral-fractional")].iloc[0]
            at_bound = int(tf["message"].astype(str).str.contains("at bound").sum())
            out.append(
                f"| {case} | {load:g} | {PAPER_TEXT[material][load]} | "
                f"{tf['beta'].mean():.2f} ± {tf['beta'].std():.2f} | {_fmt(p_tf['beta'], p_tf.get('beta_stderr'))} | "
                f"{nf['alpha'].mean():.3f} ± {nf['alpha'].std():.3f} | {_fmt(p_nf['alpha'], p_nf.get('alpha_stderr'))} | "
                f"{at_bound} of {len(tf)} |"
            )
    out.append("")
    out.append("### Table 2: goodness of fit of the pooled snapshots (maximum likelihood)\n")
    out.append("ΔAIC is AIC minus the best AIC of that snapshot (0 = best; > 10 = essentially no support). "
               "KS is the Kolmogorov-Smirnov distance to the fitted CDF.\n")
    header = "| case | load (N) | " + " | ".join(f"{m} ΔAIC / KS" for m in MODELS) + " |"
    out.append(header)
    out.append("|" + "---|" * (2 + len(MODELS)))
    for case, material in CASES.items():
        table = pooled[case]
        for k, load in enumerate(PAPER[material]):
            rows = table[table["snapshot"] == k].set_index("model")
            best = rows["aic"].min()
            cells = [f"{rows.loc[m, 'aic'] - best:.0f} / {rows.loc[m, 'ks_stat']:.3f}" if m in rows.index else "-" for m in MODELS]
            out.append(f"| {case} | {load:g} | " + " | ".join(cells) + " |")
    out.append("")
    out.append("### Table 3: best model by AIC, counted over the seeds\n")
    out.append("| case | load (N) | " + " | ".join(MODELS) + " |")
    out.append("|" + "---|" * (2 + len(MODELS)))
    for case, material in CASES.items():
        for k, load in enumerate(PAPER[material]):
            rows = members[(members["case"] == case) & (members["snapshot"] == k)]
            winners = rows.loc[rows.groupby("member")["aic"].idxmin(), "model"].value_counts()
            out.append(f"| {case} | {load:g} | " + " | ".join(str(int(winners.get(m, 0))) for m in MODELS) + " |")
    out.append("")
    out.append("### Table 4: the packs (pooled seeds)\n")
    out.append("| case | load (N) | contacts | wall contacts | mean force (N) | fraction of contacts with f < 0.01 | "
               "mean / max relative overlap (seed 1) |")
    out.append("|---|---|---|---|---|---|---|")
    for case, material in CASES.items():
        ds = gs.load_dataset(results / "pooled" / f"{case}.nc")
        one = gs.load_dataset(results / "data" / f"{case}_seed-1.nc")
        for k, load in enumerate(PAPER[material]):
            forces = ds.granstat.normal_forces(k)
            f = ds.granstat.normalized_forces(k)
            walls = int(ds.granstat.wall_mask(k).sum())
            overlap = (f"{float(one['mean_relative_overlap'].values[k]):.2g} / {float(one['max_relative_overlap'].values[k]):.2g}"
                       if "mean_relative_overlap" in one else "-")
            out.append(f"| {case} | {load:g} | {forces.size} | {walls} | {forces.mean():.3g} | "
                       f"{np.mean(f < 0.01):.3f} | {overlap} |")
    options = json.loads(gs.load_dataset(results / "data" / "steel_seed-1.nc").attrs["source_options"])
    out.append("")
    out.append(f"Source options of the steel members (seed 1): `{json.dumps(options, sort_keys=True)}`.")
    return "\n".join(out) + "\n"


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("results", nargs="?", default="docs/examples/scenes/results/paper",
                        help="the paper scene's output folder")
    parser.add_argument("--figures", default=str(STATIC), help="the folder of the figures (default docs/_static)")
    parser.add_argument("--out", default=str(ROOT / "docs" / "paper_tables.md"), help="Tables 1-4 (Markdown)")
    args = parser.parse_args(sys.argv[1:] if argv is None else argv)
    results = pathlib.Path(args.results)
    folder = pathlib.Path(args.figures)
    folder.mkdir(parents=True, exist_ok=True)
    figure_networks(results, folder)
    pooled, reports = {}, {}
    for case in CASES:
        pooled[case], reports[case] = figure_pooled(results, case, folder)
    figure_largest_load(reports, folder)
    text = tables(results, pooled)
    pathlib.Path(args.out).write_text(
        "<!-- written by tools/paper_figures.py from the results of docs/examples/scenes/paper.toml -->\n\n" + text
    )
    print(text)
    return 0


if __name__ == "__main__":
    sys.exit(main())
