"""The ``granstat`` command line: parses, calls the public API, prints.

Every refusal of bad input is a :class:`granstat.InputError`, printed as one
line on stderr with exit status 2; no output file is left behind.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import sys
import warnings
from collections.abc import Callable, Sequence

import numpy as np

import granstat as gs
from granstat.errors import InputError, OutputError

__all__ = ["main"]

EXIT_BAD_INPUT = 2
EXIT_IO_ERROR = 1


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


def _inputs(args) -> list:
    """Every file the command reads: the input (pattern) and any option value naming an existing file."""
    found = []
    if getattr(args, "input", None):
        found.append(args.input)
    try:
        options = parse_options(getattr(args, "option", None))
    except InputError:
        options = {}
    for value in options.values():
        for item in value if isinstance(value, list) else [value]:
            if isinstance(item, str) and item and (os.path.exists(item) or any(c in item for c in "*?[")):
                found.append(item)
    return found


def _check_outputs(args) -> None:
    """Refuse, before any work, an output that cannot be written or would replace an input."""
    from granstat._output import check_output

    for name in getattr(args, "outputs", ()):
        path = getattr(args, name, None)
        if path is None:
            continue
        check_output(path, inputs=_inputs(args), parameter=f"--{name}")
        if args.command == "plot" and name == "output":
            from granstat.plot import figure_format

            figure_format(path, getattr(args, "figure_format", None))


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
    gs.save(ds, args.output)  # refuses an output that is one of the files ds was read from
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
    parser = _Parser(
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


# ---------------------------------------------------------------- models, fit, plot (the fitting issue)
def _cmd_models(args) -> int:
    classes = gs.models.available_models()
    width = max((len(n) for n in classes), default=6)
    for name, cls in classes.items():
        free = [p for p in cls.parameters if p not in cls.fixed]
        fixed = ", ".join(f"{p}={v:g}" for p, v in cls.fixed.items())
        params = ", ".join(free) or "(none)"
        print(f"{name:<{width}}  params: {params}{'  fixed: ' + fixed if fixed else ''}")
        print(f"{'':<{width}}  {cls.equation}")
        if args.verbose:
            bounds = ", ".join(f"{p} in [{lo:g}, {hi:g}]" for p, (lo, hi) in cls.bounds.items() if p in free)
            print(f"{'':<{width}}  {cls.description}; {bounds}")
    for name, reason in gs.models.broken().items():
        print(f"{name:<{width}}  BROKEN: {reason}")
    return 0


def _fit_from_args(args):
    from granstat.stats import check_bins

    check_bins(args.bins)  # before reading the input
    ds = _load(args)  # gs.load opens granstat's own .nc files directly
    return gs.fit(ds, models=args.models, method=args.method, snapshot=args.snapshot,
                  exclude_walls=args.exclude_walls, exclude_rattlers=args.exclude_rattlers, zmin=args.zmin,
                  bins=args.bins, bootstrap=args.bootstrap,
                  zeros=args.zeros, seed=args.seed, intervals=args.intervals,
                  free_amplitude=args.free_amplitude)


def _cmd_fit(args) -> int:
    report = _fit_from_args(args)
    if args.output:
        if args.output.endswith(".nc"):
            report.to_netcdf(args.output, inputs=_inputs(args))
        else:
            report.to_csv(args.output, inputs=_inputs(args))
    if args.format == "json":
        print(json.dumps(report.to_json(), indent=2))
    elif args.format == "csv":
        print(report.table.to_csv(index=False), end="")
    else:
        print(report.format(criterion=args.sort))
    return 0


def _cmd_plot(args) -> int:
    from granstat.plot import figure_format, save_figure
    from granstat.plot_style import check_style

    fmt = figure_format(args.output, args.figure_format)  # before any work: a bad name costs nothing
    check_style(args.style)
    report = _fit_from_args(args)
    save_figure(report.plot(style=args.style), args.output, fmt, dpi=args.dpi, style=args.style,
                inputs=_inputs(args))
    print(f"wrote {args.output} ({fmt}{', style ' + args.style if args.style else ''})")
    return 0


def _add_fit_arguments(p) -> None:
    p.add_argument("input", help="a netCDF contact dataset or any input a source reads")
    _add_source_arguments(p)
    p.add_argument("--models", default="all", help="all, paper, or a comma-separated list (see granstat models)")
    p.add_argument("--method", choices=("mle", "binned"), default="mle",
                   help="unbinned maximum likelihood (default) or binned Poisson likelihood")
    p.add_argument("--snapshot", type=int, default=None, help="fit only this snapshot (default: all)")
    p.add_argument("--exclude-walls", action="store_true", help="leave wall contacts out")
    p.add_argument("--exclude-rattlers", action="store_true",
                   help="fit the backbone only: leave out the contacts of rattlers (see granstat network)")
    p.add_argument("--zmin", type=int, default=None,
                   help="rattler criterion: fewest contacts a particle keeps (default d+1 frictionless, 2 frictional)")
    p.add_argument("--bins", type=int, default=30, help="log bins of P(f) for chi2 and binned fits (30)")
    p.add_argument("--bootstrap", type=int, default=0, help="parametric-bootstrap replicates for p-values (0)")
    p.add_argument("--zeros", choices=("drop", "keep", "error"), default="drop", help="zero forces (drop)")
    p.add_argument("--seed", type=int, default=0, help="seed of the subsample search and bootstrap")
    p.add_argument("--intervals", choices=("auto", "wald", "profile"), default="auto",
                   help="confidence intervals without bootstrap (auto: each model's choice from the coverage "
                        "study; every interval stays within the bounds)")
    p.add_argument("--free-amplitude", action="store_true",
                   help="binned fits: a free amplitude on top of the normalized density (the paper's Mueth fits)")


def _register_fit_commands(sub) -> None:
    p = sub.add_parser("models", help="list the registered distribution models",
                       description="List the registered models with their parameters and equations.")
    p.add_argument("-v", "--verbose", action="store_true", help="also list descriptions and bounds")
    p.set_defaults(func=_cmd_models)

    p = sub.add_parser("fit", help="fit models to P(f) and print the goodness-of-fit table",
                       description="Fit distribution models to each snapshot's normalized forces; "
                                   "AIC = 2k - 2 lnL, BIC = k ln n - 2 lnL (lower is better).")
    _add_fit_arguments(p)
    p.add_argument("--format", choices=("table", "csv", "json"), default="table")
    p.add_argument("--sort", default="aic", choices=sorted(gs.fitting.CRITERIA), help="criterion to sort by (aic)")
    p.add_argument("-o", "--output", help="also write the table (.csv) or the xarray report (.nc)")
    p.set_defaults(func=_cmd_fit, outputs=("output",))

    p = sub.add_parser("plot", help="plot P(f) with every fitted model and residuals",
                       description="Log-log and semilog P(f) with error bars, fitted curves and residuals.")
    _add_fit_arguments(p)
    p.set_defaults(models="paper")
    p.add_argument("-o", "--output", required=True, help="figure file (.png, .pdf, .svg)")
    p.add_argument("--format", dest="figure_format", choices=("png", "pdf", "svg"),
                   help="figure format (default: from the suffix of -o)")
    p.add_argument("--style", help="paper, talk, a matplotlib style name or a .mplstyle file")
    p.add_argument("--dpi", type=float, help="resolution of PNG output (default: the style's, 150; paper 300)")
    p.set_defaults(func=_cmd_plot, outputs=("output",))


_EXTRA_COMMANDS.append(_register_fit_commands)


def _cmd_network(args) -> int:
    ds = _load(args)
    summary = gs.network.summary(ds, zmin=args.zmin, chains=args.chains)
    frame = summary.to_dataframe()
    if args.format == "csv":
        print(frame.to_csv(), end="")
    elif args.format == "json":
        rows = [{"snapshot": int(k), **{name: _json_number(v) for name, v in row.items()}}
                for k, row in zip(frame.index, frame.to_dict(orient="records"))]
        units = {name: summary[name].attrs.get("units") for name in summary.data_vars}
        print(json.dumps({"rattler_criterion": summary.attrs["rattler_criterion"],
                          "spatial_axes": summary.attrs["spatial_axes"], "skipped": summary.attrs["skipped"],
                          "units": units, "snapshots": rows}, indent=2))
    else:
        print(f"network of {args.input}: {summary.attrs['dimension']}D ({summary.attrs['spatial_axes']}), "
              f"{summary.sizes['snapshot']} snapshot(s)")
        print(f"rattlers: {summary.attrs['rattler_criterion']}")
        if summary.attrs["skipped"] != "nothing":
            print(f"not computed: {summary.attrs['skipped']}")
        names = list(frame.columns)
        width = max(len(f"{n} ({summary[n].attrs.get('units', '')})") if n in summary else len(n) for n in names)
        print(f"{'snapshot':<{width}}  " + "  ".join(f"{k:>12d}" for k in frame.index))
        for name in names:
            units = summary[name].attrs.get("units", "") if name in summary.variables else ""
            label = f"{name} ({units})" if units and units != "1" else name
            print(f"{label:<{width}}  " + "  ".join(f"{_fmt_number(v):>12}" for v in frame[name]))
    return 0


def _json_number(value):
    value = value.item() if hasattr(value, "item") else value
    if isinstance(value, float) and not math.isfinite(value):
        return None
    return value


def _fmt_number(value) -> str:
    if isinstance(value, (int, np.integer)):
        return str(int(value))
    value = float(value)
    if not math.isfinite(value):
        return "nan"
    return f"{value:.6g}"


def _register_network(sub) -> None:
    p = sub.add_parser("network", help="contact-network statistics of each snapshot (granstat.network.summary)",
                       description="Print every per-snapshot network scalar: coordination and rattlers, "
                       "stress, fabric anisotropies, strong/weak networks, friction mobilization, the "
                       "small-force exponent theta, wall loads (granstat.network.summary).")
    p.add_argument("input", help="a netCDF contact dataset or any input a source reads")
    _add_source_arguments(p)
    p.add_argument("--zmin", type=int, default=None,
                   help="rattler criterion: fewest contacts a particle keeps (default d+1 frictionless, 2 frictional)")
    p.add_argument("--chains", action="store_true",
                   help="also the force chains, the Janssen fit of the side walls and the force correlation length")
    p.add_argument("--format", choices=("table", "csv", "json"), default="table")
    p.set_defaults(func=_cmd_network)


_EXTRA_COMMANDS.append(_register_network)


def _cmd_run(args) -> int:
    from granstat.scene import run_scene

    run_scene(args.scene, scheduler=args.scheduler, workers=args.workers, force=args.force, dry_run=args.dry_run)
    return 0


def _register_run(sub) -> None:
    p = sub.add_parser("run", help="run a scene file: a whole study, cached step by step",
                       description="Run the study a scene file describes (docs/scenes.md): compute the steps "
                       "whose inputs changed, skip the rest, print what was computed and skipped.")
    p.add_argument("scene", help="the scene file (TOML)")
    p.add_argument("--scheduler", metavar="ADDRESS",
                   help="'serial', 'local' (a dask LocalCluster) or a dask scheduler address (tcp://host:8786); "
                   "default: the scene's [run] scheduler, else a LocalCluster for a sweep with work to do")
    p.add_argument("--workers", type=int, help="workers of the LocalCluster (default: CPU count, one per member at most)")
    p.add_argument("--force", action="store_true", help="recompute every step")
    p.add_argument("--dry-run", action="store_true", help="only print what would be computed")
    p.set_defaults(func=_cmd_run)


_EXTRA_COMMANDS.append(_register_run)


class _Parser(argparse.ArgumentParser):
    """argparse with its errors as one line (``granstat CMD: error: ...``, exit 2); --help keeps the usage."""

    def error(self, message):  # noqa: D401  (argparse's hook)
        print(f"{self.prog}: error: {message} (see {self.prog} --help)", file=sys.stderr)
        raise SystemExit(EXIT_BAD_INPUT)


def main(argv: Sequence[str] | None = None) -> int:
    parser = build_parser()
    try:
        args = parser.parse_args(argv)
    except SystemExit as stop:
        return int(stop.code or 0) if isinstance(stop.code, int) or stop.code is None else EXIT_BAD_INPUT
    caught: list = []
    try:
        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("default")
            _check_outputs(args)
            code = int(args.func(args) or 0)
        _reissue(_unique(caught), args.command)  # after a success only: a refusal shows nothing but itself
        return code
    except InputError as error:
        print(f"granstat {args.command}: error: {_one_line(error)}", file=sys.stderr)
        return EXIT_BAD_INPUT
    except OSError as error:  # a real I/O failure (a full disk, an I/O error): still one line
        text = str(error) if isinstance(error, OutputError) else _os_error_text(error)
        print(f"granstat {args.command}: error: {_one_line(text)}", file=sys.stderr)
        return EXIT_IO_ERROR
    except MemoryError:
        print(f"granstat {args.command}: error: out of memory", file=sys.stderr)
        return EXIT_IO_ERROR
    except KeyboardInterrupt:
        print(f"granstat {args.command}: interrupted", file=sys.stderr)
        return 130


def _reissue(caught, command: str) -> None:
    """Warn again (so callers' filters and recorders see them), each printed as one line."""
    original = warnings.formatwarning
    warnings.formatwarning = lambda message, *rest, **kw: f"granstat {command}: warning: {_one_line(message)}\n"
    try:
        for item in caught:
            warnings.warn_explicit(item.message, item.category, item.filename, item.lineno)
    finally:
        warnings.formatwarning = original


def _unique(caught) -> list:
    seen, out = set(), []
    for item in caught:
        key = (item.category, str(item.message))
        if key not in seen:
            seen.add(key)
            out.append(item)
    return out


def _one_line(error) -> str:
    return " ".join(str(error).split())


def _os_error_text(error: OSError) -> str:
    if error.filename is not None:
        return f"{error.filename}: {error.strerror or error}"
    return str(error)


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
