"""Coverage of the 95 % intervals, Wald against profile likelihood, per model and sample size.

For each model and n, draw ``fits`` samples of n forces at known parameters
(the paper's Fig. 4b generalized Mueth, b = 0.98 next to its bound b <= 1; the
time-fractional law at the paper's beta = 1.4), fit each by MLE, and compute
on the same fit

* ``wald``: the plain interval estimate -/+ 1.96 stderr (may cross a bound),
* ``bounded``: what ``intervals="wald"`` reports (profile limits where the Wald
  interval would cross a bound or the estimate sits on one),
* ``profile``: the profile-likelihood interval (``intervals="profile"``),

and the pulls (estimate - truth) / stderr.  Coverage is the share of fits
whose interval holds the truth (a fit without that interval counts as not
covering); its binomial standard error at 95 % and 200 fits is 1.5 %.
``intervals="auto"`` uses profile intervals for a model below the sample
size where Wald coverage falls short (``ForceModel.profile_below``); this
script is how that size was chosen (docs/fitting.md).

    nice -n 10 python benchmarks/fit_coverage.py [--fits 200] [--sizes 500,1000,2000]
        [--models mueth-generalized,time-fractional] [--profile-fits K] [--profile-models NAMES]
        [--jobs 2] [--json]

The "done when" check of issue 14 (120 time-fractional fits of n = 2000, all
with standard errors, pull s.d. within 0.85-1.15) is

    nice -n 10 python benchmarks/fit_coverage.py --models time-fractional --sizes 2000 --fits 120 --methods wald
"""

from __future__ import annotations

import argparse
import json
import math
import time
import warnings
from concurrent.futures import ProcessPoolExecutor

import numpy as np

TRUTH = {
    "mueth-generalized": {"b": 0.98, "c": 1.1, "d": 1.8},
    "time-fractional": {"beta": 1.4, "scale": 1.0},
    "mueth": {"b": 0.75, "beta": 1.5},
    "neutral-fractional": {"alpha": 1.7, "scale": 1.0},
    "q": {"k": 3.0},
    "gaussian": {"scale": 1.0},
}
Z95 = 1.959963984540054


def one_fit(task):
    """Fit replicate ``i``: the three intervals and the pull of every parameter."""
    import granstat as gs
    from granstat.fitting import fit_sample

    model_name, n, i, seed, methods, profile_fits = task
    model = gs.models.get(model_name)
    truth = TRUTH[model_name]
    sample = model.rvs(n, truth, seed=np.random.default_rng([seed, n, i]))
    out = {"i": i, "success": False}
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        start = time.perf_counter()
        wald = fit_sample(model, sample, intervals="wald")
        out["seconds_wald"] = time.perf_counter() - start
        if not wald.success:
            out["message"] = wald.message
            return out
        out.update(success=True, message=wald.message, params=dict(wald.params), stderr=dict(wald.stderr),
                   wald={p: (wald.params[p] - Z95 * wald.stderr[p], wald.params[p] + Z95 * wald.stderr[p])
                         for p in truth},
                   bounded={p: (wald.ci_low[p], wald.ci_high[p]) for p in truth})
        if "profile" in methods and i < profile_fits:
            start = time.perf_counter()
            prof = fit_sample(model, sample, intervals="profile")
            out["seconds_profile"] = time.perf_counter() - start
            out["profile"] = {p: (prof.ci_low[p], prof.ci_high[p]) for p in truth}
    return out


def summarize(model_name, n, fits):
    truth = TRUTH[model_name]
    ok = [f for f in fits if f["success"]]
    row = {"model": model_name, "n": n, "fits": len(fits), "failed": len(fits) - len(ok)}
    with_se = [f for f in ok if all(np.isfinite(f["stderr"][p]) for p in truth)]
    row["without_stderr"] = len(ok) - len(with_se)
    row["messages_without_stderr"] = sorted({f["message"] for f in ok if f not in with_se})[:5]
    for p, v in truth.items():
        pulls = np.array([(f["params"][p] - v) / f["stderr"][p] for f in with_se])
        row[f"{p}_pull_mean"] = float(np.mean(pulls)) if pulls.size else math.nan
        row[f"{p}_pull_sd"] = float(np.std(pulls, ddof=1)) if pulls.size > 1 else math.nan
        for method in ("wald", "bounded", "profile"):
            # the fits that have this method's interval (profile: the first --profile-fits replicates)
            these = [f for f in fits if method in f or (not f["success"] and (method != "profile" or f["i"] < row_profile(fits)))]
            done = [f for f in these if f["success"]]
            if not done:
                continue
            hits = [np.isfinite(f[method][p][0]) and np.isfinite(f[method][p][1])
                    and f[method][p][0] <= v <= f[method][p][1] for f in done]
            row[f"{p}_{method}"] = float(np.sum(hits)) / len(these)
            row[f"{method}_fits"] = len(these)
            crossing = [f[method][p][0] < gs_bounds(model_name, p)[0] or f[method][p][1] > gs_bounds(model_name, p)[1]
                        for f in done]
            row[f"{p}_{method}_past_bound"] = int(np.sum(crossing))
    for key in ("seconds_wald", "seconds_profile"):
        values = [f[key] for f in ok if key in f]
        if values:
            row[key] = float(np.mean(values))
    return row


def row_profile(fits):
    """How many replicates got profile intervals (the first ones)."""
    return 1 + max([f["i"] for f in fits if "profile" in f], default=-1)


def gs_bounds(model_name, p):
    import granstat as gs

    return gs.models.get(model_name).bounds.get(p, (-np.inf, np.inf))


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--fits", type=int, default=200)
    parser.add_argument("--sizes", default="500,1000,2000")
    parser.add_argument("--models", default="mueth-generalized,time-fractional")
    parser.add_argument("--methods", default="wald,profile", help="wald (and bounded) always; add profile")
    parser.add_argument("--profile-fits", type=int, default=None,
                        help="profile intervals for the first K replicates only (default: all)")
    parser.add_argument("--profile-models", default=None, help="profile only these models (default: all)")
    parser.add_argument("--seed", type=int, default=2026)
    parser.add_argument("--jobs", type=int, default=1)
    parser.add_argument("--json", action="store_true")
    args = parser.parse_args(argv)
    sizes = [int(s) for s in args.sizes.split(",")]
    models = [m.strip() for m in args.models.split(",")]
    methods = {m.strip() for m in args.methods.split(",")}
    rows = []
    start = time.perf_counter()
    for model_name in models:
        for n in sizes:
            profile_fits = args.fits if args.profile_fits is None else args.profile_fits
            if args.profile_models is not None and model_name not in args.profile_models.split(","):
                profile_fits = 0
            tasks = [(model_name, n, i, args.seed, methods, profile_fits) for i in range(args.fits)]
            if args.jobs > 1:
                with ProcessPoolExecutor(args.jobs) as pool:
                    fits = list(pool.map(one_fit, tasks, chunksize=4))
            else:
                fits = [one_fit(t) for t in tasks]
            row = summarize(model_name, n, fits)
            rows.append(row)
            if not args.json:
                print(format_row(row), flush=True)
    if args.json:
        print(json.dumps({"rows": rows, "seconds": time.perf_counter() - start}, indent=1))
    else:
        print(f"total {time.perf_counter() - start:.0f} s")


def format_row(row):
    truth = TRUTH[row["model"]]
    parts = [f"{row['model']} n={row['n']}: {row['fits']} fits, {row['failed']} failed, "
             f"{row['without_stderr']} without stderr"]
    for p in truth:
        cov = ", ".join(f"{m} {100 * row[f'{p}_{m}']:.1f}% of {row[f'{m}_fits']}"
                        + (f" ({row[f'{p}_{m}_past_bound']} past a bound)" if row.get(f'{p}_{m}_past_bound') else "")
                        for m in ("wald", "bounded", "profile") if f"{p}_{m}" in row)
        parts.append(f"  {p}: pull mean {row[f'{p}_pull_mean']:+.3f} sd {row[f'{p}_pull_sd']:.3f}; coverage {cov}")
    if row["messages_without_stderr"]:
        parts.append(f"  no stderr: {row['messages_without_stderr']}")
    timing = ", ".join(f"{k[8:]} {row[k]:.2f} s" for k in ("seconds_wald", "seconds_profile") if k in row)
    parts.append(f"  mean time per fit: {timing}")
    return "\n".join(parts)


if __name__ == "__main__":
    main()
