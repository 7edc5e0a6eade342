"""What the packing protocol does to P(f): the hexagonal lattice against a poured pack (issue 13).

    python benchmarks/dem_poured.py [--particles 300] [--width 15] [--seeds 1 2 3] [--json]

For each seed, the paper's steel study (``gs.open_source("dem", loads=[0, 490,
2000], ...)``, quasi-static relaxation, everything else default) from the
lattice (``initial="lattice"``) and from a poured pack (``initial="poured"``:
the same number of spheres placed at random in a tall column, released at
rest).  Per protocol and load, pooled over the seeds (every contact, walls
included, f = F / <F> per snapshot): the bond-orientational order of the
particle-particle contacts ``psi6 = |<exp(6 i theta)>|`` (1 for a perfect
hexagonal network, ~0 for isotropic), the mean coordination, the KS
distance between the two protocols' P(f), and the MLE orders of the
time-fractional (beta) and neutral-fractional (alpha) models with their
standard errors and the AIC-best model of the paper's six.
"""

from __future__ import annotations

import argparse
import json
import os
import sys
import time
import warnings

import numpy as np

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, os.path.join(os.path.dirname(HERE), "plugins"))

MODELS = ["gaussian", "time-fractional", "neutral-fractional", "q", "mueth", "mueth-generalized"]
LOADS = [0.0, 490.0, 2000.0]


def psi6(ds, k):
    sel = ds["snapshot_index"].values == k
    pi, pj = ds["particle_i"].values[sel], ds["particle_j"].values[sel]
    pair = (pi > 0) & (pj > 0)
    x, z = ds["x"].values[k], ds["z"].values[k]
    i, j = pi[pair] - 1, pj[pair] - 1
    theta = np.arctan2(z[j] - z[i], x[j] - x[i])
    return float(np.abs(np.mean(np.exp(6j * theta)))), 2.0 * pair.sum() / x.size


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--particles", type=int, default=300)
    parser.add_argument("--width", type=float, default=15)
    parser.add_argument("--seeds", type=int, nargs="+", default=[1, 2, 3])
    parser.add_argument("--json", action="store_true")
    args = parser.parse_args(argv)

    import granstat as gs
    from scipy.stats import ks_2samp

    forces = {}
    rows = []
    timing = {}
    for protocol in ("lattice", "poured"):
        per_load = {load: [] for load in LOADS}
        order = {load: [] for load in LOADS}
        t0 = time.perf_counter()
        for seed in args.seeds:
            with warnings.catch_warnings():
                warnings.simplefilter("ignore")
                ds = gs.open_source("dem", loads=LOADS, particles=args.particles, width_diameters=args.width,
                                    seed=seed, initial=protocol).read()
            for k, load in enumerate(LOADS):
                sel = ds["snapshot_index"].values == k
                fn = ds["normal_force"].values[sel]
                fn = fn[fn > 0]
                per_load[load].append(fn / fn.mean())
                order[load].append(psi6(ds, k) + (int(ds["converged"].values[k]),))
        timing[protocol] = time.perf_counter() - t0
        for load in LOADS:
            f = np.concatenate(per_load[load])
            forces[(protocol, load)] = f
            report = gs.fit(f, models=MODELS, method="mle")
            tf = report.result("time-fractional")
            nf = report.result("neutral-fractional")
            best = report.best("aic")
            o = np.array(order[load])
            rows.append({
                "protocol": protocol, "load": load, "contacts": int(f.size),
                "psi6": float(o[:, 0].mean()), "psi6_sd": float(o[:, 0].std(ddof=1)) if len(o) > 1 else 0.0,
                "z_pairs": float(o[:, 1].mean()), "converged": int(o[:, 2].min()),
                "beta_tf": tf.params.get("beta"), "beta_tf_err": tf.stderr.get("beta"),
                "alpha_nf": nf.params.get("alpha"), "alpha_nf_err": nf.stderr.get("alpha"),
                "best_aic": best.model,
                "f_weak_fraction": float(np.mean(f < 1.0)), "f_max": float(f.max()),
            })
    for load in LOADS:
        ks = float(ks_2samp(forces[("lattice", load)], forces[("poured", load)]).statistic)
        for row in rows:
            if row["load"] == load:
                row["ks_lattice_vs_poured"] = ks
    # seed-to-seed KS spread of each protocol alone, for scale
    out = {"particles": args.particles, "width_diameters": args.width, "seeds": args.seeds, "seconds": timing,
           "rows": rows}
    if args.json:
        print(json.dumps(out, indent=1))
    else:
        for row in rows:
            print(row)
        print(timing)


if __name__ == "__main__":
    main()
