"""Speed of granstat.special.mwright against NumPy's exp on the same array (same run).

Baseline: ``numpy.exp`` over the same 1e6 values of x in [0, 20], called like
mwright, ``numpy.exp(x)`` (it returns a new array, as mwright does); also
timed, for reference, ``numpy.exp(x, out=buffer)`` (no allocation) and
``numpy.exp(-x, out=buffer)`` (the baseline of the first version of this
script, which included the negation and its temporary array).  All are
timed interleaved, best of ``--repeat`` runs each, and the ratios printed
(target: mwright within 6x of exp, and >= 1e7 evaluations/s on one core).
Also timed, the profile of one call: the kernel that writes log M
(``eval_exp_argument``), NumPy's exp over its output and the zeroing past
x_cut, each alone on preallocated arrays.  Also measured: the per-nu set-up (tables + interpolants, what a
maximum-likelihood fit pays each time nu changes) and a fit-sized call of
log_mwright with a fresh nu.

    python benchmarks/special_speed.py [--n 1000000] [--repeat 15] [--json]

Against an older tree, run it alternately with that tree in a fresh process (the editable
install's finder shadows PYTHONPATH, hence -S and the site-packages on the path):

    PYTHONPATH=<old tree>:benchmarks:<venv site-packages> python -S benchmarks/special_speed.py
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import time

import numpy as np

os.environ.setdefault("NUMBA_NUM_THREADS", "1")

from granstat.special import log_mwright, mwright  # noqa: E402
from granstat.special import _mwright_fast as _fast  # noqa: E402
from granstat.special import m_wright as _mw  # noqa: E402
from timing import best_of  # noqa: E402


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--n", type=int, default=1_000_000)
    parser.add_argument("--repeat", type=int, default=15)
    parser.add_argument("--json", action="store_true")
    args = parser.parse_args(argv)
    rng = np.random.default_rng(1)
    x = rng.uniform(0.0, 20.0, args.n)
    out = np.empty_like(x)
    results = {"machine": f"{platform.machine()} {os.cpu_count()} cpus", "n": args.n, "rows": []}
    for nu in (0.3, 0.5, 0.7, 0.75, 0.9):
        mwright(x[:3000], nu)  # compile + build the interpolant for this nu
        # the profile of one call: kernel, exp, zeroing, each alone (preallocated arrays)
        interp = _mw.mwright_interpolant(nu)
        pieces = (interp.eval_lookup, interp.eval_inv_cell, interp.eval_rows)
        keep = np.empty(x.size, dtype=np.uint8)
        log_m = np.empty_like(x)
        t_m = t_e = t_o = t_n = t_k = t_x = t_z = np.inf
        for _ in range(args.repeat):  # interleaved
            t_m = min(t_m, best_of(lambda: mwright(x, nu), 1))
            t_e = min(t_e, best_of(lambda: np.exp(x), 1))
            t_o = min(t_o, best_of(lambda: np.exp(x, out=out), 1))
            t_n = min(t_n, best_of(lambda: np.exp(-x, out=out), 1))
            t_k = min(t_k, best_of(lambda: _fast.eval_exp_argument(x, *pieces, interp.x_cut, log_m, keep), 1))
            t_x = min(t_x, best_of(lambda: np.exp(log_m, out=out), 1))
            t_z = min(t_z, best_of(lambda: _fast.apply_keep(keep, out), 1))
        results["rows"].append(
            {
                "nu": nu, "mwright_s": t_m, "exp_s": t_e, "ratio": t_m / t_e, "evals_per_s": args.n / t_m,
                "exp_out_s": t_o, "ratio_exp_out": t_m / t_o, "exp_neg_s": t_n, "ratio_exp_neg": t_m / t_n,
                "kernel_s": t_k, "exp_of_log_s": t_x, "zeroing_s": t_z,
                "beyond_x_cut": float(np.mean(x >= interp.x_cut)),
            }
        )
    # per-nu set-up, fresh nu values (not cached)
    setups = []
    for k, nu in enumerate(np.linspace(0.05, 0.95, 19) + 1e-7):
        t = time.perf_counter()
        _mw.mwright_interpolant(float(nu))
        setups.append(time.perf_counter() - t)
    results["setup_s"] = {"median": float(np.median(setups)), "max": float(np.max(setups))}
    # a fit-sized evaluation with a fresh nu each time (5000 forces)
    f = rng.gamma(3.0, 1 / 3.0, 5000)
    fit_times = []
    for nu in np.linspace(0.55, 0.85, 7) + 3.3e-7:
        t = time.perf_counter()
        log_mwright(f, float(nu))
        fit_times.append(time.perf_counter() - t)
    results["fit_call_s"] = {"n": 5000, "median": float(np.median(fit_times))}
    if args.json:
        print(json.dumps(results))
        return
    print(f"# mwright speed, {args.n} values of x in [0, 20], best of {args.repeat} (interleaved with numpy.exp)")
    print(
        "| nu | mwright (ms) | np.exp(x) (ms) | ratio | evaluations/s |"
        " np.exp(x, out=) (ms) | ratio to it | np.exp(-x, out=) (ms) | ratio to it |"
    )
    print("|---|---|---|---|---|---|---|---|---|")
    for r in results["rows"]:
        print(
            f"| {r['nu']} | {1e3 * r['mwright_s']:.2f} | {1e3 * r['exp_s']:.2f} | **{r['ratio']:.2f}** |"
            f" {r['evals_per_s']:.3g} | {1e3 * r['exp_out_s']:.2f} | {r['ratio_exp_out']:.2f} |"
            f" {1e3 * r['exp_neg_s']:.2f} | {r['ratio_exp_neg']:.2f} |"
        )
    print("\n# profile of one call (each part alone, best of the repeats)")
    print("| nu | kernel: log M (ms) | exp of it (ms) | zeroing past x_cut (ms) | share of x past x_cut |")
    print("|---|---|---|---|---|")
    for r in results["rows"]:
        print(f"| {r['nu']} | {1e3 * r['kernel_s']:.2f} | {1e3 * r['exp_of_log_s']:.2f} | {1e3 * r['zeroing_s']:.2f} |"
              f" {r['beyond_x_cut']:.2f} |")
    print(
        f"\nper-nu set-up (tables + interpolant, fresh nu): median {1e3 * results['setup_s']['median']:.2f} ms,"
        f" max {1e3 * results['setup_s']['max']:.2f} ms"
    )
    print(f"log_mwright on 5000 forces with a fresh nu (set-up included): median {1e3 * results['fit_call_s']['median']:.2f} ms")


if __name__ == "__main__":
    main()
