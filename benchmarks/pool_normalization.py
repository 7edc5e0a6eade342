"""What normalizing each member by its own mean before pooling changes in the pooled fits.

Given the member datasets of a seed ensemble (``<case>_seed-<s>.nc``, as a
scene's ``results/data/`` holds them), pool snapshot k of every member of a
case two ways and fit the models to both by MLE:

* ``member`` (granstat's default, the paper's way): f = F / <F>_member for
  every member, then concatenated;
* ``pooled`` (before issue 14): the raw forces concatenated, divided by the
  pooled mean.

Prints, per (case, snapshot): the seed-to-seed spread of the members' mean
forces (s.d. / mean), and per model the parameters, ln L and the AIC rank under
both ways, with the change in each parameter in units of its pooled Wald
standard error.

    nice -n 10 python benchmarks/pool_normalization.py results/paper/data/*.nc [--models ...] [--json]
"""

from __future__ import annotations

import argparse
import json
import math
import re
import warnings
from collections import defaultdict

import numpy as np

import granstat as gs

PAPER = "gaussian,time-fractional,neutral-fractional,q,mueth,mueth-generalized"


def groups_of(paths):
    groups = defaultdict(list)
    for path in sorted(paths):
        name = re.sub(r"\.nc$", "", path.rsplit("/", 1)[-1])
        case = re.sub(r"_?seed-\d+$", "", name) or "all"
        groups[case].append(path)
    return dict(groups)


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("members", nargs="+", help="member datasets (.nc)")
    parser.add_argument("--models", default=PAPER)
    parser.add_argument("--json", action="store_true")
    args = parser.parse_args(argv)
    models = [m.strip() for m in args.models.split(",")]
    rows = []
    for case, paths in groups_of(args.members).items():
        datasets = [gs.load_dataset(p) for p in paths]
        for k in range(datasets[0].sizes["snapshot"]):
            forces = [ds.granstat.normal_forces(k) for ds in datasets]
            means = np.array([f.mean() for f in forces])
            member = np.concatenate([f / f.mean() for f in forces])
            raw = np.concatenate(forces)
            pooled = raw / raw.mean()
            with warnings.catch_warnings():
                warnings.simplefilter("ignore")
                fits = {"member": gs.fit(member, models=models), "pooled": gs.fit(pooled, models=models)}
            load = float(datasets[0]["applied_load"].values[k]) if "applied_load" in datasets[0] else math.nan
            row = {"case": case, "snapshot": k, "load": load, "members": len(datasets), "contacts": int(raw.size),
                   "member_mean_cv": float(np.std(means, ddof=1) / np.mean(means)), "models": {}}
            for model in models:
                entry = {}
                for way, report in fits.items():
                    r = report.result(model)
                    rank = report.table.set_index("model").loc[model, "rank_aic"]
                    entry[way] = {"params": {p: r.params[p] for p in r.free}, "stderr": {p: r.stderr[p] for p in r.free},
                                  "loglik": r.loglik, "aic": r.aic, "rank_aic": None if np.isnan(rank) else int(rank),
                                  "ks": r.ks_stat}
                entry["shift_in_stderr"] = {
                    p: (entry["member"]["params"][p] - entry["pooled"]["params"][p]) / entry["pooled"]["stderr"][p]
                    for p in entry["member"]["params"]}
                row["models"][model] = entry
            rows.append(row)
            if not args.json:
                print(format_row(row), flush=True)
    if args.json:
        print(json.dumps(rows, indent=1))


def format_row(row):
    out = [f"{row['case']} snapshot {row['snapshot']} (load {row['load']:g} N): {row['members']} members, "
           f"{row['contacts']} contacts, member means s.d./mean = {row['member_mean_cv']:.3f}"]
    for model, e in row["models"].items():
        params = ", ".join(
            f"{p} {e['pooled']['params'][p]:.4g} -> {e['member']['params'][p]:.4g} "
            f"({e['shift_in_stderr'][p]:+.2f} se)" for p in e["member"]["params"])
        out.append(f"  {model:20s} {params}; lnL {e['pooled']['loglik']:.1f} -> {e['member']['loglik']:.1f}; "
                   f"AIC rank {e['pooled']['rank_aic']} -> {e['member']['rank_aic']}; "
                   f"KS {e['pooled']['ks']:.4f} -> {e['member']['ks']:.4f}")
    return "\n".join(out)


if __name__ == "__main__":
    main()
