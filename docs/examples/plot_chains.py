"""
Force chains, stress fields and the walls
=========================================

Where the load of a static pack goes in space.  This example finds the force
chains of Peters et al. (2005) in a small DEM pack and in the LIGGGHTS pack
that ships with granstat (:func:`granstat.data.liggghts_pack`), draws them over the force network, follows
the percolation of the strong contacts, coarse-grains the contact stress into a
map and a depth profile (checked against the weight and the load), fits
Janssen's law to the side walls and measures the spatial correlation of the
contact forces.  The figures are granstat's own (:mod:`granstat.plot`); the
panels it has no figure for are drawn on
:func:`~granstat.plot.figures.new_figure` in its style
(:func:`~granstat.plot.style.style_context`, one
:func:`~granstat.plot.style.series_style` per pack).
"""

import numpy as np

import granstat as gs
from granstat.plot.axes import load_text
from granstat.plot.figures import new_figure
from granstat.plot.style import series_style, style_context

data = gs.data.liggghts_pack()

# %%
# Two packs
# ---------
# A DEM pack of 120 steel spheres in the x-z plane under 0 and 200 N, and the
# LIGGGHTS pack of 320 spheres in x-y at three piston loads (written by
# ``compute pair/gran/local pos id force``: force and branch vectors).
dem = gs.open_source("dem", material="steel", loads=[0, 200], particles=120, width_diameters=10, seed=3).read()
liggghts = gs.load(data / "contacts.dump.gz", source="lammps", pair_gran_local="pos id force delta",
                   atoms=str(data / "atoms.dump.gz"))

# %%
# Force chains
# ------------
# A contact links two particles when it lies within 45 degrees of both
# particles' most compressive principal stress directions, and both carry more
# than the mean most compressive stress; chains have at least 3 particles.
# They follow the strong contacts (the wide segments) of the paper's Fig. 1.
for name, ds in (("DEM", dem), ("LIGGGHTS", liggghts)):
    ch = gs.network.force_chains(ds)
    print(f"{name}: chains {ch.n_chains.values}, mean length {np.round(ch.mean_chain_length.values, 1)} particles, "
          f"they carry {np.round(100 * ch.chain_force_fraction.values, 1)} % of sum F_n "
          f"with {np.round(100 * ch.chain_contact_fraction.values, 1)} % of the contacts")
fig = new_figure((10, 5.6))
with style_context():  # axes made in granstat's style take its colours
    axes = fig.subplots(1, 2)
gs.plot.plot_chains(dem, 1, ax=axes[0])
gs.plot.plot_chains(liggghts, 2, ax=axes[1])

# %%
# Percolation of the strong contacts
# ----------------------------------
# The simpler view: keep the contacts with f = F/<F> above a threshold and
# measure the largest cluster they connect.
packs = (("DEM", dem, 1), ("LIGGGHTS", liggghts, 2))  # each at its largest load
fig = new_figure((5, 3.5))
with style_context():
    ax = fig.subplots()
    for n, (name, ds, k) in enumerate(packs):
        p = gs.network.percolation(ds)
        ax.plot(p.threshold, p.largest_cluster_fraction.isel(snapshot=k), label=f"{name}, {load_text(ds, k)}",
                **series_style(n), markevery=6)
    ax.set_xlabel("threshold f = F / <F>")
    ax.set_ylabel("fraction of particles\nin the largest cluster")
    ax.set_title("percolation of the strong contacts")
    ax.legend()

# %%
# Coarse-grained stress: a map and a depth profile
# ------------------------------------------------
# A Gaussian kernel of width 1 diameter.  Integrated over the domain the field
# is the Love-Weber stress times the volume; across the cross-section, the
# vertical stress times the width is what the contacts at that height carry:
# the load on the top plus the weight above, less what the side walls hold by
# friction.
grid = gs.network.fields(dem, width=1.0)
fig = new_figure((10, 4.5))
with style_context():
    axes = fig.subplots(1, 2)
gs.plot.plot_stress_field(grid, 1, ax=axes[0])
profile = gs.network.depth_profile(dem, width=1.0)
profile["applied_load"] = dem["applied_load"]  # so that each curve is labelled by its load
gs.plot.plot_depth_profile(profile, ax=axes[1], variable="vertical_load")
with style_context():
    axes[0].set_title(f"DEM, {load_text(dem, 1)}: pressure, Gaussian kernel w = 1 d")
    axes[1].set_title("DEM: the vertical load across each height")
# The map stops at the pack's edge, where part of the kernels' weight lies outside; on a grid
# reaching 5 widths beyond, the integral is the Love-Weber sum to rounding:
d = 2 * float(dem.radius.mean())
lo = [float(dem[a].min()) - 6 * d for a in ("x", "z")]
hi = [float(dem[a].max()) + 6 * d for a in ("x", "z")]
wide = gs.network.fields(dem, width=1.0, bounds=list(zip(lo, hi)))
total = wide.stress.sum(("x", "z")).values[1] * wide.attrs["cell_volume"]
love_weber = gs.network.stress(dem, volume=1.0).values[1]
print("field integral / Love-Weber sum:", np.round(total / love_weber, 9).tolist())

# %%
# The walls and Janssen's law
# ---------------------------
# The side walls' normal stress against depth, fitted with Janssen's profile
# (the top stress fixed by the piston's push, the unit weight from the masses):
# K, and the saturation length lambda where the profile determines it (else NaN
# and janssen_not_determined says why), with their errors.  The
# bottom carries the weight and the piston less the side walls' share.  In a
# pack of a dozen rows the wall stress hardly decays over its height, and the
# errors say that lambda is not determined here; the paper's packs are taller
# (docs/paper.md).
j = gs.network.janssen(dem)
print(j[["janssen_K", "janssen_K_stderr", "saturation_length", "side_wall_share", "balance_residual"]].to_dataframe())
fig = gs.plot.plot_janssen(dem, 1, result=j)
bottom = gs.network.wall_force_distribution(dem, "bottom", bins=10)
print("bottom wall: contacts", bottom.contacts.values, "mean force [N]", np.round(bottom.mean_force.values, 3))

# %%
# Spatial force correlations
# --------------------------
# The Pearson correlation of the normal forces of contact pairs against their
# distance, and the correlation length (its integral to the first zero).
fig = new_figure((5, 3.5))
with style_context():
    ax = fig.subplots()
    for n, (name, ds, k) in enumerate(packs):
        corr = gs.network.force_correlation(ds, max_distance=6.0)
        d = 2 * float(ds.radius.mean())
        ax.plot(corr.distance / d, corr.correlation.isel(snapshot=k), **series_style(n),
                label=f"{name}, {load_text(ds, k)}: xi = {float(corr.correlation_length[k]) / d:.2f} d")
    ax.axhline(0, color="0.6", lw=0.8)
    ax.set_xlabel("distance [mean diameters]")
    ax.set_ylabel("C(r) of the normal forces")
    ax.set_title("spatial correlation of the normal forces")
    ax.legend()
