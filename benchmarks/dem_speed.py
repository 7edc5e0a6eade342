"""Speed of the built-in DEM: particle-steps per second on a settled, loaded pack.

    python benchmarks/dem_speed.py --material steel --particles 1032 --steps 20000 --threads 1 --json

builds the paper's pack (hexagonal lattice, 30 d wide, seed 1), settles it
under gravity, puts the force-controlled piston on it with a 490 N load and
relaxes briefly (``--prepare-ke-threshold``, default 1e-3: the timing does not
need a perfectly static pack), then times ``--steps`` steps of the full contact
law (Hertz + Tsuji damping, Mindlin tangential history with friction 0.29,
four walls incl. the piston, gravity, rotation) and prints
``particle_steps_per_second = particles * steps / seconds``.  The kernels are
compiled (and cached) before timing.

``--threads`` sets numba's thread count; the kernels are serial, so the figure
is a one-core figure whatever the value (reported as ``"parallel": false``).
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import sys
import time
import warnings

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, os.path.join(os.path.dirname(HERE), "plugins"))

from timing import best_of  # noqa: E402


def settled_pack(material="steel", particles=1032, seed=1, load=490.0, ke_threshold=1e-3, **options):
    """A Simulation of the paper's pack, settled and loaded with ``load`` N."""
    from granstat_dem.materials import get_material
    from granstat_dem.pack import Pack
    from granstat_dem.simulation import Simulation

    mat = get_material(material)
    pack = Pack.hexagonal(mat, particles, seed=seed)
    sim = Simulation(pack, ke_threshold=ke_threshold, **options)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        sim.settle()
        sim.load_step(load)
    return sim


def time_steps(sim, steps, repeats=1):
    """Best wall-clock seconds of ``steps`` steps over ``repeats`` runs (state advances)."""
    return best_of(lambda: sim.advance(steps), repeats)


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--material", default="steel")
    parser.add_argument("--particles", type=int, default=1032)
    parser.add_argument("--steps", type=int, default=20000)
    parser.add_argument("--threads", type=int, default=1)
    parser.add_argument("--repeats", type=int, default=1)
    parser.add_argument("--seed", type=int, default=1)
    parser.add_argument("--friction", type=float, default=None)
    parser.add_argument("--prepare-ke-threshold", type=float, default=1e-3)
    parser.add_argument("--json", action="store_true", help="print one JSON object")
    args = parser.parse_args(argv)

    import numba

    numba.set_num_threads(min(args.threads, numba.config.NUMBA_NUM_THREADS))
    t0 = time.perf_counter()
    sim = settled_pack(args.material, args.particles, args.seed, ke_threshold=args.prepare_ke_threshold,
                       friction=args.friction)
    prepare = time.perf_counter() - t0
    sim.advance(10)  # compiled already; touch once more
    seconds = time_steps(sim, args.steps, args.repeats)
    result = {
        "material": args.material,
        "particles": args.particles,
        "steps": args.steps,
        "threads": args.threads,
        "parallel": False,
        "friction": sim.friction,
        "timestep": sim.timestep,
        "pairs_in_list": sim.n_pairs,
        "contacts": int(sim.snapshot()["normal_force"].size),
        "seconds": seconds,
        "particle_steps_per_second": args.particles * args.steps / seconds,
        "prepare_seconds": prepare,
        "machine": f"{platform.machine()} {os.cpu_count()} cores",
    }
    if args.json:
        print(json.dumps(result))
    else:
        for key, value in result.items():
            print(f"{key:>28}: {value}")
    return result


if __name__ == "__main__":
    main()
