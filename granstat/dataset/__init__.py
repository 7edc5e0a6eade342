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
-5 any other boundary, -6 front, -7 back (3D walls normal to y).  The box of
each snapshot (bounds and periodic axes, where the source knows it) is
``box_lower``, ``box_upper``, ``box_periodic`` (snapshot, axis);
:func:`snapshot_box` returns it with its minimum image.

One job per module:

* :mod:`granstat.dataset.schema`: the variables, their units and long names,
  the wall ids, :func:`snapshot_offsets`;
* :mod:`granstat.dataset.building`: :func:`from_snapshots`, :func:`from_ragged`, :func:`to_jsonable`;
* :mod:`granstat.dataset.box`: :class:`Box`, :func:`snapshot_box`, :func:`minimum_image`;
* :mod:`granstat.dataset.bodies`: :func:`grains_only` (the pack without its
  pistons and rigid bodies made of particles, ``particle_role``);
* :mod:`granstat.dataset.validation`: :func:`validate` and its value rules;
* :mod:`granstat.dataset.netcdf`: :func:`save` (netCDF4, atomic: a temporary
  file in the same folder, then a rename), :func:`load_dataset` (eager, as
  :func:`xarray.load_dataset`) and :func:`open_dataset` (lazy, backed by the
  file, as :func:`xarray.open_dataset`).  The round trip is lossless
  (bitwise equal values, identical attributes);
* :mod:`granstat.dataset.snapshots`: a snapshot's contacts (:func:`contact_slice`,
  :func:`select_snapshot`), its forces (:func:`normal_forces`,
  :func:`normalized_forces` with a mask, :func:`wall_mask`) and
  :func:`describe`: what library code calls, and ``ds.granstat`` hands off to.

Every public name is importable from :mod:`granstat.dataset` itself.
"""

from granstat.dataset.schema import (
    BOX_AXES,
    BOX_VARIABLES,
    PARTICLE_ROLES,
    WALL_NAMES,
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
from granstat.dataset.box import Box, minimum_image, snapshot_box
from granstat.dataset.bodies import grains_only
from granstat.dataset.building import from_ragged, from_snapshots, to_jsonable
from granstat.dataset.netcdf import NETCDF_LOCK, load_dataset, open_dataset, save, write_netcdf
from granstat.dataset.snapshots import (
    check_snapshot,
    contact_slice,
    describe,
    n_snapshots,
    normal_forces,
    normalized_forces,
    select_snapshot,
    wall_mask,
)
from granstat.dataset.units import to_si

__all__ = [
    "WALL_IDS",
    "WALL_NAMES",
    "BOX_AXES",
    "BOX_VARIABLES",
    "PARTICLE_ROLES",
    "Box",
    "snapshot_box",
    "minimum_image",
    "grains_only",
    "CONTACT_VARIABLES",
    "CONTACT_VECTORS",
    "SNAPSHOT_VARIABLES",
    "PARTICLE_VARIABLES",
    "REQUIRED_VARIABLES",
    "PROVENANCE_ATTRIBUTES",
    "from_snapshots",
    "from_ragged",
    "to_jsonable",
    "validate",
    "save",
    "write_netcdf",
    "load_dataset",
    "open_dataset",
    "snapshot_offsets",
    "to_si",
    "NETCDF_LOCK",
    "n_snapshots",
    "check_snapshot",
    "contact_slice",
    "select_snapshot",
    "normal_forces",
    "wall_mask",
    "normalized_forces",
    "describe",
]
