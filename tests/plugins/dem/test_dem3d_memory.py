"""``memory_estimate`` in 3D against the bytes of the arrays a run holds, at three sizes (not the resident set)."""

import dataclasses

import numpy as np
import pytest

import granstat as gs
from granstat_dem.options import memory_estimate

from helpers import TESTS, needs_jit

SETTLED = TESTS / "data" / "lammps_3d" / "settled.seed1.pack3d"  # LAMMPS's settled 1500 spheres


def _array_bytes(obj) -> int:
    return sum(v.nbytes for v in vars(obj).values() if isinstance(v, np.ndarray))


@needs_jit
@pytest.mark.parametrize("particles", [300, 800, 1500])
def test_memory_estimate_matches_the_arrays_of_a_3d_run(particles):
    """The lowest ``particles`` spheres of a settled pack (still settled: 2.3-2.5 contacts a sphere), two snapshots.

    Measured: the simulation's arrays (state, neighbour list at its capacity, wall columns), the
    pack's, the two snapshots' contact tables and positions, and the dataset made from them.
    """
    source = gs.open_source("dem", dimension=3, initial=str(SETTLED), loads=[1.0, 2.0], youngs_modulus=1e9,
                            poisson_ratio=0.3)
    full = source.pack()
    keep = np.sort(np.argsort(full.position[:, 2], kind="stable")[:particles])
    pack = dataclasses.replace(full, position=np.ascontiguousarray(full.position[keep]), radius=full.radius[keep],
                               mass=full.mass[keep], velocity=None, omega=None)
    from granstat_dem.simulation3d import Simulation3D

    sim = Simulation3D(pack, friction=0.3, restitution=0.5)
    sim.rebuild_neighbours()
    sim.refresh_forces()
    snapshots = [sim.snapshot(), sim.snapshot()]
    positions = [sim.pos.copy(), sim.pos.copy()]
    contacts = snapshots[0]["normal_force"][0].size if isinstance(snapshots[0]["normal_force"], tuple) else \
        snapshots[0]["normal_force"].size
    assert 2.0 < contacts / particles < 3.0  # a settled pack: what the estimate assumes (2.5)
    kept = sum(np.asarray(v[0] if isinstance(v, tuple) else v).nbytes for snap in snapshots for v in snap.values()
               if isinstance(v[0] if isinstance(v, tuple) else v, np.ndarray))
    dataset = source._dataset(sim, snapshots, positions, False).nbytes
    measured = _array_bytes(sim) + _array_bytes(pack) + kept + sum(p.nbytes for p in positions) + dataset
    assert memory_estimate(particles, 2, 3) == pytest.approx(measured, rel=0.25)
