"""
Your own source and your own model
==================================

granstat reads forces through *sources* (subclasses of
:class:`granstat.ForceSource`) and fits *models* (subclasses of
:class:`granstat.models.ForceModel`). Both are plugins: write a class, pass
it directly to ``gs.open_source`` / ``gs.load`` / ``gs.fit``, or register it
from your own package's ``pyproject.toml`` so that it is found by name, with
no change to granstat.

Here: a source for a (made-up, synthetic) photoelastic-disk force list, a
log-normal model of P(f), both used directly, then registered through entry
points.
"""

import pathlib
import sys
import tempfile
import types

import numpy as np

import granstat as gs
from granstat.models import ForceModel

workdir = tempfile.TemporaryDirectory(prefix="granstat-plugin-")  # removed at the end (or at exit)
folder = pathlib.Path(workdir.name)

# %%
# A file to read
# --------------
# A made-up format: a comment line that names it, then one contact per line:
# frame, the two disks (-1 for the bottom wall) and the force in mN. The
# forces are drawn from a log-normal law, so we know what a fit should find.
rng = np.random.default_rng(7)
lines = ["# photoelastic force list v1 (frame disk_a disk_b force_mN)"]
for frame in range(3):
    n = 400 + 50 * frame
    disks = rng.integers(1, 300, size=(n, 2))
    disks[disks[:, 0] == disks[:, 1], 1] += 1  # a disk does not touch itself
    disks[rng.uniform(size=n) < 0.05, 1] = -1  # a few contacts with the bottom wall
    force_mN = 40.0 * (1 + frame) * rng.lognormal(mean=0.0, sigma=0.6, size=n)
    lines += [f"{frame} {a} {b} {F:.5f}" for (a, b), F in zip(disks, force_mN)]
path = folder / "disks.pef"
path.write_text("\n".join(lines) + "\n")
print("\n".join(lines[:4]))

# %%
# A source
# --------
# Class variables describe it; ``__init__`` takes explicit keyword options
# (granstat validates option names against the signature), checks them and
# passes them to ``super().__init__``, which records them as provenance;
# ``guess_can_open`` sniffs cheaply; ``_read`` builds the canonical dataset
# with :func:`granstat.from_snapshots`. Bad input raises
# :class:`granstat.InputError` naming the file, line and column.

_TO_NEWTON = {"N": 1.0, "mN": 1e-3}


class PhotoelasticSource(gs.ForceSource):
    """Force lists of photoelastic-disk experiments (frame, disk_a, disk_b, force).

    Options
    -------
    units : {"mN", "N"}
        Units of the force column.
    min_force : float
        Contacts below this force (N) are left out.
    """

    name = "photoelastic"
    description = "photoelastic-disk force lists (frame disk_a disk_b force)"
    url = ""
    file_extensions = (".pef",)

    def __init__(self, path=None, *, units="mN", min_force=0.0):
        if units not in _TO_NEWTON:
            raise gs.InputError(f"units must be one of {', '.join(_TO_NEWTON)}, got {units!r}", parameter="units")
        try:
            min_force = float(min_force)
        except (TypeError, ValueError):
            raise gs.InputError(f"min_force must be a number (N), got {min_force!r}", parameter="min_force") from None
        if not min_force >= 0:
            raise gs.InputError(f"min_force must be >= 0 N, got {min_force!r}", parameter="min_force")
        super().__init__(path, units=units, min_force=min_force)

    @classmethod
    def guess_can_open(cls, path):
        try:
            with open(path) as handle:
                return handle.readline().startswith("# photoelastic force list")
        except (OSError, UnicodeDecodeError):
            return False

    def _read(self):
        rows = []
        with gs.sources.reading(self.path), open(self.path) as handle:  # a missing file: an InputError naming it
            for number, line in enumerate(handle, start=1):
                if line.startswith("#") or not line.strip():
                    continue
                fields = line.split()
                if len(fields) != 4:
                    raise gs.InputError(f"expected 4 columns, found {len(fields)}", file=self.path, line=number)
                try:
                    rows.append((int(fields[0]), int(fields[1]), int(fields[2]), float(fields[3])))
                except ValueError:
                    raise gs.InputError(f"not a number: {line.strip()!r}", file=self.path, line=number) from None
        if not rows:
            raise gs.InputError("no contacts in the file", file=self.path)
        table = np.array(rows, dtype=float)
        force = table[:, 3] * _TO_NEWTON[self.options["units"]]
        keep = force >= self.options["min_force"]
        snapshots = []
        for frame in np.unique(table[:, 0]):
            here = keep & (table[:, 0] == frame)
            snapshots.append({
                "normal_force": force[here],
                "particle_i": table[here, 1].astype(np.int64),
                "particle_j": table[here, 2].astype(np.int64),
                "timestep": int(frame),
            })
        return gs.from_snapshots(snapshots, source=self.name, source_options=self.options,
                                 attrs={"experiment": "photoelastic disks (synthetic)"})


# %%
# Pass the class directly: no installation needed.
ds = gs.load(path, source=PhotoelasticSource, units="mN")
print(ds.granstat.describe()["per_snapshot"])

# %%
# Option names and values are checked:
for bad in ({"units": "kN"}, {"unit": "mN"}):
    try:
        gs.open_source(PhotoelasticSource, path, **bad)
    except gs.InputError as error:
        print("InputError:", error)

# %%
# Before registering it, check it: :func:`granstat.testing.check_source` runs
# the checks every built-in source passes (the declarations, the dataset and
# its provenance, and the refusals of an unknown option, a missing file, an
# empty one and one cut short), and says which one fails. ``docs/sources.md``
# is the whole contract, with a simulator and one that resumes.
from granstat.testing import check_model, check_source  # noqa: E402

check_source(PhotoelasticSource, path)
print("check_source: passed")

# %%
# A model
# -------
# A model is a normalized density on f >= 0: a pure function of ``f`` and
# keyword parameters, wrapped by a :class:`~granstat.models.ForceModel`
# subclass that declares the parameters, their bounds and defaults and,
# optionally, a data-driven starting point. Giving ``log_density``,
# ``cumulative`` and ``quantile`` makes it faster (the base class otherwise
# integrates and inverts numerically).
from scipy import special  # noqa: E402


def lognormal_pdf(f, mu=0.0, sigma=1.0):
    """P(f) = exp(-(ln f - mu)^2 / (2 sigma^2)) / (f sigma sqrt(2 pi)), f > 0."""
    f = np.asarray(f, dtype=float)
    with np.errstate(divide="ignore", invalid="ignore"):
        out = np.exp(-((np.log(f) - mu) ** 2) / (2 * sigma**2)) / (f * sigma * np.sqrt(2 * np.pi))
    return np.where(f > 0, out, 0.0)


def lognormal_cdf(f, mu=0.0, sigma=1.0):
    f = np.asarray(f, dtype=float)
    with np.errstate(divide="ignore"):
        return np.where(f > 0, special.ndtr((np.log(np.where(f > 0, f, 1.0)) - mu) / sigma), 0.0)


class LogNormal(ForceModel):
    """Log-normal law of the normalized force."""

    name = "lognormal"
    description = "log-normal law"
    equation = "P(f) = exp(-(ln f - mu)^2 / (2 sigma^2)) / (f sigma sqrt(2 pi))"
    parameters = ("mu", "sigma")
    bounds = {"mu": (-5.0, 5.0), "sigma": (1e-3, 10.0)}
    defaults = {"mu": 0.0, "sigma": 1.0}
    density = staticmethod(lognormal_pdf)
    cumulative = staticmethod(lognormal_cdf)

    def initial_guess(self, f):
        return {"mu": float(np.mean(np.log(f))), "sigma": float(np.std(np.log(f)))}


model = LogNormal()
check_model(LogNormal)  # bounds and defaults, a density that integrates to 1, cdf, ppf and rvs that agree
print(model, "normalized:", float(model.cdf(np.inf, mu=0.1, sigma=0.5)), "mean:", round(model.mean(mu=-0.18, sigma=0.6), 4))

# %%
# Fit it next to built-in models, passing the class itself. For
# mean-normalized forces (<f> = 1) the log-normal has mu = -sigma^2/2, so the
# fit should find sigma near the 0.6 the data were drawn with and mu near
# -0.18.
report = gs.fit(ds, models=[LogNormal, "q", "exponential"], method="mle")
print(report.format())

# %%
# The fitted model is a distribution like any other: its density, mean and
# quantiles at the fitted parameters.  ``report.plot()`` draws it with the
# data and the built-in models, as for any model: P(f) with 68 % Poisson
# intervals (none runs to zero on the log axis), the semilog panel and the
# residuals, each model in its granstat colour, line style and marker
# (``granstat.plot.style.model_style``; an unregistered name such as
# ``lognormal`` gets a fixed one of its own, the same in every figure), the
# legend beside the panels.
fitted = report.result("lognormal", snapshot=0)
print(f"lognormal at the fit: mean {model.mean(fitted.params):.3f}, "
      f"median {float(model.ppf(0.5, fitted.params)):.3f}, P(1) = {float(model.pdf(1.0, fitted.params)):.3f}")
fig = report.plot(snapshot=0)

# %%
# Registering both from your package
# ----------------------------------
# Put the classes in your package (here, ``granstat_photoelastic``) and name
# them in its ``pyproject.toml``:
pyproject = """\
[project]
name = "granstat-photoelastic"
version = "0.1"
dependencies = ["granstat"]

[project.entry-points."granstat.sources"]
photoelastic = "granstat_photoelastic:PhotoelasticSource"

[project.entry-points."granstat.models"]
lognormal = "granstat_photoelastic:LogNormal"
"""
print(pyproject)

# %%
# ``pip install`` of that package writes the entry points into its
# ``*.dist-info/entry_points.txt``. The same is done here by hand, in a
# temporary folder put on ``sys.path``, with a module object standing in
# for the installed package, so the example installs nothing. The registries
# read entry points once and cache them: ``refresh()`` makes them look again.
package = types.ModuleType("granstat_photoelastic")
package.PhotoelasticSource, package.LogNormal = PhotoelasticSource, LogNormal
sys.modules["granstat_photoelastic"] = package
dist_info = folder / "site" / "granstat_photoelastic-0.1.dist-info"
dist_info.mkdir(parents=True)
(dist_info / "METADATA").write_text("Metadata-Version: 2.1\nName: granstat-photoelastic\nVersion: 0.1\n")
(dist_info / "entry_points.txt").write_text(
    "[granstat.sources]\nphotoelastic = granstat_photoelastic:PhotoelasticSource\n\n"
    "[granstat.models]\nlognormal = granstat_photoelastic:LogNormal\n"
)
site = str(folder / "site")
sys.path.insert(0, site)
gs.sources.refresh()
gs.models.refresh()
print("sources:", gs.sources.available())
print("models:", gs.models.names())

# %%
# Now the file is recognised without ``source=`` (``guess_can_open``), the
# model is used by name, and ``report.plot()`` finds it too.
ds = gs.load(path)
print("source guessed:", ds.attrs["source"])
report = gs.fit(ds, models="lognormal,q", snapshot=2)
print(report.format())
fig = report.plot()

# %%
# Clean up: the example leaves no plugin registered and no file behind it.
if site in sys.path:
    sys.path.remove(site)
del sys.modules["granstat_photoelastic"]
gs.sources.refresh()
gs.models.refresh()
workdir.cleanup()
print("still registered:", "lognormal" in gs.models.names(), "photoelastic" in gs.sources.available())
