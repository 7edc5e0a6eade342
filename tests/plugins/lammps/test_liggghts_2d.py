"""The LIGGGHTS fixture as a true 2D pack (tests/data/liggghts, issue 6).

``tests/data/liggghts/in.pack`` runs LIGGGHTS-PUBLIC 3.8.0 in ``dimension 2``
with ``fix enforce2d``: 320 steel spheres at z = 0, settled under gravity
between primitive granular walls and loaded by a servo-controlled mesh piston
at 0.05, 0.15 and 0.40 N (``regenerate.sh`` remakes the dumps).  These tests
check that the fixture really is 2D, that the two traps of this LIGGGHTS
version are avoided (masses per volume, ids written with ``%.10g``), that
every particle's contact forces + wall forces + gravity give the total force
LIGGGHTS wrote, and that ``granstat convert`` then ``granstat fit`` work on it.
"""

import json
import os

import numpy as np
import pytest

import granstat as gs
from granstat.cli import main
from granstat_lammps.dump import iter_frames
from helpers import TESTS

DATA = os.path.join(TESTS, "data", "liggghts")
CONTACTS = os.path.join(DATA, "contacts.dump.gz")
ATOMS = os.path.join(DATA, "atoms.dump.gz")
OPTIONS = dict(pair_gran_local="pos id force delta")
TARGET_LOADS = [0.05, 0.15, 0.40]
G = 9.81
RHO = 7800.0  # kg/m^3, the steel of in.pack


@pytest.fixture(scope="module")
def pack():
    return gs.load(CONTACTS, source="lammps", atoms=ATOMS, **OPTIONS)


@pytest.fixture(scope="module")
def atom_frames():
    return list(iter_frames(ATOMS))


def test_the_pack_is_two_dimensional(pack, atom_frames):
    assert pack.sizes["snapshot"] == 3 and pack.sizes["particle"] == 320
    # every atom and every contact point in the plane z = 0, z periodic (LAMMPS' 2D rule)
    assert np.all(pack.z.values == 0.0)
    assert np.all(pack.contact_z.values == 0.0)
    assert np.all(pack.force_z.values == 0.0)
    for frame in atom_frames:
        assert [b[0] for b in frame.boundary] == ["f", "f", "p"]
        assert np.all(frame.column("fz") == 0.0)  # fix enforce2d
    contact_frame = next(iter_frames(CONTACTS))
    assert np.all(contact_frame.data[:, [2, 5, 11]] == 0.0)  # z of both centres and of the force
    # ...yet a real pack: it moved in the plane, and the spheres touch
    assert np.ptp(pack.x.values[0]) > 0.03 and np.ptp(pack.y.values[0]) > 0.02
    assert (pack.contact_count.values > 500).all()


def test_masses_are_sphere_masses_and_ids_whole_numbers(pack):
    # LIGGGHTS in 2D takes the density per unit area: in.pack sets the masses itself
    radius = pack.radius.values
    assert set(np.round(radius * 1e4, 6)) == {9.0, 11.0}
    np.testing.assert_allclose(pack.mass.values, RHO * 4.0 / 3.0 * np.pi * radius**3, rtol=1e-9)
    # ids written with %.10g (LIGGGHTS' %d prints garbage): 1..320, every one in some contact
    ids = np.concatenate([pack.particle_i.values, pack.particle_j.values[pack.particle_j.values > 0]])
    assert ids.min() == 1 and ids.max() == 320
    np.testing.assert_array_equal(pack.particle_id.values, np.arange(1, 321))


def test_wall_contacts_and_piston_load(pack):
    walls = pack.particle_j.values[pack.particle_j.values < 0]
    assert set(np.unique(walls)) == {-1, -2, -3, -4}  # bottom, piston, left, right
    assert json.loads(pack.attrs["lammps_walls"]) == {"wb": -1, "wt": -2, "wl": -3, "wr": -4}
    np.testing.assert_allclose(pack.applied_load.values, TARGET_LOADS, rtol=0.02)
    offsets = np.concatenate([[0], np.cumsum(pack.contact_count.values)])
    weight = float(pack.mass.values.sum()) * G
    for k in range(3):
        s = slice(offsets[k], offsets[k + 1])
        pj, fn = pack.particle_j.values[s], pack.normal_force.values[s]
        x, y = pack.contact_x.values[s], pack.contact_y.values[s]
        # the wall contact points lie on the walls: bottom y = 0, left x = 0, right x = 0.04 m
        # (store_force gives no overlap: granstat puts the point on the sphere's surface, which
        # is inside the wall by the overlap, below 2 % of the radius here)
        tol = 0.02 * pack.radius.values.max()
        np.testing.assert_allclose(y[pj == -1], 0.0, atol=tol)
        np.testing.assert_allclose(x[pj == -3], 0.0, atol=tol)
        np.testing.assert_allclose(x[pj == -4], 0.04, atol=tol)
        assert (y[pj == -1] <= 0).all() and (x[pj == -3] <= 0).all() and (x[pj == -4] >= 0.04).all()
        # the piston sits on the top of the pack and pushes with the servo's load
        assert abs(pack.piston_position.values[k] - np.max(pack.y.values[k] + pack.radius.values)) < 2e-4
        # the floor carries the weight and the load, less what the frictional side walls hold
        bottom = fn[pj == -1].sum()
        assert 0.5 * (weight + TARGET_LOADS[k]) < bottom < weight + TARGET_LOADS[k]


def test_force_balance_every_particle(pack, atom_frames):
    """contact forces + wall forces + gravity = the total force LIGGGHTS wrote, for every particle."""
    offsets = np.concatenate([[0], np.cumsum(pack.contact_count.values)])
    ids_all = pack.particle_id.values
    for k, frame in enumerate(atom_frames):
        ids = frame.column("id").astype(np.int64)
        order = np.argsort(ids)
        np.testing.assert_array_equal(ids[order], ids_all)
        total = np.stack([frame.column(c) for c in ("fx", "fy", "fz")], axis=1)[order]
        mass = frame.column("mass")[order]
        s = slice(offsets[k], offsets[k + 1])
        pi, pj = pack.particle_i.values[s], pack.particle_j.values[s]
        force = np.stack([pack[f"force_{c}"].values[s] for c in "xyz"], axis=1)

        def balance(forces, keep):
            summed = np.zeros((ids_all.size, 3))
            np.add.at(summed, np.searchsorted(ids_all, pi[keep]), forces[keep])
            pair = keep & (pj > 0)
            np.add.at(summed, np.searchsorted(ids_all, pj[pair]), -forces[pair])  # Newton's third law
            summed[:, 1] -= mass * G
            return np.abs(summed - total).max(axis=1)

        everything = np.ones(pi.size, dtype=bool)
        residual = balance(force, everything)
        scale = mass.mean() * G
        assert residual.max() < 1e-6 * scale, (k, residual.max() / scale)
        # not an empty check: without the wall forces the particles on the walls are far off
        on_walls = np.isin(ids_all, pi[pj < 0])
        assert on_walls.sum() > 30
        assert (balance(force, pj > 0)[on_walls] > 1e-2 * scale).all()
        # and with only the normal part of each contact force it fails by far as well
        n_hat = np.zeros_like(force)
        n_hat[:, 0], n_hat[:, 1] = (pack[f"contact_{c}"].values[s] for c in "xy")
        centre = np.stack([pack[c].values[k] for c in "xyz"], axis=1)[np.searchsorted(ids_all, pi)]
        n_hat = centre - n_hat
        n_hat /= np.linalg.norm(n_hat, axis=1)[:, None]
        normal_only = np.einsum("ij,ij->i", force, n_hat)[:, None] * n_hat
        assert balance(normal_only, everything).max() > 1e3 * max(residual.max(), 1e-12 * scale)


def test_convert_then_fit(tmp_path, capsys):
    out = tmp_path / "liggghts2d.nc"
    code = main(["convert", CONTACTS, "--source", "lammps", "--option", "pair_gran_local=pos id force delta",
                 "--option", f"atoms={ATOMS}", "-o", str(out)])
    assert code == 0 and out.exists()
    assert "3 snapshots" in capsys.readouterr().out
    ds = gs.load_dataset(str(out))
    assert ds.sizes["particle"] == 320 and (ds.particle_j.values == -2).any()
    np.testing.assert_allclose(ds.applied_load.values, TARGET_LOADS, rtol=0.02)
    assert np.all(ds.z.values == 0.0)
    code = main(["fit", str(out), "--models", "gaussian", "--method", "mle", "--format", "json"])
    assert code == 0
    rows = json.loads(capsys.readouterr().out)
    assert [r["snapshot"] for r in rows] == [0, 1, 2]
    assert all(r["model"] == "gaussian" and r["success"] for r in rows)
    assert all(r["nobs"] == n for r, n in zip(rows, ds.contact_count.values))
