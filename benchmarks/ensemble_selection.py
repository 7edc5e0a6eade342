"""Model selection over a seed ensemble: winners, their seed-level bootstrap, seed-to-seed errors.

For each case and snapshot of a scene's member datasets (``<case>_seed-<s>.nc``),
:func:`granstat.fitting.ensemble_selection`: the pooled fit (each seed
normalized by its own mean), the winners by AIC and BIC with the Akaike
weights, how often each model wins when the seeds are resampled
(``--boot`` replicates), and every seed fitted alone: the seed-to-seed s.d.
of each order and its error s.d./sqrt(n_seeds) against the pooled Wald error.

    nice -n 10 python benchmarks/ensemble_selection.py results/paper/data/*.nc [--models ...] [--boot 1000] [--json]
"""

from __future__ import annotations

import argparse
import json
import re
from collections import defaultdict

import granstat as gs

PAPER = "gaussian,time-fractional,neutral-fractional,q,mueth,mueth-generalized"
ORDERS = {"time-fractional": "beta", "neutral-fractional": "alpha", "q": "k", "mueth": "b", "mueth-generalized": "b"}


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("members", nargs="+")
    parser.add_argument("--models", default=PAPER)
    parser.add_argument("--boot", type=int, default=1000)
    parser.add_argument("--mean-one", action="store_true")
    parser.add_argument("--json", action="store_true")
    args = parser.parse_args(argv)
    groups = defaultdict(list)
    for path in sorted(args.members):
        groups[re.sub(r"_?seed-\d+\.nc$", "", path.rsplit("/", 1)[-1]) or "all"].append(path)
    rows = []
    for case, paths in groups.items():
        datasets = [gs.load_dataset(p) for p in paths]
        for k in range(datasets[0].sizes["snapshot"]):
            out = gs.fitting.ensemble_selection([ds.granstat.normal_forces(k) for ds in datasets],
                                                models=args.models.split(","), n_boot=args.boot,
                                                mean_one=args.mean_one, seed=k)
            load = float(datasets[0]["applied_load"].values[k])
            w = out["winners"].iloc[0]
            row = {"case": case, "load": load, "seeds": len(paths), **{c: w[c] for c in out["winners"].columns},
                   "models": out["models"].to_dict("records"), "params": out["params"].to_dict("records")}
            rows.append(row)
            if not args.json:
                print(f"{case} {load:g} N ({len(paths)} seeds): AIC winner {w['winner_aic']} "
                      f"(runner-up {w['runner_up_aic']}, Delta AIC {w['margin_aic']:.1f}, weight {w['akaike_weight']:.3f}); "
                      f"BIC winner {w['winner_bic']} (Delta BIC {w['margin_bic']:.1f})")
                wins = ", ".join(f"{m['model']} {m['p_win_aic']:.2f}/{m['p_win_bic']:.2f}"
                                 for m in out["models"].to_dict("records") if m["p_win_aic"] or m["p_win_bic"])
                print(f"  seed bootstrap, share of wins AIC/BIC: {wins}")
                params = out["params"].set_index(["model", "param"])
                for model, p in ORDERS.items():
                    if (model, p) in params.index:
                        r = params.loc[(model, p)]
                        print(f"  {model} {p}: pooled {r['pooled']:.4g} +- {r['pooled_stderr']:.2g} (Wald); seeds "
                              f"{r['seed_mean']:.4g}, s.d. {r['seed_sd']:.2g}, s.d./sqrt(n) {r['seed_stderr']:.2g} "
                              f"= {r['ratio_to_wald']:.1f} x Wald", flush=True)
    if args.json:
        print(json.dumps(rows, indent=1, default=float))


if __name__ == "__main__":
    main()
