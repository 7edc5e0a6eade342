"""
Simulating a pack and fitting P(f)
==================================

Simulate a small two-dimensional pack of steel spheres with granstat's own
DEM (the ``dem`` source), load it twice through the piston, estimate the
distribution P(f) of the normalized normal forces f = F/<F> of each load and
fit the paper's six models to every snapshot by unbinned maximum likelihood.
The goodness-of-fit table ranks the models by AIC and BIC.

The pack here has 200 spheres in a box 12 diameters wide, so that the example
runs in seconds; the paper's packs have 1032 spheres (the ``dem`` default)
and a 30-diameter box. With ~400 contacts per snapshot the fitted orders are
uncertain: the full study (ensembles of seeds) is the paper-reproduction scene,
see :doc:`/scenes`.
"""

import pandas as pd

import granstat as gs
from granstat.plot.style import series_style

# %%
# Simulate
# --------
# One snapshot per load: the pack settles under gravity (0 N on the piston),
# then the piston pushes with 490 N. Every option is a keyword of the
# ``dem`` source (``granstat sources -v`` lists them).
source = gs.open_source("dem", material="steel", loads=[0, 490], particles=200, width_diameters=12, seed=1)
ds = source.read()
print(source)
print(pd.DataFrame(ds.granstat.describe()["per_snapshot"]).to_string(index=False))

# %%
# Contacts of all snapshots are stacked along ``contact`` (the CF ragged
# layout: ``contact_count`` per snapshot); walls have negative ids
# (-1 bottom, -2 piston, -3 left, -4 right).
print(ds[["normal_force", "particle_i", "particle_j", "contact_count", "applied_load"]])

# %%
# P(f) per load
# -------------
# Forces are normalized by the mean of their own snapshot; P(f) is estimated
# on logarithmic bins with Poisson error bars.
# ``granstat.plot.plot_distribution`` draws each load into the same panel, in
# the colours and markers of ``granstat.plot.style.series_style``; its error
# bars are 68 % Poisson intervals, which never run to zero on a log axis.
fig = None
for k in range(ds.granstat.n_snapshots):
    f = ds.granstat.normalized_forces(k)
    load = float(ds["applied_load"][k])
    fig = gs.plot.plot_distribution(f, bins=15, ax=None if fig is None else fig.axes[0],
                                    label=f"{load:g} N ({f.size} contacts)", **series_style(k),
                                    title=f"steel, 200 spheres: loads {', '.join(f'{v:g}' for v in ds['applied_load'].values)} N")
fig.axes[0].legend(loc="lower left", fontsize="small")

# %%
# Fit the paper's models
# ----------------------
# ``models="paper"`` is the six models the paper compares (Gaussian,
# time-fractional, neutral-fractional, q, Mueth and generalized Mueth);
# ``method="mle"`` maximizes sum ln P(f_i) over the raw forces (no bins).
# A parameter printed without an error ended on a bound of its range (the
# fit still succeeds and its message says which): with a few hundred forces
# some shapes are not constrained.
report = gs.fit(ds, models="paper", method="mle")
print(report.format(criterion="aic"))

# %%
# The same numbers as a :class:`pandas.DataFrame` (one row per snapshot and
# model; ``report.to_csv(path)`` and ``report.to_netcdf(path)`` write it).
# Lower AIC and BIC are better; rank 1 is the best model of its snapshot.
columns = ["snapshot", "model", "nvarys", "loglik", "aic", "bic", "ks_stat", "rank_aic", "rank_bic"]
print(report.table[columns].sort_values(["snapshot", "rank_aic"]).to_string(index=False, float_format="%.4g"))
for k in report.snapshots:
    best = report.best("aic", snapshot=k)
    print(f"snapshot {k} ({float(ds['applied_load'][k]):g} N): best by AIC is {best.model}, "
          + ", ".join(f"{p} = {v:.3g}" for p, v in best.params.items()))

# %%
# The figure of the fits
# ----------------------
# ``report.plot()`` draws, for each snapshot, P(f) on log-log and semilog axes
# with every fitted curve, and the residuals in units of the error bars. It
# returns a :class:`matplotlib.figure.Figure` (``fig.savefig("fits.png")``).
fig = report.plot()
