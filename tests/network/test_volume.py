"""The stress of a walled pack divides by the pack's volume, not the box's, and says which (issue 22)."""

import os
import sys

import numpy as np
import pytest

import granstat as gs
from helpers import TESTS

LAMMPS = os.path.join(TESTS, "data", "lammps")


@pytest.fixture(scope="module")
def walled():
    """The LAMMPS pack of in.pack: 320 spheres in a 0.04 m x 0.07 m box, under a piston (a granular wall)."""
    return gs.load(os.path.join(LAMMPS, "contacts.granular.dump.gz"), source="lammps", preset="lammps-granular",
                   atoms=os.path.join(LAMMPS, "atoms.granular.dump.gz"))


def test_walled_pack_divides_by_the_walls_box(walled):
    sigma = gs.network.stress(walled)
    pack = 0.04 * walled.piston_position.values  # the walls: x in [0, 0.04], y from the bottom to the piston
    np.testing.assert_allclose(sigma.attrs["volume"], pack, rtol=1e-9)
    assert sigma.attrs["volume_method"] == "pack" and sigma.attrs["volume_bounds"] == "x: wall; y: wall"
    box = gs.network.stress(walled, volume="box")
    assert box.attrs["volume_method"] == "box"
    np.testing.assert_allclose(box.attrs["volume"], walled.box_volume.values)  # was the default: 0.0028 m^2
    np.testing.assert_allclose(sigma.values * pack[:, None, None], box.values * walled.box_volume.values[:, None, None])
    given = gs.network.stress(walled, volume=1e-3)
    assert given.attrs["volume_method"] == "given" and np.all(given.attrs["volume"] == 1e-3)
    s = gs.network.summary(walled)
    np.testing.assert_allclose(s.pressure.values, np.trace(sigma.values, axis1=1, axis2=2) / 2)
    assert s.attrs["volume_method"] == "pack"


def test_janssen_and_depth_profile_use_the_same_region(walled):
    sigma = gs.network.stress(walled)
    j = gs.network.janssen(walled)
    np.testing.assert_allclose(j.attrs["volume"], sigma.attrs["volume"])
    weight = walled.mass.values.sum() * 9.81
    np.testing.assert_allclose(j.unit_weight.values, weight / np.asarray(sigma.attrs["volume"]))
    prof = gs.network.depth_profile(walled, width=1.0)
    np.testing.assert_allclose(prof.attrs["area"], 0.04, rtol=1e-9)
    assert j.attrs["cross_section"] == pytest.approx(0.04)


def test_periodic_pack_without_walls_keeps_its_box():
    ds = gs.load(os.path.join(LAMMPS, "network", "contacts.3d.dump.gz"), source="lammps", preset="lammps-granular",
                 atoms=os.path.join(LAMMPS, "network", "atoms.3d.dump.gz"))
    sigma = gs.network.stress(ds)
    np.testing.assert_allclose(sigma.attrs["volume"], ds.box_volume.values[0])
    assert "periodic box" in sigma.attrs["volume_bounds"]


def test_laguerre_cells_tile_the_pack_and_give_its_stress(walled):
    pytest.importorskip("pyvoro")
    one = walled.granstat.snapshot(2)
    cells = gs.network.particle_volumes(one)
    sigma = gs.network.stress(one)
    assert float(cells.sum()) == pytest.approx(float(sigma.attrs["volume"]), rel=1e-9)
    r = one.radius.values
    assert np.all(cells.values[0] > np.pi * r**2)  # each cell holds its disk
    ps = gs.network.particle_stress(one, volume="voronoi")
    assert ps.attrs["particle_volume"] == "voronoi"
    total = (ps * cells).sum("particle").values / float(sigma.attrs["volume"])
    np.testing.assert_allclose(total, sigma.values, rtol=1e-9, atol=1e-12 * np.abs(sigma.values).max())
    v = gs.network.stress(one, volume="voronoi")
    assert v.attrs["volume_method"] == "voronoi"
    np.testing.assert_allclose(v.values, sigma.values, rtol=1e-9)


def test_laguerre_cells_without_the_extra_name_it(walled, monkeypatch):
    monkeypatch.setitem(sys.modules, "pyvoro", None)
    with pytest.raises(gs.InputError, match=r"granstat\[voronoi\]"):
        gs.network.particle_volumes(walled)
    with pytest.raises(gs.InputError, match="volume"):
        gs.network.stress(walled, volume="hull")
