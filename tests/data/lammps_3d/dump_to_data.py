#!/usr/bin/env python3
"""A LAMMPS ``dump custom`` of the 3D scene's atoms -> an ``atom_style sphere`` data file (grains only).

    python3 dump_to_data.py dump.seed1.load0.atom.txt settled.seed1.pack3d

Keeps the atoms of type 1 (the grains), writes ``id type diameter density x y z``
(density from the dump's mass and radius) and their Velocities (``vx vy vz
omegax omegay omegaz``), in the box of the dump: the settled pack of a seed, the
state ``benchmarks/dem3d_speed.py`` times both codes on.
"""
import math
import os
import sys

import numpy as np

src, dst = sys.argv[1], sys.argv[2]
with open(src) as f:
    lines = f.read().splitlines()
head = lines.index(next(x for x in lines if x.startswith("ITEM: ATOMS")))
bounds = [tuple(float(v) for v in lines[k].split()[:2]) for k in range(head - 3, head)]
cols = lines[head].split()[2:]
table = np.array([[float(v) for v in x.split()] for x in lines[head + 1:] if x.strip()])
c = {name: k for k, name in enumerate(cols)}
table = table[table[:, c["type"]] == 1]
table = table[np.argsort(table[:, c["id"]])]
r = table[:, c["radius"]]
rho = table[:, c["mass"]] / (4.0 / 3.0 * math.pi * r**3)
with open(dst, "w") as f:
    f.write(f"granstat 3d column: grains of {os.path.basename(src)}\n\n{len(table)} atoms\n2 atom types\n\n")
    for (lo, hi), axis in zip(bounds, "xyz"):
        f.write(f"{lo:.10g} {hi:.10g} {axis}lo {axis}hi\n")
    f.write("\nAtoms # sphere\n\n")
    for row, d, density in zip(table, 2 * r, rho):
        f.write(f"{int(row[c['id']])} 1 {d:.10g} {density:.10g} {row[c['x']]:.12g} {row[c['y']]:.12g} "
                f"{row[c['z']]:.12g}\n")
    f.write("\nVelocities\n\n")
    for row in table:
        f.write(f"{int(row[c['id']])} " + " ".join(f"{row[c[k]]:.10g}" for k in
                                                  ("vx", "vy", "vz", "omegax", "omegay", "omegaz")) + "\n")
