"""Accuracy against run time of granstat.special, the naive float64 series/formula and mpmath (30 digits).

For every function and parameter value the reference is the 60-digit mpmath
table ``tests/data/special_reference.npz`` (tools/make_special_reference.py).
Methods:

* ``granstat``: the public function (for mwright: the per-nu Chebyshev
  interpolant, timed on a large array; ``granstat-direct`` is the accurate
  method behind it: series + lattice quadrature);
* ``naive``: the textbook float64 evaluation (Eq. 7 series for M_nu with
  scipy's rgamma; Eq. 10 as printed for K_alpha; the convergent Mellin-Barnes
  residue series for G);
* ``mpmath-30``: the same series in mpmath at 30 significant digits (plus
  the guard digits the cancellation needs).

Prints a markdown table and saves docs/_static/special_accuracy_time.png.

    python benchmarks/special_accuracy_time.py [--quick]
"""

from __future__ import annotations

import argparse
import math
import pathlib
import sys
import time

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import scipy.special  # noqa: E402

ROOT = pathlib.Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "tools"))

import make_special_reference as ref  # noqa: E402
import make_special_reference_stfd as ref_stfd  # noqa: E402

from granstat.special import neutral_density, stfd_green  # noqa: E402
from granstat.special.m_wright import mwright_interpolant, mwright_tables  # noqa: E402

FIG = ROOT / "docs" / "_static" / "special_accuracy_time.png"


def _rel(got, want):
    got = np.asarray(got, dtype=float)
    with np.errstate(all="ignore"):
        err = np.abs(got - want) / np.abs(want)
    err[~np.isfinite(err)] = np.inf
    return err


def _time_per_eval(fn, n_points, min_time=0.05):
    reps = 0
    t0 = time.perf_counter()
    while True:
        fn()
        reps += 1
        dt = time.perf_counter() - t0
        if dt > min_time:
            return dt / (reps * n_points)


def naive_mwright(x, nu, terms=300):
    n = np.arange(terms)[:, None]
    with np.errstate(all="ignore"):
        logfact = scipy.special.gammaln(n + 1)
        terms_ = (-x[None, :]) ** n * np.exp(-logfact) * scipy.special.rgamma(1 - nu - nu * n)
        return terms_.sum(axis=0)


def naive_neutral(x, alpha):
    with np.errstate(all="ignore"):
        return (
            x ** (alpha - 1)
            * math.sin(math.pi * alpha / 2)
            / (1 + 2 * x**alpha * math.cos(math.pi * alpha / 2) + x ** (2 * alpha))
            / math.pi
        )


def naive_green(x, a, b, terms=200):
    out = np.empty_like(x)
    with np.errstate(all="ignore"):
        for i, xi in enumerate(x):
            if b < a:
                m = np.arange(terms)
                k = 2 * m + 1
                ta = (-1.0) ** m * np.exp(2 * m * np.log(xi) - scipy.special.gammaln(2 * m + 1)) / (
                    a * np.sin(np.pi * k / a)
                ) * scipy.special.rgamma(1 - b * k / a)
                j = np.arange(1, terms + 1)
                tb = (
                    (-1.0) ** (j + 1)
                    * np.exp((a * j - 1) * np.log(xi))
                    * scipy.special.rgamma(a * j)
                    * scipy.special.rgamma(1 - b * j)
                    / (2 * np.cos(np.pi * a * j / 2))
                )
                out[i] = np.nansum(ta) + np.nansum(tb)
            else:
                j = np.arange(1, terms + 1)
                t = (-1.0) ** (j + 1) * np.sin(np.pi * a * j / 2) * np.exp(
                    scipy.special.gammaln(1 + a * j) - scipy.special.gammaln(1 + b * j) - a * j * np.log(xi)
                )
                out[i] = t.sum() / (np.pi * xi)
    return out


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="fewer mpmath evaluations")
    args = parser.parse_args(argv)
    data = np.load(ROOT / "tests" / "data" / "special_reference.npz")
    rows = []  # (function, parameter, method, time per eval, max err, median err)

    # ------------------------------------------------------------- M-Wright
    for nu in (1 / 3, 0.5, 0.7, 0.9, 0.99):
        sel = np.isclose(data["mwright_nu"], nu)
        x = np.ascontiguousarray(data["mwright_x"][sel])
        want = data["mwright_value"][sel]
        interp = mwright_interpolant(nu)
        big = np.tile(x, 20000 // len(x) + 1)
        t = _time_per_eval(lambda: interp.evaluate(big, log=False), big.size)
        e = _rel(interp.evaluate(x, log=False), want)
        rows.append(("mwright", f"nu={nu:.3g}", "granstat", t, e.max(), np.median(e)))
        tab = mwright_tables(nu)
        t = _time_per_eval(lambda: tab.log_direct(x), x.size)
        e = _rel(np.exp(tab.log_direct(x)), want)
        rows.append(("mwright", f"nu={nu:.3g}", "granstat-direct", t, e.max(), np.median(e)))
        t = _time_per_eval(lambda: naive_mwright(x, nu), x.size)
        e = _rel(naive_mwright(x, nu), want)
        rows.append(("mwright", f"nu={nu:.3g}", "naive", t, e.max(), np.median(e)))
        sub = slice(None, None, 3 if args.quick else 1)
        t0 = time.perf_counter()
        got = [float(ref._mwright_series(xi, nu, 30)) if ref._series_terms_needed(xi, nu, 30) <= 3000 else float(ref._mwright_integral(xi, nu, 30)) for xi in x[sub]]
        t = (time.perf_counter() - t0) / len(got)
        e = _rel(got, want[sub])
        rows.append(("mwright", f"nu={nu:.3g}", "mpmath-30", t, e.max(), np.median(e)))

    # ------------------------------------------------------------- neutral
    for alpha in (1.0, 1.7, 1.95, 1.999999):
        sel = np.isclose(data["neutral_alpha"], alpha)
        x = data["neutral_x"][sel]
        want = data["neutral_value"][sel]
        keep = want > 1e-300
        x, want = x[keep], want[keep]
        big = np.tile(x, 20000 // len(x) + 1)
        t = _time_per_eval(lambda: neutral_density(big, alpha), big.size)
        e = _rel(neutral_density(x, alpha), want)
        rows.append(("neutral_density", f"alpha={alpha!r}", "granstat", t, e.max(), np.median(e)))
        t = _time_per_eval(lambda: naive_neutral(big, alpha), big.size)
        e = _rel(naive_neutral(x, alpha), want)
        rows.append(("neutral_density", f"alpha={alpha!r}", "naive", t, e.max(), np.median(e)))
        t0 = time.perf_counter()
        got = [float(ref.neutral_reference(xi, alpha, 30)) for xi in x]
        t = (time.perf_counter() - t0) / len(got)
        rows.append(("neutral_density", f"alpha={alpha!r}", "mpmath-30", t, _rel(got, want).max(), np.median(_rel(got, want))))

    # ------------------------------------------------------------- stfd_green
    if "stfd_alpha" in data.files:
        for a, b in [(1.7, 1.4), (1.45, 0.8), (0.7, 0.9), (0.3, 0.6)]:
            sel = (data["stfd_alpha"] == a) & (data["stfd_beta"] == b)
            x = data["stfd_x"][sel]
            want = data["stfd_value"][sel]
            if x.size == 0:
                continue
            t = _time_per_eval(lambda: stfd_green(x, a, b), x.size, min_time=0.2)
            e = _rel(stfd_green(x, a, b), want)
            rows.append(("stfd_green", f"alpha={a},beta={b}", "granstat", t, e.max(), np.median(e)))
            t = _time_per_eval(lambda: naive_green(x, a, b), x.size)
            e = _rel(naive_green(x, a, b), want)
            rows.append(("stfd_green", f"alpha={a},beta={b}", "naive", t, e.max(), np.median(e)))
            t0 = time.perf_counter()
            got = []
            for xi in x:
                v = ref_stfd.green_reference(xi, a, b, 30)
                got.append(np.nan if v is None else float(v))
            t = (time.perf_counter() - t0) / len(got)
            rows.append(("stfd_green", f"alpha={a},beta={b}", "mpmath-30", t, np.nanmax(_rel(got, want)), np.nanmedian(_rel(got, want))))

    # ------------------------------------------------------------- output
    print("| function | parameters | method | time per evaluation (s) | max rel. error | median rel. error |")
    print("|---|---|---|---|---|---|")
    for f, p, m, t, emax, emed in rows:
        print(f"| {f} | {p} | {m} | {t:.2e} | {emax:.1e} | {emed:.1e} |")
    fig, axes = plt.subplots(1, 3, figsize=(13, 4.2), sharey=True)
    markers = {"granstat": "o", "granstat-direct": "s", "naive": "x", "mpmath-30": "^"}
    colors = {"granstat": "C0", "granstat-direct": "C2", "naive": "C3", "mpmath-30": "C1"}
    for ax, fname in zip(axes, ("mwright", "neutral_density", "stfd_green")):
        for method in markers:
            pts = [(t, max(emax, 1e-17)) for f, p, m, t, emax, _ in rows if f == fname and m == method]
            if not pts:
                continue
            ts, es = zip(*pts)
            es = [min(e, 1e3) for e in es]  # inf / NaN (overflowed series) drawn at the top
            ax.scatter(ts, es, marker=markers[method], color=colors[method], label=method)
        ax.set_xscale("log")
        ax.set_yscale("log")
        ax.set_title(fname)
        ax.set_xlabel("time per evaluation (s)")
        ax.axhline(1e-12 if fname == "mwright" else (1e-14 if fname == "neutral_density" else 1e-8), color="k", lw=0.6, ls="--")
    axes[0].set_ylabel("max relative error over the reference grid")
    axes[0].legend(fontsize=8)
    fig.suptitle("granstat.special: accuracy against run time (one point per parameter value; errors >= 1e3 clipped)")
    fig.tight_layout()
    FIG.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(FIG, dpi=110)
    print(f"\nsaved {FIG.relative_to(ROOT)}")


if __name__ == "__main__":
    main()
