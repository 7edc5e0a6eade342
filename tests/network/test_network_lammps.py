"""granstat.network against LAMMPS itself (tests/data/lammps/network, issue 11).

``in.network`` (LAMMPS 29 Sep 2021, ``regenerate.sh``) compresses a periodic
pack of frictional polydisperse spheres (2D: 100 disks in x-y; 3D: 216
spheres) until they overlap and dumps, at one step, the contacts
(``compute pair/local ... fx fy fz p1..p12``: the normal and tangential force
vectors and the branch vector), the atoms with ``compute contact/atom``, and the
six components of ``compute pressure NULL pair`` (the pair virial over the box
volume, the area in 2D).  The pack is not static (LAMMPS's virial identity
holds at any instant), so the stress is not symmetric: LAMMPS reports
``sum (x_i - x_j)_a f_b`` for a <= b, which is ``sigma[a, b]`` (row: branch).
"""

import os

import numpy as np
import pytest

import granstat as gs
from granstat_lammps.dump import iter_frames
from helpers import TESTS

DATA = os.path.join(TESTS, "data", "lammps", "network")
PAIRS = {"xx": (0, 0), "yy": (1, 1), "zz": (2, 2), "xy": (0, 1), "xz": (0, 2), "yz": (1, 2)}


def _load(dim):
    return gs.load(os.path.join(DATA, f"contacts.{dim}d.dump.gz"), source="lammps", preset="lammps-granular",
                   atoms=os.path.join(DATA, f"atoms.{dim}d.dump.gz"))


@pytest.fixture(scope="module", params=[2, 3])
def pack(request):
    dim = request.param
    pressure = np.loadtxt(os.path.join(DATA, f"pressure.{dim}d.txt"))
    return dim, _load(dim), pressure


def test_pack_dimension_and_box(pack):
    dim, ds, pressure = pack
    assert gs.network.spatial_axes(ds) == (("x", "y") if dim == 2 else ("x", "y", "z"))
    assert float(ds.box_volume.values[0]) == pytest.approx(pressure[6], rel=1e-12)
    assert ds.box_volume.attrs["units"] == ("m^2" if dim == 2 else "m^3")
    assert ds.sizes["contact"] > 100
    assert np.any(ds.tangential_force.values > 1e-3 * ds.normal_force.values)  # friction is in the test


def test_stress_without_walls_is_lammps_pair_virial(pack):
    dim, ds, pressure = pack
    sigma = gs.network.stress(ds, volume="box", walls=False)  # V: the box, as LAMMPS divides by it
    s = sigma.values[0]
    names = ["xx", "yy", "zz", "xy", "xz", "yz"]
    scale = np.abs(pressure[:6]).max()
    assert scale > 0
    for name, value in zip(names, pressure[:6]):
        a, b = PAIRS[name]
        if dim == 2 and "z" in name:
            assert value == 0.0
            continue
        assert abs(s[a, b] - value) <= 1e-9 * scale, (name, s[a, b], value)
    # the scalar pressure of LAMMPS: trace / d
    p = gs.network.principal_stresses(sigma).pressure.values[0]
    assert p == pytest.approx(np.mean(pressure[:dim]), rel=1e-9)


def test_contacts_per_particle_are_lammps_contact_atom(pack):
    dim, ds, _ = pack
    frame = next(iter_frames(os.path.join(DATA, f"atoms.{dim}d.dump.gz")))
    ids = frame.column("id").astype(np.int64)
    lammps = frame.column("c_cont").astype(np.int64)
    co = gs.network.coordination(ds)
    ours = dict(zip(co.particle_id.values.tolist(), co["contacts"].values[0].tolist()))
    np.testing.assert_array_equal([ours[i] for i in ids], lammps)
    assert float(co.z_mean.values[0]) == pytest.approx(lammps.mean())


def test_summary_on_the_lammps_packs(pack):
    dim, ds, pressure = pack
    s = gs.network.summary(ds)
    assert s.attrs["dimension"] == dim
    assert float(s.pressure_pairs.values[0]) == pytest.approx(np.mean(pressure[:dim]), rel=1e-9)
    assert 0 < float(s.strong_contact_fraction.values[0]) < 0.6


def test_liggghts_pack_stress_from_its_own_columns():
    """LIGGGHTS ``pair/gran/local pos id force``: sigma = sum (x_i - x_j) (x) F_i / A, from the raw columns."""
    folder = os.path.join(TESTS, "data", "liggghts")
    contacts = os.path.join(folder, "contacts.dump.gz")
    ds = gs.load(contacts, source="lammps", pair_gran_local="pos id force delta",
                 atoms=os.path.join(folder, "atoms.dump.gz"))
    assert gs.network.spatial_axes(ds) == ("x", "y")
    sigma = gs.network.stress(ds, volume="box", walls=False)  # divided by the box, as this check
    frames = list(iter_frames(contacts))
    assert len(frames) == ds.sizes["snapshot"]
    for k, frame in enumerate(frames):
        data = frame.data
        area = np.prod(np.diff(frame.box[:2], axis=1))
        branch = data[:, 0:2] - data[:, 3:5]  # x_i - x_j
        force = data[:, 9:11]  # on i
        expected = branch.T @ force / area
        np.testing.assert_allclose(sigma.values[k], expected, rtol=1e-9, atol=1e-12 * np.abs(expected).max())
    summary = gs.network.summary(ds)
    assert np.all(summary.pressure.values > 0) and np.all(summary.z_mean.values > 3)
    # a static pack: the walls carry the pack's weight plus the piston's push
    walls = gs.network.walls(ds)
    weight = float(ds["mass"].values.sum() * 9.81)
    up = walls.force_y.sel(wall=["bottom", "left", "right"]).sum("wall").values
    top = -walls.force_y.sel(wall="top").values
    np.testing.assert_allclose(up - top, weight, rtol=1e-3)
    np.testing.assert_allclose(top, ds.applied_load.values, rtol=1e-9)


def test_lammps_contact_atom_counts_pairs_only_in_a_walled_pack():
    """compute contact/atom does not count fix wall/gran contacts: granstat's pair_contacts equal it, per particle."""
    folder = os.path.join(TESTS, "data", "lammps", "contact_atom")
    ds = gs.load(os.path.join(folder, "contacts.granular.dump.gz"), source="lammps", preset="lammps-granular",
                 atoms=os.path.join(folder, "atoms.granular.dump.gz"))
    frame = next(iter_frames(os.path.join(folder, "atoms.granular.dump.gz")))
    lammps = dict(zip(frame.column("id").astype(np.int64).tolist(), frame.column("c_cont").astype(np.int64).tolist()))
    co = gs.network.coordination(ds)
    ids = co.particle_id.values.tolist()
    expected = np.array([lammps[i] for i in ids])
    np.testing.assert_array_equal(co.pair_contacts.values[0], expected)  # all 320 particles
    walls = co["contacts"].values[0] - co.pair_contacts.values[0]
    assert walls.sum() == int((ds.particle_j.values < 0).sum() + (ds.particle_i.values < 0).sum()) > 0
    assert np.count_nonzero(co["contacts"].values[0] != expected) == np.count_nonzero(walls)  # 32 touch a wall
