"""Contact rows per second of the mercurydpm reader against the LAMMPS reader, on files of the same size.

Makes, in /tmp (never in the repository), a synthetic MercuryDPM run — a
``.fstat`` of several frames (16 columns, every pair written twice, 10
significant digits as MercuryDPM writes them, wall rows with a negative j)
and its ``.data`` (14 columns per particle) — and a LAMMPS ``dump local``
file of the same number of bytes (``benchmarks/lammps_read.py``'s file: 20
columns of ``compute property/local`` + ``compute pair/local``).  Then it
times, interleaved over ``--repeat`` repetitions, in this one process after a
warm-up read of each (numba compiled, imports done):

* ``gs.load(run.fstat)``: the whole mercurydpm source (parsing, joining the
  ``.data``, keeping one row of each pair, forces on i, branch vectors,
  walls, the canonical dataset and its validation);
* ``gs.load(dump, source="lammps", preset="lammps-granular")``: the whole
  LAMMPS source on its file.

Prints the file rows per second of each (rows of the ``.fstat``: both rows of
a pair count, as both are parsed) and the ratio mercurydpm / LAMMPS (median
of the per-repetition ratios), on wall-clock time and on CPU time (every
thread's: what threads cost where the machine's cores are taken by other
work); ``--json`` prints one JSON object.

    python benchmarks/mercurydpm_read.py --mb 60 --repeat 5
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import statistics
import sys
import tempfile
import time

import numpy as np

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from lammps_read import make_file as make_lammps_file  # noqa: E402
from timing import best_of  # noqa: E402


def make_mercurydpm(folder: str, target_mb: float, particles: int, seed: int = 1) -> tuple[str, int, int]:
    """Write run.fstat and run.data; returns (fstat path, its rows, its bytes)."""
    rng = np.random.default_rng(seed)
    side = int(round(particles ** (1 / 3)))
    n = side ** 3
    grid = np.stack(np.meshgrid(*[np.arange(side)] * 3, indexing="ij"), axis=-1).reshape(-1, 3)
    centre = (grid + 0.5) * 0.999 + rng.normal(scale=1e-4, size=(n, 3))
    radius = np.full(n, 0.5)
    index = np.arange(n).reshape(side, side, side)
    pairs = []
    for axis in range(3):
        a = np.take(index, range(side - 1), axis=axis).ravel()
        b = np.take(index, range(1, side), axis=axis).ravel()
        pairs.append(np.stack([a, b], axis=1))
    pairs = np.concatenate(pairs)
    d = centre[pairs[:, 0]] - centre[pairs[:, 1]]
    dist = np.linalg.norm(d, axis=1)
    normal = d / dist[:, None]
    overlap = 1.0 - dist
    fn = 1e3 * np.abs(overlap) + rng.gamma(2.0, 0.5, size=len(pairs))
    ft = 0.3 * fn * rng.uniform(size=len(pairs))
    tangent = np.cross(normal, [0.0, 0.0, 1.0]) + 1e-12
    tangent /= np.linalg.norm(tangent, axis=1)[:, None]
    point = 0.5 * (centre[pairs[:, 0]] + centre[pairs[:, 1]])
    bottom = index[:, :, 0].ravel()

    def rows(t):
        lines = []
        for k, (i, j) in enumerate(pairs):
            for a, b, s in ((i, j, 1.0), (j, i, -1.0)):
                n_, t_ = s * normal[k], s * tangent[k]
                lines.append(f"{t:.10g} {a} {b} {point[k, 0]:.10g} {point[k, 1]:.10g} {point[k, 2]:.10g} "
                             f"{overlap[k]:.10g} 0 {fn[k]:.10g} {ft[k]:.10g} {n_[0]:.10g} {n_[1]:.10g} {n_[2]:.10g} "
                             f"{t_[0]:.10g} {t_[1]:.10g} {t_[2]:.10g}\n")
        for i in bottom:
            lines.append(f"{t:.10g} {i} -1 {centre[i, 0]:.10g} {centre[i, 1]:.10g} {-1e-4:.10g} 2e-4 0 "
                         f"{2.0:.10g} 0 0 0 -1 0 0 0\n")
        return "".join(lines)

    block = rows(0.0)
    frames = max(1, int(round(target_mb * 1e6 / len(block))))
    fstat = os.path.join(folder, "run.fstat")
    data = os.path.join(folder, "run.data")
    particle_lines = "".join(f"{x:.15g} {y:.15g} {z:.15g} 0 0 0 {r:g} 0 0 0 0 0 0 0\n"
                             for (x, y, z), r in zip(centre, radius))
    with open(fstat, "w") as f_handle, open(data, "w") as d_handle:
        for frame in range(frames):
            t = 0.01 * frame
            f_handle.write(f"# {t:.10g} 1\n# 0 0 0 {side} {side} {side}\n# 0.5 0.5 0 0 0 0\n")
            f_handle.write("".join(f"{t:.10g}" + line[1:] for line in block.splitlines(keepends=True)))
            d_handle.write(f"{n} {t:.10g} 0 0 0 {side} {side} {side}\n")
            d_handle.write(particle_lines)
    rows_total = frames * (2 * len(pairs) + len(bottom))
    return fstat, rows_total, os.path.getsize(fstat)


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--mb", type=float, default=60.0, help="size of each file (MB)")
    parser.add_argument("--particles", type=int, default=27000, help="particles of the MercuryDPM run")
    parser.add_argument("--lammps-rows", type=int, default=20000, help="contacts per frame of the LAMMPS file")
    parser.add_argument("--repeat", type=int, default=5)
    parser.add_argument("--json", action="store_true")
    args = parser.parse_args(argv)

    import granstat as gs

    with tempfile.TemporaryDirectory(prefix="granstat-mercurydpm-bench-") as folder:
        fstat, fstat_rows, fstat_bytes = make_mercurydpm(folder, args.mb, args.particles)
        dump = os.path.join(folder, "dump.local")
        # the LAMMPS file of the same bytes: rows per frame chosen so the sizes match
        frames_l, dump_bytes = make_lammps_file(dump, fstat_bytes / 1e6, rows_per_frame=args.lammps_rows)
        with open(dump, "rb") as handle:
            dump_rows = sum(1 for line in handle if line[:1].isdigit()) - 2 * frames_l  # less the header numbers
        readers = {
            "mercurydpm": (lambda: gs.load(fstat), fstat_rows),
            "lammps": (lambda: gs.load(dump, source="lammps", preset="lammps-granular"), dump_rows),
        }
        for read, _ in readers.values():  # warm-up: imports, numba compilation
            read()
        speeds = {name: [] for name in readers}
        cpu_speeds = {name: [] for name in readers}
        for _ in range(args.repeat):
            for name, (read, rows) in readers.items():
                cpu = time.process_time()
                speeds[name].append(rows / best_of(read))
                cpu_speeds[name].append(rows / (time.process_time() - cpu))  # every thread's CPU time
        ratios = [m / lmp for m, lmp in zip(speeds["mercurydpm"], speeds["lammps"])]
        cpu_ratios = [m / lmp for m, lmp in zip(cpu_speeds["mercurydpm"], cpu_speeds["lammps"])]
        result = {
            "machine": f"{platform.machine()} {os.cpu_count()} CPUs, {platform.python_implementation()} "
                       f"{platform.python_version()}",
            "fstat_mb": fstat_bytes / 1e6, "fstat_rows": fstat_rows,
            "lammps_mb": dump_bytes / 1e6, "lammps_rows": dump_rows,
            "mercurydpm_rows_per_s": statistics.median(speeds["mercurydpm"]),
            "lammps_rows_per_s": statistics.median(speeds["lammps"]),
            "ratio_median": statistics.median(ratios), "ratios": ratios, "repeat": args.repeat,
            "mercurydpm_cpu_rows_per_s": statistics.median(cpu_speeds["mercurydpm"]),
            "lammps_cpu_rows_per_s": statistics.median(cpu_speeds["lammps"]),
            "cpu_ratio_median": statistics.median(cpu_ratios), "load_average": os.getloadavg()[0],
        }
    if args.json:
        print(json.dumps(result))
    else:
        print(f"{result['machine']}")
        print(f"mercurydpm .fstat {result['fstat_mb']:.1f} MB, {fstat_rows} rows: "
              f"{result['mercurydpm_rows_per_s']:.3g} rows/s (median of {args.repeat})")
        print(f"lammps dump local {result['lammps_mb']:.1f} MB, {dump_rows} rows: "
              f"{result['lammps_rows_per_s']:.3g} rows/s")
        print(f"ratio mercurydpm / lammps: {result['ratio_median']:.2f} (median; each: "
              f"{', '.join(f'{r:.2f}' for r in ratios)})")
        print(f"on CPU time (every thread's): {result['mercurydpm_cpu_rows_per_s']:.3g} against "
              f"{result['lammps_cpu_rows_per_s']:.3g} rows/s, ratio {result['cpu_ratio_median']:.2f}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
