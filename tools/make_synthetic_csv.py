"""Write granstat/data/synthetic_forces.csv: a SYNTHETIC table used by the README's first command.

The forces are drawn (seed 2003) from the q-model density with k = 3,
P(f) = 27/2 f^2 exp(-3 f), times a mean force of 12 N, in three runs of 400
contacts.  They are not measurements; the file says so in its header.
"""

import pathlib

import numpy as np

rng = np.random.default_rng(2003)
path = pathlib.Path(__file__).resolve().parents[1] / "granstat" / "data" / "synthetic_forces.csv"
lines = [
    "# SYNTHETIC contact forces (not measured): q-model k = 3 samples, mean 12 N, seed 2003",
    "# made by tools/make_synthetic_csv.py",
    "run,x,y,normal_force",
]
for run in ("run1", "run2", "run3"):
    x = rng.uniform(0.0, 0.3, 400)
    y = rng.uniform(0.0, 0.3, 400)
    force = rng.gamma(3.0, 1.0 / 3.0, 400) * 12.0
    lines += [f"{run},{a:.4f},{b:.4f},{f:.5f}" for a, b, f in zip(x, y, force)]
path.write_text("\n".join(lines) + "\n")
print(f"wrote {path}")
