"""Write docs/engines.md: the same P(f) and network statistics for packs made by different engines.

Reads each engine's pack with the source registered for it (``gs.sources.available()``): the
LAMMPS pack that ships with granstat, MercuryDPM's static cubic pack (and its 2D insertion run,
a dense gas, for contrast), and YADE's settled pack when a ``yade`` source is installed (the
fixtures in ``tests/data/yade`` or ``../shared/fixtures/yade``).  An engine whose source is not
registered, or whose files are not there, is listed as skipped, with the reason: after the
``yade`` source is merged, run this again and its column appears.

For each pack (its last snapshot): contacts, particles, walls, the network summary
(``gs.network.summary``: mean coordination with walls, backbone coordination, rattler
fraction), the mean normal force, the share of forces below half the mean and above twice it,
and the maximum-likelihood fits of three models (``gs.fit``: exponential, Gaussian, q) ranked by
AIC.  Writes the page and ``docs/_static/engines_pf.png`` (P(f) of each pack on one log axis).

    python tools/engines_page.py            # rewrites docs/engines.md and the figure
    python tools/engines_page.py --print    # the page on stdout, nothing written
"""

from __future__ import annotations

import argparse
import datetime
import pathlib
import platform
import subprocess
import sys
import warnings

import numpy as np

ROOT = pathlib.Path(__file__).resolve().parents[1]
MODELS = ["exponential", "gaussian", "q"]


def _yade_folder():
    for folder in (ROOT / "tests" / "data" / "yade", ROOT.parent / "shared" / "fixtures" / "yade",
                   pathlib.Path("/work/shared/fixtures/yade")):
        if (folder / "yade_settled_s1-interactions.txt").exists():
            return folder
    return None


def packs():
    """(label, engine, source, path, options, note) of every pack the page compares."""
    import granstat as gs

    lammps = gs.data.lammps_pack()
    mercury = gs.data.mercurydpm_run()
    yade = _yade_folder()
    out = [
        ("LAMMPS 2D pack", "LAMMPS", "lammps", lammps / "contacts.granular.dump.gz",
         {"preset": "lammps-granular", "atoms": str(lammps / "atoms.granular.dump.gz")},
         "320 steel spheres in x-y, `pair_style granular`, piston load 0.40 N (the last of three)"),
        ("MercuryDPM cubic pack", "MercuryDPM", "mercurydpm", mercury / "CubicPackingSelfTest.restart", {},
         "MercuryDPM self-test: 125 unit spheres, simple cubic, on a floor under gravity (static)"),
        ("MercuryDPM insertion (gas)", "MercuryDPM", "mercurydpm",
         mercury / "PolydisperseInsertionBoundarySelfTest.restart", {},
         "MercuryDPM self-test: 127 bidisperse discs in a 2D box, no gravity: a dense gas, not a pack"),
        ("YADE settled pack", "YADE", "yade",
         (yade / "yade_settled_s1-interactions.txt") if yade else None,
         {"bodies": str(yade / "yade_settled_s1-bodies.txt")} if yade else {},
         "YADE 2023.02a: 400 spheres settled by gravity in a 40 mm box (Cundall-Strack, friction 30 deg)"),
    ]
    return out


def statistics(ds):
    """The page's numbers for the last snapshot of ``ds``."""
    import granstat as gs

    k = ds.sizes["snapshot"] - 1
    one = ds.granstat.snapshot(k)
    force = np.asarray(one.normal_force.values, dtype=float)
    mean = force.mean()
    f = force / mean
    summary = gs.network.summary(one)
    floor = float(gs.network.walls(one).normal_load.sel(wall="bottom").values[0])
    walls = int((np.asarray(one.particle_j.values) < 0).sum()) if "particle_j" in one.variables else 0
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        report = gs.fit(one, models=MODELS, method="mle")
    table = report.table.sort_values("aic")
    fits = []
    for _, row in table.iterrows():
        fits.append((row["model"], float(row["aic"]), float(row.get("ks_stat", np.nan))))
    return {
        "contacts": int(force.size), "particles": int(one.sizes.get("particle", 0)), "wall_contacts": walls,
        "z_mean": float(summary.z_mean.values[0]), "z_backbone": float(summary.z_backbone.values[0]),
        "rattlers": float(summary.rattler_fraction.values[0]), "mean_force": float(mean),
        "below_half": float((f < 0.5).mean()), "above_two": float((f > 2.0).mean()),
        "distinct": int(np.unique(np.round(f, 6)).size), "fits": fits, "f": f, "floor": floor,
        "zmin": int(summary.zmin.values[0]) if "zmin" in summary else None,
    }


def _commit() -> str:
    try:
        return subprocess.run(["git", "rev-parse", "--short", "HEAD"], cwd=ROOT, capture_output=True, text=True,
                              check=True).stdout.strip()
    except (OSError, subprocess.CalledProcessError):
        return "unknown"


def page(rows, skipped, figure: str | None) -> str:
    lines = [
        "# One pack, three engines: P(f) and the network side by side",
        "",
        "The same statistics of packs made by different DEM engines, each read by its granstat source",
        "(`gs.load`), computed by the same code: the network summary (`gs.network.summary`) and the",
        "maximum-likelihood fits of three models of P(f), f = F/⟨F⟩ (`gs.fit`, ranked by AIC). Each",
        "column is the last snapshot of the engine's own output files. This page is written by",
        "`python tools/engines_page.py`, which reads the packs with whatever sources are registered:",
        "run it again after installing a source and its column appears.",
        "",
        f"Generated at commit `{_commit()}` on {datetime.date.today().isoformat()} "
        f"({platform.machine()}, Python {platform.python_version()}).",
        "",
        "## The packs",
        "",
        "| pack | source | what it is |",
        "|---|---|---|",
    ]
    for label, engine, source, path, stats, note in rows:
        lines.append(f"| {label} | `{source}`: `{path.name}` | {note} |")
    for label, reason in skipped:
        lines.append(f"| {label} | skipped | {reason} |")
    lines += ["", "## The statistics", "", "| | " + " | ".join(r[0] for r in rows) + " |",
              "|---|" + "---|" * len(rows)]

    def row(name, fmt):
        lines.append(f"| {name} | " + " | ".join(fmt(r[4]) for r in rows) + " |")

    row("contacts (with walls)", lambda s: f"{s['contacts']} ({s['wall_contacts']})")
    row("particles", lambda s: str(s["particles"]))
    row("mean coordination z (walls counted)", lambda s: f"{s['z_mean']:.3f}")
    row("backbone coordination", lambda s: f"{s['z_backbone']:.3f}")
    row("rattler fraction (zmin)", lambda s: f"{s['rattlers']:.3f} ({s['zmin']})")
    row("normal load on the bottom wall", lambda s: f"{s['floor']:.4g}")
    row("mean normal force ⟨F⟩ (N, or the run's unit)", lambda s: f"{s['mean_force']:.4g}")
    row("share of f < 0.5", lambda s: f"{s['below_half']:.3f}")
    row("share of f > 2", lambda s: f"{s['above_two']:.3f}")
    row("distinct values of f", lambda s: str(s["distinct"]))
    row("best model by AIC", lambda s: s["fits"][0][0])
    row("AIC: " + ", ".join(MODELS), lambda s: ", ".join(
        f"{dict((m, a) for m, a, _ in s['fits']).get(m, float('nan')):.1f}" for m in MODELS))
    row("KS statistic of the best", lambda s: f"{s['fits'][0][2]:.3f}")
    lines += [""]
    if figure:
        lines += [f"![P(f) of each pack, f = F/⟨F⟩, on a log axis]({figure})", ""]
    lines += ["## Reading it", ""]
    for label, engine, source, path, stats, note in rows:
        if stats["distinct"] <= 10:
            lines.append(f"* {label}: its {stats['contacts']} forces take only {stats['distinct']} distinct values "
                         f"(a lattice whose layers carry equal forces): its P(f) is a few spikes, which no smooth "
                         f"model describes, whichever ranks first.")
        if stats["rattlers"] > 0.5:
            lines.append(f"* {label}: {stats['rattlers']:.0%} of the particles have fewer than zmin = "
                         f"{stats['zmin']} contacts (the rattler criterion: 2 with friction, d + 1 without), so "
                         f"there is no backbone by that criterion (mean coordination {stats['z_mean']:.2f}).")
        lines.append(f"* {label}: the bottom wall carries {stats['floor']:.6g} (the sum of its contacts' normal "
                     f"forces).")
    lines += [
        "* The fits rank three one- or two-parameter models only (exponential, Gaussian, q); `gs.fit`",
        "  with `models=\"all\"` fits the fractional models of the paper too.",
        "",
    ]
    return "\n".join(lines)


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--print", action="store_true", help="print the page, write nothing")
    args = parser.parse_args(argv)

    import granstat as gs

    available = set(gs.sources.available())
    rows, skipped = [], []
    for label, engine, source, path, options, note in packs():
        if source not in available:
            skipped.append((label, f"no `{source}` source is registered here (`granstat sources`)"))
            continue
        if path is None or not pathlib.Path(path).exists():
            skipped.append((label, f"its files are not here ({path})"))
            continue
        ds = gs.load(path, source=source, **options)
        rows.append((label, engine, source, pathlib.Path(path), statistics(ds), note))
    figure = None
    if not args.print and rows:
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt

        fig, ax = plt.subplots(figsize=(6.4, 4.2))
        for label, _, _, _, stats, _ in rows:
            f = stats["f"]
            if stats["distinct"] <= 10:  # a lattice's few force values: their shares, not a density
                values, counts = np.unique(np.round(f, 6), return_counts=True)
                ax.semilogy(values, counts / f.size, "x", ms=7, mew=2,
                            label=f"{label}: {values.size} values, share of the {stats['contacts']} contacts")
                continue
            edges = np.linspace(0, max(4.0, float(f.max()) + 0.1), 25)
            density, _ = np.histogram(f, bins=edges, density=True)
            centres = 0.5 * (edges[1:] + edges[:-1])
            keep = density > 0
            ax.semilogy(centres[keep], density[keep], "o-", ms=3, label=f"{label} ({stats['contacts']} contacts)")
        ax.set_xlabel("f = F / <F>")
        ax.set_ylabel("P(f)")
        ax.legend(fontsize=8)
        fig.tight_layout()
        target = ROOT / "docs" / "_static" / "engines_pf.png"
        fig.savefig(target, dpi=110)
        figure = "_static/engines_pf.png"
    text = page(rows, skipped, figure)
    if args.print:
        print(text)
    else:
        (ROOT / "docs" / "engines.md").write_text(text)
        print(f"wrote docs/engines.md ({len(rows)} packs, {len(skipped)} skipped)", file=sys.stderr)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
