"""The ``yade`` source against its fixture (tests/data/yade, made with Debian's yade 2023.02a), an independent
parse of the files and YADE's own getStress, fabricTensor, avgNumInteractions and wall forces."""

from __future__ import annotations

import json
import os
import shutil
import subprocess

import numpy as np
import pytest

import granstat as gs
from helpers import ROOT, TESTS

DATA = TESTS / "data" / "yade"
BASE = str(DATA / "yade_settled_s1")
REF = json.loads((DATA / "yade_settled_s1-yade_reference.json").read_text())
#: the fixture's walls (SOURCES.md): 0 bottom z=0, 1 x=0, 2 x=0.04, 3 y=0, 4 y=0.04
WALL_BODY = {"bottom": 0, "left": 1, "right": 2, "front": 3, "back": 4}
needs_vtk = pytest.mark.skipif(__import__("importlib").util.find_spec("vtk") is None, reason="vtk not installed")


def _independent(base=BASE):
    """A plain parse of the interactions and bodies files (the way check_yade.py reads them)."""
    bodies = {}
    for line in open(base + "-bodies.txt"):
        if not line.startswith("#"):
            p = line.split()
            bodies[int(p[0])] = np.array(list(map(float, p[2:5])))
    rows = [line.split() for line in open(base + "-interactions.txt") if not line.startswith("#")]
    id1 = np.array([int(p[0]) for p in rows])
    id2 = np.array([int(p[1]) for p in rows])
    v = np.array([[float(x) for x in p[2:]] for p in rows])
    return bodies, id1, id2, v


@pytest.fixture(scope="module")
def pack():
    return gs.load(BASE + "-interactions.txt", source="yade", bodies=BASE + "-bodies.txt")


def test_interactions_agree_with_an_independent_parse(pack):
    bodies, id1, id2, v = _independent()
    assert pack.sizes["contact"] == REF["nRealInteractions"] == id1.size
    np.testing.assert_array_equal(pack.particle_i.values, id2 + 1)  # the force is on id2 (a sphere here)
    wall = id1 < 5
    assert np.all(pack.particle_j.values[~wall] == id1[~wall] + 1)  # particle ids: YADE's ids + 1
    names = {WALL_BODY[k]: gs.dataset.WALL_IDS[k] for k in WALL_BODY}
    assert np.all(pack.particle_j.values[wall] == [names[b] for b in id1[wall]])
    fn, fs, n = v[:, 0:3], v[:, 3:6], v[:, 9:12]
    np.testing.assert_allclose(pack.normal_force.values, np.einsum("ij,ij->i", fn, n), rtol=1e-14)
    np.testing.assert_allclose(pack.tangential_force.values, np.linalg.norm(fs, axis=1), rtol=1e-14)
    force = np.column_stack([pack.force_x, pack.force_y, pack.force_z])
    np.testing.assert_allclose(force, fn + fs, rtol=1e-14)
    np.testing.assert_allclose(pack.overlap.values, v[:, 12])
    np.testing.assert_array_equal(pack.contact_x.values, v[:, 6])
    assert pack.sizes["particle"] == REF["nSpheres"]
    assert int(pack.timestep.values[0]) == REF["iter"] and float(pack.time.values[0]) == REF["time"]


def test_yade_getstress_fabric_and_coordination_reproduced(pack):
    """YADE's getStress uses the wall's state.pos as its centre: with those branch vectors the dataset's forces
    give YADE's (asymmetric) tensor exactly; the fabric and avgNumInteractions follow from the contacts."""
    force = np.column_stack([pack.force_x, pack.force_y, pack.force_z])
    branch = np.column_stack([pack.branch_x, pack.branch_y, pack.branch_z])
    ids = pack.particle_id.values
    rows = np.searchsorted(ids, pack.particle_i.values)
    xi = np.column_stack([pack.x, pack.y, pack.z])[rows]
    wall_of = {gs.dataset.WALL_IDS[k]: b for k, b in WALL_BODY.items()}
    for k, j in enumerate(pack.particle_j.values):
        if j < 0:  # YADE's "centre" of the wall
            branch[k] = np.array(REF["wallPositions"][str(wall_of[int(j)])]) - xi[k]
    stress = np.einsum("ki,kj->ij", force, branch) / REF["volume_used"]
    np.testing.assert_allclose(stress, REF["getStress_Vbox"], rtol=1e-10, atol=1e-12)
    fabric = gs.network.fabric(pack, kind="contact", walls=True).values[0]
    np.testing.assert_allclose(fabric, REF["fabricTensor"], atol=1e-9)
    n_bodies = pack.sizes["particle"] + len(WALL_BODY)
    assert 2 * pack.sizes["contact"] / n_bodies == pytest.approx(REF["avgNumInteractions"], rel=1e-15)


def test_walls_named_by_their_normals_carry_yades_wall_forces(pack):
    walls = gs.network.walls(pack)
    for name, body in WALL_BODY.items():
        on_wall = np.array(REF["wallForces"][str(body)])  # O.forces.f(wall): the particles' force on the wall
        exerted = [float(walls[f"force_{a}"].sel(wall=name).values[0]) for a in "xyz"]
        np.testing.assert_allclose(exerted, -on_wall, rtol=1e-9, atol=1e-15)
    assert int(walls.contacts.sel(wall="top").values[0]) == 0


def test_the_box_is_the_walls_and_every_sphere_a_grain(pack):
    """The fixture's five walls bound x, y and the bottom; its open top leaves z's upper bound unknown."""
    box = gs.dataset.snapshot_box(pack, 0)
    wall = {name: np.array(REF["wallPositions"][str(body)]) for name, body in WALL_BODY.items()}
    np.testing.assert_array_equal(box.lower, [wall["left"][0], wall["front"][1], wall["bottom"][2]])
    np.testing.assert_array_equal(box.upper[:2], [wall["right"][0], wall["back"][1]])
    assert np.isnan(box.upper[2]) and not box.periodic.any() and "plane boundaries" in pack.attrs["box_source"]
    assert set(pack.particle_role.values) == {"grain"} and pack.particle_role.size == REF["nSpheres"]
    with_material = gs.load(BASE + "-interactions.txt", source="yade", spheres=BASE + "-spheres-id_x_y_z_r_matId.txt")
    matid = np.loadtxt(BASE + "-spheres-id_x_y_z_r_matId.txt", comments="#")[:, 5]
    np.testing.assert_array_equal(with_material.particle_type.values, matid)  # textExt's matId
    assert "box_lower" not in with_material and "spheres only" in with_material.attrs["box_source"]  # no wall positions


@needs_vtk
@pytest.mark.parametrize("name, contacts", [("-intrs-00000000.vtk", 900), ("-cps-00000000.vtk", 900),
                                            ("-vtkrec-intrs.342000.vtp", 743)])
def test_vtk_files_agree_with_the_text_to_their_six_digits(pack, name, contacts):
    ds = gs.load(BASE + name)  # detected, and its spheres file found beside it by name
    assert ds.source == "yade" and ds.sizes["contact"] == contacts
    assert int(ds.timestep.values[0]) == (342000 if name.endswith(".vtp") else 0)
    key = {(int(i), int(j)): f for i, j, f in zip(pack.particle_i.values, pack.particle_j.values,
                                                   pack.normal_force.values)}
    expected = np.array([key[(int(i), int(j))] for i, j in zip(ds.particle_i.values, ds.particle_j.values)])
    np.testing.assert_allclose(ds.normal_force.values, expected, rtol=2e-5)
    np.testing.assert_allclose(np.sort(ds.radius.values), np.sort(pack.radius.values), rtol=1e-5)


@pytest.mark.parametrize("spheres, first_id", [("-spheres-id_x_y_z_r_matId.txt", None), ("-spheres-x_y_z_r.txt", 5)])
def test_textext_spheres_file(pack, spheres, first_id):
    ds = gs.load(BASE + "-interactions.txt", source="yade", spheres=BASE + spheres, first_id=first_id)
    np.testing.assert_array_equal(ds.particle_id.values, pack.particle_id.values)
    np.testing.assert_allclose(ds.radius.values, pack.radius.values, rtol=1e-5)
    np.testing.assert_array_equal(ds.particle_j.values, pack.particle_j.values)


def test_textext_without_ids_asks_for_first_id():
    with pytest.raises(gs.InputError, match="first_id"):
        gs.load(BASE + "-interactions.txt", source="yade", spheres=BASE + "-spheres-x_y_z_r.txt")


def test_detection_and_companion_by_name(pack):
    assert gs.sources.guess_source(BASE + "-interactions.txt").name == "yade"
    assert not gs.sources.get_source("yade").guess_can_open(BASE + "-bodies.txt")
    ds = gs.load(BASE + "-interactions.txt")
    np.testing.assert_array_equal(ds.normal_force.values, pack.normal_force.values)


def _copy_pair(tmp_path, stem):
    shutil.copy(BASE + "-interactions.txt", tmp_path / f"{stem}-interactions.txt")
    shutil.copy(BASE + "-bodies.txt", tmp_path / f"{stem}-bodies.txt")


def test_truncated_last_line_and_wrong_columns_are_refused(tmp_path):
    text = open(BASE + "-interactions.txt").read()
    (tmp_path / "cut-interactions.txt").write_text(text[: len(text) - 40])
    shutil.copy(BASE + "-bodies.txt", tmp_path / "cut-bodies.txt")
    with pytest.raises(gs.InputError, match=r"cut-interactions.txt:902: column \d+: \d+ columns, expected 15.*cut short"):
        gs.load(tmp_path / "cut-interactions.txt")
    lines = text.splitlines(keepends=True)
    lines[10] = lines[10].replace(" ", " 1.0 ", 1)
    (tmp_path / "wide-interactions.txt").write_text("".join(lines))
    shutil.copy(BASE + "-bodies.txt", tmp_path / "wide-bodies.txt")
    with pytest.raises(gs.InputError, match=r"wide-interactions.txt:11: column 16: 16 columns, expected 15"):
        gs.load(tmp_path / "wide-interactions.txt")
    lines = text.splitlines(keepends=True)
    lines[4] = lines[4].replace("0.0", "zero", 1)
    (tmp_path / "word-interactions.txt").write_text("".join(lines))
    shutil.copy(BASE + "-bodies.txt", tmp_path / "word-interactions-bodies.txt")
    with pytest.raises(gs.InputError, match=r"word-interactions.txt:5: column 'fn_x': 'zero' is not a finite number"):
        gs.load(tmp_path / "word-interactions.txt", bodies=tmp_path / "word-interactions-bodies.txt")


def test_an_iteration_beyond_64_bits_is_refused_with_its_line(tmp_path):
    # found by mutating files: the header's "iter" reached the dataset as a Python int (an error without the file)
    text = open(BASE + "-interactions.txt").read()
    assert text.startswith("# YADE 2023.02a static pack, yade_settled_s1; iter 342000 time")
    (tmp_path / "big-interactions.txt").write_text(text.replace("iter 342000", "iter 99999999999999999999", 1))
    shutil.copy(BASE + "-bodies.txt", tmp_path / "big-bodies.txt")
    with pytest.raises(gs.InputError, match=r"big-interactions.txt:1: iter 99999999999999999999 does not fit in 64"):
        gs.load(tmp_path / "big-interactions.txt")


def test_missing_bodies_and_unknown_body_are_refused(tmp_path):
    shutil.copy(BASE + "-interactions.txt", tmp_path / "alone-interactions.txt")
    with pytest.raises(gs.InputError, match="needs the bodies file"):
        gs.load(tmp_path / "alone-interactions.txt")
    bodies = [line for line in open(BASE + "-bodies.txt") if not line.startswith("397 ")]
    (tmp_path / "alone-bodies.txt").write_text("".join(bodies))
    with pytest.raises(gs.InputError, match=r"alone-interactions.txt:3: column 'id2': body 397 is not among"):
        gs.load(tmp_path / "alone-interactions.txt")


def test_an_interaction_listed_twice_is_refused_naming_both_lines(tmp_path):
    # YADE keeps one interaction per pair of bodies; a line written twice (or files run together) was read as two
    lines = open(BASE + "-interactions.txt").read().splitlines(keepends=True)
    id1, id2 = lines[9].split()[:2]
    lines.append(lines[9].replace(f"{id1} {id2} ", f"{id2} {id1} ", 1))  # the same pair, the other way round
    (tmp_path / "twice-interactions.txt").write_text("".join(lines))
    shutil.copy(BASE + "-bodies.txt", tmp_path / "twice-bodies.txt")
    with pytest.raises(gs.InputError, match=rf"twice-interactions.txt:{len(lines)}: the interaction of particles "
                                            rf"{id2} and {id1} is listed twice \(also at line 10\)"):
        gs.load(tmp_path / "twice-interactions.txt")


def test_a_series_with_bodies_files_of_other_steps_is_refused(tmp_path):
    for k in (1, 2):
        shutil.copy(BASE + "-interactions.txt", tmp_path / f"run{k}-interactions.txt")
    for k in (1, 3):
        shutil.copy(BASE + "-bodies.txt", tmp_path / f"run{k}-bodies.txt")
    with pytest.raises(gs.InputError, match=r"run3-bodies.txt: parameter 'bodies': is step 3, paired with "
                                            r"run2-interactions.txt of step 2"):
        gs.load(str(tmp_path / "run*-interactions.txt"), source="yade", bodies=str(tmp_path / "run*-bodies.txt"))
    shutil.move(tmp_path / "run3-bodies.txt", tmp_path / "run2-bodies.txt")
    ds = gs.load(str(tmp_path / "run*-interactions.txt"), source="yade", bodies=str(tmp_path / "run*-bodies.txt"))
    assert ds.sizes["snapshot"] == 2


@needs_vtk
def test_a_vtk_interaction_listed_twice_is_refused(tmp_path):
    import vtk
    reader = vtk.vtkXMLPolyDataReader()
    reader.SetFileName(BASE + "-vtkrec-intrs.342000.vtp")
    reader.Update()
    data = reader.GetOutput()
    cells = data.GetLines()
    first = vtk.vtkIdList()
    cells.GetCellAtId(0, first)
    cells.InsertNextCell(first)  # the first interaction again, with its cell data
    for k in range(data.GetCellData().GetNumberOfArrays()):
        array = data.GetCellData().GetArray(k)
        array.InsertNextTuple(array.GetTuple(0))
    writer = vtk.vtkXMLPolyDataWriter()
    writer.SetFileName(str(tmp_path / "r-intrs.342000.vtp"))
    writer.SetInputData(data)
    writer.Write()
    with pytest.raises(gs.InputError, match=r"r-intrs.342000.vtp: the interaction of particles \d+ and \d+ is listed "
                                            r"twice \(rows 0 and \d+\)"):
        gs.load(tmp_path / "r-intrs.342000.vtp", source="yade", spheres=BASE + "-vtkrec-spheres.342000.vtu")


@needs_vtk
def test_vtk_cut_short_is_refused(tmp_path):
    text = open(BASE + "-intrs-00000000.vtk").read()
    (tmp_path / "p-intrs-00000000.vtk").write_text(text[: len(text) // 2])
    shutil.copy(BASE + "-spheres-00000000.vtk", tmp_path / "p-spheres-00000000.vtk")
    with pytest.raises(gs.InputError, match="cut short"):
        gs.load(tmp_path / "p-intrs-00000000.vtk")
    text = open(BASE + "-vtkrec-intrs.342000.vtp").read()
    (tmp_path / "r-intrs.342000.vtp").write_text(text[: len(text) // 2])
    with pytest.raises(gs.InputError, match="cut short"):
        gs.load(tmp_path / "r-intrs.342000.vtp", source="yade", spheres=BASE + "-vtkrec-spheres.342000.vtu")


@needs_vtk
def test_vtk_cut_in_its_header_is_refused(tmp_path):
    """A legacy file cut before its DATASET (VTK then gives a bare vtkDataObject) is an InputError naming it."""
    text = open(BASE + "-intrs-00000000.vtk", "rb").read()
    path = tmp_path / "p-intrs-00000000.vtk"
    shutil.copy(BASE + "-spheres-00000000.vtk", tmp_path / "p-spheres-00000000.vtk")
    for cut in (0, 20, 40, 60, text.index(b"DATASET") + 3):
        path.write_bytes(text[:cut])
        with pytest.raises(gs.InputError) as error:
            gs.load(path, source="yade")
        assert str(path) in str(error.value) and "\n" not in str(error.value)


def test_without_vtk_the_error_says_what_to_install(monkeypatch):
    import builtins

    real_import = builtins.__import__

    def no_vtk(name, *args, **kwargs):
        if name == "vtk" or name.startswith("vtk."):
            raise ImportError("no vtk")
        return real_import(name, *args, **kwargs)

    monkeypatch.setattr(builtins, "__import__", no_vtk)
    with pytest.raises(gs.InputError, match=r"pip install 'granstat\[yade\]'"):
        gs.load(BASE + "-intrs-00000000.vtk")


def test_series_read_lazily_equals_eager(tmp_path, pack):
    for k in (1000, 2000, 10000):
        _copy_pair(tmp_path, f"s{k}")
    pattern = str(tmp_path / "s*-interactions.txt")
    eager = gs.load(pattern, source="yade", bodies=str(tmp_path / "s*-bodies.txt"))
    lazy = gs.load(pattern, source="yade", chunks="snapshot")
    assert lazy.normal_force.chunks is not None and len(lazy.normal_force.chunks[0]) == 3
    np.testing.assert_array_equal(eager.contact_count.values, [900] * 3)
    for name in ("normal_force", "particle_j", "branch_z", "force_x"):
        np.testing.assert_array_equal(lazy[name].values, eager[name].values)
    np.testing.assert_array_equal(eager.normal_force.values[:900], pack.normal_force.values)
    assert eager.x.dims == ("snapshot", "particle")


def test_a_lazy_series_refusal_names_the_interactions_file(tmp_path):
    """Found by the fuzzing tool (seed 251): a shear force scaled to -1e300 (its magnitude then overflows) in a series
    read lazily was refused when computed without the file; the frames are (interactions, bodies) pairs."""
    for k in (1000, 2000):
        _copy_pair(tmp_path, f"s{k}")
    bad = tmp_path / "s2000-interactions.txt"
    lines = bad.read_text().splitlines(keepends=True)
    words = lines[5].split()
    words[5] = "-1e300"  # fs_x
    lines[5] = " ".join(words) + "\n"
    bad.write_text("".join(lines))
    lazy = gs.load(str(tmp_path / "s*-interactions.txt"), source="yade", chunks="snapshot")
    with pytest.raises(gs.InputError, match=r"s2000-interactions.txt: parameter 'tangential_force'") as info:
        lazy.load()
    assert info.value.file == str(bad)


def test_tensile_policy(tmp_path):
    lines = open(BASE + "-interactions.txt").read().splitlines(keepends=True)
    p = lines[2].split()
    p[4] = repr(-float(p[4]))  # fn_z of a bottom-wall contact reversed: attractive
    lines[2] = " ".join(p) + "\n"
    (tmp_path / "t-interactions.txt").write_text("".join(lines))
    shutil.copy(BASE + "-bodies.txt", tmp_path / "t-bodies.txt")
    with pytest.raises(gs.InputError, match=r"t-interactions.txt:3: parameter 'tensile': 1 contact"):
        gs.load(tmp_path / "t-interactions.txt", tensile="raise")
    assert gs.load(tmp_path / "t-interactions.txt", tensile="drop").sizes["contact"] == 899
    clipped = gs.load(tmp_path / "t-interactions.txt")
    assert clipped.normal_force.values[0] == 0.0 and clipped.sizes["contact"] == 900


def test_check_source_when_the_contract_has_it():
    testing = pytest.importorskip("granstat.testing")
    for name in ("-interactions.txt", "-intrs-00000000.vtk", "-vtkrec-intrs.342000.vtp"):
        testing.check_source(gs.sources.get_source("yade"), BASE + name)


@pytest.mark.skipif(shutil.which("yade") is None, reason="YADE is not installed")
def test_live_session_equals_its_files_and_yades_numbers(tmp_path):
    """tools/yade_live_check.py runs in YADE: collect(O) and the text export of the same state agree, and
    reproduce YADE's getStress, fabricTensor, avgNumInteractions and wall forces (a box with a top wall, and a
    periodic cell whose pairs cross its boundaries)."""
    from granstat_yade.live import from_collected

    env = dict(os.environ, OUT=str(tmp_path / "c"), PLUGINS=str(ROOT / "plugins"))
    run = subprocess.run(["yade", "-j1", "-n", "-x", str(ROOT / "tools" / "yade_live_check.py")], env=env,
                         capture_output=True, text=True, timeout=120, cwd=tmp_path)
    assert run.returncode == 0, run.stdout[-2000:] + run.stderr[-2000:]
    state = json.loads((tmp_path / "c-walls.json").read_text())
    ref = state["reference"]
    live = from_collected(state)
    files = gs.load(tmp_path / "c-walls-interactions.txt")
    for name in ("normal_force", "particle_i", "particle_j", "branch_x", "force_z", "overlap"):
        np.testing.assert_array_equal(live[name].values, files[name].values)
    assert gs.dataset.WALL_IDS["top"] in live.particle_j.values and live.applied_load.values[0] > 0
    walls_by_name = {}
    walls = gs.network.walls(live)
    for body, position in ref["wallPositions"].items():
        on_wall = np.array(ref["wallForces"][body])
        rows = [k for k, j in enumerate(state["interactions"]["id1"]) if j == int(body)]
        if not rows:
            continue
        wall_id = int(live.particle_j.values[rows[0]])
        walls_by_name[wall_id] = body
        name = {v: k for k, v in gs.dataset.WALL_IDS.items()}[wall_id]
        exerted = [float(walls[f"force_{a}"].sel(wall=name).values[0]) for a in "xyz"]
        np.testing.assert_allclose(exerted, -on_wall, rtol=1e-9, atol=1e-12)
    force = np.column_stack([live.force_x, live.force_y, live.force_z])
    branch = np.column_stack([live.branch_x, live.branch_y, live.branch_z])
    rows = np.searchsorted(live.particle_id.values, live.particle_i.values)
    xi = np.column_stack([live.x, live.y, live.z])[rows]
    for k, j in enumerate(live.particle_j.values):
        if j < 0:
            branch[k] = np.array(ref["wallPositions"][walls_by_name[int(j)]]) - xi[k]
    np.testing.assert_allclose(np.einsum("ki,kj->ij", force, branch) / ref["volume"], ref["getStress"],
                               rtol=1e-9, atol=1e-9 * np.abs(ref["getStress"]).max())
    np.testing.assert_allclose(gs.network.fabric(live, walls=True).values[0], ref["fabricTensor"], atol=1e-12)
    assert 2 * live.sizes["contact"] / ref["nBodies"] == pytest.approx(ref["avgNumInteractions"])

    periodic = json.loads((tmp_path / "c-periodic.json").read_text())
    ds = from_collected(periodic)
    box = gs.dataset.snapshot_box(ds, 0)  # O.cell: periodic along x, y, z up to hSize's diagonal
    assert box.periodic.all() and "O.cell" in ds.attrs["box_source"]
    np.testing.assert_allclose(box.upper, np.diag(periodic["cell"]))
    assert "plane boundaries" in live.attrs["box_source"] and np.isfinite(gs.dataset.snapshot_box(live, 0).upper[2])
    assert any(any(s) for s in periodic["interactions"]["shift"])  # pairs across the boundaries
    yade = np.array(periodic["reference"]["getStress"])
    stress = gs.network.stress(ds, volume=periodic["reference"]["volume"]).values[0]
    # granstat's compression-positive virial sum of branch (x) force is minus YADE's force (x) branch, transposed
    np.testing.assert_allclose(stress, -yade.T, rtol=1e-9, atol=1e-9 * np.abs(yade).max())


def test_count_data_numbers_kernel_against_the_line_rule():
    """The one-pass count of a legacy VTK file's numbers equals the rule by lines, whole files and cut ones."""
    from granstat_yade._kernels import count_data_numbers

    for name in ("-intrs-00000000.vtk", "-cps-00000000.vtk", "-spheres-00000000.vtk"):
        data = (DATA / ("yade_settled_s1" + name)).read_bytes()
        for cut in (len(data), len(data) // 2 + 3, 60):
            lines = data[:cut].split(b"\n")[4:]
            numbers = sum(len(line.split()) for line in lines if line[:1] in b"-+.0123456789" and line[:1])
            last = 4 + max((k for k, line in enumerate(lines, start=1) if line.strip()), default=0)
            found, last_line = count_data_numbers(np.frombuffer(data[:cut], np.uint8), 4)
            assert (found, max(4, last_line)) == (numbers, last)


def test_count_data_numbers_kernel_on_random_texts():
    """The eight-bytes-a-step count equals the rule by lines on random texts: keyword and blank lines anywhere,
    lines across the kernel's eight-byte steps, tabs and CRs, a last line with or without its newline."""
    from granstat_yade._kernels import count_data_numbers

    rng = np.random.default_rng(23)
    pieces = [b"SCALARS id double 1", b"", b"  1.5 -2 3e-3 ", b"\t+.5\r", b"LOOKUP_TABLE default", b"-0 .1"]
    for trial in range(600):
        lines = [pieces[k] if k < len(pieces) else b" ".join(b"%r" % v for v in rng.normal(size=int(rng.integers(1, 5))))
                 for k in rng.integers(0, 9, int(rng.integers(0, 25)))]
        data = b"\n".join(lines) + (b"\n" if trial % 2 else b"")
        for header in (0, 1, 4):
            body = data.split(b"\n")[header:]
            numbers = sum(len(line.split()) for line in body if line[:1] and line[:1] in b"-+.0123456789")
            last = max((k for k, line in enumerate(data.split(b"\n"), start=1) if line.strip()), default=0)
            assert count_data_numbers(np.frombuffer(data, np.uint8), header) == (numbers, last)


def test_vectors_seen_in_the_table_equal_the_stacked_columns(tmp_path):
    """``_vector(view=True)`` is the table's rows seen as (m, 3) where the columns are consecutive, in order;
    the stacked copy otherwise (columns swapped, comment lines in the middle); the same numbers either way."""
    from granstat_yade.reader import _vector
    from granstat_yade.text import read_interactions

    lines = open(BASE + "-interactions.txt").read().splitlines(keepends=True)
    header = [line for line in lines if line.startswith("#")]
    rows = [line for line in lines if not line.startswith("#")]
    names = header[-1][1:].split()
    order = list(range(len(names)))
    order[9], order[10] = 10, 9  # cp_y and cp_z swapped
    swapped = tmp_path / "swapped-interactions.txt"
    swapped.write_text("".join(header[:-1]) + "# " + " ".join(names[k] for k in order) + "\n"
                       + "".join(" ".join(row.split()[k] for k in order) + "\n" for row in rows))
    middle = tmp_path / "middle-interactions.txt"
    middle.write_text("".join(header) + "".join(rows[:5]) + "# a comment\n" + "".join(rows[5:]))
    for path, views in ((BASE + "-interactions.txt", {"fn", "fs", "cp", "n"}), (str(swapped), {"fn", "fs", "n"}),
                        (str(middle), set())):
        table = read_interactions(path)
        for stem in ("fn", "fs", "cp", "n"):
            is_view = stem in views
            stacked = np.column_stack([table[f"{stem}_{axis}"] for axis in "xyz"])
            seen = _vector(table, stem, view=True)
            assert seen.shape == stacked.shape and seen.tobytes() == stacked.tobytes()
            assert np.shares_memory(seen, table[f"{stem}_x"]) == is_view, (path, stem)
