#!/usr/bin/env python3
"""A small version of the shared 3D scene's pack: usage python3 gen_column.py SEED -> data.seed<SEED>.column

As ``../shared/lammps_3d/gen_pack3d.py`` (spheres of 9, 10 or 11 mm, each with
probability 1/3, density 2500 kg/m^3, on a loose simple-cubic lattice of spacing
12.5 mm with a jitter of +-0.5 mm, all drawn with numpy.random.default_rng(SEED))
in a column 0.05 m x 0.05 m: 4 x 4 sites a layer, 10 layers, 150 of the 160
sites kept.
"""
import sys

import numpy as np

SEED = int(sys.argv[1])
A, L, NSIDE, NL, NKEEP, RHO = 0.0125, 0.05, 4, 10, 150, 2500.0
rng = np.random.default_rng(SEED)
sites = np.array([((i + 0.5) * A, (j + 0.5) * A, 0.0065 + k * A)
                  for k in range(NL) for j in range(NSIDE) for i in range(NSIDE)])
keep = np.sort(rng.choice(len(sites), size=NKEEP, replace=False))
pts = sites[keep] + rng.uniform(-0.0005, 0.0005, size=(NKEEP, 3))
d = rng.choice([0.009, 0.010, 0.011], size=NKEEP)
assert (pts[:, :2] - d[:, None] / 2 > 0).all() and (pts[:, :2] + d[:, None] / 2 < L).all()
with open(f"data.seed{SEED}.column", "w") as f:
    f.write(f"granstat 3d ci column: {len(sites)} sites, {NKEEP} spheres kept, seed {SEED}\n\n")
    f.write(f"{NKEEP} atoms\n2 atom types\n\n0.0 {L:.10g} xlo xhi\n0.0 {L:.10g} ylo yhi\n0.0 0.3 zlo zhi\n\n"
            f"Atoms # sphere\n\n")
    for n, ((x, y, z), di) in enumerate(zip(pts, d), start=1):
        f.write(f"{n} 1 {di:.10g} {RHO:.10g} {x:.10g} {y:.10g} {z:.10g}\n")
