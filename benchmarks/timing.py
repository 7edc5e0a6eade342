"""The timer every benchmark script shares: wall-clock seconds of a call, over a few repeats.

The scripts run as ``python benchmarks/<name>.py``, so this module is found
beside them (``import timing``).  Times are :func:`time.perf_counter`
differences; the least of several repeats is the figure least disturbed by
the rest of the machine, the median the typical one.
"""

from __future__ import annotations

import time

__all__ = ["times", "best_of"]


def times(func, repeats: int = 1) -> list[float]:
    """Wall-clock seconds of each of ``repeats`` calls of ``func()``, in order."""
    out = []
    for _ in range(repeats):
        start = time.perf_counter()
        func()
        out.append(time.perf_counter() - start)
    return out


def best_of(func, repeats: int = 1) -> float:
    """The least wall-clock seconds of ``repeats`` calls of ``func()``."""
    return min(times(func, repeats))
