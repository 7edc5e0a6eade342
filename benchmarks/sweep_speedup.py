"""Speed-up of a scene sweep on a 2-worker dask LocalCluster against the serial run.

Baseline: the same scene run serially in this process (``--scheduler serial``),
measured in the same run, interleaved with the dask runs, every step forced.
Two dask figures are printed: with the cluster's start-up (what
``granstat run`` on a fresh LocalCluster costs) and on a cluster already
running (``--scheduler tcp://...``, what a long study sees).

    python benchmarks/sweep_speedup.py                 # DEM sweep, 4 seeds
    python benchmarks/sweep_speedup.py --seeds 6 --particles 300 --repeats 3 --json

The numba kernels are compiled (and cached) by a warm-up run before timing.
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import sys
import tempfile
import textwrap
import time
import warnings


import numpy as np

from granstat.dataset import from_snapshots
from granstat.sources import ForceSource


class SyntheticSource(ForceSource):
    """CPU-bound stand-in for a simulation: ``work`` rounds of sorting 2e5 normal deviates per load."""

    name = "synthetic"
    description = "benchmark source: fixed CPU work per member"
    requires_path = False

    def __init__(self, path=None, *, seed: int = 1, loads=(0.0, 1.0), work: int = 40, contacts: int = 2000):
        super().__init__(path, seed=seed, loads=list(loads), work=work, contacts=contacts)

    def _read(self):
        o = self.options
        rng = np.random.default_rng(o["seed"])
        snapshots = []
        for load in o["loads"]:
            for _ in range(o["work"]):
                np.sort(rng.standard_normal(200_000))
            snapshots.append({"normal_force": rng.gamma(2.0, 0.5, o["contacts"]) * (1 + load),
                              "applied_load": float(load)})
        return from_snapshots(snapshots, source=self.name, source_options=o)


def scene_text(out_dir: str, seeds: list[int], particles: int, loads: list[float], fit: bool, source: str,
               work: int) -> str:
    if source == "dem":
        options = f"""name = "dem"
    material = "steel"
    particles = {particles}
    width_diameters = 12"""
    else:
        # by module name (not __main__), so that worker processes import it from this folder
        options = f"""name = "sweep_speedup:SyntheticSource"
    work = {work}"""
    text = f"""
    [scene]
    name = "sweep_benchmark"

    [source]
    {options}
    loads = {loads}
    seed = {seeds}

    [output]
    dir = "{out_dir}"
    """
    if fit:
        text += """
    [fit]
    models = ["gaussian", "exponential", "q"]
    method = "mle"
    """
    return textwrap.dedent(text)


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--source", choices=("dem", "synthetic"), default="dem",
                        help="dem: the built-in DEM; synthetic: a fixed amount of NumPy work per member")
    parser.add_argument("--seeds", type=int, default=4, help="sweep members (default 4)")
    parser.add_argument("--first-seed", type=int, default=2,
                        help="first seed (default 2: seed 1 of the small steel pack takes ~10x longer "
                        "than the others, and one slow member caps any speed-up)")
    parser.add_argument("--work", type=int, default=40, help="synthetic: sort rounds per load (default 40)")
    parser.add_argument("--particles", type=int, default=200, help="spheres per pack (default 200)")
    parser.add_argument("--loads", default="0,490", help="loads, N (default 0,490)")
    parser.add_argument("--workers", type=int, default=2)
    parser.add_argument("--repeats", type=int, default=2)
    parser.add_argument("--fit", action="store_true", help="also fit each member (three models)")
    parser.add_argument("--json", action="store_true", help="print one JSON object at the end")
    args = parser.parse_args(argv)
    warnings.simplefilter("ignore")

    import distributed

    from granstat.scene import read_scene, run
    from granstat.scene._run import HEAVY_KINDS

    sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
    seeds = list(range(args.first_seed, args.first_seed + args.seeds))
    loads = [float(x) for x in args.loads.split(",")]
    quiet = lambda text: None  # noqa: E731
    with tempfile.TemporaryDirectory(prefix="granstat-sweep-") as tmp:
        path = os.path.join(tmp, "scene.toml")
        with open(path, "w") as handle:
            handle.write(scene_text(os.path.join(tmp, "out"), seeds, args.particles, loads, args.fit, args.source,
                                    args.work))
        scene = read_scene(path)
        warm = read_scene(path)
        warm.members = warm.members[:1]
        run(warm, scheduler="serial", force=True, out=quiet)  # compile the kernels once (numba cache)
        per_member = []
        for member in scene.members:  # the members' own serial times: the balance of the sweep
            one = read_scene(path)
            one.members = [member]
            t0 = time.perf_counter()
            run(one, scheduler="serial", force=True, out=quiet)
            per_member.append(round(time.perf_counter() - t0, 2))

        serial, cold, warm_times = [], [], []
        shares = {"serial": [], "dask": []}  # CPU time / wall time of the heavy steps: a core's share

        def share(summary, key):
            heavy = [r for r in summary.steps if r["kind"] in HEAVY_KINDS]  # incl. the DEM's per-load steps
            shares[key].append(sum(r["cpu_seconds"] for r in heavy) / max(1e-9, sum(r["seconds"] for r in heavy)))

        cluster = distributed.LocalCluster(n_workers=args.workers, threads_per_worker=1, processes=True,
                                           dashboard_address=None)
        try:
            run(scene, scheduler=cluster.scheduler_address, force=True, out=quiet)  # workers load the kernels
            for _ in range(args.repeats):
                t0 = time.perf_counter()
                share(run(scene, scheduler="serial", force=True, out=quiet), "serial")
                serial.append(time.perf_counter() - t0)
                t0 = time.perf_counter()
                share(run(scene, scheduler=cluster.scheduler_address, force=True, out=quiet), "dask")
                warm_times.append(time.perf_counter() - t0)
            cluster.close()
            cluster = None
            for _ in range(args.repeats):
                t0 = time.perf_counter()
                run(scene, scheduler="local", workers=args.workers, force=True, out=quiet)
                cold.append(time.perf_counter() - t0)
        finally:
            if cluster is not None:
                cluster.close()

    result = {
        "source": args.source,
        "members": args.seeds,
        "seeds": seeds,
        "per_member_serial_s": per_member,
        "load_average": os.getloadavg(),
        "particles": args.particles,
        "loads": loads,
        "fit": args.fit,
        "workers": args.workers,
        "cpu_count": os.cpu_count(),
        "serial_s": serial,
        "dask_running_cluster_s": warm_times,
        "dask_fresh_local_cluster_s": cold,
        "core_share_per_step_serial": shares["serial"],
        "core_share_per_step_dask": shares["dask"],
        "speedup_running_cluster": statistics.median(serial) / statistics.median(warm_times),
        "speedup_fresh_local_cluster": statistics.median(serial) / statistics.median(cold),
    }
    what = f"{args.particles} particles" if args.source == "dem" else f"work {args.work}"
    print(f"sweep: {args.seeds} {args.source} members (seeds {seeds}) x {len(loads)} loads, {what}, fit={args.fit}")
    print(f"members alone, serial: {per_member} s; load average {os.getloadavg()}")
    print(f"serial (baseline)              median {statistics.median(serial):7.2f} s  {serial}")
    print(f"{args.workers}-worker cluster, running     median {statistics.median(warm_times):7.2f} s  "
          f"speed-up {result['speedup_running_cluster']:.2f}x")
    print(f"{args.workers}-worker LocalCluster, fresh  median {statistics.median(cold):7.2f} s  "
          f"speed-up {result['speedup_fresh_local_cluster']:.2f}x (start-up included)")
    print(f"core share of each source step (CPU time / wall time): serial {statistics.median(shares['serial']):.2f}, "
          f"on the {args.workers} workers {statistics.median(shares['dask']):.2f} each")
    if args.json:
        print(json.dumps(result))
    return 0


if __name__ == "__main__":
    sys.exit(main())
