"""The commands that fit models to P(f): models, fit, plot."""

from __future__ import annotations

import json
import sys

import granstat as gs
from granstat.cli.arguments import add_progress_argument, add_source_arguments, input_files, load_input, show_progress
from granstat.errors import InputError
from granstat.plot import figure_format, save_figure
from granstat.plot.style import check_style
from granstat.stats import check_bins

__all__ = ["add_fit_commands", "add_fit_arguments"]


def _cmd_models(args) -> int:
    classes = {name: gs.models.get_model(name) for name in gs.models.available()}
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
    check_bins(args.bins)  # before reading the input
    ds = load_input(args)  # gs.load opens granstat's own .nc files directly
    if args.exclude_rattlers:
        ds = gs.network.backbone(ds, args.zmin)
    return _something_fitted(gs.fit(ds, models=args.models, method=args.method, snapshot=args.snapshot,
                                    exclude_walls=args.exclude_walls, bins=args.bins, bootstrap=args.bootstrap,
                                    zeros=args.zeros, seed=args.seed, intervals=args.intervals,
                                    free_amplitude=args.free_amplitude, progress=show_progress(args)))


def _something_fitted(report):
    """``report``, or an InputError saying why when no row of it could be fitted (nothing is written)."""
    table = report.table
    if len(table) and not table["success"].astype(bool).any():
        reasons = sorted({str(m) for m in table["message"] if isinstance(m, str) and m}) or ["no reason given"]
        raise InputError(f"nothing could be fitted ({len(table)} fit(s) failed): {reasons[0]}"
                         + (f"; and {len(reasons) - 1} other reason(s)" if len(reasons) > 1 else ""))
    return report


def _cmd_fit(args) -> int:
    report = _fit_from_args(args)
    if args.output == "-":  # the table streamed to stdout is the output: nothing else goes there
        report.to_csv(args.output)
        return 0
    if args.output:
        if args.output.endswith(".nc"):
            report.to_netcdf(args.output, inputs=input_files(args))
        else:
            report.to_csv(args.output, inputs=input_files(args))
    if args.format == "json":
        print(json.dumps(report.to_json(), indent=2))
    elif args.format == "csv":
        print(report.table.to_csv(index=False), end="")
    else:
        print(report.format(criterion=args.sort, wide=args.wide))
    return 0


def _cmd_plot(args) -> int:
    fmt = figure_format(args.output, args.figure_format)  # before any work: a bad name costs nothing
    check_style(args.style)
    report = _fit_from_args(args)
    save_figure(report.plot(style=args.style), args.output, fmt, dpi=args.dpi, style=args.style,
                inputs=input_files(args))
    print(f"wrote {'the standard output' if args.output == '-' else args.output} "
          f"({fmt}{', style ' + args.style if args.style else ''})", file=sys.stderr if args.output == "-" else None)
    return 0


def add_fit_arguments(p) -> None:
    """The input and the fit options that ``fit`` and ``plot`` share."""
    p.add_argument("input", help="a netCDF contact dataset or any input a source reads")
    add_source_arguments(p)
    p.add_argument("--models", default="all",
                   help="all, paper (the paper's six), or a comma-separated list (granstat models lists them)")
    p.add_argument("--method", choices=("mle", "binned"), default="mle",
                   help="unbinned maximum likelihood (default) or binned Poisson likelihood")
    p.add_argument("--snapshot", type=int, default=None, help="fit only this snapshot (default: all)")
    p.add_argument("--exclude-walls", action="store_true",
                   help="leave wall contacts out (the fit says how many contacts it kept)")
    p.add_argument("--exclude-rattlers", action="store_true",
                   help="fit the backbone only: leave out the contacts of rattlers (see granstat network); "
                        "the fit says how many contacts it kept")
    p.add_argument("--zmin", type=int, default=None,
                   help="rattler criterion: fewest contacts a particle keeps (default d+1 frictionless, 2 frictional)")
    p.add_argument("--bins", type=int, default=30, help="log bins of P(f) for chi2 and binned fits")
    p.add_argument("--bootstrap", type=int, default=0,
                   help="parametric-bootstrap replicates for the p-values of KS and AD (0: none)")
    p.add_argument("--zeros", choices=("drop", "keep", "error"), default="drop",
                   help="zero forces: left out with a warning, kept, or refused")
    p.add_argument("--seed", type=int, default=0, help="seed of the subsample search and bootstrap")
    p.add_argument("--intervals", choices=("auto", "wald", "profile"), default="auto",
                   help="confidence intervals without bootstrap (auto: each model's choice from the coverage "
                        "study; every interval stays within the bounds)")
    p.add_argument("--free-amplitude", action="store_true",
                   help="binned fits: a free amplitude on top of the normalized density (the paper's Mueth fits)")
    add_progress_argument(p)


def add_fit_commands(sub) -> None:
    """``granstat models``, ``granstat fit`` and ``granstat plot``."""
    p = sub.add_parser("models", help="list the registered distribution models",
                       description="List the registered models with their parameters and equations.")
    p.add_argument("-v", "--verbose", action="store_true", help="also list descriptions and bounds")
    p.set_defaults(func=_cmd_models)

    p = sub.add_parser("fit", help="fit models to P(f) and print the goodness-of-fit table",
                       description="Fit distribution models to each snapshot's normalized forces; "
                                   "AIC = 2k - 2 lnL, BIC = k ln n - 2 lnL (lower is better).")
    add_fit_arguments(p)
    p.add_argument("--format", choices=("table", "csv", "json"), default="table",
                   help="the table to read, CSV of every column, or JSON")
    p.add_argument("--wide", action="store_true",
                   help="the table with one line per (snapshot, model) and every column (~230 characters wide) "
                        "instead of a block per snapshot within 120")
    p.add_argument("--sort", default="aic", choices=sorted(gs.fitting.CRITERIA), help="criterion to sort by")
    p.add_argument("-o", "--output", help="also write the table (.csv) or the xarray report (.nc); "
                                          "- writes the CSV table to stdout (alone)")
    p.set_defaults(func=_cmd_fit, outputs=("output",))

    p = sub.add_parser("plot", help="plot P(f) with every fitted model and residuals",
                       description="Log-log and semilog P(f) with error bars, fitted curves and residuals.")
    add_fit_arguments(p)
    # a figure keeps the paper's six models: ten curves on one panel cannot be told apart (fit and scenes fit all)
    p.set_defaults(models="paper")
    for action in p._actions:
        if action.dest == "models":
            action.help = ("paper (the paper's six; fit and scenes fit all, but ten curves on one figure cannot be "
                           "told apart), all, or a comma-separated list (granstat models)")
    p.add_argument("-o", "--output", required=True,
                   help="figure file (.png, .pdf, .svg); - writes it to stdout (with --format)")
    p.add_argument("--format", dest="figure_format", choices=("png", "pdf", "svg"),
                   help="figure format (default: from the suffix of -o)")
    p.add_argument("--style", help="paper, talk, a matplotlib style name or a .mplstyle file")
    p.add_argument("--dpi", type=float, help="resolution of PNG output (default: the style's, 150; paper 300)")
    p.set_defaults(func=_cmd_plot, outputs=("output",))
