"""
Reading LAMMPS and LIGGGHTS dumps
=================================

Read the contact forces that LAMMPS (``compute pair/local``) and LIGGGHTS
(``compute pair/gran/local``) write with ``dump local``, join them with the
companion ``dump custom`` atom file to get the wall contacts, the load on the
piston and the particle positions, and compare P(f) of the three files.

The files ship with granstat (:func:`granstat.data.lammps_pack` and
:func:`granstat.data.liggghts_pack`, copies of the test fixtures): the same 2D pack of 320 steel spheres, settled
under gravity and loaded by a piston at 0.05, 0.15 and 0.40 N, made by the
real engines from the input scripts ``in.pack`` beside them (LAMMPS with
``pair_style granular`` and ``gran/hooke/history``, LIGGGHTS with Hertz
contacts). The options are described on the :doc:`/sources_lammps` page.
"""

import gzip
import json
import pathlib

import numpy as np
import pandas as pd

import granstat as gs
from granstat.plot.style import series_style

lammps, liggghts = gs.data.lammps_pack(), gs.data.liggghts_pack()

# %%
# What a ``dump local`` file holds
# --------------------------------
# The header names the columns only by compute and index (``c_pl[3]``):
# what each column means is in the input script, not in the file.
with gzip.open(lammps / "contacts.granular.dump.gz", "rt") as handle:
    print("".join(handle.readline() for _ in range(10)))
print([line for line in (lammps / "in.pack").read_text().splitlines() if line.startswith("compute")][:3])

# %%
# So granstat is told the keyword list of the compute, as typed in the input
# script: ``pair_local`` for ``compute pair/local`` (``property/local patom1
# patom2`` gives the ids and is the default of ``property_local``). The
# source is guessed from the file (its first line is ``ITEM: TIMESTEP``).
pair_local = "dist force fx fy fz p1 p2 p3 p4 p5 p6 p7 p8 p9 p10 p11 p12"
pairs_only = gs.load(lammps / "contacts.granular.dump.gz", pair_local=pair_local)
print(pd.DataFrame(pairs_only.granstat.describe()["per_snapshot"]).to_string(index=False))

# %%
# Walls and the piston: the atoms companion
# -----------------------------------------
# ``dump local`` of ``compute pair/local`` holds particle pairs only. The wall
# contacts live in the atom file: LAMMPS ``fix wall/gran ... contacts`` stores
# per atom a contact flag, the force and the contact point of each wall.
# With ``atoms=`` granstat joins the two files by timestep, adds the wall
# contacts (particle_j -1 bottom, -2 top (the piston), -3 left, -4 right), the
# load on the piston (the sum of the normal forces on the top wall), the
# contact points and the particle positions.
granular = gs.load(lammps / "contacts.granular.dump.gz", pair_local=pair_local,
                   atoms=lammps / "atoms.granular.dump.gz")
print(pd.DataFrame(granular.granstat.describe()["per_snapshot"]).to_string(index=False))
print("walls found from the wall normals:", granular.attrs["lammps_walls"])

# %%
# The other two files: ``pair_style gran/hooke/history`` has 10 extra values
# instead of 12 (the preset ``lammps-gran-history`` sets ``pair_local``,
# ``property_local`` and ``pair_style``), and LIGGGHTS'
# ``compute pair/gran/local pos id force delta`` is read with
# ``pair_gran_local`` (its atom file holds the wall forces of
# ``fix wall/gran ... store_force yes``).
hooke = gs.load(lammps / "contacts.hooke.dump.gz", preset="lammps-gran-history", atoms=lammps / "atoms.hooke.dump.gz")
ligg = gs.load(liggghts / "contacts.dump.gz", pair_gran_local="pos id force delta", atoms=liggghts / "atoms.dump.gz")
runs = {"LAMMPS granular": granular, "LAMMPS gran/hooke/history": hooke, "LIGGGHTS hertz": ligg}
for label, ds in runs.items():
    d = ds.granstat.describe()
    print(f"{label:26s} {d['snapshots']} snapshots, {d['contacts']} contacts, "
          f"loads {np.round(ds['applied_load'].values, 3)} N, variables: {len(ds.data_vars)}")

# %%
# Every variable carries units and a long name; the options are kept as
# provenance and the dataset converts to netCDF losslessly (``gs.save``).
print(ligg["normal_force"].attrs, ligg["applied_load"].attrs)
options = json.loads(ligg.attrs["source_options"])  # every option, defaults included (paths shortened here)
print({key: pathlib.Path(value).name if key in ("path", "atoms") else value for key, value in options.items()})

# %%
# The force network
# -----------------
# A line between the centres of every pair in contact, its width proportional
# to the normal force (the paper's Fig. 1), at the largest load.
k = ligg.granstat.n_snapshots - 1
fig = gs.plot.force_network(ligg, k, rattlers=True,
                            title=f"LIGGGHTS, load {float(ligg['applied_load'][k]):.2f} N on the piston")

# %%
# P(f) of the three runs
# ----------------------
# At the largest load, normalized by each snapshot's mean force, one colour
# and marker per run (``granstat.plot.style.series_style``); the error bars
# are 68 % Poisson intervals.
fig = None
for n, (label, ds) in enumerate(runs.items()):
    k = ds.granstat.n_snapshots - 1
    fig = gs.plot.plot_distribution(ds.granstat.normalized_forces(k), bins=12, ax=None if fig is None else fig.axes[0],
                                    label=f"{label}, {float(ds['applied_load'][k]):.2g} N", **series_style(n),
                                    title="largest load of each run, wall contacts included")
fig.axes[0].legend(loc="lower left", fontsize="small")
