"""The mercurydpm source on MercuryDPM's own files: forces, walls, the engine's numbers, every restart version."""

import json
import os
import warnings

import numpy as np
import pytest

import granstat as gs
from granstat import InputError
from granstat.testing import check_source
from granstat_mercurydpm.restart import read_restart
from helpers import TESTS

HERE = os.path.join(TESTS, "data", "mercurydpm")
POLY = os.path.join(HERE, "PolydisperseInsertionBoundarySelfTest")
CUBIC = os.path.join(HERE, "CubicPackingSelfTest.restart")
CHUTE = os.path.join(HERE, "chute_periodic.restart")
TWO = os.path.join(HERE, "two_spheres")


def independent_fstat(path):
    """Every frame of a .fstat by plain Python: time -> rows (16 floats)."""
    frames, time = {}, None
    with open(path) as handle:
        header = 0
        for line in handle:
            if line.startswith("#"):
                if header == 0:
                    time = float(line[1:].split()[0])
                    frames[time] = []
                header = (header + 1) % 3
            elif line.strip():
                frames[time].append([float(w) for w in line.split()])
    return {t: np.array(rows).reshape(-1, 16) for t, rows in frames.items()}


def test_the_fstat_series_agrees_with_an_independent_parse():
    ds = gs.load(POLY + ".fstat")  # its .data found beside it by name; the source guessed from the file
    assert ds.attrs["source"] == "mercurydpm" and ds.attrs["mercurydpm_input"] == "fstat"
    frames = independent_fstat(POLY + ".fstat")
    assert ds.sizes["snapshot"] == len(frames) == 26
    for k, (time, rows) in enumerate(frames.items()):
        sl = ds.granstat.contact_slice(k)
        assert float(ds.time[k]) == time
        pairs = rows[rows[:, 2] >= 0]
        walls = rows[rows[:, 2] < 0]
        # each pair twice, so the contacts are the walls plus half the pair rows
        assert int(ds.contact_count[k]) == walls.shape[0] + pairs.shape[0] // 2
        i, j = ds.particle_i.values[sl] - 1, ds.particle_j.values[sl] - 1  # MercuryDPM's index + 1
        fx, fy = ds.force_x.values[sl], ds.force_y.values[sl]
        for row in walls:
            m = (i == row[1]) & (ds.wall_index.values[sl] == -row[2] - 1)
            assert m.sum() == 1
            np.testing.assert_allclose([fx[m][0], fy[m][0]], -(row[8] * row[10:12] + row[9] * row[13:15]),
                                       rtol=1e-12, atol=1e-300)
        for row in pairs[pairs[:, 1] < pairs[:, 2]]:
            m = (i == row[1]) & (j == row[2])
            np.testing.assert_allclose([fx[m][0], fy[m][0]], row[8] * row[10:12] + row[9] * row[13:15],
                                       rtol=1e-12)
            assert ds.normal_force.values[sl][m][0] == pytest.approx(max(row[8], 0.0), rel=1e-15)
    assert np.all(ds.normal_force.values >= 0) and ds.attrs["tensile_contacts"] > 0  # damping: a few fn < 0


def test_the_last_fstat_frame_is_the_restart_and_the_walls_balance_their_contacts():
    series = gs.load(POLY + ".fstat")
    restart = gs.load(POLY + ".restart", source="mercurydpm")
    assert restart.sizes["contact"] == 55 and restart.sizes["particle"] == 127  # SOURCES.md
    last = series.isel(contact=series.granstat.contact_slice(25))
    key = lambda d: np.lexsort((d.particle_j.values, d.particle_i.values))  # noqa: E731
    a, b = last.isel(contact=key(last)), restart.isel(contact=key(restart))
    np.testing.assert_array_equal(a.particle_j.values, b.particle_j.values)
    for name in ("force_x", "force_y", "overlap", "branch_x", "contact_x", "tangential_force"):
        np.testing.assert_allclose(a[name].values, b[name].values, rtol=1e-8, atol=1e-12, err_msg=name)
    wall_forces = json.loads(restart.attrs["mercurydpm_wall_forces"])
    expected = {"0": (-0.00438159777375629, 0), "1": (0.0137095605807095, 0), "2": (0, -0.0146758094588926),
                "3": (0, 0.00296737098401131)}  # SOURCES.md: the restart's own wall forces
    for wall, (fx, fy) in expected.items():
        assert wall_forces[wall][:2] == [fx, fy]
        m = restart.wall_index.values == int(wall)
        np.testing.assert_allclose([-restart.force_x.values[m].sum(), -restart.force_y.values[m].sum()],
                                   [fx, fy], rtol=1e-12, atol=1e-18)
    names = json.loads(restart.attrs["mercurydpm_walls"])  # walls named by their outward normals (2D: y up)
    assert {w: v["name"] for w, v in names.items()} == {"0": "left", "1": "right", "2": "bottom", "3": "top"}
    loads = gs.network.walls(restart)
    assert int(loads.contacts.sel(wall=["left", "right", "bottom", "top"]).sum()) == 10


def test_the_static_cubic_pack_carries_its_weight_on_the_bottom_wall():
    ds = gs.load(CUBIC)
    assert ds.sizes["contact"] == 125 and ds.sizes["particle"] == 125  # 100 pairs + 25 with the bottom wall
    assert (ds.particle_j.values < 0).sum() == 25 and set(ds.particle_j.values[ds.particle_j.values < 0]) == {-1}
    walls = gs.network.walls(ds)
    assert float(walls.force_z.sel(wall="bottom")[0]) == pytest.approx(142.116248235575, rel=1e-12)  # SOURCES.md
    # the weight of 125 unit masses under g = 1 is 125; the rest is the pack's own unrelaxed motion at t = 0.2
    assert float(ds.mass.sum()) == pytest.approx(125.0, rel=1e-7)
    # overlaps from the centres agree with the contact points the restart wrote
    pairs = ds.particle_j.values >= 0
    assert np.all(ds.overlap.values > 0)
    gap = np.hypot(ds.branch_x.values, np.hypot(ds.branch_y.values, ds.branch_z.values))
    np.testing.assert_allclose(gap[pairs] + ds.overlap.values[pairs], 1.0, rtol=1e-12)


def test_an_old_version_3_restart_takes_its_contacts_from_its_fstat():
    ds = gs.load(CHUTE)
    assert ds.attrs["mercurydpm_restart_version"] == "3" and ds.attrs["fstat_version"] == 0
    assert ds.attrs["friction"] == 0.5  # the species' mu, for gs.network's friction mobilization
    rows = independent_fstat(os.path.join(HERE, "chute_periodic.fstat"))[0.100008]
    pairs = rows[rows[:, 2] >= 0]
    assert ds.sizes["contact"] == len({(min(a, b), max(a, b)) for a, b in pairs[:, 1:3].astype(int)})
    assert ds.sizes["particle"] == 107 and json.loads(ds.attrs["periodic_shifts"]) == [[0, 0.003, 0], [0.005, 0, 0]]
    # the contact point lies r_i - delta/2 from i's centre along the normal, across the periodic boundaries too
    x = np.stack([ds.x.values[0], ds.y.values[0], ds.z.values[0]], axis=1)
    i = ds.particle_i.values - 1
    to_point = np.stack([ds.contact_x.values, ds.contact_y.values, ds.contact_z.values], axis=1) - x[i]
    expected = ds.radius.values[i] - 0.5 * ds.overlap.values
    np.testing.assert_allclose(np.linalg.norm(to_point, axis=1), expected, rtol=2e-3)  # restart positions: 8 digits
    with pytest.raises(InputError, match=r"missing.*chute_periodic.fstat: parameter 'fstat': no such file"):
        gs.load(CHUTE, fstat=os.path.join(HERE, "missing", "chute_periodic.fstat"))


def test_a_version_3_restart_without_its_fstat_is_refused(tmp_path):
    alone = tmp_path / "chute.restart"
    alone.write_bytes(open(CHUTE, "rb").read())
    with pytest.raises(InputError, match=r"chute.restart: parameter 'fstat': a version-3 restart stores no "
                                         r"interactions.*no .*chute.fstat: pass fstat="):
        gs.load(str(alone))


@pytest.mark.parametrize("version", ["v014", "v10"])
def test_the_older_keyword_restarts_read_the_same_state(version):
    ds = gs.load(f"{TWO}_{version}.restart")
    assert list(ds.particle_j.values) == [2, -1, -6]  # bottom wall (normal -z), front wall (normal -y)
    np.testing.assert_allclose(ds.normal_force.values, [2.5, 3.5, 1.0], rtol=1e-5)
    assert list(ds.fixed.values) == [0, 1] and np.isnan(ds.mass.values[1])
    walls = gs.network.walls(ds)
    assert float(walls.force_y.sel(wall="front")[0]) == pytest.approx(1.0)
    assert float(walls.force_z.sel(wall="bottom")[0]) == pytest.approx(3.5)


def test_a_3d_pair_of_files_walls_by_normals_and_the_tensile_policy():
    ds = gs.load(TWO + ".fstat")
    assert list(ds.contact_count.values) == [3, 3] and ds.attrs["spatial_axes"] == "x y z"
    assert list(ds.particle_j.values[:3]) == [2, -1, -6] and list(ds.particle_id.values) == [1, 2]
    np.testing.assert_allclose(ds.force_z.values[:3], [-2.0, 3.0, 0.0])  # on particle 0 from 1; the wall pushes up
    np.testing.assert_allclose(ds.force_y.values[2], 1.0)
    np.testing.assert_allclose(ds.branch_z.values[:2], [0.999, -0.4995])
    assert ds.normal_force.values[5] == 0.0 and ds.force_y.values[5] == pytest.approx(-0.01)  # clipped, vector kept
    dropped = gs.load(TWO + ".fstat", tensile="drop")
    assert list(dropped.contact_count.values) == [3, 2]
    with pytest.raises(InputError, match=r"two_spheres.fstat:14: .*tensile"):
        gs.load(TWO + ".fstat", tensile="raise")
    scaled = gs.load(TWO + ".fstat", length_unit=0.01, force_unit=2.0)
    np.testing.assert_allclose(scaled.normal_force.values, 2.0 * ds.normal_force.values)
    np.testing.assert_allclose(scaled.branch_z.values, 0.01 * ds.branch_z.values)
    np.testing.assert_allclose(scaled.radius.values, [0.005, 0.005])


def _copy(tmp_path, name, text):
    target = tmp_path / name
    target.write_text(text)
    return str(target)


@pytest.fixture()
def pair(tmp_path):
    fstat = open(TWO + ".fstat").read()
    data = open(TWO + ".data").read()
    _copy(tmp_path, "run.data", data)
    return tmp_path, fstat


def test_bad_fstat_rows_are_refused_naming_file_line_and_column(pair):
    tmp_path, fstat = pair
    lines = fstat.splitlines(keepends=True)
    cut = _copy(tmp_path, "run.fstat", "".join(lines[:-1]) + lines[-1][:20])
    with pytest.raises(InputError, match=r"run.fstat:14: column \d+: the row ends after \d+ fields; a .fstat row "
                                         r"has 16 \(the last line of the file: a file cut short\?\)"):
        gs.load(cut)
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        ds = gs.load(cut, truncated="drop")
    assert ds.sizes["snapshot"] == 1 and any("cut short" in str(w.message) for w in caught)
    wrong = _copy(tmp_path, "run.fstat", fstat.replace("0 0 -1 0.5 0.5 -0.0005 0.001 0 3 0 0 0 -1 0 0 0",
                                                       "0 0 -1 0.5 0.5 -0.0005 0.001 0 3 0 0 0 -1 0 0 0 7"))
    with pytest.raises(InputError, match=r"run.fstat:6: column 17: a .fstat row has 16 fields"):
        gs.load(wrong)
    text = _copy(tmp_path, "run.fstat", fstat.replace("0 1 -2 0.5 -0.0005", "0 1 -2 0.5 oops"))
    with pytest.raises(InputError, match=r"run.fstat:7: column 5: 'oops' is not a number"):
        gs.load(text)
    os.remove(tmp_path / "run.data")
    alone = _copy(tmp_path, "run.fstat", fstat)
    with pytest.raises(InputError, match=r"run.fstat: parameter 'data': a .fstat is read with its .data"):
        gs.load(alone)


@pytest.mark.parametrize("index, message", [
    ("inf", r"column 2: columns 2-3 \(i, j\) must be a particle index and a partner, not inf 1"),
    ("nan", r"column 2: columns 2-3 \(i, j\) must be a particle index and a partner, not nan 1"),
    ("1e19", r"column 2: columns 2-3 \(i, j\) must be a particle index and a partner, not 1e\+19 1"),
    ("2", r"column 2: particle index 2 is not one of the 2 particles of .*run.data at t = 0 \(indices 0..1\)"),
    ("1e15", r"column 2: particle index 1000000000000000 is not one of the 2 particles"),
])
def test_a_particle_index_outside_the_data_is_refused(pair, index, message):
    # found by mutating files: inf was cast to int64's lowest value and written out of bounds (a crash), and
    # indices near 1e15 made a table that large (MemoryError) or were kept as unknown particles
    tmp_path, fstat = pair
    path = _copy(tmp_path, "run.fstat", fstat.replace("0 0 1 0.5 0.4995", f"0 {index} 1 0.5 0.4995", 1))
    with pytest.raises(InputError, match=r"run.fstat:4: " + message):
        gs.load(path)


def test_a_data_file_cut_short_or_at_other_times_is_refused(pair):
    tmp_path, fstat = pair
    data = open(TWO + ".data").read().splitlines(keepends=True)
    _copy(tmp_path, "run.data", "".join(data[:-1]))
    path = _copy(tmp_path, "run.fstat", fstat)
    with pytest.raises(InputError, match=r"run.data:\d+: the file ends after 1 of the 2 particle rows"):
        gs.load(path)
    _copy(tmp_path, "run.data", "".join(data[:3]))
    with pytest.raises(InputError, match=r"run.fstat:8: no frame of .*run.data at t = 1"):
        gs.load(path)


def test_a_particle_written_twice_is_refused(tmp_path):
    # found by mutating files: a restart whose particle line was repeated made a dataset with one id twice,
    # which only the network refused, naming no file
    lines = open(TWO + "_v10.restart").read().splitlines(keepends=True)
    twice = _copy(tmp_path, "twice.restart", "".join(lines[:17] + lines[16:17] + lines[17:]).replace(
        "Particles 2", "Particles 3"))
    with pytest.raises(InputError, match=r"twice.restart:18: column 'id': particle id 0 is written twice \(first on "
                                         r"line 17\)"):
        gs.load(twice)


@pytest.mark.parametrize("version", ["v10", "v014"])
@pytest.mark.parametrize("written, wrong, line", [("Interactions 3", "Interactions 2", 22), ("Walls 2", "Walls 1", 14),
                                                  ("Walls 2", "Walls 0", 13), ("Particles 2", "Particles 1", 18)])
def test_a_section_count_short_of_its_lines_is_refused(tmp_path, version, written, wrong, line):
    # found by mutating files: "Interactions 2" above three interaction lines read two and dropped the third
    text = open(f"{TWO}_{version}.restart").read()
    assert written in text
    path = _copy(tmp_path, "count.restart", text.replace(written, wrong, 1))
    with pytest.raises(InputError, match=rf"count.restart:{line}: {wrong}, but line {line} is one more of them"):
        gs.load(path)


@pytest.mark.parametrize("version", ["v10", "v014"])
def test_a_negative_or_empty_particles_section_is_refused(tmp_path, version):
    # found by mutating files (a header count set to -1): an IndexError in the contacts
    text = open(f"{TWO}_{version}.restart").read()
    path = _copy(tmp_path, "count.restart", text.replace("Particles 2", "Particles -1", 1))
    with pytest.raises(InputError, match=r"count.restart:16: Particles -1: a section's count cannot be negative"):
        gs.load(path)
    lines = text.splitlines()
    first = lines.index("Particles 2")
    path = _copy(tmp_path, "none.restart", "\n".join(lines[:first] + ["Particles 0"]
                                                      + lines[lines.index("Interactions 3"):]) + "\n")
    with pytest.raises(InputError, match=r"none.restart: an interaction names particle 0, which is not among"):
        gs.load(path)


@pytest.mark.parametrize("written, bad, line, column", [
    ("particleIds 0 1", "particleIds nan 1", 20, "particleIds"),
    ("BaseParticle id 0", "BaseParticle id 1e19", 17, "id"),
    ("indSpecies 0 position 0.5 0.5", "indSpecies 1.5 position 0.5 0.5", 17, "indSpecies"),
])
def test_a_restart_id_that_is_no_whole_number_is_refused(tmp_path, written, bad, line, column):
    # found by mutating files: int(nan) raised a ValueError; 1e19 and 1.5 were cast
    path = _copy(tmp_path, "ids.restart", open(f"{TWO}_v10.restart").read().replace(written, bad, 1))
    with pytest.raises(InputError, match=rf"ids.restart:{line}: column '{column}': .* is not a valid {column}"):
        gs.load(path)


@pytest.mark.parametrize("chunks", [None, "snapshot"])
def test_a_data_species_that_is_no_whole_number_is_refused(pair, chunks):
    tmp_path, fstat = pair
    data = open(TWO + ".data").read().splitlines(keepends=True)
    data[5] = data[5].replace(" 0 0 0 0 1\n", " 0 0 0 0 nan\n")  # the last particle of the second frame
    _copy(tmp_path, "run.data", "".join(data))
    path = _copy(tmp_path, "run.fstat", fstat)
    with pytest.raises(InputError, match=r"run.data:6: column 'indSpecies': nan is not a species index"):
        gs.load(path, chunks=chunks).load()


def test_the_dataset_refuses_a_particle_id_listed_twice():
    ds = gs.load(TWO + "_v10.restart")
    ids = ds["particle_id"].values.copy()
    ids[1] = ids[0]
    with pytest.raises(InputError, match=r"parameter 'particle_id': 'particle_id' lists 1 id\(s\) twice"):
        gs.validate(ds.assign_coords(particle_id=("particle", ids)))


def test_a_restart_cut_short_or_of_an_unknown_version_is_refused(tmp_path):
    lines = open(CUBIC).read().splitlines(keepends=True)
    cut = _copy(tmp_path, "cut.restart", "".join(lines[:100]))
    with pytest.raises(InputError, match=r"cut.restart.*(cut short|ends)"):
        gs.load(cut)
    broken = _copy(tmp_path, "bad.restart", "".join(lines).replace("force 0 0 -4.62918369484511", "force 0 0 x", 1))
    with pytest.raises(InputError, match=r"bad.restart:\d+: column \d+: .*'x' is not a number"):
        gs.load(broken)
    old = _copy(tmp_path, "old.restart", "restart_version 2\nname x\n")
    with pytest.raises(InputError, match="restart version 2 is not one granstat reads"):
        gs.load(old, source="mercurydpm")


def test_detection_and_the_lazy_series():
    cls = gs.sources.get_source("mercurydpm")
    assert cls.guess_can_open(POLY + ".fstat") and cls.guess_can_open(CUBIC) and cls.guess_can_open(CHUTE)
    assert not cls.guess_can_open(POLY + ".data") and not cls.guess_can_open(POLY + ".ene")
    assert gs.sources.guess_source(POLY + ".fstat") is cls
    eager = gs.load(POLY + ".fstat")
    lazy = gs.load(POLY + ".fstat", source="mercurydpm", chunks="snapshot")
    assert lazy.normal_force.chunks[0] == tuple(int(c) for c in eager.contact_count.values if c)  # one per frame
    for name in ("normal_force", "particle_j", "force_x", "branch_y", "wall_index", "x"):
        np.testing.assert_array_equal(lazy[name].values, eager[name].values, err_msg=name)


def test_check_source_passes_on_the_mercurydpm_source():
    check_source("mercurydpm", CUBIC)
    check_source("mercurydpm", POLY + ".fstat")


def test_a_pair_whose_rows_are_apart_or_disagree(pair):
    tmp_path, fstat = pair
    lines = fstat.splitlines(keepends=True)
    apart = lines[:3] + [lines[3], lines[5], lines[6], lines[4]] + lines[7:]  # (0, 1) ... (1, 0)
    path = _copy(tmp_path, "run.fstat", "".join(apart))
    ds, reference = gs.load(path), gs.load(TWO + ".fstat")
    assert list(ds.contact_count.values) == [3, 3]
    np.testing.assert_array_equal(np.sort(ds.normal_force.values[:3]), np.sort(reference.normal_force.values[:3]))
    path = _copy(tmp_path, "run.fstat", fstat.replace("0 1 0 0.5 0.4995 0.9985 0.001 0 2 ", "0 1 0 0.5 0.4995 0.9985 0.001 0 2.5 "))
    with pytest.raises(InputError, match=r"run.fstat:5: column 9: the two rows of the pair \(1, 0\) disagree on fn \(2 and 2.5\)"):
        gs.load(path)


def test_the_ene_file_numbers_follow_from_the_restart():
    """MercuryDPM's own .ene at t = 0.5: centre of mass, kinetic and elastic energy (SOURCES.md)."""
    ds = gs.load(POLY + ".restart")
    last = open(POLY + ".ene").read().split("\n")[-2].split()
    kinetic, elastic, com_x, com_y = float(last[2]), float(last[4]), float(last[5]), float(last[6])
    mass = ds.mass.values
    assert (mass * ds.x.values[0]).sum() / mass.sum() == pytest.approx(com_x, rel=1e-9)
    assert (mass * ds.y.values[0]).sum() / mass.sum() == pytest.approx(com_y, rel=1e-9)
    velocity = read_restart(POLY + ".restart").velocity
    assert 0.5 * (mass[:, None] * velocity ** 2).sum() == pytest.approx(kinetic, rel=1e-9)
    # the elastic energy sum of k delta^2 / 2 checks every overlap (walls have species 0)
    species = {(s["type"].endswith("MixedSpecies"), s.get("id"), frozenset((s.get("idA"), s.get("idB")))): s
               for s in json.loads(ds.attrs["mercurydpm_species"])}
    stiffness = {}
    for (mixed, sid, pair), s in species.items():
        stiffness[frozenset(pair) if mixed else frozenset((sid,))] = s["stiffness"]
    kind = ds.particle_type.values
    i, j = ds.particle_i.values - 1, ds.particle_j.values
    energy = sum(0.5 * stiffness[frozenset((float(kind[a]), float(kind[b - 1]) if b > 0 else 0.0))] * d ** 2
                 for a, b, d in zip(i, j, ds.overlap.values))
    assert energy == pytest.approx(elastic, rel=1e-9)


def test_the_box_periodic_axes_and_roles_come_from_the_run(tmp_path):
    cubic = gs.load(CUBIC)  # the header's domain, xMin 0 xMax 5 ..., six walls and no periodic boundary
    box = gs.dataset.snapshot_box(cubic, 0)
    np.testing.assert_array_equal(box.lower, [0, 0, 0])
    np.testing.assert_array_equal(box.upper, [5, 5, 5])
    assert not box.periodic.any() and "(none)" in cubic.attrs["box_source"]
    assert set(cubic.particle_role.values) == {"grain"}
    np.testing.assert_array_equal(cubic.particle_type.values, read_restart(CUBIC).particle_species)
    chute = gs.load(CHUTE)  # PeriodicBoundary normal 0 1 0 position_left 0 position_right 0.003 ...
    box = gs.dataset.snapshot_box(chute, 0)
    np.testing.assert_array_equal(box.periodic, [True, True, False])
    np.testing.assert_allclose(box.upper, [0.005, 0.003, 0.006])
    # the branch vectors the reader took across the periodic boundaries are their own minimum images
    branch = np.stack([chute.branch_x.values, chute.branch_y.values], axis=1)
    np.testing.assert_allclose(box.minimum_image(branch, ("x", "y")), branch)
    poly = gs.load(POLY + ".fstat")  # 2D: x and y bounds from each frame's header, z unknown
    box = gs.dataset.snapshot_box(poly, -1)
    np.testing.assert_array_equal(box.upper[:2], [1, 1])
    assert np.isnan(box.lower[2]) and "2D" in poly.attrs["box_source"]
    # a .fstat with no .restart beside it: the periodic axes are unknown, said so, taken as bounded
    for name in ("chute_periodic.fstat", "chute_periodic.restart"):
        with open(os.path.join(HERE, name)) as src, open(tmp_path / name, "w") as dst:
            dst.write(src.read())
    beside = gs.load(tmp_path / "chute_periodic.restart")
    np.testing.assert_array_equal(gs.dataset.snapshot_box(beside, 0).periodic, [True, True, False])
    two = gs.load(TWO + ".fstat")
    assert "periodic axes unknown" in two.attrs["box_source"]
    assert not gs.dataset.snapshot_box(two, 0).periodic.any()


@pytest.mark.parametrize("chunks", [None, "snapshot"])
def test_a_wall_row_written_twice_is_refused(tmp_path, chunks):
    # found by mutating files: a doubled particle-wall line was read as a second contact (the pair rows were refused)
    lines = open(POLY + ".fstat").read().split("\n")
    assert lines[8].split()[1:3] == ["27", "-3"]
    path = _copy(tmp_path, "run.fstat", "\n".join(lines[:9] + lines[8:]))
    _copy(tmp_path, "run.data", open(POLY + ".data").read())
    with pytest.raises(InputError, match=r"run.fstat:10: the contact of particle 27 with wall 2 at one point is "
                                         r"written twice \(also at line 9\)"):
        gs.load(path, chunks=chunks).load()


@pytest.mark.parametrize("chunks", [None, "snapshot"])
def test_a_frame_at_an_earlier_or_the_same_time_is_refused(tmp_path, chunks):
    # a run restarted into the same .fstat writes its restart time again; its contacts would count twice
    text = open(TWO + ".fstat").read()
    first = "".join(text.splitlines(keepends=True)[:7])  # the frame at t = 0: three header lines, four rows
    path = _copy(tmp_path, "run.fstat", text + first)
    _copy(tmp_path, "run.data", open(TWO + ".data").read())
    with pytest.raises(InputError, match=r"run.fstat:15: the frame at t = 0 follows the frame at t = 1 \(line 8\)"):
        gs.load(path, chunks=chunks)
