"""Speed of maximum-likelihood fits: the paper's six models, and every registry model, on 1e5 forces.

Targets (issue 4): the six paper models (gaussian, time-fractional,
neutral-fractional, q, mueth, mueth-generalized) fitted by MLE to one
snapshot of 1e5 forces, goodness-of-fit table included, in < 2 s; every
registry model in < 20 s.  Baseline, measured in the same run and
interleaved: ``scipy.stats.gamma.fit`` (a 2-parameter MLE with a
3-parameter search, loc free) on the same forces.

    python benchmarks/fit_speed.py [--n 100000] [--repeats 3] [--json]
"""

from __future__ import annotations

import argparse
import json
import platform
import statistics
import warnings

from scipy import stats

import granstat as gs
from timing import times


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--n", type=int, default=100_000)
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument("--alpha", type=float, default=1.7, help="neutral order of the synthetic snapshot")
    parser.add_argument("--json", action="store_true")
    args = parser.parse_args(argv)
    warnings.simplefilter("ignore")
    forces = gs.models.get("neutral-fractional").rvs(args.n, alpha=args.alpha, scale=1.0, seed=2026)
    forces = forces / forces.mean()  # a normalized snapshot f = F/<F>
    paper = [m for m in gs.models.PAPER_MODELS if m in gs.models.names()]
    everything = gs.models.names()

    def fit_paper():
        return gs.fit(forces, models=paper).table

    def fit_all():
        return gs.fit(forces, models=everything).table

    def baseline():
        return stats.gamma.fit(forces)

    # warm-up (imports, numba compilation, caches), timed separately
    cold = times(fit_paper, 1)[0]
    paper_times, base_times, all_times, per_model = [], [], [], {}
    for _ in range(args.repeats):  # interleaved with the baseline
        base_times += times(baseline, 1)
        paper_times += times(fit_paper, 1)
    all_times = times(fit_all, 1)
    for name in everything:
        per_model[name] = min(times(lambda: gs.fit(forces, models=[name]).table, 1))
    table = gs.fit(forces, models=everything).table
    result = {
        "machine": f"{platform.machine()} {platform.system()}, shared 2-core VM",
        "n_forces": args.n,
        "paper_models": paper,
        "paper_seconds_median": statistics.median(paper_times),
        "paper_seconds_cold": cold,
        "all_models_seconds": all_times[0],
        "per_model_seconds": per_model,
        "baseline": "scipy.stats.gamma.fit",
        "baseline_seconds_median": statistics.median(base_times),
        "ratio_paper_to_baseline": statistics.median(paper_times) / statistics.median(base_times),
        "target_paper_2s": statistics.median(paper_times) < 2.0,
        "target_each_model_20s": all(t < 20.0 for t in per_model.values()),
        "success": dict(zip(table["model"], table["success"].astype(bool))),
    }
    if args.json:
        print(json.dumps(result, indent=2))
        return
    print(f"{args.n} forces (neutral alpha = {args.alpha}), {result['machine']}")
    print(f"paper six ({', '.join(paper)}): median {result['paper_seconds_median']:.3f} s "
          f"(cold first call {cold:.3f} s), target < 2 s: {'met' if result['target_paper_2s'] else 'MISSED'}")
    print(f"all {len(everything)} models: {all_times[0]:.3f} s")
    for name, t in per_model.items():
        print(f"  {name:<24} {t:7.3f} s  {'ok' if t < 20 else 'MISSED (> 20 s)'}  success={result['success'][name]}")
    print(f"baseline scipy.stats.gamma.fit: median {result['baseline_seconds_median']:.3f} s; "
          f"paper six / baseline = {result['ratio_paper_to_baseline']:.2f}")


if __name__ == "__main__":
    main()
