"""The 2D DEM step against the code of another commit, same state, interleaved: CPU time and bit-identity.

    python benchmarks/dem_step_speed.py [--baseline 28d9529] [--particles 1032] [--steps 20000] [--repeats 3]
        [--sort-by-cell off|on|both] [--shuffle] [--state PATH]

Builds the paper's steel pack (:func:`dem_speed.settled_pack`: settled, 490 N,
KE threshold 1e-3) once with this tree, stores its state
(:func:`granstat.scene._state.save_state`), and then times ``--steps`` steps
from that same state alternately in a subprocess running this tree's
``granstat_dem`` and one running the ``--baseline`` commit's (``git archive``
into a temporary directory, first on ``PYTHONPATH``), ``--repeats`` times
each.  The time is the worker's CPU time (``time.process_time``: the machine
is shared), the kernels compiled before; the figure is particle-steps per CPU
second.  Each worker also prints a SHA-256 of the final positions, forces
and tangential springs: equal digests mean the change is bit-identical on
this CPU.

``--sort-by-cell both`` (the default) times this tree twice, without and with
``Simulation(sort_by_cell=True)`` (the particles renumbered in the order of
their cells for each kernel call: not bit-identical, the forces are summed in
another order), interleaved with the baseline.  ``--shuffle`` numbers the
stored pack at random first (both codes then run that state), as a pack whose
spheres have mixed, or a poured one, is numbered.  ``--state PATH`` keeps the
settled pack in ``PATH`` and reuses it when it is there (the 16000-sphere
pack takes minutes to settle).
"""

from __future__ import annotations

import argparse
import hashlib
import json
import os
import platform
import subprocess
import sys
import tempfile
import time

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(HERE)
sys.path.insert(0, os.path.join(ROOT, "plugins"))


def worker(state_path, plugins, particles, steps, sort_by_cell=False):
    """Time ``steps`` steps from the stored state with the granstat_dem of ``plugins``; print JSON."""
    sys.path.insert(0, plugins)  # before this tree's plugins (put first at import: every worker would run this tree)
    import numpy as np

    import granstat_dem
    from granstat.scene._state import load_state
    from granstat_dem.materials import get_material
    from granstat_dem.pack import Pack
    from granstat_dem.simulation import Simulation

    sim = Simulation(Pack.hexagonal(get_material("steel"), particles, seed=1), ke_threshold=1e-3)
    state = load_state(state_path)
    state["sort_by_cell"] = sort_by_cell  # a state of this tree holds the option; the baseline's code ignores it
    sim.set_state(state)
    sim.advance(100)  # compiled (or loaded from the cache) outside the timing
    sim.set_state(state)
    cpu0 = time.process_time()
    sim.advance(steps)
    cpu = time.process_time() - cpu0
    digest = hashlib.sha256()
    for array in (sim.pos, sim.force, sim.torque, sim.tangential_pair[: sim.n_pairs], sim.normal_pair[: sim.n_pairs]):
        digest.update(np.ascontiguousarray(array).tobytes())
    if not os.path.abspath(granstat_dem.__file__).startswith(os.path.abspath(plugins) + os.sep):
        raise RuntimeError(f"imported {granstat_dem.__file__}, not the granstat_dem of {plugins}")
    print(json.dumps({"module": granstat_dem.__file__, "cpu_seconds": cpu,
                      "particle_steps_per_second": particles * steps / cpu, "digest": digest.hexdigest()[:16]}))


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--baseline", default="28d9529")
    parser.add_argument("--particles", type=int, default=1032)
    parser.add_argument("--steps", type=int, default=20000)
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument("--sort-by-cell", choices=("off", "on", "both"), default="both",
                        help="this tree without, with, or without and with sort_by_cell")
    parser.add_argument("--shuffle", action="store_true", help="number the stored pack at random first")
    parser.add_argument("--state", help="keep the settled pack in this .npz file (reused when it exists)")
    parser.add_argument("--worker", nargs=2, metavar=("STATE", "PLUGINS"), help=argparse.SUPPRESS)
    parser.add_argument("--worker-sort", action="store_true", help=argparse.SUPPRESS)
    args = parser.parse_args(argv)
    if args.worker:
        worker(args.worker[0], args.worker[1], args.particles, args.steps, args.worker_sort)
        return
    import warnings

    import numpy as np
    from dem_speed import settled_pack
    from granstat.scene._state import load_state, save_state
    from granstat_dem.materials import get_material
    from granstat_dem.pack import Pack
    from granstat_dem.simulation import Simulation

    with tempfile.TemporaryDirectory() as tmp:
        base = os.path.join(tmp, "baseline")
        os.makedirs(base)
        archive = subprocess.run(["git", "-C", ROOT, "archive", args.baseline, "plugins/granstat_dem"],
                                 check=True, capture_output=True).stdout
        subprocess.run(["tar", "-x", "-C", base], input=archive, check=True)
        if args.state and os.path.exists(args.state):
            sim = Simulation(Pack.hexagonal(get_material("steel"), args.particles, seed=1), ke_threshold=1e-3)
            sim.set_state(load_state(args.state))
        else:
            with warnings.catch_warnings():
                warnings.simplefilter("ignore")
                sim = settled_pack("steel", args.particles)
            if args.state:
                save_state(args.state, sim.get_state())
        if args.shuffle:
            order = np.random.default_rng(0).permutation(args.particles)
            back = np.empty_like(order)
            back[order] = np.arange(order.size)
            sim._renumber(order, back)
        state_path = os.path.join(tmp, "state.npz")
        save_state(state_path, sim.get_state())
        head = subprocess.run(["git", "-C", ROOT, "rev-parse", "--short", "HEAD"], capture_output=True,
                              text=True).stdout.strip()
        print(f"# {platform.machine()}, {os.cpu_count()} cores, load average {os.getloadavg()[0]:.1f}; "
              f"{args.particles} particles, {args.steps} steps, {sim.n_pairs} pairs in the list; "
              f"this tree ({head}, working tree) against {args.baseline}"
              f"{'; the pack numbered at random' if args.shuffle else ''}")
        print("| run | code | CPU s | particle-steps per CPU s | digest |")
        print("|---|---|---|---|---|")
        tree = os.path.join(ROOT, "plugins")
        variants = [("baseline", os.path.join(base, "plugins"), False)]
        if args.sort_by_cell in ("off", "both"):
            variants.append(("this tree", tree, False))
        if args.sort_by_cell in ("on", "both"):
            variants.append(("this tree, sort_by_cell", tree, True))
        results = {label: [] for label, _, _ in variants}
        for repeat in range(args.repeats):
            for label, path, sort in variants:
                env = dict(os.environ, PYTHONPATH=path + os.pathsep + os.environ.get("PYTHONPATH", ""))
                out = subprocess.run([sys.executable, os.path.abspath(__file__), "--particles", str(args.particles),
                                      "--steps", str(args.steps), "--worker", state_path, path]
                                     + (["--worker-sort"] if sort else []), env=env,
                                     capture_output=True, text=True, check=True).stdout
                row = json.loads(out.strip().splitlines()[-1])
                results[label].append(row)
                print(f"| {repeat + 1} | {label} | {row['cpu_seconds']:.2f} | {row['particle_steps_per_second']:.3g} | "
                      f"{row['digest']} |", flush=True)
        best = {label: max(r["particle_steps_per_second"] for r in rows) for label, rows in results.items()}
        print(f"\nbest of {args.repeats}, particle-steps per CPU s: "
              + ", ".join(f"{label} {value:.3g}" for label, value in best.items()))
        for label, rows in results.items():
            if label == "baseline":
                continue
            digests = {r["digest"] for r in rows} | {r["digest"] for r in results["baseline"]}
            print(f"{label} / baseline: {best[label] / best['baseline']:.3f} "
                  f"({'bit-identical' if len(digests) == 1 else 'digests differ'})")
        print(f"load average at end {os.getloadavg()[0]:.1f}")


if __name__ == "__main__":
    main()
