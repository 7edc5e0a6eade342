"""The 2D DEM step against the code of another commit, same state, interleaved: CPU time and bit-identity.

    python benchmarks/dem_step_speed.py [--baseline 28d9529] [--particles 1032] [--steps 20000] [--repeats 3]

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


def worker(state_path, plugins, particles, steps):
    """Time ``steps`` steps from the stored state with the granstat_dem of ``plugins``; print JSON."""
    sys.path.insert(0, plugins)  # before this tree's plugins (put first at import: every worker would run this tree)
    import numpy as np

    import granstat_dem
    from granstat.scene._state import load_state
    from granstat_dem.materials import get_material
    from granstat_dem.pack import Pack
    from granstat_dem.simulation import Simulation

    sim = Simulation(Pack.hexagonal(get_material("steel"), particles, seed=1), ke_threshold=1e-3)
    sim.set_state(load_state(state_path))
    sim.advance(1)  # compiled (or loaded from the cache) outside the timing
    sim.set_state(load_state(state_path))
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
    parser.add_argument("--worker", nargs=2, metavar=("STATE", "PLUGINS"), help=argparse.SUPPRESS)
    args = parser.parse_args(argv)
    if args.worker:
        worker(args.worker[0], args.worker[1], args.particles, args.steps)
        return
    import warnings

    from dem_speed import settled_pack
    from granstat.scene._state import save_state

    with tempfile.TemporaryDirectory() as tmp:
        base = os.path.join(tmp, "baseline")
        os.makedirs(base)
        archive = subprocess.run(["git", "-C", ROOT, "archive", args.baseline, "plugins/granstat_dem"],
                                 check=True, capture_output=True).stdout
        subprocess.run(["tar", "-x", "-C", base], input=archive, check=True)
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            sim = settled_pack("steel", args.particles)
        state_path = os.path.join(tmp, "state.npz")
        save_state(state_path, sim.get_state())
        head = subprocess.run(["git", "-C", ROOT, "rev-parse", "--short", "HEAD"], capture_output=True,
                              text=True).stdout.strip()
        print(f"# {platform.machine()}, {os.cpu_count()} cores, load average {os.getloadavg()[0]:.1f}; "
              f"{args.particles} particles, {args.steps} steps, {sim.n_pairs} pairs in the list; "
              f"this tree ({head}, working tree) against {args.baseline}")
        print("| run | code | CPU s | particle-steps per CPU s | digest |")
        print("|---|---|---|---|---|")
        results = {"baseline": [], "this tree": []}
        for repeat in range(args.repeats):
            for label, path in (("baseline", os.path.join(base, "plugins")), ("this tree", os.path.join(ROOT, "plugins"))):
                env = dict(os.environ, PYTHONPATH=path + os.pathsep + os.environ.get("PYTHONPATH", ""))
                out = subprocess.run([sys.executable, os.path.abspath(__file__), "--particles", str(args.particles),
                                      "--steps", str(args.steps), "--worker", state_path, path], env=env,
                                     capture_output=True, text=True, check=True).stdout
                row = json.loads(out.strip().splitlines()[-1])
                results[label].append(row)
                print(f"| {repeat + 1} | {label} | {row['cpu_seconds']:.2f} | {row['particle_steps_per_second']:.3g} | "
                      f"{row['digest']} |", flush=True)
        best = {label: max(r["particle_steps_per_second"] for r in rows) for label, rows in results.items()}
        digests = {r["digest"] for rows in results.values() for r in rows}
        print(f"\nbest of {args.repeats}: this tree {best['this tree']:.3g}, baseline {best['baseline']:.3g} "
              f"particle-steps per CPU s; ratio {best['this tree'] / best['baseline']:.3f}; "
              f"{'bit-identical' if len(digests) == 1 else 'DIGESTS DIFFER: ' + ', '.join(sorted(digests))}; "
              f"load average at end {os.getloadavg()[0]:.1f}")


if __name__ == "__main__":
    main()
