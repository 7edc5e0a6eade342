"""The canonical dataset of a long ``.fstat`` series, dask-backed: one chunk per frame, read when computed.

Opening reads each frame once, one at a time, and keeps only what the
dataset's shape needs: the contact counts (a pair's two rows become one
contact, tensile rows may be dropped), the walls' normals (their names hold
for the whole file), the times and boxes.  Computing a chunk reads its frame
again from its byte range (:func:`granstat_mercurydpm.reader.snapshot_of`),
with its ``.data`` frame, exactly as the eager reader does, and validates it.
``gs.save`` writes such a dataset chunk by chunk, in memory bounded by a few
frames.  The particles' radii and species come from the ``.data`` frame with
the most particles; their positions are lazy, one chunk per frame.
"""

from __future__ import annotations

import os

import numpy as np
import xarray as xr

from granstat.dataset import from_snapshots
from granstat.errors import InputError
from granstat.sources.boxes import grain_roles
from granstat.sources.ids import integer_ids
from granstat.sources.series import contact_arrays, lazy_dataset, snapshot_schema
from granstat_mercurydpm.contacts import ID_OFFSET
from granstat_mercurydpm.datafile import data_rows, particle_columns
from granstat_mercurydpm.reader import attributes, frame_plan, read_eager, snapshot_of, snapshot_scalars

__all__ = ["read_lazy"]


def read_lazy(source) -> xr.Dataset:
    """The dataset of a :class:`~granstat_mercurydpm.source.MercuryDPMSource` with ``chunks="snapshot"``."""
    try:
        import dask
    except ImportError:  # pragma: no cover - dask is an optional dependency
        raise InputError("chunks='snapshot' needs dask: pip install dask", parameter="chunks") from None
    config = source.config
    if config.kind != "fstat":
        return read_eager(config, source=source.name, source_options=source.options)  # one snapshot: nothing to defer
    plan, _ = frame_plan(config)
    n_snapshots = len(plan.frames)
    first = snapshot_schema(snapshot_of(plan, 0))
    schemas = [{**first, **snapshot_scalars(plan, k)} for k in range(n_snapshots)]
    widest = max(plan.particles_of, key=lambda info: (info.particles, info.time))
    rows = data_rows(widest)
    columns = particle_columns(widest.dimension)
    n = plan.n_particles
    axes = "xy" if plan.dimension == 2 else "xyz"
    particles = {"particle_id": np.arange(n, dtype=np.int64) + ID_OFFSET,
                 "mercurydpm_id": (np.arange(n, dtype=np.int64),
                                   {"units": "1", "long_name": "MercuryDPM's own particle id (index in a .fstat)"}),
                 "radius": rows[:, columns["radius"]] * config.length_unit,
                 **grain_roles(n, integer_ids(rows[:, columns["species"]], "indSpecies", file=widest.file,
                                              lines=widest.line + np.arange(rows.shape[0]),
                                              what="a species index"))}
    for name in axes:
        particles[name] = np.broadcast_to(np.float64(0.0), (n_snapshots, n))  # shape only; lazy below
    template = from_snapshots(schemas, particles=particles, source=source.name, source_options=source.options,
                              attrs=attributes(plan), check=False)

    def arrays(k):
        out = contact_arrays(snapshot_of(plan, k), template, source=source.name, file=config.fstat)
        info = plan.particles_of[k]
        xyz = data_rows(info)
        for name in axes:
            column = np.full(n, np.nan)
            column[: info.particles] = xyz[:, columns[name]] * config.length_unit
            out[name] = column
        return out

    token = dask.base.tokenize(config, sorted(os.stat(f).st_mtime_ns for f in {config.fstat, config.data}))
    return lazy_dataset(template, plan.counts, arrays, key=f"mercurydpm-snapshot-{token}",
                        lazy_positions=True)
