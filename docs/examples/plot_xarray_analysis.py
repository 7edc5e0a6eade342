"""
An xarray analysis session
==========================

A contact dataset is an ordinary :class:`xarray.Dataset`, so the whole of
xarray works on it. This session groups contacts by snapshot through
``snapshot_index``, checks the force balance on the walls, combines three runs
into one dataset with a ``run`` coordinate, writes it to netCDF and reads it
back (``gs.save`` / ``gs.load_dataset``), and lets xarray label the plots from the
variables' ``long_name`` and ``units`` attributes.

The runs are the LAMMPS and LIGGGHTS files of :mod:`granstat.data` (the same 2D pack
of 320 steel spheres under three piston loads, made by two engines with three
contact laws; see :doc:`/auto_examples/plot_lammps_liggghts`).
"""

import json
import pathlib
import tempfile

import numpy as np
import xarray as xr

import granstat as gs
from granstat.plot.figures import new_figure
from granstat.plot.style import series_style, style_context

lammps, liggghts = gs.data.lammps_pack(), gs.data.liggghts_pack()
pair_local = "dist force fx fy fz p1 p2 p3 p4 p5 p6 p7 p8 p9 p10 p11 p12"
runs = {
    "LAMMPS granular": gs.load(lammps / "contacts.granular.dump.gz", pair_local=pair_local,
                               atoms=lammps / "atoms.granular.dump.gz"),
    "LAMMPS hooke": gs.load(lammps / "contacts.hooke.dump.gz", preset="lammps-gran-history",
                            atoms=lammps / "atoms.hooke.dump.gz"),
    "LIGGGHTS hertz": gs.load(liggghts / "contacts.dump.gz", pair_gran_local="pos id force delta",
                              atoms=liggghts / "atoms.dump.gz"),
}
ds = runs["LIGGGHTS hertz"]

# %%
# Group contacts by snapshot
# --------------------------
# Contacts of all snapshots are stacked along ``contact`` (CF contiguous
# ragged layout); ``snapshot_index(contact)`` says which snapshot each belongs
# to, so grouping by it is the per-snapshot split.
# ``keep_attrs`` carries units and long names through the reductions.
with xr.set_options(keep_attrs=True):
    by_snapshot = ds["normal_force"].groupby(ds["snapshot_index"])
    print(by_snapshot.mean().values, "N: mean normal force per snapshot")
    print(by_snapshot.count().values, "contacts, the same as contact_count:", ds["contact_count"].values)

    # f = F / <F> of each contact, by groupby arithmetic: the accessor's normalized_forces
    f = by_snapshot / by_snapshot.mean()
print("f of snapshot 2 agrees with ds.granstat.normalized_forces(2):",
      np.allclose(f.values[ds.granstat.contact_slice(2)], ds.granstat.normalized_forces(2)))

# %%
# Forces on the walls
# -------------------
# Walls have negative ids in ``particle_j`` (-1 bottom, -2 piston, -3 left,
# -4 right). Summed per snapshot, the piston's normal forces are the applied
# load; the bottom wall carries the load plus the weight of the grains minus
# what friction on the side walls holds up (Janssen's effect).
walls = {"bottom": -1, "piston": -2, "left": -3, "right": -4}
with xr.set_options(keep_attrs=True):
    wall_force = xr.concat(
        [ds["normal_force"].where(ds["particle_j"] == wall_id, 0.0).groupby(ds["snapshot_index"]).sum()
         for wall_id in walls.values()],
        dim=xr.Variable("wall", list(walls)),
    )
weight = float(ds["mass"].sum()) * 9.81
print(wall_force.round(4).to_pandas())
print(f"applied load {ds['applied_load'].values.round(4)} N, weight of the grains {weight:.4f} N")
print("bottom - piston - weight:", (wall_force.sel(wall="bottom") - wall_force.sel(wall="piston")
                                    - weight).values.round(4), "N (held by the side walls)")

# %%
# Combine runs
# ------------
# Two ragged datasets combine by concatenating contact variables along
# ``contact`` and snapshot variables along ``snapshot``; ``snapshot_index`` is
# then recomputed from ``contact_count``. The run each snapshot comes from
# becomes a coordinate along ``snapshot``. Particle data (positions) differ
# between the runs and stay in the run datasets. :func:`granstat.validate`
# checks that the result is again a canonical contact dataset.


def combine(runs: dict[str, xr.Dataset]) -> xr.Dataset:
    """One contact dataset of several runs, with a ``run`` coordinate along ``snapshot``."""
    first = next(iter(runs.values()))
    shared = [name for name in first.data_vars if all(name in r for r in runs.values()) and name != "snapshot_index"]
    per_contact = [n for n in shared if first[n].dims == ("contact",)]
    per_snapshot = [n for n in shared if first[n].dims == ("snapshot",)]
    contacts = xr.concat([r[per_contact] for r in runs.values()], dim="contact")
    snapshots = xr.concat([r[per_snapshot] for r in runs.values()], dim="snapshot")
    counts = snapshots["contact_count"].values
    combined = xr.Dataset({**contacts.data_vars, **snapshots.data_vars})
    combined["snapshot_index"] = ("contact", np.repeat(np.arange(counts.size), counts),
                                  first["snapshot_index"].attrs)
    labels = np.concatenate([[label] * r.sizes["snapshot"] for label, r in runs.items()])
    steps = np.concatenate([np.arange(r.sizes["snapshot"]) for r in runs.values()])
    combined = combined.assign_coords(run=("snapshot", labels, {"units": "1", "long_name": "run"}),
                                      step=("snapshot", steps, {"units": "1", "long_name": "load step"}))
    combined.attrs = {key: first.attrs[key] for key in ("Conventions", "source", "granstat_version", "created")}
    combined.attrs["source_options"] = json.dumps({label: json.loads(r.attrs["source_options"])
                                                   for label, r in runs.items()})
    combined.attrs["history"] = "\n".join(r.attrs["history"] for r in runs.values()) + "\ncombined by hand"
    return gs.validate(combined)


combined = combine(runs)
print(combined[["normal_force", "contact_count", "applied_load"]])

# %%
# A netCDF round trip
# -------------------
# ``gs.save`` writes netCDF4 atomically and declares no fill values, so every
# number reads back bitwise equal; ``gs.load_dataset`` validates what it reads.
with tempfile.TemporaryDirectory() as folder:
    path = pathlib.Path(folder) / "three_runs.nc"
    gs.save(combined, path)
    print(f"{path.name}: {path.stat().st_size / 1024:.0f} KiB")
    back = gs.load_dataset(path)
xr.testing.assert_identical(back, combined)
print("identical after the round trip")

# %%
# Statistics by run and load step
# -------------------------------
# Snapshot coordinates group snapshots: ``groupby("run")`` on snapshot
# variables, and on contact variables through the run of each contact's
# snapshot.
print(back["contact_count"].groupby("run").sum().to_pandas())
run_of_contact = back["run"].isel(snapshot=back["snapshot_index"])
print(back["tangential_force"].groupby(run_of_contact.rename("run")).mean().to_pandas().rename("mean |F_t| [N]"))

# %%
# :func:`granstat.scene.select` picks snapshots by coordinate and takes their
# contacts along, so the result is again a valid contact dataset (the
# accessor, ``gs.fit`` and ``gs.save`` work on it).
largest = gs.scene.select(back, step=2)
print(largest["run"].values, largest["contact_count"].values, largest.granstat.n_snapshots)
gs.validate(largest)

# %%
# Fits in the notebook
# --------------------
# ``gs.fit`` takes the selection like any contact dataset; in Jupyter (and on
# this page) the report renders as an HTML table, one collapsible table per
# snapshot sorted by AIC, the way xarray renders a Dataset
# (``FitReport._repr_html_``); ``print(report)`` gives the same as text.
report = gs.fit(largest, models=["gaussian", "q", "mueth"])
report

# %%
# Plots labelled from the attributes
# ----------------------------------
# Per-snapshot reductions, reshaped to (run, step) with ``set_index`` and
# ``unstack``: xarray writes the axis labels from ``long_name`` and ``units``,
# on a figure in granstat's style (:func:`~granstat.plot.figures.new_figure`,
# :func:`~granstat.plot.style.style_context`, one
# :func:`~granstat.plot.style.series_style` per run).  On the right, P(f) of
# the largest load for each run, drawn by :func:`granstat.plot.plot_distribution`:
# 68 % Poisson intervals, which never run to zero on the log axis.
with xr.set_options(keep_attrs=True):
    mean_force = back["normal_force"].groupby(back["snapshot_index"]).mean().rename(snapshot_index="snapshot")
mean_force = mean_force.assign_coords(run=back["run"], step=back["step"], applied_load=back["applied_load"])
table = mean_force.set_index(snapshot=["run", "step"]).unstack("snapshot")
fig = new_figure((10, 3.8))
with style_context():
    ax1, ax2 = fig.subplots(1, 2)
    for n, run in enumerate(table["run"].values):
        table.sel(run=run).plot.line(x="applied_load", ax=ax1, label=run, **series_style(n))
    ax1.set_title("mean contact force against load")
    ax1.legend()
load = " / ".join(sorted({f"{value:.3g}" for value in largest["applied_load"].values}))
for n, run in enumerate(largest["run"].values):
    gs.plot.plot_distribution(largest.granstat.normalized_forces(n), bins=20, ax=ax2, label=run,
                              title=f"applied load {load} N, the three runs", **series_style(n))
with style_context():
    ax2.legend(fontsize="small")
