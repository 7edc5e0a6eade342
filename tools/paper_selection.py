"""Model selection of the paper reproduction over its seed ensembles: docs/paper_selection.md.

    granstat run docs/examples/scenes/paper.toml      # the study (DEM ensembles + fits), then this script
    python tools/paper_selection.py docs/examples/scenes/results/paper [--boot 1000]   # or by hand

For every (case, load) of the paper scene, :func:`granstat.fitting.ensemble_selection`
on the 8 member datasets (``data/<case>_seed-<s>.nc``; each seed normalized by its own
mean, then pooled, as the scene's pooled fits do): the winners by AIC and by BIC of
the pooled fit, the Akaike weights, the share of wins in a seed-level bootstrap
(``--boot`` draws of the seeds with replacement), and the seed-to-seed uncertainty
of the pooled orders (s.d./sqrt(n_seeds) over the seeds fitted alone, from the
scene's ``gof.csv``: the same per-seed normalization, so the member fits are not
repeated) against the pooled Wald errors. Then the pooled data fitted with
``mean_one=True``: the implied mean of each free fit and the mean-one fits' AIC
against the free ones. Nothing here is typed in by hand.

With ``--fitting-out`` (default ``docs/fitting_selection.md``) it also writes the
ensemble-selection tables that ``docs/fitting.md`` includes: the winners with
their bootstrap shares, and the seed-to-seed errors of four orders against the
pooled Wald errors.  ``docs/examples/scenes/paper.toml`` runs this script as
one of its ``[[post]]`` steps.
"""

from __future__ import annotations

import argparse
import math
import pathlib
import re
import sys
import time
import warnings
from collections import defaultdict

import numpy as np
import pandas as pd

import granstat as gs

ROOT = pathlib.Path(__file__).resolve().parents[1]
MODELS = ["gaussian", "time-fractional", "neutral-fractional", "q", "mueth", "mueth-generalized"]
CASES = ["steel", "steel-soft", "elastomer"]
#: the orders whose seed-to-seed errors are tabulated: (model, parameter)
ORDERS = [("time-fractional", "beta"), ("neutral-fractional", "alpha"), ("q", "k"), ("mueth", "b"),
          ("mueth-generalized", "b"), ("mueth-generalized", "c")]
#: the orders of the seed-error table of docs/fitting.md
FITTING_ORDERS = [("time-fractional", "beta"), ("neutral-fractional", "alpha"), ("q", "k"), ("mueth", "b")]


def _members(results: pathlib.Path) -> dict:
    groups = defaultdict(list)
    for path in sorted((results / "data").glob("*_seed-*.nc")):
        groups[re.sub(r"_seed-\d+\.nc$", "", path.name)].append(path)
    return {case: groups[case] for case in CASES if case in groups}


def _g(value, digits=3):
    if value is None or not np.isfinite(value):
        return "inf" if value is not None and value == math.inf else "-"
    return f"{value:.{digits}g}"


def _shares(models: pd.DataFrame, column: str) -> str:
    rows = models[models[column] >= 0.005].sort_values(column, ascending=False)
    return ", ".join(f"{r.model} {r[column]:.2f}" for _, r in rows.iterrows()) or "-"


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("results", nargs="?", default="results/paper", help="the paper scene's output folder")
    parser.add_argument("--boot", type=int, default=1000, help="seed-level bootstrap draws (default 1000)")
    parser.add_argument("--out", default=str(ROOT / "docs" / "paper_selection.md"))
    parser.add_argument("--fitting-out", default=str(ROOT / "docs" / "fitting_selection.md"),
                        help="the ensemble-selection tables included by docs/fitting.md")
    args = parser.parse_args(argv)
    results = pathlib.Path(args.results)
    members_gof = pd.read_csv(results / "gof.csv")
    rows_winners, rows_delta, rows_orders, rows_mean = [], [], [], []
    fitting_winners, fitting_orders = [], []
    start = time.perf_counter()
    for case, paths in _members(results).items():
        datasets = [gs.load_dataset(p) for p in paths]
        for k in range(datasets[0].sizes["snapshot"]):
            load = float(datasets[0]["applied_load"].values[k])
            forces = [ds.granstat.normal_forces(k) for ds in datasets]
            out = gs.fitting.ensemble_selection(forces, models=MODELS, n_boot=args.boot, seed=k, fit_members=False)
            w = out["winners"].iloc[0]
            models = out["models"]
            tab = out["report"].table.set_index("model")
            rows_winners.append(
                f"| {case} | {load:g} | {w['winner_aic']} ({w['margin_aic']:.1f} to {w['runner_up_aic']}; "
                f"weight {w['akaike_weight']:.3f}) | {w['winner_bic']} ({w['margin_bic']:.1f} to {w['runner_up_bic']}) | "
                f"{_shares(models, 'p_win_aic')} | {_shares(models, 'p_win_bic')} |")
            fitting_winners.append(
                f"| {case}, {load:g} N | {w['winner_aic']} ({w['margin_aic']:.1f} to {w['runner_up_aic']}, "
                f"{w['akaike_weight']:.3f}) | {w['winner_bic']} | {_shares(models, 'p_win_aic')} |")
            m = models.set_index("model")
            cells = []
            for name in MODELS:
                if name not in m.index:
                    cells.append("-")
                    continue
                cells.append(f"{m.loc[name, 'nvarys']} | {m.loc[name, 'delta_aic']:.0f} / "
                             f"{m.loc[name, 'bic'] - m['bic'].min():.0f} / {m.loc[name, 'akaike_weight']:.2g}")
            rows_delta.append(f"| {case} | {load:g} | " + " | ".join(cells) + " |")
            seeds = members_gof[(members_gof["case"] == case) & (members_gof["snapshot"] == k)]
            cells, short = [], []
            for name, p in ORDERS:
                pooled = tab.loc[name, p] if name in tab.index and p in tab.columns else math.nan
                wald = tab.loc[name, f"{p}_stderr"] if f"{p}_stderr" in tab.columns else math.nan
                values = seeds.loc[(seeds["model"] == name) & seeds["success"].astype(bool), p].dropna().to_numpy()
                at_bound = int(seeds.loc[seeds["model"] == name, "message"].astype(str)
                               .str.contains(f"at bound: {p}", regex=False).sum())
                pooled_bound = "at bound" in str(tab.loc[name, "message"]) and p in str(tab.loc[name, "message"])
                se = values.std(ddof=1) / math.sqrt(values.size) if values.size > 1 else math.nan
                ratio = se / wald if np.isfinite(wald) and wald > 0 else math.nan
                text = f"{_g(pooled)} ± {_g(se, 2)}"
                text += f" (Wald {_g(wald, 2)}; {_g(ratio, 2)} x)" if np.isfinite(ratio) else " (Wald -)"
                if pooled_bound:
                    text += ", pooled at bound"
                if at_bound:
                    text += f", {at_bound} seeds at bound"
                cells.append(text)
                if (name, p) in FITTING_ORDERS:
                    short.append(f"{_g(pooled)} ± {_g(se, 2)} "
                                 + (f"({_g(ratio, 2)} x)" if np.isfinite(ratio) else "(Wald -)")
                                 + (", at bound" if pooled_bound else ""))
            fitting_orders.append(f"| {case}, {load:g} N | " + " | ".join(short) + " |")
            rows_orders.append(f"| {case} | {load:g} | {len(paths)} | " + " | ".join(cells) + " |")
            with warnings.catch_warnings():
                warnings.simplefilter("ignore")
                normalized = [f[f > 0] / f.mean() for f in forces]
                one = gs.fit(np.concatenate(normalized), models=MODELS, mean_one=True).table.set_index("model")
            cells = []
            for name in MODELS:
                mean = tab.loc[name, "mean"] if "mean" in tab.columns else math.nan
                if name in one.index and bool(one.loc[name, "success"]) and np.isfinite(one.loc[name, "aic"]):
                    d = one.loc[name, "aic"] - tab.loc[name, "aic"]
                    cells.append(f"{_g(mean)} | {d:+.0f}")
                else:
                    cells.append(f"{_g(mean)} | -")
            best_one = one.loc[one["success"].astype(bool), "aic"].idxmin()
            rows_mean.append(f"| {case} | {load:g} | " + " | ".join(cells) + f" | {best_one} |")
            print(f"{case} {load:g} N done ({time.perf_counter() - start:.0f} s)", file=sys.stderr, flush=True)
    n_seeds = len(paths)
    text = ["<!-- written by tools/paper_selection.py from the results of docs/examples/scenes/paper.toml -->", ""]
    text += [
        "### Table 5: winners of the pooled fits, and how often they win over the seeds",
        "",
        f"Pooled fit of the {n_seeds} seeds of each (case, load), each seed normalized by its own mean "
        "(`gs.fitting.ensemble_selection`). Winner by AIC (its margin Delta AIC to the runner-up, and its Akaike "
        f"weight) and by BIC; the share of wins when the {n_seeds} seeds are drawn with replacement "
        f"({args.boot} draws, every model at its pooled estimate; shares below 0.005 left out).",
        "",
        "| case | load (N) | AIC winner (Delta AIC to runner-up; weight) | BIC winner (Delta BIC to runner-up) | "
        "seed bootstrap: share of AIC wins | share of BIC wins |",
        "|---|---|---|---|---|---|",
        *rows_winners,
        "",
        "### Table 6: Delta AIC, Delta BIC and Akaike weight of every model (pooled fits)",
        "",
        "Per model: the number of free parameters k, then Delta AIC / Delta BIC / Akaike weight (0 = best).",
        "",
        "| case | load (N) | " + " | ".join(f"{m} k | ΔAIC / ΔBIC / weight" for m in MODELS) + " |",
        "|" + "---|" * (2 + 2 * len(MODELS)),
        *rows_delta,
        "",
        "### Table 7: orders of the pooled fits with their seed-to-seed errors",
        "",
        "Pooled estimate ± s.d./sqrt(n) of the seeds fitted alone (the scene's member fits), the pooled Wald "
        "error and the ratio of the two; fits that end on a parameter bound are marked (there the spread and "
        "the Wald error mean little).",
        "",
        "| case | load (N) | seeds | " + " | ".join(f"{m} {p}" for m, p in ORDERS) + " |",
        "|---|---|---|" + "---|" * len(ORDERS),
        *rows_orders,
        "",
        "### Table 8: mean one, the implied mean of the free fits, and the mean-one fits",
        "",
        "Per model: the mean of the fitted free law (the data have mean 1; inf: the mean diverges), then AIC of the "
        "mean-one fit (`gs.fit(..., mean_one=True)`, one free parameter fewer) minus AIC of the free fit "
        "(negative: the mean-one fit is preferred; -: no mean-one fit). Last column: the best mean-one model by AIC.",
        "",
        "| case | load (N) | " + " | ".join(f"{m} mean | ΔAIC mean-one" for m in MODELS) + " | best mean-one |",
        "|" + "---|" * (3 + 2 * len(MODELS)),
        *rows_mean,
        "",
    ]
    pathlib.Path(args.out).write_text("\n".join(text))
    print("\n".join(text))
    fitting = [
        "<!-- written by tools/paper_selection.py from the results of docs/examples/scenes/paper.toml -->",
        "",
        "| case, load | AIC winner (Delta AIC to runner-up, weight) | BIC winner | seed bootstrap: share of AIC wins |",
        "|---|---|---|---|",
        *fitting_winners,
        "",
        f"Seed-to-seed errors of the pooled orders against the pooled Wald errors (pooled estimate ± "
        f"s.d./sqrt({n_seeds}) of the seeds fitted alone, and its ratio to the Wald error; \"at bound\": the pooled "
        "fit ends on a parameter bound, where neither error means much):",
        "",
        "| case, load | " + " | ".join(f"{m} {p}" for m, p in FITTING_ORDERS) + " |",
        "|---|" + "---|" * len(FITTING_ORDERS),
        *fitting_orders,
        "",
    ]
    pathlib.Path(args.fitting_out).write_text("\n".join(fitting))
    return 0


if __name__ == "__main__":
    sys.exit(main())
