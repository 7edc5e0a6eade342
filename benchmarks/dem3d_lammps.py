"""granstat's 3D DEM and LAMMPS on the shared 3D scene (issue 24): the same initial states, the same statistics.

    python benchmarks/dem3d_lammps.py granstat --data DIR --seeds 1 2 --out OUT      # runs granstat
    python benchmarks/dem3d_lammps.py compare --lammps tests/data/lammps_3d/ensemble1500 --granstat OUT

``granstat`` runs ``gs.open_source("dem", dimension=3, initial=DIR/data.seed<S>.pack3d, ...)`` (the files
``../shared/lammps_3d/gen_pack3d.py`` writes) with the physics of ``../shared/lammps_3d/in.ensemble_3d.lmp``:
E = 1e9 Pa, nu = 0.3, e = 0.5 (Tsuji), mu = 0.3 for grains and walls, walls of the grains' material with
the constants of LAMMPS's ``fix wall/gran`` (``wall_law="lammps"``; ``--wall-law hertz``: granstat's
default, the materials mixed as a pair), a piston of 10 x 10 touching spheres of 10 mm
(``piston="spheres"``, mass 100 x 2500 pi/6 (0.01)^3 kg), the pushes ramped over 0.05 s, time step
5e-6 s, plain dynamics (``relaxation="dynamics"``), a snapshot of the
settled pack before the piston (``settled_snapshot=True``) and at each push (100 N, 400 N).  It writes the
grain-grain normal forces to OUT/granstat.npz and the snapshot scalars (with the same names as
``tests/data/lammps_3d/reduce.py`` writes for LAMMPS) and the wall-clock times to OUT/granstat.json.
``compare`` prints, per load: the pooled KS distance of f = F/<F> (granstat's seeds pooled against
LAMMPS's) beside LAMMPS's largest seed-to-seed KS distance, the mean grain-grain force and the number of
grain-grain contacts (granstat / LAMMPS - 1, seed by seed and pooled), and the bottom wall's and the side
walls' shares of weight + push + piston weight.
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
ROOT = os.path.dirname(HERE)
sys.path.insert(0, os.path.join(ROOT, "plugins"))

DENSITY = 2500.0
PISTON_DIAMETER = 0.01


def scene_options(data, loads, piston_spheres, **extra):
    """The ``dem`` options of the LAMMPS 3D scene for the data file ``data`` (``wall_law`` in ``extra``)."""
    piston_mass = piston_spheres * DENSITY * np.pi / 6.0 * PISTON_DIAMETER**3
    return dict(dimension=3, initial=data, youngs_modulus=1e9, poisson_ratio=0.3, density=DENSITY,
                restitution=0.5, friction=0.3, wall_youngs_modulus=1e9, wall_poisson_ratio=0.3, wall_friction=0.3,
                piston="spheres", piston_mass=piston_mass, load_ramp=0.05, loads=list(loads),
                settled_snapshot=True, timestep=5e-6, relaxation="dynamics", **extra)


def snapshot_scalars(ds, k):
    """The scalars reduce.py writes for LAMMPS, of granstat's snapshot ``k``."""
    sel = ds["snapshot_index"].values == k
    fn = ds["normal_force"].values[sel]
    pi, pj = ds["particle_i"].values[sel], ds["particle_j"].values[sel]
    fz = ds["force_z"].values[sel]
    grains = (pi > 0) & (pj > 0) & (fn > 0)
    side = np.isin(pj, (-3, -4, -6, -7))
    return fn[grains], {
        "grain_contacts": int(grains.sum()), "mean_force": float(fn[grains].mean()),
        "bottom_load": float(fn[pj == -1].sum()), "side_load": float(fn[side].sum()),
        "side_friction_z": float(fz[side].sum()), "weight": float(ds["mass"].values.sum() * 9.81),
        "piston_contacts": int((pj == -2).sum()), "grains": int(ds.sizes["particle"]),
        "converged": int(ds["converged"].values[k]), "time": float(ds["time"].values[k]),
        "vertical_force_residual": float(ds["vertical_force_residual"].values[k]),
    }


def run_granstat(args):
    import granstat as gs

    arrays, table, times = {}, {}, {}
    for seed in args.seeds:
        data = os.path.join(args.data, f"data.seed{seed}.{args.suffix}")
        t0 = time.perf_counter()
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            ds = gs.open_source("dem", **scene_options(data, args.loads, args.piston_spheres,
                                                       max_time_per_load=args.max_time,
                                                       wall_law=args.wall_law)).read()
        times[str(seed)] = time.perf_counter() - t0
        for k, load in enumerate([0.0] + list(args.loads)):
            fn, scalars = snapshot_scalars(ds, k)
            arrays[f"s{seed}_L{load:g}"] = fn
            table[f"s{seed}_L{load:g}"] = scalars
        print(f"seed {seed}: {times[str(seed)]:.0f} s", {key: table[key] for key in table if key.startswith(f"s{seed}_")},
              flush=True)
    os.makedirs(args.out, exist_ok=True)
    np.savez_compressed(os.path.join(args.out, "granstat.npz"), **arrays)
    with open(os.path.join(args.out, "granstat.json"), "w") as f:
        json.dump({"seeds": args.seeds, "loads": [0.0] + list(args.loads), "snapshots": table, "wall_s": times,
                   "wall_law": args.wall_law},
                  f, indent=1, sort_keys=True)


def compare(args):
    from scipy.stats import ks_2samp

    lam = json.load(open(os.path.join(args.lammps, "lammps.json")))
    ours = json.load(open(os.path.join(args.granstat, "granstat.json")))
    lf = np.load(os.path.join(args.lammps, "lammps.npz"))
    gf = np.load(os.path.join(args.granstat, "granstat.npz"))
    seeds = [s for s in ours["seeds"] if s in lam["seeds"]]
    print(f"seeds {seeds}")
    print("| load (N) | pooled KS | LAMMPS seed-to-seed KS (max) | mean F: granstat / LAMMPS - 1 | contacts: "
          "granstat / LAMMPS - 1 | bottom share granstat, LAMMPS | side-wall friction share granstat, LAMMPS |")
    print("|---|---|---|---|---|---|---|")
    for load in ours["loads"]:
        key = [f"s{s}_L{load:g}" for s in seeds]
        a = [lf[k] for k in key]
        b = [gf[k] for k in key]
        spread = max([ks_2samp(x / x.mean(), y / y.mean()).statistic for i, x in enumerate(a) for y in a[i + 1:]],
                     default=float("nan"))
        pooled = ks_2samp(np.concatenate([x / x.mean() for x in a]), np.concatenate([y / y.mean() for y in b]))
        mean = [g.mean() / x.mean() - 1 for g, x in zip(b, a)]
        count = [g.size / x.size - 1 for g, x in zip(b, a)]
        pooled_mean = np.mean(np.concatenate(b)) / np.mean(np.concatenate(a)) - 1
        pooled_count = sum(g.size for g in b) / sum(x.size for x in a) - 1

        def shares(table):
            out = []
            for k in key:
                s = table["snapshots"][k]
                total = s["weight"] + (load + args.piston_weight if load > 0 else 0.0)
                out.append((s["bottom_load"] / total, s["side_friction_z"] / total))
            return np.array(out).mean(axis=0)

        gb, gside = shares(ours)
        lb, lside = shares(lam)
        print(f"| {load:g} | {pooled.statistic:.3f} | {spread:.3f} | {pooled_mean:+.1%} "
              f"({', '.join(f'{m:+.1%}' for m in mean)}) | {pooled_count:+.1%} ({', '.join(f'{c:+.1%}' for c in count)}) "
              f"| {gb:.3f}, {lb:.3f} | {gside:.3f}, {lside:.3f} |")
    print("granstat wall-clock s per seed:", ours.get("wall_s"))


def main(argv=None):
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    sub = p.add_subparsers(dest="command", required=True)
    g = sub.add_parser("granstat")
    g.add_argument("--data", required=True, help="folder of data.seed<S>.<suffix> (gen_pack3d.py's output)")
    g.add_argument("--suffix", default="pack3d")
    g.add_argument("--seeds", type=int, nargs="+", default=[1])
    g.add_argument("--loads", type=float, nargs="+", default=[100.0, 400.0])
    g.add_argument("--piston-spheres", type=int, default=100)
    g.add_argument("--max-time", type=float, default=3.0, help="max_time_per_load (s), LAMMPS's 600000 steps")
    g.add_argument("--wall-law", default="lammps", choices=("hertz", "lammps"),
                   help="the flat walls' constants: LAMMPS's fix wall/gran (default, the same physics as LAMMPS's "
                        "scene) or granstat's default, the materials mixed as a pair")
    g.add_argument("--out", required=True)
    c = sub.add_parser("compare")
    c.add_argument("--lammps", required=True)
    c.add_argument("--granstat", required=True)
    c.add_argument("--piston-weight", type=float, default=100 * DENSITY * np.pi / 6 * PISTON_DIAMETER**3 * 9.81)
    args = p.parse_args(argv)
    (run_granstat if args.command == "granstat" else compare)(args)
    return 0


if __name__ == "__main__":
    sys.exit(main())
