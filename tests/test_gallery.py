"""Every gallery example runs (the docs build runs them too, with sphinx-gallery)."""

import os
import pathlib
import subprocess
import sys

import pytest

pytestmark = pytest.mark.slow  # every example as a script; CI runs them (deselect with -m "not slow")

EXAMPLES = sorted((pathlib.Path(__file__).resolve().parents[1] / "docs" / "examples").glob("plot_*.py"))


@pytest.mark.parametrize("example", EXAMPLES, ids=[p.stem for p in EXAMPLES])
def test_example_runs(example, tmp_path):
    env = dict(os.environ, MPLBACKEND="Agg")
    result = subprocess.run(
        [sys.executable, str(example)], cwd=tmp_path, env=env, capture_output=True, text=True, timeout=300
    )
    assert result.returncode == 0, result.stderr[-3000:]
