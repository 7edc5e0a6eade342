"""What the static criterion guarantees and costs (issue 13, "static means static").

    python benchmarks/dem_balance.py [--json] [--study]

The issue's check: a frictionless 400-sphere steel pack (seed 1) under 300 N,
``relaxation`` quasistatic and dynamics, with the default criterion
(``balance_tolerance=1e-4``: every load-bearing particle and the pack's
vertical balance, plus the KE and piston tests) and with the KE and piston
tests alone (``balance_tolerance=1e9``: the criterion before issue 18); ``--ke-only``
runs the latter with ``ke_threshold=1e-7`` instead (the issue's suggestion).
Prints per run the wall time, the steps, ``converged``, the vertical force
residual |bottom + side walls - weight - piston| / (weight + piston), the
largest net force on a load-bearing particle over (weight + piston) / N and
YADE's unbalanced-force ratio.  ``--study`` adds the paper's steel study
(1032 spheres, seed 1, loads 0, 490, 2000 N, quasistatic) under both criteria.
"""

from __future__ import annotations

import argparse
import json
import os
import sys
import time
import warnings

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, os.path.join(os.path.dirname(HERE), "plugins"))


def run(label, **options):
    import granstat as gs

    t0 = time.perf_counter()
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        ds = gs.open_source("dem", **options).read()
    seconds = time.perf_counter() - t0
    return {
        "run": label, "seconds": round(seconds, 2), "steps": int(ds["timestep"].values[-1]),
        "converged": ds["converged"].values.astype(int).tolist(),
        "vertical_force_residual": ds["vertical_force_residual"].values.tolist(),
        "max_force_imbalance": ds["max_force_imbalance"].values.tolist(),
        "unbalanced_force_ratio": ds["unbalanced_force_ratio"].values.tolist(),
    }


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--json", action="store_true")
    parser.add_argument("--study", action="store_true")
    parser.add_argument("--ke-only", action="store_true",
                        help="only the KE-criterion variants with ke_threshold 1e-7 (the issue's suggestion)")
    args = parser.parse_args(argv)
    rows = []
    pack = dict(material="steel", particles=400, friction=0.0, loads=[300], seed=1)
    variants = (("default (balance 1e-4)", 1e-4, 1e-5), ("KE and piston only", 1e9, 1e-5))
    if args.ke_only:
        variants = (("KE 1e-7 and piston only", 1e9, 1e-7),)
    for relaxation in ("quasistatic", "dynamics"):
        for name, tol, ke in variants:
            rows.append(run(f"frictionless 400, 300 N, {relaxation}, {name}", relaxation=relaxation,
                            balance_tolerance=tol, ke_threshold=ke, **pack))
            print(json.dumps(rows[-1]), flush=True)
    if args.study and not args.ke_only:
        for name, tol in (("default (balance 1e-4)", 1e-4), ("KE and piston only", 1e9)):
            rows.append(run(f"paper steel study 1032, quasistatic, {name}", material="steel", seed=1,
                            balance_tolerance=tol))
            print(json.dumps(rows[-1]), flush=True)
    if args.json:
        print(json.dumps(rows, indent=1))


if __name__ == "__main__":
    main()
