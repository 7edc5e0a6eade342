"""Shared fixtures for granstat's tests."""

import os

import matplotlib
import numpy as np
import pytest

matplotlib.use("Agg")
os.environ.setdefault("MPLBACKEND", "Agg")


@pytest.fixture
def rng():
    return np.random.default_rng(12345)


@pytest.fixture
def experimental_csv(tmp_path):
    """A small, real-looking carbon-paper table: two runs, forces in kN, a comment header."""
    path = tmp_path / "forces.csv"
    rng = np.random.default_rng(7)
    lines = ["# carbon paper, steel beads d = 4.76 mm, load 800 N", "run,x,y,F"]
    for run in ("r1", "r2"):
        for _ in range(40):
            lines.append(f"{run},{rng.uniform(0, 0.075):.5f},{rng.uniform(0, 0.075):.5f},{rng.gamma(3, 1 / 3) * 0.02:.6f}")
    path.write_text("\n".join(lines) + "\n")
    return path
