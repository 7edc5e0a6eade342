"""Run steel members of the paper scene with the DEM of a given source tree; print their contact counts.

Used for docs/paper.md, "What repeats": whether a code change or the CPU moved the
trajectories behind Table 4.  The tree is a checkout or a ``git archive`` of any
commit (its ``granstat`` and ``plugins/granstat_dem`` are imported, not the installed
ones); each member is the scene's (1032 spheres, quasistatic, loads 0, 490 and 2000 N)::

    git archive 29a4190 | tar -x -C /tmp/old
    NUMBA_CACHE_DIR=/tmp/numba-old python tools/dem_repeat.py /tmp/old --seeds 1 2 3 4 5 6 7 8
    python tools/dem_repeat.py . --seeds 1

One JSON line per member: its contact counts per load, a SHA-256 prefix of its normal
forces (equal hashes: bit-identical trajectories), the CPU numba compiled for and the
seconds it took; then the counts summed over the members (Table 4's pooled column).
"""

import argparse
import hashlib
import json
import os
import sys
import time


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("tree", help="source tree whose granstat and plugins/granstat_dem to run")
    parser.add_argument("--seeds", type=int, nargs="+", default=[1])
    parser.add_argument("--particles", type=int, default=1032)
    parser.add_argument("--material", default="steel")
    parser.add_argument("--loads", type=float, nargs="+", default=[0.0, 490.0, 2000.0])
    args = parser.parse_args(argv)
    tree = os.path.abspath(args.tree)
    sys.path[:0] = [tree, os.path.join(tree, "plugins")]
    import numpy as np

    import granstat
    from granstat_dem.source import DEMSource

    if not os.path.abspath(granstat.__file__).startswith(tree):
        raise SystemExit(f"granstat was imported from {granstat.__file__}, not from {tree}")
    total = None
    for seed in args.seeds:
        start = time.time()
        ds = DEMSource(material=args.material, loads=args.loads, particles=args.particles, seed=seed,
                       relaxation="quasistatic").read()
        counts = np.asarray(ds.contact_count.values, dtype=np.int64)
        total = counts if total is None else total + counts
        digest = hashlib.sha256(np.ascontiguousarray(ds.normal_force.values).tobytes()).hexdigest()[:16]
        print(json.dumps({"tree": tree, "seed": seed, "contacts": counts.tolist(), "force_sha256": digest,
                          "numba_cpu": os.environ.get("NUMBA_CPU_NAME", "host"),
                          "seconds": round(time.time() - start, 1)}), flush=True)
    print(json.dumps({"members": len(args.seeds), "contacts_summed": total.tolist()}))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
