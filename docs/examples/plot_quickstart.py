"""
Quick start: from a table of forces to P(f)
===========================================

Read a (synthetic) table of contact forces with the ``csv`` source, normalize
the forces of each run by that run's mean, and plot the estimated
distribution P(f) on logarithmic bins with Poisson error bars.
"""

import matplotlib.pyplot as plt

import granstat as gs

# The example table ships with granstat (:mod:`granstat.data`; it says it is synthetic).
table = gs.data.synthetic_forces()

ds = gs.load(table, run_column="run")
print(ds.granstat.describe()["per_snapshot"])

# %%
# P(f) of the first run, with Poisson counting errors
f = ds.granstat.normalized_forces(0)
pdf = gs.force_distribution(f, bins=20, spacing="log")

fig, ax = plt.subplots(figsize=(5, 4))
ax.errorbar(pdf["center_geometric"], pdf["density"], yerr=pdf["density_error"], fmt="o", ms=4)
ax.set(xscale="log", yscale="log", xlabel="f = F / <F>", ylabel="P(f)", title=ds.attrs["runs"].split(",")[0])
fig.tight_layout()
