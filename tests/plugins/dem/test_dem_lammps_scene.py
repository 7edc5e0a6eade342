"""granstat's DEM against stored LAMMPS results on the same scene (issue 13), at a size CI affords.

``tests/data/lammps_scene/ci60``: four lattices of 60 spheres (box 8.5 d wide,
spacing 1.01 d) as LAMMPS read them, and LAMMPS's grain-grain normal forces
after each load (``in.scene``: Hertz-Mindlin + Tsuji, E = 1e9 Pa, walls of
the grains' material, a piston of 8 rigid spheres, loads ramped over 0.05 s,
plain dynamics).  granstat runs the same files with the same options.  With
4 seeds of 60 spheres, LAMMPS's own seed-to-seed spread of the mean force
(8-16 %) and of the contact number (3-8 %) is larger than the full-size
targets (5 %, 3 %: met at 300 spheres, docs/benchmarks/dem.md), so this test
asserts agreement within that spread: the pooled KS distance of f = F/<F>
no larger than LAMMPS's largest seed-to-seed KS distance, and the mean force
and number of contacts within three standard errors of LAMMPS's seed means.
At 2000 N, packs this small do not become static in either code within the
limits (LAMMPS's KE stays above 1e-9 J for 3 seeds of 6), so CI stops at 490 N.
"""

import json
import os

import numpy as np
import pytest
from scipy.stats import ks_2samp

import granstat as gs
from helpers import TESTS, needs_jit

HERE = os.path.join(TESTS, "data", "lammps_scene", "ci60")
SEEDS = (1, 2, 3, 4)
LOADS = (0.0, 490.0)


@pytest.fixture(scope="module")
def granstat_forces():
    meta = json.load(open(os.path.join(HERE, "lammps.json")))
    forces = {}
    for seed in SEEDS:
        ds = gs.open_source("dem", initial=os.path.join(HERE, f"data.lattice.{seed}"), youngs_modulus=1e9,
                            wall_youngs_modulus=1e9, wall_poisson_ratio=0.29, friction=0.29, restitution=0.5,
                            relaxation="dynamics", piston="spheres", load_ramp=0.05, loads=list(LOADS),
                            timestep=meta["dt"], piston_mass=8 * 7900 * np.pi / 6 * 0.01**3).read()
        for k, load in enumerate(LOADS):
            assert ds["converged"].values[k] == 1
            assert ds["vertical_force_residual"].values[k] < 1e-4
            sel = ds["snapshot_index"].values == k
            pi, pj = ds["particle_i"].values[sel], ds["particle_j"].values[sel]
            fn = ds["normal_force"].values[sel]
            forces[(seed, load)] = fn[(pi > 0) & (pj > 0) & (fn > 0)]
    return forces


@needs_jit
@pytest.mark.parametrize("load", LOADS)
def test_same_scene_agrees_with_lammps(granstat_forces, load):
    stored = np.load(os.path.join(HERE, "lammps.npz"))
    lam = [stored[f"s{s}_L{load:g}"].astype(float) for s in SEEDS]
    ours = [granstat_forces[(s, load)] for s in SEEDS]
    spread = max(ks_2samp(a / a.mean(), b / b.mean()).statistic for k, a in enumerate(lam) for b in lam[k + 1:])
    pooled = ks_2samp(np.concatenate([x / x.mean() for x in lam]), np.concatenate([x / x.mean() for x in ours]))
    assert pooled.statistic <= spread
    for measure in (np.mean, np.size):
        theirs = np.array([measure(x) for x in lam])
        mine = np.array([measure(x) for x in ours])
        se = np.hypot(theirs.std(ddof=1), mine.std(ddof=1)) / np.sqrt(len(SEEDS))
        assert abs(mine.mean() - theirs.mean()) <= 3 * se, measure.__name__
