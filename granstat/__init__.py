"""granstat: statistics of contact forces in static granular packs.

Read or simulate contact forces into one canonical dataset, estimate the
distribution P(f) of normalized normal forces f = F/<F>, and compare models.

>>> import granstat as gs
>>> gs.sources.available()          # doctest: +SKIP
['csv', 'dem', 'lammps']
"""

from granstat import accessor as _accessor  # registers ds.granstat
from granstat import dataset, sources, special, stats
from granstat import models
from granstat import fitting
from granstat.fitting import fit
from granstat import plot, plot_style
from granstat import network
from granstat._version import __version__
from granstat.dataset import from_snapshots, open_dataset as open, save, validate
from granstat.errors import GranstatWarning, InputError
from granstat.sources import ForceSource, load, open_source
from granstat.stats import force_distribution, pooled_force_distribution
from granstat import scene  # noqa: E402  (after the core it builds on)
from granstat.scene import run_scene

__all__ = [
    "__version__",
    "ForceSource",
    "GranstatWarning",
    "InputError",
    "dataset",
    "fit",
    "fitting",
    "force_distribution",
    "pooled_force_distribution",
    "from_snapshots",
    "load",
    "models",
    "network",
    "open",
    "open_source",
    "plot",
    "plot_style",
    "run_scene",
    "save",
    "scene",
    "sources",
    "special",
    "stats",
    "validate",
]
