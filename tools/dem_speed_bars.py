"""The DEM's speed beside LAMMPS's, 2D and 3D, as bars: ``docs/_static/dem_speed.png``.

    python tools/dem_speed_bars.py                 # runs both benchmarks, then draws
    python tools/dem_speed_bars.py --from 2d.json 3d.json   # draws from their saved --json outputs

It runs ``benchmarks/dem_lammps.py --json`` (the 1032-sphere steel pack at 490 N, 2D) and
``benchmarks/dem3d_speed.py --json`` (LAMMPS's settled 1500-sphere column, 3D), each of which
times granstat (one core) and LAMMPS (one serial rank) in the same run, interleaved, in
particle-steps per CPU second.  The figure has one pair of bars per dimension (granstat and
LAMMPS) with the ratio and the issue's target written above (3x in 2D, issue 26; 2x in
3D, issue 24), and the machine and load average in the caption line.  The JSON of both runs is
printed, so that the page quoting the figure can quote the run.
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import subprocess
import sys

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(HERE)
OUT = os.path.join(ROOT, "docs", "_static", "dem_speed.png")


def run_json(argv):
    """The last line of a benchmark's standard output, read as JSON."""
    text = subprocess.run([sys.executable, *argv], cwd=ROOT, check=True, capture_output=True, text=True).stdout
    return json.loads(text.strip().splitlines()[-1])


def bars(two, three):
    """(label, granstat, LAMMPS, target) per dimension, in particle-steps per CPU second."""
    cpu = two["particle_steps_per_cpu_second"]
    return [("2D, 1032 particles\n(steel pack, 490 N)", cpu["granstat_1"], cpu["lammps_1"], 3.0),
            ("3D, 1500 spheres\n(LAMMPS's settled column)", three["granstat_particle_steps_per_second"],
             three["lammps_particle_steps_per_second"], 2.0)]


def draw(rows, caption, path):
    import matplotlib

    matplotlib.use("Agg")
    from matplotlib.figure import Figure

    fig = Figure(figsize=(6.4, 4.0))
    ax = fig.subplots()
    width = 0.38
    for k, (label, ours, theirs, target) in enumerate(rows):
        ax.bar(k - width / 2, ours, width, color="#0072B2", label="granstat, 1 core" if k == 0 else None)
        ax.bar(k + width / 2, theirs, width, color="#999999", label="LAMMPS, 1 rank" if k == 0 else None)
        verdict = "met" if ours / theirs >= target else "missed"
        ax.text(k, max(ours, theirs) * 1.03, f"{ours / theirs:.2f}x (target {target:g}x: {verdict})",
                ha="center", va="bottom", fontsize=9)
    ax.set_xticks(range(len(rows)), [r[0] for r in rows], fontsize=9)
    ax.set_ylim(0, max(max(r[1], r[2]) for r in rows) * 1.3)
    ax.set_ylabel("particle-steps per CPU second")
    ax.legend(loc="upper right", fontsize=9, frameon=False)
    ax.set_title(caption, fontsize=8)
    fig.tight_layout()
    fig.savefig(path, dpi=120)


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--from", dest="sources", nargs=2, metavar=("JSON_2D", "JSON_3D"))
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument("--out", default=OUT)
    args = parser.parse_args(argv)
    if args.sources:
        two, three = (json.load(open(p)) for p in args.sources)
    else:
        two = run_json(["benchmarks/dem_lammps.py", "--repeats", str(args.repeats), "--json"])
        three = run_json(["benchmarks/dem3d_speed.py", "--repeats", str(args.repeats), "--json"])
    print(json.dumps({"2d": two, "3d": three}))
    load = max(two.get("load_average", 0.0), three.get("load_average_start", 0.0))
    caption = (f"{platform.processor() or platform.machine()}, {os.cpu_count()} CPUs, load average <= {load:.1f}; "
               f"best of {args.repeats}, same run, interleaved")
    draw(bars(two, three), caption, args.out)
    print(f"wrote {os.path.relpath(args.out, ROOT)}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
