"""``gs.fit``: fit models to every snapshot of a dataset, a sample or a binned P(f).

>>> report = gs.fit(ds, models="all", method="mle")      # doctest: +SKIP
>>> report.table                                          # doctest: +SKIP
"""

from __future__ import annotations

import warnings
from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np
import xarray as xr

from granstat.dataset import (check_snapshot, contact_slice, grains_only as take_grains, n_snapshots, normal_forces,
                              normalized_forces, wall_mask)
from granstat.dataset.bodies import describe as describe_left_out
from granstat.errors import GranstatWarning, InputError, shown
from granstat.fitting.binned import fit_histogram
from granstat.fitting.mle import fit_sample
from granstat.fitting.report import FitReport
from granstat.fitting.result import failed_result
from granstat.fitting.sample import prepare_sample
from granstat.fitting.uncertainty import parametric_bootstrap
from granstat.models import PAPER_MODELS, get as get_model, mean_one as mean_one_version, names as model_names
from granstat.provenance import platform_json
from granstat.stats import check_bins

__all__ = ["fit", "fit_input", "FitInput", "FitOptions", "resolve_models", "check_fit_options", "kept_contacts_text"]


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
    mask=None,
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
    grains_only: bool = True,
) -> FitReport:
    """Fit distribution models to normalized contact forces; returns a :class:`FitReport`.

    Parameters
    ----------
    data
        A contact dataset (every snapshot, or ``snapshot``; the backbone's alone is
        ``gs.network.backbone(ds, zmin)``), a 1-D array of normalized forces, a P(f)
        dataset from :func:`granstat.stats.force_distribution` (a binned fit), or a
        tuple ``(edges, counts)`` of a published histogram (a binned fit).
    models
        ``"all"`` (every registered model), ``"paper"`` (the paper's six), a
        comma-separated string, or a list of names / models.
    method
        ``"mle"`` (unbinned maximum likelihood; the default) or ``"binned"``
        (Poisson likelihood of the histogram counts).
    snapshot
        One snapshot index or a list (default: all) of a contact dataset.  Of all of them, a snapshot with no
        contact left (or only zero forces) gets failed rows that say why ("only 0 forces"); named, it is an
        :class:`~granstat.InputError`.
    exclude_walls
        Leave wall contacts out (forces normalized by the mean of the rest).
    mask
        A contact dataset's contacts to fit: one boolean per contact (along
        ``contact``, True = kept), forces normalized by the mean of the kept ones.
        The backbone (rattlers left out, :func:`granstat.network.backbone`) is the
        dataset to fit for P(f) of the backbone: its ``rattler_criterion`` goes into
        the report's attrs (also ``report.table.attrs``).  A fit that leaves contacts
        out (walls, a mask, a backbone's rattlers) says how many it kept of how many:
        a :class:`~granstat.GranstatWarning`, the table's ``n_total`` next to ``nobs``,
        the report's ``left_out``; a snapshot left with fewer contacts than
        ``min_forces`` or its models' free parameters + 2 is refused, naming the
        option to change (``zmin`` for a backbone).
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
        Show a progress bar (tqdm) over the fits: each (snapshot, model) and each bootstrap refit
        (``granstat fit`` shows it in a terminal, not when piped or in CI; ``--quiet`` hides it).
    mean_one
        Fit the mean-one versions of the models (:func:`granstat.models.mean_one`): the
        parameter ``mean_one_parameter`` (the scale, Mueth's beta, the generalized form's d) fixed
        by <f> = 1, one free parameter fewer, searched only where the mean is finite.  A model
        without such a version gets a failed row that says so.  The table's ``mean`` column is
        each fitted law's implied mean in both modes; ``mean_one`` says which mode ran.
    grains_only
        A contact dataset whose ``particle_role`` names particles that are not
        grains (a piston of spheres): fit the grains' contacts, the body's
        contacts with grains counted as wall contacts (so ``exclude_walls``
        leaves them out too) and the contacts inside the body dropped
        (:func:`granstat.dataset.grains_only`), with a warning; the report's
        attrs say ``left_out_particles``.  ``False`` fits every contact.

    A fit that leaves contacts out (``exclude_walls``, ``mask``, a backbone) warns how
    many of each snapshot's contacts it kept and why (the report's ``left_out``
    attribute), and refuses a snapshot left with fewer contacts than its models bear.
    """
    bins = check_fit_options(method=method, bootstrap=bootstrap, min_forces=min_forces, bins=bins,
                             spacing=spacing, zeros=zeros, intervals=intervals)["bins"]
    for name, flag in (("mean_one", mean_one), ("exclude_walls", exclude_walls),
                       ("grains_only", grains_only), ("free_amplitude", free_amplitude),
                       ("progress", progress)):
        if not isinstance(flag, (bool, np.bool_)):  # "no" is a non-empty string: it would read as True
            raise InputError(f"{name} must be True or False, got {shown(flag)}", parameter=name)
    items = resolve_models(models)
    instances = [get_model(m) for m in items]
    _check_fix(fix, instances)
    refused: dict[str, str] = {}
    if mean_one:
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
            return fix.get(model.name)  # every model name checked by _check_fix
        return {p: v for p, v in fix.items() if p in model.parameters}

    given = fit_input(data, method, snapshot=snapshot, exclude_walls=exclude_walls, mask=mask, n_total=n_total,
                      grains_only=grains_only)
    method_used = given.method
    if given.left_out:  # every fit that leaves contacts out says how many it kept, and refuses too few
        needed = max(len(m.free_parameters) for m in instances) + 2  # k parameters need n > k + 1 (AICc)
        _refuse_small_samples(given, max(min_forces, needed))
        given.attrs["left_out"] = kept_contacts_text(given)
        warnings.warn(given.attrs["left_out"], GranstatWarning, stacklevel=2)
    attrs = {"method": method_used, "bins": bins if np.isscalar(bins) else list(np.asarray(bins)),
             "spacing": spacing, "zeros": zeros, "bootstrap": int(bootstrap), "confidence": confidence,
             "mean_one": bool(mean_one), **given.attrs}
    attrs["platform"] = platform_json()  # where the fit ran (granstat.provenance)
    options = FitOptions(method=method_used, bins=bins, spacing=spacing, min_forces=min_forces,
                         confidence=confidence, intervals=intervals, seed=seed, bootstrap=int(bootstrap),
                         free_amplitude=free_amplitude)
    jobs = [(k, m) for k in (given.samples or given.binned) for m in instances]
    replicates = int(bootstrap) if method_used == "mle" else 0
    bar = None
    if progress:  # one unit per fit: each (snapshot, model) and each of its bootstrap refits
        from tqdm.auto import tqdm  # the progress bar only when asked for

        bar = tqdm(total=len(jobs) * (1 + replicates), desc="fit", unit="fit", mininterval=0.5)
    prepared = {}
    results = []
    report_data = {}
    for k, f in given.samples.items():
        prepared[k] = prepare_sample(f, zeros=zeros)
        sample = prepared[k][0]
        report_data[k] = {"forces": sample, "n_zero": prepared[k][1], "n_contacts": given.contacts.get(k, f.size),
                          **given.labels.get(k, {})}
    for k, (edges, counts, total) in given.binned.items():
        report_data[k] = {"forces": None, "edges": edges, "counts": counts, "n_total": total}
    for k, model in jobs:
        if bar is not None:
            bar.set_description(f"fit snapshot {k}: {model.name}", refresh=False)
            bar_start = bar.n
        if model.name in refused:
            result = failed_result(model, method_used, 0, list(model.free_parameters), dict(model.fixed),
                             refused[model.name])
            result.snapshot = k
            result.info["mean_one"] = True
            results.append(result)
            continue
        try:
            result = _fit_one(model, instances.index(model), k, prepared.get(k), given.binned.get(k),
                              fix_for(model), options,
                              on_replicate=None if bar is None else (lambda: bar.update(1)))
        except InputError as error:
            if error.parameter in ("fix", "method", "intervals", "confidence", "bootstrap", "bins", "spacing"):
                if bar is not None:
                    bar.close()
                raise
            result = _error_result(model, method_used, error)
        except Exception as error:  # a model's numerics failing must not lose the other fits
            result = _error_result(model, method_used, error)
        if bar is not None:  # the fit and its replicates, also those a failed fit never ran
            bar.update(bar_start + 1 + replicates - bar.n)
        result.snapshot = k
        result.info["mean_one"] = bool(mean_one)
        if mean_one and not result.success:
            result.message += ("; mean-one version: searched only where the mean is finite "
                               "(tail index > 1)") if "mean-one" not in result.message else ""
        results.append(result)
    if bar is not None:
        bar.close()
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
    unknown = sorted(set(by_model) - {None} - {m.name for m in instances})
    if unknown:
        raise InputError(f"fix names model {unknown[0]!r}, which is not being fitted", parameter="fix")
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


@dataclass
class FitInput:
    """What :func:`fit` was given, as one of its two kinds of work: samples or histograms."""

    #: the method that runs: the one asked for, or ``"binned"`` for a histogram
    method: str
    #: snapshot -> normalized forces f (an unbinned sample)
    samples: dict[int, np.ndarray] = field(default_factory=dict)
    #: snapshot -> (bin edges, counts, N of E_j = N p_j)
    binned: dict[int, tuple] = field(default_factory=dict)
    #: what the report's attrs add about the input
    attrs: dict = field(default_factory=dict)
    #: snapshot -> its contacts before any was left out (the table's ``n_total``)
    contacts: dict[int, int] = field(default_factory=dict)
    #: snapshot -> its ``applied_load`` and ``timestep``, where the dataset has them
    labels: dict[int, dict] = field(default_factory=dict)
    #: snapshot -> what was left out of it ("rattlers with zmin = 3", "wall contacts", ...); empty: nothing
    left_out: dict[int, str] = field(default_factory=dict)


def fit_input(data, method: str, *, snapshot=None, exclude_walls: bool = False, mask=None,
              n_total: float | None = None, grains_only: bool = True) -> FitInput:
    """:func:`fit`'s four kinds of input, told apart in one place.

    A P(f) dataset (``bin`` dimension, counts or densities) and a tuple
    ``(edges, counts)`` are binned fits; a contact dataset gives each selected
    snapshot's normalized forces (walls left out with ``exclude_walls``, only the
    contacts of ``mask`` with one; the grains alone with ``grains_only``, a body's
    contacts with grains counted as wall contacts); anything else is a sample of
    normalized forces.
    """
    if mask is not None and not (isinstance(data, xr.Dataset) and not _is_distribution(data)):
        raise InputError("mask selects contacts of a contact dataset, not of forces alone or a histogram",
                         parameter="mask")
    if isinstance(data, xr.Dataset) and _is_distribution(data):
        if method != "binned":
            warnings.warn("the data is a binned P(f): fitting with method='binned'", stacklevel=3)
        edges, counts, total = _binned_arrays(data)
        return FitInput("binned", binned={0: (edges, counts, total if n_total is None else n_total)})
    if isinstance(data, xr.Dataset):
        attrs = {}
        if grains_only:
            given_contacts = int(data.sizes.get("contact", 0))
            data, record = take_grains(data)
            if mask is not None and int(data.sizes.get("contact", 0)) != given_contacts:
                raise InputError("mask selects contacts of the dataset as given, and grains_only dropped the "
                                 "contacts inside a body: pass grains_only=False with this mask, or a mask of "
                                 "gs.dataset.grains_only(ds)[0]", parameter="mask")
            if record is not None:
                warnings.warn(f"fit: {describe_left_out(record)}", GranstatWarning, stacklevel=3)
                attrs["left_out_particles"] = record["left_out_particles"]
        n = n_snapshots(data)
        if snapshot is None:
            indices = list(range(n))
        elif np.isscalar(snapshot):
            indices = [check_snapshot(data, snapshot)]
        else:
            indices = [check_snapshot(data, k) for k in snapshot]
        keep = _contact_mask(data, mask)
        is_backbone = "rattler_criterion" in data.attrs  # a backbone from gs.network.backbone
        given = FitInput(method, attrs={**attrs, "source": data.attrs.get("source"), "exclude_walls": exclude_walls,
                                        "exclude_rattlers": is_backbone, "mask": keep is not None})
        if is_backbone:
            given.attrs["rattler_criterion"] = data.attrs["rattler_criterion"]
        for k in indices:
            part = None if keep is None else keep[contact_slice(data, k)]
            try:
                given.samples[k] = normalized_forces(data, k, exclude_walls=exclude_walls, mask=part)
            except InputError:
                if snapshot is None and not is_backbone:
                    # every snapshot asked for: one with no contact (or only zero forces) is its own failed rows,
                    # "only 0 forces" or "all forces are equal (0)", and the others are fitted
                    given.samples[k] = _unnormalized(data, k, exclude_walls, part)
                    given.contacts[k] = _contacts_before(data, k)
                    given.labels[k] = _labels(data, k)
                    continue
                if not is_backbone:
                    raise
                raise InputError(f"snapshot {k}: no backbone contact with a force is left "
                                 f"({data.attrs['rattler_criterion']}); use a lower zmin, or fit the "
                                 f"whole dataset (without exclude_rattlers)", parameter="zmin") from None
            given.contacts[k] = _contacts_before(data, k)
            given.labels[k] = _labels(data, k)
            if is_backbone or exclude_walls or keep is not None:
                given.left_out[k] = _left_out_reason(data, k, exclude_walls, keep is not None)
        return given
    if isinstance(data, tuple) and len(data) == 2:
        edges, counts = (_numbers(a, "data") for a in data)
        return FitInput("binned", binned={0: (edges, counts, n_total)})
    return FitInput(method, samples={0: _numbers(data, "data")})


def _labels(data: xr.Dataset, k: int) -> dict:
    """Snapshot ``k``'s applied load and timestep, where the dataset has them (the fit table's labels)."""
    return {name: data[name].values[k].item() for name in ("applied_load", "timestep")
            if name in data and data[name].dims == ("snapshot",)}


def _unnormalized(data: xr.Dataset, k: int, exclude_walls: bool, part) -> np.ndarray:
    """The forces (N) of a snapshot that cannot be normalized: none, or only zeros (the fit says why per model)."""
    forces = normal_forces(data, k)
    if part is not None:
        forces = forces[part]
    if exclude_walls:
        walls = wall_mask(data, k)
        forces = forces[~(walls if part is None else walls[part])]
    return np.asarray(forces, dtype=np.float64)


def _contacts_before(data: xr.Dataset, k: int) -> int:
    """Snapshot ``k``'s contacts before any was left out: a backbone's (:func:`granstat.network.backbone`)
    ``contact_count_with_rattlers``, else the snapshot's contacts."""
    if "contact_count_with_rattlers" in data:
        return int(data["contact_count_with_rattlers"].values[k])
    sl = contact_slice(data, k)
    return sl.stop - sl.start


def _left_out_reason(data: xr.Dataset, k: int, exclude_walls: bool, masked: bool) -> str:
    """What a fit left out of snapshot ``k``: "rattlers with zmin = 3", "wall contacts", "the contacts
    outside mask" or several of them."""
    parts = []
    if "rattler_criterion" in data.attrs:
        parts.append(f"rattlers with zmin = {int(data['rattler_zmin'].values[k])}" if "rattler_zmin" in data
                     else f"rattlers ({data.attrs['rattler_criterion']})")
    if exclude_walls:
        parts.append("wall contacts")
    if masked:
        parts.append("the contacts outside mask")
    return " and ".join(parts)


def kept_contacts_text(given: FitInput) -> str:
    """"snapshot 0: kept 50 of 1850 contacts (2.7 %): left out rattlers with zmin = 3" for each snapshot
    of a fit that left contacts out (the warning of :func:`fit`, the report's ``left_out`` attribute)."""
    parts = []
    for k, reason in given.left_out.items():
        kept, total = given.samples[k].size, given.contacts[k]
        share = 100.0 * kept / total if total else 0.0
        parts.append(f"snapshot {k}: kept {kept} of {total} contacts ({share:.3g} %): left out {reason}")
    if len(parts) > 4:  # many snapshots: the extremes, not a wall of text
        shares = [given.samples[k].size / max(given.contacts[k], 1) for k in given.left_out]
        low, high = int(np.argmin(shares)), int(np.argmax(shares))
        parts = [f"{len(parts)} snapshots; fewest kept: {parts[low]}; most kept: {parts[high]}"]
    return "; ".join(parts)


def _refuse_small_samples(given: FitInput, needed: int) -> None:
    """Refuse a fit whose exclusions leave a snapshot fewer contacts than its models can bear: ``needed``,
    the larger of ``min_forces`` and the most free parameters of a model plus two."""
    backbone = bool(given.attrs.get("exclude_rattlers"))
    for k, reason in given.left_out.items():
        kept = given.samples[k].size
        if kept >= needed:
            continue
        change = []
        if backbone:
            change.append("a lower zmin")
        if given.attrs.get("exclude_walls"):
            change.append("exclude_walls=False")
        if given.attrs.get("mask"):
            change.append("a mask that keeps more contacts")
        raise InputError(
            f"snapshot {k}: leaving out {reason} keeps {kept} of {given.contacts[k]} contacts, fewer than the "
            f"{needed} its models need (min_forces, or the free parameters + 2); use {' or '.join(change)}"
            + (", or fit the whole dataset (without exclude_rattlers)" if backbone else ""),
            parameter="zmin" if backbone else "exclude_walls" if given.attrs.get("exclude_walls") else "mask")


def _contact_mask(data: xr.Dataset, mask) -> np.ndarray | None:
    """``mask`` as one boolean per contact of ``data`` (None: every contact), or an InputError."""
    if mask is None:
        return None
    if isinstance(mask, xr.DataArray) and mask.dims != ("contact",):
        raise InputError(f"mask must lie along 'contact', got dims {mask.dims}", parameter="mask")
    keep = np.asarray(mask)
    if keep.dtype != bool or keep.shape != (int(data.sizes.get("contact", 0)),):
        raise InputError(f"mask must be one boolean per contact ({int(data.sizes.get('contact', 0))}), got "
                         f"{keep.dtype} of shape {keep.shape}", parameter="mask")
    return keep


@dataclass(frozen=True)
class FitOptions:
    """What every (snapshot, model) fit of one :func:`fit` call shares (its arguments, checked)."""

    method: str
    bins: int | np.ndarray
    spacing: str
    min_forces: int
    confidence: float
    intervals: str
    seed: int | None
    bootstrap: int
    free_amplitude: bool


def _error_result(model, method, error):
    free = [p for p in model.parameters if p not in model.fixed]
    return failed_result(model, method, 0, free, dict(model.fixed), f"error: {type(error).__name__}: {error}")


def _fit_one(model, model_index: int, k: int, prepared: tuple | None, binned: tuple | None, fix,
             options: FitOptions, on_replicate=None):
    """One model on snapshot ``k``: its checked sample ``prepared`` (sample, zeros dropped), else its
    histogram ``binned`` (edges, counts, N); ``on_replicate`` is called after each bootstrap replicate."""
    if prepared is not None:
        sample, n_zero = prepared
        # the sample is checked already (zeros dropped or kept as asked): fit it as it is
        result = fit_sample(model, sample, method=options.method, bins=options.bins, spacing=options.spacing,
                            zeros="keep", min_forces=options.min_forces, fix=fix, confidence=options.confidence,
                            intervals=options.intervals, seed=0 if options.seed is None else options.seed)
        result.n_zero = n_zero
        if options.bootstrap and options.method == "mle":
            rng_seed = None if options.seed is None else [options.seed, k, model_index]
            parametric_bootstrap(model, result, options.bootstrap, seed=rng_seed, confidence=options.confidence,
                                 on_replicate=on_replicate)
        return result
    edges, counts, total = binned
    return fit_histogram(model, edges, counts, n_total=total, fix=fix, free_amplitude=options.free_amplitude,
                         confidence=options.confidence, intervals=options.intervals)
