"""The ``ds.granstat`` accessor: a thin front over :mod:`granstat.dataset.snapshots`.

Registered once, when :mod:`granstat` is imported.  Each method hands off to
the plain function of the same job (as xarray's ``.plot`` accessor hands off
to ``xarray.plot``), with the snapshot offsets cached on the accessor
instance, which xarray keeps per dataset object.  Library code calls the
functions; the accessor is for users.  The network statistics of a snapshot
are :mod:`granstat.network`'s (``gs.network.find_rattlers``, ``gs.network.stress``).
"""

from __future__ import annotations

import numpy as np
import xarray as xr

from granstat.dataset import snapshot_offsets, snapshots
from granstat.notebook import snapshot_table_html

__all__ = ["GranstatAccessor"]


@xr.register_dataset_accessor("granstat")
class GranstatAccessor:
    """Contact-dataset helpers: ``ds.granstat.snapshot(k)``, ``normalized_forces(k)``, ..."""

    def __init__(self, ds: xr.Dataset) -> None:
        self._ds = ds
        self._offsets: np.ndarray | None = None

    def _repr_html_(self) -> str:
        """Jupyter's view of ``ds.granstat``: :meth:`describe` of a contact dataset as tables; a Dataset of
        per-snapshot scalars (``gs.network.summary(ds).granstat``) as one table, a column per snapshot."""
        if "normal_force" in self._ds and "contact_count" in self._ds:
            return self.describe()._repr_html_()
        return snapshot_table_html(self._ds)

    @property
    def offsets(self) -> np.ndarray:
        """Start of each snapshot along ``contact`` (length ``n_snapshots + 1``)."""
        if self._offsets is None:
            self._offsets = snapshot_offsets(self._ds["contact_count"].values)
        return self._offsets

    @property
    def n_snapshots(self) -> int:
        """Number of snapshots (:func:`granstat.dataset.n_snapshots`)."""
        return snapshots.n_snapshots(self._ds)

    def check_snapshot(self, k: int) -> int:
        """``k`` as a snapshot position (:func:`granstat.dataset.check_snapshot`)."""
        return snapshots.check_snapshot(self._ds, k)

    def contact_slice(self, k: int) -> slice:
        """The ``contact`` positions of snapshot ``k`` (:func:`granstat.dataset.contact_slice`)."""
        return snapshots.contact_slice(self._ds, k, offsets=self.offsets)

    def snapshot(self, k: int) -> xr.Dataset:
        """Snapshot ``k`` alone, itself a contact dataset (:func:`granstat.dataset.select_snapshot`)."""
        return snapshots.select_snapshot(self._ds, k, offsets=self.offsets)

    def normal_forces(self, k: int) -> np.ndarray:
        """Normal forces F (N) of snapshot ``k`` (:func:`granstat.dataset.normal_forces`)."""
        return snapshots.normal_forces(self._ds, k, offsets=self.offsets)

    def wall_mask(self, k: int) -> np.ndarray:
        """True for the wall contacts of snapshot ``k`` (:func:`granstat.dataset.wall_mask`)."""
        return snapshots.wall_mask(self._ds, k, offsets=self.offsets)

    def normalized_forces(self, k: int, *, exclude_walls: bool = False, mask=None) -> np.ndarray:
        """f = F / <F> of snapshot ``k``, of the contacts ``mask`` keeps (:func:`granstat.dataset.normalized_forces`)."""
        return snapshots.normalized_forces(self._ds, k, exclude_walls=exclude_walls, mask=mask, offsets=self.offsets)

    def describe(self) -> dict:
        """Snapshots, contacts, force range and mean per snapshot, units, provenance (:func:`granstat.dataset.describe`).

        A ``dict`` (JSON-ready; :class:`granstat.notebook.Description`) that Jupyter shows as a table.
        """
        return snapshots.describe(self._ds, offsets=self.offsets)
