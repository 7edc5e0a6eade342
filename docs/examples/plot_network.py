"""
The contact network behind P(f)
===============================

The forces of a static pack travel through a network of contacts: which
particles are rattlers, how many contacts each one has, how the stress and the
fabric of the pack look, which contacts form the strong network, how far
friction is mobilized and how P(f) behaves at small forces.  This example
computes all of it with :mod:`granstat.network` for a small DEM pack and for
the 2D LAMMPS pack that ships with granstat
(:func:`granstat.data.lammps_pack`), draws the force network
with its rattlers, the contact and force roses, checks the stress against
what the walls carry, and measures the small-force exponent theta.
"""

import matplotlib.pyplot as plt
import numpy as np

import granstat as gs

data = gs.data.lammps_pack()

# %%
# Two packs
# ---------
# A DEM pack of 120 steel spheres in the x-z plane (one layer deep) under 0 and
# 200 N, and the LAMMPS pack of 320 spheres in x-y at three piston loads.  The
# DEM writes every contact's force vector and branch vector; LAMMPS gives them
# through ``compute pair/local ... fx fy fz p1 p2 p3 p10 p11 p12``.
dem = gs.open_source("dem", material="steel", loads=[0, 200], particles=120, width_diameters=10, seed=3).read()
lammps = gs.load(data / "contacts.granular.dump.gz", source="lammps", preset="lammps-granular",
                 atoms=str(data / "atoms.granular.dump.gz"))
for name, ds in (("DEM", dem), ("LAMMPS", lammps)):
    print(f"{name}: axes {gs.network.spatial_axes(ds)}, {ds.sizes['snapshot']} snapshots, "
          f"{ds.sizes['contact']} contacts")

# %%
# Every per-snapshot number at once
# ---------------------------------
# ``gs.network.summary`` is what ``granstat network FILE`` prints.  The
# rattler criterion (``zmin``) is always named: with friction the default is 2.
summary = gs.network.summary(dem)
print(summary.attrs["rattler_criterion"])
print(summary[["z_mean", "z_backbone", "rattler_fraction", "pressure", "q_over_p", "anisotropy_contact",
               "strong_contact_fraction", "strong_pressure_share", "sliding_fraction"]].to_dataframe().round(3).T)

# %%
# The force network with its rattlers
# -----------------------------------
# Segment widths are proportional to the normal force; rattlers (the filled
# vermillion discs, ``granstat.plot.style.RATTLER_COLOR``) carry no load path.  With ``zmin = 3`` (d + 1, the frictionless criterion) many more
# spheres are rattlers than with 2: the criterion must be reported.
fig, axes = plt.subplots(1, 2, figsize=(9, 4.5), layout="constrained")
gs.plot.force_network(dem, 1, ax=axes[0], rattlers=True,
                      title=f"DEM, load {float(dem.applied_load[1]):g} N, zmin = 2")
gs.plot.force_network(lammps, 2, ax=axes[1], rattlers=3,
                      title=f"LAMMPS, load {float(lammps.applied_load[2]):.2g} N, zmin = 3")
for zmin in (2, 3):
    fraction = gs.network.coordination(dem, zmin=zmin).rattler_fraction.values
    print(f"zmin = {zmin}: rattler fraction per snapshot {np.round(fraction, 3)}")

# %%
# Roses: where the contacts point and what they carry
# ---------------------------------------------------
orientation = gs.network.orientation(lammps, bins=18)
fig = plt.figure(figsize=(8, 4), layout="constrained")
gs.plot.rose(orientation, 2, ax=fig.add_subplot(1, 2, 1, projection="polar"), title="contacts (LAMMPS, 0.4 N)")
gs.plot.rose(orientation, 2, variable="mean_normal_force", ax=fig.add_subplot(1, 2, 2, projection="polar"),
             title="mean normal force [N]")

# %%
# The stress against the wall loads
# ---------------------------------
# With the walls counted, the Love-Weber stress of a static pack is the moment
# of the external forces.  Its horizontal part times the height is, up to the
# friction on the bottom and the piston, the load on a side wall; its vertical
# part times the width lies between the piston's push and the bottom's load
# (the weight of the pack is spread over the height).
walls = gs.network.walls(dem)
sigma = gs.network.stress(dem)
height = dem.piston_position.values
width = dem.attrs["box_width"]
rows = []
for k in range(dem.sizes["snapshot"]):
    rows.append((float(dem.applied_load[k]), float(sigma.sel(row="x", column="x")[k]) * height[k],
                 float(walls.normal_load.sel(wall="right")[k]), float(sigma.sel(row="z", column="z")[k]) * width,
                 float(walls.normal_load.sel(wall="top")[k]), float(walls.normal_load.sel(wall="bottom")[k])))
print("load [N]  sigma_xx H [N]  right wall [N]  sigma_zz W [N]  piston [N]  bottom [N]")
for row in rows:
    print("  ".join(f"{v:12.3f}" for v in row))

# %%
# The small-force exponent theta
# ------------------------------
# From the binning-free cumulative distribution of the smallest 10 % of the
# forces (``granstat.network.power_law_exponent``), with and without the
# rattlers' contacts.
exponent = gs.network.small_force_exponent(lammps)
everything = gs.network.small_force_exponent(lammps, exclude_rattlers=False)
for k in range(lammps.sizes["snapshot"]):
    print(f"snapshot {k}: theta = {float(exponent.theta[k]):.2f} +- {float(exponent.theta_stderr[k]):.2f} "
          f"(backbone), {float(everything.theta[k]):.2f} +- {float(everything.theta_stderr[k]):.2f} (all)")
f = np.sort(lammps.granstat.normalized_forces(2))
fig, ax = plt.subplots(figsize=(5, 4), layout="constrained")
ax.loglog(f[f > 0], np.arange(1, np.count_nonzero(f > 0) + 1) / f.size, ".", ms=3, label="C(f), LAMMPS 0.4 N")
theta = float(exponent.theta[2])
fc = float(exponent.f_high[2])
grid = np.geomspace(f[f > 0][0], fc, 20)
ax.loglog(grid, 0.1 * (grid / fc) ** (1 + theta), "r-", label=f"f^(1 + theta), theta = {theta:.2f}")
ax.set_xlabel("f = F / <F>")
ax.set_ylabel("C(f) = fraction of forces below f")
ax.legend()
plt.show()
