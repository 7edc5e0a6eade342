"""The ``pegs2`` source.

PeGS2's own files are CC BY-NC-SA 4.0: they are not in the repository.  The tests that use them read them
from ../shared/fixtures/pegs2 (relative to the repository root) when it is there and skip otherwise; the rest
run on small files written here from the documented format (SOURCES.md, PeGS2's particleDetect.m,
particleTrack.m, adjacencyMatrix.m).
"""

from __future__ import annotations

import csv
import pathlib

import numpy as np
import pytest

import granstat as gs
from helpers import ROOT

FIXTURES = ROOT.parent / "shared" / "fixtures" / "pegs2"
needs_fixtures = pytest.mark.skipif(not (FIXTURES / "Adjacency_list.txt").is_file(),
                                    reason="PeGS2's CC BY-NC-SA files are not here (../shared/fixtures/pegs2)")
WALL = gs.dataset.WALL_IDS
SCALE = 5.0e-5  # m per pixel of the small files


def _write_small(folder: pathlib.Path, *, frames=(1, 2)):
    """Four discs in a row on the floor of a 2-frame experiment: positions, adjacency list and params."""
    #      id   x    y (px, down)  r  edge
    discs = [(1, 50.0, 950.0, 50, 2), (2, 150.0, 950.0, 50, 2), (3, 250.0, 950.0, 50, 2), (4, 150.0, 850.0, 50, 0)]
    positions, adjacency = [], []
    for frame in frames:
        for pid, x, y, r, edge in discs:
            positions.append(f"{frame},{pid},{x + frame},{y},{r},{edge}")
        load = 0.01 * frame
        adjacency += [f"{frame},2,1,0.001,{load}", f"{frame},1,2,-0.002,{load + 0.004}",  # two fits of 1-2
                      f"{frame},4,2,0.0,{2 * load}", f"{frame},2,4,0.0005,{2 * load - 0.002}",
                      f"{frame},3,2,0.0,{0.5 * load}",  # fitted on disc 3 only
                      f"{frame},1,-1,0.0,{load}", f"{frame},2,-1,0.001,{3 * load}", f"{frame},3,-1,0.0,{load}"]
    (folder / "particle_positions.txt").write_text("\n".join(positions) + "\n")
    (folder / "Adjacency_list.txt").write_text("\n".join(adjacency) + "\n")
    (folder / "contactDetect_params.txt").write_text(f"topDir\t./\t\nmetersperpixel\t{SCALE}\t\nfsigma\t140\t\n")
    return folder / "Adjacency_list.txt"


def test_small_list_both_fits_kept_with_their_disagreement(tmp_path):
    path = _write_small(tmp_path)
    ds = gs.load(path)  # detected by its name; positions and scale found beside it
    assert ds.source == "pegs2"
    np.testing.assert_array_equal(ds.contact_count.values, [8, 8])
    np.testing.assert_array_equal(ds.timestep.values, [1, 2])
    first = ds.isel(contact=slice(0, 8))
    np.testing.assert_allclose(first.normal_force.values, [0.01, 0.014, 0.02, 0.018, 0.005, 0.01, 0.03, 0.01])
    np.testing.assert_allclose(first.tangential_force.values, [0.001, 0.002, 0, 0.0005, 0, 0, 0.001, 0])
    np.testing.assert_array_equal(first.particle_i.values, [2, 1, 4, 2, 3, 1, 2, 3])
    np.testing.assert_array_equal(first.particle_j.values, [1, 2, 2, 4, 2] + [WALL["bottom"]] * 3)
    np.testing.assert_allclose(first.fit_disagreement.values[:5], [-0.004, 0.004, 0.002, -0.002, np.nan])
    # y up: disc 4 (image y 850) sits 100 px above disc 2 (image y 950)
    np.testing.assert_allclose(first.branch_y.values[3], 100 * SCALE)
    np.testing.assert_allclose(first.branch_x.values[0], -100 * SCALE)
    np.testing.assert_allclose(first.branch_y.values[5:], -50 * SCALE)  # down to the floor
    np.testing.assert_allclose(ds.radius.values, 50 * SCALE)
    np.testing.assert_allclose(ds.x.values[1], (np.array([50, 150, 250, 150]) + 2) * SCALE)
    assert ds.attrs["pegs2_meters_per_pixel"] == SCALE
    assert set(ds.particle_role.values) == {"grain"} and "box_lower" not in ds
    assert ds.attrs["box_source"].startswith("none")


def test_small_list_mean_of_the_two_fits(tmp_path):
    ds = gs.load(_write_small(tmp_path), source="pegs2", pairs="mean")
    np.testing.assert_array_equal(ds.contact_count.values, [6, 6])
    first = ds.isel(contact=slice(0, 6))
    np.testing.assert_array_equal(first.particle_i.values, [1, 2, 2, 1, 2, 3])
    np.testing.assert_array_equal(first.particle_j.values, [2, 4, 3] + [WALL["bottom"]] * 3)
    np.testing.assert_allclose(first.normal_force.values, [0.012, 0.019, 0.005, 0.01, 0.03, 0.01])
    np.testing.assert_allclose(first.fit_disagreement.values[:3], [0.004, 0.002, np.nan])
    np.testing.assert_array_equal(first.fit_count.values, [2, 2, 1, 1, 1, 1])
    np.testing.assert_allclose(first.branch_x.values[0], 100 * SCALE)  # from disc 1 to disc 2
    z = gs.network.coordination(ds).z_mean.values  # one contact per pair: 2 walls ... each counted once
    np.testing.assert_allclose(z, [2 * 3 / 4 + 3 / 4] * 2)


def test_negative_fits_go_through_the_tensile_policy(tmp_path):
    path = _write_small(tmp_path, frames=(1,))
    text = path.read_text().replace("1,3,-1,0.0,0.01", "1,3,-1,0.0,-0.003")
    path.write_text(text)
    with pytest.raises(gs.InputError, match=r"Adjacency_list.txt:8: parameter 'tensile': 1 contact"):
        gs.load(path, tensile="raise")
    assert gs.load(path, tensile="drop").sizes["contact"] == 7
    assert gs.load(path).normal_force.values[7] == 0.0


def test_bad_input_names_file_line_and_column(tmp_path):
    path = _write_small(tmp_path)
    lines = path.read_text().splitlines()
    path.write_text("\n".join(lines[:-1] + ["2,3,-1,0.0"]))
    with pytest.raises(gs.InputError, match=r"Adjacency_list.txt:16: column 5: 4 columns, expected 5.*cut short"):
        gs.load(path)
    path.write_text("\n".join(lines[:3] + [lines[3] + ",7"] + lines[4:]) + "\n")
    with pytest.raises(gs.InputError, match=r"Adjacency_list.txt:4: column 6: 6 columns, expected 5"):
        gs.load(path)
    path.write_text("\n".join(lines + ["3,1,2,0.0,0.01"]) + "\n")
    with pytest.raises(gs.InputError, match=r"Adjacency_list.txt:17: column 'frame': frame 3 has no centres in"):
        gs.load(path)
    path.write_text("\n".join(lines[:2] + ["1,9,2,0.0,0.01"] + lines[2:]) + "\n")
    with pytest.raises(gs.InputError, match=r"Adjacency_list.txt:3: column 'id1': particle 9 of frame 1 has no centre"):
        gs.load(path)
    path.write_text("\n".join(lines) + "\n")
    (tmp_path / "contactDetect_params.txt").unlink()
    with pytest.raises(gs.InputError, match="meters_per_pixel="):
        gs.load(path)
    assert gs.load(path, meters_per_pixel=SCALE).sizes["contact"] == 16


@pytest.mark.parametrize("chunks", [None, "snapshot"])
def test_a_fit_listed_twice_in_one_frame_is_refused_the_two_directions_are_not(tmp_path, chunks):
    path = _write_small(tmp_path)
    lines = path.read_text().splitlines()  # lines 1-2: the two fits of 1-2; a third, of 2 on 1 again, at line 9
    path.write_text("\n".join(lines[:8] + ["1,2,1,0.0,0.02"] + lines[8:]) + "\n")
    with pytest.raises(gs.InputError, match=r"Adjacency_list.txt:9: the fit of particles 2 and 1 is listed twice in "
                                            r"this order \(also at line 1\)"):
        gs.load(path, chunks=chunks).load()
    path.write_text("\n".join(lines + ["2,2,1,0.0,0.02"]) + "\n")  # the same fit in another frame: a frame of its own
    with pytest.raises(gs.InputError, match=r"Adjacency_list.txt:17: the fit of particles 2 and 1 is listed twice in "
                                            r"this order \(also at line 9\)"):
        gs.load(path, chunks=chunks).load()


@pytest.mark.parametrize("chunks", [None, "snapshot"])
def test_a_boundary_fit_written_twice_is_refused_a_corner_discs_two_are_not(tmp_path, chunks):
    path = _write_small(tmp_path)
    lines = path.read_text().splitlines()  # line 6: disc 1 on the boundary
    path.write_text("\n".join(lines[:8] + [lines[5]] + lines[8:]) + "\n")
    with pytest.raises(gs.InputError, match=r"Adjacency_list.txt:9: the boundary fit of particle 1 is written twice "
                                            r"\(also at line 6: the same Ft and Fn\)"):
        gs.load(path, chunks=chunks).load()
    path.write_text("\n".join(lines[:8] + ["1,1,-1,0.0005,0.002"] + lines[8:]) + "\n")  # a second wall: its own fit
    assert gs.load(path, chunks=chunks).load().contact_count.values.tolist() == [9, 8]
    path.write_text("\n".join(lines[:8] + ["1,1,-1,0,0", "1,1,-1,-0,0"] + lines[8:]) + "\n")  # two unloaded: kept
    assert gs.load(path, chunks=chunks).load().contact_count.values.tolist() == [10, 8]


def test_bad_positions_and_params_are_refused_naming_their_file(tmp_path):
    # found by mutating files: the error of a disc with two centres named no file, an empty positions file
    # raised an IndexError, and a params file without metersperpixel was said not to be there
    path = _write_small(tmp_path)
    positions = tmp_path / "particle_positions.txt"
    lines = positions.read_text().splitlines()
    positions.write_text("\n".join(lines[:2] + [lines[1]] + lines[2:]) + "\n")
    with pytest.raises(gs.InputError, match=r"particle_positions.txt:3: column 'id': particle 2 has two centres"):
        gs.load(path)
    positions.write_text("")
    with pytest.raises(gs.InputError, match=r"particle_positions.txt: parameter 'centers': the positions file holds no "
                                            r"centres"):
        gs.load(path)
    positions.write_text("\n".join(lines) + "\n")
    (tmp_path / "contactDetect_params.txt").write_text("")
    with pytest.raises(gs.InputError, match=r"particle_positions.txt: parameter 'meters_per_pixel': .* no "
                                            r"\*_params.txt beside the files gives metersperpixel"):
        gs.load(path)


@pytest.mark.parametrize("chunks", [None, "snapshot"])
def test_blank_lines_change_neither_the_contacts_nor_the_lines_named(tmp_path, chunks):
    # found by mutating files: the rows' lines were counted as if the file had no blank line, so the lazy
    # frames' byte spans cut a frame's last row off, and errors named the line above the bad one
    path = _write_small(tmp_path)
    expected = gs.load(path, chunks=chunks).load()
    lines = path.read_text().splitlines()
    path.write_text("\n".join(lines[:2] + ["", "  "] + lines[2:]) + "\n")
    ds = gs.load(path, chunks=chunks).load()
    for name in ("normal_force", "particle_i", "particle_j", "snapshot_index"):
        np.testing.assert_array_equal(ds[name].values, expected[name].values)
    path.write_text("\n".join(lines[:2] + [""] + lines[2:4] + ["1,0,2,0.0,0.01"] + lines[4:]) + "\n")
    with pytest.raises(gs.InputError, match=r"Adjacency_list.txt:6: column 'id1': particle ids are positive"):
        gs.load(path, chunks=chunks).load()


def test_one_frame_centers_file_refuses_a_second_frame(tmp_path):
    path = _write_small(tmp_path)
    (tmp_path / "Step09-0001_centers.txt").write_text("50,950,50,2\n150,950,50,2\n250,950,50,2\n150,850,50,0\n")
    with pytest.raises(gs.InputError, match=r"Adjacency_list.txt:9: parameter 'centers': frame 2 has no centres"):
        gs.load(path, centers=tmp_path / "Step09-0001_centers.txt")
    one = tmp_path / "Step09-0001_Adjacency.txt"
    one.write_text("\n".join(path.read_text().splitlines()[:8]) + "\n")
    ds = gs.load(one)  # its centers file found by PeGS2's naming
    assert ds.attrs["pegs2_positions"].endswith("Step09-0001_centers.txt") and ds.sizes["contact"] == 8


def test_solved_mat_struct(tmp_path):
    scipy_io = pytest.importorskip("scipy.io")
    fields = ["id", "x", "y", "r", "rm", "z", "forces", "alphas", "betas", "neighbours", "edge", "fitError"]
    particles = np.empty((2,), dtype=[(f, "O") for f in fields])
    particles[0] = (1, 50.0, 950.0, 50.0, 50 * SCALE, 2, np.array([0.02, 0.01]), np.array([0.1, 0.0]),
                    np.array([0.0, -np.pi / 2]), np.array([2, -1]), 2, np.array([1.0, 1.0]))
    particles[1] = (2, 150.0, 950.0, 50.0, 50 * SCALE, 1, np.array([0.03]), np.array([-0.2]), np.array([np.pi]),
                    np.array([1]), 2, np.array([1.0]))
    scipy_io.savemat(tmp_path / "Step09-0007_solved.mat", {"particle": particles})
    ds = gs.load(tmp_path / "Step09-0007_solved.mat", centers=tmp_path / "Step09-0007_solved.mat")
    assert int(ds.timestep.values[0]) == 7 and ds.attrs["pegs2_meters_per_pixel"] == pytest.approx(SCALE)
    np.testing.assert_allclose(ds.normal_force.values, [0.02 * np.cos(0.1), 0.01, 0.03 * np.cos(0.2)])
    np.testing.assert_allclose(ds.tangential_force.values, [0.02 * np.sin(0.1), 0.0, 0.03 * np.sin(0.2)])
    np.testing.assert_array_equal(ds.particle_j.values, [2, WALL["bottom"], 1])


@needs_fixtures
def test_pegs2_files_agree_with_an_independent_parse_and_sources_md():
    ds = gs.load(FIXTURES / "Adjacency_list.txt", source="pegs2")
    np.testing.assert_array_equal(ds.contact_count.values, [58, 60, 55])  # SOURCES.md's rows per frame
    walls = ds.particle_j.values < 0
    np.testing.assert_array_equal([walls[ds.snapshot_index.values == k].sum() for k in range(3)], [8, 8, 9])
    rows = [r for r in csv.reader(open(FIXTURES / "Adjacency_list.txt"))]
    fn = np.array([float(r[4]) for r in rows])
    np.testing.assert_array_equal(ds.normal_force.values, np.clip(fn, 0, None))
    np.testing.assert_array_equal(ds.tangential_force.values, [abs(float(r[3])) for r in rows])
    assert rows[0] == ["1", "13", "2", "-0.00927027388045629", "-0.00435536095602562"]
    negative = [sum(1 for r in rows if r[0] == str(f) and float(r[4]) < 0) for f in (1, 2, 3)]
    assert negative == [2, 4, 0]
    dropped = gs.load(FIXTURES / "Adjacency_list.txt", source="pegs2", tensile="drop")
    np.testing.assert_array_equal(dropped.contact_count.values, [56, 56, 55])
    assert ds.attrs["pegs2_meters_per_pixel"] == 4.375e-05  # contactDetect_params.txt
    frame2 = gs.load(FIXTURES / "Step09-0002_Adjacency.txt", centers=FIXTURES / "particle_positions.txt")
    np.testing.assert_array_equal(frame2.normal_force.values, ds.normal_force.values[58:118])
    mean = gs.load(FIXTURES / "Adjacency_list.txt", pairs="mean")
    both = np.isfinite(mean.fit_disagreement.values)
    assert both.sum() > 0 and (mean.fit_count.values[both] == 2).all()


@needs_fixtures
def test_pegs2_mat_layout():
    centers = gs.sources.get_source("pegs2")  # the .mat of contactDetect: positions, no forces
    from granstat_pegs2.matfile import read_mat_particles

    particles = read_mat_particles(str(FIXTURES / "Step09-0001_contacts.mat"))
    assert particles["id"].size == 29 and particles["meters_per_pixel"] == pytest.approx(4.375e-05)
    with pytest.raises(gs.InputError, match="contactDetect's output"):
        gs.load(FIXTURES / "Step09-0001_contacts.mat", source=centers, centers=FIXTURES / "Step09-0001_contacts.mat")


def test_check_source_when_the_contract_has_it(tmp_path):
    testing = pytest.importorskip("granstat.testing")
    testing.check_source(gs.sources.get_source("pegs2"), str(_write_small(tmp_path)))


def test_pair_partners_kernel_finds_each_rows_mirror():
    """The kernel against the definition, on random frames with walls, pairs fitted once and rows given twice."""
    from granstat_pegs2._kernels import pair_partners

    rng = np.random.default_rng(0)
    for _ in range(200):
        n = int(rng.integers(0, 40))
        id1, id2 = rng.integers(1, 9, n), rng.integers(1, 9, n)
        id2[rng.uniform(size=n) < 0.2] = -1
        expected = [next((m for m in sorted(range(n), key=lambda m: (id1[m], id2[m]))
                          if id1[m] == id2[k] and id2[m] == id1[k]), -1) if id2[k] != -1 else -1 for k in range(n)]
        np.testing.assert_array_equal(pair_partners(id1, id2), expected)
