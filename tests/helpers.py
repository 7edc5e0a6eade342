"""Helpers that several test modules share (imported as ``from helpers import ...``)."""

import os
import pathlib

import numpy as np
import pytest

#: Skip a test whose numba kernels would run as plain Python (the coverage job sets
#: ``NUMBA_DISABLE_JIT=1``): the DEM runs take minutes there instead of seconds.
needs_jit = pytest.mark.skipif(os.environ.get("NUMBA_DISABLE_JIT") == "1", reason="too slow without the JIT")

#: The mpmath reference values of the special functions (``tools/make_special_reference.py``).
SPECIAL_REFERENCE = pathlib.Path(__file__).parent / "data" / "special_reference.npz"


def special_reference(section: str):
    """The reference table, with the arrays of ``section`` (``mwright``, ``neutral``, ``stfd``).

    A missing file or section fails the test: the table is part of the
    repository, so its absence is a broken checkout, never a reason to skip.
    """
    if not SPECIAL_REFERENCE.exists():
        pytest.fail(f"{SPECIAL_REFERENCE} is missing: run tools/make_special_reference.py")
    data = np.load(SPECIAL_REFERENCE)
    if f"{section}_x" not in data.files:
        pytest.fail(f"{SPECIAL_REFERENCE} has no {section} section: run tools/make_special_reference.py")
    return data
