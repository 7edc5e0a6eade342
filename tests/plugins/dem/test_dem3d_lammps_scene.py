"""granstat's 3D DEM against stored LAMMPS results on the same scene (issue 24), at a size CI affords.

``tests/data/lammps_3d/ci``: the shared 3D scene (``../shared/lammps_3d``) made small (``gen_column.py``,
``in.column_3d.lmp``, ``run_ci.sh``): four seeds of 150 spheres of 9-11 mm in a 0.05 m column, settled, then
pushed by a rigid piston of 5 x 5 spheres with 25 and 100 N (the full scene's pressures); LAMMPS's
grain-grain normal forces and wall loads after each stage are in ``lammps.npz`` / ``lammps.json``
(``../reduce.py``).  granstat runs the same data files with the same physics (E = 1e9 Pa, nu = 0.3, e = 0.5,
mu = 0.3, walls of the grains' material, plain dynamics, time step 5e-6 s, the loads ramped over 0.05 s) and
must agree within LAMMPS's own seed-to-seed spread: the pooled KS distance of f = F/<F> no larger than
LAMMPS's largest seed-to-seed KS distance, the mean force and the number of contacts within three standard
errors of LAMMPS's seed means, and the bottom wall's load too.
"""

import json
import os

import numpy as np
import pytest
from scipy.stats import ks_2samp

import granstat as gs

from helpers import TESTS, needs_jit

HERE = os.path.join(TESTS, "data", "lammps_3d", "ci")
SEEDS = (1, 2, 3, 4)
LOADS = (25.0, 100.0)
PISTON_MASS = 25 * 2500 * np.pi / 6 * 0.01**3


@pytest.fixture(scope="module")
def granstat_runs():
    runs = {}
    for seed in SEEDS:
        ds = gs.open_source("dem", dimension=3, initial=os.path.join(HERE, f"data.seed{seed}.column"),
                            youngs_modulus=1e9, poisson_ratio=0.3, restitution=0.5, friction=0.3,
                            wall_youngs_modulus=1e9, wall_poisson_ratio=0.3, wall_friction=0.3, piston="spheres",
                            piston_mass=PISTON_MASS, load_ramp=0.05, loads=list(LOADS), settled_snapshot=True,
                            timestep=5e-6, relaxation="dynamics").read()
        for k, load in enumerate((0.0,) + LOADS):
            assert ds["converged"].values[k] == 1
            assert ds["vertical_force_residual"].values[k] < 1e-4
            sel = ds["snapshot_index"].values == k
            pi, pj = ds["particle_i"].values[sel], ds["particle_j"].values[sel]
            fn = ds["normal_force"].values[sel]
            runs[(seed, load)] = (fn[(pi > 0) & (pj > 0) & (fn > 0)], fn[pj == -1].sum())
    return runs


@needs_jit
@pytest.mark.parametrize("load", (0.0,) + LOADS)
def test_the_3d_column_agrees_with_lammps(granstat_runs, load):
    stored = np.load(os.path.join(HERE, "lammps.npz"))
    table = json.load(open(os.path.join(HERE, "lammps.json")))["snapshots"]
    lam = [stored[f"s{s}_L{load:g}"] for s in SEEDS]
    ours = [granstat_runs[(s, load)][0] for s in SEEDS]
    spread = max(ks_2samp(a / a.mean(), b / b.mean()).statistic for k, a in enumerate(lam) for b in lam[k + 1:])
    pooled = ks_2samp(np.concatenate([x / x.mean() for x in lam]), np.concatenate([x / x.mean() for x in ours]))
    assert pooled.statistic <= spread
    measures = {"mean": (np.array([x.mean() for x in lam]), np.array([x.mean() for x in ours])),
                "contacts": (np.array([x.size for x in lam]), np.array([x.size for x in ours])),
                "bottom": (np.array([table[f"s{s}_L{load:g}"]["bottom_load"] for s in SEEDS]),
                           np.array([granstat_runs[(s, load)][1] for s in SEEDS]))}
    for name, (theirs, mine) in measures.items():
        se = np.hypot(theirs.std(ddof=1), mine.std(ddof=1)) / np.sqrt(len(SEEDS))
        assert abs(mine.mean() - theirs.mean()) <= 3 * se, name
