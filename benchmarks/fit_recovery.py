"""Parameter recovery and interval coverage of maximum-likelihood fits.

For each model, draw ``replicates`` samples of n forces (n = 1e3, 1e4, 1e5)
at known parameters, fit by MLE, and report the mean pull
(estimate - truth) / stderr (unbiased within errors: |mean pull| small,
pull spread ~ 1) and the coverage of the 95 % intervals (target: 90-99 % of
200 replicates for the time-fractional and neutral models).  Intervals:
Wald (estimate +- 1.96 stderr, the default) or profile likelihood.
Baseline for time: scipy.stats.gamma.fit on the same samples (first model).

    python benchmarks/fit_recovery.py [--replicates 200] [--sizes 1000,10000,100000]
        [--models time-fractional,neutral-fractional] [--intervals wald|profile] [--json]
"""

from __future__ import annotations

import argparse
import json
import time
import warnings

import numpy as np
from scipy import stats

import granstat as gs
from granstat.fitting import fit_sample

TRUTH = {
    "time-fractional": {"beta": 1.4, "scale": 1.0},
    "neutral-fractional": {"alpha": 1.7, "scale": 1.0},
    "gaussian": {"scale": 1.0},
    "q": {"k": 3.0},
    "mueth": {"b": 0.75, "beta": 1.5},
    "mueth-generalized": {"b": 0.9, "c": 2.0, "d": 1.8},
    "stretched-exponential": {"beta": 1.4, "scale": 1.1},
    "space-time-fractional": {"alpha": 1.8, "beta": 1.2, "scale": 1.0},
}


def run(model_name, n, replicates, intervals, seed):
    model = gs.models.get(model_name)
    truth = TRUTH[model_name]
    pulls = {p: [] for p in truth}
    covered = {p: 0 for p in truth}
    failures = 0
    rng = np.random.default_rng([seed, n])
    start = time.perf_counter()
    for _ in range(replicates):
        sample = model.rvs(n, truth, seed=rng)
        result = fit_sample(model, sample, intervals=intervals)
        if not result.success or not all(np.isfinite(result.stderr[p]) for p in truth):
            failures += 1
            continue
        for p, v in truth.items():
            pulls[p].append((result.params[p] - v) / result.stderr[p])
            covered[p] += int(result.ci_low[p] <= v <= result.ci_high[p])
    seconds = time.perf_counter() - start
    done = replicates - failures
    return {
        "model": model_name, "n": n, "replicates": replicates, "failures": failures, "intervals": intervals,
        "seconds": seconds,
        "mean_pull": {p: float(np.mean(v)) if v else None for p, v in pulls.items()},
        "pull_sd": {p: float(np.std(v, ddof=1)) if len(v) > 1 else None for p, v in pulls.items()},
        "coverage": {p: covered[p] / done if done else None for p in truth},
    }


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--replicates", type=int, default=200)
    parser.add_argument("--sizes", default="1000,10000,100000")
    parser.add_argument("--models", default="time-fractional,neutral-fractional")
    parser.add_argument("--intervals", choices=("wald", "profile"), default="wald")
    parser.add_argument("--seed", type=int, default=7)
    parser.add_argument("--json", action="store_true")
    args = parser.parse_args(argv)
    warnings.simplefilter("ignore")
    rows = []
    sizes = [int(s) for s in args.sizes.split(",")]
    for name in args.models.split(","):
        for n in sizes:
            rows.append(run(name, n, args.replicates, args.intervals, args.seed))
            if not args.json:
                r = rows[-1]
                text = "; ".join(f"{p}: pull {r['mean_pull'][p]:+.3f} ± {r['pull_sd'][p]:.3f}, coverage "
                                 f"{100 * r['coverage'][p]:.1f} %" for p in r["coverage"])
                print(f"{name:<20} n={n:<7d} {r['replicates']} reps ({r['failures']} failed), "
                      f"{r['seconds']:.1f} s: {text}", flush=True)
    # baseline timing: scipy.stats.gamma.fit on same-size samples
    base = {}
    for n in sizes:
        sample = np.random.default_rng(n).gamma(3.0, 1 / 3.0, n)
        t = time.perf_counter()
        for _ in range(5):
            stats.gamma.fit(sample)
        base[n] = (time.perf_counter() - t) / 5
    if args.json:
        print(json.dumps({"rows": rows, "baseline_gamma_fit_seconds": base}, indent=2))
    else:
        for r in rows:
            per_fit = r["seconds"] / r["replicates"]
            print(f"{r['model']:<20} n={r['n']:<7d} {per_fit * 1e3:8.1f} ms per fit; scipy.stats.gamma.fit "
                  f"{base[r['n']] * 1e3:8.1f} ms; ratio {per_fit / base[r['n']]:.2f}")


if __name__ == "__main__":
    main()
