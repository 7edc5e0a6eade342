"""Reading and validating a scene file into a :class:`Scene` of sweep members.

Everything that can be checked before any work starts is checked here: the
tables and keys, their types, the source and its option names, the sweep
lengths, the fit models and method, and every member's source options (by
constructing the source, which validates them).  Each refusal is an
:class:`~granstat.InputError` naming the file, the line and the key.

:func:`read_scene` reads the ``[scene]``, ``[source]`` and ``[sweep]`` tables
here; the members they make come from :mod:`granstat.scene._members`, the
other tables' specs from :mod:`granstat.scene._sections`, and what a scene
knows of a source class from :mod:`granstat.scene._source_options`.
"""

from __future__ import annotations

import dataclasses
import os

from granstat.errors import InputError
from granstat.scene._checks import Checker
from granstat.scene._members import (
    Member,
    build_members,
    expand_cases,
    label_part,
    swept_coordinates,
    varying_case_keys,
)
from granstat.scene._source_options import (
    expects_list,
    file_options,
    is_file_option,
    resolve_source_class,
    steps_option,
)
from granstat.scene._sections import (
    RUN_KEYS,
    FitSpec,
    NetworkSpec,
    OutputSpec,
    RunSpec,
    read_fit,
    read_network,
    read_output,
    read_run,
)
from granstat.scene._post import read_post
from granstat.scene._toml import LineMap, parse
from granstat.sources.reading import reading

__all__ = ["Scene", "Member", "FitSpec", "NetworkSpec", "OutputSpec", "RunSpec", "read_scene", "file_options",
           "is_file_option", "expects_list", "label_part", "resolve_source_class"]

TABLES = ("scene", "source", "sweep", "run", "fit", "network", "output", "post")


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
        return steps_option(self.source_class) is not None

    @property
    def steps_option(self) -> str | None:
        return steps_option(self.source_class)


def read_scene(path: str | os.PathLike | None = None, *, text: str | None = None, base_dir: str | None = None) -> Scene:
    """Read and validate a scene file (or ``text``); see :mod:`granstat.scene` for the keys.

    Parameters
    ----------
    path : str or os.PathLike, optional
        The scene file (TOML, docs/scenes.md); needed unless ``text`` is given.
    text : str, optional
        The scene's TOML text instead of the file's.
    base_dir : str, optional
        The folder relative paths in the scene start from (default the scene file's
        folder, else the working directory).

    Returns
    -------
    Scene
        The validated scene: its source, members (cases x sweep axes), fit,
        network, post steps and output.

    Raises
    ------
    InputError
        A missing file or a key, table or value the scene cannot take, naming the
        file, the line and the key.
    """
    file = None if path is None else os.fspath(path)
    if text is None:
        if file is None:
            raise InputError("read_scene needs a path or text")
        if not os.path.exists(file):
            raise InputError("no such scene file", file=file)
        with reading(file), open(file, encoding="utf-8") as handle:
            text = handle.read()
    data, lines = parse(text, file)
    check = Checker(file, lines)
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

    source_name, cls, base_options, cases = _read_source(check, data)
    mode, explicit_axes, run_spec = _read_sweep(check, data, cls, source_name, base_options)

    # members: cases x sweep axes, labelled, their file options resolved and their options checked
    drafts = expand_cases(check, cls, cases, base_options, explicit_axes, mode)
    swept = swept_coordinates(check, drafts)
    members = build_members(check, cls, drafts, name, base)

    # [fit]
    fit = None
    if "fit" in data:
        fit = read_fit(check, data["fit"])
        for key in fit.pool:
            if key not in swept or key == "case":
                raise check.error(f"can only pool over a swept option; swept here: "
                                  f"{', '.join(k for k in swept if k != 'case') or 'none'}", ("fit", "pool"))

    # [network]
    network = read_network(check, data["network"]) if "network" in data else None

    # [output]
    output = read_output(check, data.get("output", {}), base, fit is not None)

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
        varying_case_keys=tuple(varying_case_keys(cases, base_options)),
        network=network,
        post=post,
    )


def _check_option_names(check: Checker, cls, source_name: str, table: dict, path: tuple) -> None:
    """Refuse a key of ``table`` (at ``path``) that is no option of the source."""
    accepted = set(cls.option_names())
    if cls.requires_path:
        accepted.add("path")
    for key in table:
        if key not in accepted:
            raise check.error(
                f"source {cls.name or source_name!r} has no option {key!r}; its options are: "
                f"{', '.join(sorted(accepted)) or 'none'}",
                path + (key,),
                parameter=key,
            )


def _read_source(check: Checker, data: dict) -> tuple[str, type, dict, list[dict]]:
    """``[source]`` and its ``[[source.case]]`` tables: (source name, class, options, cases)."""
    if "source" not in data:
        raise InputError("a scene needs a [source] table with at least name = ...", file=check.file, line=1)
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
    base_options = {k: v for k, v in source.items() if k not in ("name", "case")}
    _check_option_names(check, cls, source_name, base_options, ("source",))
    cases = source.get("case", [{}])
    if not isinstance(cases, list) or not cases or not all(isinstance(c, dict) for c in cases):
        raise check.error("must be an array of tables ([[source.case]]), at least one", ("source", "case"))
    for index, case in enumerate(cases):
        options = {k: v for k, v in case.items() if k != "label"}
        _check_option_names(check, cls, source_name, options, ("source", "case", index))
        if "label" in case and not isinstance(case["label"], str):
            raise check.error("must be a string", ("source", "case", index, "label"))
    return source_name, cls, base_options, cases


def _read_sweep(check: Checker, data: dict, cls, source_name: str, base_options: dict) -> tuple[str, dict, RunSpec]:
    """``[sweep]`` (and ``[run]``, whose keys it may hold instead): (mode, sweep axes, run spec)."""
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
            raise check.error("given in both [sweep] and [run]; keep one", ("sweep", key))
        if key in sweep:
            run_values[key] = (sweep, ("sweep",))
        elif key in run_table:
            run_values[key] = (run_table, ("run",))
    run_spec = read_run(check, run_values)
    explicit_axes = {k: v for k, v in sweep.items() if k not in ("mode",) + RUN_KEYS}
    _check_option_names(check, cls, source_name, explicit_axes, ("sweep",))
    for key, value in explicit_axes.items():
        if not isinstance(value, list) or not value:
            raise check.error("a sweep axis must be a non-empty list of values", ("sweep", key))
        if key in base_options:
            raise check.error(f"also given in [source] (line {check.lines.line(('source', key))}); keep one",
                              ("sweep", key))
    return mode, explicit_axes, run_spec
