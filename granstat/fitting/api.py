"""``gs.fit``: fit models to every snapshot of a dataset, a sample or a binned P(f).

>>> report = gs.fit(ds, models="all", method="mle")      # doctest: +SKIP
>>> report.table                                          # doctest: +SKIP
"""

from __future__ import annotations

import warnings
from collections.abc import Sequence

import numpy as np
import xarray as xr

from granstat.errors import InputError, shown
from granstat.fitting.bootstrap import parametric_bootstrap
from granstat.fitting.binned import fit_histogram
from granstat.fitting.mle import fit_sample
from granstat.fitting.result import failed_result
from granstat.fitting.sample import prepare_sample
from granstat.fitting.report import FitReport
from granstat.models import PAPER_MODELS, names as model_names
from granstat.models import get as get_model

__all__ = ["fit", "resolve_models", "check_fit_options"]


def resolve_models(models) -> list[str]:
    """``"all"``, ``"paper"``, a comma-separated string, a name, a model or a list -> model names/objects."""
    if models is None or (isinstance(models, str) and models == "all"):
        return model_names()
    if isinstance(models, str) and models == "paper":
        usable = [m for m in PAPER_MODELS if m in model_names()]
        missing = [m for m in PAPER_MODELS if m not in usable]
        if missing:
            warnings.warn(f"paper models not available and skipped: {', '.join(missing)}", stacklevel=3)
        return usable
    if isinstance(models, str):
        items = [m.strip() for m in models.split(",") if m.strip()]
    elif isinstance(models, Sequence):
        items = list(models)
    else:
        items = [models]
    if not items:
        raise InputError("no model given", parameter="models")
    for item in items:
        get_model(item)  # raises InputError naming the model
    return items


def _is_distribution(ds: xr.Dataset) -> bool:
    return "bin" in ds.dims and ("count" in ds or "density" in ds) and "bin_left" in ds


def _binned_arrays(ds: xr.Dataset) -> tuple[np.ndarray, np.ndarray, float]:
    edges = np.append(ds["bin_left"].values, ds["bin_right"].values[-1])
    n_total = float(ds.attrs.get("n_total", np.nan))
    if "count" in ds:
        counts = ds["count"].values.astype(np.float64)
        if not np.isfinite(n_total):
            n_total = float(counts.sum())
    else:
        if not np.isfinite(n_total):
            raise InputError("a density-only P(f) needs the attribute n_total to turn densities into counts",
                             parameter="n_total")
        counts = ds["density"].values * np.diff(edges) * n_total
    return edges, counts, n_total


#: The most bootstrap replicates of a fit (each refits the model: more would run for days).
MAX_BOOTSTRAP = 100_000


def _whole(value, name, minimum, *, also=(), maximum=None):
    top = f" and <= {maximum}" if maximum is not None else ""
    if isinstance(value, (bool, str, bytes, np.bool_)) or value is None:
        raise InputError(f"{name} must be an integer >= {minimum}{top}, got {shown(value)}", parameter=name)
    try:
        ok = float(value) == int(value) and (int(value) >= minimum or int(value) in also)
        ok = ok and (maximum is None or int(value) <= maximum)
    except (TypeError, ValueError, OverflowError):
        ok = False
    if not ok:
        raise InputError(f"{name} must be an integer >= {minimum}{top}, got {shown(value)}", parameter=name)
    return int(value)


def check_fit_options(**options) -> dict:
    """Refuse bad options of :func:`fit` before any work; returns them normalized.

    ``fit`` calls it first; scene validation calls it on ``[fit.options]`` before
    any source runs.  Options not checked here are checked where they are used.
    """
    out = dict(options)
    if "method" in options and options["method"] not in ("mle", "binned"):
        raise InputError(f"method must be 'mle' or 'binned', got {options['method']!r}", parameter="method")
    if "bootstrap" in options:
        value = _whole(options["bootstrap"], "bootstrap", 2, also=(0,), maximum=MAX_BOOTSTRAP)
        out["bootstrap"] = value
    if "min_forces" in options:
        out["min_forces"] = _whole(options["min_forces"], "min_forces", 2)
    if "spacing" in options and options["spacing"] not in ("log", "linear"):
        raise InputError(f"spacing must be 'log' or 'linear', got {options['spacing']!r}", parameter="spacing")
    if "bins" in options:
        from granstat.stats import check_bins

        out["bins"] = check_bins(options["bins"], options.get("spacing", "log"))
    if "zeros" in options and options["zeros"] not in ("drop", "keep", "error"):
        raise InputError(f"zeros must be 'drop', 'keep' or 'error', got {options['zeros']!r}", parameter="zeros")
    if "intervals" in options and options["intervals"] not in ("auto", "wald", "profile"):
        raise InputError(f"intervals must be 'auto', 'wald' or 'profile', got {options['intervals']!r}",
                         parameter="intervals")
    if "confidence" in options:
        c = options["confidence"]
        if isinstance(c, (bool, str)) or not isinstance(c, (int, float)) or not 0 < c < 1:
            raise InputError(f"confidence must be a probability in (0, 1), got {c!r}", parameter="confidence")
    return out


def fit(
    data,
    models="all",
    *,
    method: str = "mle",
    snapshot: int | Sequence[int] | None = None,
    exclude_walls: bool = False,
    exclude_rattlers: bool = False,
    zmin: int | None = None,
    bins: int | np.ndarray = 30,
    spacing: str = "log",
    zeros: str = "drop",
    min_forces: int = 10,
    fix: dict | None = None,
    free_amplitude: bool = False,
    bootstrap: int = 0,
    confidence: float = 0.95,
    intervals: str = "auto",
    n_total: float | None = None,
    seed: int | None = 0,
    progress: bool = False,
    mean_one: bool = False,
) -> FitReport:
    """Fit distribution models to normalized contact forces; returns a :class:`FitReport`.

    Parameters
    ----------
    data
        A contact dataset (every snapshot, or ``snapshot``), a 1-D array of
        normalized forces, a P(f) dataset from
        :func:`granstat.stats.force_distribution` (a binned fit), or a tuple
        ``(edges, counts)`` of a published histogram (a binned fit).
    models
        ``"all"`` (every registered model), ``"paper"`` (the paper's six), a
        comma-separated string, or a list of names / models.
    method
        ``"mle"`` (unbinned maximum likelihood; the default) or ``"binned"``
        (Poisson likelihood of the histogram counts).
    snapshot
        One snapshot index or a list (default: all) of a contact dataset.
    exclude_walls
        Leave wall contacts out (forces normalized by the mean of the rest).
    exclude_rattlers
        Fit the backbone only: leave out every contact of a rattler (found
        iteratively with ``zmin``, :func:`granstat.network.coordination`;
        forces normalized by the mean of the rest).  The criterion is in the
        report's attrs (``rattler_criterion``, also ``report.table.attrs``).
    zmin
        The rattler criterion (default: d + 1 for frictionless data, 2 with friction).
    bins, spacing
        The P(f) bins for chi2 and binned fits (as in ``force_distribution``).
    zeros
        ``"drop"`` (default: zero forces left out with a warning, counted as
        ``n_zero``), ``"keep"`` or ``"error"``.
    min_forces
        Snapshots with fewer forces give ``success = False``.
    fix
        Parameters to hold fixed: ``{"q": {"k": 3}}`` per model, or
        ``{"k": 3}`` for every model that has that parameter.
    free_amplitude
        Binned fits only: a free amplitude A on top of the normalized density
        (the paper's convention for the Mueth forms).
    bootstrap
        Parametric-bootstrap replicates (MLE only) for p-values of KS and AD
        and percentile intervals (0: none, p-values NaN).
    confidence
        Probability of the intervals.
    intervals
        ``"auto"`` (default: each model's choice for the sample size, from the coverage study in
        docs/fitting.md), ``"wald"`` or ``"profile"`` (replaced by bootstrap intervals when
        ``bootstrap`` > 0).  Every interval respects the parameter's bounds: a Wald interval that
        would cross one is replaced by the profile-likelihood interval, which ends at the bound
        where the data allow every value up to it.
    n_total
        Binned input: N in E_j = N p_j (default: the P(f)'s ``n_total`` or the sum of the counts).
    seed
        Seed of the subsample search and the bootstrap.
    progress
        Show a progress bar (tqdm).
    mean_one
        Fit the mean-one versions of the models (:func:`granstat.models.mean_one`): the
        parameter ``mean_one_parameter`` (the scale, Mueth's beta, the generalized form's d) fixed
        by <f> = 1, one free parameter fewer, searched only where the mean is finite.  A model
        without such a version gets a failed row that says so.  The table's ``mean`` column is
        each fitted law's implied mean in both modes; ``mean_one`` says which mode ran.
    """
    bins = check_fit_options(method=method, bootstrap=bootstrap, min_forces=min_forces, bins=bins,
                             spacing=spacing, zeros=zeros, intervals=intervals)["bins"]
    for name, flag in (("mean_one", mean_one), ("exclude_walls", exclude_walls),
                       ("exclude_rattlers", exclude_rattlers), ("free_amplitude", free_amplitude),
                       ("progress", progress)):
        if not isinstance(flag, (bool, np.bool_)):  # "no" is a non-empty string: it would read as True
            raise InputError(f"{name} must be True or False, got {shown(flag)}", parameter=name)
    items = resolve_models(models)
    instances = [get_model(m) for m in items]
    _check_fix(fix, instances)
    refused: dict[str, str] = {}
    if mean_one:
        from granstat.models import mean_one as mean_one_version

        converted = []
        for model in instances:
            try:
                converted.append(mean_one_version(model))
            except InputError as error:
                refused[model.name] = f"skipped: {error}"
                converted.append(model)
        instances = converted

    def fix_for(model):
        if not fix:
            return None
        if any(isinstance(v, dict) for v in fix.values()):
            unknown = sorted(set(fix) - {m.name for m in instances})
            if unknown:
                raise InputError(f"fix names model {unknown[0]!r}, which is not being fitted", parameter="fix")
            return fix.get(model.name)
        return {p: v for p, v in fix.items() if p in model.parameters}

    attrs = {"method": method, "bins": bins if np.isscalar(bins) else list(np.asarray(bins)),
             "spacing": spacing, "zeros": zeros, "bootstrap": int(bootstrap), "confidence": confidence,
             "mean_one": bool(mean_one)}
    samples: dict = {}
    binned: dict = {}
    if isinstance(data, xr.Dataset) and _is_distribution(data):
        method_used = "binned"
        if method != "binned":
            warnings.warn("the data is a binned P(f): fitting with method='binned'", stacklevel=2)
        edges, counts, total = _binned_arrays(data)
        binned[0] = (edges, counts, total if n_total is None else n_total)
    elif isinstance(data, xr.Dataset):
        method_used = method
        n = data.granstat.n_snapshots
        if snapshot is None:
            indices = list(range(n))
        elif np.isscalar(snapshot):
            indices = [data.granstat.check_snapshot(snapshot)]
        else:
            indices = [data.granstat.check_snapshot(k) for k in snapshot]
        criteria = {}
        for k in indices:
            if exclude_rattlers:
                samples[k], criteria[k] = _backbone_forces(data, k, exclude_walls, zmin)
            else:
                samples[k] = data.granstat.normalized_forces(k, exclude_walls=exclude_walls)
        attrs.update(source=data.attrs.get("source"), exclude_walls=exclude_walls,
                     exclude_rattlers=bool(exclude_rattlers))
        if exclude_rattlers:
            texts = set(criteria.values())
            attrs["rattler_criterion"] = texts.pop() if len(texts) == 1 else "; ".join(
                f"snapshot {k}: {t}" for k, t in criteria.items())
    elif exclude_rattlers:
        raise InputError("exclude_rattlers needs a contact dataset with particle ids (rattlers are found "
                         "from the contact network), not forces alone", parameter="exclude_rattlers")
    elif isinstance(data, tuple) and len(data) == 2:
        method_used = "binned"
        edges, counts = (_numbers(a, "data") for a in data)
        binned[0] = (edges, counts, n_total)
    else:
        method_used = method
        samples[0] = _numbers(data, "data")
    attrs["method"] = method_used
    jobs = [(k, m) for k in (samples or binned) for m in instances]
    if progress:
        from tqdm import tqdm

        jobs = tqdm(jobs, desc="fit")
    prepared = {}
    results = []
    report_data = {}
    for k, f in samples.items():
        prepared[k] = prepare_sample(f, zeros=zeros)
        sample = prepared[k][0]
        report_data[k] = {"forces": sample, "n_zero": prepared[k][1]}
    for k, (edges, counts, total) in binned.items():
        report_data[k] = {"forces": None, "edges": edges, "counts": counts, "n_total": total}
    for k, model in jobs:
        if model.name in refused:
            result = failed_result(model, method_used, 0, list(model.free_parameters), dict(model.fixed),
                             refused[model.name])
            result.snapshot = k
            result.info["mean_one"] = True
            results.append(result)
            continue
        try:
            result = _fit_one(model, k, samples, binned, prepared, method_used, bins, spacing, zeros, min_forces,
                              fix_for(model), confidence, intervals, seed, bootstrap, instances, free_amplitude)
        except InputError as error:
            if error.parameter in ("fix", "method", "intervals", "confidence", "bootstrap", "bins", "spacing"):
                raise
            result = _error_result(model, method_used, error)
        except Exception as error:  # a model's numerics failing must not lose the other fits
            result = _error_result(model, method_used, error)
        result.snapshot = k
        result.info["mean_one"] = bool(mean_one)
        if mean_one and not result.success:
            result.message += ("; mean-one version: searched only where the mean is finite "
                               "(tail index > 1)") if "mean-one" not in result.message else ""
        results.append(result)
    return FitReport(results, report_data, attrs, model_objects={m.name: m for m in instances})


def _numbers(values, parameter: str) -> np.ndarray:
    """A 1-D float array of plain numbers (forces, edges, counts); an InputError saying what was passed otherwise."""
    if isinstance(values, xr.DataArray):
        raise InputError(f"fit got a DataArray ({values.name or 'unnamed'}): pass the contact dataset itself (each "
                         f"snapshot is then normalized by its own mean), or .values for a plain sample of forces",
                         parameter=parameter)
    if isinstance(values, (str, bytes, dict, set)) or values is None:
        raise InputError(f"fit needs a contact dataset, forces (a 1-D array of numbers) or (edges, counts); "
                         f"got {type(values).__name__}", parameter=parameter)
    try:
        array = np.asarray(values, dtype=np.float64)
    except (TypeError, ValueError, OverflowError):
        raise InputError(f"fit needs numbers; {type(values).__name__} holds something that is not a number",
                         parameter=parameter) from None
    if array.ndim != 1:
        raise InputError(f"fit needs a 1-D array of forces, got {array.ndim} dimension(s)", parameter=parameter)
    return array


def _check_fix(fix, instances) -> None:
    """``fix``: None, {parameter: value} or {model: {parameter: value}}; every name known, every value a number."""
    if fix is None:
        return
    if not isinstance(fix, dict):
        raise InputError(f"fix must be a dict of parameter values, got {fix!r}", parameter="fix")
    nested = [isinstance(v, dict) for v in fix.values()]
    if any(nested) and not all(nested):
        raise InputError("fix is either {parameter: value} or {model: {parameter: value}}, not both",
                         parameter="fix")
    by_model = fix if any(nested) else {None: fix}
    for model_name, values in by_model.items():
        models = [m for m in instances if model_name is None or m.name == model_name]
        known = {p for m in models for p in m.parameters}
        for name, value in values.items():
            if name not in known:
                where = f"model {model_name!r} does not have" if model_name is not None else "no model being fitted has"
                raise InputError(f"fix names parameter {name!r}, which {where} (parameters: "
                                 f"{', '.join(sorted(known)) or 'none'})", parameter="fix")
            if isinstance(value, (bool, np.bool_)) or not isinstance(value, (int, float, np.integer, np.floating)) \
                    or not (abs(value) < 1e308 and np.isfinite(float(value))):
                raise InputError(f"fix[{name!r}] must be a finite number, got {shown(value)}", parameter="fix")


def _backbone_forces(data: xr.Dataset, k: int, exclude_walls: bool, zmin):
    """f = F/<F> of the backbone's contacts of snapshot ``k`` and the rattler criterion's text."""
    from granstat.network import rattler_mask  # the network sits beside fitting, not below it

    _, keep, _, text = rattler_mask(data, k, zmin)
    if exclude_walls:
        keep = keep & ~data.granstat.wall_mask(k)
    forces = data.granstat.normal_forces(k)[keep]
    if forces.size == 0 or not forces.mean() > 0:
        raise InputError(f"snapshot {k}: no backbone contact with a force is left ({text})",
                         parameter="exclude_rattlers")
    return forces / forces.mean(), text


def _error_result(model, method, error):
    free = [p for p in model.parameters if p not in model.fixed]
    return failed_result(model, method, 0, free, dict(model.fixed), f"error: {type(error).__name__}: {error}")


def _fit_one(model, k, samples, binned, prepared, method_used, bins, spacing, zeros, min_forces, fix, confidence,
             intervals, seed, bootstrap, instances, free_amplitude):
    if k in samples:
        sample, n_zero = prepared[k]
        # the sample is checked already (zeros dropped or kept as asked): fit it as it is
        result = fit_sample(model, sample, method=method_used, bins=bins, spacing=spacing, zeros="keep",
                            min_forces=min_forces, fix=fix, confidence=confidence,
                            intervals=intervals, seed=0 if seed is None else seed)
        result.n_zero = n_zero
        if bootstrap and method_used == "mle":
            rng_seed = None if seed is None else [seed, k, instances.index(model)]
            parametric_bootstrap(model, result, int(bootstrap), seed=rng_seed, confidence=confidence)
        return result
    edges, counts, total = binned[k]
    return fit_histogram(model, edges, counts, n_total=total, fix=fix, free_amplitude=free_amplitude,
                         confidence=confidence, intervals=intervals)
