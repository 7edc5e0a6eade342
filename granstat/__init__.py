"""granstat: statistics of contact forces in static granular packs.

Read or simulate contact forces into one canonical dataset, estimate the
distribution P(f) of normalized normal forces f = F/<F>, and compare models.

>>> import granstat as gs
>>> gs.sources.available()          # doctest: +SKIP
['csv', 'dem', 'lammps']

Datasets on disk are netCDF4 files: :func:`save` writes one,
:func:`load_dataset` reads it into memory and :func:`open_dataset` opens it
lazily (the values read when used), as the functions of the same names in
xarray.
"""

from granstat import accessor as _accessor  # registers ds.granstat
from granstat import data, dataset, sources, special, stats
from granstat import models
from granstat import fitting
from granstat.fitting import fit
from granstat import plot
from granstat import network
from granstat._version import __version__
from granstat.dataset import from_snapshots, load_dataset, open_dataset, save, validate
from granstat.errors import GranstatWarning, InputError
from granstat.sources import ForceSource, SteppedSource, load, open_source
from granstat.stats import force_distribution, pooled_force_distribution
from granstat import scene  # noqa: E402  (after the core it builds on)
from granstat.scene import run_scene

__all__ = [
    "__version__",
    "ForceSource",
    "SteppedSource",
    "GranstatWarning",
    "InputError",
    "dataset",
    "data",
    "fit",
    "fitting",
    "force_distribution",
    "pooled_force_distribution",
    "from_snapshots",
    "load",
    "load_dataset",
    "models",
    "network",
    "open_dataset",
    "open_source",
    "plot",
    "run_scene",
    "save",
    "scene",
    "sources",
    "special",
    "stats",
    "validate",
]

