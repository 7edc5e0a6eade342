"""
Quick start: from a table of forces to P(f)
===========================================

Read a (synthetic) table of contact forces with the ``csv`` source, normalize
the forces of each run by that run's mean, and plot the estimated
distribution P(f) on logarithmic bins with Poisson error bars.
"""

import granstat as gs

# The example table ships with granstat (:mod:`granstat.data`; it says it is synthetic).
table = gs.data.synthetic_forces()

ds = gs.load(table, run_column="run")
print(ds.granstat.describe()["per_snapshot"])

# %%
# P(f) of the first run, with Poisson counting errors
f = ds.granstat.normalized_forces(0)
pdf = gs.force_distribution(f, bins=20, spacing="log")

run = ds.attrs["runs"].split(",")[0]
fig = gs.plot.plot_distribution(pdf, label=f"run {run}", title=f"run {run}: {f.size} contacts")

# %%
# ``fig`` is a :class:`matplotlib.figure.Figure` built without pyplot: in a
# Jupyter notebook it shows itself, no ``%matplotlib inline`` needed, and
# ``gs.plot.save_figure(fig, "pf.pdf")`` writes it.
