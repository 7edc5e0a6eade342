"""Settling with softer contacts, then stiffened: steps to the first static snapshot and P(f), against the default.

Issue 26 asks for the first static snapshot in <= 1/4 of today's steps,
with P(f) within the seed spread.  Round 19 found the steps to be the
simulated time of a gravity-driven flow divided by a time step that the
contacts' stiffness bounds.  This runs the one way it named and left untried:
the pack settles with contacts ``s`` times softer (every effective modulus
divided by ``s``), so that the time step is ``sqrt(s)`` times larger.  The
contacts are then made twice as stiff at a time, each stage relaxed to the
static criterion (``Simulation.settle`` again), until they are the
material's, and the 0 N load step follows.  The default runs first for each
seed.  Printed per run: the steps of each stage, their sum and its ratio to
the default, the CPU time, whether every stage was static, Z, the mean pair
force and the KS distance of P(f) to the default of the same seed.

    python benchmarks/dem_soft_settle.py 1032 1,2 16
"""
import os
import sys
import time
import warnings

import numpy as np

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, os.path.join(HERE, "..", "plugins"))
sys.path.insert(0, HERE)
from dem_fire import ks  # noqa: E402
from granstat_dem import balance, contacts
from granstat_dem.materials import get_material
from granstat_dem.pack import Pack
from granstat_dem.simulation import Simulation
from granstat_dem import _kernels as K  # noqa: E402  (the parameter slots)

def soften(sim, factor):
    """Every effective modulus of ``sim`` divided by ``factor``, its time step times sqrt(factor)."""
    for name in ("P_EPP", "P_GPP", "P_EPW", "P_GPW"):
        sim.params[getattr(K, name)] /= factor
    sim.timestep *= np.sqrt(factor)
    sim.params[K.P_DT] = sim.timestep

def run(n, seed, s):
    """Settle at s times softer contacts, stiffen by 2x per stage, load 0 N; steps, costs and pair forces."""
    pack = Pack.hexagonal(get_material("steel"), n, seed=seed)
    sim = Simulation(pack)
    t0 = time.process_time()
    stages = []
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        if s > 1:
            soften(sim, s)
        sim.start_budget("settle")
        ok = [sim.settle()["converged"]]
        stages.append(sim.step_count)
        f = s
        while f > 1:
            soften(sim, 0.5)  # twice as stiff
            f /= 2
            before = sim.step_count
            sim.start_budget("stiffen")
            ok.append(sim.settle()["converged"])
            stages.append(sim.step_count - before)
        before = sim.step_count
        sim.start_budget("load 0")
        ok.append(bool(sim.load_step(0.0)["converged"][0]))
        stages.append(sim.step_count - before)
    cpu = time.process_time() - t0
    k = contacts.overlapping_pairs(sim)[0]
    normal = sim.normal_pair[k]; normal = normal[normal > 0]
    bearing = int((~balance.rattlers(sim)).sum())
    return dict(n=n, seed=seed, s=s, stages=stages, steps=sim.step_count, cpu=cpu, static=all(ok),
                z=2.0 * normal.size / bearing, mean=float(normal.mean()), forces=normal)

def main():
    n = int(sys.argv[1]); seeds = [int(x) for x in sys.argv[2].split(",")]; factors = [float(x) for x in sys.argv[3].split(",")]
    rows = []
    for seed in seeds:
        base = run(n, seed, 1.0); rows.append(base)
        print(f"N {n} seed {seed} s 1: steps {base['steps']} {base['stages']} cpu {base['cpu']:.1f} static {base['static']} Z {base['z']:.3f} <F> {base['mean']:.4g}", flush=True)
        for s in factors:
            r = run(n, seed, s); rows.append(r)
            print(f"N {n} seed {seed} s {s:g}: steps {r['steps']} {r['stages']} ({r['steps']/base['steps']:.2f}x) cpu {r['cpu']:.1f} static {r['static']} Z {r['z']:.3f} <F> {r['mean']:.4g} KS to default {ks(r['forces'], base['forces']):.3f}", flush=True)


if __name__ == "__main__":
    main()
