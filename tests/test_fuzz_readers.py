"""A seeded round of tools/fuzz_readers.py: mutated engine files give a dataset or an InputError naming the file.

The tool's longer runs (more seeds and trials, the ../shared fixtures) found the defects its regression tests
name (docs/benchmarks/engines.md, "Mutation fuzzing"); this round keeps every reader to the rule in CI.  On the
code before those fixes (ebdf143) it fails: the DEM-Engine reader's numba typing error on pandas' read-only columns.
"""

import importlib.util
import os

import pytest

from helpers import ROOT

_spec = importlib.util.spec_from_file_location("fuzz_readers", os.path.join(ROOT, "tools", "fuzz_readers.py"))
fuzz = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(fuzz)
#: The cases of files in this repository (the synthetic ones and tests/data), not ../shared's.
LOCAL = [name for name in fuzz.CASES if not (fuzz.source_folder(name) or "").startswith(fuzz.SHARED)]


def test_the_local_cases_cover_every_engine_reader():
    sources = {fuzz.CASES[name][2].get("source", name) for name in LOCAL}
    assert {"yade", "deme", "chrono", "pegs2", "mercurydpm", "lammps", "csv"} <= sources


@pytest.mark.parametrize("name", LOCAL)
def test_mutated_files_are_read_or_refused_naming_their_file(name):
    result = fuzz.run_case(name, seed=2026, trials=16)
    assert result["defects"] == []
    assert sum(result["outcomes"].values()) == 16
