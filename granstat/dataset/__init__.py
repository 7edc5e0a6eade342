"""The canonical contact dataset: schema, construction, validation, netCDF I/O.

One :class:`xarray.Dataset` holds every snapshot of a run.  Contacts of all
snapshots are stacked along the dimension ``contact``, ordered by snapshot, in
the CF-1.10 *contiguous ragged array* layout (CF conventions, section 9.3.3):

* ``contact_count(snapshot)`` (attribute ``sample_dimension = "contact"``) is
  the number of contacts of each snapshot, so the contacts of snapshot ``k``
  are ``contact[offset[k]:offset[k] + contact_count[k]]`` with
  ``offset = cumsum(contact_count) - contact_count``;
* ``snapshot_index(contact)`` (attribute ``instance_dimension = "snapshot"``)
  is the redundant inverse map (section 9.3.4) that makes ``groupby`` easy.

Wall ids are negative: -1 bottom, -2 top (piston), -3 left, -4 right,
-5 any other boundary.

One job per module:

* :mod:`granstat.dataset.schema`: the variables, their units and long names,
  the wall ids, :func:`snapshot_offsets`;
* :mod:`granstat.dataset.building`: :func:`from_snapshots`, :func:`to_jsonable`;
* :mod:`granstat.dataset.validation`: :func:`validate` and its value rules;
* :mod:`granstat.dataset.netcdf`: :func:`save` (netCDF4, atomic: a temporary
  file in the same folder, then a rename), :func:`load_dataset` (eager, as
  :func:`xarray.load_dataset`) and :func:`open_dataset` (lazy, backed by the
  file, as :func:`xarray.open_dataset`).  The round trip is lossless
  (bitwise equal values, identical attributes).

Every public name is importable from :mod:`granstat.dataset` itself.
"""

from granstat.dataset.schema import (
    CONTACT_VARIABLES,
    CONTACT_VECTORS,
    PARTICLE_VARIABLES,
    PROVENANCE_ATTRIBUTES,
    REQUIRED_VARIABLES,
    SNAPSHOT_VARIABLES,
    WALL_IDS,
    snapshot_offsets,
)
from granstat.dataset.validation import validate
from granstat.dataset.building import from_snapshots, to_jsonable
from granstat.dataset.netcdf import NETCDF_LOCK, load_dataset, open_dataset, save
from granstat.dataset.units import to_si

__all__ = [
    "WALL_IDS",
    "CONTACT_VARIABLES",
    "CONTACT_VECTORS",
    "SNAPSHOT_VARIABLES",
    "PARTICLE_VARIABLES",
    "REQUIRED_VARIABLES",
    "PROVENANCE_ATTRIBUTES",
    "from_snapshots",
    "to_jsonable",
    "validate",
    "save",
    "load_dataset",
    "open_dataset",
    "snapshot_offsets",
    "to_si",
    "NETCDF_LOCK",
]
