"""
Reading a YADE pack
===================

A static pack made by YADE itself (Debian's yade 2023.02a, the script
``tests/data/yade/make_yade_pack.py``), shipped with granstat
(:func:`granstat.data.yade_pack`): 400 spheres settled by gravity in a
40 mm box with five walls.  Read its ``O.interactions`` text with the bodies
table, check it against YADE's own numbers on the same state, fit P(f) and
summarize the contact network.  The ``yade`` source is described on the
:doc:`/sources_engines` page.
"""

import json

import matplotlib.pyplot as plt
import numpy as np

import granstat as gs

base = gs.data.yade_pack() / "yade_settled_s1"

# %%
# Read and describe
# -----------------
# The force of a YADE interaction is on ``id2``; the walls (bodies 0-4) are
# named by their normals: bottom, left, right, front and back.
ds = gs.load(base.with_name(base.name + "-interactions.txt"), source="yade",
             bodies=base.with_name(base.name + "-bodies.txt"))
description = ds.granstat.describe()
print({k: v for k, v in description.items() if k != "per_snapshot"})
print(gs.network.walls(ds).normal_load.to_dataframe().T.round(4))

# %%
# YADE's own numbers
# ------------------
# ``utils.fabricTensor()`` is the mean of n (x) n over every interaction,
# walls included; ``utils.avgNumInteractions()`` counts the walls as bodies.
reference = json.loads(base.with_name(base.name + "-yade_reference.json").read_text())
fabric = gs.network.fabric(ds, walls=True).values[0]
print("fabric, largest difference from YADE's:", np.abs(fabric - reference["fabricTensor"]).max())
print("2 C / bodies:", 2 * ds.sizes["contact"] / (ds.sizes["particle"] + 5), "YADE:", reference["avgNumInteractions"])

# %%
# P(f) and the network
# --------------------
report = gs.fit(ds, models=["gaussian", "q", "neutral-fractional"], method="mle")
print(report.table[["model", "aic", "ks_stat"]].to_string(index=False))
summary = gs.network.summary(ds, zmin=2)
print(summary[["z_mean", "z_backbone", "rattler_fraction", "strong_contact_fraction"]].to_dataframe().round(3).T)
fig = gs.plot.plot_fit(report)
fig.suptitle("YADE pack, 400 spheres: P(f)")
plt.show()
