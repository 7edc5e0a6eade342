"""Where the steps to the first static snapshot go, and what a larger time step buys: same run, interleaved.

    python benchmarks/dem_settle_steps.py [--particles 1032,4000] [--seeds 1,2,3] [--contact-safety 0.6]
                                          [--loads 0] [--sort-by-cell] [--json]

For each particle count and seed, the paper's steel pack (2D, the ``dem``
source's defaults: quasistatic, Cundall c = 0.3) is settled and given its 0 N
load step (the first static snapshot) once per variant, the variants
interleaved seed by seed:

- ``default``: today's time step, ``safety_factor`` 0.5 x the Rayleigh time,
  capped by the contact bound (``contact_safety`` 0.6 / omega_max of the
  deepest contact, :func:`granstat_dem.stability.contact_timestep`);
- ``contact C`` for each C of ``--contact-safety``: ``safety_factor`` 2, so that
  the contact bound alone sets the step (the Rayleigh time is a bound for waves
  in a sphere, not for Hertz contacts deformed by 1e-5 of a diameter), with
  ``contact_safety`` C (0.6 is the default's);
- ``sort_by_cell`` with ``--sort-by-cell``: the default with
  ``Simulation(sort_by_cell=True)`` (each kernel call on the particles
  renumbered in the order of their cells; the forces summed in another order).

Every run ends each stage on the same static criterion
(:mod:`granstat_dem.balance`).  The default's steps are split in phases from
the criterion's measures at each check (every ``check_interval`` = 500 steps;
``imbalance``: the largest net force on a load-bearing particle over the force
per particle): *flow*, up to the last check of the settling with an imbalance
of at least 0.1 (spheres still falling, rolling or sliding off); *creep*, the
rest of the settling (the load-bearing network static to within 10 %, waiting
for 1e-4 and for the pack's vertical balance, which counts the weight of a
rattler still sliding); *0 N*, the piston's placement and relaxation.

Printed per run: steps per stage and in all, the simulated time, the last time
step, the CPU time of the process (``time.process_time``), whether every
stage was static, the mean pair coordination ``Z = 2 N_pairs / N_bearing``, the
mean particle-pair normal force and the Kolmogorov-Smirnov distance of P(f)
(f = F/<F>, particle pairs, the last snapshot) to the default of the same seed;
then per variant the mean steps, their ratio to the default, and the KS
distances to the other seeds' defaults against the default's seed spread.

``--loads 0,490,2000`` runs the whole steel study instead (the phases then
count the first load only; the later loads' steps are in the stage steps).

Target (issue 26): steps to the first static snapshot at 4000 spheres <= 1/4
of today's (the default), same criterion, P(f) within the seed spread.
"""

from __future__ import annotations

import argparse
import itertools
import json
import os
import platform
import sys
import time
import warnings

import numpy as np

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, os.path.join(os.path.dirname(HERE), "plugins"))

from dem_fire import ks  # noqa: E402  (the two-sample KS distance of f = F/<F>, one copy)


def variants(contact_safety, sort_by_cell=False):
    """(name, Simulation options) of each variant, the default first."""
    return ([("default", {})] + [(f"contact {c:g}", {"safety_factor": 2.0, "contact_safety": c})
                                 for c in contact_safety]
            + ([("sort_by_cell", {"sort_by_cell": True})] if sort_by_cell else []))


def run(particles, seed, options, trace=False, loads=(0.0,)):
    """Settle and load ``loads`` (N); stage steps, costs, the last pack's pair forces and (``trace``) the phases."""
    from granstat_dem import balance, contacts
    from granstat_dem.materials import get_material
    from granstat_dem.pack import Pack
    from granstat_dem.simulation import Simulation

    pack = Pack.hexagonal(get_material("steel"), particles, seed=seed)
    sim = Simulation(pack, **options)
    checks = []  # (stage, step, imbalance) after each advance of relax()
    stage = ["settle"]
    if trace:
        advance = sim.advance

        def traced(n):
            result = advance(n)
            checks.append((stage[0], sim.step_count, balance.max_force_imbalance(sim)))
            return result

        sim.advance = traced
    cpu0 = time.process_time()
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        sim.start_budget("settle")
        static = [sim.settle()["converged"]]
        settle_steps = sim.step_count
        stage[0] = "load"
        stages = [settle_steps]
        for load in loads:
            sim.start_budget(f"load {load:g} N")
            static.append(bool(sim.load_step(float(load))["converged"][0]))
            stages.append(sim.step_count - sum(stages))
    cpu = time.process_time() - cpu0
    k = contacts.overlapping_pairs(sim)[0]
    normal = sim.normal_pair[k]
    normal = normal[normal > 0]
    bearing = int((~balance.rattlers(sim)).sum())
    row = {"particles": particles, "seed": seed, "options": options,
           "stage_steps": stages, "steps": sim.step_count,
           "simulated_time": sim.time, "timestep": sim.current_timestep, "cpu_seconds": cpu,
           "static": all(static), "z": 2.0 * normal.size / bearing, "mean_force": float(normal.mean()),
           "forces": normal}
    if trace:
        flowing = [step for name, step, imbalance in checks if name == "settle" and imbalance >= 0.1]
        flow = max(flowing) if flowing else 0
        row["phases"] = {"flow": flow, "creep": settle_steps - flow, f"{loads[0]:g} N": stages[1]}
    return row


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--particles", default="1032,4000")
    parser.add_argument("--seeds", default="1,2,3")
    parser.add_argument("--contact-safety", default="0.6",
                        help="contact_safety of the variants whose step only the contact bound sets")
    parser.add_argument("--loads", default="0", help="N, the load steps after the settling")
    parser.add_argument("--sort-by-cell", action="store_true", help="add the variant with sort_by_cell=True")
    parser.add_argument("--json", action="store_true")
    args = parser.parse_args(argv)
    sizes = [int(x) for x in args.particles.split(",")]
    seeds = [int(x) for x in args.seeds.split(",")]
    VARIANTS = variants([float(x) for x in args.contact_safety.split(",") if x.strip()],  # "": the default only
                        args.sort_by_cell)
    for _, options in VARIANTS:  # compile (or load the cache) outside the timing
        run(100, 1, options)
    print(f"# {platform.machine()} {platform.processor() or ''}, {os.cpu_count()} cores, "
          f"load average at start {os.getloadavg()[0]:.1f}")
    loads = [float(x) for x in args.loads.split(",")]
    print(f"# loads {args.loads} N")
    print(f"| N | seed | variant | steps (settle / {' / '.join(f'{x:g} N' for x in loads)}) | steps | simulated s | last dt (s) | CPU s | static | Z "
          "| <F_n> (N) | KS to default, same seed |")
    print("|---|---|---|---|---|---|---|---|---|---|---|---|")
    rows = []
    for n in sizes:
        by = {}
        for seed in seeds:
            for name, options in VARIANTS:
                row = run(n, seed, options, trace=name == "default", loads=loads)
                row["variant"] = name
                by[seed, name] = row
                base = by[seed, "default"]
                row["ks_same_seed"] = ks(row["forces"], base["forces"])
                print(f"| {n} | {seed} | {name} | {' / '.join(map(str, row['stage_steps']))} | {row['steps']} | "
                      f"{row['simulated_time']:.3f} | {row['timestep']:.3g} | {row['cpu_seconds']:.1f} | "
                      f"{'yes' if row['static'] else 'NO'} | {row['z']:.3f} | {row['mean_force']:.4g} | "
                      f"{row['ks_same_seed']:.3f} |", flush=True)
                rows.append(row)
        print()
        for seed in seeds:
            phases = by[seed, "default"]["phases"]
            total = sum(phases.values())
            print(f"N = {n}, seed {seed}, default: " + ", ".join(
                f"{name} {steps} ({steps / total:.0%})" for name, steps in phases.items()))
        spread = [ks(by[a, "default"]["forces"], by[b, "default"]["forces"]) for a, b in itertools.combinations(seeds, 2)]
        if spread:
            print(f"N = {n}: default seed spread KS min {min(spread):.3f} mean {np.mean(spread):.3f} "
                  f"max {max(spread):.3f}")
        base_steps = np.mean([by[s, "default"]["steps"] for s in seeds])
        for name, _ in VARIANTS:
            steps = np.mean([by[s, name]["steps"] for s in seeds])
            cross = [ks(by[a, name]["forces"], by[b, "default"]["forces"]) for a in seeds for b in seeds if a != b]
            z = [by[s, name]["z"] for s in seeds]
            force = [by[s, name]["mean_force"] for s in seeds]
            text = (f"N = {n}, {name}: mean steps {steps:.0f} ({steps / base_steps:.2f} of the default), "
                    f"Z {np.mean(z):.3f} +- {np.std(z):.3f}, <F_n> {np.mean(force):.4g} +- {np.std(force):.2g} N")
            if cross and name != "default":
                text += f"; KS to the other seeds' defaults min {min(cross):.3f} mean {np.mean(cross):.3f} max {max(cross):.3f}"
            print(text)
        print(flush=True)
    print(f"# load average at end {os.getloadavg()[0]:.1f}")
    if args.json:
        print(json.dumps([{k: v for k, v in r.items() if k != "forces"} for r in rows]))


if __name__ == "__main__":
    main()
