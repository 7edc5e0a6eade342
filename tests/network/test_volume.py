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
        gs.network.stress(walled, volume="convex")


def _lattice_pack(n, d):
    """n^d touching unit-diameter disks (2D, x-y) or spheres (3D) on a square / cubic lattice, one contact chain."""
    grid = np.stack(np.meshgrid(*[np.arange(n) + 0.5] * d, indexing="ij"), axis=-1).reshape(-1, d)
    ids = np.arange(1, len(grid) + 1)
    coords = {a: (grid[:, k] if k < d else np.zeros(len(grid))) for k, a in enumerate("xyz")}
    snap = {"normal_force": np.ones(len(grid) - 1), "particle_i": ids[:-1], "particle_j": ids[1:]}
    ds = gs.from_snapshots([snap], particles={"particle_id": ids, "radius": np.full(len(grid), 0.5), **coords},
                           source="test")
    ds.attrs["spatial_axes"] = " ".join("xyz"[:d])
    return ds


def test_hull_volume_is_the_particles_convex_hull():
    """The hull of the disks / spheres, not of their centres (a square of side n with rounded corners; Steiner's
    formula in 3D: a^3 + 6 a^2 r + 3 pi a r^2 + 4/3 pi r^3 for centres spanning a cube of side a)."""
    n = 6
    square = gs.network.volume_choice(_lattice_pack(n, 2), "hull")
    np.testing.assert_allclose(square[0], n ** 2 - (4 - np.pi) * 0.25, rtol=1e-4)  # centres' hull: (n - 1)^2
    assert square[1] == "hull" and "convex hull" in square[2]
    a, r = n - 1.0, 0.5
    cube = float(gs.network.volume_choice(_lattice_pack(n, 3), "hull")[0][0])
    exact = a ** 3 + 6 * a ** 2 * r + 3 * np.pi * a * r ** 2 + 4 / 3 * np.pi * r ** 3
    assert 0.997 * exact < cube <= exact  # the samples' hull is inside: 0.2 % short with 256 directions


def test_hull_volume_of_a_walled_pack_is_inside_its_walls_box(walled):
    hull = gs.network.stress(walled, volume="hull")
    assert hull.attrs["volume_method"] == "hull"
    pack = np.asarray(gs.network.stress(walled).attrs["volume"])
    assert np.all(hull.attrs["volume"] < pack) and np.all(hull.attrs["volume"] > 0.9 * pack)


def test_hull_volume_of_disks_in_a_line_and_without_positions():
    ds = gs.from_snapshots([{"normal_force": np.ones(2), "particle_i": np.array([1, 2]), "particle_j": np.array([2, 3])}],
                           particles={"particle_id": np.arange(1, 4), "radius": np.full(3, 0.5), "x": np.arange(3.0),
                                      "y": np.zeros(3), "z": np.zeros(3)}, source="test")
    ds.attrs["spatial_axes"] = "x y"
    np.testing.assert_allclose(gs.network.volume_choice(ds, "hull")[0], 2.0 + np.pi / 4, rtol=1e-3)  # a stadium
    bare = gs.from_snapshots([{"normal_force": np.ones(2), "particle_i": np.array([1, 2]),
                               "particle_j": np.array([2, 3])}], source="test")
    with pytest.raises(gs.InputError, match="positions"):
        gs.network.volume_choice(bare, "hull")


def test_walls_on_the_wrong_sides_of_each_other_are_refused(walled):
    """Found by running the network on random walls-only data: the pack's bounds came out inverted (the left wall
    right of the right one), and voro++ then lost 25 of 30 cells."""
    bad = walled.copy(deep=True)
    pi, pj = bad.particle_i.values, bad.particle_j.values
    left, right = gs.dataset.WALL_IDS["left"], gs.dataset.WALL_IDS["right"]
    for ids in (pi, pj):  # every left-wall contact called a right-wall one, and the other way round
        swap = ids == left
        ids[ids == right] = left
        ids[swap] = right
    with pytest.raises(gs.InputError, match=r"snapshot 0: the pack's bounds along x are not in order .* wall "
                                            r"contacts disagree with the positions"):
        gs.network.stress(bad)


def test_centres_far_outside_the_pack_are_refused_before_voro_plus_plus(walled):
    pytest.importorskip("pyvoro")
    moved = walled.copy(deep=True)
    moved["x"].values[0, :5] = 10.0  # five centres 10 m away, past the right wall
    with pytest.raises(gs.InputError, match=r"snapshot 0: 5 particle centre\(s\) lie more than a diameter outside"):
        gs.network.particle_volumes(moved)


def test_a_tessellation_that_loses_cells_is_an_input_error(walled, monkeypatch):
    """pyvoro raises its own VoronoiPlusPlusError: it becomes one line naming the snapshot."""
    from granstat.network import volume

    class VoronoiPlusPlusError(RuntimeError):
        pass

    class FakeVoro:
        @staticmethod
        def compute_2d_voronoi(*args, **kwargs):
            raise VoronoiPlusPlusError("number of cells found was not equal to the number of particles.")

    monkeypatch.setattr(volume, "_voronoi_module", lambda: FakeVoro)
    with pytest.raises(gs.InputError, match=r"snapshot 0: voro\+\+ found fewer Voronoi cells than particles "
                                            r"\(number of cells found"):
        gs.network.particle_volumes(walled)
