"""Run time against error of the DEM's numerical settings (time step, relaxation, KE threshold).

    python benchmarks/dem_accuracy.py [--particles 1032] [--quick] [--out docs/_static/dem_accuracy.png]

Every run is the paper's steel study (loads 0, 490, 2000 N, seed 1 unless
stated).  Its error is measured two ways:

* **P(f)**: the two-sample Kolmogorov-Smirnov distance between the run's
  normalised particle-particle normal forces f = F/<F> and those of a
  converged *reference* run (dynamics, 0.15 x the Rayleigh time step,
  ke_threshold 1e-7, force tolerance 1e-4, balance tolerance 1e-6), maximised over the three loads;
  the settings vary one at a time around the defaults (quasistatic,
  c = 0.3, 0.5 x the Rayleigh time, ke_threshold 1e-5);
* **force balance**: the relative residual of the vertical balance of the whole
  pack (bottom wall's normal force + the side walls' vertical friction =
  particles' weight + piston's contact force), maximised over the loads, and
  the piston's imbalance |F_piston - (load + M g)| / (load + M g).

A static pack is a chaotic function of the path that led to it: any change of
the settings gives a different pack, and the KS distance then cannot go below
the seed-to-seed spread (KS distance between seeds 1 and 2, 3, 4 of the
default dynamics run), which the figure draws as a band.  A setting is
acceptable when its KS distance lies inside that band and its force balance is
small.  Prints a markdown table, writes the figure.
"""

from __future__ import annotations

import argparse
import json
import os
import sys
import time
import warnings


HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(HERE)
sys.path.insert(0, os.path.join(ROOT, "plugins"))

LOADS = (0.0, 490.0, 2000.0)


def run(particles, seed=1, **options):
    """Run the steel study; returns (seconds, per-load forces, balances)."""
    from granstat_dem import _kernels as K
    from granstat_dem.materials import STEEL
    from granstat_dem.pack import Pack
    from granstat_dem.simulation import Simulation

    pack = Pack.hexagonal(STEEL, particles, seed=seed)
    t0 = time.perf_counter()
    sim = Simulation(pack, **options)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        sim.settle()
        forces, vertical, piston, converged = [], [], [], []
        for load in LOADS:
            snap = sim.load_step(load)
            converged.append(int(snap["converged"][0]))
            pp = snap["particle_j"] > 0
            forces.append(snap["normal_force"][pp])
            g = sim.params[K.P_GRAVITY]
            weight = float(sim.mass.sum() * g)
            target = load + sim.pack.piston_mass * g
            fp = float(sim.normal_wall[:, K.WALL_PISTON].sum())
            bottom = float(sim.normal_wall[:, K.WALL_BOTTOM].sum())
            side = 0.0
            if sim.tangential_wall is not None:  # vertical friction of the side walls on the particles
                side = float(sim.tangential_wall[:, K.WALL_RIGHT].sum() - sim.tangential_wall[:, K.WALL_LEFT].sum())
            vertical.append(abs(bottom + side - weight - fp) / (weight + fp))
            piston.append(abs(fp - target) / target)
    seconds = time.perf_counter() - t0
    return {"seconds": seconds, "steps": sim.step_count, "forces": forces, "vertical": max(vertical),
            "piston": max(piston), "converged": min(converged)}


def ks_distance(a, b):
    from scipy.stats import ks_2samp

    return float(ks_2samp(a / a.mean(), b / b.mean()).statistic)


def max_ks(result, reference):
    return max(ks_distance(f, g) for f, g in zip(result["forces"], reference["forces"]))


def plot(rows, spread, reference, n, out):
    """Two panels against the cost in steps (wall-clock time on a shared machine is noisy)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, (ax1, ax2) = plt.subplots(1, 2, figsize=(10, 4))
    ax1.axhspan(min(spread), max(spread), color="0.85", label="seed-to-seed spread")
    markers = {"seed spread": "s", "time step": "o", "relaxation": "^", "KE threshold": "v", "default": "*"}
    for group, marker in markers.items():
        sel = [r for r in rows if r["group"] == group]
        if not sel:
            continue
        x = [r["steps"] for r in sel]
        size = 80 if marker == "*" else 30
        ax1.scatter(x, [r["ks"] for r in sel], marker=marker, s=size, label=group)
        ax2.scatter(x, [max(r["vertical"], 1e-12) for r in sel], marker=marker, s=size, label=group)
        for r in sel:
            ax1.annotate(r["setting"], (r["steps"], r["ks"]), fontsize=6)
            ax2.annotate(r["setting"], (r["steps"], max(r["vertical"], 1e-12)), fontsize=6)
    ax1.set_ylim(0.0, 1.15 * max(max(spread), max(r["ks"] for r in rows)))
    for ax in (ax1, ax2):
        ax.set_xlabel("time steps of the whole study (cost)")
        ax.ticklabel_format(axis="x", style="sci", scilimits=(0, 0))
    ax1.set_ylabel("max KS distance of P(f) to the reference")
    ax1.legend(fontsize=7, loc="lower left")
    ax2.set_ylabel("vertical force-balance residual")
    ax2.set_yscale("log")
    fig.suptitle(f"granstat DEM, steel, {n} particles, loads 0/490/2000 N "
                 f"(reference: {reference['steps']} steps, {reference['seconds']:.0f} s)", fontsize=9)
    fig.tight_layout()
    os.makedirs(os.path.dirname(out), exist_ok=True)
    fig.savefig(out, dpi=120)


def seed_study(n, seeds):
    """Is the quasi-static P(f) within the seed-to-seed spread of the dynamics?

    Runs seeds 1..S with ``relaxation="dynamics"`` and with the default
    quasi-static mode; prints the max-over-loads KS distances of the pairs
    dynamics/dynamics (different seeds), quasistatic/quasistatic (different
    seeds), quasistatic/dynamics (different seeds) and quasistatic/dynamics
    (same seed), with their run times.
    """
    import itertools

    runs = {mode: [run(n, seed=s, relaxation=mode) for s in range(1, seeds + 1)]
            for mode in ("dynamics", "quasistatic")}

    def dist(a, b):
        return max(ks_distance(f, g) for f, g in zip(a["forces"], b["forces"]))

    dyn, qs = runs["dynamics"], runs["quasistatic"]
    pairs = list(itertools.combinations(range(seeds), 2))
    groups = {
        "dynamics vs dynamics (other seed)": [dist(dyn[i], dyn[j]) for i, j in pairs],
        "quasistatic vs quasistatic (other seed)": [dist(qs[i], qs[j]) for i, j in pairs],
        "quasistatic vs dynamics (other seed)": [dist(qs[i], dyn[j]) for i in range(seeds)
                                                 for j in range(seeds) if i != j],
        "quasistatic vs dynamics (same seed)": [dist(qs[i], dyn[i]) for i in range(seeds)],
    }
    print(f"| pairs ({n} particles, seeds 1-{seeds}) | n | KS min | KS mean | KS max |")
    print("|---|---|---|---|---|")
    for label, values in groups.items():
        print(f"| {label} | {len(values)} | {min(values):.3f} | {sum(values) / len(values):.3f} | "
              f"{max(values):.3f} |")
    for mode, rs in runs.items():
        print(f"{mode}: mean run time {sum(r['seconds'] for r in rs) / seeds:.1f} s, "
              f"mean steps {sum(r['steps'] for r in rs) / seeds:.0f}")
    return groups


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--particles", type=int, default=1032)
    parser.add_argument("--quick", action="store_true", help="fewer settings (a smoke run)")
    parser.add_argument("--out", default=os.path.join(ROOT, "docs", "_static", "dem_accuracy.png"))
    parser.add_argument("--json", default=None, help="also write the rows to this JSON file")
    parser.add_argument("--replot", default=None, help="only redraw the figure from a --json file")
    parser.add_argument("--seed-study", type=int, default=0, metavar="S",
                        help="instead: seeds 1..S in both modes, KS distances within and across modes")
    args = parser.parse_args(argv)
    n = args.particles
    if args.seed_study:
        return seed_study(n, args.seed_study)
    if args.replot:
        with open(args.replot) as f:
            saved = json.load(f)
        plot(saved["rows"], saved["spread"], saved["reference"], n, args.out)
        print(f"figure: {args.out}")
        return

    reference = run(n, relaxation="dynamics", safety_factor=0.15, ke_threshold=1e-7, force_tolerance=1e-4,
                    balance_tolerance=1e-6, max_time_per_load=1.5)
    print(f"reference: {reference['seconds']:.1f} s, {reference['steps']} steps", file=sys.stderr)
    rows = []

    def add(group, label, result):
        row = {"group": group, "setting": label, "seconds": result["seconds"], "steps": result["steps"],
               "ks": max_ks(result, reference), "vertical": result["vertical"], "piston": result["piston"],
               "converged": result["converged"]}
        rows.append(row)
        print(json.dumps(row), file=sys.stderr)

    seeds = (2, 3) if args.quick else (2, 3, 4)
    base = run(n, relaxation="dynamics")
    add("seed spread", "dynamics (default dt), seed 1", base)
    spread = []
    for seed in seeds:
        other = run(n, seed=seed, relaxation="dynamics")
        spread.append(max(ks_distance(f, g) for f, g in zip(base["forces"], other["forces"])))
    # one setting at a time around the defaults (quasistatic, c = 0.3, safety 0.5, ke 1e-5)
    add("default", "quasistatic (defaults)", run(n))
    for factor in ((0.3,) if args.quick else (0.2, 0.3, 0.7, 0.9)):
        add("time step", f"safety {factor}", run(n, safety_factor=factor))
    for label, options in [("c = 0.7", dict(local_damping=0.7)),
                           ("c = 0.9", dict(local_damping=0.9))][: 1 if args.quick else 2]:
        add("relaxation", label, run(n, **options))
    for threshold in ((1e-3,) if args.quick else (1e-3, 1e-4, 1e-6)):
        add("KE threshold", f"ke {threshold:g}", run(n, ke_threshold=threshold))

    print(f"\nreference run (dynamics, safety 0.15, ke 1e-7): {reference['seconds']:.1f} s, "
          f"{reference['steps']} steps; vertical balance {reference['vertical']:.2e}, "
          f"piston {reference['piston']:.2e}")
    print(f"seed-to-seed KS spread (seed 1 vs {', '.join(map(str, seeds))}): "
          f"{min(spread):.3f} - {max(spread):.3f}\n")
    print("| group | setting | run time (s) | steps | KS to reference | vertical balance | piston balance | static |")
    print("|---|---|---|---|---|---|---|---|")
    for r in rows:
        print(f"| {r['group']} | {r['setting']} | {r['seconds']:.1f} | {r['steps']} | {r['ks']:.3f} | "
              f"{r['vertical']:.1e} | {r['piston']:.1e} | {'yes' if r['converged'] else 'no'} |")
    if args.json:
        with open(args.json, "w") as f:
            json.dump({"reference": {k: v for k, v in reference.items() if k != "forces"},
                       "spread": spread, "rows": rows}, f, indent=1)

    plot(rows, spread, reference, n, args.out)
    print(f"\nfigure: {args.out}")


if __name__ == "__main__":
    main()
