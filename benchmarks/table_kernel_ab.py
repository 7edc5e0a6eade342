"""The table kernel at head against another commit's, in one process, on the engines' own tables.

Times ``parse_table_serial`` (``granstat/sources/_table_kernels.py``), head's and
the ``--baseline`` commit's (its file loaded from ``git show``; it imports
head's ``granstat.sources._number_kernels``, which keeps every name the old
kernels use), on the bytes of ``benchmarks/engines_read.py``'s files (written in
a temporary folder): the YADE interactions text (15 columns of 17-digit
``repr`` numbers, 285-byte rows) and the DEM-Engine contact CSV (``%g``, a
text column and the wildcards).  Each repetition runs both kernels, one after
the other (interleaved); the figure is the thread's CPU time
(``time.thread_time``), min and median over ``--repeat``; both kernels' numbers
are checked to be the same bits.

    python benchmarks/table_kernel_ab.py --baseline bfe6c4f --repeat 15
"""

from __future__ import annotations

import argparse
import os
import statistics
import sys
import tempfile
import time

import numpy as np

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from engines_read import make_deme, make_yade  # noqa: E402
from number_parse import load_old  # noqa: E402


def table_inputs(path: str, names: list, delimiter: str | None, skip_lines: int, text_columns=()):
    """The kernel's arguments for the whole table ``path`` (one byte range, as ``read_table`` gives a serial read)."""
    from granstat.sources._table_kernels import NUMBER, TEXT, count_lines
    from granstat.sources.tables import _body

    whole = np.fromfile(path, dtype=np.uint8)
    buf = whole[_body(whole, skip_lines):]
    rows = int(count_lines(buf, 0, buf.size))
    kinds = np.array([TEXT if name in text_columns else NUMBER for name in names], dtype=np.int64)
    slots = np.zeros(len(names), dtype=np.int64)
    for kind in (NUMBER, TEXT):
        where = np.flatnonzero(kinds == kind)
        slots[where] = np.arange(where.size)
    numbers = np.empty((int((kinds == NUMBER).sum()), rows))
    codes = np.zeros((int((kinds == TEXT).sum()), rows), dtype=np.int64)
    return buf, rows, (np.array([0, buf.size], dtype=np.int64), np.zeros(1, np.int64),
                       0 if delimiter is None else ord(delimiter), ord("#"), kinds, slots, numbers, codes)


def run(module, buf, args) -> tuple[float, np.ndarray]:
    starts, before, delimiter, comment, kinds, slots, numbers, codes = args
    numbers = np.empty_like(numbers)
    status, rows, lines = np.zeros(1, np.int64), np.zeros(1, np.int64), np.zeros(1, np.int64)
    t0 = time.thread_time()
    module.parse_table_serial(buf, starts, before, delimiter, comment, kinds, slots, numbers, codes, status, rows,
                              lines)
    elapsed = time.thread_time() - t0
    if status[0] != 0:
        raise RuntimeError(f"{module.__name__}: status {status[0]}")
    return elapsed, numbers


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--baseline", default="bfe6c4f", help="git commit of the old table kernel")
    parser.add_argument("--repeat", type=int, default=15)
    parser.add_argument("--mb", type=float, default=20.0)
    options = parser.parse_args(argv)
    from granstat.sources import _table_kernels as new

    with tempfile.TemporaryDirectory() as folder:
        old = load_old(options.baseline, "granstat/sources/_table_kernels.py", "old_table_kernels", folder)
        rng = np.random.default_rng(1)
        yade, _ = make_yade(folder, options.mb, rng)
        deme, _ = make_deme(folder, options.mb, rng)
        with open(deme) as handle:
            deme_names = handle.readline().strip().split(",")
        tables = {"yade interactions": table_inputs(yade, [f"c{k}" for k in range(15)], None, 2),
                  "deme contacts": table_inputs(deme, deme_names, ",", 1, text_columns=("contact_type",))}
        print(f"load average {os.getloadavg()[0]:.2f}; baseline {options.baseline}; one thread, CPU time")
        for label, (buf, rows, args) in tables.items():
            _, reference = run(new, buf, args)
            _, theirs = run(old, buf, args)
            if reference.tobytes() != theirs.tobytes():
                raise RuntimeError(f"{label}: the kernels' numbers differ")
            times = {"head": [], options.baseline: []}
            for _ in range(options.repeat):
                times["head"].append(run(new, buf, args)[0])
                times[options.baseline].append(run(old, buf, args)[0])
            ratios = [b / h for h, b in zip(times["head"], times[options.baseline])]
            print(f"{label}: {buf.size / 1e6:.1f} MB, {rows} rows")
            for name, values in times.items():
                best = min(values)
                print(f"  {name:10s} min {best * 1e3:6.2f} ms  median {statistics.median(values) * 1e3:6.2f} ms  "
                      f"{best * 1e9 / rows:5.0f} ns/row  {best * 1e9 / buf.size:.3f} ns/byte")
            print(f"  head speed / {options.baseline}: {statistics.median(ratios):.2f}x (median of per-run ratios)")
        print(f"load average {os.getloadavg()[0]:.2f}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
