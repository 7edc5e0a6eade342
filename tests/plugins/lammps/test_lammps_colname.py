"""``dump_modify colname`` on real LAMMPS output (tests/data/lammps/colname, issue 6).

The Debian LAMMPS (29 Sep 2021) has no ``colname`` keyword; this fixture was
made with LAMMPS 22 Jul 2025 - Update 4 (the PyPI wheel, see
``lammps-version.txt`` and ``regenerate.sh`` next to it): the 2D pack of
``tests/data/lammps/in.pack`` with pair_style granular at one piston load
(0.15 N), its ``dump local`` columns named after the compute keywords
(``index patom1 patom2 dist force fx fy fz p1 ... p12``).  granstat must read
it with no column option, get the same numbers as with an explicit column map,
and the force balance must close, which also checks that the meaning of
``fx fy fz`` (normal force vector) and ``p1 p2 p3`` (tangential force vector)
still holds in this newer LAMMPS.
"""

import json
import os

import numpy as np
import pytest

import granstat as gs
from granstat_lammps.dump import iter_frames
from helpers import TESTS

DATA = os.path.join(TESTS, "data", "lammps", "colname")
CONTACTS = os.path.join(DATA, "contacts.dump.gz")
ATOMS = os.path.join(DATA, "atoms.dump.gz")
NAMES = "index patom1 patom2 dist force fx fy fz p1 p2 p3 p4 p5 p6 p7 p8 p9 p10 p11 p12".split()
G = 9.81


@pytest.fixture(scope="module")
def pack():
    return gs.load(CONTACTS, source="lammps", atoms=ATOMS)  # no pair_local, no columns: the names say it


def test_header_is_the_colname_names_written_by_lammps():
    with open(os.path.join(DATA, "lammps-version.txt")) as handle:
        assert handle.readline().startswith("LAMMPS (22 Jul 2025")
    frame = next(iter_frames(CONTACTS))
    assert list(frame.columns) == NAMES
    assert frame.data.shape == (frame.data.shape[0], 20) and frame.data.shape[0] > 400


def test_colname_gives_the_same_as_an_explicit_map(pack):
    explicit = gs.load(CONTACTS, source="lammps", atoms=ATOMS,
                       columns={number: name for number, name in enumerate(NAMES, start=1)})
    for name in ("normal_force", "tangential_force", "particle_i", "particle_j", "force_x", "force_y"):
        np.testing.assert_array_equal(pack[name].values, explicit[name].values)
    # nothing dropped (cutoff radius: touching pairs only, none tensile), so the pairs come first, in file order
    assert pack.attrs["lammps_zero_force_rows_dropped"] == 0 and pack.attrs["lammps_duplicate_pairs_dropped"] == 0
    assert pack.attrs["lammps_tensile_contacts"] == 0
    rows = next(iter_frames(CONTACTS)).data
    n = rows.shape[0]
    np.testing.assert_array_equal(pack.particle_i.values[:n], rows[:, 1].astype(int))
    np.testing.assert_array_equal(pack.particle_j.values[:n], rows[:, 2].astype(int))
    np.testing.assert_allclose(pack.normal_force.values[:n], rows[:, 4], rtol=1e-12)  # force
    np.testing.assert_allclose(pack.tangential_force.values[:n], rows[:, 11], rtol=1e-12)  # p4
    np.testing.assert_allclose(np.stack([pack[f"force_{c}"].values[:n] for c in "xyz"], axis=1),
                               rows[:, 5:8] + rows[:, 8:11], rtol=1e-12, atol=1e-18)  # fx fy fz + p1 p2 p3
    assert (pack.particle_j.values[n:] < 0).all()

def test_reads_walls_and_load(pack):
    assert pack.sizes["snapshot"] == 1 and pack.sizes["particle"] == 320
    assert set(np.unique(pack.particle_j.values[pack.particle_j.values < 0])) == {-1, -2, -3, -4}
    assert json.loads(pack.attrs["lammps_walls"]) == {"wb": -1, "wt": -2, "wl": -3, "wr": -4}
    np.testing.assert_allclose(pack.applied_load.values, [0.15], rtol=0.02)


def test_columns_mean_what_the_docs_say_in_lammps_2025(pack):
    frame = next(iter_frames(CONTACTS))
    atoms = next(iter_frames(ATOMS))
    d = frame.data
    ids = atoms.column("id").astype(int)
    xyz = np.stack([atoms.column(c) for c in "xyz"], 1)[np.argsort(ids)]
    i, j = d[:, 1].astype(int) - 1, d[:, 2].astype(int) - 1
    branch = d[:, 17:20]  # p10 p11 p12
    np.testing.assert_allclose(branch, xyz[i] - xyz[j], rtol=0, atol=1e-10)
    np.testing.assert_allclose(np.linalg.norm(branch, axis=1), d[:, 3], rtol=1e-8)  # dist
    np.testing.assert_allclose(np.linalg.norm(d[:, 5:8], axis=1), np.abs(d[:, 4]), rtol=1e-8)  # |fx fy fz| = force
    np.testing.assert_allclose(np.linalg.norm(d[:, 8:11], axis=1), d[:, 11], rtol=1e-8, atol=1e-15)  # p4 = |p1..p3|
    assert np.abs(np.einsum("ij,ij->i", d[:, 8:11], branch)).max() < 1e-9 * np.abs(d[:, 11]).max() * 2e-3


def test_force_balance_every_particle(pack):
    """contact forces + wall forces + gravity = the total force per atom LAMMPS wrote."""
    frame = next(iter_frames(ATOMS))
    ids = frame.column("id").astype(np.int64)
    order = np.argsort(ids)
    ids = ids[order]
    total = np.stack([frame.column(c) for c in ("fx", "fy", "fz")], axis=1)[order]
    mass = frame.column("mass")[order]
    pi, pj = pack.particle_i.values, pack.particle_j.values
    force = np.stack([pack[f"force_{c}"].values for c in "xyz"], axis=1)

    def balance(forces):
        summed = np.zeros((ids.size, 3))
        np.add.at(summed, np.searchsorted(ids, pi), forces)
        other = pj > 0
        np.add.at(summed, np.searchsorted(ids, pj[other]), -forces[other])
        summed[:, 1] -= mass * G
        return np.abs(summed - total)[:, :2].max()

    residual = balance(force)
    assert residual < 1e-6 * mass.mean() * G, residual
    # the tangential part (p1..p3) is needed: with the normal vector (fx fy fz) alone it misses by far
    rows = next(iter_frames(CONTACTS)).data
    normal_only = force.copy()
    normal_only[: rows.shape[0]] = rows[:, 5:8]
    assert balance(normal_only) > 1e3 * max(residual, 1e-12 * mass.mean() * G)
