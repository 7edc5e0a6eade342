"""Speed and peak memory of granstat's LAMMPS dump local reader against OVITO's, side by side.

Makes a synthetic multi-snapshot ``dump local`` file shaped like the output of
``compute property/local patom1 patom2`` + ``compute pair/local dist force fx
fy fz p1 .. p12`` (20 columns, LAMMPS' default ``%g`` format, trailing
blanks) in /tmp (never in the repository), then reads every snapshot with

* OVITO (``ovito.io.import_file(..., columns=...)`` and ``pipeline.compute(k)``
  for every frame: its LAMMPS dump local reader, all 20 columns mapped to
  bond properties);
* granstat's parser (``granstat_lammps.dump.iter_frames``: every frame parsed
  into one float64 array);
* granstat's whole source (``gs.load(..., source="lammps", preset=...)``:
  parsing plus the column interpretation and the canonical dataset).

OVITO is skipped when it is not installed.  ``--baseline DIR`` adds a fourth
reading: ``gs.load`` of another granstat tree (e.g. a ``git worktree`` of
``main``), run with ``DIR`` and ``DIR/plugins`` first on ``PYTHONPATH``, so a
change to the reader is measured against the code before it in the same run
(with ``--parallel`` also its ``workers=2`` read).  Every run prints, per
reading, the CPU time of each fresh process (median and worst; user and
system time, page faults, and the time to write 32 MB of fresh memory after
the clock, which tells a process the VM gave slow memory: see
``benchmarks/lammps_fresh_memory.py``), and the ratios both as the ratio of
the median times and as the median of the per-run ratios.

Each reading runs in its own fresh Python process (so peak RSS is that
reader's), interleaved over the repetitions (in a new order each time), with the numba kernels compiled
and the imports done before the clock starts.  Prints MB/s (wall clock) and
MB per CPU-second (user + system time of the process: steadier than the wall
clock on a shared machine) for each, the ratios granstat / OVITO, and the
peak RSS; ``--json`` prints one JSON object.

``--one-thread`` adds the granstat readings again with one numba thread
(``NUMBA_NUM_THREADS=1``): their ratio is the speed-up of numba's threads (a
frame of 20 000 rows or more is split into byte ranges parsed side by side).
For a one-core comparison with OVITO, pin the whole run to one CPU
(``NUMBA_NUM_THREADS=1 taskset -c 0 python benchmarks/lammps_read.py ...``), or
give ``--pin``: each reading runs on one CPU with one numba thread.

``--parallel`` adds ``gs.load(..., workers=2)`` (the frames read by two
threads, :mod:`granstat_lammps.parallel`; with ``--pin`` on two CPUs) and its
ratio to ``workers=1`` (``granstat-load``, always serial here) in the same
run; the CPU time counts both threads.  The issue's file (300
snapshots x 1788 contacts, about 100 MB of ``%g`` rows), in well under a
minute on two idle cores:

    python benchmarks/lammps_read.py --rows 1788 --frames 300 --repeat 3 --pin --parallel

    python benchmarks/lammps_read.py --mb 200 --repeat 3
    python benchmarks/lammps_read.py --mb 100 --repeat 7 --baseline /path/to/granstat-main
"""

from __future__ import annotations

import argparse
import importlib.util
import json
import os
import random
import statistics
import subprocess
import sys
import tempfile
import textwrap

import numpy as np

HEADER = "index c_prop[1] c_prop[2] " + " ".join(f"c_pl[{k}]" for k in range(1, 18))
OVITO_COLUMNS = ["Index", "Topology.A", "Topology.B", "Length", "Normal Force", "Fx", "Fy", "Fz"] + [
    f"p{k}" for k in range(1, 13)]


def make_file(path: str, target_mb: float, rows_per_frame: int, seed: int = 1,
              frames: int | None = None) -> tuple[int, int]:
    """Write the synthetic file (``frames`` snapshots, else as many as make ``target_mb``); returns (frames, bytes)."""
    rng = np.random.default_rng(seed)
    n = rows_per_frame
    ids = rng.integers(1, 200000, size=(n, 2))
    ids[ids[:, 0] == ids[:, 1], 1] += 1  # no atom in contact with itself (granstat refuses that)
    values = np.empty((n, 17))
    values[:, 0] = rng.uniform(1.8e-3, 2.2e-3, n)              # dist
    values[:, 1] = rng.gamma(2.0, 5e-3, n)                      # force
    direction = rng.normal(size=(n, 3))
    direction[:, 2] = 0
    direction /= np.linalg.norm(direction, axis=1)[:, None]
    values[:, 2:5] = direction * values[:, 1:2]                # fx fy fz
    values[:, 5:8] = rng.normal(scale=1e-3, size=(n, 3))       # p1..p3
    values[:, 8] = np.linalg.norm(values[:, 5:8], axis=1)      # p4
    values[:, 9:13] = rng.normal(scale=1e-9, size=(n, 4))      # p5..p8
    values[:, 13] = 0.0                                         # p9
    values[:, 14:17] = -direction * values[:, 0:1]              # p10..p12
    lines = []
    for k in range(n):
        lines.append(f"{k + 1} {ids[k, 0]} {ids[k, 1]} " + " ".join(f"{v:g}" for v in values[k]) + " \n")
    block = "".join(lines).encode()
    if frames is None:
        frames = max(1, int(round(target_mb * 1e6 / len(block))))
    with open(path, "wb") as handle:
        for frame in range(frames):
            head = (f"ITEM: TIMESTEP\n{1000 * frame}\nITEM: NUMBER OF ENTRIES\n{n}\n"
                    "ITEM: BOX BOUNDS ff ff pp\n0.0000000000000000e+00 4.0000000000000001e-01\n"
                    "0.0000000000000000e+00 6.9999999999999996e-01\n-1.0000000000000000e-03 1.0000000000000000e-03\n"
                    f"ITEM: ENTRIES {HEADER} \n")
            handle.write(head.encode())
            handle.write(block)
    return frames, os.path.getsize(path)


_RUNNER = textwrap.dedent(r"""
    import json, resource, sys, time, os, tempfile
    kind, path = sys.argv[1], sys.argv[2]
    workers = int(sys.argv[4]) if len(sys.argv) > 4 else None
    def rss_mb():  # VmHWM: this process image's peak RSS (ru_maxrss would carry the parent's over exec)
        with open("/proc/self/status") as status:
            return next(int(l.split()[1]) for l in status if l.startswith("VmHWM:")) / 1024.0
    def cpu_s():  # this process and its finished children (the reader's worker processes)
        usage = resource.getrusage(resource.RUSAGE_SELF)
        children = resource.getrusage(resource.RUSAGE_CHILDREN)
        return usage.ru_utime + usage.ru_stime + children.ru_utime + children.ru_stime
    def usage():  # user s, system s, minor and major page faults, involuntary context switches
        u = resource.getrusage(resource.RUSAGE_SELF)
        return [u.ru_utime, u.ru_stime, u.ru_minflt, u.ru_majflt, u.ru_nivcsw]
    def touch_probe(mb=32):  # after the clock: ms per MB to write fresh memory (the VM's cost of a first touch)
        import numpy as np
        t = time.perf_counter()
        block = np.empty(mb * 131072)
        block[::512] = 1.0  # one write per 4 KiB page
        return (time.perf_counter() - t) * 1e3 / mb
    if kind == "ovito":
        from ovito.io import import_file
        columns = json.loads(sys.argv[3])
        before = rss_mb()
        u0 = usage()
        c0 = cpu_s()
        t0 = time.perf_counter()
        pipeline = import_file(path, columns=columns)
        n = 0
        rows = 0
        for frame in range(pipeline.source.num_frames):
            data = pipeline.compute(frame)
            bonds = data.particles.bonds
            rows += bonds.count
            _ = bonds["Normal Force"][...]
            n += 1
        elapsed = time.perf_counter() - t0
    else:
        import numpy as np
        from granstat_lammps.dump import iter_frames
        import granstat as gs
        # warm up: imports and the (cached) numba kernels, on a tiny file of two rows (one row would be
        # typed as a C-contiguous array, the real frames as Fortran-ordered ones: another compilation)
        tiny = os.path.join(tempfile.mkdtemp(), "tiny.local")
        with open(tiny, "w") as h:
            h.write("ITEM: TIMESTEP\n0\nITEM: NUMBER OF ENTRIES\n2\nITEM: BOX BOUNDS ff ff pp\n0 1\n0 1\n0 1\n"
                    "ITEM: ENTRIES " + sys.argv[3] + "\n" + "".join(f"{k} {k} {k + 1} " + " ".join(["1"] * 17) + "\n"
                                                            for k in (1, 2)))
        try:
            import granstat_lammps.rows as knobs
        except ImportError:  # a tree from before the row parser had its own module (--baseline)
            import granstat_lammps.dump as knobs
        threshold, knobs.PARALLEL_ROWS = knobs.PARALLEL_ROWS, 1  # load both kernels (and numba's threads)
        list(iter_frames(tiny))
        knobs.PARALLEL_ROWS = threshold
        list(iter_frames(tiny))
        if kind.startswith("granstat-load"):  # xarray imports its duck-array modules on first use
            gs.load(tiny, source="lammps", preset="lammps-granular")
        before = rss_mb()
        u0 = usage()
        c0 = cpu_s()
        t0 = time.perf_counter()
        n = rows = 0
        if kind == "granstat-parser":
            for frame in iter_frames(path):
                rows += frame.data.shape[0]
                n += 1
        else:
            extra = {} if workers is None else {"workers": workers}  # a --baseline tree may not know workers=
            ds = gs.load(path, source="lammps", preset="lammps-granular", **extra)
            rows = int(ds.sizes["contact"])
            n = int(ds.sizes["snapshot"])
        elapsed = time.perf_counter() - t0
    cpu = cpu_s() - c0
    user, system, minflt, majflt, nivcsw = [b - a for a, b in zip(u0, usage())]
    peak = rss_mb()
    code = None if kind == "ovito" else os.path.dirname(sys.modules["granstat_lammps"].__file__)
    print(json.dumps({"kind": kind, "code": code, "cpus": len(os.sched_getaffinity(0)), "seconds": elapsed,
                      "cpu_seconds": cpu, "user_seconds": user, "system_seconds": system, "minor_faults": minflt,
                      "major_faults": majflt, "involuntary_switches": nivcsw, "frames": n, "rows": rows,
                      "rss_before_mb": before, "peak_rss_mb": peak, "touch_ms_per_mb": touch_probe()}))
""")


def run_one(kind: str, path: str, baseline: str | None = None, pin: bool = False) -> dict:
    """One reading in a fresh process; ``granstat-load-baseline`` runs the tree ``baseline``; a kind ending in
    ``-1thread`` runs with one numba thread (``NUMBA_NUM_THREADS=1``); ``granstat-load`` reads serially
    (``workers=1``) and ``granstat-load-2workers`` with two worker processes (``workers=2``).  ``pin``: the
    process may run on one CPU (the first this script may use), the ``-2workers`` kind on two, with one
    numba thread."""
    extra = json.dumps(OVITO_COLUMNS) if kind == "ovito" else HEADER
    env = dict(os.environ)
    args = []
    if kind.endswith("-1thread"):
        env["NUMBA_NUM_THREADS"] = "1"
        kind = kind[: -len("-1thread")]
    cpus = sorted(os.sched_getaffinity(0))
    wanted = cpus[:2] if kind.endswith("-2workers") else cpus[:1]
    if kind == "granstat-load":
        args = ["1"]
    elif kind == "granstat-load-2workers":
        kind, args = "granstat-load", ["2"]
    elif kind == "granstat-load-baseline-2workers":
        kind, args = "granstat-load-baseline", ["2"]
    if pin:
        env["NUMBA_NUM_THREADS"] = "1"
    if kind == "granstat-load-baseline":
        tree = os.path.abspath(baseline)
        env["PYTHONPATH"] = os.pathsep.join([tree, os.path.join(tree, "plugins")] +
                                            ([env["PYTHONPATH"]] if env.get("PYTHONPATH") else []))
    out = subprocess.run([sys.executable, "-c", _RUNNER, kind, path, extra] + args, capture_output=True, text=True,
                         check=False, timeout=1800, env=env,
                         preexec_fn=(lambda: os.sched_setaffinity(0, wanted)) if pin else None)
    if out.returncode != 0:
        raise RuntimeError(f"{kind} failed:\n{out.stderr[-3000:]}")
    return json.loads(out.stdout.strip().splitlines()[-1])


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--mb", type=float, default=200.0, help="size of the synthetic file (MB)")
    parser.add_argument("--rows", type=int, default=100000, help="contacts per snapshot")
    parser.add_argument("--frames", type=int, help="snapshots (default: as many as make --mb)")
    parser.add_argument("--parallel", action="store_true",
                        help="also time gs.load with workers=2 (frames read by two threads) against workers=1")
    parser.add_argument("--pin", action="store_true",
                        help="run each reading on one CPU (the --parallel one on two), one numba thread")
    parser.add_argument("--repeat", type=int, default=3)
    parser.add_argument("--keep", action="store_true", help="keep the synthetic file")
    parser.add_argument("--json", action="store_true")
    parser.add_argument("--no-load", action="store_true", help="skip the whole-source (gs.load) reading")
    parser.add_argument("--baseline", metavar="DIR", help="also time gs.load of the granstat tree DIR")
    parser.add_argument("--one-thread", action="store_true",
                        help="also time granstat with one numba thread: the speed-up of the threads")
    args = parser.parse_args(argv)
    if args.baseline is not None and args.no_load:
        parser.error("--baseline compares gs.load: drop --no-load")
    has_ovito = importlib.util.find_spec("ovito") is not None

    folder = tempfile.mkdtemp(prefix="granstat-bench-", dir="/tmp")
    path = os.path.join(folder, "contacts.dump")
    frames, size = make_file(path, args.mb, args.rows, frames=args.frames)
    size_mb = size / 1e6
    kinds = (["ovito"] if has_ovito else []) + ["granstat-parser"] + ([] if args.no_load else ["granstat-load"])
    if args.baseline is not None:
        kinds.append("granstat-load-baseline")
    if args.parallel:
        if args.no_load:
            parser.error("--parallel compares gs.load: drop --no-load")
        kinds.append("granstat-load-2workers")
        if args.baseline is not None:
            kinds.append("granstat-load-baseline-2workers")
    if args.one_thread:
        kinds += [k + "-1thread" for k in kinds if k.startswith("granstat") and k not in (
            "granstat-load-baseline", "granstat-load-2workers", "granstat-load-baseline-2workers")]
    results: dict[str, list[dict]] = {k: [] for k in kinds}
    load_before = os.getloadavg()
    try:
        for repetition in range(args.repeat):
            # interleaved (the machine is shared and noisy), in a new order each repetition (a seeded shuffle), so
            # that no reading always follows the same one: the VM hands a process memory the last ones freed, hot
            # or cold by how long ago (in a fixed order one reading drew cold memory 3x as often as the next)
            order = list(kinds)
            random.Random(repetition).shuffle(order)
            for kind in order:
                results[kind].append(run_one(kind, path, args.baseline, args.pin))
    finally:
        if not args.keep:
            os.unlink(path)
            os.rmdir(folder)
    summary = {"file_mb": size_mb, "frames": frames, "rows_per_frame": args.rows, "columns": 20,
               "repeat": args.repeat, "machine": "2-core x86_64 VM, shared with other jobs", "ovito": has_ovito,
               "pinned": args.pin, "load_average_before": load_before}
    for kind, runs in results.items():
        seconds = [r["seconds"] for r in runs]
        codes = {r["code"] for r in runs}
        assert len(codes) == 1, (kind, codes)
        assert all(r["frames"] == frames for r in runs), (kind, runs)
        summary[kind] = {
            "cpus": runs[0]["cpus"],
            "seconds_median": statistics.median(seconds),
            "seconds_all": seconds,
            "mb_per_s_median": size_mb / statistics.median(seconds),
            "mb_per_s_best": size_mb / min(seconds),
            "contact_rows_per_s_median": runs[0]["rows"] / statistics.median(seconds),
            "cpu_seconds_median": statistics.median(r["cpu_seconds"] for r in runs),
            "cpu_seconds_all": [r["cpu_seconds"] for r in runs],
            "cpu_seconds_worst": max(r["cpu_seconds"] for r in runs),
            "seconds_worst": max(seconds),
            "system_seconds_median": statistics.median(r["system_seconds"] for r in runs),
            "system_seconds_all": [r["system_seconds"] for r in runs],
            "minor_faults_median": statistics.median(r["minor_faults"] for r in runs),
            "major_faults_max": max(r["major_faults"] for r in runs),
            "touch_ms_per_mb_all": [r["touch_ms_per_mb"] for r in runs],
            "mb_per_cpu_s_median": size_mb / statistics.median(r["cpu_seconds"] for r in runs),
            "peak_rss_mb": max(r["peak_rss_mb"] for r in runs),
            "rss_before_read_mb": min(r["rss_before_mb"] for r in runs),
            "code": codes.pop(),
        }

    def ratio(fast: str, slow: str, key: str) -> float:  # speed of `fast` over `slow`, median of per-run ratios
        return statistics.median([s[key] / f[key] for f, s in zip(results[fast], results[slow])])

    def ratio_of_medians(fast: str, slow: str, key: str) -> float:  # median time of `slow` / median time of `fast`
        return statistics.median(r[key] for r in results[slow]) / statistics.median(r[key] for r in results[fast])

    pairs = []
    if has_ovito:
        pairs.append(("parser", "granstat-parser", "ovito"))
        if not args.no_load:
            pairs.append(("load", "granstat-load", "ovito"))
    if args.baseline is not None:
        pairs.append(("load_vs_baseline", "granstat-load", "granstat-load-baseline"))
    if args.parallel:
        pairs.append(("load_2workers_vs_1", "granstat-load-2workers", "granstat-load"))
        if args.baseline is not None:
            pairs.append(("load_2workers_vs_baseline_2workers", "granstat-load-2workers",
                          "granstat-load-baseline-2workers"))
            pairs.append(("load_baseline_2workers_vs_1", "granstat-load-baseline-2workers", "granstat-load-baseline"))
        if has_ovito:
            pairs.append(("load_2workers", "granstat-load-2workers", "ovito"))
    if args.one_thread:
        pairs += [(f"{k[len('granstat-'):]}_threads_vs_1thread", k, k + "-1thread") for k in kinds
                  if k.startswith("granstat") and not k.endswith(("-1thread", "-baseline"))]
    for label, fast, slow in pairs:
        name = label if "_vs_" in label else f"{label}_vs_ovito"
        summary[f"speed_ratio_{name}_median"] = ratio(fast, slow, "seconds")
        summary[f"cpu_ratio_{name}_median"] = ratio(fast, slow, "cpu_seconds")
        summary[f"speed_ratio_{name}_of_medians"] = ratio_of_medians(fast, slow, "seconds")
        summary[f"cpu_ratio_{name}_of_medians"] = ratio_of_medians(fast, slow, "cpu_seconds")
        # user time alone: the code's own work, without the system time of the VM's slow fresh memory
        summary[f"user_ratio_{name}_of_medians"] = ratio_of_medians(fast, slow, "user_seconds")
    if args.json:
        summary.setdefault("load_average_after", os.getloadavg())
        print(json.dumps(summary, indent=2))
        return 0
    summary["load_average_after"] = os.getloadavg()
    print(f"file: {size_mb:.1f} MB, {frames} snapshots x {args.rows} contacts x 20 columns (%g), "
          f"{args.repeat} interleaved runs, each in a fresh process; load average before "
          f"{' '.join(f'{x:.2f}' for x in summary['load_average_before'])}, after "
          f"{' '.join(f'{x:.2f}' for x in summary['load_average_after'])}")
    for kind in kinds:
        s = summary[kind]
        print(f"{kind:24s} ({s['cpus']} CPU) {s['mb_per_s_median']:7.1f} MB/s median ({s['mb_per_s_best']:.1f} best), "
              f"{s['mb_per_cpu_s_median']:.1f} MB per CPU-second, {s['contact_rows_per_s_median'] / 1e6:.2f} M rows/s  "
              f"peak RSS {s['peak_rss_mb']:.0f} MB (before reading {s['rss_before_read_mb']:.0f} MB)")
        print(f"{'':24s}   per process: CPU s median {s['cpu_seconds_median']:.3f}, worst {s['cpu_seconds_worst']:.3f} "
              f"(system median {s['system_seconds_median']:.3f}, worst {max(s['system_seconds_all']):.3f}); "
              f"wall median {s['seconds_median']:.3f}, worst {s['seconds_worst']:.3f}; minor faults "
              f"{s['minor_faults_median']:.0f}, major {s['major_faults_max']}; first touch of fresh memory "
              f"{statistics.median(s['touch_ms_per_mb_all']):.2f} ms/MB median, {max(s['touch_ms_per_mb_all']):.2f} worst")
        print(f"{'':24s}   CPU s of each run: {' '.join(f'{x:.3f}' for x in s['cpu_seconds_all'])}")
    if not has_ovito:
        print("OVITO is not installed: no OVITO reading (pip install ovito)")
    for label, fast, slow in pairs:
        name = label if "_vs_" in label else f"{label}_vs_ovito"
        print(f"ratio {fast} / {slow} (speed): median times {summary[f'cpu_ratio_{name}_of_medians']:.2f} CPU time, "
              f"{summary[f'speed_ratio_{name}_of_medians']:.2f} wall clock, "
              f"{summary[f'user_ratio_{name}_of_medians']:.2f} user time; median of per-run ratios "
              f"{summary[f'cpu_ratio_{name}_median']:.2f} CPU time, {summary[f'speed_ratio_{name}_median']:.2f} wall clock")
    return 0


if __name__ == "__main__":
    sys.exit(main())
