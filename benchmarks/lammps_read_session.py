"""The LAMMPS reader read again and again in one process (a user's session), ``workers=1`` against ``workers=2``.

``benchmarks/lammps_read.py`` times one reading in each fresh process. A
session that loads several dumps (or the same one again) reads in a process
whose allocator has served readings before, and there the reader threads
of :mod:`granstat_lammps.parallel` met a cost a fresh process does not show:
before the reading reused one rows array per reader (``RowBuffer``), glibc's
per-thread malloc arena gave each frame's freed array back to the system
and the worker thread faulted every frame's pages in again.

In one process (for the current checkout, and with ``--baseline DIR`` in a
second process that imports DIR's granstat and plugins), after a warm-up
reading of each: ``--repeat`` pairs of readings, ``workers=1`` then
``workers=2`` (the order alternating), each timed by wall clock and
``time.process_time``; printed are the medians, the median of the pairs'
wall ratios (the two-thread speed-up) and the minor page faults per reading.
The file is ``benchmarks/lammps_read.py``'s (300 snapshots x 1788 contacts,
20 columns, ``%g``), written in /tmp.

    python benchmarks/lammps_read_session.py --repeat 9 --baseline /tmp/base
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
import tempfile
import textwrap

_RUNNER = textwrap.dedent(r"""
    import json, resource, sys, time
    import granstat as gs
    path, repeat = sys.argv[1], int(sys.argv[2])
    def reading(workers):
        faults = resource.getrusage(resource.RUSAGE_SELF).ru_minflt
        wall, cpu = time.perf_counter(), time.process_time()
        gs.load(path, source="lammps", preset="lammps-granular", workers=workers)
        return (time.perf_counter() - wall, time.process_time() - cpu,
                resource.getrusage(resource.RUSAGE_SELF).ru_minflt - faults)
    reading(1), reading(2)  # warm-up: imports, kernels, the page cache
    out = {1: [], 2: []}
    for k in range(repeat):
        for workers in ((1, 2) if k % 2 == 0 else (2, 1)):
            out[workers].append(reading(workers))
    print(json.dumps({"file": gs.__file__, "readings": out}))
""")


def run(path: str, repeat: int, tree: str | None) -> dict:
    """The runner's readings, in a fresh process (of ``tree``'s code where given)."""
    env = dict(os.environ)
    cwd = None
    if tree is not None:
        tree = os.path.abspath(tree)
        env["PYTHONPATH"] = os.pathsep.join([tree, os.path.join(tree, "plugins")])
        cwd = tempfile.gettempdir()  # not this checkout's folder: python -c puts the working directory first
    out = subprocess.run([sys.executable, "-c", _RUNNER, path, str(repeat)], capture_output=True, text=True,
                         env=env, cwd=cwd, check=True)
    return json.loads(out.stdout.strip().splitlines()[-1])


def report(label: str, result: dict) -> None:
    readings = {int(k): v for k, v in result["readings"].items()}
    pairs = [one[0] / two[0] for one, two in zip(readings[1], readings[2])]
    print(f"{label} ({os.path.dirname(result['file'])})")
    for workers in (1, 2):
        wall = statistics.median(r[0] for r in readings[workers])
        cpu = statistics.median(r[1] for r in readings[workers])
        faults = statistics.median(r[2] for r in readings[workers])
        print(f"  workers={workers}: wall {wall * 1e3:.1f} ms, CPU {cpu * 1e3:.1f} ms, {faults:.0f} minor faults "
              f"(medians of {len(readings[workers])})")
    print(f"  workers=2 speed-up, wall: median of the pairs {statistics.median(pairs):.2f} "
          f"(range {min(pairs):.2f}-{max(pairs):.2f})")


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeat", type=int, default=9, help="pairs of readings (default 9)")
    parser.add_argument("--baseline", metavar="DIR", help="also run another granstat tree's code")
    args = parser.parse_args(argv)
    sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
    import lammps_read  # the same synthetic file as the fresh-process benchmark

    path = os.path.join(tempfile.gettempdir(), "granstat-lammps-session-300x1788.dump")
    if not os.path.exists(path):
        lammps_read.make_file(path, 0, 1788, frames=300)
    print(f"file: {os.path.getsize(path) / 1e6:.1f} MB, 300 snapshots x 1788 contacts; load average "
          f"{os.getloadavg()[0]:.2f} before")
    runs = [("this checkout", None)] + ([("baseline", args.baseline)] if args.baseline else [])
    results = [(label, run(path, args.repeat, tree)) for label, tree in runs]
    for label, result in results:
        report(label, result)
    print(f"load average {os.getloadavg()[0]:.2f} after")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
