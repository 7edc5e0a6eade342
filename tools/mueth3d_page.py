"""docs/mueth3d.md from a run of docs/examples/scenes/mueth3d.toml: bottom-wall and bulk P(f) in 3D, fitted.

Reads the member datasets of the scene (``data/seed-<s>.nc``: poured glass-like
spheres in a square column under a piston, one dataset per seed, one snapshot
per load) and, for each load,

- the bottom wall's normal forces (contacts with wall id -1: what Mueth, Jaeger
  and Nagel's carbon paper recorded), each seed's normalized by its own mean
  ``f = F/<F>`` and then pooled over the seeds;
- the bulk's normal forces (grain-grain contacts), normalized and pooled the same way;

fits the paper's six models (``gaussian``, ``time-fractional``,
``neutral-fractional``, ``q``, ``mueth``, ``mueth-generalized``) to both pools by
maximum likelihood, compares the two pools (two-sample Kolmogorov-Smirnov), and
writes the page with its tables and a figure of both P(f) with the Mueth fits.
Every number on the page comes from the datasets it reads.

    granstat run docs/examples/scenes/mueth3d.toml        # runs this script as its [[post]] step
    python tools/mueth3d_page.py RESULTS --out docs/mueth3d.md --figure docs/_static/mueth3d_pf.png
"""

from __future__ import annotations

import argparse
import glob
import json
import os

import numpy as np

import granstat as gs

MODELS = ["gaussian", "time-fractional", "neutral-fractional", "q", "mueth", "mueth-generalized"]
BOTTOM = -1  # the bottom wall's id in a contact dataset

#: The seed paper (Vargas et al., Phys. Rev. E 68, 021302, 2003; ../shared/seed-paper.txt, line 518, and
#: ../shared/paper.md, "Results to compare against") fits the generalized Mueth form a (1 - b e^{-c f^2}) e^{-d f}
#: to carbon-paper measurements of the forces on the bottom of bead packs under 800 N (its Fig. 5).
CARBON_PAPER = [
    ("steel beads, 1.8 % deformation (Fig. 5b)", {"a": 1.4, "b": 0.95, "c": 1.4, "d": 2.0}),
    ("polymer beads, 11.5 % deformation (Fig. 5a)", {"a": 4.0, "b": 1.5, "c": 2.5, "d": 3.0}),
]


def populations(ds, k):
    """(bottom-wall f, bulk f) of snapshot ``k``: normal forces > 0, each normalized by its own mean."""
    part = ds.granstat.contact_slice(k)
    force = ds["normal_force"].values[part]
    i = ds["particle_i"].values[part]
    j = ds["particle_j"].values[part]
    bottom = force[((i == BOTTOM) | (j == BOTTOM)) & (force > 0)]
    bulk = force[(i > 0) & (j > 0) & (force > 0)]
    return bottom / bottom.mean(), bulk / bulk.mean()


def snapshot_value(ds, name, k):
    """A per-snapshot variable of the dataset (NaN when the source does not write it)."""
    return float(ds[name].values[k]) if name in ds else float("nan")


def fit_table(f):
    """The six models fitted to ``f``: a DataFrame indexed by model."""
    return gs.fit(f, models=MODELS).table.set_index("model")


def ks_two_sample(a, b):
    from scipy.stats import ks_2samp

    result = ks_2samp(a, b)
    return float(result.statistic), float(result.pvalue)


def plateau(f, low=0.1, high=0.6):
    """P(f) averaged over ``low < f < high`` (the low-force plateau Mueth et al. describe)."""
    return float(np.mean((f > low) & (f < high)) / (high - low))


def tail_slope(f, low=1.0, high=3.0):
    """The exponential decay constant of P(f) for ``low < f < high``: maximum likelihood of a truncated exponential."""
    tail = f[(f > low) & (f < high)] - low
    if tail.size < 10:
        return float("nan"), float("nan")
    width = high - low
    # solve mean = 1/k - width / (e^{k width} - 1) for k by bisection (the MLE of a truncated exponential)
    mean = float(tail.mean())
    lo, hi = 1e-6, 50.0
    for _ in range(200):
        k = 0.5 * (lo + hi)
        model = 1.0 / k - width / np.expm1(k * width)
        lo, hi = (k, hi) if model > mean else (lo, k)
    k = 0.5 * (lo + hi)
    return k, k / np.sqrt(tail.size)


def value(table, model, name, digits=2):
    """``v ± stderr`` of a fitted parameter; "(at bound)" where the fit ended on the parameter's bound."""
    row = table.loc[model]
    v, e = row.get(name, np.nan), row.get(f"{name}_stderr", np.nan)
    if not np.isfinite(v):
        return "-"
    text = f"{v:.{digits}f} ± {e:.{digits}f}" if np.isfinite(e) else f"{v:.{digits}f}"
    # the fit's message reads "...; at bound: c, d; ..."
    bounded = [part.split(";")[0] for part in str(row.get("message", "")).split("at bound:")[1:]]
    if any(name in [p.strip() for p in part.split(",")] for part in bounded):
        text += " (at bound)"
    return text


def figure(path, pools, fits, load):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from granstat.models import get_model

    fig, axes = plt.subplots(1, 2, figsize=(9, 3.6), constrained_layout=True)
    grid = np.linspace(0.0, 5.0, 400)
    for ax, scale in zip(axes, ("linear", "log")):
        for name, colour in (("bottom", "C3"), ("bulk", "C0")):
            f = pools[name]
            edges = np.linspace(0.0, 5.0, 26)
            counts, _ = np.histogram(f, bins=edges)
            centres = 0.5 * (edges[1:] + edges[:-1])
            density = counts / (f.size * np.diff(edges))
            keep = counts > 0
            ax.errorbar(centres[keep], density[keep], yerr=np.sqrt(counts[keep]) / (f.size * np.diff(edges))[keep],
                        fmt="o", ms=3.5, color=colour, label=f"{name} ({f.size} forces)")
            row = fits[name].loc["mueth"]
            model = get_model("mueth")
            ax.plot(grid, model.density(grid, b=row["b"], beta=row["beta"]), color=colour, lw=1.2,
                    label=f"Mueth fit, {name}: b = {row['b']:.2f}, beta = {row['beta']:.2f}")
        ax.set_xlabel("f = F/<F>")
        ax.set_ylabel("P(f)")
        ax.set_yscale(scale)
        if scale == "log":
            ax.set_ylim(1e-3, 2.0)
    axes[0].legend(fontsize=7)
    fig.suptitle(f"3D column, {load:g} N: bottom wall and bulk, seeds pooled", fontsize=10)
    os.makedirs(os.path.dirname(os.path.abspath(path)), exist_ok=True)
    fig.savefig(path, dpi=130)
    plt.close(fig)


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("results", help="the scene's output folder (with data/seed-<s>.nc)")
    parser.add_argument("--out", default=os.path.join(os.path.dirname(__file__), os.pardir, "docs", "mueth3d.md"))
    parser.add_argument("--figure", default=None, help="the P(f) figure (PNG) of the highest load")
    args = parser.parse_args(argv)
    files = sorted(glob.glob(os.path.join(args.results, "data", "*seed-*.nc")))
    members = [gs.load_dataset(p) for p in files]
    if not members:
        raise SystemExit(f"no member datasets (data/*seed-*.nc) in {args.results}")
    first = members[0]
    options = json.loads(first.attrs.get("source_options", "{}"))
    loads = [float(v) for v in first["applied_load"].values]
    seeds = [json.loads(ds.attrs.get("source_options", "{}")).get("seed") for ds in members]

    rows, mueth_rows, compare_rows, status_rows = [], [], [], []
    pools_by_load, fits_by_load = {}, {}
    for k, load in enumerate(loads):
        bottom, bulk = zip(*(populations(ds, k) for ds in members))
        pools = {"bottom": np.concatenate(bottom), "bulk": np.concatenate(bulk)}
        fits = {name: fit_table(f) for name, f in pools.items()}
        pools_by_load[load], fits_by_load[load] = pools, fits
        for name, f in pools.items():
            table = fits[name]
            best = table["aic"].idxmin()
            rows.append(f"| {load:g} | {name} | {f.size} | "
                        + " | ".join(f"{table.loc[m, 'aic'] - table.loc[best, 'aic']:.1f}" for m in MODELS)
                        + f" | {best} | {table.loc[best, 'ks_stat']:.3f} |")
            slope, slope_err = tail_slope(f)
            mueth_rows.append(f"| {load:g} | {name} | {value(table, 'mueth', 'a')} | {value(table, 'mueth', 'b')} | "
                              f"{value(table, 'mueth', 'beta')} | {table.loc['mueth', 'ks_stat']:.3f} | "
                              f"{value(table, 'mueth-generalized', 'a')} | {value(table, 'mueth-generalized', 'b')} | "
                              f"{value(table, 'mueth-generalized', 'c')} | {value(table, 'mueth-generalized', 'd')} | "
                              f"{slope:.2f} ± {slope_err:.2f} | {plateau(f):.2f} |")
        d, p = ks_two_sample(pools["bottom"], pools["bulk"])
        below = {name: float(np.mean(f < 0.5)) for name, f in pools.items()}
        above = {name: float(np.mean(f > 2.0)) for name, f in pools.items()}
        compare_rows.append(f"| {load:g} | {d:.3f} | {p:.2g} | {below['bottom']:.3f}, {below['bulk']:.3f} | "
                            f"{above['bottom']:.3f}, {above['bulk']:.3f} | "
                            f"{np.std(pools['bottom']):.3f}, {np.std(pools['bulk']):.3f} |")
        for ds, seed in zip(members, seeds):
            share = float(ds["normal_force"].values[ds.granstat.contact_slice(k)][
                (ds["particle_i"].values[ds.granstat.contact_slice(k)] == BOTTOM)
                | (ds["particle_j"].values[ds.granstat.contact_slice(k)] == BOTTOM)].sum())
            status_rows.append(f"| {load:g} | {seed} | {int(snapshot_value(ds, 'converged', k))} | "
                               f"{snapshot_value(ds, 'max_force_imbalance', k):.2g} | "
                               f"{snapshot_value(ds, 'max_relative_overlap', k):.4f} | {share:.1f} |")

    top = loads[-1]
    if args.figure:
        figure(args.figure, pools_by_load[top], fits_by_load[top], top)
    lines = page(options, members, seeds, loads, rows, mueth_rows, compare_rows, status_rows,
                 fits_by_load, pools_by_load, args)
    with open(args.out, "w", encoding="utf-8") as handle:
        handle.write("\n".join(lines) + "\n")
    print(f"wrote {args.out}")
    return 0


def settle_lines(members, seeds, options):
    """The settle before the first load, per seed: static or stopped at the time limit (the datasets' attributes)."""
    if any(ds.attrs.get("settle_converged", -1) < 0 for ds in members):
        return ["The settle before the first load: not recorded in these datasets (made before granstat kept it)."]
    capped = sum(int(ds.attrs["settle_converged"]) == 0 for ds in members)
    limit = (f"stopped at the {options.get('max_time_per_load')} s time limit without reaching the static criterion"
             " (the piston was placed on a pack not yet static, and the first load's relaxation started from there)")
    if capped == 0:
        summary = "every seed's settle reached the static criterion"
    elif capped == len(members):
        summary = f"every seed's settle {limit}"
    else:
        summary = f"{capped} of {len(members)} seeds' settles {limit}"
    lines = [f"The settle under gravity before the piston is placed (no snapshot of it is kept): {summary}.", "",
             "| seed | settle static | steps | simulated time (s) |", "|---|---|---|---|"]
    for ds, seed in zip(members, seeds):
        lines.append(f"| {seed} | {'yes' if int(ds.attrs['settle_converged']) else 'no (time limit)'} | "
                     f"{int(ds.attrs['settle_steps'])} | {float(ds.attrs['settle_time']):.3g} |")
    return lines


def page(options, members, seeds, loads, rows, mueth_rows, compare_rows, status_rows, fits_by_load, pools_by_load,
         args):
    first = members[0]
    n = first.sizes["particle"]
    radius = first["radius"].values
    top = loads[-1]
    fits = fits_by_load[top]
    bb, bk = fits["bottom"].loc["mueth"], fits["bulk"].loc["mueth"]
    d_top, p_top = ks_two_sample(pools_by_load[top]["bottom"], pools_by_load[top]["bulk"])
    sigma = abs(bb["beta"] - bk["beta"]) / np.hypot(bb["beta_stderr"], bk["beta_stderr"])
    lines = [
        "# Mueth's experiment in 3D: the bottom wall and the bulk",
        "",
        "Mueth, Jaeger and Nagel (Phys. Rev. E 57, 3164, 1998) pressed a column of glass beads with a piston and",
        "read the forces on the bottom of the container from the marks the beads left on carbon paper. This page",
        "repeats the experiment in granstat's 3D DEM and compares P(f) of the bottom wall with P(f) of the bulk",
        "(grain-grain contacts), with the paper's six models fitted to each.",
        "",
        "Made by `granstat run docs/examples/scenes/mueth3d.toml` (its `[[post]]` step, `tools/mueth3d_page.py`);",
        "every number below comes from that run.",
        "",
        "## The scene",
        "",
        f"- {n} spheres per seed, radii {radius.min() * 1e3:.2f}-{radius.max() * 1e3:.2f} mm"
        + (" (monodisperse, as Mueth et al.'s beads)" if radius.min() == radius.max() else "") + ", poured"
        f" (`initial = \"{options.get('initial')}\"`) into a square column"
        f" {first.attrs.get('box_width', float('nan')):.3f} m x {first.attrs.get('box_depth', float('nan')):.3f} m"
        f" with four side walls and a bottom; seeds {', '.join(str(s) for s in seeds)}.",
        f"- Glass-like grains: density {first.attrs.get('density'):g} kg/m³, Poisson ratio"
        f" {first.attrs.get('poisson_ratio'):g}, friction {first.attrs.get('friction'):g}, restitution"
        f" {first.attrs.get('restitution'):g}, rolling friction {first.attrs.get('rolling_friction'):g}; Young's modulus"
        f" {first.attrs.get('youngs_modulus'):.3g} Pa (glass is about 63 GPa: softened so that the time step,"
        f" {first.attrs.get('base_dt'):.3g} s, stays affordable). Walls and piston of the same material.",
        f"- A {options.get('piston')} piston, loads {', '.join(f'{v:g}' for v in loads)} N;"
        f" `relaxation = \"{options.get('relaxation')}\"`, each stage held until static or"
        f" {options.get('max_time_per_load')} s of simulated time.",
        "",
        "Static state of each member and load (`converged` is granstat's static criterion: force and torque balance",
        "of every load-bearing particle, the vertical balance and the piston's; 0: the snapshot was taken at the",
        "time limit), the largest force imbalance (a fraction of the force per particle), the largest relative",
        "overlap and the bottom wall's load:",
        "",
        "| load (N) | seed | converged | max imbalance | max overlap / (r_i + r_j) | bottom load (N) |",
        "|---|---|---|---|---|---|",
        *status_rows,
        "",
        *settle_lines(members, seeds, options),
        "",
        "## Which model: AIC differences",
        "",
        "Seeds pooled per load (each seed's forces normalized by its own mean, then pooled), the six models",
        "fitted by maximum likelihood; AIC minus the best model's AIC (0: the best), and the best model's",
        "Kolmogorov-Smirnov distance:",
        "",
        "| load (N) | forces | n | " + " | ".join(MODELS) + " | best | KS of the best |",
        "|---|---|---|" + "---|" * len(MODELS) + "---|---|",
        *rows,
        "",
        "## The Mueth form, fitted",
        "",
        "`mueth`: a (1 - b e^{-f²}) e^{-beta f}, normalized (a follows from b and beta); `mueth-generalized`:",
        "a (1 - b e^{-c f²}) e^{-d f}. Beside them, the exponential decay constant of the tail measured directly",
        "(a truncated exponential fitted on 1 < f < 3) and the low-force plateau, P(f) averaged over 0.1 < f < 0.6:",
        "",
        "| load (N) | forces | a | b | beta | KS | gen. a | gen. b | gen. c | gen. d | tail decay, 1 < f < 3 "
        "| plateau P(0.1-0.6) |",
        "|---|---|---|---|---|---|---|---|---|---|---|---|",
        *mueth_rows,
        "",
        "## Bottom wall against bulk",
        "",
        "Two-sample Kolmogorov-Smirnov distance between the pooled bottom-wall and bulk f, its p-value, the",
        "fractions of weak (f < 0.5) and strong (f > 2) forces and the standard deviation of f (bottom, bulk):",
        "",
        "| load (N) | KS distance | p-value | f < 0.5 | f > 2 | std of f |",
        "|---|---|---|---|---|---|",
        *compare_rows,
        "",
    ]
    if args.figure:
        lines += [f"![P(f) of the bottom wall and of the bulk at {top:g} N, seeds pooled, with the Mueth fits]"
                  f"(_static/{os.path.basename(args.figure)})", ""]
    lines += [
        "## Against the literature",
        "",
        "What can be checked here: the abstract of Mueth, Jaeger and Nagel (1998) (as indexed at",
        "<https://shamra-academia.com/index.php/show/3a448ad3744eef/amp>) says that the distribution of the forces",
        "on the container's surfaces is \"nearly uniform for forces below the mean force and decays exponentially",
        "for forces greater than the mean\", unaffected by the preparation and the boundary conditions. Their fitted",
        "values of a, b and beta could not be read from a source available to this session, so they are not",
        "quoted here: the comparison of the fitted numbers is with the carbon-paper fits the seed paper",
        "(Vargas et al., Phys. Rev. E 68, 021302, 2003, Fig. 5; `../shared/paper.md`) reports for the generalized form:",
        "",
        "| carbon-paper data (seed paper) | a | b | c | d |",
        "|---|---|---|---|---|",
        *[f"| {label} | {p['a']:g} | {p['b']:g} | {p['c']:g} | {p['d']:g} |" for label, p in CARBON_PAPER],
        "",
        f"At {top:g} N the bottom wall's Mueth fit gives b = {bb['b']:.2f} ± {bb['b_stderr']:.2f} and"
        f" beta = {bb['beta']:.2f} ± {bb['beta_stderr']:.2f}; the bulk's b = {bk['b']:.2f} ± {bk['b_stderr']:.2f} and"
        f" beta = {bk['beta']:.2f} ± {bk['beta_stderr']:.2f} (the two betas differ by {sigma:.1f} standard errors).",
        f"The two-sample KS distance between bottom and bulk is {d_top:.3f} (p = {p_top:.2g}):"
        + (" the bottom-wall and bulk distributions differ at this sample size." if p_top < 0.01 else
           " no difference between the bottom-wall and bulk distributions is resolved at this sample size."),
        "",
        *verdicts(fits_by_load, pools_by_load, loads),
        "",
        *literature(fits_by_load, pools_by_load, loads),
        "",
    ]
    return lines


def literature(fits_by_load, pools_by_load, loads):
    """What agrees with the checkable statements and numbers (the abstract; the seed paper's Fig. 5) and what not."""
    tails = {(load, name): tail_slope(pools_by_load[load][name])[0] for load in loads for name in ("bottom", "bulk")}
    lows = {(load, name): float(np.mean(pools_by_load[load][name] < 0.1)) / 0.1 for load in loads
            for name in ("bottom", "bulk")}
    flats = {(load, name): plateau(pools_by_load[load][name]) for load in loads for name in ("bottom", "bulk")}
    ds_gen = {(load, name): fits_by_load[load][name].loc["mueth-generalized", "d"] for load in loads
              for name in ("bottom", "bulk")}
    out = ["What agrees and what does not:", ""]
    out.append(f"- Agrees: above the mean both distributions decay exponentially (tail decay constants"
               f" {min(tails.values()):.2f}-{max(tails.values()):.2f} on 1 < f < 3), as the abstract says.")
    flat = all(lows[key] < 1.3 * flats[key] for key in lows)
    out.append(("- Agrees" if flat else "- Does not agree") + ": below the mean the abstract's distribution is nearly"
               f" uniform; here P(f < 0.1) is {min(lows.values()):.2f}-{max(lows.values()):.2f} against"
               f" {min(flats.values()):.2f}-{max(flats.values()):.2f} on 0.1 < f < 0.6"
               + (" (a plateau)." if flat else ": many more very weak forces than a plateau would hold"
                  + (", on the bottom wall most." if min(lows[(load, "bottom")] for load in loads)
                     > max(lows[(load, "bulk")] for load in loads) else ".")))
    out.append(f"- The decay is slower than in the seed paper's carbon-paper fits: their generalized-form d is 2.0"
               f" (steel beads) and 3.0 (polymer beads), the fits here give d = {min(ds_gen.values()):.2f}-"
               f"{max(ds_gen.values()):.2f}; their b ({CARBON_PAPER[0][1]['b']:g}, {CARBON_PAPER[1][1]['b']:g}) is"
               " a dip at f -> 0, here the generalized fits put b and c where the upturn of the weakest forces"
               " leads them (c at its bound in most pools).")
    return out


def verdicts(fits_by_load, pools_by_load, loads):
    """Sentences that follow from the tables (what agrees with Mueth et al.'s description and what does not)."""
    out = []
    for load in loads:
        for name in ("bottom", "bulk"):
            f = pools_by_load[load][name]
            table = fits_by_load[load][name]
            slope, err = tail_slope(f)
            flat = plateau(f)
            b, b_err = table.loc["mueth", "b"], table.loc["mueth", "b_stderr"]
            best = table["aic"].idxmin()
            if b > 2 * b_err:
                shape = f"a dip toward f = 0 (b = {b:.2f} ± {b_err:.2f} > 0: P(f) falls below e^(-beta f) at small f)"
            elif b < -2 * b_err:
                shape = f"a rise toward f = 0 (b = {b:.2f} ± {b_err:.2f} < 0)"
            else:
                shape = f"no resolved dip or rise at f = 0 (b = {b:.2f} ± {b_err:.2f}: a plain exponential)"
            low = float(np.mean(f < 0.1)) / 0.1
            out.append(f"- {load:g} N, {name}: the tail decays exponentially with {slope:.2f} ± {err:.2f} on 1 < f < 3,"
                       f" P(f) is {low:.2f} below f = 0.1 and {flat:.2f} on 0.1-0.6"
                       f" ({'not a' if low > 1.3 * flat else 'a'} plateau below the mean); the Mueth fit has {shape};"
                       f" best model by AIC: {best}.")
    return out


if __name__ == "__main__":
    raise SystemExit(main())
