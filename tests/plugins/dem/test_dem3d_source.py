"""The ``dem`` source in 3D: options, initial states, the dataset, determinism, the command line."""

import math

import numpy as np
import pytest

import granstat as gs
from granstat.errors import InputError
from granstat_dem.options import memory_estimate

from helpers import needs_jit

#: a soft steel (E = 1e8 Pa) column of 40 spheres, 3 x 3 diameters: a few thousand steps per load
SMALL3D = dict(dimension=3, particles=40, width_diameters=3, youngs_modulus=1e8, seed=4, loads=[5.0, 20.0])


@pytest.fixture(scope="module")
def small3d():
    return gs.open_source("dem", settled_snapshot=True, **SMALL3D).read()


@needs_jit
def test_a_3d_column_gives_one_static_snapshot_per_load_with_3d_vectors(small3d):
    ds = small3d
    assert ds.sizes["snapshot"] == 3
    assert list(ds["converged"].values) == [1, 1, 1]
    assert np.isnan(ds["piston_position"].values[0]) and np.isfinite(ds["piston_position"].values[1:]).all()
    np.testing.assert_allclose(ds["applied_load"].values, [0.0, 5.0, 20.0])
    assert ds.attrs["spatial_axes"] == "x y z" and ds.attrs["dimension"] == 3
    for name in ("x", "y", "z", "force_x", "force_y", "force_z", "branch_x", "branch_y", "branch_z"):
        assert name in ds.variables
    walls = set(np.unique(ds["particle_j"].values[ds["particle_j"].values < 0]))
    assert walls <= {-1, -2, -3, -4, -6, -7} and {-1, -2} <= walls and walls & {-6, -7}
    assert -2 not in set(ds["particle_j"].values[ds["snapshot_index"].values == 0])  # no piston when settled
    assert (ds["vertical_force_residual"].values < 1e-4).all()
    # the settle's outcome is in the attributes whether or not its snapshot is kept
    assert ds.attrs["settle_converged"] == 1 and ds.attrs["settle_steps"] > 0
    assert ds.attrs["settle_time"] == pytest.approx(ds.attrs["settle_steps"] * ds.attrs["base_dt"], rel=0.5)
    w = gs.network.walls(ds)
    assert list(w.wall.values) == ["bottom", "top", "left", "right", "front", "back", "other"]
    # the box: the column's sides, the bottom, the piston once it is placed; no periodic side
    box = gs.dataset.snapshot_box(ds, 1)
    np.testing.assert_allclose(box.lower, [0.0, 0.0, 0.0])
    np.testing.assert_allclose(box.upper, [ds.attrs["box_width"], ds.attrs["box_depth"],
                                           ds["piston_position"].values[1]])
    assert np.isnan(gs.dataset.snapshot_box(ds, 0).upper[2]) and not ds["box_periodic"].values.any()
    assert (ds["particle_role"].values == "grain").all()
    weight = float(ds["mass"].sum()) * 9.81
    piston_mass = ds.attrs["piston_mass"]
    for k, load in enumerate([0.0, 5.0, 20.0]):
        top = load + (piston_mass * 9.81 if k else 0.0)
        # the walls carry the pack's weight and the piston's push: bottom plus the side walls' friction
        assert float(w.force_z.sel(wall="bottom")[k] + w.force_z.sel(wall="left")[k] + w.force_z.sel(wall="right")[k]
                     + w.force_z.sel(wall="front")[k] + w.force_z.sel(wall="back")[k]) == pytest.approx(
            weight + top, rel=1e-3)
        if k:
            assert float(w.normal_load.sel(wall="top")[k]) >= top * 0.999


@needs_jit
def test_a_3d_run_is_deterministic_for_its_seed(small3d):
    again = gs.open_source("dem", settled_snapshot=True, **SMALL3D).read()
    for name in ("normal_force", "particle_i", "particle_j", "force_x", "force_y", "force_z", "z"):
        np.testing.assert_array_equal(again[name].values, small3d[name].values)


@needs_jit
def test_the_scene_resumes_a_3d_member_bit_for_bit(small3d):
    src = gs.open_source("dem", settled_snapshot=True, **SMALL3D)
    steps = src.iter_steps()
    first, state = next(steps)
    assert first.sizes["snapshot"] == 2 and np.isnan(first["piston_position"].values[0])
    second, state = next(gs.open_source("dem", settled_snapshot=True, **SMALL3D).iter_steps(state))
    sel = small3d["snapshot_index"].values == 2
    np.testing.assert_array_equal(second["normal_force"].values, small3d["normal_force"].values[sel])
    # the settle's outcome survives the stored state: the later load's dataset records it too
    for name in ("settle_converged", "settle_steps", "settle_time"):
        assert second.attrs[name] == first.attrs[name] == small3d.attrs[name]


@needs_jit
@pytest.mark.parametrize("initial", ["poured", "lattice"])
def test_periodic_sides_have_no_side_walls(initial):
    ds = gs.open_source("dem", dimension=3, particles=60, width_diameters=4, youngs_modulus=1e8, seed=2,
                        loads=[10.0], periodic="xy", initial=initial, piston="spheres").read()
    assert ds["converged"].values[0] == 1
    ids = set(np.unique(ds["particle_j"].values[ds["particle_j"].values < 0]))
    assert ids == {-1, -2}
    assert ds.attrs["periodic"] == "xy"
    np.testing.assert_array_equal(ds["box_periodic"].values[0], [1, 1, 0])
    top = ds["particle_j"].values == -2
    assert ds["normal_force"].values[top].sum() >= 10.0


def _write_data(path, spheres, box):
    with open(path, "w") as f:
        f.write(f"granstat test pack\n\n{len(spheres)} atoms\n1 atom types\n\n0 {box:g} xlo xhi\n0 {box:g} ylo yhi\n"
                f"0 0.5 zlo zhi\n\nAtoms # sphere\n\n")
        for n, (d, rho, x, y, z) in enumerate(spheres, start=1):
            f.write(f"{n} 1 {d:g} {rho:g} {x:g} {y:g} {z:g}\n")


@needs_jit
def test_a_lammps_data_file_starts_the_run_and_its_density_wins(tmp_path):
    path = tmp_path / "data.pack3d"
    _write_data(path, [(0.01, 2500, 0.01, 0.01, 0.006), (0.008, 1000, 0.01, 0.01, 0.02)], 0.02)
    src = gs.open_source("dem", dimension=3, initial=str(path), density=7000.0, youngs_modulus=1e9, loads=[1.0])
    pack = src.pack()
    np.testing.assert_allclose(pack.mass, [2500 * math.pi / 6 * 0.01**3, 1000 * math.pi / 6 * 0.008**3])
    assert pack.box == (0.02, 0.02)
    ds = src.read()
    assert ds["converged"].values[0] == 1
    pairs = (ds["particle_i"].values > 0) & (ds["particle_j"].values > 0)
    assert pairs.sum() == 1


def test_bad_3d_input_is_refused_with_the_option_named(tmp_path):
    with pytest.raises(InputError) as err:
        gs.open_source("dem", dimension=4)
    assert err.value.parameter == "dimension"
    with pytest.raises(InputError) as err:
        gs.open_source("dem", periodic="x")
    assert err.value.parameter == "periodic"
    with pytest.raises(InputError) as err:
        gs.open_source("dem", dimension=3, periodic="z")
    assert err.value.parameter == "periodic"
    with pytest.raises(InputError) as err:
        gs.open_source("dem", poisson_ratio=0.7)
    assert err.value.parameter == "poisson_ratio"
    with pytest.raises(InputError) as err:
        gs.open_source("dem", density=-1)
    assert err.value.parameter == "density"
    path = tmp_path / "data.bad"
    _write_data(path, [(0.01, 2500, 0.004, 0.01, 0.006)], 0.02)  # crosses the wall x = 0
    with pytest.raises(InputError) as err:
        gs.open_source("dem", dimension=3, initial=str(path)).pack()
    assert err.value.parameter == "initial" and err.value.line == 12


def test_memory_estimate_is_linear_in_particles():
    small, large = memory_estimate(1000, 3, 3), memory_estimate(100_000, 3, 3)
    assert large == 100 * small
    assert memory_estimate(1000, 3, 3) > memory_estimate(1000, 3, 2)
    assert memory_estimate(1000, 3) == memory_estimate(1000, 3, 2)


@needs_jit
def test_the_command_line_runs_3d(tmp_path):
    from granstat.cli.app import main

    out = tmp_path / "column.nc"
    code = main(["simulate", "--option", "dimension=3", "--option", "particles=20", "--option", "width_diameters=3",
                 "--option", "youngs_modulus=1e8", "--option", "loads=2", "--option", "settled_snapshot=true",
                 "-o", str(out)])
    assert code == 0
    ds = gs.load_dataset(str(out))
    assert ds.sizes["snapshot"] == 2 and ds.attrs["spatial_axes"] == "x y z"


@needs_jit
def test_a_scene_runs_a_3d_column(tmp_path):
    from granstat.scene import run_scene

    scene = tmp_path / "column.toml"
    scene.write_text('[scene]\nname = "column"\n\n[source]\nname = "dem"\ndimension = 3\nparticles = 20\n'
                     'width_diameters = 3\nyoungs_modulus = 1e8\nloads = [2, 8]\nsettled_snapshot = true\n'
                     'piston = "spheres"\nseed = [1, 2]\n\n[run]\nscheduler = "serial"\n\n'
                     '[output]\ndir = "out"\ndataset = true\n')
    summary = run_scene(scene, out=lambda text: None)
    assert not summary.up_to_date
    ds = gs.scene.open_results(scene).load()
    assert ds.sizes["snapshot"] == 6 and ds.attrs.get("spatial_axes", "x y z") == "x y z"
    assert run_scene(scene, out=lambda text: None).up_to_date


@needs_jit
def test_2d_takes_poisson_ratio_density_and_a_settled_snapshot():
    src = gs.open_source("dem", particles=30, width_diameters=8, youngs_modulus=1e8, poisson_ratio=0.25,
                         density=2000.0, loads=[10.0], settled_snapshot=True)
    pack = src.pack()
    assert pack.material.poisson_ratio == 0.25 and pack.material.density == 2000.0
    np.testing.assert_allclose(pack.mass, 2000.0 * 4.0 / 3.0 * np.pi * pack.radius**3)
    ds = src.read()
    assert ds.sizes["snapshot"] == 2 and list(ds["converged"].values) == [1, 1]
    assert np.isnan(ds["piston_position"].values[0])
    first = ds["particle_j"].values[ds["snapshot_index"].values == 0]
    assert -2 not in set(first) and -2 in set(ds["particle_j"].values[ds["snapshot_index"].values == 1])
    weight = float(ds["mass"].sum()) * 9.81
    bottom = ds["normal_force"].values[(ds["snapshot_index"].values == 0) & (ds["particle_j"].values == -1)]
    assert bottom.sum() <= weight * 1.0001  # the settled pack carries its weight only (side walls take a part)


@needs_jit
@pytest.mark.filterwarnings("ignore::RuntimeWarning")  # the Janssen fit of a 40-sphere pack overflows on its way
def test_janssen_counts_the_four_side_walls_of_a_3d_column(small3d):
    j = gs.network.janssen(small3d)
    np.testing.assert_allclose(j["balance_residual"].values, 0.0, atol=1e-3)
    w = gs.network.walls(small3d)
    four = sum(w.force_z.sel(wall=name) for name in ("left", "right", "front", "back")).values
    np.testing.assert_allclose(j["side_wall_load"].values, four, rtol=1e-12)


def test_a_poured_column_is_numbered_in_cell_order():
    """Spheres near one another get near indices (z cell, then y, then x), each keeping its own radius and mass."""
    pack = gs.open_source("dem", dimension=3, particles=300, width_diameters=5, size_spread=0.1, seed=2,
                          initial="poured").pack()
    cells = np.floor(pack.position / (2.0 * pack.radius.max())).astype(int)
    key = (cells[:, 2] * 1000 + cells[:, 1]) * 1000 + cells[:, 0]
    assert (np.diff(key) >= 0).all() and np.ptp(pack.radius) > 0
    np.testing.assert_allclose(pack.mass, pack.material.density * math.pi / 6.0 * (2.0 * pack.radius) ** 3)


#: 20 spheres on the floor of a 30-diameter box, under the piston: a monolayer, each sphere between two contacts
MONOLAYER3D = dict(dimension=3, particles=20, youngs_modulus=1e8, loads=[0.0, 5.0])


@needs_jit
def test_a_monolayer_under_the_piston_is_static_though_its_spheres_spin_about_the_vertical():
    """Between the floor and the piston a sphere's spin about z meets no contact force, so nothing damps it:
    the criterion's rest leaves it out (before, every load ran to max_time_per_load and was marked not static)."""
    ds = gs.open_source("dem", **MONOLAYER3D).read()
    assert list(ds["converged"].values) == [1, 1]


@needs_jit
def test_only_the_spin_about_the_one_axis_of_a_spheres_contacts_is_free():
    from granstat_dem import balance

    sim = gs.open_source("dem", **MONOLAYER3D).simulation()
    sim.run_protocol([0.0])
    axes = balance.free_spin_axes(sim)
    rattler = balance.rattlers(sim)
    assert not rattler.any()
    np.testing.assert_array_equal(np.abs(axes), np.tile([0.0, 0.0, 1.0], (20, 1)))  # floor and piston: z
    sim.vel[:] = 0.0
    piston = balance.load_bearing_kinetic_energy(sim, rattler)
    sim.omega[:] = [0.0, 0.0, 3.0]
    assert balance.load_bearing_kinetic_energy(sim, rattler) == pytest.approx(piston, abs=1e-30)
    sim.omega[:] = [3.0, 0.0, 0.0]  # rolling on the floor: counted, 0.5 I w^2 each
    spin = 0.5 * np.sum(9.0 / sim.inv_inertia)
    assert balance.load_bearing_kinetic_energy(sim, rattler) == pytest.approx(piston + spin, rel=1e-12)


@needs_jit
def test_a_sphere_with_contacts_on_two_axes_has_no_free_spin():
    from granstat_dem import balance

    sim = gs.open_source("dem", **SMALL3D).simulation()
    sim.run_protocol([5.0])
    axes = balance.free_spin_axes(sim)
    i, j = sim.contact_rows()
    counts = np.bincount(np.concatenate([i, j[j >= 0]]), minlength=sim.pack.n_particles)
    assert (counts >= 3).sum() >= 20
    free = np.any(axes != 0.0, axis=1)
    assert not free[counts >= 3].any()  # three contacts of a column's sphere never lie on one axis here
