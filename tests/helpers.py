"""Helpers that several test modules share (imported as ``from helpers import ...``)."""

import os
import pathlib

import numpy as np
import pytest

import granstat as gs
from granstat.dataset import from_snapshots
from granstat.sources import ForceSource

#: The tests folder (the fixtures are in ``TESTS / "data"``, the image baselines in
#: ``TESTS / "baseline_images"``) and the repository root: the test modules sit in
#: subfolders that mirror the code (``tests/<package>/test_<module>.py``).
TESTS = pathlib.Path(__file__).resolve().parent
ROOT = TESTS.parent

#: Skip a test whose numba kernels would run as plain Python (the coverage job sets
#: ``NUMBA_DISABLE_JIT=1``): the DEM runs take minutes there instead of seconds.
needs_jit = pytest.mark.skipif(os.environ.get("NUMBA_DISABLE_JIT") == "1", reason="too slow without the JIT")

#: The mpmath reference values of the special functions (``tools/make_special_reference.py``).
SPECIAL_REFERENCE = TESTS / "data" / "special_reference.npz"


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


# -- the fake resumable source the scene tests share --------------------------------------------------


class PowerCut(RuntimeError):
    """Stands for a crash or a killed job in the middle of a run."""


class ChainSource(ForceSource):
    """Synthetic packs whose every load step continues the random state of the previous one.

    Each step's forces are drawn from the generator left by the step before,
    so a resumed run equals an uninterrupted one only if the state really
    chains.  Every snapshot computed is logged (one line) to ``log``; with the
    file ``fail_marker`` present, the step ``fail_at`` raises :class:`PowerCut`.
    """

    name = "chain"
    description = "test source: chained synthetic load steps"
    requires_path = False
    steps_option = "loads"

    def __init__(self, path=None, *, seed: int = 1, contacts: int = 300, loads=(0.0, 1.0, 2.0), log: str = "",
                 fail_at: int = -1, fail_marker: str = ""):
        if not isinstance(seed, int) or seed < 0:
            raise gs.InputError(f"seed must be a non-negative integer, got {seed!r}", parameter="seed")
        super().__init__(path, seed=seed, contacts=contacts, loads=[float(x) for x in loads], log=log,
                         fail_at=fail_at, fail_marker=fail_marker)

    def _snapshot(self, k, rng):
        o = self.options
        if o["log"]:
            with open(o["log"], "a") as handle:
                handle.write(f"seed={o['seed']} step={k}\n")
        if k == o["fail_at"] and o["fail_marker"] and os.path.exists(o["fail_marker"]):
            raise PowerCut(f"power cut at step {k}")
        load = o["loads"][k]
        forces = rng.gamma(2.0, 0.5, o["contacts"]) * (1.0 + load)
        ids = rng.integers(1, 100, size=(2, o["contacts"]))
        ids[1] += 100  # no contact of a particle with itself
        return {"normal_force": forces, "particle_i": ids[0], "particle_j": ids[1], "applied_load": load,
                "timestep": 1000 * (k + 1)}

    def _read(self):
        rng = np.random.default_rng(self.options["seed"])
        snapshots = [self._snapshot(k, rng) for k in range(len(self.options["loads"]))]
        return from_snapshots(snapshots, source=self.name, source_options=self.options)

    def iter_steps(self, state=None):
        rng = np.random.default_rng(self.options["seed"])
        k = 0
        if state is not None:
            k = state["next"]
            rng.bit_generator.state = state["rng"]
        while k < len(self.options["loads"]):
            snapshot = self._snapshot(k, rng)
            k += 1
            yield (from_snapshots([snapshot], source=self.name, source_options=self.options),
                   {"next": k, "rng": rng.bit_generator.state})


def small_pack_2d(seed=0):
    """A small 2D pack (x-z) with positions, radii, masses, branch vectors and a box."""
    rng = np.random.default_rng(seed)
    n = 20
    x = np.arange(n) % 5 * 2e-3 + 1e-3
    z = np.arange(n) // 5 * 2e-3 + 1e-3
    pairs = [(a, b) for a in range(n) for b in range(a + 1, n) if np.hypot(x[a] - x[b], z[a] - z[b]) < 2.1e-3]
    pairs += [(a, -1) for a in range(5)]
    i, j = (np.array(p) for p in zip(*pairs))
    ids = np.arange(1, n + 1)
    bx = np.where(j >= 0, x[np.maximum(j, 0)] - x[i], 0.0)
    bz = np.where(j >= 0, z[np.maximum(j, 0)] - z[i], -1e-3)
    snapshot = {"normal_force": rng.gamma(2.0, 0.5, i.size), "particle_i": ids[i],
                "particle_j": np.where(j >= 0, ids[np.maximum(j, 0)], -1),
                "branch_x": bx, "branch_y": np.zeros(i.size), "branch_z": bz, "box_volume": 1e-4}
    particles = {"particle_id": ids, "x": x, "y": np.zeros(n), "z": z, "radius": np.full(n, 1e-3),
                 "mass": np.full(n, 3e-5)}
    return gs.dataset.from_snapshots([snapshot], particles=particles, source="test", source_options={},
                                     attrs={"spatial_axes": "x z"})
