"""
Carbon-paper marks: from mark areas to a pooled P(f)
====================================================

Read three runs of (synthetic) carbon-paper marks with the ``csv`` source,
convert each mark's area to a force through a single-bead calibration
(monotone PCHIP interpolation, never extrapolated), normalize each run by its
own mean force and average the three P(f) with the run-to-run standard error
as the error band, as in the experiments of Vargas et al. (2003), Fig. 5.

The data (:func:`granstat.data.carbon_paper`) are synthetic: bottom-wall forces of
granstat's DEM turned into marks by a documented mark model
(``tools/make_carbon_paper_example.py``; see the csv source page).
"""

import matplotlib.pyplot as plt
import numpy as np
import pandas as pd

import granstat as gs
from granstat.plot.style import series_style
from granstat.stats import pooled_force_distribution

folder = gs.data.carbon_paper()

ds = gs.load(str(folder / "marks_run*.csv"), source="csv",
             calibration=folder / "calibration_area.csv", mark_units="mm2")
print(ds.attrs["runs"], "| material:", ds.attrs["material"], "| synthetic:", bool(ds.attrs["synthetic"]))
print("applied load per run (N):", ds["applied_load"].values)

# %%
# The calibration curve and the marks read through it
cal = pd.read_csv(folder / "calibration_area.csv", comment="#")
fig, ax = plt.subplots(figsize=(5, 4))
ax.plot(cal["area_mm2"], cal["force"], "k+", label="calibration points (3 a load)")
ax.plot(ds.attrs["calibration_measure"], ds.attrs["calibration_force"], "k-", lw=0.5, label="level means")
order = np.argsort(ds["mark_measure"].values)
ax.errorbar(ds["mark_measure"].values[order], ds["normal_force"].values[order],
            yerr=ds["normal_force_uncertainty"].values[order], fmt=".", ms=3, alpha=0.5,
            label="marks, +- one-mark uncertainty")
ax.set(xlabel="mark area (mm$^2$)", ylabel="force (N)")
ax.legend()
fig.tight_layout()

# %%
# P(f) of each run and their mean
# --------------------------------
# Each run drawn by ``granstat.plot.plot_distribution`` (68 % Poisson
# intervals, which never run to zero on a log axis; one colour and marker per
# run, ``granstat.plot.style.series_style``), and the mean of the three runs
# as a line, with the run-to-run standard error as a band wherever it stays
# above zero.
pooled = pooled_force_distribution(ds, bins=10, spacing="log")
fig = None
for k, run in enumerate(ds.attrs["runs"].split(",")):
    load = float(ds["applied_load"].values[k])
    fig = gs.plot.plot_distribution(ds.granstat.normalized_forces(k), bins=10, ax=None if fig is None else fig.axes[0],
                                    label=f"{run}, {load:g} N", **series_style(k),
                                    title="carbon-paper marks, three runs")
ax = fig.axes[0]
x, mean, sem = pooled["center_geometric"].values, pooled["density"].values, pooled["density_error"].values
shown = mean > 0
ax.plot(x[shown], mean[shown], "-", color="0.4", lw=1.2, label="mean of 3 runs")
band = shown & (mean - sem > 0)
ax.fill_between(x[band], (mean - sem)[band], (mean + sem)[band], color="0.4", alpha=0.2, lw=0,
                label="+- run-to-run SEM")
ax.legend(loc="lower left", fontsize="small")
