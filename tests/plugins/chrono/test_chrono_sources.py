"""The ``deme`` (DEM-Engine) and ``chrono`` (Chrono::GPU) sources.

DEM-Engine's only stored outputs are copied in tests/data/deme (BSD-3, NOTICE.md): the contact-history example
``example_cnt_pairs.csv`` (2022 column set) and a trimmed ``WriteSphereFile`` output.  No Chrono::GPU file exists
anywhere (SOURCES.md), so both formats are also tested on small files written here from the documented layouts
(``writeContactsAsCsv``, ``WriteContactInfoFile``, ``WriteParticleFile``), with forces made by a linear spring
law on known geometry, written to 6 significant digits as the engines' default streams do.
"""

from __future__ import annotations


import numpy as np
import pandas as pd
import pytest

import granstat as gs
from helpers import TESTS

DATA = TESTS / "data" / "deme"

#: three spheres on a floor (z = 0) against a side wall (x = 0): centres and radii (SI)
CENTRES = np.array([[0.0098, 0.02, 0.0099], [0.0296, 0.02, 0.0099], [0.0197, 0.02, 0.0268]])
RADII = np.array([0.01, 0.01, 0.0098])
K = 2.0e4  # N/m, the spring of the made-up law


def _g(x) -> str:
    return f"{x:g}"


def _deme_rows():
    """(type, geoA, geoB, force on A, contact point, outward normal of A) from the geometry."""
    rows = []
    for a, b in ((0, 1), (0, 2), (1, 2)):
        d = CENTRES[b] - CENTRES[a]
        dist = np.linalg.norm(d)
        n = d / dist
        overlap = RADII[a] + RADII[b] - dist
        point = CENTRES[a] + n * (RADII[a] - overlap / 2)
        tangent = np.cross(n, [0, 1, 0])
        rows.append(("SS", a, b, -K * overlap * n + 0.1 * K * overlap * tangent, point, n))
    for a, (entity, inward) in ((0, (0, np.array([0, 0, 1.0]))), (1, (0, np.array([0, 0, 1.0]))),
                                (0, (1, np.array([1.0, 0, 0])))):
        depth = RADII[a] - (CENTRES[a] @ inward)  # planes through the origin
        n = -inward
        point = CENTRES[a] + n * (RADII[a] - depth / 2)
        rows.append(("SA", a, entity, K * depth * inward, point, n))
    return rows


def _write_deme(path, rows, *, normals=False, owners=True):
    header = "contact_type" + (",A,B" if owners else "") + ",geoA,geoB,f_x,f_y,f_z,X,Y,Z" + \
             (",n_x,n_y,n_z" if normals else "") + ",delta_tan_x,delta_tan_y,delta_tan_z,delta_time"
    lines = [header]
    for kind, a, b, f, p, n in rows:
        fields = [kind] + ([str(a + 3), str(b + 3 if kind == "SS" else b)] if owners else []) + [str(a), str(b)]
        fields += [_g(v) for v in (*f, *p)] + ([_g(v) for v in n] if normals else []) + ["0", "0", "0", "0.25"]
        lines.append(",".join(fields))
    path.write_text("\n".join(lines) + "\n")


def _write_spheres(path):
    lines = ["X,Y,Z,r,absv"] + [",".join(_g(v) for v in (*c, r, 0.0)) for c, r in zip(CENTRES, RADII)]
    path.write_text("\n".join(lines) + "\n")


@pytest.fixture
def deme_files(tmp_path):
    _write_deme(tmp_path / "DEMdemo_contact_0003.csv", _deme_rows())
    _write_spheres(tmp_path / "DEMdemo_output_0003.csv")
    return tmp_path / "DEMdemo_contact_0003.csv", tmp_path / "DEMdemo_output_0003.csv"


def test_deme_default_columns_agree_with_the_law_that_made_them(deme_files):
    contacts, spheres = deme_files
    ds = gs.load(contacts, spheres=spheres)  # detected by its header, not taken for a generic CSV table
    assert ds.source == "deme" and int(ds.timestep.values[0]) == 3
    rows = _deme_rows()
    expected_fn = [np.dot(-f, n) for _, _, _, f, _, n in rows]
    np.testing.assert_allclose(ds.normal_force.values, expected_fn, rtol=2e-5)
    np.testing.assert_allclose(ds.tangential_force.values[:3], [0.1 * v for v in expected_fn[:3]], rtol=2e-4)
    np.testing.assert_array_equal(ds.particle_i.values, [1, 1, 2, 1, 2, 1])  # geoA + 1: granstat's ids are > 0
    walls = gs.dataset.WALL_IDS
    np.testing.assert_array_equal(ds.particle_j.values, [2, 3, 3, walls["bottom"], walls["bottom"], walls["left"]])
    np.testing.assert_allclose(ds.branch_x.values[:3], [CENTRES[b, 0] - CENTRES[a, 0] for a, b in
                                                         ((0, 1), (0, 2), (1, 2))], rtol=1e-5, atol=1e-9)
    np.testing.assert_allclose(ds.force_z.values, [f[2] for *_, f, _, _ in rows], rtol=1e-5, atol=1e-9)
    load = gs.network.walls(ds).normal_load.sel(wall="bottom").values[0]
    assert load == pytest.approx(sum(expected_fn[3:5]), rel=1e-5)
    assert ds.sizes["particle"] == 3 and ds.radius.values[2] == pytest.approx(0.0098)
    assert set(ds.particle_role.values) == {"grain"} and "particle_type" not in ds  # no family column
    assert "box_lower" not in ds and ds.attrs["box_source"].startswith("none")  # DEM-Engine writes no domain


def test_deme_family_column_is_the_particle_type(deme_files):
    contacts, spheres = deme_files
    lines = spheres.read_text().splitlines()
    spheres.write_text("\n".join([lines[0] + ",family"] + [f"{line},{k % 2}" for k, line in enumerate(lines[1:])])
                       + "\n")
    ds = gs.load(contacts, spheres=spheres)
    np.testing.assert_array_equal(ds.particle_type.values, [0, 1, 0])


def test_deme_table_read_by_pandas_gives_the_same_contacts(deme_files):
    # an empty owner field (the owners are not read where geoA/geoB are there): the table kernel refuses an
    # empty field and pandas reads the table; its read-only columns had failed the fused kernel, which writes
    # the forces into the columns it read (found by mutating files)
    contacts, spheres = deme_files
    _write_deme(contacts, _deme_rows()[:3])  # sphere pairs only: the fused kernel's table
    expected = gs.load(contacts, spheres=spheres)
    lines = contacts.read_text().splitlines()
    fields = lines[1].split(",")
    contacts.write_text("\n".join(lines[:1] + [",".join(fields[:1] + [""] + fields[2:])] + lines[2:]) + "\n")
    ds = gs.load(contacts, spheres=spheres)
    for name in ("normal_force", "force_x", "force_z", "branch_x", "particle_j"):
        np.testing.assert_array_equal(ds[name].values, expected[name].values)


def test_deme_normal_columns_and_no_owner_columns(tmp_path):
    _write_deme(tmp_path / "c.csv", _deme_rows(), normals=True, owners=False)
    ds = gs.load(tmp_path / "c.csv", source="deme")  # the normals alone are enough for the forces
    np.testing.assert_allclose(ds.normal_force.values, [np.dot(-f, n) for *_, f, _, n in _deme_rows()], rtol=2e-5)
    assert "branch_x" not in ds


def test_deme_stored_example_file(tmp_path):
    """DEM-Engine's own example (2022 columns, no owners, no normals): with a sphere file of ours placing
    sphere 0 on the plane and sphere 1 on top of it, the pair and the floor contact are compressive."""
    (tmp_path / "s.csv").write_text("X,Y,Z,r\n0,0,-8.0,2.0\n0,0,-4.0,2.0\n")
    ds = gs.load(DATA / "example_cnt_pairs.csv", spheres=tmp_path / "s.csv")
    np.testing.assert_array_equal(ds.normal_force.values, [853410.0, 1.70689e06])
    np.testing.assert_array_equal(ds.particle_j.values, [2, gs.dataset.WALL_IDS["bottom"]])
    with pytest.raises(gs.InputError, match="normal direction is unknown"):
        gs.load(DATA / "example_cnt_pairs.csv")
    sphere_file = DATA / "DEMdemo_output_0000.head300.csv"
    assert not gs.sources.get_source("deme").guess_can_open(sphere_file)


def test_deme_bad_input(tmp_path, deme_files):
    contacts, spheres = deme_files
    lines = contacts.read_text().splitlines()
    (tmp_path / "cut.csv").write_text("\n".join(lines[:-1] + [lines[-1][:20]]))
    with pytest.raises(gs.InputError, match=r"cut.csv:7: column \d+: \d+ columns, expected 15.*cut short"):
        gs.load(tmp_path / "cut.csv", spheres=spheres)
    (tmp_path / "kind.csv").write_text("\n".join(lines[:2] + [lines[2].replace("SS", "SX", 1)] + lines[3:]) + "\n")
    with pytest.raises(gs.InputError, match=r"kind.csv:3: column 'contact_type': unknown contact_type 'SX'"):
        gs.load(tmp_path / "kind.csv", spheres=spheres)
    (tmp_path / "two.csv").write_text("X,Y,Z,r\n0,0,0.0099,0.01\n0.0196,0,0.0099,0.01\n")
    with pytest.raises(gs.InputError, match=r"contact_0003.csv:3: column 'geoB': sphere 2 is not in the sphere file \(2 sp"):
        gs.load(contacts, spheres=tmp_path / "two.csv")
    with pytest.raises(gs.InputError, match="units must be one of"):
        gs.load(contacts, source="deme", units="imperial")


def test_deme_a_sphere_pair_listed_twice_is_refused_not_a_clump_by_owners(tmp_path, deme_files):
    contacts, spheres = deme_files
    rows = _deme_rows()
    _write_deme(tmp_path / "twice.csv", rows + rows[1:2])  # spheres 0 and 2 again, at line 8
    with pytest.raises(gs.InputError, match=r"twice.csv:8: the SS contact of sphere 0 with sphere 2 is listed twice "
                                            r"\(also at line 3\)"):
        gs.load(tmp_path / "twice.csv", source="deme", spheres=spheres)
    _write_deme(tmp_path / "plane.csv", rows + rows[3:4])  # sphere 0 on the floor (entity 0) again
    with pytest.raises(gs.InputError, match=r"plane.csv:8: the SA contact of sphere 0 with entity 0 is listed twice "
                                            r"\(also at line 5\)"):
        gs.load(tmp_path / "plane.csv", source="deme", spheres=spheres)
    # sphere 0 with the floor and with the side wall (entities 0 and 1), and with sphere 1: three contacts
    assert gs.load(tmp_path / "DEMdemo_contact_0003.csv", spheres=spheres).sizes["contact"] == len(rows)
    # by owners only (no geometry ids) two clumps may touch at several points: kept
    header = "contact_type,A,B,f_x,f_y,f_z,X,Y,Z,n_x,n_y,n_z\n"
    body = "".join(f"SS,0,1,{_g(-1e-3 * k)},0,0,0.02,0.02,{_g(0.01 * k)},1,0,0\n" for k in (1, 2))
    (tmp_path / "clumps.csv").write_text(header + body)
    assert gs.load(tmp_path / "clumps.csv", source="deme").sizes["contact"] == 2


def test_deme_sphere_files_of_other_steps_are_refused(tmp_path):
    # a series' contact files were paired with the sphere files in their order: step 2's contacts got step 3's spheres
    for k in (1, 2):
        _write_deme(tmp_path / f"DEMdemo_contact_{k:04d}.csv", _deme_rows())
    for k in (1, 3):
        _write_spheres(tmp_path / f"DEMdemo_output_{k:04d}.csv")
    with pytest.raises(gs.InputError, match=r"DEMdemo_output_0003.csv: parameter 'spheres': is step 3, paired with "
                                            r"DEMdemo_contact_0002.csv of step 2"):
        gs.load(str(tmp_path / "DEMdemo_contact_*.csv"), source="deme", spheres=str(tmp_path / "DEMdemo_output_*.csv"))


def test_deme_series_lazy_equals_eager(tmp_path):
    for k in (0, 5, 10):
        _write_deme(tmp_path / f"DEMdemo_contact_{k:04d}.csv", _deme_rows())
        _write_spheres(tmp_path / f"DEMdemo_output_{k:04d}.csv")
    eager = gs.load(str(tmp_path / "DEMdemo_contact_*.csv"), source="deme",
                    spheres=str(tmp_path / "DEMdemo_output_*.csv"))
    lazy = gs.load(str(tmp_path / "DEMdemo_contact_*.csv"), source="deme",
                   spheres=str(tmp_path / "DEMdemo_output_*.csv"), chunks="snapshot")
    np.testing.assert_array_equal(eager.timestep.values, [0, 5, 10])
    assert len(lazy.normal_force.chunks[0]) == 3
    for name in ("normal_force", "particle_j", "branch_z", "force_x"):
        np.testing.assert_array_equal(lazy[name].values, eager[name].values)


# ----------------------------------------------------------------------------------------- Chrono::GPU
def _write_chrono(path, *, rolling=True):
    """A contact file in CGS (cm, dyn) of the three spheres, as WriteContactInfoFile writes it."""
    cm = CENTRES * 100
    radius = 1.0  # Chrono::GPU: one radius (cm)
    rows = []
    for i, j in ((0, 1), (0, 2), (1, 2)):
        d = cm[i] - cm[j]
        dist = np.linalg.norm(d)
        n_mag = 2.0e6 * max(2 * radius - dist, 0.0) + 1.0e3  # dyn
        friction = 0.05 * n_mag * np.cross(d / dist, [0, 1, 0])
        rows.append([i, j, n_mag, *friction] + ([0.0, 0.0, 0.0] if rolling else []))
    header = "bi, bj, n_mag, fx, fy, fz" + (", mx, my, mz" if rolling else "")
    path.write_text(header + "\n" + "\n".join(", ".join(_g(v) for v in r) for r in rows) + "\n")
    return rows


def _write_particles(path):
    path.write_text("x,y,z,vx,vy,vz,absv\n" + "\n".join(",".join(_g(v) for v in (*c * 100, 0, 0, 0, 0))
                                                        for c in CENTRES) + "\n")


def test_chrono_contact_file_in_cgs(tmp_path):
    rows = _write_chrono(tmp_path / "contact000012.csv")
    _write_particles(tmp_path / "step000012.csv")
    ds = gs.load(tmp_path / "contact000012.csv", units="cgs", particles=tmp_path / "step000012.csv", radius=1.0)
    assert ds.source == "chrono" and int(ds.timestep.values[0]) == 12
    n_mag = np.array([float(_g(r[2])) for r in rows]) * 1e-5  # dyn -> N
    np.testing.assert_allclose(ds.normal_force.values, n_mag, rtol=1e-12)
    friction = np.array([[float(_g(v)) for v in r[3:6]] for r in rows]) * 1e-5
    np.testing.assert_allclose(ds.tangential_force.values, np.linalg.norm(friction, axis=1), rtol=1e-12)
    for k, (i, j) in enumerate(((0, 1), (0, 2), (1, 2))):  # the normal force on bi along p_bi - p_bj
        d = CENTRES[i] - CENTRES[j]
        force = np.array([ds.force_x.values[k], ds.force_y.values[k], ds.force_z.values[k]])
        np.testing.assert_allclose(force, n_mag[k] * d / np.linalg.norm(d) + friction[k], rtol=2e-5, atol=1e-12)
        np.testing.assert_allclose(ds.branch_z.values[k], -d[2], rtol=1e-5, atol=1e-9)
    np.testing.assert_allclose(ds.radius.values, 0.01)
    assert set(ds.particle_role.values) == {"grain"} and "box_lower" not in ds and "box" in ds.attrs["box_source"]
    plain = gs.load(tmp_path / "contact000012.csv", source="chrono", units="si")
    np.testing.assert_allclose(plain.normal_force.values, n_mag * 1e5)


def test_chrono_refusals(tmp_path):
    _write_chrono(tmp_path / "contact000001.csv", rolling=False)
    with pytest.raises(gs.InputError, match="carry no units"):
        gs.load(tmp_path / "contact000001.csv")
    _write_particles(tmp_path / "p.csv")
    with pytest.raises(gs.InputError, match="pass radius="):
        gs.load(tmp_path / "contact000001.csv", units="cgs", particles=tmp_path / "p.csv")
    text = (tmp_path / "contact000001.csv").read_text().splitlines()
    (tmp_path / "wide.csv").write_text("\n".join(text[:2] + [text[2] + ", 7"] + text[3:]) + "\n")
    with pytest.raises(gs.InputError, match=r"wide.csv:3: column 7: 7 columns, expected 6"):
        gs.load(tmp_path / "wide.csv", source="chrono", units="cgs")
    (tmp_path / "self.csv").write_text(text[0] + "\n2, 2, 1, 0, 0, 0\n")
    with pytest.raises(gs.InputError, match=r"self.csv:2: column 'bj': sphere 2 in contact with itself"):
        gs.load(tmp_path / "self.csv", source="chrono", units="cgs")
    for k in (5, 7):  # a series with particle files of other steps
        _write_chrono(tmp_path / f"series{k:06d}.csv", rolling=False)
        _write_particles(tmp_path / f"step{k + (k == 7):06d}.csv")
    with pytest.raises(gs.InputError, match=r"step000008.csv: parameter 'particles': is step 8, paired with "
                                            r"series000007.csv of step 7"):
        gs.load(str(tmp_path / "series*.csv"), source="chrono", units="cgs", particles=str(tmp_path / "step*.csv"),
                radius=1.0)
    (tmp_path / "twice.csv").write_text("\n".join(text + [text[1].replace("0, 1,", "1, 0,", 1)]) + "\n")
    with pytest.raises(gs.InputError, match=rf"twice.csv:{len(text) + 1}: the contact of particles 1 and 0 is listed "
                                            r"twice \(also at line 2\)"):
        gs.load(tmp_path / "twice.csv", source="chrono", units="cgs")


def test_check_source_when_the_contract_has_it(deme_files, tmp_path):
    testing = pytest.importorskip("granstat.testing")
    testing.check_source(gs.sources.get_source("deme"), str(deme_files[0]), spheres=str(deme_files[1]))
    _write_chrono(tmp_path / "contact000012.csv")
    _write_particles(tmp_path / "step000012.csv")
    testing.check_source(gs.sources.get_source("chrono"), str(tmp_path / "contact000012.csv"), units="cgs",
                         particles=str(tmp_path / "step000012.csv"), radius=1.0)


def test_a_domain_given_as_options_is_the_box(deme_files, tmp_path):
    contacts, spheres = deme_files
    ds = gs.load(contacts, spheres=spheres, box="0 0.04 0 0.04 0 nan", periodic="xy")
    box = gs.dataset.snapshot_box(ds, 0)
    np.testing.assert_array_equal(box.periodic, [True, True, False])
    np.testing.assert_array_equal(box.upper[:2], [0.04, 0.04])
    assert np.isnan(box.upper[2]) and "box= and periodic= options" in ds.attrs["box_source"]
    rows = _write_chrono(tmp_path / "contact000012.csv")
    cgs = gs.load(tmp_path / "contact000012.csv", units="cgs", box=[0, 10, 0, 10, 0, 20])  # cm -> m
    np.testing.assert_allclose(gs.dataset.snapshot_box(cgs, 0).upper, [0.1, 0.1, 0.2])
    assert len(rows) == cgs.sizes["contact"]
    for box, periodic, match in (([0, 1, 0, 1], "", "six"), ("0 1 0 1 0 x", "", "six"), ([1, 0, 0, 1, 0, 1], "",
                                 "not above"), ([0, 1, 0, 1, 0, np.nan], "z", "both of its bounds"),
                                 (None, "x", "need the box"), ([0, 1, 0, 1, 0, 1], "w", "among x, y, z")):
        with pytest.raises(gs.InputError, match=match):
            gs.load(contacts, spheres=spheres, box=box, periodic=periodic)


def test_deme_id_beyond_int64_is_refused(tmp_path, deme_files):
    contacts, spheres = deme_files
    lines = contacts.read_text().splitlines()
    fields = lines[2].split(",")
    fields[3] = "1e30"  # geoA: whole and positive, but no int64 (astype would wrap it to a negative id)
    (tmp_path / "huge.csv").write_text("\n".join(lines[:2] + [",".join(fields)] + lines[3:]) + "\n")
    for tensile in ("clip", "drop"):  # the one-pass kernel's path and the NumPy path
        with pytest.raises(gs.InputError, match=r"huge.csv:3: column 'geoA': .*1e\+30.* is not an id"):
            gs.load(tmp_path / "huge.csv", spheres=spheres, tensile=tensile)


def test_deme_one_pass_kernel_gives_the_numpy_paths_bits():
    from granstat_chrono import deme

    rng = np.random.default_rng(7)
    m, n_spheres = 3000, 300
    spheres = {"x": rng.uniform(0, 1, n_spheres), "y": rng.uniform(0, 1, n_spheres),
               "z": rng.uniform(0, 1, n_spheres), "radius": rng.uniform(0.01, 0.02, n_spheres)}
    kinds = pd.Categorical.from_codes(np.zeros(m, dtype=np.int8), categories=["SS"])
    table = {"contact_type": kinds, "geoA": rng.integers(0, n_spheres, m).astype(float),
             "geoB": rng.integers(0, n_spheres, m).astype(float),
             **{name: rng.normal(size=m) for name in ("f_x", "f_y", "f_z", "X", "Y", "Z")}}
    if not deme.fused_matches():  # this machine's einsum adds in another order: the reader keeps to NumPy
        pytest.skip("the one-pass kernel is not used here")
    for units in ("si", "cgs"):
        for tensile in ("clip", "drop"):
            fast_table = {k: (v.copy() if isinstance(v, np.ndarray) else v) for k, v in table.items()}
            slow_table = {k: (v.copy() if isinstance(v, np.ndarray) else v) for k, v in table.items()}
            with np.errstate(invalid="ignore", divide="ignore"):
                fast = deme.table_snapshot("t", fast_table, spheres, units=units, tensile=tensile, walls={}, fused=True)
                slow = deme.table_snapshot("t", slow_table, spheres, units=units, tensile=tensile, walls={},
                                           fused=False)
            assert list(fast) == list(slow)
            for name in fast:
                a, b = np.asarray(fast[name]), np.asarray(slow[name])
                assert a.dtype == b.dtype and a.tobytes() == b.tobytes(), name
