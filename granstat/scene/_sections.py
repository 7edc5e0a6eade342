"""The ``[run]``, ``[fit]``, ``[network]`` and ``[output]`` tables of a scene, read into their specs.

Each reader checks its table's keys and their types and values, and raises
:class:`~granstat.InputError` naming the scene file, the line and the key
(through :class:`~granstat.scene._checks.Checker`).  The keys are documented
in :mod:`granstat.scene` and ``docs/scenes.md``.
"""

from __future__ import annotations

import dataclasses
import inspect
import os
from typing import Any

from granstat import models
from granstat.errors import InputError
from granstat.fitting import fit
from granstat.fitting.api import check_fit_options
from granstat.network.fields import KERNELS
from granstat.plot import MAX_DPI, MIN_DPI
from granstat.plot.style import STYLES, check_style
from granstat.scene._checks import Checker, resolve_path

__all__ = ["RUN_KEYS", "TABLE_FORMATS", "FIGURE_FORMATS", "FIGURE_KEYS", "FIT_METHODS", "POOL_NORMALIZATIONS",
           "FitSpec", "NetworkSpec", "OutputSpec", "RunSpec", "read_run", "read_fit", "read_network", "read_output"]

RUN_KEYS = ("scheduler", "workers", "threads_per_worker", "processes")
TABLE_FORMATS = ("csv", "netcdf")
FIGURE_FORMATS = ("png", "pdf", "svg")
FIGURE_KEYS = ("format", "style")
FIT_METHODS = ("mle", "binned")
POOL_NORMALIZATIONS = ("member", "pooled")


@dataclasses.dataclass(frozen=True)
class FitSpec:
    models: Any = "all"
    method: str = "mle"
    options: dict[str, Any] = dataclasses.field(default_factory=dict)
    pool: tuple[str, ...] = ()  # swept coordinates whose members are also fitted pooled
    pool_normalize: str = "member"  # "member": each member by its own mean (the paper); "pooled": raw forces
    mean_one: bool = False  # fit the mean-one versions of the models (gs.fit(..., mean_one=True))


@dataclasses.dataclass(frozen=True)
class NetworkSpec:
    """``[network]``: the contact-network summary of each member (``granstat.network.summary``) and its roses."""

    zmin: int | None = None
    roses: bool = True
    bins: int = 18
    threshold: float = 1.0
    chains: bool = False  # Peters' force chains (granstat.network.force_chains) + their figure
    fields: tuple | None = None  # (kernel, width in diameters): coarse-grained stress map and depth profile


@dataclasses.dataclass(frozen=True)
class OutputSpec:
    dir: str
    dataset: bool = True
    table: tuple[str, ...] = TABLE_FORMATS
    figures: str | None = "png"
    dpi: int = 150
    networks: bool = False
    figure_style: str | None = None  # a style name, or the absolute path of a .mplstyle file


@dataclasses.dataclass(frozen=True)
class RunSpec:
    scheduler: str | None = None
    workers: int | None = None
    threads_per_worker: int = 1
    processes: bool = True


def read_run(check: Checker, values: dict[str, tuple]) -> RunSpec:
    def get(key, types, default, what):
        if key not in values:
            return default
        table, path = values[key]
        return check.typed(table, path, key, types, default, what)

    scheduler = get("scheduler", str, None, "a string: 'serial', 'local' or an address like 'tcp://host:8786'")
    workers = get("workers", int, None, "a whole number")
    if workers is not None and workers < 1:
        table, path = values["workers"]
        raise check.error("must be at least 1", path + ("workers",))
    threads = get("threads_per_worker", int, 1, "a whole number")
    if threads < 1:
        table, path = values["threads_per_worker"]
        raise check.error("must be at least 1", path + ("threads_per_worker",))
    processes = get("processes", bool, True, "true or false")
    return RunSpec(scheduler=scheduler, workers=workers, threads_per_worker=threads, processes=processes)


def read_fit(check: Checker, table) -> FitSpec:
    path = ("fit",)
    check.table(table, path, ("models", "method", "options", "pool", "pool_normalize", "mean_one",
                              "exclude_rattlers", "zmin"))
    models = table.get("models", "all")
    if isinstance(models, str):
        names = None if models == "all" else [m.strip() for m in models.split(",") if m.strip()]
    elif isinstance(models, list) and models and all(isinstance(m, str) for m in models):
        names = list(models)
    else:
        raise check.error("must be \"all\", a name, or a list of model names", path + ("models",))
    if names is not None:
        known = _model_names()
        if known is not None:
            for name in names:
                if name not in known:
                    raise check.error(f"unknown model {name!r}; the models are: {', '.join(known)}", path + ("models",),
                                      parameter="models")
    method = check.typed(table, path, "method", str, "mle", "a string")
    if method not in FIT_METHODS:
        raise check.error(f"must be one of {', '.join(FIT_METHODS)}, got {method!r}", path + ("method",))
    options = table.get("options", {})
    if not isinstance(options, dict):
        raise check.error("must be a table of keyword arguments of granstat.fitting", path + ("options",))
    for key in ("models", "method", "exclude_rattlers", "zmin"):
        if key in options and key in table:
            raise check.error(f"give {key} as [fit] {key} or in [fit.options], not both", path + ("options", key))
    for key in ("models", "method", "mean_one"):
        if key in options:
            raise check.error(f"give {key} as [fit] {key}, not in [fit.options]", path + ("options", key))
    options = dict(options)
    if "exclude_rattlers" in table:  # fit the backbone only (granstat.network's rattlers)
        options["exclude_rattlers"] = check.typed(table, path, "exclude_rattlers", bool, False, "true or false")
    if "zmin" in table:
        zmin = check.typed(table, path, "zmin", int, None, "a whole number")
        if zmin < 0:
            raise check.error("must be >= 0", path + ("zmin",))
        options["zmin"] = zmin
    accepted = _fit_options()
    if accepted is not None:
        for key in options:
            if key not in accepted:
                raise check.error(f"granstat.fitting has no option {key!r}; its options are: {', '.join(accepted)}",
                                  path + ("options", key), parameter=key)
    try:
        check_fit_options(method=method, **options)
    except InputError as error:
        where = path + ("options", error.parameter) if error.parameter in options else path + ("options",)
        raise check.error(error.message, where, parameter=error.parameter) from None
    pool = table.get("pool", [])
    if isinstance(pool, str):
        pool = [pool]
    if not isinstance(pool, list) or not all(isinstance(p, str) for p in pool):
        raise check.error("must be a list of swept option names, e.g. [\"seed\"]", path + ("pool",))
    pool_normalize = check.typed(table, path, "pool_normalize", str, "member", "a string")
    if pool_normalize not in POOL_NORMALIZATIONS:
        raise check.error(f"must be one of {', '.join(POOL_NORMALIZATIONS)}, got {pool_normalize!r}",
                          path + ("pool_normalize",))
    mean_one = check.typed(table, path, "mean_one", bool, False, "true or false")
    return FitSpec(models=models if names is None else names, method=method, options=dict(options),
                   pool=tuple(pool), pool_normalize=pool_normalize, mean_one=mean_one)


def read_network(check: Checker, table) -> NetworkSpec:
    path = ("network",)
    check.table(table, path, ("zmin", "roses", "bins", "threshold", "chains", "fields"))
    zmin = check.typed(table, path, "zmin", int, None, "a whole number")
    if zmin is not None and zmin < 0:
        raise check.error("must be >= 0", path + ("zmin",))
    roses = check.typed(table, path, "roses", bool, True, "true or false")
    bins = check.typed(table, path, "bins", int, 18, "a whole number")
    if bins < 1:
        raise check.error("must be >= 1", path + ("bins",))
    threshold = check.typed(table, path, "threshold", (int, float), 1.0, "a number")
    if not threshold >= 0:
        raise check.error("must be >= 0", path + ("threshold",))
    chains = check.typed(table, path, "chains", bool, False, "true or false")
    fields = None
    if "fields" in table:
        fields = _read_fields(check, table["fields"], path + ("fields",))
    return NetworkSpec(zmin=zmin, roses=roses, bins=bins, threshold=float(threshold), chains=chains, fields=fields)


def _read_fields(check: Checker, table, path) -> tuple | None:
    """``fields = {kernel = "gaussian", width = 2}`` (width in mean diameters, > 0), or ``false``."""
    if table is False:
        return None
    if table is True:
        table = {}
    check.table(table, path, ("kernel", "width"))

    kernel = check.typed(table, path, "kernel", str, "gaussian", "a kernel name")
    if kernel not in KERNELS:
        raise check.error(f"unknown kernel {kernel!r}; the kernels are: {', '.join(KERNELS)}", path + ("kernel",))
    width = check.typed(table, path, "width", (int, float), 2.0, "a number (mean particle diameters)")
    if not width > 0:
        raise check.error(f"must be > 0 (mean particle diameters), got {width!r}", path + ("width",))
    return (kernel, float(width))


def _fit_options() -> list[str]:
    """The keys of [fit.options]: granstat.fit's keywords, and the scene's backbone keys (its ``fit_report``)."""
    parameters = inspect.signature(fit).parameters
    return [n for n, p in parameters.items() if p.kind == p.KEYWORD_ONLY and n not in ("models", "method", "mask")
            ] + ["exclude_rattlers", "zmin"]


def _model_names() -> list[str]:
    return list(models.names())


def read_output(check: Checker, table, base: str, has_fit: bool) -> OutputSpec:
    path = ("output",)
    check.table(table, path, ("dir", "dataset", "table", "figures", "dpi", "networks"))
    folder = check.typed(table, path, "dir", str, "results", "a folder name")
    if not folder:
        raise check.error("must not be empty", path + ("dir",))
    dataset = check.typed(table, path, "dataset", bool, True, "true or false")
    formats = table.get("table", list(TABLE_FORMATS) if has_fit else [])
    if isinstance(formats, str):
        formats = [formats]
    if not isinstance(formats, list) or not all(isinstance(f, str) for f in formats):
        raise check.error("must be a list of formats (\"csv\", \"netcdf\")", path + ("table",))
    for fmt in formats:
        if fmt not in TABLE_FORMATS:
            raise check.error(f"unknown table format {fmt!r}; use {', '.join(TABLE_FORMATS)}", path + ("table",))
    if formats and not has_fit:
        raise check.error("the goodness-of-fit table needs a [fit] table", path + ("table",))
    figures = table.get("figures", "png" if has_fit else False)
    figure_style = None
    if isinstance(figures, dict):  # figures = { format = "pdf", style = "paper" } or [output.figures]
        fpath = path + ("figures",)
        check.table(figures, fpath, FIGURE_KEYS)
        figure_style = _read_figure_style(check, figures, fpath, base)
        figures = check.typed(figures, fpath, "format", str, "png", "one of " + ", ".join(FIGURE_FORMATS))
        if figures not in FIGURE_FORMATS:
            raise check.error(f"must be one of {', '.join(FIGURE_FORMATS)}, got {figures!r}", fpath + ("format",))
    if figures is True:
        figures = "png"
    if figures is False:
        figures = None
    if figures is not None:
        if not isinstance(figures, str) or figures not in FIGURE_FORMATS:
            raise check.error(f"must be true, false, one of {', '.join(FIGURE_FORMATS)} or a table with the keys "
                              f"{', '.join(FIGURE_KEYS)}", path + ("figures",))
        if not has_fit:
            raise check.error("figures show the fits: they need a [fit] table", path + ("figures",))
    dpi = check.typed(table, path, "dpi", int, 150, "a whole number")

    if dpi < MIN_DPI or dpi > MAX_DPI:
        raise check.error(f"must be between {MIN_DPI} and {MAX_DPI}, got {dpi}", path + ("dpi",))
    resolved = resolve_path(folder, base)
    if os.path.exists(resolved) and not os.path.isdir(resolved):
        raise check.error(f"{resolved} is a file, not a folder", path + ("dir",))
    networks = check.typed(table, path, "networks", bool, False, "true or false")
    return OutputSpec(dir=resolve_path(folder, base), dataset=dataset, table=tuple(dict.fromkeys(formats)),
                      figures=figures, dpi=dpi, networks=networks, figure_style=figure_style)


def _read_figure_style(check: Checker, table: dict, path: tuple, base: str) -> str | None:
    """``style``: a granstat or matplotlib style name, or a .mplstyle file (relative to the scene file)."""
    if "style" not in table:
        return None
    style = table["style"]
    if not isinstance(style, str) or not style:
        raise check.error(f"must be a style name or a .mplstyle file, got {style!r}", path + ("style",))

    if style not in STYLES and (style.endswith(".mplstyle") or os.path.sep in style):
        style = resolve_path(style, base)
        if not os.path.isfile(style):
            raise check.error(f"no such style file {style}", path + ("style",))
    try:
        check_style(style)
    except InputError as error:
        raise check.error(error.message, path + ("style",)) from None
    return style
