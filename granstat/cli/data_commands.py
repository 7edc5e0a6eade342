"""The commands that read, simulate and write contact datasets: sources, convert, describe, simulate."""

from __future__ import annotations

import json
import sys

from granstat.dataset import describe
import granstat as gs
import inspect

from granstat.cli.arguments import (
    add_progress_argument,
    add_source_arguments,
    load_input,
    option_converter,
    parse_options,
    show_progress,
)
from granstat.cli.words import plural

__all__ = [
    "DEFAULT_SIMULATOR",
    "add_sources_command",
    "add_convert_command",
    "add_describe_command",
    "add_simulate_command",
    "format_describe",
    "simulator_in",
]

#: The source ``granstat simulate`` runs without ``--source``.
DEFAULT_SIMULATOR = "dem"


def _cmd_sources(args) -> int:
    classes = {name: gs.sources.get_source(name) for name in gs.sources.available()}
    width = max((len(n) for n in classes), default=6)
    for name, cls in classes.items():
        extensions = ", ".join(cls.file_extensions) or "(simulates)"
        print(f"{name:<{width}}  {cls.description}  [{extensions}]")
        if args.verbose:
            print(f"{'':<{width}}  options: {', '.join(cls.option_names())}")
    for name, reason in gs.sources.broken().items():
        print(f"{name:<{width}}  BROKEN: {reason}")
    return 0


def _cmd_convert(args) -> int:
    ds = load_input(args)
    gs.save(ds, args.output)  # refuses an output that is one of the files ds was read from
    _wrote(args.output, f"{plural(ds.sizes.get('snapshot', 0), 'snapshot')}, "
                        f"{plural(ds.sizes.get('contact', 0), 'contact')}")
    return 0


def format_describe(summary: dict) -> str:
    """The text of ``granstat describe``: provenance lines, then one table row per snapshot."""
    lines = [
        f"source:      {summary['source']}",
        f"options:     {json.dumps(summary['source_options'], sort_keys=True)}",
        f"snapshots:   {summary['snapshots']}",
        f"contacts:    {summary['contacts']}",
        f"force units: {summary['force_units']}",
        f"granstat:    {summary['granstat_version']} (created {summary['created']})",
        f"history:     {summary['history']}",
        "",
    ]
    rows = summary["per_snapshot"]
    if rows:
        keys = list(rows[0])
        table = [[_cell(row.get(k)) for k in keys] for row in rows]
        widths = [max(len(k), *(len(r[i]) for r in table)) for i, k in enumerate(keys)]
        lines.append("  ".join(k.rjust(w) for k, w in zip(keys, widths)))
        lines.extend("  ".join(v.rjust(w) for v, w in zip(r, widths)) for r in table)
    return "\n".join(lines)


def _cell(value) -> str:
    if isinstance(value, float):
        return f"{value:.6g}"
    return str(value)


def _cmd_describe(args) -> int:
    ds = load_input(args)
    summary = describe(ds)
    if args.format == "json":
        print(json.dumps(summary, indent=2, default=str))
    else:
        print(format_describe(summary))
    return 0


def _cmd_simulate(args) -> int:
    options = parse_options(args.option)
    for key in args.simulator_options:
        value = getattr(args, key)
        if value is not None:
            options[key] = value
    if "progress" not in options and show_progress(args) and "progress" in gs.sources.get_source(args.source).option_names():
        options["progress"] = True
    ds = gs.open_source(args.source, **options).read()
    gs.save(ds, args.output)
    _wrote(args.output, f"{plural(ds.sizes.get('snapshot', 0), 'snapshot')}, "
                        f"{plural(ds.sizes.get('contact', 0), 'contact')} (source {args.source!r})")
    return 0


def _wrote(output: str, what: str) -> None:
    """Say what was written: on stderr when the output itself went to stdout (``-o -``)."""
    if output == "-":
        print(f"wrote the standard output: {what}", file=sys.stderr)
    else:
        print(f"wrote {output}: {what}")


def add_sources_command(sub) -> None:
    """``granstat sources [-v]``."""
    p = sub.add_parser("sources", help="list the registered force sources", description="List the registered force sources.")
    p.add_argument("-v", "--verbose", action="store_true", help="also list each source's options")
    p.set_defaults(func=_cmd_sources)


def add_convert_command(sub) -> None:
    """``granstat convert INPUT [--source NAME] [--option KEY=VALUE ...] -o OUT.nc``."""
    p = sub.add_parser("convert", help="read any source and write a netCDF contact dataset",
                       description="Read contact forces from any source and write the canonical netCDF dataset.")
    p.add_argument("input", help="input file (or pattern, for file series)")
    add_source_arguments(p)
    p.add_argument("-o", "--output", required=True, help="output netCDF file (- for stdout)")
    p.set_defaults(func=_cmd_convert, outputs=("output",))


def add_describe_command(sub) -> None:
    """``granstat describe FILE [--format table|json]``."""
    p = sub.add_parser("describe", help="summarize a contact dataset or input file",
                       description="Snapshots, contacts, force range, mean force, units and provenance.")
    p.add_argument("input", help="a netCDF dataset or any input a source reads")
    add_source_arguments(p)
    p.add_argument("--format", choices=("table", "json"), default="table", help="a table, or JSON for scripts")
    p.set_defaults(func=_cmd_describe)


def add_simulate_command(sub, simulator: str | type | None = DEFAULT_SIMULATOR) -> None:
    """``granstat simulate [--source NAME] [--<option> VALUE ...] [--option KEY=VALUE ...] -o OUT.nc``.

    The arguments ``--<option>`` are the ``option_help`` of the ``simulator``
    source (:class:`granstat.ForceSource`), typed by the annotations of its
    ``__init__``; ``None`` adds none (its options are then given with
    ``--option``).  A simulator that is unknown or cannot be loaded is an
    :class:`~granstat.InputError` (from :func:`granstat.sources.get_source`).
    """
    p = sub.add_parser("simulate", help="run a simulated pack (the DEM) and write its contact dataset",
                       description="Simulate a pack with a simulator source (default: the built-in DEM) and "
                       "write its canonical netCDF dataset; with no option it runs the source's embedded default.")
    p.add_argument("--source", default=DEFAULT_SIMULATOR, help=f"simulator source (default: {DEFAULT_SIMULATOR})")
    names: list[str] = []
    if simulator is not None:
        cls = gs.sources.get_source(simulator)
        types = cls.option_types()
        defaults = _option_defaults(cls)
        for name, text in cls.option_help.items():
            shown = defaults.get(name)
            if shown is not None and "default" not in text:
                text = f"{text} (default: {_default_text(shown)})"
            p.add_argument(f"--{name.replace('_', '-')}", dest=name, type=option_converter(types.get(name)), help=text)
            names.append(name)
    p.add_argument("--option", action="append", metavar="KEY=VALUE",
                   help="any other source option (repeatable; granstat sources -v lists them)")
    p.add_argument("-o", "--output", required=True, help="output netCDF file (- for stdout)")
    add_progress_argument(p)
    p.set_defaults(func=_cmd_simulate, outputs=("output",), simulator_options=tuple(names))


def _option_defaults(cls) -> dict:
    """A source's option -> its default, from the signature of its ``__init__`` (None where it has none)."""
    try:
        parameters = inspect.signature(cls.__init__).parameters
    except (TypeError, ValueError):
        return {}
    return {name: p.default for name, p in parameters.items() if p.default is not inspect.Parameter.empty}


def _default_text(value) -> str:
    if isinstance(value, (list, tuple)):
        return ",".join(f"{v:g}" if isinstance(v, float) else str(v) for v in value)
    return f"{value:g}" if isinstance(value, float) else str(value)


def simulator_in(argv: list[str]) -> str | None:
    """The source a ``granstat simulate`` command line runs (its ``--source``, else the default); None for other commands."""
    positional = [i for i, word in enumerate(argv) if not word.startswith("-")]
    if not positional or argv[positional[0]] != "simulate":
        return None
    rest = argv[positional[0] + 1:]
    for i, word in enumerate(rest):
        if word == "--source" and i + 1 < len(rest):
            return rest[i + 1]
        if word.startswith("--source="):
            return word.partition("=")[2]
    return DEFAULT_SIMULATOR
