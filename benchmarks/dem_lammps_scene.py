"""granstat's DEM and LAMMPS on the same scene (issue 13): lattices written as data files.

    python benchmarks/dem_lammps_scene.py lammps  --particles 300 --width 15.5 --rows 21 --seeds 1 2 3 4
    python benchmarks/dem_lammps_scene.py granstat --particles 300 --width 15.5 --rows 21 --seeds 1 2 3 4
    python benchmarks/dem_lammps_scene.py compare

For each seed a hexagonal lattice (spacing 1.01 d, ``--rows`` rows alternating
n and n - 1 sites in a box ``--width`` diameters wide, ``--particles`` sites
kept at random) is written as a LAMMPS ``atom_style sphere`` data file
(:func:`granstat_dem.placement.write_lammps_data`).  ``lammps`` runs
``tests/data/lammps_scene/in.scene`` on it (one rank; the piston a rigid row
of floor(width) spheres), ``granstat`` runs ``gs.open_source("dem",
initial=<file>, ...)`` with the same physics (E = 1e9 Pa, nu 0.29, friction
0.29, e = 0.5, walls of the grains' material, ``piston="spheres"``,
``load_ramp=0.05``, ``relaxation="dynamics"``, the same time step).  Each
writes the grain-grain normal forces of every (seed, load) to
``<out>/<code>.npz`` and its times to ``<out>/<code>.json``; ``compare``
prints the table of docs/benchmarks/dem.md (pooled KS of f = F/<F>, LAMMPS's
seed-to-seed KS spread, mean grain-grain force, grain-grain contacts).
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
import time

import numpy as np

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(HERE)
SCENE = os.path.join(ROOT, "tests", "data", "lammps_scene")
sys.path.insert(0, os.path.join(ROOT, "plugins"))

LOADS = (0.0, 490.0, 2000.0)
PHYSICS = dict(E=1e9, nu=0.29, e=0.5, mu=0.29, density=7900.0, diameter=0.01)


def lattice(seed, particles, width_d, rows, spacing_d=1.01):
    """Positions (N, 2), radii and masses of the seed's lattice; box width (m)."""
    from granstat_dem.placement import hexagonal_sites, lattice_rows

    d = PHYSICS["diameter"]
    width = width_d * d
    n = lattice_rows(width, d, spacing_d * d)
    sites = hexagonal_sites(width, d, spacing_d * d, (rows // 2) * (2 * n - 1) + (rows % 2) * n)
    rng = np.random.default_rng(seed)
    keep = np.sort(rng.choice(sites.shape[0], size=particles, replace=False))
    pos = sites[keep]
    radius = np.full(particles, 0.5 * d)
    mass = PHYSICS["density"] * 4.0 / 3.0 * np.pi * radius**3
    return pos, radius, mass, width


def write_inputs(workdir, seed, args):
    from granstat_dem.placement import write_lammps_data

    pos, radius, mass, width = lattice(seed, args.particles, args.width, args.rows)
    data = os.path.join(workdir, f"data.lattice.{seed}")
    top = float(np.max(pos[:, 1] + radius))
    write_lammps_data(data, pos, radius, mass, width, height=2.0 * top + 0.05,
                      title=f"issue-13 lattice seed {seed}")
    d = PHYSICS["diameter"]
    npist = int(np.floor(width / d * (1 + 1e-9)))
    xs = 0.5 * d + (width - d) * np.arange(npist) / (npist - 1)
    piston = os.path.join(workdir, "piston.in")
    with open(piston, "w") as f:
        for x in xs:
            f.write(f"create_atoms 2 single {x:.17g} {top + 1.5 * d:.17g} 0.0 units box\n")
        f.write(f"set type 2 diameter {d:.17g}\nset type 2 mass {mass[0]:.17g}\n")
    return data, piston, width, npist


def run_lammps(args):
    results, forces = {}, {}
    for seed in args.seeds:
        work = tempfile.mkdtemp(prefix=f"lmp_scene_{seed}_")
        data, piston, width, npist = write_inputs(work, seed, args)
        v = dict(data=data, piston=piston, E=PHYSICS["E"], nu=PHYSICS["nu"], e=PHYSICS["e"], mu=PHYSICS["mu"],
                 Ew=PHYSICS["E"], nuw=PHYSICS["nu"], muw=PHYSICS["mu"], width=width, dt=args.dt,
                 ramp=0.05, settle=0.05, kestop=1e-9, npist=npist, maxsteps=args.maxsteps,
                 diam=PHYSICS["diameter"], rho=PHYSICS["density"])
        cmd = [args.lmp, "-in", os.path.join(SCENE, "in.scene"), "-log", "log.lammps", "-echo", "none", "-nocite"]
        for key, value in v.items():
            cmd += ["-var", key, str(value)]
        t0 = time.perf_counter()
        out = subprocess.run(cmd, cwd=work, capture_output=True, text=True,
                             env=dict(os.environ, OMP_NUM_THREADS="1"))
        wall = time.perf_counter() - t0
        if out.returncode != 0:
            raise RuntimeError(f"LAMMPS failed in {work}:\n{out.stdout[-3000:]}\n{out.stderr[-2000:]}")
        stages = [line.split() for line in out.stdout.splitlines() if line.startswith("STAGE")]
        results[str(seed)] = {"wall_s": wall, "stages": [
            {"load": float(s[2]), "steps": int(s[4]), "time": float(s[6]), "ke": float(s[8]),
             "floor": float(s[10]), "sides": float(s[12])} for s in stages]}
        for load in LOADS:
            rows = np.loadtxt(os.path.join(work, f"contacts.{load:g}.dump"), skiprows=9, ndmin=2)
            gg = (rows[:, 0] <= args.particles) & (rows[:, 1] <= args.particles) & (rows[:, 2] > 0)
            forces[f"s{seed}_L{load:g}"] = rows[gg, 2]
        print(f"seed {seed}: LAMMPS {wall:.1f} s", results[str(seed)]["stages"], flush=True)
    return results, forces


def run_granstat(args):
    import granstat as gs

    results, forces = {}, {}
    for seed in args.seeds:
        work = tempfile.mkdtemp(prefix=f"gs_scene_{seed}_")
        data, _, width, npist = write_inputs(work, seed, args)
        if args.data:  # the very files LAMMPS read
            data = os.path.join(args.data, f"data.lattice.{seed}")
        t0 = time.perf_counter()
        ds = gs.open_source("dem", initial=data, youngs_modulus=PHYSICS["E"], wall_youngs_modulus=PHYSICS["E"],
                            wall_poisson_ratio=PHYSICS["nu"], wall_friction=PHYSICS["mu"],
                            friction=PHYSICS["mu"], restitution=PHYSICS["e"], relaxation="dynamics",
                            piston="spheres", piston_mass=npist * PHYSICS["density"] * np.pi / 6 * 0.01**3,
                            load_ramp=0.05, loads=list(LOADS), timestep=args.dt,
                            max_time_per_load=args.max_time).read()
        wall = time.perf_counter() - t0
        counts = ds["contact_count"].values
        start = np.concatenate([[0], np.cumsum(counts)])
        stages = []
        for k, load in enumerate(LOADS):
            sl = slice(start[k], start[k + 1])
            pi, pj = ds["particle_i"].values[sl], ds["particle_j"].values[sl]
            fn = ds["normal_force"].values[sl]
            gg = (pi > 0) & (pj > 0) & (fn > 0)
            forces[f"s{seed}_L{load:g}"] = fn[gg]
            stages.append({"load": load, "steps": int(ds["timestep"].values[k]),
                           "converged": int(ds["converged"].values[k]),
                           "vertical_force_residual": float(ds["vertical_force_residual"].values[k]),
                           "max_force_imbalance": float(ds["max_force_imbalance"].values[k])})
        results[str(seed)] = {"wall_s": wall, "stages": stages}
        print(f"seed {seed}: granstat {wall:.1f} s", stages, flush=True)
    return results, forces


def ks(a, b):
    from scipy.stats import ks_2samp

    return float(ks_2samp(a, b).statistic)


def compare(out):
    lf = np.load(os.path.join(out, "lammps.npz"))
    gf = np.load(os.path.join(out, "granstat.npz"))
    seeds = sorted({k.split("_")[0] for k in lf.files})
    rows = []
    for load in LOADS:
        key = f"L{load:g}"
        lam = [lf[f"{s}_{key}"] for s in seeds]
        gsf = [gf[f"{s}_{key}"] for s in seeds if f"{s}_{key}" in gf.files]
        lam_f = np.concatenate([x / x.mean() for x in lam])
        gs_f = np.concatenate([x / x.mean() for x in gsf])
        spread = max(ks(lam[a] / lam[a].mean(), lam[b] / lam[b].mean())
                     for a in range(len(lam)) for b in range(a + 1, len(lam)))
        mean_l = np.mean([x.mean() for x in lam])
        mean_g = np.mean([x.mean() for x in gsf])
        n_l = np.mean([x.size for x in lam])
        n_g = np.mean([x.size for x in gsf])
        rows.append({"load": load, "ks": ks(lam_f, gs_f), "lammps_spread": spread,
                     "mean_force_lammps": mean_l, "mean_force_granstat": mean_g,
                     "mean_force_diff": mean_g / mean_l - 1, "contacts_lammps": n_l, "contacts_granstat": n_g,
                     "contacts_diff": n_g / n_l - 1})
    return rows


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("code", choices=["lammps", "granstat", "compare"])
    parser.add_argument("--particles", type=int, default=300)
    parser.add_argument("--width", type=float, default=15.5, help="box width in diameters")
    parser.add_argument("--rows", type=int, default=21)
    parser.add_argument("--seeds", type=int, nargs="+", default=[1, 2, 3, 4])
    parser.add_argument("--dt", type=float, default=2e-5)
    parser.add_argument("--maxsteps", type=int, default=500000)
    parser.add_argument("--max-time", type=float, default=10.0)
    parser.add_argument("--lmp", default="lmp")
    parser.add_argument("--data", help="granstat: read data.lattice.<seed> from this folder instead of writing them")
    parser.add_argument("--out", default=os.path.join(SCENE, "results"))
    args = parser.parse_args(argv)
    os.makedirs(args.out, exist_ok=True)
    if args.code == "compare":
        rows = compare(args.out)
        print(json.dumps(rows, indent=1))
        return
    results, forces = run_lammps(args) if args.code == "lammps" else run_granstat(args)
    meta = {"particles": args.particles, "width_diameters": args.width, "rows": args.rows, "dt": args.dt,
            "seeds": args.seeds, "results": results}
    with open(os.path.join(args.out, f"{args.code}.json"), "w") as f:
        json.dump(meta, f, indent=1)
    np.savez_compressed(os.path.join(args.out, f"{args.code}.npz"), **forces)


if __name__ == "__main__":
    main()
