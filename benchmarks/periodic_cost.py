"""What the minimum image costs: granstat.network on a periodic pack against the same pack in a bounded box (issue 22).

The pack: a jittered simple cubic lattice of n^3 overlapping spheres (n = 30 by
default: 27,000 spheres, 78,300 contacts) with random contact forces, in the
middle of a box of 2n diameters per axis, given without branch vectors (the
network makes them from the positions, with the minimum image where the box is
periodic) and with contact points.  Two datasets: the box periodic along x, y,
z and split across its x faces (shifted by half the box and wrapped), and the
same pack unsplit in a bounded box (the fields on the box's own grid).  Each function runs once to warm numba,
then ``--repeats`` times; printed: the best time of each (s), the ratio
periodic / bounded, and the largest relative difference of the results (the
error the split leaves: rounding).  Baseline: the bounded run of the same
function, in the same process.

    python benchmarks/periodic_cost.py [--n 30] [--repeats 3] [--json]
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import time
import warnings

for _name in ("NUMBA_NUM_THREADS", "OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_name, "1")

import numpy as np  # noqa: E402

import granstat as gs  # noqa: E402
from granstat.dataset import from_snapshots  # noqa: E402

RADIUS = 0.5e-3


def lattice(n: int, split: bool, seed: int = 7):
    rng = np.random.default_rng(seed)
    spacing = 0.99 * 2 * RADIUS
    box = 2 * n * 2 * RADIUS
    grid = np.stack(np.meshgrid(*[np.arange(n)] * 3, indexing="ij"), axis=-1).reshape(-1, 3)
    pos = 0.5 * box - 0.5 * (n - 1) * spacing + grid * spacing + rng.uniform(-2e-6, 2e-6, size=grid.shape)
    flat = lambda g: (g[:, 0] * n + g[:, 1]) * n + g[:, 2]  # noqa: E731
    pi, pj = [], []
    for axis in range(3):
        step = np.eye(3, dtype=int)[axis]
        keep = grid[:, axis] < n - 1
        pi.append(flat(grid[keep]))
        pj.append(flat(grid[keep] + step))
    pi, pj = np.concatenate(pi), np.concatenate(pj)
    branch = pos[pj] - pos[pi]
    dist = np.linalg.norm(branch, axis=1)
    unit = branch / dist[:, None]
    fn = rng.exponential(1.0, size=pi.size)
    tangent = np.cross(unit, rng.standard_normal((pi.size, 3)))
    tangent /= np.linalg.norm(tangent, axis=1)[:, None]
    force = -fn[:, None] * unit + (0.3 * fn * rng.uniform(size=pi.size))[:, None] * tangent
    point = pos[pi] + (RADIUS - (2 * RADIUS - dist) / 2)[:, None] * unit
    if split:
        pos[:, 0] = np.mod(pos[:, 0] + 0.5 * box, box)
        point[:, 0] = np.mod(point[:, 0] + 0.5 * box, box)
    snap = {"normal_force": fn, "particle_i": pi + 1, "particle_j": pj + 1, "overlap": 2 * RADIUS - dist,
            "box_lower": np.zeros(3), "box_upper": np.full(3, box), "box_periodic": np.full(3, split)}
    for a, name in enumerate("xyz"):
        snap[f"force_{name}"] = force[:, a]
        snap[f"contact_{name}"] = point[:, a]
    m = pos.shape[0]
    particles = {"particle_id": np.arange(1, m + 1), "radius": np.full(m, RADIUS), "mass": np.full(m, 1e-6),
                 "x": pos[:, 0], "y": pos[:, 1], "z": pos[:, 2]}
    return from_snapshots([snap], particles=particles, source="benchmark"), box


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--n", type=int, default=30)
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument("--json", action="store_true")
    args = parser.parse_args(argv)
    periodic, box = lattice(args.n, split=True)
    bounded, _ = lattice(args.n, split=False)
    jobs = {
        "stress": lambda ds: gs.network.stress(ds, volume=box**3).values,
        "particle_stress": lambda ds: gs.network.particle_stress(ds).values,
        "force_chains": lambda ds: gs.network.force_chains(ds, min_stress=None).chain_extent.values,
        # the bounded grid: the box itself (the periodic grid's cells), so both integrate every contact
        "fields_integral": lambda ds: (lambda f: f.stress.sum(dim=("x", "y", "z")).values * f.attrs["cell_volume"])(
            gs.network.fields(ds, width=2.0, bounds=None if ds is periodic else [(0.0, box)] * 3)),
        "force_correlation": lambda ds: gs.network.force_correlation(ds, max_distance=5.0).correlation.values,
    }
    rows = []
    warnings.simplefilter("ignore")
    for name, job in jobs.items():
        times = {}
        values = {}
        for label, ds in (("bounded", bounded), ("periodic", periodic)):
            values[label] = job(ds)  # warm
            best = np.inf
            for _ in range(args.repeats):
                t0 = time.perf_counter()
                job(ds)
                best = min(best, time.perf_counter() - t0)
            times[label] = best
        a, b = np.nan_to_num(values["periodic"]), np.nan_to_num(values["bounded"])
        scale = np.abs(b).max() if b.size else 1.0
        rows.append({"function": name, "bounded_s": times["bounded"], "periodic_s": times["periodic"],
                     "ratio": times["periodic"] / times["bounded"],
                     "max_rel_difference": float(np.abs(a - b).max() / scale) if b.size else 0.0})
    out = {"machine": f"{platform.processor() or platform.machine()}, {os.cpu_count()} cpus, "
                      f"python {platform.python_version()}, numpy {np.__version__}",
           "particles": int(bounded.sizes["particle"]), "contacts": int(bounded.sizes["contact"]), "rows": rows}
    if args.json:
        print(json.dumps(out, indent=1))
        return
    print(f"{out['particles']} particles, {out['contacts']} contacts; {out['machine']}")
    print(f"{'function':<18} {'bounded (s)':>12} {'periodic (s)':>13} {'ratio':>7} {'max rel diff':>13}")
    for r in rows:
        print(f"{r['function']:<18} {r['bounded_s']:>12.4f} {r['periodic_s']:>13.4f} {r['ratio']:>7.2f} "
              f"{r['max_rel_difference']:>13.2e}")


if __name__ == "__main__":
    main()
