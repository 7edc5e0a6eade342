"""A 10,000-sphere 3D column settled and loaded to two loads: CPU time on one core, and memory against memory_estimate.

    python benchmarks/dem3d_column10k.py --json                 # the issue's target: under 10 minutes on one core
    python benchmarks/dem3d_column10k.py --max-time 0.3 --baseline db4815f --json   # cost per step, old and new

The column: ``--particles`` spheres (default 10,000) of 9-11 mm, glass-like
(density 2500 kg/m³, E = 1e9 Pa, nu = 0.22, friction 0.3, restitution 0.5: the
grains of ``docs/examples/scenes/mueth3d.toml``, without its rolling friction 0.1
unless ``--rolling-friction 0.1``: the constant-torque rolling resistance vanishes
at rest, holds no torque in a static pack, and kept every poured settle tried
from static, docs/benchmarks/dem3d.md; LAMMPS's scene has none either), in a
square column ``--width`` mean diameters wide (default 25: 0.25 m, about 16
layers), walls of the same material, a plate piston; ``--initial`` poured
(default) or a lattice; settled, then loaded to the two ``--loads`` (default 625
and 2500 N: 10 and 40 kPa, the pressures of the shared LAMMPS scene), each stage
held until granstat's static criterion holds (``relaxation = "quasistatic"``) or
``--max-time`` s of simulated time have passed.

The figure is the process's CPU time (``time.process_time``) from the pack's
construction to the last snapshot: on a machine shared with other jobs the
wall clock overstates it; both are printed, with the load average.  The
kernels are compiled (or loaded from numba's cache) on a 20-sphere column first,
outside the timing.  With ``--budget`` (CPU seconds) the run stops once a
stage ends after that budget and reports the fraction done and a projection
from the measured time per particle-step and the steps the finished stages needed.

Memory: the peak resident set (``ru_maxrss``) minus the resident set before
the pack was made, and the bytes of the simulation's own arrays, against
``memory_estimate(particles, 2, dimension=3)``.  A run that is complete but whose
stages did not all reach the static criterion (``--max-time`` too short) does
not meet the target: its figures are the cost per particle-step.

``--baseline REV`` runs the same column with the ``plugins/granstat_dem`` of git
revision ``REV`` too (extracted with ``git archive``, as ``dem3d_speed.py``
does), each code in a fresh process, this tree's first: the JSON then holds
both results and the ratio of their CPU times per particle-step.
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import resource
import sys
import time
import warnings

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, os.path.join(os.path.dirname(HERE), "plugins"))

GLASS = dict(dimension=3, piston="plate", relaxation="quasistatic", material="steel", density=2500.0,
             poisson_ratio=0.22, youngs_modulus=1e9, friction=0.3, restitution=0.5, rolling_friction=0.0,
             wall_youngs_modulus=1e9, wall_poisson_ratio=0.22, wall_friction=0.3, size_spread=0.1)


def rss_bytes():
    """The current resident set (bytes), from /proc/self/statm."""
    with open("/proc/self/statm") as handle:
        return int(handle.read().split()[1]) * os.sysconf("SC_PAGE_SIZE")


def column(particles, width, initial, max_time, loads, seed, rolling_friction=GLASS["rolling_friction"]):
    import granstat as gs

    return gs.open_source("dem", particles=particles, width_diameters=width, initial=initial, seed=seed,
                          max_time_per_load=max_time, loads=loads, **{**GLASS, "rolling_friction": rolling_friction})


def compare_with_baseline(argv, args):
    """This tree's run and the baseline revision's, each in a fresh process; both results and their ratio."""
    import shutil
    import subprocess

    from dem3d_speed import baseline_plugins

    argv = list(sys.argv[1:] if argv is None else argv)
    k = argv.index("--baseline")
    plain = argv[:k] + argv[k + 2:]
    plain = plain + ["--json"] if "--json" not in plain else plain
    base_dir = baseline_plugins(args.baseline)
    runs = {}
    try:
        for label, extra in (("this tree", []), (args.baseline, ["--plugins", base_dir])):
            out = subprocess.run([sys.executable, os.path.abspath(__file__), *plain, *extra], capture_output=True,
                                 text=True, check=True).stdout
            runs[label] = json.loads(out.strip().splitlines()[-1])
    finally:
        shutil.rmtree(os.path.dirname(base_dir), ignore_errors=True)
    ours, base = runs["this tree"], runs[args.baseline]
    result = {"benchmark": "dem3d_column10k", "baseline": args.baseline, "this_tree": ours, "baseline_run": base,
              "speedup_per_particle_step": base["cpu_ns_per_particle_step"] / ours["cpu_ns_per_particle_step"]}
    if args.json:
        print(json.dumps(result))
    else:
        for label, r in runs.items():
            print(f"{label}: {r['cpu_ns_per_particle_step']:.0f} ns per particle-step, {r['cpu_seconds']:.1f} CPU s, "
                  f"stages {[(st['stage'], st['steps'], st['converged']) for st in r['stages']]}")
        print(f"this tree {result['speedup_per_particle_step']:.2f}x the baseline per particle-step")
    return 0


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--particles", type=int, default=10_000)
    parser.add_argument("--width", type=float, default=25.0, help="column width in mean diameters")
    parser.add_argument("--initial", default="poured", choices=["poured", "lattice"])
    parser.add_argument("--loads", type=float, nargs=2, default=[625.0, 2500.0])
    parser.add_argument("--max-time", type=float, default=5.0, help="simulated seconds per stage at most (default 5: the settle needs 4.5)")
    parser.add_argument("--budget", type=float, default=None, help="CPU seconds after which no new stage starts")
    parser.add_argument("--seed", type=int, default=1)
    parser.add_argument("--rolling-friction", type=float, default=GLASS["rolling_friction"],
                        help="mu_r of the grains (default 0: none, as LAMMPS's scene; the Mueth scene's is 0.1)")
    parser.add_argument("--json", action="store_true")
    parser.add_argument("--baseline", default=None, help="git revision whose granstat_dem is timed too")
    parser.add_argument("--plugins", default=None, help=argparse.SUPPRESS)  # import granstat_dem from there
    args = parser.parse_args(argv)
    if args.baseline:
        return compare_with_baseline(argv, args)
    if args.plugins:
        sys.path.insert(0, args.plugins)
    import numba

    numba.set_num_threads(1)
    import granstat_dem
    from granstat_dem.options import memory_estimate

    if args.plugins and not granstat_dem.__file__.startswith(args.plugins):
        raise RuntimeError(f"granstat_dem came from {granstat_dem.__file__}, not {args.plugins}")

    warnings.simplefilter("ignore")  # a stage that ends unconverged is reported in the result
    warm = column(20, 3, "lattice", 0.01, [1.0], 1).simulation()  # compile or load the kernels
    warm.settle()
    del warm

    rss0 = rss_bytes()
    load0 = os.getloadavg()[0]
    c0, w0 = time.process_time(), time.perf_counter()
    source = column(args.particles, args.width, args.initial, args.max_time, list(args.loads), args.seed,
                    args.rolling_friction)
    sim = source.simulation()
    n = sim.pack.n_particles
    stages = []

    def stage(label, run):
        s0, t0 = sim.step_count, time.process_time()
        info = run()
        stages.append({"stage": label, "steps": sim.step_count - s0, "cpu_seconds": time.process_time() - t0,
                       "simulated_seconds": (sim.step_count - s0) * sim.timestep,
                       "converged": bool(info.get("converged", False)),
                       "contacts": int((sim.normal_pair[: sim.nbr_start[-1]] > 0).sum())})

    stage("settle", sim.settle)
    for load in args.loads:
        if args.budget is not None and time.process_time() - c0 > args.budget:
            break
        stage(f"{load:g} N", lambda load=load: {"converged": int(sim.load_step(load)["converged"][0])})
    cpu, wall = time.process_time() - c0, time.perf_counter() - w0
    import numpy as np

    # the simulation's own arrays (RSS counts only the pages touched: np.zeros is lazy, the list's spare capacity
    # stays unmapped), and the snapshots it kept
    allocated = sum(v.nbytes for v in vars(sim).values() if isinstance(v, np.ndarray))
    peak = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss * 1024
    steps = sum(s["steps"] for s in stages)
    per_particle_step = sum(s["cpu_seconds"] for s in stages) / (steps * n)
    done = len(stages) == 1 + len(args.loads)
    # a projection for stages not run: as many steps as the longest finished stage, at the measured rate
    missing = (1 + len(args.loads)) - len(stages)
    projected = cpu + missing * max(s["steps"] for s in stages) * n * per_particle_step
    estimate = memory_estimate(n, len(args.loads), 3)
    result = {
        "benchmark": "dem3d_column10k", "particles": n, "width_diameters": args.width, "initial": args.initial,
        "rolling_friction": args.rolling_friction,
        "box_m": [float(v) for v in sim.pack.box], "timestep_s": sim.timestep, "loads_N": list(args.loads),
        "stages": stages, "complete": done, "cpu_seconds": cpu, "wall_seconds": wall,
        "projected_cpu_seconds": projected, "cpu_ns_per_particle_step": 1e9 * per_particle_step,
        "target_seconds": 600.0, "all_converged": all(s["converged"] for s in stages),
        "met": done and all(s["converged"] for s in stages) and cpu < 600.0,
        "allocated_bytes": allocated,
        "peak_rss_bytes": peak, "rss_before_bytes": rss0, "run_rss_bytes": peak - rss0,
        "memory_estimate_bytes": estimate, "granstat_dem": os.path.dirname(granstat_dem.__file__), "estimate_over_measured": estimate / max(peak - rss0, 1),
        "machine": {"processor": platform.processor() or platform.machine(), "cpus": os.cpu_count(),
                    "python": platform.python_version(), "numba": numba.__version__,
                    "load_average_start": load0, "load_average_end": os.getloadavg()[0]},
    }
    if args.json:
        print(json.dumps(result))
    else:
        for s in stages:
            print(f"{s['stage']}: {s['steps']} steps ({s['simulated_seconds']:.3g} s simulated), "
                  f"{s['cpu_seconds']:.1f} CPU s, converged {s['converged']}")
        print(f"{n} spheres: {cpu:.1f} CPU s ({wall:.1f} s wall, load {load0:.1f}) "
              f"{'' if done else f'for {len(stages)} of {1 + len(args.loads)} stages, projected {projected:.0f} s '}"
              f"(target 600 s); {1e9 * per_particle_step:.0f} ns per particle-step; "
              f"memory {(peak - rss0) / 2**20:.0f} MiB measured, {estimate / 2**20:.0f} MiB estimated")
    return 0


if __name__ == "__main__":
    sys.exit(main())
