"""The DEM on a given scene: initial states from files, walls, sphere piston, load ramp, lattice, pouring."""

import json
import os
import subprocess
import sys

import numpy as np
import pytest

import granstat as gs
from granstat.errors import InputError
from granstat_dem import _kernels as K
from granstat_dem import materials
from granstat_dem.initial import read_initial, read_lammps_data
from granstat_dem.placement import hexagonal_sites, poured_positions, write_lammps_data
from granstat_dem.protocol import ramp_load
from granstat_dem.pack import Pack, piston_sphere_positions
from granstat_dem.simulation import Simulation

from helpers import needs_jit

D = 0.01  # m
#: the LAMMPS user's scene (issue 13) at tiny size
USER = dict(youngs_modulus=1e9, wall_youngs_modulus=1e9, wall_poisson_ratio=0.29, friction=0.29, restitution=0.5,
            relaxation="dynamics", piston="spheres", load_ramp=0.05)


def _lattice_file(path, width_d=6.5, spacing=1.01, rows=8, keep=40, seed=1, velocities=False):
    width = width_d * D
    sites = hexagonal_sites(width, D, spacing * D, 1)
    n_long = sites.shape[0]
    sites = hexagonal_sites(width, D, spacing * D, (rows // 2) * (2 * n_long - 1))
    rng = np.random.default_rng(seed)
    pos = sites[np.sort(rng.choice(sites.shape[0], keep, replace=False))]
    r = np.full(keep, D / 2)
    m = 7900 * 4 / 3 * np.pi * r**3
    vel = rng.normal(0, 0.01, (keep, 2)) if velocities else None
    write_lammps_data(path, pos, r, m, width, velocity=vel)
    return pos, r, m, width, vel


def _data_file(path, atoms, box="0 0.05 xlo xhi\n0 0.1 ylo yhi\n-0.5 0.5 zlo zhi\n", style=" # sphere",
               extra=""):
    lines = [f"test\n\n{len(atoms)} atoms\n1 atom types\n\n", box, f"\nAtoms{style}\n\n"]
    lines += [" ".join(str(v) for v in a) + "\n" for a in atoms]
    path.write_text("".join(lines) + extra)
    return str(path)


def test_lattice_rows_for_any_box_width():
    # the LAMMPS user's lattice: spacing 1.01 d in a box 30.5 d wide: rows of 30 and 29 sites, 1062 in 36 rows
    sites = hexagonal_sites(30.5 * D, D, 1.01 * D, 1062)
    assert sites.shape[0] == 1062
    rows = np.unique(np.round(sites[:, 1], 9))
    assert rows.size == 36
    first = sites[np.isclose(sites[:, 1], rows[0])]
    second = sites[np.isclose(sites[:, 1], rows[1])]
    assert first.shape[0] == 30 and second.shape[0] == 29
    np.testing.assert_allclose(np.diff(first[:, 0]), 1.01 * D)
    assert first[0, 0] - D / 2 == pytest.approx(30.5 * D - D / 2 - first[-1, 0])  # centred
    assert first[0, 0] >= D / 2 and first[-1, 0] <= 30.5 * D - D / 2
    assert rows[1] - rows[0] == pytest.approx(1.01 * D * np.sqrt(3) / 2)
    # the default lattice is unchanged: spacing d, 30 sites from wall to wall
    scene = Pack.hexagonal(materials.STEEL, 100, seed=1, initial_speed=0.0)
    assert scene.width == pytest.approx(0.30)
    assert scene.position[:, 0].min() >= D / 2 - 1e-12 and scene.position[:, 0].max() <= 0.30 - D / 2 + 1e-12
    wide = Pack.hexagonal(materials.STEEL, 100, seed=1, width_diameters=15.5, lattice_spacing=1.01)
    assert wide.width == pytest.approx(0.155)
    assert np.all(wide.position[:, 0] - D / 2 >= 0) and np.all(wide.position[:, 0] + D / 2 <= 0.155)
    with pytest.raises(InputError) as err:
        Pack.hexagonal(materials.STEEL, 10, lattice_spacing=0.9)
    assert err.value.parameter == "lattice_spacing"


def test_lammps_data_file_round_trip(tmp_path):
    path = tmp_path / "data.lattice"
    pos, r, m, width, vel = _lattice_file(path, velocities=True)
    state = read_lammps_data(path)
    np.testing.assert_allclose(state.position, pos, rtol=1e-15)
    np.testing.assert_allclose(state.radius, r)
    np.testing.assert_allclose(state.mass, m, rtol=1e-12)
    np.testing.assert_allclose(state.velocity, vel)
    assert state.width == pytest.approx(width)
    np.testing.assert_array_equal(state.ids, np.arange(1, 41))


def test_lammps_box_offsets_become_walls(tmp_path):
    # a box from xlo = -0.02 to xhi = 0.0305 (not a whole number of diameters), ylo = -0.01
    atoms = [(2, 1, 0.01, 7900, 0.0, 0.0, 0.0), (1, 1, 0.01, 7900, -0.015, -0.005, 0.0)]
    path = _data_file(tmp_path / "d", atoms, box="-0.02 0.0305 xlo xhi\n-0.01 0.1 ylo yhi\n-0.5 0.5 zlo zhi\n",
                      extra="\nVelocities\n\n2 0.1 0.2 0 0 0 3.0\n1 0 0 0 0 0 0\n")
    state = read_initial(path)
    assert state.width == pytest.approx(0.0505)
    np.testing.assert_allclose(state.position, [[0.005, 0.005], [0.02, 0.01]])  # sorted by id, shifted
    np.testing.assert_allclose(state.velocity, [[0, 0], [0.1, 0.2]])
    np.testing.assert_allclose(state.omega, [0, 3.0])
    np.testing.assert_allclose(state.mass, 7900 * np.pi / 6 * 0.01**3)


@pytest.mark.parametrize("atoms, style, box, line, words", [
    ([(1, 1, 0.01, 7900, 0.02, 0.02, 0.0), (2, 1, 0.01, 7900, 0.027, 0.02, 0.0)], " # sphere", None, 13, "overlap"),
    ([(1, 1, 0.01, 7900, 0.02, 0.02, 0.0), (2, 1, 0.01, 7900, 0.048, 0.02, 0.0)], " # sphere", None, 13, "outside"),
    ([(1, 1, 0.01, 7900, 0.02, 0.003, 0.0)], "", None, 12, "outside"),
    ([(1, 1, 0.02, 0.02, 0.0)], " # atomic", None, 10, "atom style 'atomic'"),
    ([(1, 1, 0.02, 0.02, 0.0)], "", None, 12, "unknown atom style"),
    ([(1, 1, 0.01, 7900, 0.02, 0.02, 0.01)], "", None, 12, "2D"),
    ([(1, 1, 0.01, 7900, 0.02, 0.02, 0.0)], "", "0 0.05 xlo xhi\n", None, "ylo yhi"),
    ([(1.5, 1, 0.01, 7900, 0.02, 0.02, 0.0)], "", None, 12, "1.5 is not an atom id"),  # had been read as atom 1
    # found by mutating files: y = 1e300 (above the open top) overflowed the neighbour search, a ValueError
    ([(1, 1, 0.01, 7900, 0.02, 1e300, 0.0)], "", None, 12, "atom 1: a length of 1e+300 m"),
    ([(1, 1, 0.01, 7900, 0.02, 0.2, 0.0)], "", None, 12, "outside the box: y = 0.2 m, the box 0 to 0.1 m"),
    ([(1, 1, 0.01, 7900, 0.02, 0.02, 0.0)], "", "0 1e999 xlo xhi\n0 0.1 ylo yhi\n", None, "must be finite bounds"),
    ([(1, 1, 1e300, 7900, 0.02, 0.02, 0.0)], "", None, 12, "atom 1: a length of 1e+300 m (lengths from 1e+100 m"),
])
def test_bad_data_files_name_file_and_line(tmp_path, atoms, style, box, line, words):
    kwargs = {"style": style}
    if box is not None:
        kwargs["box"] = box
    path = _data_file(tmp_path / "data.bad", atoms, **kwargs)
    with pytest.raises(InputError) as err:
        read_initial(path)
    assert err.value.file == path and err.value.line == line
    assert words in str(err.value)
    assert err.value.parameter == "initial"


def test_overlap_within_tolerance_is_accepted(tmp_path):
    atoms = [(1, 1, 0.01, 7900, 0.02, 0.005, 0.0), (2, 1, 0.01, 7900, 0.029999, 0.005, 0.0)]  # 1e-4 overlap
    assert read_initial(_data_file(tmp_path / "d", atoms)).position.shape == (2, 2)
    with pytest.raises(InputError):
        read_initial(_data_file(tmp_path / "d", atoms), tolerance=1e-5)


def test_unknown_initial_is_refused():
    with pytest.raises(InputError) as err:
        gs.open_source("dem", initial="no/such/data.file")
    assert err.value.parameter == "initial"
    for key, value in (("piston", "cylinder"), ("load_ramp", -1), ("wall_youngs_modulus", 0),
                       ("wall_poisson_ratio", 0.7), ("wall_friction", -0.1), ("lattice_spacing", 0.5),
                       ("width_diameters", 1.5)):
        with pytest.raises(InputError) as err:
            gs.open_source("dem", **{key: value})
        assert err.value.parameter == key


def test_wall_material_and_friction_reach_the_kernels(tmp_path):
    path = tmp_path / "data.lattice"
    _lattice_file(path)
    src = gs.open_source("dem", initial=str(path), **USER, wall_friction=0.1)
    sim = src.simulation()
    assert sim.params[K.P_MUPW] == 0.1 and sim.params[K.P_MUPP] == 0.29
    assert sim.params[K.P_EPW] == pytest.approx(sim.params[K.P_EPP])  # walls of the grains' material
    assert sim.params[K.P_GPW] == pytest.approx(sim.params[K.P_GPP])
    steel = gs.open_source("dem", initial=str(path), youngs_modulus=1e9).simulation()
    assert steel.params[K.P_EPW] == pytest.approx(materials.effective_youngs_modulus(1e9, 0.29, 2e11, 0.29))
    assert steel.params[K.P_MUPW] == steel.params[K.P_MUPP]  # default: the grains' friction
    assert sim.pack.piston == "spheres" and sim.load_ramp == 0.05
    np.testing.assert_allclose(sim.piston_x, piston_sphere_positions(0.065, D))
    assert sim.piston_x.size == 6
    assert sim.pack.piston_mass == pytest.approx(6 * 7900 * np.pi / 6 * D**3)  # one layer of spheres
    with pytest.raises(InputError) as err:
        gs.open_source("dem", friction=0.0, wall_friction=0.2).simulation()
    assert err.value.parameter == "wall_friction"


def test_piston_sphere_row_spans_the_box():
    x = piston_sphere_positions(30.5 * D, D)
    assert x.size == 30 and x[0] == pytest.approx(D / 2) and x[-1] == pytest.approx(30.5 * D - D / 2)
    assert np.diff(x) == pytest.approx(np.full(29, 29.5 * D / 29))


@needs_jit
def test_load_ramp_is_linear_and_ends_at_the_load():
    scene = Pack.hexagonal(materials.STEEL.with_options(youngs_modulus=1e9), 30, seed=2, width_diameters=6,
                            initial_speed=0.0)
    sim = Simulation(scene, relaxation="quasistatic")
    sim.settle()
    sim.place_piston()
    seen = []
    advance = sim.advance

    def record(n):
        seen.append((sim.time, float(sim.wall[K.W_LOAD])))
        return advance(n)

    sim.advance = record
    t0 = sim.time
    steps = ramp_load(sim, 100.0, 0.01)
    assert steps > 0 and sim.wall[K.W_LOAD] == 100.0
    times, loads = np.array(seen).T
    assert 100 <= len(seen) <= 251
    # the load of each chunk is the linear ramp at the chunk's middle (time steps may vary)
    mid = times - t0 + 0.5 * np.diff(np.append(times, sim.time))
    np.testing.assert_allclose(loads, 100.0 * np.minimum(mid / 0.01, 1.0), rtol=1e-9)
    assert 0.01 <= sim.time - t0 < 0.01 + 2 * sim.current_timestep
    assert ramp_load(sim, 100.0, 0.01) == 0  # no change, no ramp


@needs_jit
def test_the_lammps_users_scene_runs_and_is_static(tmp_path):
    """Issue 13's "done when" at tiny size: the user's options on a data file they wrote."""
    path = tmp_path / "data.lattice"
    pos, r, m, width, _ = _lattice_file(path)
    ds = gs.open_source("dem", initial=str(path), loads=[0, 490, 2000], **USER).read()
    gs.validate(ds)
    np.testing.assert_allclose(ds["radius"].values, r)
    np.testing.assert_allclose(ds["mass"].values, m)
    assert ds.attrs["box_width"] == pytest.approx(width) and ds.attrs["piston"] == "spheres"
    g = 9.81
    weight = m.sum() * g
    for k, load in enumerate([0, 490, 2000]):
        assert ds["converged"].values[k] == 1
        sel = ds["snapshot_index"].values == k
        pj = ds["particle_j"].values[sel]
        fn = ds["normal_force"].values[sel]
        top = pj == -2
        assert np.count_nonzero(top) >= (1 if load == 0 else 2)  # contacts with the piston's spheres
        # the pack balances to the criterion's tolerance: bottom + side-wall friction = weight + piston
        assert ds["vertical_force_residual"].values[k] < 1e-4
        # the piston's spheres carry the load and the piston's weight (normal + tangential parts):
        # their normal forces alone do so within the friction they can mobilize
        push = load + ds.attrs["piston_mass"] * g
        assert fn[top].sum() == pytest.approx(push, rel=0.29 + 1e-3)
        # the bottom carries the rest; the side walls' friction (up or down) the difference
        bottom = fn[pj == -1].sum()
        sides = (pj == -3) | (pj == -4)
        friction = ds["tangential_force"].values[sel][sides].sum()
        assert abs(bottom - weight - push) <= friction + 1e-4 * (weight + push)
        assert friction <= 0.29 * fn[sides].sum() * (1 + 1e-9)


@needs_jit
def test_a_dataset_snapshot_continues_as_initial_state(tmp_path):
    first = gs.open_source("dem", loads=[0], particles=30, width_diameters=6, seed=3).read()
    path = tmp_path / "first.nc"
    gs.save(first, path)
    state = read_initial(path)
    np.testing.assert_allclose(state.position[:, 0], first["x"].values[-1])
    np.testing.assert_allclose(state.position[:, 1], first["z"].values[-1])
    assert state.width == pytest.approx(first.attrs["box_width"])
    again = gs.open_source("dem", loads=[490], initial=str(path)).read()
    assert again["converged"].values[0] == 1
    # starting from a settled pack, the settle step has little left to do
    assert again["timestep"].values[0] < first["timestep"].values[0] + 200000


def test_poured_positions_do_not_overlap():
    rng = np.random.default_rng(5)
    r = rng.uniform(0.004, 0.006, 200)
    pos = poured_positions(0.1, r, rng)
    d = np.hypot(*(pos[:, None] - pos[None]).transpose(2, 0, 1))
    lim = r[:, None] + r[None]
    np.fill_diagonal(d, np.inf)
    assert np.all(d >= 1.05 * lim - 1e-12)
    assert np.all(pos[:, 0] - r >= 0) and np.all(pos[:, 0] + r <= 0.1) and np.all(pos[:, 1] - r >= 0)
    rng = np.random.default_rng(5)
    again = poured_positions(0.1, rng.uniform(0.004, 0.006, 200), rng)
    np.testing.assert_array_equal(again, pos)  # seeded


@needs_jit
def test_poured_pack_settles_into_a_less_ordered_pack():
    lattice = gs.open_source("dem", loads=[0], particles=60, width_diameters=8, seed=4).read()
    poured = gs.open_source("dem", loads=[0], particles=60, width_diameters=8, seed=4, initial="poured").read()
    assert poured["converged"].values[0] == 1 and poured["vertical_force_residual"].values[0] < 1e-4
    # a lattice pack keeps its rows: its heights take few values; the poured one's spread
    rows = np.unique(np.round(lattice["z"].values[0] / 1e-3)).size
    heights = np.unique(np.round(poured["z"].values[0] / 1e-3)).size
    assert heights > rows
    assert json.loads(poured.attrs["source_options"])["initial"] == "poured"


@needs_jit
def test_cli_takes_the_scene_options(tmp_path):
    path = tmp_path / "data.lattice"
    _lattice_file(path, keep=12, rows=4)
    out = tmp_path / "out.nc"
    cmd = [os.path.join(os.path.dirname(sys.executable), "granstat"), "simulate", "--loads", "10", "--friction", "0.29",
           "--youngs-modulus", "1e9", "--relaxation", "quasistatic", "-o", str(out)]
    for option in (f"initial={path}", "wall_youngs_modulus=1e9", "wall_poisson_ratio=0.29", "piston=spheres",
                   "load_ramp=0.01", "wall_friction=0.29"):
        cmd += ["--option", option]
    res = subprocess.run(cmd, capture_output=True, text=True, timeout=600)
    assert res.returncode == 0, res.stderr
    ds = gs.load_dataset(out)
    options = json.loads(ds.attrs["source_options"])
    assert options["piston"] == "spheres" and options["load_ramp"] == 0.01
    assert options["initial"] == str(path) and ds.sizes["particle"] == 12
    assert np.count_nonzero(ds["particle_j"].values == -2) >= 1


def test_scene_resolves_initial_files_and_hashes_them(tmp_path):
    from granstat.scene import plan, read_scene

    _lattice_file(tmp_path / "data.lattice", keep=12, rows=4)
    text = ('[source]\nname = "dem"\nloads = [0]\ninitial = ["data.lattice", "poured", "lattice"]\n'
            'piston = "spheres"\nload_ramp = 0.05\nwall_youngs_modulus = 1e9\n')
    (tmp_path / "scene.toml").write_text(text)
    scene = read_scene(tmp_path / "scene.toml")
    initial = [m.options["initial"] for m in scene.members]
    assert initial == [str(tmp_path / "data.lattice"), "poured", "lattice"]
    first = {s.id: s.hash for s in plan(scene)}
    (tmp_path / "data.lattice").write_text((tmp_path / "data.lattice").read_text().replace("granstat DEM spheres", "edited"))
    second = {s.id: s.hash for s in plan(read_scene(tmp_path / "scene.toml"))}
    changed = [k for k in first if first[k] != second[k]]
    labels = [m.label for m in scene.members]
    assert any(labels[0] in k for k in changed)  # the member started from the edited file reruns
    assert not any(labels[1] in k or labels[2] in k for k in changed if k.startswith("source"))


def test_a_3d_atom_outside_a_periodic_side_is_wrapped_outside_a_wall_refused(tmp_path):
    from granstat_dem.initial3d import read_lammps_data3d
    box = "0 0.04 xlo xhi\n0 0.04 ylo yhi\n0 0.1 zlo zhi\n"
    path = _data_file(tmp_path / "d3", [(1, 1, 0.01, 2500, 0.045, 0.02, 0.01)], box=box)
    state = read_lammps_data3d(path, periodic=(True, False))  # LAMMPS maps it back into a periodic box
    np.testing.assert_allclose(state.position[0], [0.005, 0.02, 0.01], atol=1e-15)
    with pytest.raises(InputError, match=r"d3:12: parameter 'initial': atom 1 is outside the box: x = 0.045 m"):
        read_lammps_data3d(path)
    path = _data_file(tmp_path / "d3", [(1, 1, 0.01, 2500, 0.02, 0.02, 0.3)], box=box)  # above the open top
    with pytest.raises(InputError, match=r"d3:12: parameter 'initial': atom 1 is outside the box: z = 0.3 m"):
        read_lammps_data3d(path, periodic=(True, True))
