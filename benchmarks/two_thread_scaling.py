"""How much two threads get out of this machine's two CPUs, by kind of work (the ceiling of the reader threads).

Three bare numba loops (nogil), each run by one thread and then by two
threads at once (the same work each); printed is the two-thread throughput
(2 x one thread's wall time / two threads' wall time; 2.0 where the CPUs
share nothing), three times each:

* latency: a chain of dependent multiply-adds (one execution unit busy);
* throughput (L1): independent integer operations on an L1-resident array
  (every execution unit busy: what two hyperthreads of one core would share);
* parse-like: a branchy byte loop over 2 MB of text.

    python benchmarks/two_thread_scaling.py
"""

from __future__ import annotations

import threading
import time

import numba
import numpy as np


@numba.njit(nogil=True)
def latency(n):
    x = 1.0
    for _ in range(n):
        x = x * 1.0000001 + 1e-9
    return x


@numba.njit(nogil=True)
def throughput(a, reps):
    s0 = s1 = s2 = s3 = 0
    for _ in range(reps):
        for i in range(0, a.size, 4):
            s0 += a[i] ^ (a[i] >> 3)
            s1 += a[i + 1] ^ (a[i + 1] >> 5)
            s2 += a[i + 2] ^ (a[i + 2] >> 7)
            s3 += a[i + 3] ^ (a[i + 3] >> 1)
    return s0 + s1 + s2 + s3


@numba.njit(nogil=True)
def parse_like(buf, reps):
    s = 0
    for _ in range(reps):
        for i in range(buf.size):
            c = buf[i]
            if c == 32:
                s += 1
            elif 48 <= c <= 57:
                s = (s * 10 + (c - 48)) & 0xFFFF
            elif c == 10:
                s ^= 7
    return s


def timed(function, args, threads: int) -> float:
    workers = [threading.Thread(target=function, args=args) for _ in range(threads)]
    start = time.perf_counter()
    for worker in workers:
        worker.start()
    for worker in workers:
        worker.join()
    return time.perf_counter() - start


def main() -> int:
    rng = np.random.default_rng(1)
    words = rng.uniform(0, 1, 200_000)
    text = np.frombuffer(" ".join(f"{w:g}" for w in words).replace("5 ", "5\n").encode()[:2_000_000],
                         dtype=np.uint8).copy()
    array = np.arange(4096, dtype=np.int64)
    jobs = {"latency": (latency, (100_000_000,)), "throughput (L1)": (throughput, (array, 200_000)),
            "parse-like (2 MB)": (parse_like, (text, 60))}
    for function, args in jobs.values():  # compile
        function(*(a[:8] if isinstance(a, np.ndarray) else 10 for a in args))
    import os
    print(f"load average {os.getloadavg()[0]:.2f} before")
    for name, (function, args) in jobs.items():
        ratios = []
        for _ in range(3):
            one = timed(function, args, 1)
            two = timed(function, args, 2)
            ratios.append(2 * one / two)
        print(f"{name:18s} two-thread throughput " + ", ".join(f"{r:.2f}" for r in ratios) + f" (one thread {one:.2f} s)")
    print(f"load average {os.getloadavg()[0]:.2f} after")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
