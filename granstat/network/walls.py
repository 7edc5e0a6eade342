"""What each wall carries: contacts, normal load and the total force on the particles."""

from __future__ import annotations

import numpy as np
import xarray as xr

from granstat.dataset import WALL_IDS, n_snapshots
from granstat.errors import InputError
from granstat.network.contacts import AXES, check_dataset, particle_ids, snapshot_contacts, spatial_axes

__all__ = ["walls"]

#: the walls in the order of the ``wall`` coordinate: those of granstat.dataset.WALL_IDS, "other" last
WALL_ORDER = tuple(sorted(WALL_IDS, key=lambda name: (name == "other", -WALL_IDS[name])))


def walls(ds: xr.Dataset) -> xr.Dataset:
    """What each wall carries: Dataset (snapshot, wall = bottom, top, left, right, front, back, other).

    Parameters
    ----------
    ds : xarray.Dataset
        The canonical contact dataset (every snapshot is used).

    Returns
    -------
    xarray.Dataset
        ``contacts`` (int): contacts with the wall; ``normal_load`` (N): the sum of
        their normal forces; ``force_x/y/z`` (N): the total force the wall exerts on
        the particles (sum of the force vectors, 0 along an axis the pack does not
        use).  Where the force vectors cannot be had (tangential forces without
        directions), ``force_x/y/z`` are left out and the attribute
        ``force_components`` says why.
    """
    check_dataset(ds, "the wall loads")
    if "particle_i" not in ds.variables:
        raise InputError("the wall loads need the particle ids (particle_i, particle_j: walls are negative)",
                         parameter="particle_i")
    axes = spatial_axes(ds)
    ids = particle_ids(ds)
    n_s = n_snapshots(ds)
    n_w = len(WALL_ORDER)
    count = np.zeros((n_s, n_w), dtype=np.int64)
    load = np.zeros((n_s, n_w))
    force = np.zeros((n_s, n_w, 3))
    why = None
    for k in range(n_s):
        c = snapshot_contacts(ds, k, what="the wall loads", ids=ids, axes=axes)
        if why is None:
            try:
                c = snapshot_contacts(ds, k, vectors=True, what="the wall forces", ids=ids, axes=axes)
            except InputError as error:
                why = str(error)
        for col, name in enumerate(WALL_ORDER):
            wid = WALL_IDS[name]
            mask = c.wall == wid
            count[k, col] = mask.sum()
            load[k, col] = c.fn[mask].sum()
            if why is None and c.force is not None:
                for a, axis in enumerate(axes):
                    force[k, col, AXES.index(axis)] = c.force[mask, a].sum()
    data = {
        "contacts": (("snapshot", "wall"), count, {"units": "1", "long_name": "contacts with the wall"}),
        "normal_load": (("snapshot", "wall"), load, {"units": "N", "long_name": "normal load on the wall"}),
    }
    attrs = {"spatial_axes": " ".join(axes)}
    if why is None:
        for a, axis in enumerate(AXES):
            data[f"force_{axis}"] = (("snapshot", "wall"), force[:, :, a],
                                     {"units": "N", "long_name": f"force of the wall on the particles, {axis}"})
    else:
        attrs["force_components"] = f"not computed: {why}"
    return xr.Dataset(data, coords={"wall": list(WALL_ORDER)}, attrs=attrs)
