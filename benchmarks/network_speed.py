"""Speed of granstat.network on a synthetic 1e6-contact 3D snapshot (issue 11).

The pack: a periodic simple cubic lattice of n^3 spheres (n = 70 by default:
343,000 spheres, 1,029,000 contacts, Z = 6), positions jittered by 2 % of the
spacing, radii uniform in [0.49, 0.51], each contact carrying a force vector
with a random normal magnitude (exponential, mean 1 N) along the branch and a
random tangential part (up to 0.3 of it); 2 % of the sites are made rattlers
by removing all but one of their contacts.  Forces and branches are given as
vectors (the fastest path; the statistics then do not care about
equilibrium).  Each function runs once to warm numba (cache=True), then is
timed ``--repeats`` times (best and median printed).  Baseline: one pass of
``numpy.sort`` over the 1e6 normal forces, timed in the same run.

    python benchmarks/network_speed.py [--n 70] [--repeats 5] [--json]

One core: set NUMBA_NUM_THREADS=1 OMP_NUM_THREADS=1 OPENBLAS_NUM_THREADS=1 (the script does, before
importing numpy, unless they are set).
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import statistics
import time

for _name in ("NUMBA_NUM_THREADS", "OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_name, "1")

import numpy as np  # noqa: E402

import granstat as gs  # noqa: E402
from timing import times  # noqa: E402


def synthetic_pack(n: int = 70, seed: int = 1):
    rng = np.random.default_rng(seed)
    ids = np.arange(1, n**3 + 1)
    a, b, c = np.meshgrid(np.arange(n), np.arange(n), np.arange(n), indexing="ij")
    a, b, c = a.ravel(), b.ravel(), c.ravel()
    site = lambda u, v, w: ((w % n) * n + (v % n)) * n + (u % n)  # noqa: E731
    pos = np.stack([a, b, c], axis=1) + rng.normal(0, 0.02, (n**3, 3))
    i_parts, j_parts, branch_parts = [], [], []
    for axis in range(3):
        step = np.zeros(3, dtype=int)
        step[axis] = 1
        i = site(a, b, c)
        j = site(a + step[0], b + step[1], c + step[2])
        d = pos[j] - pos[i]
        d -= n * np.rint(d / n)  # minimum image
        i_parts.append(i)
        j_parts.append(j)
        branch_parts.append(d)
    i = np.concatenate(i_parts)
    j = np.concatenate(j_parts)
    branch = np.concatenate(branch_parts)
    # rattlers: 2 % of the sites keep only one contact
    rattlers = rng.choice(n**3, size=int(0.02 * n**3), replace=False)
    is_rattler = np.zeros(n**3, dtype=bool)
    is_rattler[rattlers] = True
    touches = is_rattler[i] | is_rattler[j]
    first = np.zeros(i.size, dtype=bool)
    _, keep_one = np.unique(np.where(is_rattler[i], i, j)[touches], return_index=True)
    first[np.flatnonzero(touches)[keep_one]] = True
    keep = ~touches | first
    i, j, branch = i[keep], j[keep], branch[keep]
    unit = branch / np.linalg.norm(branch, axis=1)[:, None]
    fn = rng.exponential(1.0, i.size)
    tangent = rng.normal(size=branch.shape)
    tangent -= np.einsum("ij,ij->i", tangent, unit)[:, None] * unit
    tangent /= np.linalg.norm(tangent, axis=1)[:, None]
    ft = 0.3 * fn * rng.uniform(size=i.size)
    force = -fn[:, None] * unit + ft[:, None] * tangent
    snap = {"normal_force": fn, "tangential_force": ft, "particle_i": ids[i], "particle_j": ids[j],
            "box_volume": (float(n**3), {"units": "m^3", "long_name": "box volume"})}
    for axis, name in enumerate("xyz"):
        snap[f"force_{name}"] = force[:, axis]
        snap[f"branch_{name}"] = branch[:, axis]
    particles = {"particle_id": ids, "radius": rng.uniform(0.49, 0.51, n**3),
                 "x": pos[:, 0], "y": pos[:, 1], "z": pos[:, 2]}
    return gs.from_snapshots([snap], particles=particles, source="synthetic", attrs={"friction": 0.3})


def timed(function, repeats):
    function()  # warm: numba compilation or cache load
    runs = times(function, repeats)
    return min(runs), statistics.median(runs)


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--n", type=int, default=70, help="lattice sites per side (70: 1.0e6 contacts)")
    parser.add_argument("--repeats", type=int, default=5)
    parser.add_argument("--json", action="store_true")
    args = parser.parse_args(argv)
    start = time.perf_counter()
    ds = synthetic_pack(args.n)
    build = time.perf_counter() - start
    net = gs.network
    functions = {
        "baseline numpy.sort(normal_force)": lambda: np.sort(ds["normal_force"].values),
        "coordination": lambda: net.coordination(ds),
        "stress": lambda: net.stress(ds),
        "stress (walls=False)": lambda: net.stress(ds, walls=False),
        "particle_stress": lambda: net.particle_stress(ds),
        "fabric (contact)": lambda: net.fabric(ds),
        "anisotropy": lambda: net.anisotropy(ds),
        "strong_weak": lambda: net.strong_weak(ds),
        "orientation": lambda: net.orientation(ds),
        "mobilization": lambda: net.mobilization(ds),
        "small_force_exponent": lambda: net.small_force_exponent(ds),
        "walls": lambda: net.walls(ds),
        "summary": lambda: net.summary(ds),
    }
    rows = {}
    for name, function in functions.items():
        best, median = timed(function, args.repeats)
        rows[name] = {"best_s": best, "median_s": median}
        if not args.json:
            print(f"{name:<36} best {best:8.3f} s   median {median:8.3f} s", flush=True)
    info = {
        "contacts": int(ds.sizes["contact"]), "particles": int(ds.sizes["particle"]),
        "build_s": build, "repeats": args.repeats, "machine": f"{platform.machine()} {os.cpu_count()} CPU(s)",
        "python": platform.python_version(), "numpy": np.__version__,
        "threads": os.environ.get("NUMBA_NUM_THREADS"), "timings": rows,
        "summary_target_met": rows["summary"]["median_s"] < 2.0,
    }
    if args.json:
        print(json.dumps(info, indent=2))
    else:
        print(f"{info['contacts']} contacts, {info['particles']} particles (built in {build:.1f} s); "
              f"summary target (< 2 s on one core): {'met' if info['summary_target_met'] else 'MISSED'}")


if __name__ == "__main__":
    main()
