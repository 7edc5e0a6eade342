"""The ``lammps`` source on real LAMMPS and LIGGGHTS output (tests/data/lammps, tests/data/liggghts).

The fixtures are 2D packs of 320 steel spheres settled and loaded by a piston
at 0.05, 0.15 and 0.40 N, made with the real engines (see the in.pack scripts
and regenerate.sh next to them).  The force-balance test is the check of what
every column means: for every particle, the contact forces read by granstat
plus the wall forces plus gravity must give the total force the engine wrote
in the atom dump.
"""

import json
import os
import subprocess
import sys

import numpy as np
import pytest

import granstat as gs
from granstat_lammps import columns as lcolumns
from granstat_lammps.dump import iter_frames
from granstat_lammps.source import LammpsSource
from helpers import TESTS

HERE = TESTS
LAMMPS = os.path.join(HERE, "data", "lammps")
LIGGGHTS = os.path.join(HERE, "data", "liggghts")
TARGET_LOADS = [0.05, 0.15, 0.40]
G = 9.81

CASES = {
    "lammps-granular": dict(path=os.path.join(LAMMPS, "contacts.granular.dump.gz"),
                            atoms=os.path.join(LAMMPS, "atoms.granular.dump.gz"),
                            options=dict(pair_local="dist force fx fy fz p1 p2 p3 p4 p5 p6 p7 p8 p9 p10 p11 p12")),
    "lammps-hooke": dict(path=os.path.join(LAMMPS, "contacts.hooke.dump.gz"),
                         atoms=os.path.join(LAMMPS, "atoms.hooke.dump.gz"),
                         options=dict(preset="lammps-gran-history")),
    "liggghts": dict(path=os.path.join(LIGGGHTS, "contacts.dump.gz"),
                     atoms=os.path.join(LIGGGHTS, "atoms.dump.gz"),
                     options=dict(pair_gran_local="force id delta pos")),  # any order: the compute's is fixed
}


@pytest.fixture(scope="module", params=list(CASES))
def case(request):
    spec = CASES[request.param]
    ds = gs.load(spec["path"], source="lammps", atoms=spec["atoms"], **spec["options"])
    return request.param, spec, ds


def test_reads_real_output_with_walls(case):
    name, spec, ds = case
    assert ds.attrs["source"] == "lammps"
    assert ds.sizes["snapshot"] == 3 and ds.sizes["particle"] == 320
    counts = ds.contact_count.values
    assert (counts > 400).all()
    walls = ds.particle_j.values[ds.particle_j.values < 0]
    assert set(np.unique(walls)) == {-1, -2, -3, -4}  # bottom, piston, left, right
    assert json.loads(ds.attrs["lammps_walls"]) == {"wb": -1, "wt": -2, "wl": -3, "wr": -4}
    # the piston load the servo held each snapshot at (the engines printed these)
    np.testing.assert_allclose(ds.applied_load.values, TARGET_LOADS, rtol=0.02)
    assert (ds.normal_force.values >= 0).all() and (ds.normal_force.values > 0).mean() > 0.99
    assert np.isfinite(ds.tangential_force.values).all()
    assert (ds.radius.values > 0.8e-3).all() and (ds.radius.values < 1.2e-3).all()
    assert ds.x.dims == ("snapshot", "particle")
    # contact points lie between the two centres (pairs) and near the walls (walls)
    rel = ds.overlap.values / (2 * 1e-3)
    pairs = ds.particle_j.values > 0
    assert (rel[pairs] > 0).all() and (rel[pairs] < 0.05).all()
    assert ds.mean_relative_overlap.values.shape == (3,)
    # the bottom wall carries the weight of the pack plus the piston load (2D: walls are frictional,
    # so the side walls take some of it; check the order of magnitude)
    weight = float(ds.mass.values.sum()) * G
    for k in range(3):
        sl = ds.snapshot_index.values == k
        bottom = ds.normal_force.values[sl & (ds.particle_j.values == -1)].sum()
        assert 0.5 * weight < bottom < weight + TARGET_LOADS[k] + 1e-9


def test_force_balance_every_particle(case):
    """contact forces + wall forces + gravity = the total force per atom the engine wrote."""
    name, spec, ds = case
    frames = list(iter_frames(spec["atoms"]))
    offsets = np.concatenate([[0], np.cumsum(ds.contact_count.values)])
    for k, frame in enumerate(frames):
        ids = frame.column("id").astype(np.int64)
        order = np.argsort(ids)
        ids = ids[order]
        total = np.stack([frame.column(c) for c in ("fx", "fy", "fz")], axis=1)[order]
        mass = frame.column("mass")[order]
        s = slice(offsets[k], offsets[k + 1])
        pi, pj = ds.particle_i.values[s], ds.particle_j.values[s]
        force = np.stack([ds[f"force_{c}"].values[s] for c in "xyz"], axis=1)
        summed = np.zeros((ids.size, 3))
        np.add.at(summed, np.searchsorted(ids, pi), force)
        other = pj > 0
        np.add.at(summed, np.searchsorted(ids, pj[other]), -force[other])  # Newton's third law
        summed[:, 1] -= mass * G
        residual = np.abs(summed - total)[:, :2]  # in the plane of the 2D pack
        assert residual.max() < 1e-6 * (mass.mean() * G), (name, k, residual.max())
        # and the check is not empty: with the normal parts only it fails by far
        centre = np.stack([ds[c].values[k] for c in "xyz"], axis=1)[np.searchsorted(ds.particle_id.values, pi)]
        point = np.stack([ds[f"contact_{c}"].values[s] for c in "xyz"], axis=1)
        n_hat = (centre - point) / np.linalg.norm(centre - point, axis=1)[:, None]
        normal_part = np.einsum("ij,ij->i", force, n_hat)[:, None] * n_hat
        np.testing.assert_allclose(np.einsum("ij,ij->i", force, n_hat), ds.normal_force.values[s],
                                   rtol=1e-6, atol=1e-12)
        summed_n = np.zeros((ids.size, 3))
        np.add.at(summed_n, np.searchsorted(ids, pi), normal_part)
        np.add.at(summed_n, np.searchsorted(ids, pj[other]), -normal_part[other])
        summed_n[:, 1] -= mass * G
        assert np.abs(summed_n - total)[:, :2].max() > 1e3 * residual.max()


def test_normal_force_from_total_force_projection():
    """LIGGGHTS 'force' is the total force: the normal force is its projection on the branch vector."""
    spec = CASES["liggghts"]
    ds = gs.load(spec["path"], source="lammps", atoms=spec["atoms"], **spec["options"])
    frame = next(iter_frames(spec["path"]))
    pos = frame.data[:, 0:6]
    f = frame.data[:, 9:12]
    b = pos[:, :3] - pos[:, 3:]
    fn = np.einsum("ij,ij->i", f, b / np.linalg.norm(b, axis=1)[:, None])
    n = frame.data.shape[0]
    np.testing.assert_allclose(ds.normal_force.values[:n], np.maximum(fn, 0), rtol=1e-12, atol=1e-15)
    ft = np.linalg.norm(f - fn[:, None] * b / np.linalg.norm(b, axis=1)[:, None], axis=1)
    np.testing.assert_allclose(ds.tangential_force.values[:n], ft, rtol=1e-9, atol=1e-15)
    # the same contacts with branch vectors from the atom file instead of the pos group
    columns = {f"c_cpgl[{k}]": field for k, field in
               zip(range(7, 14), ["particle_i", "particle_j", "periodic", "force_x", "force_y", "force_z", "overlap"])}
    ds2 = gs.load(spec["path"], source="lammps", atoms=spec["atoms"], columns=columns, property_local=None)
    np.testing.assert_allclose(ds2.normal_force.values, ds.normal_force.values, rtol=1e-8, atol=1e-14)


def test_lammps_pair_local_columns_meaning():
    """pair_style granular: force = normal, fx fy fz = normal vector, p1..p3 tangential, p10..p12 = x_i - x_j."""
    spec = CASES["lammps-granular"]
    frame = next(iter_frames(spec["path"]))
    atoms = next(iter_frames(spec["atoms"]))
    d = frame.data
    ids = atoms.column("id").astype(int)
    xyz = np.stack([atoms.column(c) for c in "xyz"], 1)[np.argsort(ids)]
    i, j = d[:, 1].astype(int) - 1, d[:, 2].astype(int) - 1
    branch = d[:, 17:20]
    np.testing.assert_allclose(branch, xyz[i] - xyz[j], rtol=0, atol=1e-10)  # %.10g positions
    np.testing.assert_allclose(np.linalg.norm(d[:, 5:8], axis=1), np.abs(d[:, 4]), rtol=1e-8)
    np.testing.assert_allclose(np.linalg.norm(d[:, 8:11], axis=1), d[:, 11], rtol=1e-8, atol=1e-15)
    tangential_dot_branch = np.einsum("ij,ij->i", d[:, 8:11], branch)
    assert np.abs(tangential_dot_branch).max() < 1e-9 * np.abs(d[:, 11]).max() * 2e-3


def test_gran_history_needs_its_pair_style_only_for_p5_and_up():
    spec = CASES["lammps-hooke"]
    a = gs.load(spec["path"], source="lammps", preset="lammps-gran-history")
    b = gs.load(spec["path"], source="lammps",
                pair_local="dist force fx fy fz p1 p2 p3 p4 p5 p6 p7 p8 p9 p10", pair_style="gran/hooke/history")
    np.testing.assert_array_equal(a.normal_force.values, b.normal_force.values)
    np.testing.assert_array_equal(a.tangential_force.values, b.tangential_force.values)
    assert "particle_id" not in a.coords  # no atom file: no particle data, no wall contacts
    assert (a.particle_j.values > 0).all()


def test_convert_and_fit_from_the_command_line(tmp_path):
    out = tmp_path / "pack.nc"
    spec = CASES["lammps-granular"]
    cmd = [sys.executable, "-m", "granstat.cli", "convert", spec["path"], "--source", "lammps",
           "--option", "preset=lammps-granular", "--option", f"atoms={spec['atoms']}", "-o", str(out)]
    run = subprocess.run(cmd, capture_output=True, text=True, timeout=120)
    assert run.returncode == 0, run.stderr
    assert "3 snapshots" in run.stdout
    ds = gs.load_dataset(str(out))
    assert ds.sizes["snapshot"] == 3 and (ds.particle_j.values == -2).any()
    np.testing.assert_allclose(ds.applied_load.values, TARGET_LOADS, rtol=0.02)
    report = gs.fit(ds, models=["gaussian"], method="mle")
    assert len(report.table) == 3


def test_convert_liggghts_cli_main(tmp_path, capsys):
    from granstat.cli import main

    out = tmp_path / "liggghts.nc"
    spec = CASES["liggghts"]
    code = main(["convert", spec["path"], "--source", "lammps", "--option", "pair_gran_local=pos id force delta",
                 "--option", f"atoms={spec['atoms']}", "-o", str(out)])
    assert code == 0 and out.exists()
    assert "3 snapshots" in capsys.readouterr().out
    code = main(["convert", spec["path"], "--source", "lammps", "--option", "pair_gran_local=pos id",
                 "-o", str(tmp_path / "bad.nc")])
    assert code == 2 and not (tmp_path / "bad.nc").exists()


def test_guess_can_open(tmp_path):
    assert LammpsSource.guess_can_open(CASES["lammps-granular"]["path"])
    assert LammpsSource.guess_can_open(CASES["liggghts"]["atoms"])
    assert gs.sources.guess_source(CASES["lammps-granular"]["path"]) is LammpsSource
    other = tmp_path / "forces.csv"
    other.write_text("force\n1\n")
    assert not LammpsSource.guess_can_open(other)
    assert not LammpsSource.guess_can_open(tmp_path / "missing.dump")


# ------------------------------------------------------------------ columns
def _local(tmp_path, header, rows, name="dump.local"):
    lines = ["ITEM: TIMESTEP", "0", "ITEM: NUMBER OF ENTRIES", str(len(rows)), "ITEM: BOX BOUNDS pp pp pp",
             "0 1", "0 1", "0 1", f"ITEM: ENTRIES {header}"] + [" ".join(map(str, r)) for r in rows]
    path = tmp_path / name
    path.write_text("\n".join(lines) + "\n")
    return str(path)


def test_colname_headers_and_explicit_columns(tmp_path):
    # dump_modify colname: names that already say what they are
    path = _local(tmp_path, "i j dist force p4", [[3, 4, 0.99, 2.0, 0.5], [4, 5, 0.98, 3.0, 0.25]])
    ds = gs.load(path, source="lammps", columns={"i": "patom1", "j": "patom2"})
    np.testing.assert_array_equal(ds.normal_force.values, [2.0, 3.0])
    np.testing.assert_array_equal(ds.tangential_force.values, [0.5, 0.25])
    np.testing.assert_array_equal(ds.particle_i.values, [3, 4])
    path = _local(tmp_path, "patom1 patom2 normal_force", [[1, 2, 5.0]], "b.local")
    assert gs.load(path, source="lammps").normal_force.values.tolist() == [5.0]
    # column numbers
    path = _local(tmp_path, "c_a[1] c_a[2] c_b", [[1, 2, 5.0]], "c.local")
    ds = gs.load(path, source="lammps", columns={1: "particle_i", "2": "particle_j", "c_b": "force"})
    assert ds.normal_force.values.tolist() == [5.0]


def test_pair_local_picks_the_compute_by_column_count(tmp_path):
    path = _local(tmp_path, "index c_pl[1] c_pl[2] c_pl[3] c_ids[1] c_ids[2]",
                  [[1, 0.9, 1.5, 0.1, 7, 8], [2, 0.9, -0.5, 0.0, 8, 9], [3, 1.2, 0.0, 0.0, 1, 2]])
    with pytest.warns(gs.errors.GranstatWarning, match="1 contact"):
        ds = gs.load(path, source="lammps", pair_local="dist force p4")
    # the tensile one is clipped to 0, the zero-force neighbour pair (cutoff type) dropped
    np.testing.assert_array_equal(ds.normal_force.values, [1.5, 0.0])
    assert ds.attrs["lammps_tensile_contacts"] == 1 and ds.attrs["lammps_zero_force_rows_dropped"] == 1
    with pytest.warns(gs.errors.GranstatWarning):
        assert gs.load(path, source="lammps", pair_local="dist force p4", tensile="drop").sizes["contact"] == 1
    with pytest.raises(gs.InputError, match="tensile") as info:
        gs.load(path, source="lammps", pair_local="dist force p4", tensile="raise")
    assert info.value.line == 11 and info.value.timestep == 0
    with pytest.raises(gs.InputError, match="both have 2 keywords"):
        gs.load(path, source="lammps", pair_local="dist force")
    with pytest.raises(gs.InputError, match="no compute in the header has the 4 columns"):
        gs.load(path, source="lammps", pair_local="dist force p4 p5")


def test_option_errors(tmp_path):
    path = CASES["lammps-granular"]["path"]
    for options, parameter in [
        (dict(pair_local="dist force bogus"), "pair_local"),
        (dict(pair_gran_local="pos idd"), "pair_gran_local"),
        (dict(preset="nope"), "preset"),
        (dict(pair_style="lj/cut"), "pair_style"),
        (dict(units="metal"), "units"),
        (dict(truncated="keep"), "truncated"),
        (dict(tensile="ignore"), "tensile"),
        (dict(walls="wb:bottom"), "walls"),
        (dict(walls={"wb": "floor"}), "walls"),
        (dict(columns=["a"]), "columns"),
        (dict(pair_local="force", pair_gran_local="pos"), "pair_gran_local"),
    ]:
        with pytest.raises(gs.InputError) as info:
            gs.open_source("lammps", path, **options)
        assert info.value.parameter == parameter, (options, str(info.value))
    with pytest.raises(gs.InputError, match="no such file"):
        gs.open_source("lammps", str(tmp_path / "none.dump"))
    with pytest.raises(gs.InputError, match="no such file"):
        gs.open_source("lammps", path, atoms=str(tmp_path / "none.dump"))
    # the wrong compute groups for the file
    with pytest.raises(gs.InputError, match="make 9 columns but the compute has 13"):
        gs.load(CASES["liggghts"]["path"], source="lammps", pair_gran_local="pos id")
    # an atom file without the timestep
    with pytest.raises(gs.InputError, match="has no frame of timestep") as info:
        gs.load(CASES["lammps-granular"]["path"], source="lammps", preset="lammps-granular",
                atoms=CASES["liggghts"]["atoms"])
    assert info.value.timestep is not None


def test_walls_option_and_lammps_contact_layout():
    spec = CASES["lammps-granular"]
    ds = gs.load(spec["path"], source="lammps", preset="lammps-granular", atoms=spec["atoms"],
                 walls="wb=bottom wt=piston wl=left wr=other")
    assert (ds.particle_j.values == -5).sum() > 0 and not (ds.particle_j.values == -4).any()
    # the wall normal force is the projection on (centre - contact point): the bottom wall pushes up
    bottom = ds.particle_j.values == -1
    np.testing.assert_allclose(ds.normal_force.values[bottom], ds.force_y.values[bottom], rtol=1e-9)
    np.testing.assert_allclose(ds.contact_y.values[bottom], 0.0, atol=1e-12)


def test_presets_are_consistent():
    for name, recipe in lcolumns.PRESETS.items():
        source = LammpsSource(CASES["lammps-granular"]["path"], preset=name)
        assert source.options["preset"] == name
        if "pair_local" in recipe:
            fields = lcolumns.pair_local_fields(recipe["pair_local"].split(), recipe["pair_style"])
            assert "normal_force" in fields


def test_units_item_and_option(tmp_path):
    text = ("ITEM: UNITS\ncgs\nITEM: TIME\n2.5\nITEM: TIMESTEP\n7\nITEM: NUMBER OF ENTRIES\n1\n"
            "ITEM: BOX BOUNDS ff ff ff\n0 1\n0 1\n0 1\nITEM: ENTRIES patom1 patom2 force p4\n1 2 300.0 10.0\n")
    path = tmp_path / "cgs.local"
    path.write_text(text)
    ds = gs.load(str(path), source="lammps")
    np.testing.assert_allclose(ds.normal_force.values, [3e-3])  # dyne -> N
    np.testing.assert_allclose(ds.tangential_force.values, [1e-4])
    assert ds.attrs["lammps_units"] == "cgs" and ds.time.values.tolist() == [2.5]
    with pytest.warns(gs.GranstatWarning, match=r"ITEM: UNITS cgs but units='si' was given: the option wins"):
        ds = gs.load(str(path), source="lammps", units="si")
    np.testing.assert_allclose(ds.normal_force.values, [300.0])
    path.write_text(text.replace("cgs", "lj"))
    with pytest.raises(gs.InputError, match="UNITS 'lj' is not supported") as info:
        gs.load(str(path), source="lammps")
    assert info.value.timestep == 7


def test_duplicate_pairs_are_dropped_and_counted(tmp_path):
    path = _local(tmp_path, "patom1 patom2 force", [[1, 2, 1.0], [2, 1, 1.0], [2, 3, 2.0], [1, 2, 1.0]])
    ds = gs.load(path, source="lammps")
    assert ds.normal_force.values.tolist() == [1.0, 2.0]
    assert ds.attrs["lammps_duplicate_pairs_dropped"] == 2
    path = _local(tmp_path, "patom1 patom2 force", [[1, 2.5, 1.0]], "b.local")
    with pytest.raises(gs.InputError, match="particle_j is not a positive whole number") as info:
        gs.load(path, source="lammps")
    assert info.value.line == 10 and info.value.column == "patom2"
