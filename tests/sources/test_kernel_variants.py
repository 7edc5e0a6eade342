"""Each compiled kernel has a numba cache file of its own: a threaded variant is never the serial one loaded.

numba keys a cache file by the function's name and line, not by its compile
options (numba issue #6845): before :func:`njit_variant`, the table reader's
``parse_table_parallel`` loaded ``parse_table_serial``'s code from the
cache wherever the serial one had run first, and ran on one thread.
"""

import importlib
import os
import pkgutil
import subprocess
import sys
import textwrap

import numba
import pytest
from numba.core.registry import CPUDispatcher

import granstat
from granstat.sources import _table_kernels
from granstat.sources._kernel_variants import njit_variant

PLUGINS = os.path.join(os.path.dirname(os.path.dirname(granstat.__file__)), "plugins")


def _kernel_modules():
    """The modules of granstat and of the built-in plugins that hold numba kernels (``_*kernels*`` by name)."""
    names = []
    for module in pkgutil.walk_packages(granstat.__path__, "granstat."):
        names.append(module.name)
    for package in sorted(os.listdir(PLUGINS)):
        if package.startswith("granstat_") and os.path.isdir(os.path.join(PLUGINS, package)):
            names.append(package)
            path = [os.path.join(PLUGINS, package)]
            names += [module.name for module in pkgutil.walk_packages(path, package + ".")]
    return [name for name in names if "kernel" in name.rsplit(".", 1)[-1]]


def test_every_cached_kernel_has_its_own_cache_file():
    modules = _kernel_modules()
    assert "granstat.sources._table_kernels" in modules and "granstat_lammps._kernels" in modules
    owners = {}
    for name in modules:
        module = importlib.import_module(name)
        for attribute, value in vars(module).items():
            if isinstance(value, CPUDispatcher) and value._cache is not None and value.__module__ == name:
                index = getattr(value._cache, "_cache_file", None)
                if index is None:  # a dispatcher without a file cache
                    continue
                owners.setdefault(index._index_path, set()).add(id(value))
    assert len(owners) > 20
    shared = {path: ids for path, ids in owners.items() if len(ids) > 1}
    assert not shared, f"kernels sharing one numba cache file: {sorted(shared)}"


def test_the_table_kernels_are_two_variants_of_one_function():
    serial, parallel = _table_kernels.parse_table_serial, _table_kernels.parse_table_parallel
    assert serial.py_func.__code__ is parallel.py_func.__code__
    assert serial.targetoptions.get("parallel") is None and parallel.targetoptions["parallel"] is True
    assert serial.targetoptions["nogil"] and parallel.targetoptions["nogil"]


def test_a_threaded_variant_compiled_after_its_serial_one_is_threaded(tmp_path):
    """In a fresh cache the serial variant runs (and is written) first; the parallel one must still be
    compiled with threads, in this process and when loaded from the cache in the next."""
    (tmp_path / "toy_kernels.py").write_text(textwrap.dedent("""
        import numpy as np
        from numba import prange
        from granstat.sources._kernel_variants import njit_variant

        def _fill(out):
            for k in prange(out.size):
                out[k] = k

        fill_serial = njit_variant(_fill, "serial")
        fill_parallel = njit_variant(_fill, "parallel", parallel=True)
    """))
    script = textwrap.dedent("""
        import numba, numpy as np, toy_kernels
        out = np.zeros(64)
        toy_kernels.fill_serial(out)
        try:
            numba.threading_layer()
            print("threads before", flush=True)
        except ValueError:
            pass
        toy_kernels.fill_parallel(out)
        assert (out == np.arange(64)).all()
        numba.threading_layer()  # raises where the serial code was loaded for the parallel variant
        print("hits", sum(toy_kernels.fill_parallel.stats.cache_hits.values()))
    """)
    environment = dict(os.environ, NUMBA_CACHE_DIR=str(tmp_path / "cache"), NUMBA_NUM_THREADS="2",
                       PYTHONPATH=os.pathsep.join([str(tmp_path), os.environ.get("PYTHONPATH", "")]))
    runs = [subprocess.run([sys.executable, "-c", script], cwd=tmp_path, env=environment, capture_output=True,
                           text=True, timeout=300) for _ in range(2)]
    for run in runs:
        assert run.returncode == 0, run.stderr
        assert "threads before" not in run.stdout
    assert runs[0].stdout.split()[-1] == "0" and runs[1].stdout.split()[-1] == "1"  # compiled, then loaded


def test_njit_variant_names_its_copy_and_keeps_the_function():
    def twice(x, factor=2):
        """Doc."""
        return factor * x

    kernel = njit_variant(twice, "serial")
    assert kernel(3) == 6 and kernel(3, 3) == 9
    assert kernel.py_func.__qualname__.endswith("twice__serial") and kernel.__doc__ == "Doc."
    assert twice.__qualname__.endswith(".twice")
    with pytest.raises(TypeError):
        njit_variant(twice, "serial", cache=False)  # the cache is what the variant is for
