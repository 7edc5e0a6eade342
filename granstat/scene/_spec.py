"""Reading and validating a scene file into a :class:`Scene` of sweep members.

Everything that can be checked before any work starts is checked here: the
tables and keys, their types, the source and its option names, the sweep
lengths, the fit models and method, and every member's source options (by
constructing the source, which validates them).  Each refusal is an
:class:`~granstat.InputError` naming the file, the line and the key.
"""

from __future__ import annotations

import dataclasses
import importlib
import inspect
import itertools
import os
import re
from typing import Any

from granstat.errors import InputError
from granstat.scene._post import read_post
from granstat.scene._toml import LineMap, parse

__all__ = ["Scene", "Member", "FitSpec", "NetworkSpec", "OutputSpec", "RunSpec", "read_scene", "FILE_OPTIONS"]

#: Source options that name files: relative values are taken from the scene
#: file's folder and the files' contents enter the step hash.
FILE_OPTIONS = ("path", "calibration", "atoms")
#: A source adds its own in a ``file_options`` class attribute; such an option
#: names a file unless its value is one of the source's ``option_keywords[key]``
#: (the ``dem`` source's ``initial`` is a file, or "lattice" / "poured").


def is_file_option(cls, key: str, value) -> bool:
    """Whether option ``key = value`` of source ``cls`` names a file (resolved, hashed by content)."""
    if key in FILE_OPTIONS:
        return True
    if key not in getattr(cls, "file_options", ()) or not isinstance(value, str):
        return False
    return value not in getattr(cls, "option_keywords", {}).get(key, ())
#: Source options that take a list themselves (interfaces.md: ``loads``); a
#: source adds its own in a ``list_options`` class attribute.  Options whose
#: default is a list or whose annotation names a sequence count too.
LIST_OPTIONS = ("loads",)
TABLES = ("scene", "source", "sweep", "run", "fit", "network", "output", "post")
RUN_KEYS = ("scheduler", "workers", "threads_per_worker", "processes")
TABLE_FORMATS = ("csv", "netcdf")
FIGURE_FORMATS = ("png", "pdf", "svg")
FIGURE_KEYS = ("format", "style")
FIT_METHODS = ("mle", "binned")
POOL_NORMALIZATIONS = ("member", "pooled")
_LABEL_SAFE = re.compile(r"[^A-Za-z0-9.+=-]+")


@dataclasses.dataclass(frozen=True)
class Member:
    """One member of a sweep: its label, the source options and the values that vary."""

    label: str
    options: dict[str, Any]  # every source option given (path included, resolved)
    coords: dict[str, Any]  # the options (and case label) that distinguish members, scalars only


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


@dataclasses.dataclass
class Scene:
    """A validated scene: the source, its sweep members, the fit and the outputs."""

    file: str | None
    name: str
    description: str
    source_name: str
    source_class: type
    members: list[Member]
    swept: list[str]  # the coordinate names that vary between members, in order
    fit: FitSpec | None
    output: OutputSpec
    run: RunSpec
    lines: LineMap
    varying_case_keys: tuple[str, ...] = ()
    network: NetworkSpec | None = None
    post: tuple = ()  # the [[post]] scripts (granstat.scene._post.PostSpec), run after every other step

    @property
    def resumable(self) -> bool:
        """Whether the source yields its snapshots step by step (see :mod:`granstat.scene`)."""
        return _steps_option(self.source_class) is not None

    @property
    def steps_option(self) -> str | None:
        return _steps_option(self.source_class)


def _steps_option(cls) -> str | None:
    option = getattr(cls, "steps_option", None)
    if isinstance(option, str) and callable(getattr(cls, "iter_steps", None)):
        return option
    return None


class _Checker:
    """Raises :class:`InputError` with the file and the line of a key path."""

    def __init__(self, file: str | None, lines: LineMap) -> None:
        self.file = file
        self.lines = lines

    def error(self, message: str, path: tuple, *, parameter: str | None = None) -> InputError:
        key = ".".join(str(p) if not isinstance(p, int) else f"[{p}]" for p in path).replace(".[", "[")
        return InputError(
            f"{key}: {message}" if key else message,
            file=self.file,
            line=self.lines.line(path),
            parameter=parameter,
        )

    def table(self, data: dict, path: tuple, allowed: tuple[str, ...] | None) -> None:
        if not isinstance(data, dict):
            raise self.error("must be a table", path)
        if allowed is None:
            return
        for key in data:
            if key not in allowed:
                raise self.error(f"unknown key; the keys of [{'.'.join(map(str, path))}] are: {', '.join(allowed)}", path + (key,))

    def typed(self, data: dict, path: tuple, key: str, types, default, what: str):
        if key not in data:
            return default
        value = data[key]
        if isinstance(value, bool) and bool not in _as_tuple(types):
            raise self.error(f"must be {what}, got {value!r}", path + (key,))
        if not isinstance(value, types):
            raise self.error(f"must be {what}, got {type(value).__name__} {value!r}", path + (key,))
        return value


def _as_tuple(types):
    return types if isinstance(types, tuple) else (types,)


def resolve_source_class(name: str):
    """A registered source name, or ``"package.module:Class"`` for an unregistered class."""
    from granstat import sources

    if ":" in name:
        module_name, _, attribute = name.partition(":")
        if not module_name.strip() or not attribute.strip() or module_name.startswith("."):
            raise InputError(f"a plugin source is 'package.module:Class'; got {name!r}", parameter="source")
        try:
            module = importlib.import_module(module_name)
        except (ImportError, ValueError) as error:
            raise InputError(f"cannot import {module_name!r} ({error})", parameter="source") from None
        cls = getattr(module, attribute, None)
        if cls is None:
            raise InputError(f"module {module_name!r} has no {attribute!r}", parameter="source")
        return sources.get_source(cls)
    return sources.get_source(name)


def expects_list(cls, option: str) -> bool:
    """Whether a source option takes a list itself (then a list of lists is a sweep)."""
    if option == _steps_option(cls) or option in LIST_OPTIONS or option in getattr(cls, "list_options", ()):
        return True
    try:
        parameter = inspect.signature(cls.__init__).parameters.get(option)
    except (TypeError, ValueError):
        return False
    if parameter is None:
        return False
    if isinstance(parameter.default, (list, tuple)):
        return True
    annotation = parameter.annotation
    text = annotation if isinstance(annotation, str) else getattr(annotation, "__name__", repr(annotation))
    if annotation is inspect.Parameter.empty:
        return False
    return bool(re.search(r"\b(list|List|Sequence|tuple|Tuple|Iterable|Collection)\b", str(text)))


def _is_sweep(cls, option: str, value) -> bool:
    if not isinstance(value, list):
        return False
    if expects_list(cls, option):
        return bool(value) and all(isinstance(v, list) for v in value)
    return True


def _format_value(value) -> str:
    if isinstance(value, float) and value.is_integer():
        value = int(value)
    return _LABEL_SAFE.sub("-", str(value)).strip("-") or "x"


def _resolve_path(value, base: str):
    if isinstance(value, str) and value and not os.path.isabs(value):
        return os.path.normpath(os.path.join(base, value))
    return value


def read_scene(path: str | os.PathLike | None = None, *, text: str | None = None, base_dir: str | None = None) -> Scene:
    """Read and validate a scene file (or ``text``); see :mod:`granstat.scene` for the keys."""
    file = None if path is None else os.fspath(path)
    if text is None:
        if file is None:
            raise InputError("read_scene needs a path or text")
        if not os.path.exists(file):
            raise InputError("no such scene file", file=file)
        from granstat.sources.reading import reading

        with reading(file), open(file, encoding="utf-8") as handle:
            text = handle.read()
    data, lines = parse(text, file)
    check = _Checker(file, lines)
    base = base_dir or (os.path.dirname(os.path.abspath(file)) if file else os.getcwd())

    for key in data:
        if key not in TABLES:
            raise check.error(f"unknown table; a scene has the tables {', '.join('[' + t + ']' for t in TABLES)}", (key,))

    # [scene]
    scene_table = data.get("scene", {})
    check.table(scene_table, ("scene",), ("name", "description"))
    default_name = os.path.splitext(os.path.basename(file))[0] if file else "scene"
    name = check.typed(scene_table, ("scene",), "name", str, default_name, "a string")
    description = check.typed(scene_table, ("scene",), "description", str, "", "a string")

    # [source]
    if "source" not in data:
        raise InputError("a scene needs a [source] table with at least name = ...", file=file, line=1)
    source = data["source"]
    check.table(source, ("source",), None)
    if "name" not in source:
        raise check.error("missing key 'name' (a source name, e.g. \"dem\" or \"csv\")", ("source",))
    source_name = source["name"]
    if not isinstance(source_name, str):
        raise check.error("must be a string", ("source", "name"))
    try:
        cls = resolve_source_class(source_name)
    except InputError as error:
        raise check.error(error.message, ("source", "name"), parameter="name") from None
    accepted = set(cls.option_names())
    if cls.requires_path:
        accepted.add("path")

    def check_option_names(table: dict, path: tuple) -> None:
        for key in table:
            if key not in accepted:
                raise check.error(
                    f"source {cls.name or source_name!r} has no option {key!r}; its options are: "
                    f"{', '.join(sorted(accepted)) or 'none'}",
                    path + (key,),
                    parameter=key,
                )

    base_options = {k: v for k, v in source.items() if k not in ("name", "case")}
    check_option_names(base_options, ("source",))
    cases = source.get("case", [{}])
    if not isinstance(cases, list) or not cases or not all(isinstance(c, dict) for c in cases):
        raise check.error("must be an array of tables ([[source.case]]), at least one", ("source", "case"))
    for index, case in enumerate(cases):
        options = {k: v for k, v in case.items() if k != "label"}
        check_option_names(options, ("source", "case", index))
        if "label" in case and not isinstance(case["label"], str):
            raise check.error("must be a string", ("source", "case", index, "label"))

    # [sweep] and [run]
    sweep = data.get("sweep", {})
    check.table(sweep, ("sweep",), None)
    run_table = data.get("run", {})
    check.table(run_table, ("run",), RUN_KEYS)
    mode = check.typed(sweep, ("sweep",), "mode", str, "product", "a string")
    if mode not in ("product", "zip"):
        raise check.error(f"must be 'product' or 'zip', got {mode!r}", ("sweep", "mode"))
    run_values: dict[str, tuple] = {}
    for key in RUN_KEYS:
        if key in sweep and key in run_table:
            raise check.error(f"given in both [sweep] and [run]; keep one", ("sweep", key))
        if key in sweep:
            run_values[key] = (sweep, ("sweep",))
        elif key in run_table:
            run_values[key] = (run_table, ("run",))
    run_spec = _read_run(check, run_values)
    explicit_axes = {k: v for k, v in sweep.items() if k not in ("mode",) + RUN_KEYS}
    check_option_names(explicit_axes, ("sweep",))
    for key, value in explicit_axes.items():
        if not isinstance(value, list) or not value:
            raise check.error("a sweep axis must be a non-empty list of values", ("sweep", key))
        if key in base_options:
            raise check.error(f"also given in [source] (line {lines.line(('source', key))}); keep one", ("sweep", key))

    # members: cases x sweep axes
    members_raw: list[tuple[dict, dict, tuple, list]] = []  # options, coords, origin of each key, label parts
    case_keys = sorted({k for c in cases for k in c if k != "label"})
    varying_case_keys = [
        k for k in case_keys if len({repr(c.get(k, base_options.get(k))) for c in cases}) > 1
    ]
    for index, case in enumerate(cases):
        merged = {**base_options, **{k: v for k, v in case.items() if k != "label"}}
        origin = {k: ("source", "case", index, k) if k in case else ("source", k) for k in merged}
        for key, value in explicit_axes.items():
            merged[key] = value
            origin[key] = ("sweep", key)
        axes = [k for k, v in merged.items() if (k in explicit_axes) or _is_sweep(cls, k, v)]
        for key in axes:
            if not merged[key]:
                raise check.error("a sweep needs at least one value", origin[key])
        if mode == "zip" and axes:
            lengths = {k: len(merged[k]) for k in axes}
            if len(set(lengths.values())) > 1:
                first = axes[0]
                for key in axes[1:]:
                    if lengths[key] != lengths[first]:
                        raise check.error(
                            f"[sweep] mode = 'zip' needs equal lengths: {key} has {lengths[key]} values, "
                            f"{first} has {lengths[first]}",
                            origin[key],
                        )
            combos = list(zip(*(merged[k] for k in axes)))
        else:
            combos = list(itertools.product(*(merged[k] for k in axes)))
        seen: dict[str, int] = {}
        def same_key(value):  # 1 and 1.0 are the same member; True is not 1
            if isinstance(value, (list, tuple)):
                return tuple(same_key(v) for v in value)
            if isinstance(value, (int, float)) and not isinstance(value, bool):
                return ("number", float(value))
            return (type(value).__name__, repr(value))

        for position, combo in enumerate(combos):
            text = repr(same_key(combo))
            if text in seen:  # the same member twice would be pooled (and counted) twice
                key = next((k for k in axes if len(merged[k]) != len({repr(same_key(v)) for v in merged[k]})),
                           axes[0])
                shown = ", ".join(f"{k} = {v!r}" for k, v in zip(axes, combo))
                raise check.error(f"the sweep has the member {shown} twice (each member must differ: "
                                  f"it would be counted twice)", origin[key], parameter=key)
            seen[text] = position
        case_coords: dict[str, Any] = {}
        case_parts: list[str] = []
        if len(cases) > 1:
            case_coords["case"] = case.get("label", str(index))
        for key in varying_case_keys:
            value = merged.get(key)
            if _is_scalar(value):
                case_coords[key] = value
                if "label" not in case and key not in axes:
                    case_parts.append(label_part(key, value))
        if len(cases) > 1 and ("label" in case or not case_parts):
            case_parts = [_format_value(case_coords["case"])]
        for combo in combos:
            options = dict(merged)
            coords = dict(case_coords)
            parts = list(case_parts)
            for key, value in zip(axes, combo):
                options[key] = value
                if _is_scalar(value):
                    coords[key] = value
                parts.append(label_part(key, value))
            members_raw.append((options, coords, tuple(origin.items()), parts))

    # labels, path resolution, and option validation by constructing each member's source
    swept: list[str] = []
    for _, coords, _, _ in members_raw:
        for key in coords:
            if key not in swept:
                swept.append(key)
    for _, coords, _, _ in members_raw:
        for key in swept:
            coords.setdefault(key, None)
    for key in swept:
        kinds = {type(c[key]) for _, c, _, _ in members_raw if c[key] is not None}
        if kinds - {int, float} and len(kinds) > 1:
            raise check.error(f"the values of a swept option must share one type, got {sorted(k.__name__ for k in kinds)}",
                              ("source", key))
    members: list[Member] = []
    seen: dict[str, int] = {}
    for options, coords, origin_items, parts in members_raw:
        origin = dict(origin_items)
        resolved = {k: (_resolve_path(v, base) if is_file_option(cls, k, v) else v) for k, v in options.items()}
        label = "_".join(parts) or _format_value(name)
        if label in seen:
            seen[label] += 1
            label = f"{label}_{seen[label]}"
        else:
            seen[label] = 0
        _validate_member(check, cls, resolved, origin)
        members.append(Member(label=label, options=resolved, coords=coords))
    if len({m.label for m in members}) != len(members):  # pragma: no cover - labels made unique above
        raise InputError("sweep members have clashing labels", file=file)

    # [fit]
    fit = None
    if "fit" in data:
        fit = _read_fit(check, data["fit"])
        for key in fit.pool:
            if key not in swept or key == "case":
                raise check.error(f"can only pool over a swept option; swept here: "
                                  f"{', '.join(k for k in swept if k != 'case') or 'none'}", ("fit", "pool"))

    # [network]
    network = _read_network(check, data["network"]) if "network" in data else None

    # [output]
    output = _read_output(check, data.get("output", {}), base, fit is not None)

    # [[post]]
    post = read_post(data.get("post", []), error=check.error, base=base, line=lines.line)

    return Scene(
        file=file,
        name=name,
        description=description,
        source_name=source_name,
        source_class=cls,
        members=members,
        swept=swept,
        fit=fit,
        output=output,
        run=run_spec,
        lines=lines,
        varying_case_keys=tuple(varying_case_keys),
        network=network,
        post=post,
    )


def _is_scalar(value) -> bool:
    return isinstance(value, (str, int, float, bool))


def label_part(key: str, value) -> str:
    if key == "path":
        return _format_value(os.path.splitext(os.path.basename(str(value)))[0])
    if isinstance(value, list):
        value = "-".join(_format_value(v) for v in value)
    return f"{_LABEL_SAFE.sub('-', key)}-{_format_value(value)}"


def _validate_member(check: _Checker, cls, options: dict, origin: dict) -> None:
    from granstat.sources import open_source

    options = dict(options)
    path = options.pop("path", None)
    if cls.requires_path and path is None:
        raise check.error(f"source {cls.name!r} reads files: give path = \"...\"", ("source",), parameter="path")
    try:
        open_source(cls, path, **options)
    except InputError as error:
        key = error.parameter if error.parameter in origin else ("path" if error.file and "path" in origin else None)
        where = origin.get(key, ("source",))
        message = error.message
        if error.file and key != "path":
            message = f"{message} ({error.file})"
        raise check.error(message, where, parameter=error.parameter) from None


def _read_run(check: _Checker, values: dict[str, tuple]) -> RunSpec:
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


def _read_fit(check: _Checker, table) -> FitSpec:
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
        from granstat.fitting.api import check_fit_options
    except ImportError:
        check_fit_options = None
    if check_fit_options is not None:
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


def _read_network(check: _Checker, table) -> NetworkSpec:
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


def _read_fields(check: _Checker, table, path) -> tuple | None:
    """``fields = {kernel = "gaussian", width = 2}`` (width in mean diameters, > 0), or ``false``."""
    if table is False:
        return None
    if table is True:
        table = {}
    check.table(table, path, ("kernel", "width"))
    from granstat.network.fields import KERNELS

    kernel = check.typed(table, path, "kernel", str, "gaussian", "a kernel name")
    if kernel not in KERNELS:
        raise check.error(f"unknown kernel {kernel!r}; the kernels are: {', '.join(KERNELS)}", path + ("kernel",))
    width = check.typed(table, path, "width", (int, float), 2.0, "a number (mean particle diameters)")
    if not width > 0:
        raise check.error(f"must be > 0 (mean particle diameters), got {width!r}", path + ("width",))
    return (kernel, float(width))


def _fit_options() -> list[str] | None:
    try:
        from granstat.fitting import fit
    except ImportError:
        return None
    parameters = inspect.signature(fit).parameters
    return [n for n, p in parameters.items() if p.kind == p.KEYWORD_ONLY and n not in ("models", "method")]


def _model_names() -> list[str] | None:
    try:
        from granstat import models
    except ImportError:
        return None
    names = getattr(models, "names", None)
    return list(names()) if callable(names) else None


def _read_output(check: _Checker, table, base: str, has_fit: bool) -> OutputSpec:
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
    from granstat.plot import MAX_DPI

    if dpi < 10 or dpi > MAX_DPI:
        raise check.error(f"must be between 10 and {MAX_DPI}, got {dpi}", path + ("dpi",))
    resolved = _resolve_path(folder, base)
    if os.path.exists(resolved) and not os.path.isdir(resolved):
        raise check.error(f"{resolved} is a file, not a folder", path + ("dir",))
    networks = check.typed(table, path, "networks", bool, False, "true or false")
    return OutputSpec(dir=_resolve_path(folder, base), dataset=dataset, table=tuple(dict.fromkeys(formats)),
                      figures=figures, dpi=dpi, networks=networks, figure_style=figure_style)


def _read_figure_style(check: _Checker, table: dict, path: tuple, base: str) -> str | None:
    """``style``: a granstat or matplotlib style name, or a .mplstyle file (relative to the scene file)."""
    if "style" not in table:
        return None
    style = table["style"]
    if not isinstance(style, str) or not style:
        raise check.error(f"must be a style name or a .mplstyle file, got {style!r}", path + ("style",))
    from granstat.plot_style import STYLES, check_style

    if style not in STYLES and (style.endswith(".mplstyle") or os.path.sep in style):
        style = _resolve_path(style, base)
        if not os.path.isfile(style):
            raise check.error(f"no such style file {style}", path + ("style",))
    try:
        check_style(style)
    except InputError as error:
        raise check.error(error.message, path + ("style",)) from None
    return style
