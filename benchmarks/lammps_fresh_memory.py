"""Why a fresh process sometimes reads the LAMMPS file slowly: the first touch of fresh memory on this VM.

Runs ``gs.load`` of the issue's file (300 frames x 1 788 contacts, the
benchmark's synthetic ``dump local`` file) in ``--processes`` fresh
processes, one after the other, each on one CPU with one numba thread, and
prints for each its CPU time (user, system), minor page faults, and, after
the clock, the time to write 32 MB of fresh memory (ms per MB).  With
``--pause S`` the processes start ``S`` seconds apart.

The VM (Firecracker, a virtio balloon with free page reporting) hands the
pages that stay free for a few seconds back to the host; the next process
that is given them waits while the host faults them in again, which the
guest counts as system time of the first write.  The page-fault counts do
not change, only their time: processes started back to back mostly get the
pages the last one freed (hot), processes started seconds apart get
reported ones (cold).  ``gs.load`` writes about 45 MB of new columns and
the dataset, so it is exposed; a reader that keeps one frame at a time
(OVITO) writes less fresh memory but pays the same price per MB.

    python benchmarks/lammps_fresh_memory.py --processes 10
    python benchmarks/lammps_fresh_memory.py --processes 10 --pause 4

``--kind touch`` runs no reader: each process only writes 64 MB of fresh
memory and prints how long that took (the effect alone, without the file).
"""

from __future__ import annotations

import argparse
import os
import statistics
import subprocess
import sys
import tempfile
import time

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from lammps_read import make_file, run_one  # noqa: E402


_TOUCH = r"""
import resource, time, numpy as np
r0 = resource.getrusage(resource.RUSAGE_SELF)
t0 = time.perf_counter()
block = np.empty(64 * 131072)
block[::512] = 1.0  # one write per 4 KiB page of 64 MB
t1 = time.perf_counter()
r1 = resource.getrusage(resource.RUSAGE_SELF)
print(f"64 MB written in {(t1 - t0) * 1e3:.1f} ms (system {(r1.ru_stime - r0.ru_stime) * 1e3:.1f} ms), "
      f"{r1.ru_minflt - r0.ru_minflt} minor faults")
"""


def touch_only(args) -> int:
    print(f"load average {' '.join(f'{x:.2f}' for x in os.getloadavg())}; 64 MB of fresh memory, pause {args.pause} s")
    for _ in range(args.processes):
        if args.pause:
            time.sleep(args.pause)
        print(subprocess.run([sys.executable, "-c", _TOUCH], capture_output=True, text=True, check=True).stdout.strip())
    return 0


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--processes", type=int, default=10)
    parser.add_argument("--pause", type=float, default=0.0, help="seconds between the processes")
    parser.add_argument("--kind", default="granstat-load", choices=["granstat-load", "granstat-parser", "ovito", "touch"])
    args = parser.parse_args(argv)
    if args.kind == "touch":
        return touch_only(args)
    folder = tempfile.mkdtemp(prefix="granstat-bench-", dir="/tmp")
    path = os.path.join(folder, "contacts.dump")
    make_file(path, 100, 1788, frames=300)
    print(f"load average {' '.join(f'{x:.2f}' for x in os.getloadavg())}; {args.kind}, pause {args.pause} s")
    rows = []
    try:
        for _ in range(args.processes):
            if args.pause:
                time.sleep(args.pause)
            r = run_one(args.kind, path, pin=True)
            rows.append(r)
            print(f"CPU {r['cpu_seconds']:.3f} s (user {r['user_seconds']:.3f}, system {r['system_seconds']:.3f}), "
                  f"wall {r['seconds']:.3f} s, minor faults {r['minor_faults']}, major {r['major_faults']}, "
                  f"first touch after: {r['touch_ms_per_mb']:.2f} ms/MB")
    finally:
        os.unlink(path)
        os.rmdir(folder)
    for key in ("cpu_seconds", "system_seconds", "touch_ms_per_mb"):
        values = [r[key] for r in rows]
        print(f"{key}: median {statistics.median(values):.3f}, worst {max(values):.3f}, best {min(values):.3f}")
    print(f"load average {' '.join(f'{x:.2f}' for x in os.getloadavg())}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
