"""The ``granstat`` command line: parses, calls the public API, prints.

Every refusal of bad input is a :class:`granstat.InputError`, printed as one
line on stderr with exit status 2; no output file is left behind.
"""

from __future__ import annotations

import argparse
import json
import os
import sys
import warnings
from collections.abc import Callable, Sequence

import granstat as gs
from granstat.errors import InputError

__all__ = ["main"]

EXIT_BAD_INPUT = 2


def _parse_value(text: str):
    """Interpret an option value: JSON (numbers, lists, true/false/null), a comma list, or a string."""
    try:
        return json.loads(text)
    except ValueError:
        pass
    if "," in text:
        return [_parse_value(part) for part in text.split(",")]
    return text


def parse_options(pairs: Sequence[str] | None) -> dict:
    """``["KEY=VALUE", ...]`` -> ``{"KEY": value}`` (values as in :func:`_parse_value`)."""
    options = {}
    for pair in pairs or []:
        key, sep, value = pair.partition("=")
        if not sep or not key:
            raise InputError(f"--option expects KEY=VALUE, got {pair!r}", parameter="--option")
        options[key.strip().replace("-", "_")] = _parse_value(value)
    return options


def _add_source_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--source", help="source name (default: guessed from the file)")
    parser.add_argument(
        "--option", action="append", metavar="KEY=VALUE", help="a source option (repeatable), as in Python"
    )


def _load(args):
    return gs.load(args.input, source=args.source, **parse_options(args.option))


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
    ds = _load(args)
    gs.save(ds, args.output)
    print(f"wrote {args.output}: {ds.sizes.get('snapshot', 0)} snapshots, {ds.sizes.get('contact', 0)} contacts")
    return 0


def _format_describe(summary: dict) -> str:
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
        table = [[_fmt(row.get(k)) for k in keys] for row in rows]
        widths = [max(len(k), *(len(r[i]) for r in table)) for i, k in enumerate(keys)]
        lines.append("  ".join(k.rjust(w) for k, w in zip(keys, widths)))
        lines.extend("  ".join(v.rjust(w) for v, w in zip(r, widths)) for r in table)
    return "\n".join(lines)


def _fmt(value) -> str:
    if isinstance(value, float):
        return f"{value:.6g}"
    return str(value)


def _cmd_describe(args) -> int:
    ds = _load(args)
    summary = ds.granstat.describe()
    if args.format == "json":
        print(json.dumps(summary, indent=2, default=str))
    else:
        print(_format_describe(summary))
    return 0


def _cmd_simulate(args) -> int:
    options = parse_options(args.option)
    for key in ("material", "loads", "particles", "seed", "friction", "youngs_modulus", "relaxation"):
        value = getattr(args, key)
        if value is not None:
            options[key] = value
    ds = gs.open_source(args.source, **options).read()
    gs.save(ds, args.output)
    print(
        f"wrote {args.output}: {ds.sizes.get('snapshot', 0)} snapshots, "
        f"{ds.sizes.get('contact', 0)} contacts (source {args.source!r})"
    )
    return 0


def _float_list(text: str) -> list[float]:
    try:
        return [float(part) for part in text.split(",") if part.strip()]
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected comma-separated numbers, got {text!r}") from None


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="granstat", description="Statistics of contact forces in static granular packs."
    )
    parser.add_argument("--version", action="version", version=f"granstat {gs.__version__}")
    sub = parser.add_subparsers(dest="command", required=True, metavar="COMMAND")

    p = sub.add_parser("sources", help="list the registered force sources", description="List the registered force sources.")
    p.add_argument("-v", "--verbose", action="store_true", help="also list each source's options")
    p.set_defaults(func=_cmd_sources)

    p = sub.add_parser("convert", help="read any source and write a netCDF contact dataset",
                       description="Read contact forces from any source and write the canonical netCDF dataset.")
    p.add_argument("input", help="input file (or pattern, for file series)")
    _add_source_arguments(p)
    p.add_argument("-o", "--output", required=True, help="output netCDF file")
    p.set_defaults(func=_cmd_convert, outputs=("output",))

    p = sub.add_parser("describe", help="summarize a contact dataset or input file",
                       description="Snapshots, contacts, force range, mean force, units and provenance.")
    p.add_argument("input", help="a netCDF dataset or any input a source reads")
    _add_source_arguments(p)
    p.add_argument("--format", choices=("table", "json"), default="table")
    p.set_defaults(func=_cmd_describe)

    p = sub.add_parser("simulate", help="run a simulated pack (the DEM) and write its contact dataset",
                       description="Simulate a pack with a simulator source (default: the built-in DEM) and "
                       "write its canonical netCDF dataset; with no option it runs the source's embedded default.")
    p.add_argument("--source", default="dem", help="simulator source (default: dem)")
    p.add_argument("--material", help="material preset (steel, elastomer)")
    p.add_argument("--loads", type=_float_list, help="load steps in N, comma separated, e.g. 0,490,2000")
    p.add_argument("--particles", type=int, help="number of particles")
    p.add_argument("--seed", type=int, help="random seed of the packing")
    p.add_argument("--friction", type=float, help="friction coefficient (overrides the preset)")
    p.add_argument("--youngs-modulus", dest="youngs_modulus", type=float, help="Young's modulus in Pa")
    p.add_argument("--relaxation", help='"dynamics" or an accelerated quasi-static mode')
    p.add_argument("--option", action="append", metavar="KEY=VALUE", help="any other source option (repeatable)")
    p.add_argument("-o", "--output", required=True, help="output netCDF file")
    p.set_defaults(func=_cmd_simulate, outputs=("output",))

    for register in _EXTRA_COMMANDS:
        register(sub)
    return parser


#: Functions that add further subcommands (each takes the subparsers object).
_EXTRA_COMMANDS: list[Callable] = []


def main(argv: Sequence[str] | None = None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    outputs = [getattr(args, name) for name in getattr(args, "outputs", ()) if getattr(args, name, None)]
    existed = {path: os.path.exists(path) for path in outputs}
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("default")
            return int(args.func(args) or 0)
    except InputError as error:
        for path in outputs:
            if not existed[path] and os.path.exists(path):
                os.unlink(path)
        print(f"granstat {args.command}: error: {error}", file=sys.stderr)
        return EXIT_BAD_INPUT
    except KeyboardInterrupt:
        print(f"granstat {args.command}: interrupted", file=sys.stderr)
        return 130


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
