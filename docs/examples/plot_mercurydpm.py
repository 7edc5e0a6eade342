"""
MercuryDPM: read a run, describe it, fit P(f), summarize the network
====================================================================

The ``mercurydpm`` source reads what a MercuryDPM run writes: the ``.fstat``
file (the contacts at every output time) with its ``.data`` (the particles),
or a ``.restart`` (the whole state at one time, every interaction with its
force), of any restart version. Here, two of MercuryDPM's own self-tests that
ship with granstat (:func:`granstat.data.mercurydpm_run`): a 2D box being
filled with 127 bidisperse discs (26 output times), and a static 3D cubic
pack of 125 spheres on a floor. The conventions the reader relies on (pairs
written twice, wall rows with the opposite sign, walls named by their
normals) are on the docs/sources_mercurydpm.md page.
"""

import json

import matplotlib.pyplot as plt
import numpy as np
import pandas as pd

import granstat as gs
from granstat.testing import check_source

run = gs.data.mercurydpm_run()

# %%
# Read
# ----
# ``gs.load`` recognises both kinds of file without ``source=``; the ``.data``
# of a ``.fstat`` is found beside it by name.
series = gs.load(run / "PolydisperseInsertionBoundarySelfTest.fstat")
state = gs.load(run / "PolydisperseInsertionBoundarySelfTest.restart")
cubic = gs.load(run / "CubicPackingSelfTest.restart")
print(series.sizes, "| restart version", state.attrs["mercurydpm_restart_version"])

# %%
# Describe
# --------
# One snapshot per output time; the walls are named by their outward normals
# (in 2D the bottom is -y).  A few normal forces of the moving gas are
# slightly negative (viscous damping): ``tensile="clip"`` (the default) sets
# them to 0 and counts them.
print(pd.DataFrame(series.granstat.describe()["per_snapshot"]).tail(4).to_string(index=False))
print({w: v["name"] for w, v in json.loads(series.attrs["mercurydpm_walls"]).items()},
      "| tensile contacts:", series.attrs["tensile_contacts"])

# %%
# The restart's own numbers: each wall's force is minus the sum of its
# contacts' forces on the particles, and the last ``.fstat`` frame is the
# restart's state.
walls = json.loads(state.attrs["mercurydpm_wall_forces"])
for wall, force in walls.items():
    mine = state.wall_index.values == int(wall)
    print(f"wall {wall}: restart {force[:2]}, minus the sum of its contacts "
          f"[{-state.force_x.values[mine].sum():.6g}, {-state.force_y.values[mine].sum():.6g}]")

# %%
# Fit P(f)
# --------
# The discs are still moving, so this P(f) is that of a dense gas: with some
# 50 contacts a snapshot, pool the last ten output times (each normalized by
# its own mean force) before fitting.
late = series.isel(snapshot=slice(16, None), contact=slice(int(series.contact_count[:16].sum()), None))
late = gs.from_snapshots([{"normal_force": np.concatenate(
    [late.granstat.normalized_forces(k) for k in range(late.sizes["snapshot"])])}], source="mercurydpm")
report = gs.fit(late, models=["exponential", "gaussian", "q"], method="mle")
print(report.format())

# %%
# The pooled P(f) with the three fits and their residuals (``gs.plot.plot_fit``),
# and the force network of the last output time (``gs.plot.force_network``:
# each segment's width is its normal force; the walls' contacts reach the box).
fig = gs.plot.plot_fit(report)
fig, ax = plt.subplots(figsize=(5, 5), layout="constrained")
last = series.sizes["snapshot"] - 1
gs.plot.force_network(series, last, ax=ax, title=f"MercuryDPM insertion, t = {float(series.time[last]):g}")

# %%
# The network summary
# -------------------
# The cubic pack is static: its 25 bottom spheres carry the whole column onto
# the floor (the restart says the bottom wall carries 142.1), each column a
# chain of equal forces growing with depth.
summary = gs.network.summary(cubic)
print(summary[["z_mean", "rattler_fraction", "load_bottom", "load_top"]].to_dataframe().to_string())
print("force on the floor:", float(gs.network.walls(cubic).force_z.sel(wall="bottom")[0]))

# %%
# The source passes granstat's plugin checks on these files too.
check_source("mercurydpm", run / "CubicPackingSelfTest.restart")

plt.show()
