"""
DEM-Engine and Chrono::GPU contact files
========================================

DEM-Engine (DEME) and Chrono::GPU need a CUDA GPU, and no pack written by
either is stored anywhere (``tests/data/deme/SOURCES.md``).  This example
reads DEME's own example contact file (:func:`granstat.data.deme_contact_pairs`),
then writes the YADE pack of the previous example (:func:`granstat.data.yade_pack`) in both engines' documented layouts (``writeContactsAsCsv``
with the default columns and ``WriteSphereFile``; ``WriteContactInfoFile``
and ``WriteParticleFile``, in CGS), reads them back with the ``deme`` and
``chrono`` sources and checks that P(f) and the network come out the same.
The files written here are a conversion of the YADE pack, not engine runs.
"""

import pathlib
import tempfile

import matplotlib.pyplot as plt
import numpy as np

import granstat as gs

yade = gs.load(gs.data.yade_pack() / "yade_settled_s1-interactions.txt")

# %%
# DEME's own example file
# -----------------------
# Two contacts of the 2022 column set (no owner ids, no normals): the normal
# direction comes from the sphere positions.  Sphere 0 sits on a plane,
# sphere 1 on top of it (the positions are ours).
folder = pathlib.Path(tempfile.mkdtemp())
(folder / "spheres.csv").write_text("X,Y,Z,r\n0,0,-8.0,2.0\n0,0,-4.0,2.0\n")
example = gs.load(gs.data.deme_contact_pairs(), spheres=folder / "spheres.csv")
print(example[["normal_force", "particle_i", "particle_j"]].to_dataframe())

# %%
# The YADE pack in DEME's and Chrono::GPU's layouts
# -------------------------------------------------
pairs = yade.particle_j.values >= 0
ids = yade.particle_id.values
row = {int(p): k for k, p in enumerate(ids)}
i = np.array([row[int(p)] for p in yade.particle_i.values[pairs]])
j = np.array([row[int(p)] for p in yade.particle_j.values[pairs]])
force = np.column_stack([yade.force_x, yade.force_y, yade.force_z])[pairs]
centres = np.column_stack([yade.x, yade.y, yade.z])
point = centres[i] + np.column_stack([yade.branch_x, yade.branch_y, yade.branch_z])[pairs] / 2
lines = ["contact_type,A,B,geoA,geoB,f_x,f_y,f_z,X,Y,Z,delta_tan_x,delta_tan_y,delta_tan_z,delta_time"]
lines += [f"SS,{a},{b},{a},{b}," + ",".join(f"{v:g}" for v in (*f, *p)) + ",0,0,0,0"
          for a, b, f, p in zip(i, j, force, point)]
(folder / "DEMdemo_contact_0000.csv").write_text("\n".join(lines) + "\n")
(folder / "DEMdemo_output_0000.csv").write_text(
    "X,Y,Z,r\n" + "".join(f"{x:g},{y:g},{z:g},{r:g}\n" for (x, y, z), r in zip(centres, yade.radius.values)))
deme = gs.load(folder / "DEMdemo_contact_0000.csv", spheres=folder / "DEMdemo_output_0000.csv")

normal = centres[j] - centres[i]
normal /= np.linalg.norm(normal, axis=1)[:, None]
friction = force - (force * normal).sum(axis=1)[:, None] * normal  # on i = bi
a, b = np.minimum(i, j), np.maximum(i, j)
sign = np.where(i == a, 1.0, -1.0)[:, None]  # the friction on bi
rows = [f"{p}, {q}, {fn * 1e5:g}, " + ", ".join(f"{v * 1e5:g}" for v in ft) + ", 0, 0, 0"
        for p, q, fn, ft in zip(a, b, yade.normal_force.values[pairs], sign * friction)]
(folder / "contact000000.csv").write_text("bi, bj, n_mag, fx, fy, fz, mx, my, mz\n" + "\n".join(rows) + "\n")
(folder / "step000000.csv").write_text("x,y,z\n" + "".join(f"{x * 100:g},{y * 100:g},{z * 100:g}\n"
                                                          for x, y, z in centres))
# Chrono::GPU's spheres share one radius: the mean radius of the pack stands in for it here
chrono = gs.load(folder / "contact000000.csv", units="cgs", particles=folder / "step000000.csv",
                 radius=float(yade.radius.mean()) * 100)
for name, ds in (("yade pairs", yade.isel(contact=np.flatnonzero(pairs))), ("deme", deme), ("chrono", chrono)):
    f = ds.normal_force.values
    print(f"{name:10s} {ds.sizes['contact']:4d} contacts, <F> = {f.mean():.5g} N, max F/<F> = {f.max() / f.mean():.3f}")

# %%
# P(f) and the network
# --------------------
report = gs.fit(deme, models=["gaussian", "q"], method="mle")
print(report.table[["model", "aic", "ks_stat"]].to_string(index=False))
print(gs.network.summary(deme)[["z_mean", "rattler_fraction"]].to_dataframe().round(3).T)
fig = gs.plot.plot_fit(report)
fig.suptitle("the YADE pack read as DEM-Engine files (sphere-sphere contacts)")
plt.show()
