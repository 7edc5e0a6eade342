"""Peak memory of ``granstat convert`` on LAMMPS dump local files of growing length: lazy vs eager.

Makes synthetic ``dump local`` files (the 20-column ``compute property/local
patom1 patom2`` + ``compute pair/local dist force fx fy fz p1 .. p12`` layout
of ``benchmarks/lammps_read.py``, ``--rows`` contacts a snapshot) of 5, 10
and 20 snapshots in /tmp (never in the repository), then runs, each in a
fresh Python process,

* ``granstat convert FILE --source lammps --option preset=lammps-granular
  --option chunks=snapshot -o pack.nc`` (lazy: the canonical dataset backed
  by dask, one chunk per snapshot, written chunk by chunk), and
* the same without ``chunks=snapshot`` (eager: the whole dataset in memory,
  the baseline),

and prints the peak resident memory (``VmHWM`` of /proc/self/status) of each, its growth over
the process's size after the imports, and the wall time.  The lazy peak
should not grow with the number of snapshots; the eager one does.  The two
netCDF files are checked to hold the same values.  ``--json`` prints one
JSON object.

    python benchmarks/lammps_memory.py --snapshots 5 10 20 --rows 100000
"""

from __future__ import annotations

import argparse
import json
import os
import shutil
import subprocess
import sys
import tempfile
import textwrap

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from lammps_read import make_file  # noqa: E402  (the same synthetic file)

_RUNNER = textwrap.dedent(r"""
    import json, sys, time
    def peak_mb():  # VmHWM: this process image's high-water mark (ru_maxrss would carry the parent's over exec)
        with open("/proc/self/status") as status:
            return next(int(l.split()[1]) for l in status if l.startswith("VmHWM:")) / 1024.0
    import granstat as gs  # imports (numba, xarray, dask) before the baseline is taken
    import dask.array, netCDF4  # noqa: F401
    from granstat.cli import main
    import granstat_lammps.source  # noqa: F401
    before = peak_mb()
    t0 = time.perf_counter()
    status = main(sys.argv[1:])
    elapsed = time.perf_counter() - t0
    print(json.dumps({"status": status, "seconds": elapsed, "rss_before_mb": before, "peak_rss_mb": peak_mb()}))
""")


def run_convert(path: str, out: str, lazy: bool) -> dict:
    args = ["convert", path, "--source", "lammps", "--option", "preset=lammps-granular", "-o", out]
    if lazy:
        args[4:4] = ["--option", "chunks=snapshot"]
    proc = subprocess.run([sys.executable, "-c", _RUNNER, *args], capture_output=True, text=True, check=False,
                          timeout=3600)
    if proc.returncode != 0:
        raise RuntimeError(f"convert failed:\n{proc.stderr[-3000:]}")
    return json.loads(proc.stdout.strip().splitlines()[-1])


def same_values(a: str, b: str) -> bool:
    import numpy as np

    import granstat as gs

    x, y = gs.load_dataset(a), gs.load_dataset(b)
    return list(x.variables) == list(y.variables) and all(
        np.array_equal(x[v].values, y[v].values, equal_nan=x[v].dtype.kind == "f") for v in x.variables)


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--snapshots", type=int, nargs="+", default=[5, 10, 20])
    parser.add_argument("--rows", type=int, default=100000, help="contacts per snapshot")
    parser.add_argument("--json", action="store_true")
    args = parser.parse_args(argv)
    folder = tempfile.mkdtemp(prefix="granstat-memory-", dir="/tmp")
    results = []
    try:
        one_mb = None
        for n in args.snapshots:
            path = os.path.join(folder, f"contacts.{n}.dump")
            if one_mb is None:  # size of one snapshot, to ask make_file for n of them
                probe = os.path.join(folder, "probe.dump")
                _, size = make_file(probe, 0.0, args.rows)
                os.unlink(probe)
                one_mb = size / 1e6
            frames, size = make_file(path, n * one_mb, args.rows)
            row = {"snapshots": frames, "file_mb": size / 1e6}
            for kind in ("lazy", "eager"):  # the eager one is the baseline
                out = os.path.join(folder, f"pack.{n}.{kind}.nc")
                result = run_convert(path, out, kind == "lazy")
                row[kind] = {"peak_rss_mb": result["peak_rss_mb"], "rss_before_mb": result["rss_before_mb"],
                             "growth_mb": result["peak_rss_mb"] - result["rss_before_mb"],
                             "seconds": result["seconds"], "nc_mb": os.path.getsize(out) / 1e6}
            row["same_values"] = same_values(os.path.join(folder, f"pack.{n}.lazy.nc"),
                                             os.path.join(folder, f"pack.{n}.eager.nc"))
            for kind in ("lazy", "eager"):
                os.unlink(os.path.join(folder, f"pack.{n}.{kind}.nc"))
            os.unlink(path)
            results.append(row)
    finally:
        shutil.rmtree(folder, ignore_errors=True)
    summary = {"rows_per_snapshot": args.rows, "columns": 20, "machine": "2-core x86_64 VM, shared with other jobs",
               "runs": results}
    if args.json:
        print(json.dumps(summary, indent=2))
        return 0
    print(f"granstat convert of synthetic dump local files ({args.rows} contacts x 20 columns a snapshot), "
          "each run in a fresh process; peak RSS (growth over the size after the imports)")
    print(f"{'snapshots':>9} {'file MB':>8} | {'lazy peak MB':>12} {'growth':>7} {'s':>6} | "
          f"{'eager peak MB':>13} {'growth':>7} {'s':>6} | same values")
    for r in results:
        lazy, eager = r["lazy"], r["eager"]
        print(f"{r['snapshots']:>9} {r['file_mb']:>8.1f} | {lazy['peak_rss_mb']:>12.0f} {lazy['growth_mb']:>7.0f} "
              f"{lazy['seconds']:>6.2f} | {eager['peak_rss_mb']:>13.0f} {eager['growth_mb']:>7.0f} "
              f"{eager['seconds']:>6.2f} | {r['same_values']}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
