"""The platform a result was computed on: CPU, its features, and the versions that shape the numbers.

A DEM trajectory is chaotic: the last bits of a floating-point sum decide
which of two nearly equal contacts breaks first, and those bits depend on the
SIMD paths NumPy dispatches to and on the instructions numba's LLVM emits for
the host CPU (docs/paper.md, "What repeats").  So every result records where
it was made: the dataset a :class:`~granstat.ForceSource` reads (global
attribute ``platform``), a fit report (``report.attrs["platform"]``) and each
step of a scene (its manifest).  The record is one JSON object:

* ``cpu``: the model name the kernel reports (``/proc/cpuinfo``, else
  ``platform.processor()``), ``machine`` (x86_64, arm64, ...) and the core count;
* ``llvm_cpu``: the CPU LLVM compiles numba kernels for (``NUMBA_CPU_NAME``
  where set, else the host's, e.g. ``znver5``) and ``llvm_features``: the
  CPU flags LLVM enables (``+avx2,+avx512f,...``; the disabled ones left out);
* ``numpy_simd``: the SIMD extensions NumPy found and may dispatch to;
* ``python``, ``numpy``, ``numba``, ``llvmlite``, ``scipy`` versions.
"""

from __future__ import annotations

import functools
import json
import os
import platform as _platform
from importlib import metadata

try:  # numba's LLVM binding (loaded with numba); absent only where numba cannot be imported
    import llvmlite.binding as llvm
except ImportError:  # pragma: no cover - numba is a dependency
    llvm = None
try:  # the SIMD extensions NumPy found (numpy >= 2: numpy._core; before: numpy.core)
    from numpy._core._multiarray_umath import __cpu_features__ as NUMPY_CPU_FEATURES
except ImportError:  # pragma: no cover - numpy < 2
    try:
        from numpy.core._multiarray_umath import __cpu_features__ as NUMPY_CPU_FEATURES
    except ImportError:
        NUMPY_CPU_FEATURES = None

__all__ = ["platform_info", "platform_json"]


def _cpu_model() -> str:
    try:
        with open("/proc/cpuinfo", encoding="utf-8", errors="replace") as handle:
            for line in handle:
                if line.lower().startswith(("model name", "hardware", "cpu model")):
                    return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return _platform.processor() or "unknown"


def _version(name: str) -> str | None:
    try:
        return metadata.version(name)
    except metadata.PackageNotFoundError:
        return None


def _llvm() -> tuple[str | None, str | None]:
    if llvm is None:
        return None, None
    name = os.environ.get("NUMBA_CPU_NAME") or llvm.get_host_cpu_name()
    if os.environ.get("NUMBA_CPU_NAME"):
        return name, os.environ.get("NUMBA_CPU_FEATURES", "")
    try:
        features = llvm.get_host_cpu_features().flatten()
    except RuntimeError:
        return name, None
    return name, ",".join(sorted(f for f in features.split(",") if f.startswith("+")))


def _numpy_simd() -> str | None:
    if NUMPY_CPU_FEATURES is None:
        return None
    return " ".join(name for name, present in NUMPY_CPU_FEATURES.items() if present)


@functools.lru_cache(maxsize=1)
def _static() -> dict:
    llvm_cpu, llvm_features = _llvm()
    return {
        "cpu": _cpu_model(),
        "machine": _platform.machine(),
        "cores": os.cpu_count(),
        "llvm_cpu": llvm_cpu,
        "llvm_features": llvm_features,
        "numpy_simd": _numpy_simd(),
        "python": _platform.python_version(),
        **{name: _version(name) for name in ("numpy", "numba", "llvmlite", "scipy")},
    }


def platform_info() -> dict:
    """The platform record (module docstring) as a dict; ``NUMBA_CPU_NAME`` is read at each call."""
    info = dict(_static())
    if os.environ.get("NUMBA_CPU_NAME"):
        info["llvm_cpu"] = os.environ["NUMBA_CPU_NAME"]
        info["llvm_features"] = os.environ.get("NUMBA_CPU_FEATURES", "")
    return info


def platform_json() -> str:
    """:func:`platform_info` as one JSON string (a netCDF global attribute)."""
    return json.dumps(platform_info(), sort_keys=True)
