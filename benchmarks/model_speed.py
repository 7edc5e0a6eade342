"""Speed of model evaluation: ``model.pdf``, ``model.logpdf`` and the frozen scipy view ``model.rv().pdf``.

For every registry model at its default parameter values, on the same
``--n`` forces drawn from the model: the pure density function of
:mod:`granstat.models._pdfs` called directly is the baseline (timed in the
same run, interleaved), and the ratios say what the model's wrapper
(parameter validation, dispatch) costs on top.  ``rv_pdf`` is the frozen
:class:`scipy.stats.rv_continuous` view (``model.rv(values).pdf``);
``rv_pdf_2shapes`` evaluates the unfrozen distribution with two values of the
first shape parameter in one call (half the forces each), where the model has
a shape parameter.  A model whose density costs more than 20 ms per 1000
forces (the space-time fractional law, ~0.1 ms a point) is timed on
``--slow-n`` forces.

    python benchmarks/model_speed.py [--n 100000] [--repeat 20] [--json]
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import warnings

import numpy as np

os.environ.setdefault("NUMBA_NUM_THREADS", "1")

import granstat as gs  # noqa: E402
from timing import best_of  # noqa: E402


def _row(name, n, slow_n, repeat):
    model = gs.models.get(name)
    values = model.values()
    probe = model.rvs(1000, values, seed=1)
    type(model).density(probe, **values)  # compile and build tables before timing the probe
    if best_of(lambda: type(model).density(probe, **values), 1) > 0.02:
        n = min(n, slow_n)
    f = np.sort(model.rvs(n, values, seed=1))
    density, log_density = type(model).density, type(model).log_density or type(model).density
    calls = {
        "density": lambda: density(f, **values),
        "log_density": lambda: log_density(f, **values),
        "pdf": lambda: model.pdf(f, values),
        "logpdf": lambda: model.logpdf(f, values),
    }
    try:
        rv = model.rv(values)
        calls["rv_pdf"] = lambda: rv.pdf(f)
    except Exception as error:  # the scipy view of models with a scale failed before it was rebuilt
        rv = None
        calls["rv_pdf"] = None
        rv_error = f"{type(error).__name__}: {error}"
    shapes = [p for p in model.parameters if p != "scale" and p not in model.fixed]
    if rv is not None and shapes:
        dist = rv.dist
        names = [p for p in model.parameters if p != "scale"] if "scale" in model.parameters else list(model.parameters)
        low, high = model.bounds[shapes[0]]
        other = values[shapes[0]] + 0.1 * (min(high, 10 * abs(values[shapes[0]]) + 1) - values[shapes[0]])
        args = [np.where(np.arange(n) % 2 == 0, values[p], other) if p == shapes[0] else values[p] for p in names]
        calls["rv_pdf_2shapes"] = lambda: dist.pdf(f, *args)
    for fn in calls.values():  # warm: compile, build tables
        if fn is not None:
            with warnings.catch_warnings():
                warnings.simplefilter("ignore")
                fn()
    best = {k: np.inf for k in calls}
    for _ in range(repeat):  # interleaved
        for k, fn in calls.items():
            if fn is not None:
                with warnings.catch_warnings():
                    warnings.simplefilter("ignore")
                    best[k] = min(best[k], best_of(fn, 1))
    row = {"model": name, "n": n, **{f"{k}_s": (v if np.isfinite(v) else None) for k, v in best.items()}}
    row["pdf_ratio"] = best["pdf"] / best["density"]
    row["logpdf_ratio"] = best["logpdf"] / best["log_density"]
    row["rv_pdf_ratio"] = best["rv_pdf"] / best["density"] if np.isfinite(best["rv_pdf"]) else None
    if calls["rv_pdf"] is None:
        row["rv_error"] = rv_error
    return row


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--n", type=int, default=100_000)
    parser.add_argument("--slow-n", type=int, default=1000)
    parser.add_argument("--repeat", type=int, default=20)
    parser.add_argument("--models", default="all", help="comma-separated names, or all")
    parser.add_argument("--json", action="store_true")
    args = parser.parse_args(argv)
    names = gs.models.names() if args.models == "all" else args.models.split(",")
    results = {"machine": f"{platform.machine()} {os.cpu_count()} cpus", "n": args.n,
               "rows": [_row(name, args.n, args.slow_n, args.repeat) for name in names]}
    if args.json:
        print(json.dumps(results))
        return
    print(f"# model evaluation, {args.n} forces, best of {args.repeat} (interleaved with the pure function)")
    print("| model | forces | density (ms) | pdf (ms) | ratio | logpdf (ms) | ratio | rv().pdf (ms) | 2 shapes (ms) |")
    print("|---|---|---|---|---|---|---|---|---|")

    def ms(v):
        return "n/a" if v is None else f"{1e3 * v:.3f}"

    for r in results["rows"]:
        print(f"| {r['model']} | {r['n']} | {ms(r['density_s'])} | {ms(r['pdf_s'])} | {r['pdf_ratio']:.2f} | "
              f"{ms(r['logpdf_s'])} | {r['logpdf_ratio']:.2f} | {ms(r['rv_pdf_s'])} | "
              f"{ms(r.get('rv_pdf_2shapes_s'))} |")


if __name__ == "__main__":
    main()
