"""Wall-clock time of the paper's steel study with the DEM's default settings.

    python benchmarks/dem_study.py [--material steel] [--particles 1032] [--seed 1] [--dynamics]

Runs ``gs.open_source("dem", material=..., loads=<preset>, particles=..., seed=...).read()``
(settle + the preset's three loads, the numba kernels already compiled) and
prints the time, the steps, the contacts per snapshot, the degree of
deformation and whether every step reached the static criterion; with
``--dynamics`` also the same study with ``relaxation="dynamics"`` (the
baseline of the accelerated quasi-static mode, measured in the same run), and
the ratio.  Target (issue 5): the steel study in under 60 s.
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


def study(material, particles, seed, **options):
    import granstat as gs

    src = gs.open_source("dem", material=material, particles=particles, seed=seed, **options)
    t0 = time.perf_counter()
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        ds = src.read()
    seconds = time.perf_counter() - t0
    return {
        "relaxation": src.options["relaxation"],
        "seconds": seconds,
        "steps": int(ds["timestep"].values[-1]),
        "loads": ds["applied_load"].values.tolist(),
        "contacts": ds["contact_count"].values.tolist(),
        "mean_relative_overlap": ds["mean_relative_overlap"].values.tolist(),
        "max_relative_overlap": ds["max_relative_overlap"].values.tolist(),
        "static": ds["converged"].values.astype(int).tolist(),
        "warnings": [str(w.message) for w in caught if "granstat" in str(w.category) or "DEM" in str(w.message)],
    }


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--material", default="steel")
    parser.add_argument("--particles", type=int, default=1032)
    parser.add_argument("--seed", type=int, default=1)
    parser.add_argument("--dynamics", action="store_true", help="also time relaxation='dynamics'")
    args = parser.parse_args(argv)
    # compile (or load the cache) outside the timing
    study(args.material, 20, args.seed, loads=[0], width_diameters=6)
    rows = [study(args.material, args.particles, args.seed)]
    if args.dynamics:
        rows.append(study(args.material, args.particles, args.seed, relaxation="dynamics"))
    for row in rows:
        print(json.dumps(row))
    if args.dynamics:
        print(f"dynamics / {rows[0]['relaxation']} run time: {rows[1]['seconds'] / rows[0]['seconds']:.2f}")
    return rows


if __name__ == "__main__":
    main()
