"""The ``ds.granstat`` accessor: snapshots and normalized forces of a contact dataset.

Registered once, when :mod:`granstat` is imported.  Derived values (the
snapshot offsets) are cached on the accessor instance, which xarray keeps
per dataset object.
"""

from __future__ import annotations

import json

import numpy as np
import xarray as xr

from granstat.dataset import snapshot_offsets
from granstat.errors import InputError, shown

__all__ = ["GranstatAccessor"]


@xr.register_dataset_accessor("granstat")
class GranstatAccessor:
    """Contact-dataset helpers: ``ds.granstat.snapshot(k)``, ``normalized_forces(k)``, ..."""

    def __init__(self, ds: xr.Dataset) -> None:
        self._ds = ds
        self._offsets: np.ndarray | None = None

    @property
    def offsets(self) -> np.ndarray:
        """Start of each snapshot along ``contact`` (length ``n_snapshots + 1``)."""
        if self._offsets is None:
            self._offsets = snapshot_offsets(self._ds["contact_count"].values)
        return self._offsets

    @property
    def n_snapshots(self) -> int:
        """Number of snapshots."""
        return int(self._ds.sizes.get("snapshot", 0))

    def check_snapshot(self, k: int) -> int:
        """``k`` as a snapshot position in ``0..n_snapshots-1`` (negative counts from the end), or an InputError."""
        n = self.n_snapshots
        if not isinstance(k, (int, np.integer)) or isinstance(k, bool):
            raise InputError(f"snapshot index must be an integer, got {shown(k)}", parameter="snapshot")
        if not -n <= k < n:
            raise InputError(f"snapshot {shown(k)} out of range: the dataset has {n}", parameter="snapshot")
        return int(k) % n

    def contact_slice(self, k: int) -> slice:
        """The ``contact`` positions of snapshot ``k``."""
        k = self.check_snapshot(k)
        return slice(int(self.offsets[k]), int(self.offsets[k + 1]))

    def snapshot(self, k: int) -> xr.Dataset:
        """Snapshot ``k`` alone: its contacts and its per-snapshot and particle data.

        The result keeps the ``snapshot`` dimension (length 1), so it is
        itself a valid contact dataset.
        """
        k = self.check_snapshot(k)
        return self._ds.isel(contact=self.contact_slice(k), snapshot=[k]).assign(
            snapshot_index=lambda d: xr.zeros_like(d["snapshot_index"])
        )

    def normal_forces(self, k: int) -> np.ndarray:
        """Normal forces F (N) of snapshot ``k``."""
        return self._ds["normal_force"].values[self.contact_slice(k)]

    def wall_mask(self, k: int) -> np.ndarray:
        """True for contacts of snapshot ``k`` that involve a wall (a negative id)."""
        if "particle_i" not in self._ds:
            raise InputError("the dataset has no particle ids, so wall contacts are unknown", parameter="exclude_walls")
        sl = self.contact_slice(k)
        return (self._ds["particle_i"].values[sl] < 0) | (self._ds["particle_j"].values[sl] < 0)

    def normalized_forces(self, k: int, *, exclude_walls: bool = False) -> np.ndarray:
        """Normalized normal forces f = F / <F> of snapshot ``k`` (dimensionless).

        ``<F>`` is the mean over the contacts kept (all, or the particle-particle
        ones with ``exclude_walls=True``).  Raises :class:`InputError` when no
        contact is left or the mean force is zero.
        """
        forces = self.normal_forces(k)
        if exclude_walls:
            forces = forces[~self.wall_mask(k)]
        if forces.size == 0:
            raise InputError(f"snapshot {k} has no contacts to normalize", parameter="snapshot")
        with np.errstate(over="ignore"):
            mean = forces.mean()
        if not np.isfinite(mean) and np.all(np.isfinite(forces)):
            # the sum overflows (forces near the float64 limit): scale first, so f keeps its values
            top = forces.max()
            scaled = forces / top
            return scaled / scaled.mean()
        if not mean > 0:
            raise InputError(f"snapshot {k}: mean normal force is {mean}, cannot normalize", parameter="snapshot")
        return forces / mean

    def rattlers(self, k: int, zmin: int | None = None) -> xr.DataArray:
        """Rattlers of snapshot ``k``: a boolean per particle (coordinate ``particle_id``).

        Iterative removal of particles with fewer than ``zmin`` contacts (walls
        counted, never removed); default ``zmin`` d + 1 frictionless, 2 with
        friction.  See :func:`granstat.network.coordination`.
        """
        from granstat.network import coordination

        k = self.check_snapshot(k)
        return coordination(self.snapshot(k), zmin=zmin)["rattler"].isel(snapshot=0)

    def stress(self, k: int, volume=None, walls: bool = True) -> xr.DataArray:
        """Love-Weber stress tensor (row, column) of snapshot ``k`` (Pa, N/m in 2D; compression positive).

        See :func:`granstat.network.stress`.
        """
        from granstat.network import stress

        k = self.check_snapshot(k)
        if volume is None and "box_volume" in self._ds:
            volume = float(self._ds["box_volume"].values[k])
        return stress(self.snapshot(k), volume=volume, walls=walls).isel(snapshot=0)

    def describe(self) -> dict:
        """Summary: snapshots, contacts, force range and mean per snapshot, units, provenance."""
        ds = self._ds
        rows = []
        for k in range(self.n_snapshots):
            forces = self.normal_forces(k)
            row = {
                "snapshot": k,
                "contacts": int(forces.size),
                "min_force": float(forces.min()) if forces.size else float("nan"),
                "max_force": float(forces.max()) if forces.size else float("nan"),
                "mean_force": _mean(forces),
                "zero_forces": int(np.count_nonzero(forces == 0)),
            }
            if "particle_i" in ds:
                row["wall_contacts"] = int(self.wall_mask(k).sum())
            for name in ("applied_load", "timestep"):
                if name in ds:
                    value = ds[name].values[k]
                    row[name] = value.item()
            rows.append(row)
        try:
            options = json.loads(ds.attrs.get("source_options", "{}"))
        except ValueError:
            options = ds.attrs.get("source_options")
        return {
            "snapshots": self.n_snapshots,
            "contacts": int(ds.sizes.get("contact", 0)),
            "force_units": ds["normal_force"].attrs.get("units"),
            "source": ds.attrs.get("source"),
            "source_options": options,
            "granstat_version": ds.attrs.get("granstat_version"),
            "created": ds.attrs.get("created"),
            "history": ds.attrs.get("history"),
            "per_snapshot": rows,
        }


def _mean(forces: np.ndarray) -> float:
    """The mean of finite forces, also where their sum overflows float64."""
    if not forces.size:
        return float("nan")
    with np.errstate(over="ignore"):
        mean = forces.mean()
    if not np.isfinite(mean) and np.all(np.isfinite(forces)):
        top = forces.max()
        return float(top * (forces / top).mean())
    return float(mean)
