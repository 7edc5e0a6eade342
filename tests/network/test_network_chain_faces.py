"""The faces of issue 12: summary entries, the CLI, scene [network] chains/fields, the figures."""

import json
import os
import textwrap

import numpy as np
import pytest
import xarray as xr

import granstat as gs
from granstat.cli import main
from granstat.scene import run_scene
from test_network import square_lattice
from helpers import TESTS

LIGGGHTS = os.path.join(TESTS, "data", "liggghts")
CONTACTS = os.path.join(LIGGGHTS, "contacts.dump.gz")
ATOMS = os.path.join(LIGGGHTS, "atoms.dump.gz")
OPTIONS = ["--source", "lammps", "--option", "pair_gran_local=pos id force delta", "--option", f"atoms={ATOMS}"]


@pytest.fixture(scope="module")
def pack():
    return gs.load(CONTACTS, source="lammps", pair_gran_local="pos id force delta", atoms=ATOMS)


def test_summary_gains_chains_janssen_and_correlation(pack):
    s = gs.network.summary(pack, chains=True)
    chains = gs.network.force_chains(pack)
    np.testing.assert_array_equal(s.n_chains.values, chains.n_chains.values)
    np.testing.assert_allclose(s.mean_chain_length.values, chains.mean_chain_length.values)
    j = gs.network.janssen(pack)
    np.testing.assert_allclose(s.janssen_K.values, j.janssen_K.values)
    np.testing.assert_allclose(s.side_wall_share.values, j.side_wall_share.values)
    np.testing.assert_allclose(s.correlation_length.values,
                               gs.network.force_correlation(pack).correlation_length.values)
    assert s.correlation_length.attrs["units"] == "m"
    assert "n_chains" not in gs.network.summary(pack)  # off by default (the scene's chains key too)
    # a lattice without masses: chains yes, Janssen skipped and said so
    s = gs.network.summary(square_lattice(fv=2.0, fh=1.0), chains=True)
    assert int(s.n_chains.values[0]) == 0 and "janssen_K" not in s


def test_cli_network_shows_the_chain_statistics(pack, capsys):
    assert main(["network", CONTACTS, *OPTIONS, "--format", "json"]) == 0
    assert "n_chains" not in json.loads(capsys.readouterr().out)["snapshots"][0]
    assert main(["network", CONTACTS, *OPTIONS, "--chains", "--format", "json"]) == 0
    data = json.loads(capsys.readouterr().out)
    assert data["snapshots"][0]["n_chains"] == int(gs.network.force_chains(pack).n_chains.values[0])
    assert "janssen_K" in data["snapshots"][0] and data["units"]["correlation_length"] == "m"
    assert main(["network", CONTACTS, *OPTIONS, "--chains"]) == 0
    out = capsys.readouterr().out
    assert "n_chains" in out and "janssen_K" in out and "correlation_length (m)" in out


def _write(path, text):
    path.write_text(textwrap.dedent(text))
    return path


def _scene(tmp_path, network):
    return _write(tmp_path / "scene.toml", f'''
        [source]
        name = "lammps"
        path = "{CONTACTS}"
        pair_gran_local = "pos id force delta"
        atoms = "{ATOMS}"

        [network]
        {network}

        [output]
        dpi = 60

        [run]
        scheduler = "serial"
        ''')


def test_scene_network_chains_and_fields(tmp_path):
    scene = _scene(tmp_path, 'roses = false\nchains = true\nfields = {kernel = "lucy", width = 2}')
    first = run_scene(scene, out=lambda text: None)
    label = [s for s in first.computed if s.startswith("network-stats/")][0].split("/", 1)[1]
    results = tmp_path / "results"
    with xr.open_dataset(results / "network" / f"{label}-chains.nc") as handle:
        assert handle.n_chains.values.tolist() == gs.network.force_chains(
            gs.load(CONTACTS, source="lammps", pair_gran_local="pos id force delta", atoms=ATOMS)).n_chains.values.tolist()
    with xr.open_dataset(results / "network" / f"{label}-fields.nc") as handle:
        assert handle.attrs["kernel"] == "lucy" and handle.stress.dims[:3] == ("snapshot", "x", "y")
    with xr.open_dataset(results / "network" / f"{label}-fields.nc", group="depth_profile") as handle:
        assert "vertical_stress" in handle
    assert (results / "figures" / "chains" / f"{label}.png").stat().st_size > 1000
    assert (results / "figures" / "fields" / f"{label}.png").stat().st_size > 1000
    assert run_scene(scene, out=lambda text: None).up_to_date


@pytest.mark.parametrize("network, match, line", [
    ("chains = 1", "network.chains: must be true or false", 9),
    ('fields = {kernel = "box", width = 2}', "network.fields.kernel: unknown kernel", 9),
    ('fields = {kernel = "gaussian", width = 0}', "network.fields.width: must be > 0", 9),
    ('fields = {width = 2, size = 3}', "network.fields.size: unknown key", 9),
])
def test_scene_chain_keys_are_validated_with_their_line(tmp_path, network, match, line):
    scene = _scene(tmp_path, network)
    with pytest.raises(gs.InputError, match=match) as info:
        run_scene(scene, out=lambda text: None)
    assert info.value.line == line


def test_figures_take_ax_and_return_the_figure(pack):
    from matplotlib.figure import Figure

    fig = gs.plot.plot_chains(pack, 2)
    assert isinstance(fig, Figure)
    ax = fig.axes[0]
    n_links = int((gs.network.force_chains(pack).contact_chain.values[pack.granstat.contact_slice(2)] >= 0).sum())
    assert len(ax.collections[-1].get_segments()) == n_links
    f = gs.network.fields(pack, width=2)
    parent = Figure()
    ax = parent.subplots()
    assert gs.plot.plot_stress_field(f, 1, ax=ax) is parent
    assert isinstance(gs.plot.plot_stress_field(f, 0, component=("y", "y")), Figure)
    profile = gs.network.depth_profile(pack)
    labels = [t.get_text() for t in gs.plot.plot_depth_profile(profile).axes[0].get_legend().get_texts()]
    assert labels[0] == "snapshot 0"
    loads = np.arange(1.0, profile.sizes["snapshot"] + 1.0) * 100.0
    profile["applied_load"] = ("snapshot", loads)  # a profile that knows its loads is labelled by them
    labels = [t.get_text() for t in gs.plot.plot_depth_profile(profile).axes[0].get_legend().get_texts()]
    assert labels == [f"applied load {load:.4g} N" for load in loads]
    fig = gs.plot.plot_janssen(pack, 2)
    assert fig.axes[0].get_lines()  # the fit is drawn
    load = float(pack.applied_load.values[2])
    assert fig.axes[0].get_title("left") == f"side walls, applied load {load:.4g} N"
    assert gs.plot.plot_chains(pack, 2).axes[0].get_title("left").endswith(f"applied load {load:.4g} N")
    with pytest.raises(gs.InputError, match="component"):
        gs.plot.plot_stress_field(f.drop_vars("density"), component="density")


def test_network_figures_take_a_style_and_a_path_like_every_figure(pack, tmp_path):
    chains = gs.network.force_chains(pack)
    fig = gs.plot.plot_chain_lengths(chains, 2, style="talk", path=tmp_path / "lengths.svg")
    assert fig._granstat_style == "talk" and (tmp_path / "lengths.svg").stat().st_size > 0
    heights = [p.get_height() for p in fig.axes[0].patches]
    assert heights == list(chains.chain_length_distribution.values[2])
    gs.plot.plot_janssen(pack, 2, path=tmp_path / "janssen.png", dpi=50)
    assert (tmp_path / "janssen.png").read_bytes()[:4] == b"\x89PNG"
    with pytest.raises(gs.InputError, match="figure format"):  # refused before any drawing
        gs.plot.plot_chains(pack, 2, chains=chains, path=tmp_path / "chains.txt")
    with pytest.raises(gs.InputError):
        gs.plot.plot_depth_profile(gs.network.depth_profile(pack), style="no-such-style")
    assert not (tmp_path / "chains.txt").exists()
    assert not hasattr(gs.network, "plot_chains")  # the figures live in gs.plot only
