"""The faces of granstat.network: gs.fit of the backbone, the CLI and scene [network] (issue 11)."""

import json
import os
import textwrap

import numpy as np
import pytest

import granstat as gs
from granstat.cli import main
from granstat.scene import run_scene
from helpers import TESTS

LAMMPS = os.path.join(TESTS, "data", "lammps")
CONTACTS = os.path.join(LAMMPS, "contacts.granular.dump.gz")
ATOMS = os.path.join(LAMMPS, "atoms.granular.dump.gz")
OPTIONS = ["--option", "preset=lammps-granular", "--option", f"atoms={ATOMS}"]


@pytest.fixture(scope="module")
def pack():
    return gs.load(CONTACTS, source="lammps", preset="lammps-granular", atoms=ATOMS)


def test_fit_exclude_rattlers_fits_the_backbone_and_names_the_criterion(pack):
    co = gs.network.coordination(pack, zmin=2)
    assert co.rattler.values[0].sum() >= 3  # the frictional criterion finds a few rattlers in this 2D pack
    everything = gs.fit(pack, models="gaussian", snapshot=0)
    backbone = gs.fit(gs.network.backbone(pack, zmin=2), models="gaussian", snapshot=0)
    _, keep, _, _ = gs.network.rattler_mask(pack, 0, zmin=2)
    assert backbone.table["nobs"].iloc[0] == np.count_nonzero(keep & (pack.granstat.normal_forces(0) > 0))
    assert backbone.table["nobs"].iloc[0] < everything.table["nobs"].iloc[0]
    assert backbone.attrs["exclude_rattlers"] is True
    assert "zmin = 2" in backbone.attrs["rattler_criterion"]
    assert "zmin = 2" in backbone.table.attrs["rattler_criterion"]
    assert "rattler_criterion" not in everything.attrs
    # the same contacts through a mask along `contact`: the same forces, so the same fit
    full = np.zeros(pack.sizes["contact"], dtype=bool)
    full[pack.granstat.contact_slice(0)] = keep
    masked = gs.fit(pack, models="gaussian", snapshot=0, mask=full)
    assert masked.attrs["mask"] is True
    np.testing.assert_array_equal(masked.data[0]["forces"], backbone.data[0]["forces"])
    assert masked.table["loglik"].iloc[0] == backbone.table["loglik"].iloc[0]
    with pytest.raises(gs.InputError, match="mask"):
        gs.fit(np.array([0.5, 1.0, 1.5]), models="gaussian", mask=np.ones(3, dtype=bool))
    with pytest.raises(gs.InputError, match="one boolean per contact"):
        gs.fit(pack, models="gaussian", mask=keep)


def test_cli_fit_exclude_rattlers(capsys):
    assert main(["fit", CONTACTS, *OPTIONS, "--models", "gaussian", "--snapshot", "1", "--format", "json",
                 "--exclude-rattlers", "--zmin", "2"]) == 0
    rows = json.loads(capsys.readouterr().out)
    assert main(["fit", CONTACTS, *OPTIONS, "--models", "gaussian", "--snapshot", "1", "--format", "json"]) == 0
    all_rows = json.loads(capsys.readouterr().out)
    assert rows[0]["nobs"] < all_rows[0]["nobs"]


@pytest.mark.parametrize("fmt", ["table", "csv", "json"])
def test_cli_network_prints_the_summary(fmt, pack, capsys):
    assert main(["network", CONTACTS, *OPTIONS, "--zmin", "2", "--format", fmt]) == 0
    out = capsys.readouterr().out
    summary = gs.network.summary(pack, zmin=2)
    if fmt == "json":
        data = json.loads(out)
        assert "zmin = 2" in data["rattler_criterion"]
        assert data["units"]["pressure"] == "N/m"
        assert len(data["snapshots"]) == 3
        assert data["snapshots"][2]["z_mean"] == pytest.approx(float(summary.z_mean.values[2]))
    elif fmt == "csv":
        lines = out.strip().splitlines()
        assert lines[0].startswith("snapshot,") and "rattler_fraction" in lines[0] and len(lines) == 4
    else:
        assert "zmin = 2" in out and "pressure (N/m)" in out and "rattler_fraction" in out


def test_cli_network_bad_input_exits_2(tmp_path, capsys):
    bad = tmp_path / "forces.csv"
    bad.write_text("F\n1.0\n2.0\n")
    assert main(["network", str(bad)]) == 2  # no particle ids: the network is unknown
    assert "particle" in capsys.readouterr().err


def _write(path, text):
    path.write_text(textwrap.dedent(text))
    return path


def test_scene_network_table_and_fit_exclude_rattlers(tmp_path):
    scene = _write(tmp_path / "scene.toml", f'''
        [source]
        name = "lammps"
        path = "{CONTACTS}"
        preset = "lammps-granular"
        atoms = "{ATOMS}"

        [fit]
        models = "gaussian"
        exclude_rattlers = true
        zmin = 2

        [network]
        zmin = 2
        bins = 12

        [output]
        figures = false
        table = ["csv"]

        [run]
        scheduler = "serial"
        ''')
    first = run_scene(scene, out=lambda text: None)
    label = [s for s in first.computed if s.startswith("network-stats/")][0].split("/", 1)[1]
    results = tmp_path / "results"
    import xarray as xr

    with xr.open_dataset(results / "network" / f"{label}.nc") as handle:
        saved = handle.load()
    assert "zmin = 2" in saved.attrs["rattler_criterion"]
    assert saved.sizes["snapshot"] == 3 and "z_backbone" in saved
    assert (results / "network" / f"{label}.csv").read_text().startswith("snapshot,")
    assert (results / "figures" / "roses" / f"{label}.png").stat().st_size > 1000
    import pandas as pd

    fits = pd.read_csv(results / "fits" / f"{label}.csv")
    everything = gs.fit(gs.load(CONTACTS, source="lammps", preset="lammps-granular", atoms=ATOMS),
                        models="gaussian")
    assert np.all(fits["nobs"].to_numpy() < everything.table["nobs"].to_numpy())  # the backbone only
    second = run_scene(scene, out=lambda text: None)
    assert second.up_to_date
    # a changed criterion reruns the network step (and nothing else)
    scene.write_text(scene.read_text().replace("zmin = 2\nbins", "zmin = 3\nbins"))
    third = run_scene(scene, out=lambda text: None)
    assert third.computed == [f"network-stats/{label}"]


def test_scene_network_bad_key_names_its_line(tmp_path):
    scene = _write(tmp_path / "scene.toml", f'''
        [source]
        name = "lammps"
        path = "{CONTACTS}"
        preset = "lammps-granular"

        [network]
        zmin = -1
        ''')
    with pytest.raises(gs.InputError, match="network.zmin"):
        run_scene(scene, out=lambda text: None)


def test_rose_and_force_network_with_rattlers(pack):
    from granstat.plot import force_network, rose

    ax = rose(gs.network.orientation(pack), 1).axes[0]  # the plots return the Figure (issue 17)
    assert ax.name == "polar" and len(ax.patches) == 2 * 18
    ax = force_network(pack, 1, rattlers=2).axes[0]
    red = [c for c in ax.collections if len(c.get_facecolor()) and c.get_facecolor()[0][0] > 0.7
           and c.get_facecolor()[0][2] < 0.3]
    n_rattlers = int(gs.network.coordination(pack.granstat.snapshot(1), zmin=2).rattler.values.sum())
    assert red and len(red[0].get_paths()) == n_rattlers
    with pytest.raises(gs.InputError, match="variable"):
        rose(gs.network.orientation(pack), 0, variable="force_density")


def test_pooled_members_keep_their_own_particles(tmp_path):
    # two packs with the same ids: a triangle 1-2-3 (each z = 2) and, in the second, a dangling 4
    (tmp_path / "a.csv").write_text("F,particle_i,particle_j\n1.0,1,2\n2.0,2,3\n1.5,3,1\n")
    (tmp_path / "b.csv").write_text("F,particle_i,particle_j\n1.0,1,2\n2.0,2,3\n1.5,3,1\n0.5,3,4\n")
    scene = _write(tmp_path / "scene.toml", '''
        [source]
        name = "csv"
        path = ["a.csv", "b.csv"]

        [fit]
        models = "gaussian"
        pool = ["path"]
        exclude_rattlers = true
        zmin = 2

        [fit.options]
        min_forces = 2

        [output]
        figures = false

        [run]
        scheduler = "serial"
        ''')
    summary = run_scene(scene, out=lambda text: None)
    pooled_id = [s for s in summary.computed if s.startswith("pool/")][0].split("/", 1)[1]
    pooled = gs.load_dataset(tmp_path / "results" / "pooled" / f"{pooled_id}.nc")
    # the second pack's ids are offset by 1 + the largest id (4)
    assert sorted(set(pooled.particle_i.values) | set(pooled.particle_j.values)) == [1, 2, 3, 6, 7, 8, 9]
    co = gs.network.coordination(pooled, zmin=2)
    ids = co.particle_id.values
    assert set(ids[co.rattler.values[0]]) == {9}  # only the dangling sphere of the second pack
    import pandas as pd

    table = pd.read_csv(tmp_path / "results" / "gof_pooled.csv")
    assert list(table["nobs"]) == [6]  # 3 + 3 backbone contacts: the dangling one is left out


def test_paper_network_scene_validates():
    from granstat.scene import read_scene

    if "dem" not in gs.sources.available():
        pytest.skip("the dem source is not installed")
    path = os.path.join(TESTS, os.pardir, "docs", "examples", "scenes",
                        "paper_steel_network.toml")
    scene = read_scene(path)
    assert len(scene.members) == 8 and scene.network.zmin == 3 and scene.fit is None
