"""Shared fixtures for granstat's tests."""

import os
import subprocess
import sys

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


def pip_install_throwaway(root, project: str, package: str, modules: dict[str, str]):
    """Build and pip-install (offline, ``--target``) a throwaway package; return its site folder.

    ``project`` is the package's ``pyproject.toml`` text, ``modules`` maps module
    names of the import package ``package`` to their source.  The site folder goes
    on ``PYTHONPATH`` of a subprocess, so its entry points are found as a real
    third party's would be.
    """
    source = root / "pkg"
    (source / package).mkdir(parents=True)
    (source / "pyproject.toml").write_text(project)
    (source / package / "__init__.py").write_text("")
    for name, text in modules.items():
        (source / package / f"{name}.py").write_text(text)
    site = root / "site"
    subprocess.run(
        [sys.executable, "-m", "pip", "install", "--quiet", "--no-deps", "--no-build-isolation",
         "--no-index", "--target", str(site), str(source)],
        check=True,
    )
    return site
