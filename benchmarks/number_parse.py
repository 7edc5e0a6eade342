"""Decimal text to float64: granstat's one converter against the parsers it replaced, numbers per second.

Times, on one core (numba's serial kernels), interleaved over the repetitions
in one process:

* ``lammps-new``: the LAMMPS row kernel at head
  (``granstat_lammps._kernels.parse_block_serial``, converting with
  ``granstat.sources._number_kernels.scan_number``: Clinger, then
  Eisel-Lemire), plus its ``strtod`` re-parse when a row is flagged;
* ``lammps-old``: the same kernel of the baseline commit (``--baseline``,
  default ``28d9529``, its ``plugins/granstat_lammps/_kernels.py`` loaded from
  ``git show``: Clinger's fast path only), plus the ``strtod`` re-parse of the
  block that the reader then did (``np.fromstring``) whenever a row is off the
  fast path;
* ``table-new`` / ``table-old``: the table kernel
  (``granstat/sources/_table_kernels.py``) at head and at the baseline; the old
  one flags 17-digit text, which the reader then handed to pandas
  (``read_csv``, timed here as that fallback);
* ``strtod``: ``np.fromstring(text, sep=" ")`` (the C library's correctly
  rounded ``strtod``), a named peer.

Times are the CPU time of the thread (``time.thread_time``: steadier than
the wall clock on a shared machine), the median of the repetitions.
Text: ``--rows`` rows of ``--cols`` numbers (normal deviates times 10**k, k in
-8..8: in ``%g`` nearly all on the old parsers' fast path, which a number
below about 1e-16 leaves), written with ``%g`` (6 digits) and with ``%.17g``
(17 digits, as Python's ``repr`` or LAMMPS' ``dump_modify format float
%.17g`` write them).
Every reading is checked bit for bit against ``float(token)``.

    python benchmarks/number_parse.py --rows 200000 --repeat 5
"""

from __future__ import annotations

import argparse
import importlib.util
import io
import json
import os
import statistics
import subprocess
import sys
import tempfile
import time

import numpy as np
import pandas as pd

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))


def load_old(commit: str, path: str, name: str, folder: str):
    """The module ``path`` as it was at ``commit`` (it must import nothing of granstat's)."""
    source = subprocess.run(["git", "-C", ROOT, "show", f"{commit}:{path}"], capture_output=True, text=True,
                            check=True).stdout
    file = os.path.join(folder, f"{name}.py")
    with open(file, "w") as handle:
        handle.write(source)
    spec = importlib.util.spec_from_file_location(name, file)
    module = importlib.util.module_from_spec(spec)
    sys.modules[name] = module  # numba's cache finds the module by name
    spec.loader.exec_module(module)
    return module


def make_text(rows: int, cols: int, fmt: str, seed: int = 1) -> bytes:
    rng = np.random.default_rng(seed)
    values = rng.standard_normal((rows, cols)) * 10.0 ** rng.integers(-8, 9, size=(rows, cols))
    return ("\n".join(" ".join(fmt % v for v in row) for row in values) + "\n").encode()


def line_bounds(buf):
    ends = np.flatnonzero(buf == 10)
    starts = np.concatenate([[0], ends[:-1] + 1])
    return starts, ends


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--rows", type=int, default=200000)
    parser.add_argument("--cols", type=int, default=10)
    parser.add_argument("--repeat", type=int, default=5)
    parser.add_argument("--baseline", default="28d9529", help="git commit of the old parsers")
    parser.add_argument("--json", action="store_true")
    args = parser.parse_args(argv)
    os.environ.setdefault("NUMBA_NUM_THREADS", "1")
    sys.path[:0] = [ROOT, os.path.join(ROOT, "plugins")]
    from granstat.sources import _table_kernels as table_new
    from granstat_lammps import _kernels as lammps_new

    folder = tempfile.mkdtemp(prefix="granstat-numbers-")
    lammps_old = load_old(args.baseline, "plugins/granstat_lammps/_kernels.py", "old_lammps_kernels", folder)
    table_old = load_old(args.baseline, "granstat/sources/_table_kernels.py", "old_table_kernels", folder)
    rows, cols = args.rows, args.cols
    n = rows * cols

    def lammps(module, new):
        def read(text, buf):
            out = np.empty((rows, cols), order="F")
            status = np.empty(rows, np.int8)
            where = np.empty(rows, np.int64)
            exact = np.empty(rows, np.int8)
            ends = np.empty(rows, np.int64)
            block = (buf, 0, buf.size - 1, out, status, where, exact, ends, 1)
            module.parse_block_serial(*block) if new else module.parse_block_serial(*block, module.POW10)
            assert not status.any()
            if not exact.all():  # what the reader did next: strtod over the block
                out[...] = np.fromstring(text, sep=" ").reshape(rows, cols)
            return out
        return read

    def table(module):
        if hasattr(module, "parse_table_serial"):  # the one-pass kernel: bytes to columns
            def read_columns(text, buf):
                n = module.count_lines(buf, 0, buf.size)
                numbers = np.empty((cols, n))
                status, written, stopped = (np.zeros(1, np.int64) for _ in range(3))
                module.parse_table_serial(buf, np.array([0, buf.size]), np.zeros(1, np.int64), 0, 0,
                                          np.full(cols, module.NUMBER), np.arange(cols), numbers,
                                          np.zeros((0, n), np.int64), status, written, stopped)
                if status[0] == 1:  # what the reader did next: pandas' parser
                    frame = pd.read_csv(io.BytesIO(text), header=None, sep=" ", dtype=np.float64, engine="c",
                                        na_filter=False, index_col=False)
                    return frame.to_numpy()
                assert not status.any()
                return numbers.T
            return read_columns

        def read(text, buf):
            starts, ends = line_bounds(buf)
            out = np.empty((rows, cols))
            codes = np.zeros((rows, cols), np.int64)
            status = np.empty(rows, np.int64)
            where = np.empty(rows, np.int64)
            is_text = np.zeros(cols, np.bool_)
            module.parse_lines_serial(buf, starts, ends, 0, 0, is_text, out, codes, status, where, module.POW10)
            if (status == 1).any():  # what the reader did next: pandas' parser
                frame = pd.read_csv(io.BytesIO(text), header=None, sep=" ", dtype=np.float64, engine="c",
                                    na_filter=False, index_col=False)
                out = frame.to_numpy()
            else:
                assert not status.any()
            return out
        return read

    def strtod(text, buf):
        return np.fromstring(text, sep=" ").reshape(rows, cols)

    readers = {"lammps-new": lammps(lammps_new, True), "lammps-old": lammps(lammps_old, False),
               "table-new": table(table_new), "table-old": table(table_old), "strtod": strtod}
    formats = {"%g": "%g", "17 digits": "%.17g"}
    results = {}
    for label, fmt in formats.items():
        text = make_text(rows, cols, fmt)
        buf = np.frombuffer(text, dtype=np.uint8)
        expected = np.array([float(t) for t in text.split()]).reshape(rows, cols)
        for name, read in readers.items():  # compile, and check bit for bit
            got = read(text, buf)
            assert np.array_equal(np.asarray(got), expected), (label, name)
        times = {name: [] for name in readers}
        for _ in range(args.repeat):
            for name, read in readers.items():  # interleaved
                t0 = time.thread_time()
                read(text, buf)
                times[name].append(time.thread_time() - t0)
        results[label] = {name: {"seconds_median": statistics.median(t), "numbers_per_s": n / statistics.median(t),
                                 "mb_per_s": len(text) / 1e6 / statistics.median(t)} for name, t in times.items()}
        results[label]["bytes"] = len(text)
        results[label]["ratio_lammps_new_over_old"] = statistics.median(
            o / w for o, w in zip(times["lammps-old"], times["lammps-new"]))
        results[label]["ratio_table_new_over_old"] = statistics.median(
            o / w for o, w in zip(times["table-old"], times["table-new"]))
        results[label]["ratio_lammps_new_over_strtod"] = statistics.median(
            o / w for o, w in zip(times["strtod"], times["lammps-new"]))
    summary = {"rows": rows, "cols": cols, "repeat": args.repeat, "baseline": args.baseline,
               "load_average": os.getloadavg(), "results": results}
    if args.json:
        print(json.dumps(summary, indent=2))
        return 0
    print(f"{rows} rows x {cols} numbers, {args.repeat} interleaved repetitions, one core, "
          f"load average {os.getloadavg()[0]:.2f}; baseline {args.baseline}")
    for label, block in results.items():
        print(f"\n{label} ({block['bytes'] / 1e6:.1f} MB):")
        for name in readers:
            r = block[name]
            print(f"  {name:11s} {r['numbers_per_s'] / 1e6:7.1f} M numbers/s  {r['mb_per_s']:7.1f} MB/s")
        print(f"  lammps new / old {block['ratio_lammps_new_over_old']:.2f}x, table new / old "
              f"{block['ratio_table_new_over_old']:.2f}x, lammps new / strtod "
              f"{block['ratio_lammps_new_over_strtod']:.2f}x (speed, median of per-run ratios)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
