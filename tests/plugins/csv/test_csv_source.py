import numpy as np
import pytest

import granstat as gs


def test_experimental_table(experimental_csv):
    ds = gs.load(experimental_csv, source="csv", force_column="F", units="kN", run_column="run")
    assert ds.sizes["snapshot"] == 2 and ds.sizes["contact"] == 80
    raw = np.loadtxt(experimental_csv, delimiter=",", skiprows=2, usecols=3)
    np.testing.assert_allclose(ds["normal_force"].values, raw * 1e3)
    assert ds.attrs["runs"] == "r1,r2"
    assert "contact_x" in ds and ds["contact_x"].attrs["units"] == "m"
    assert ds.attrs["source"] == "csv"


def test_guessed_source_and_default_column(experimental_csv):
    ds = gs.load(experimental_csv)  # .csv -> csv source, F found by name
    assert ds.sizes["contact"] == 80 and ds.attrs["force_column"] == "F"


@pytest.mark.parametrize(
    "body, line, message",
    [
        ("F\n1.0\n\n-2\n", 4, "negative"),
        ("F\n1.0\nabc\n", 3, "not a number"),
        ("F\n1.0\nnan\n", 3, "not finite"),
        ("F\n1.0\ninf\n", 3, "not finite"),
        ("a,F\n1,2\n1,\n", 3, "missing force"),
        ("a,F\n1,2\n# note\n1,2,3\n", 4, "expected 2 fields"),
    ],
)
def test_bad_rows_name_file_line_column(tmp_path, body, line, message):
    path = tmp_path / "bad.csv"
    path.write_text(body)
    with pytest.raises(gs.InputError, match=message) as info:
        gs.load(path, source="csv")
    assert info.value.line == line and info.value.file == str(path)
    assert f"bad.csv:{line}" in str(info.value)


def test_skip_bad_rows_is_counted(tmp_path):
    path = tmp_path / "bad.csv"
    path.write_text("F\n1.0\nabc\n2.0\n-1\n")
    ds = gs.load(path, source="csv", on_bad_row="skip")
    assert ds.sizes["contact"] == 2
    assert ds.attrs["skipped_rows"] == 2 and ds.attrs["skipped_lines"] == "3,5"


def test_units_and_delimiters(tmp_path):
    path = tmp_path / "f.tsv"
    path.write_text("id\tforce_lbf\n1\t2.0\n2\t4.0\n")
    ds = gs.load(path, units="lbf")
    np.testing.assert_allclose(ds["normal_force"], [2 * 4.4482216152605, 4 * 4.4482216152605])
    path = tmp_path / "ws.txt"
    path.write_text("# no header\n1.0 2.0\n3.0 4.0\n")
    ds = gs.load(path, source="csv", force_column=2, units="mN")
    np.testing.assert_allclose(ds["normal_force"], [2e-3, 4e-3])


def test_ids_and_tangential(tmp_path):
    path = tmp_path / "c.csv"
    path.write_text("particle_i,particle_j,normal_force,tangential_force\n1,2,3.0,0.5\n-1,2,4.0,0.1\n")
    ds = gs.load(path)
    assert ds["particle_i"].values.tolist() == [1, -1]
    assert ds.granstat.wall_mask(0).tolist() == [False, True]
    np.testing.assert_allclose(ds["tangential_force"], [0.5, 0.1])


@pytest.mark.parametrize(
    "options, message",
    [
        ({"units": "tons"}, "unknown force units"),
        ({"force_column": "G"}, "no column 'G'"),
        ({"force_column": 9}, "out of range"),
        ({"on_bad_row": "ignore"}, "on_bad_row"),
        ({"colour": 1}, "no option 'colour'"),
    ],
)
def test_bad_options(experimental_csv, options, message):
    with pytest.raises(gs.InputError, match=message):
        gs.load(experimental_csv, source="csv", **options)


def test_ambiguous_force_column(tmp_path):
    path = tmp_path / "two.csv"
    path.write_text("a,b\n1,2\n")
    with pytest.raises(gs.InputError, match="pass force_column"):
        gs.load(path)


def test_empty_and_comment_only(tmp_path):
    path = tmp_path / "empty.csv"
    path.write_text("# nothing\n\n")
    with pytest.raises(gs.InputError, match="no table"):
        gs.load(path)
    path.write_text("F\n")
    with pytest.raises(gs.InputError, match="no valid force rows"):
        gs.load(path)
