"""granstat.dataset.grains_only: a body's contacts with grains become wall contacts with the grain's lever arm."""

from __future__ import annotations

import numpy as np
import pytest

import granstat as gs
from granstat.dataset import from_snapshots, grains_only
from granstat.fitting.api import fit_input
from granstat.network.contacts import snapshot_contacts

R = 0.5


def _pack(geometry):
    # grains 1, 2, 3 in a row (x); piston spheres 4, 5 above grains 3 and 2 (y), a bond 4-5 between them
    pos = np.array([[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [2.0, 0.0, 0.0], [2.0, 1.0, 0.0], [1.0, 1.0, 0.0]])
    pi, pj = np.array([1, 4, 2, 4]), np.array([2, 3, 5, 5])
    snap = {"normal_force": np.array([1.0, 2.0, 3.0, 4.0]), "particle_i": pi, "particle_j": pj,
            "overlap": np.full(4, 0.0)}
    branch = pos[pj - 1] - pos[pi - 1]
    force = -np.array([1.0, 2.0, 3.0, 4.0])[:, None] * branch  # repulsive, on particle_i
    for a, name in enumerate("xyz"):
        snap[f"force_{name}"] = force[:, a]
        if geometry == "points":
            snap[f"contact_{name}"] = (pos[pi - 1] + 0.5 * branch)[:, a]
        if geometry == "branch":
            snap[f"branch_{name}"] = branch[:, a]
    particles = {"particle_id": np.arange(1, 6), "radius": np.full(5, R),
                 "particle_role": ["grain", "grain", "grain", "piston", "piston"]}
    if geometry != "branch":
        particles.update(x=pos[:, 0], y=pos[:, 1], z=pos[:, 2])
    return from_snapshots([snap], particles=particles, source="test", attrs={"spatial_axes": "x y"})


@pytest.mark.parametrize("geometry", ["points", "branch", "positions"])
def test_the_piston_s_contacts_become_top_wall_contacts(geometry):
    ds = _pack(geometry)
    grains, record = grains_only(ds)
    assert record == {"left_out_particles": 2, "left_out_roles": {"piston": 2}, "body_contacts_as_walls": 2,
                      "body_contacts_dropped": 1}
    assert grains.particle_id.values.tolist() == [1, 2, 3] and grains.contact_count.values.tolist() == [3]
    assert grains.particle_i.values.tolist() == [1, -2, 2] and grains.particle_j.values.tolist() == [2, 3, -2]
    c = snapshot_contacts(grains, 0, vectors=True)
    # the grain's lever arm: from its centre up to the contact point, R along the line of centres
    np.testing.assert_allclose(c.branch, [[1.0, 0.0], [0.0, R], [0.0, R]])
    np.testing.assert_allclose(c.force[1:], [[0.0, -2.0], [0.0, -3.0]])  # the piston pushes the grains down
    walls = gs.network.walls(grains)
    assert walls.normal_load.sel(wall="top").item() == 5.0 and walls.force_y.sel(wall="top").item() == -5.0
    assert grains.attrs["left_out_particles"] == 2
    assert grains_only(grains)[0] is grains  # already grains only


def test_a_dataset_of_grains_is_returned_as_it_is():
    ds = _pack("points")
    ds["particle_role"] = ds["particle_role"].copy(data=np.full(5, "grain"))
    assert grains_only(ds) == (ds, None)
    with pytest.warns(gs.errors.GranstatWarning, match="left out 2"):
        co = gs.network.coordination(_pack("points"))
    assert co.contacts.values[0].tolist() == [1, 2, 1]
    co = gs.network.coordination(_pack("points"), grains_only=False)
    assert co.contacts.values[0].tolist() == [1, 2, 1, 2, 2] and "left_out_particles" not in co.attrs


def test_fit_takes_the_grains_and_refuses_a_mask_that_grains_only_would_shift():
    ds = _pack("points")
    with pytest.warns(gs.errors.GranstatWarning, match="left out 2"):
        given = fit_input(ds, "mle")
    assert given.attrs["left_out_particles"] == 2 and given.contacts == {0: 3} and given.left_out == {}
    np.testing.assert_allclose(given.samples[0], np.array([1.0, 2.0, 3.0]) / 2.0)  # the bond 4-5 dropped
    # one boolean per contact of the dataset as given: grains_only drops the bond, so the mask would shift
    with pytest.raises(gs.InputError, match="mask"):
        fit_input(ds, "mle", mask=np.array([True, True, False, True]))
    given = fit_input(ds, "mle", mask=np.array([True, True, False, True]), grains_only=False)
    assert given.left_out == {0: "the contacts outside mask"} and given.contacts == {0: 4}
    np.testing.assert_allclose(given.samples[0], np.array([1.0, 2.0, 4.0]) / (7.0 / 3.0))


def test_grains_only_is_listed_among_the_parameters():
    """The wrapper's keyword joins the numpydoc Parameters section (before Returns), so Sphinx lists it there."""
    import granstat as gs

    for func in (gs.network.walls, gs.network.mobilization, gs.plot.plot_chains):
        doc = func.__doc__
        assert doc.count("grains_only : bool") == 1
        assert doc.index("Parameters\n") < doc.index("grains_only : bool") < doc.index("Returns\n")
