"""granstat.network on settled DEM packs: the sign conventions and the boundary check (issue 11).

A small steel pack (45 spheres, 9 diameters wide; frictionless and frictional)
settled under gravity and loaded by the piston.  The contact force vectors
the DEM writes must balance gravity particle by particle, and the Love-Weber
stress with the walls counted must equal the moment of the external forces:

    sigma V = -sum_walls x_c (x) f_c - sum_p x_p (x) m_p g_vec       (static pack)

(f_c the force of the wall on the particle at contact point x_c).  Its xx
component is, without friction, the simple form "horizontal stress times height
= what the right wall carries", sigma_xx H = F_right (the left wall is at x = 0).
"""


import numpy as np
import pytest

import granstat as gs
from granstat_dem import materials
from granstat_dem.pack import Pack
from granstat_dem.simulation import Simulation

from helpers import needs_jit
G = 9.81


def _pack(friction, load=20.0):
    scene = Pack.hexagonal(materials.STEEL.with_options(friction=friction), 45, seed=2, width_diameters=9)
    sim = Simulation(scene, friction=friction, ke_threshold=1e-9, check_interval=2000)
    sim.settle()
    snap = sim.load_step(load)
    pos = sim.positions[-1]
    particles = {"particle_id": np.arange(1, 46), "radius": scene.radius, "mass": scene.mass,
                 "x": pos[:, 0][None, :], "y": np.zeros(45), "z": pos[:, 1][None, :]}
    ds = gs.from_snapshots([snap], particles=particles, source="dem",
                           attrs={"spatial_axes": "x z", "friction": sim.friction, "box_width": scene.width})
    return ds, sim


@pytest.fixture(scope="module", params=[0.0, 0.29], ids=["frictionless", "frictional"])
def pack(request):
    return _pack(request.param)


@needs_jit
def test_force_vectors_balance_gravity_per_particle(pack):
    ds, sim = pack
    n = 45
    net = np.zeros((n, 2))
    i = ds.particle_i.values - 1
    j = ds.particle_j.values
    f = np.stack([ds.force_x.values, ds.force_z.values], axis=1)
    np.add.at(net, i, f)
    pair = j > 0
    np.add.at(net, j[pair] - 1, -f[pair])
    net[:, 1] -= sim.mass * G
    weight = float(sim.mass[0] * G)
    # the vectors are the DEM's own forces (the tangential damping, ~1e-8 N at rest, aside) ...
    np.testing.assert_allclose(net, sim.net_forces(), atol=1e-6 * weight)
    # ... and the settled pack is in equilibrium: contact forces + gravity = 0 within its stop criterion
    assert np.all(np.hypot(*net.T) < 1e-2 * weight)
    assert np.abs(f).max() > 100 * np.hypot(*net.T).max()  # the test is not vacuous
    assert np.all(ds.force_y.values == 0) and np.all(ds.branch_y.values == 0)
    # the magnitudes agree with the vectors: F . n = -F_n with n along the branch
    b = np.stack([ds.branch_x.values, ds.branch_z.values], axis=1)
    unit = b / np.linalg.norm(b, axis=1)[:, None]
    np.testing.assert_allclose(-np.einsum("ij,ij->i", f, unit), ds.normal_force.values, rtol=1e-9, atol=1e-12)
    tangential = np.linalg.norm(f + ds.normal_force.values[:, None] * unit, axis=1)
    np.testing.assert_allclose(tangential, ds.tangential_force.values, rtol=1e-9, atol=1e-12)


@needs_jit
def test_stress_with_walls_is_the_moment_of_the_external_forces(pack):
    ds, sim = pack
    assert gs.network.spatial_axes(ds) == ("x", "z")
    area = float(ds.box_volume.values[0])
    width = float(ds.attrs["box_width"])
    height = float(ds.piston_position.values[0])
    assert area == pytest.approx(width * height)
    sigma = gs.network.stress(ds, volume="box").values[0]  # N/m, walls counted, V = the box area
    wall = ds.particle_j.values < 0
    point = np.stack([ds.contact_x.values[wall], ds.contact_z.values[wall]], axis=1)
    force = np.stack([ds.force_x.values[wall], ds.force_z.values[wall]], axis=1)
    pos = np.stack([ds.x.values[0], ds.z.values[0]], axis=1)
    gravity = np.zeros((45, 2))  # m g_vec, along -z
    gravity[:, 1] = -sim.mass * G
    moment = -np.einsum("ca,cb->ab", point, force) - np.einsum("pa,pb->ab", pos, gravity)
    np.testing.assert_allclose(sigma * area, moment, atol=2e-3 * np.abs(moment).max())
    # horizontal stress x height = the load on the right wall (frictionless: with friction the
    # tangential forces of the bottom and the piston add their x moments)
    walls = gs.network.walls(ds)
    right = float(walls.normal_load.sel(wall="right").values[0])
    assert right > 0
    if sim.friction == 0:
        assert sigma[0, 0] * height == pytest.approx(right, rel=2e-3)
    # the piston carries the load plus its weight; the walls balance all the weight
    top = float(walls.force_z.sel(wall="top").values[0])
    assert -top == pytest.approx(20.0 + sim.pack.piston_mass * G, rel=1e-3)
    assert float(walls.force_z.sum("wall").values[0]) == pytest.approx(sim.mass.sum() * G, rel=2e-3)


@needs_jit
def test_summary_and_rattlers_of_a_dem_pack(pack):
    ds, sim = pack
    s = gs.network.summary(ds)
    assert s.attrs["spatial_axes"] == "x z" and s.pressure.attrs["units"] == "N/m"
    frictional = sim.friction > 0
    assert int(s.zmin.values[0]) == (2 if frictional else 3)
    co = gs.network.coordination(ds)
    z = co["contacts"].values[0]
    rattler = co.rattler.values[0]
    # the criterion holds on the backbone, and a frictionless sphere with < 3 contacts is a rattler
    assert np.all(co.backbone_contacts.values[0][~rattler] >= int(s.zmin.values[0]))
    assert np.all(rattler[z < int(s.zmin.values[0])])
    assert float(s.q_over_p.values[0]) > 0
    if frictional:
        assert 0 <= float(s.sliding_fraction.values[0]) <= 1
        assert float(s.mean_mobilization.values[0]) <= 1 + 1e-9


@needs_jit
def test_the_dem_source_writes_vectors_axes_and_box():
    ds = gs.open_source("dem", material="steel", loads=[20.0], particles=45, width_diameters=9, seed=2).read()
    assert ds.attrs["spatial_axes"] == "x z" and gs.network.spatial_axes(ds) == ("x", "z")
    assert ds.box_volume.attrs["units"] == "m^2"
    assert float(ds.box_volume.values[0]) == pytest.approx(ds.attrs["box_width"] * float(ds.piston_position[0]))
    assert np.all(ds.force_y.values == 0) and np.abs(ds.force_z.values).max() > 0
    s = gs.network.summary(ds)
    assert s.pressure.attrs["units"] == "N/m" and float(s.pressure.values[0]) > 0
    assert float(s.load_top.values[0]) == pytest.approx(20.0 + ds.attrs["piston_mass"] * G, rel=1e-3)


@needs_jit
def test_force_vectors_of_a_sphere_piston_are_the_kernels_forces():
    """With piston="spheres" the piston's contacts (id -2) carry vectors too: they sum to the DEM's forces."""
    import warnings

    source = gs.open_source("dem", particles=40, width_diameters=8, loads=[20.0], piston="spheres",
                            load_ramp=0.01)
    sim = source.simulation()
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        sim.settle()
        snap = sim.load_step(20.0)
    n = sim.pack.n_particles
    i = snap["particle_i"] - 1
    j = snap["particle_j"]
    total = np.zeros((n, 2))
    np.add.at(total[:, 0], i, snap["force_x"])
    np.add.at(total[:, 1], i, snap["force_z"])
    pair = j > 0
    np.add.at(total[:, 0], j[pair] - 1, -snap["force_x"][pair])
    np.add.at(total[:, 1], j[pair] - 1, -snap["force_z"][pair])
    assert np.count_nonzero(j == -2) >= 4  # several particles touch the piston's spheres
    weight = float(sim.mass[0] * G)
    # the vectors carry the tangential springs, the kernels' forces also their viscous part (up to ~1e-6 N
    # here, 3e-5 of a weight, at the stop criterion's residual velocities)
    np.testing.assert_allclose(total, sim.force, atol=1e-4 * weight)
    # a wrong sign of the piston spheres' tangential vectors would be off by twice their ~0.5 N
    under_piston = np.unique(i[j == -2])
    np.testing.assert_allclose(total[under_piston], sim.force[under_piston], atol=1e-5 * weight)
    assert np.abs(snap["force_z"]).max() > 10 * weight  # the test is not vacuous
    top = j == -2
    # the piston's spheres push down: their vertical force on the pack is the load plus the piston's weight
    assert -snap["force_z"][top].sum() == pytest.approx(20.0 + sim.pack.piston_mass * G, rel=1e-3)
