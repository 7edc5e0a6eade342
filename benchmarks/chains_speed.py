"""Speed of the force chains, percolation, coarse-grained fields and correlations on a 1e6-contact 3D snapshot (issue 12).

The snapshot is the one of ``benchmarks/network_speed.py`` (a jittered periodic
simple cubic lattice of 70^3 spheres, ~1.0e6 contacts given as force and branch
vectors, 2 % rattlers).  Each function runs once to warm numba (cache=True),
then is timed ``--repeats`` times (best and median).  Baseline: ``numpy.sort``
of the normal forces, in the same run.  Fields: Gaussian kernel of width 2
diameters on the default grid (spacing w/2: 70^3 cells plus the padding);
depth profile: width 1 diameter (spacing w/4); correlation: 20,000 contact
points (the default subsample), bins of 0.5 diameters to 10.

    python benchmarks/chains_speed.py [--n 70] [--repeats 3] [--json]

One core: NUMBA_NUM_THREADS = OMP_NUM_THREADS = OPENBLAS_NUM_THREADS = 1 (set
before numpy is imported unless already set).
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import sys

for _name in ("NUMBA_NUM_THREADS", "OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_name, "1")

import numpy as np  # noqa: E402

import granstat as gs  # noqa: E402

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from network_speed import synthetic_pack, timed  # noqa: E402


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--n", type=int, default=70, help="lattice sites per side (70: 1.0e6 contacts)")
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument("--json", action="store_true")
    args = parser.parse_args(argv)
    ds = synthetic_pack(args.n)
    net = gs.network
    functions = {
        "baseline numpy.sort(normal_force)": lambda: np.sort(ds["normal_force"].values),
        "force_chains": lambda: net.force_chains(ds),
        "percolation (61 thresholds)": lambda: net.percolation(ds),
        "fields (gaussian, w = 2 d)": lambda: net.fields(ds, width=2.0),
        "fields (gaussian, w = 2 d, boundary=none)": lambda: net.fields(ds, width=2.0, boundary="none"),
        "fields (gaussian, w = 2 d, boundary=truncate)": lambda: net.fields(ds, width=2.0, boundary="truncate"),
        "fields (lucy, w = 2 d)": lambda: net.fields(ds, kernel="lucy", width=2.0),
        "depth_profile (gaussian, w = 1 d)": lambda: net.depth_profile(ds, width=1.0),
        "force_correlation (20,000 points)": lambda: net.force_correlation(ds),
        "summary(chains=False) (issue 11's scalars)": lambda: net.summary(ds, chains=False),
        "summary (with chains, Janssen, correlation)": lambda: net.summary(ds, chains=True),
    }
    rows = {}
    for name, function in functions.items():
        best, median = timed(function, args.repeats)
        rows[name] = {"best_s": best, "median_s": median}
        if not args.json:
            print(f"{name:<40s} best {best:7.3f} s   median {median:7.3f} s", flush=True)
    chains = net.force_chains(ds)
    info = {"contacts": int(ds.sizes["contact"]), "particles": int(ds.sizes["particle"]),
            "n_chains": int(chains.n_chains.values[0]), "mean_chain_length": float(chains.mean_chain_length.values[0]),
            "machine": f"{platform.machine()} {platform.processor() or ''} {os.cpu_count()} cores".strip(),
            "python": platform.python_version(), "numpy": np.__version__,
            "numba": __import__("numba").__version__, "load_average": os.getloadavg()[0], "times": rows}
    if args.json:
        print(json.dumps(info, indent=2))
    else:
        print({k: v for k, v in info.items() if k != "times"})


if __name__ == "__main__":
    main()
