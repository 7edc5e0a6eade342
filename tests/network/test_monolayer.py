"""A monolayer whose z varies a little is 2D, and every result says which axes it used (issue 22)."""

import os

import numpy as np
import pytest

import granstat as gs
from granstat.cli import main
from helpers import TESTS

DATA = os.path.join(TESTS, "data", "lammps", "network")


def _monolayer(jitter):
    """The LAMMPS 2D pack (x-y, z = 0) with its centres moved out of the plane by up to ``jitter`` radii."""
    ds = gs.load(os.path.join(DATA, "contacts.2d.dump.gz"), source="lammps", preset="lammps-granular",
                 atoms=os.path.join(DATA, "atoms.2d.dump.gz"))
    flat = ds.copy(deep=True)
    rng = np.random.default_rng(2)
    r = float(ds.radius.mean())
    flat["z"] = flat["z"] + jitter * r * rng.uniform(-0.5, 0.5, flat["z"].shape)
    # the out-of-plane component of the branch vectors from the moved centres (the in-plane ones are the
    # dump's, with the periodic images)
    z = flat["z"].values.reshape(-1)
    row = {int(pid): n for n, pid in enumerate(flat["particle_id"].values)}
    i = np.array([row[int(p)] for p in flat["particle_i"].values])
    j = np.array([row[int(p)] for p in flat["particle_j"].values])
    flat["branch_z"] = ("contact", z[j] - z[i], dict(ds["branch_z"].attrs))
    flat = flat.drop_vars([f"contact_{a}" for a in "xyz" if f"contact_{a}" in flat])
    return ds, flat


def test_a_monolayer_with_a_little_z_is_two_dimensional():
    plane, wavy = _monolayer(0.3)
    assert gs.network.spatial_axes(wavy) == ("x", "y")  # was (x, y, z): a_c = 3.7
    axes, reason = gs.network.axes_and_reason(wavy)
    assert "z is flat" in reason and "one particle deep" in reason
    a_plane = gs.network.anisotropy(plane)
    a_wavy = gs.network.anisotropy(wavy)
    np.testing.assert_allclose(a_wavy.anisotropy_contact.values, a_plane.anisotropy_contact.values, rtol=0.02)
    assert float(a_wavy.anisotropy_contact.values[0]) < 0.5
    summary = gs.network.summary(wavy)
    assert summary.attrs["spatial_axes"] == "x y" and "z is flat" in summary.attrs["spatial_axes_reason"]


def test_the_user_states_the_axes_and_a_dimension_2_source_drops_the_flattest():
    _, wavy = _monolayer(0.3)
    stated = wavy.copy()
    stated.attrs["spatial_axes"] = "x y z"
    assert gs.network.spatial_axes(stated) == ("x", "y", "z")
    assert gs.network.axes_and_reason(stated)[1].startswith("given")
    _, thick = _monolayer(6.0)  # centres spread over 3 diameters: 3D by the spread
    assert gs.network.spatial_axes(thick) == ("x", "y", "z")
    thick.attrs["dimension"] = 2
    assert gs.network.spatial_axes(thick) == ("x", "y")
    for bad in ("x", "x q", "x x"):
        stated.attrs["spatial_axes"] = bad
        with pytest.raises(gs.InputError, match="spatial_axes"):
            gs.network.spatial_axes(stated)


def test_cli_says_the_axes_and_takes_them(tmp_path, capsys):
    _, wavy = _monolayer(0.3)
    path = tmp_path / "wavy.nc"
    gs.save(wavy, path)
    assert main(["network", str(path)]) == 0
    out = capsys.readouterr().out
    assert "2D (x y)" in out and "axes: z is flat" in out
    assert main(["network", str(path), "--axes", "x y z", "--format", "json"]) == 0
    assert '"spatial_axes": "x y z"' in capsys.readouterr().out
