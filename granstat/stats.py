"""P(f) estimation: histograms of normalized forces with counting errors.

:func:`force_distribution` turns a sample of normalized forces f = F/<F>
into an :class:`xarray.Dataset` along the dimension ``bin``:

* ``count`` -- number of forces in each bin (bins are half open,
  ``[left, right)``, except the last, which includes its right edge);
* ``density`` -- P(f) = count / (N * width), where N is the size of the
  whole sample, zeros included, so that ``sum(density * width)`` plus the
  fraction of zero forces left out of logarithmic bins equals 1;
* ``density_error`` -- the Poisson counting error sqrt(count) / (N * width);
* ``center`` (arithmetic) and ``center_geometric`` (sqrt(left * right));
* ``density_low`` / ``density_high`` -- an optional bootstrap band (the
  central ``confidence`` interval of the density over resamples).

Logarithmic bins span the smallest to the largest *positive* value, both
included: no positive value is dropped.  Zeros cannot sit on a logarithmic
axis; they are counted in the attribute ``zero_count`` (and ``zero_fraction``),
never silently lost.

:func:`pooled_force_distribution` averages the P(f) of several independent
runs (the snapshots of a dataset, each normalized by its own mean force) on
common bins, with the run-to-run standard error of the mean as error band.
"""

from __future__ import annotations

import math

import numpy as np
import xarray as xr

from granstat.dataset import check_snapshot, n_snapshots, normalized_forces
from granstat.errors import InputError, shown

__all__ = ["force_distribution", "pooled_force_distribution", "bin_edges", "geometric_bin_centres", "check_bins",
           "MAX_BINS"]

#: The most bins a P(f) may have: more than any sample of contact forces fills, and a
#: bound on the memory a typo (``bins = 2e9``) would take.
MAX_BINS = 100_000


def check_bins(bins, spacing: str | None = None, parameter: str = "bins"):
    """``bins`` as the integer number of bins or a float array of edges; bad values are an InputError.

    A count is an integer (not a bool, not a string) in ``[1, MAX_BINS]``;
    explicit edges are a strictly increasing, finite 1-D sequence of at least
    two values (positive for ``spacing="log"``).  Checked before any work.

    Parameters
    ----------
    bins : int or array_like
        The number of bins or the edges.
    spacing : {"log", "linear"}, optional
        With edges: ``"log"`` needs them positive.
    parameter : str
        The name a refusal gives (``"bins"``).

    Returns
    -------
    int or numpy.ndarray
        The count, or the edges as float64.
    """
    if spacing is not None and spacing not in ("log", "linear"):
        raise InputError(f"spacing must be 'log' or 'linear', got {spacing!r}", parameter="spacing")
    if isinstance(bins, (str, bytes)) or isinstance(bins, (bool, np.bool_)) or bins is None:
        raise InputError(f"bins must be a positive integer or a list of increasing edges, got {bins!r}",
                         parameter=parameter)
    if np.isscalar(bins):
        try:
            number = float(bins)
        except (TypeError, ValueError, OverflowError):
            number = math.nan
        if not math.isfinite(number) or number != int(number) or not 1 <= number <= MAX_BINS:
            raise InputError(f"bins must be an integer between 1 and {MAX_BINS}, got {shown(bins)}",
                             parameter=parameter)
        return int(number)
    try:
        edges = np.asarray(bins, dtype=np.float64)
    except (TypeError, ValueError):
        raise InputError(f"bin edges must be numbers, got {bins!r}", parameter=parameter) from None
    if edges.ndim != 1 or edges.size < 2 or edges.size > MAX_BINS + 1:
        raise InputError(f"explicit bin edges must be a 1-D list of 2 to {MAX_BINS + 1} values, got shape "
                         f"{edges.shape}", parameter=parameter)
    if not np.all(np.isfinite(edges)):
        raise InputError("bin edges must be finite", parameter=parameter)
    steps = np.diff(edges)
    if np.any(steps <= 0):
        k = int(np.flatnonzero(steps <= 0)[0])
        raise InputError(f"bin edges must be strictly increasing; edge {k + 1} ({edges[k + 1]:g}) does not exceed "
                         f"edge {k} ({edges[k]:g})", parameter=parameter)
    if spacing == "log" and edges[0] <= 0:
        raise InputError("logarithmic bin edges must be positive", parameter=parameter)
    return edges

#: Half-width (in decades, or relative for linear bins) of the single bin used
#: when every value is equal.
_DEGENERATE_HALF_WIDTH = 0.05


def geometric_bin_centres(edges) -> np.ndarray:
    r"""The geometric centre of each bin, the point a logarithmic axis puts in the middle.

    .. math::

        c_i = \sqrt{e_i \, e_{i+1}} \quad (e_i > 0), \qquad
        c_i = \tfrac{1}{2} (e_i + e_{i+1}) \quad (e_i \le 0),

    the arithmetic centre standing in for a bin that starts at or below zero
    (linear bins from f = 0), where the geometric one is 0 or undefined.

    Parameters
    ----------
    edges : array_like, shape (n + 1,)
        Increasing bin edges, in the units of the forces (1 for normalized forces f = F/<F>).

    Returns
    -------
    numpy.ndarray, shape (n,)
        The bin centres, in the units of ``edges``.
    """
    edges = np.asarray(edges, dtype=float)
    left, right = edges[:-1], edges[1:]
    if left.size and left[0] > 0:
        return np.sqrt(left * right)
    return np.where(left > 0, np.sqrt(np.abs(left * right)), 0.5 * (left + right))


def bin_edges(values: np.ndarray, bins: int | np.ndarray = 30, spacing: str = "log") -> np.ndarray:
    """Bin edges for ``values``: ``bins`` linear or logarithmic bins, or explicit edges.

    Logarithmic edges run from the smallest to the largest positive value
    (exactly, so both are inside); when all positive values are equal a single
    bin of +-0.05 decades around them is used.  Linear edges run from 0 (or
    the minimum if negative values are allowed elsewhere) to the maximum.

    Parameters
    ----------
    values : numpy.ndarray
        The sample (normalized forces f, dimensionless).
    bins : int or array_like
        A number of bins, or explicit increasing edges (returned as they are, checked).
    spacing : {"log", "linear"}
        The spacing of a number of bins.

    Returns
    -------
    numpy.ndarray
        The ``bins + 1`` edges.
    """
    if spacing not in ("log", "linear"):
        raise InputError(f"spacing must be 'log' or 'linear', got {spacing!r}", parameter="spacing")
    bins = check_bins(bins, spacing)
    if not np.isscalar(bins):
        return bins
    if spacing == "log":
        positive = values[values > 0]
        if positive.size == 0:
            raise InputError("no positive values to place on logarithmic bins", parameter="values")
        low, high = positive.min(), positive.max()
        if low == high:
            factor = 10.0**_DEGENERATE_HALF_WIDTH
            return np.array([low / factor, high * factor])
        edges = np.geomspace(low, high, bins + 1)
        edges[0], edges[-1] = low, high
        return edges
    low = 0.0 if values.min() >= 0 else values.min()
    high = values.max()
    if low == high:
        half = _DEGENERATE_HALF_WIDTH * (abs(high) if high != 0 else 1.0)
        return np.array([low - half, high + half])
    edges = np.linspace(low, high, bins + 1)
    edges[0], edges[-1] = low, high
    return edges


def _histogram(values: np.ndarray, edges: np.ndarray) -> np.ndarray:
    counts, _ = np.histogram(values, bins=edges)
    return counts.astype(np.int64)


def _bin_variables(edges: np.ndarray) -> dict:
    """The ``bin_left``, ``bin_right`` and ``width`` variables of a P(f) on ``edges`` (f, dimensionless)."""
    return {
        "bin_left": (("bin",), edges[:-1], {"units": "1", "long_name": "left bin edge"}),
        "bin_right": (("bin",), edges[1:], {"units": "1", "long_name": "right bin edge"}),
        "width": (("bin",), np.diff(edges), {"units": "1", "long_name": "bin width"}),
    }


def force_distribution(
    forces,
    *,
    bins: int | np.ndarray = 30,
    spacing: str = "log",
    bootstrap: int = 0,
    confidence: float = 0.68,
    seed: int | None = None,
) -> xr.Dataset:
    """Estimate P(f) from normalized forces.

    Parameters
    ----------
    forces
        1-D sample of normalized forces f >= 0 (dimensionless), finite.
    bins
        Number of bins, or explicit bin edges.
    spacing
        ``"log"`` (default) or ``"linear"`` bins.
    bootstrap
        Number of bootstrap resamples for the ``density_low`` /
        ``density_high`` band (0: none).
    confidence
        Central probability of the bootstrap band (0.68: one sigma).
    seed
        Seed of the bootstrap's random generator.

    Returns
    -------
    xarray.Dataset
        Variables along ``bin`` (see the module docstring) and the attributes
        ``n_total``, ``n_in_bins``, ``zero_count``, ``zero_fraction``,
        ``spacing``, ``normalization``.
    """
    values = np.asarray(forces, dtype=np.float64).reshape(-1)
    if values.size == 0:
        raise InputError("no forces to estimate P(f) from", parameter="forces")
    if not np.all(np.isfinite(values)):
        raise InputError(f"{int(np.sum(~np.isfinite(values)))} forces are not finite", parameter="forces")
    if np.any(values < 0):
        raise InputError(f"{int(np.sum(values < 0))} forces are negative", parameter="forces")
    if not 0 < confidence < 1:
        raise InputError(f"confidence must be in (0, 1), got {confidence}", parameter="confidence")
    edges = bin_edges(values, bins, spacing)
    counts = _histogram(values, edges)
    n_total = values.size
    width = np.diff(edges)
    norm = n_total * width
    zero_count = int(np.count_nonzero(values == 0))
    left, right = edges[:-1], edges[1:]
    geometric = geometric_bin_centres(edges)
    data = {
        "count": (("bin",), counts, {"units": "1", "long_name": "forces in bin"}),
        "density": (("bin",), counts / norm, {"units": "1", "long_name": "P(f)"}),
        "density_error": (("bin",), np.sqrt(counts) / norm, {"units": "1", "long_name": "Poisson error of P(f)"}),
        **_bin_variables(edges),
    }
    if bootstrap:
        if isinstance(bootstrap, bool) or int(bootstrap) != bootstrap or bootstrap < 2:
            raise InputError(f"bootstrap must be an integer >= 2 (or 0), got {bootstrap!r}", parameter="bootstrap")
        rng = np.random.default_rng(seed)
        resampled = np.empty((int(bootstrap), counts.size))
        for r in range(int(bootstrap)):
            sample = values[rng.integers(0, n_total, n_total)]
            resampled[r] = _histogram(sample, edges) / norm
        tail = (1 - confidence) / 2
        low, high = np.quantile(resampled, [tail, 1 - tail], axis=0)
        data["density_low"] = (("bin",), low, {"units": "1", "long_name": "P(f) bootstrap lower bound"})
        data["density_high"] = (("bin",), high, {"units": "1", "long_name": "P(f) bootstrap upper bound"})
    coords = {
        "center": (("bin",), 0.5 * (left + right), {"units": "1", "long_name": "f (bin centre)"}),
        "center_geometric": (("bin",), geometric, {"units": "1", "long_name": "f (geometric bin centre)"}),
    }
    attrs = {
        "n_total": n_total,
        "n_in_bins": int(counts.sum()),
        "zero_count": zero_count,
        "zero_fraction": zero_count / n_total,
        "spacing": spacing,
        "normalization": "density = count / (n_total * width); zeros count in n_total",
    }
    if bootstrap:
        attrs.update(bootstrap=int(bootstrap), confidence=float(confidence))
    return xr.Dataset(data, coords=coords, attrs=attrs)


def pooled_force_distribution(
    ds: xr.Dataset,
    *,
    snapshots=None,
    bins: int | np.ndarray = 30,
    spacing: str = "log",
    exclude_walls: bool = False,
) -> xr.Dataset:
    r"""P(f) averaged over independent runs, with the run-to-run spread as error band.

    Each selected snapshot r (one run) is normalized by its own mean force,
    f = F / <F>_r (:meth:`ds.granstat.normalized_forces`), as in the
    experiments of Vargas et al. (2003), Fig. 5.  All runs share one set of
    bin edges, made by :func:`bin_edges` from the union of their normalized
    forces (so no run's value falls outside).  Per run,

    .. math:: P_r(f_b) = \frac{n_{r,b}}{N_r \, w_b},

    with :math:`n_{r,b}` the count of run r in bin b, :math:`N_r` the run's
    number of forces (zeros included) and :math:`w_b` the bin width.  The
    pooled density is the unweighted mean over the R runs and its error the
    standard error of that mean,

    .. math:: \bar P(f_b) = \frac{1}{R} \sum_r P_r(f_b), \qquad
              \sigma_{\bar P}(f_b) = \frac{s_b}{\sqrt{R}},

    where :math:`s_b` is the sample standard deviation (ddof = 1) of the
    :math:`P_r(f_b)` across runs (NaN when R = 1).

    Parameters
    ----------
    ds
        A canonical contact dataset; each snapshot is one run.
    snapshots
        Indices of the snapshots (runs) to pool; default all.
    bins, spacing
        As in :func:`force_distribution` (number of bins or explicit edges;
        ``"log"`` or ``"linear"``).
    exclude_walls
        Normalize and count only particle-particle contacts.

    Returns
    -------
    xarray.Dataset
        Along ``bin``: ``density`` (mean), ``density_error`` (standard error
        across runs), ``density_std`` (s_b), ``count`` (summed over runs),
        ``bin_left``, ``bin_right``, ``width``; along ``(run, bin)``:
        ``run_density`` and ``run_count``; along ``run``: ``snapshot``,
        ``n_forces`` and ``zero_count``; coordinates ``center`` and
        ``center_geometric``.  Attributes ``n_runs``, ``n_total``,
        ``spacing``, ``normalization``, ``error``.
    """
    count = n_snapshots(ds)
    if snapshots is None:
        selected = list(range(count))
    else:
        selected = [snapshots] if np.isscalar(snapshots) else list(snapshots)
        selected = [check_snapshot(ds, k) for k in selected]
        if len(set(selected)) != len(selected):
            raise InputError("a snapshot is selected twice (its run would count twice)", parameter="snapshots")
    if not selected:
        raise InputError("no snapshots (runs) to pool", parameter="snapshots")
    samples = [normalized_forces(ds, k, exclude_walls=exclude_walls) for k in selected]
    edges = bin_edges(np.concatenate(samples), bins, spacing)
    width = np.diff(edges)
    run_count = np.stack([_histogram(f, edges) for f in samples])
    n_forces = np.array([f.size for f in samples], dtype=np.int64)
    run_density = run_count / (n_forces[:, None] * width[None, :])
    n_runs = len(selected)
    mean = run_density.mean(axis=0)
    if n_runs > 1:
        std = run_density.std(axis=0, ddof=1)
        error = std / np.sqrt(n_runs)
    else:
        std = np.full(width.size, np.nan)
        error = np.full(width.size, np.nan)
    left, right = edges[:-1], edges[1:]
    geometric = geometric_bin_centres(edges)
    data = {
        "density": (("bin",), mean, {"units": "1", "long_name": "P(f), mean over runs"}),
        "density_error": (("bin",), error, {"units": "1", "long_name": "standard error of the mean P(f) across runs"}),
        "density_std": (("bin",), std, {"units": "1", "long_name": "standard deviation of P(f) across runs"}),
        "count": (("bin",), run_count.sum(axis=0), {"units": "1", "long_name": "forces in bin, all runs"}),
        **_bin_variables(edges),
        "run_density": (("run", "bin"), run_density, {"units": "1", "long_name": "P(f) of each run"}),
        "run_count": (("run", "bin"), run_count, {"units": "1", "long_name": "forces in bin, per run"}),
        "snapshot": (("run",), np.asarray(selected, dtype=np.int64), {"units": "1", "long_name": "snapshot of the run"}),
        "n_forces": (("run",), n_forces, {"units": "1", "long_name": "forces of the run (zeros included)"}),
        "zero_count": (("run",), np.array([int(np.count_nonzero(f == 0)) for f in samples], dtype=np.int64),
                       {"units": "1", "long_name": "zero forces of the run"}),
    }
    coords = {
        "center": (("bin",), 0.5 * (left + right), {"units": "1", "long_name": "f (bin centre)"}),
        "center_geometric": (("bin",), geometric, {"units": "1", "long_name": "f (geometric bin centre)"}),
    }
    attrs = {
        "n_runs": n_runs,
        "n_total": int(n_forces.sum()),
        "spacing": spacing,
        "exclude_walls": int(bool(exclude_walls)),
        "normalization": "f = F / <F> per run; run_density = count / (n_forces * width); density = mean over runs",
        "error": "density_error = std(run_density, ddof=1) / sqrt(n_runs) (NaN for one run)",
    }
    return xr.Dataset(data, coords=coords, attrs=attrs)
