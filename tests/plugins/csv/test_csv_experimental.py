"""The csv source's experimental extensions: marks + calibration, several runs, metadata, pooled P(f)."""

import json
import pathlib

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import granstat as gs
from granstat.stats import pooled_force_distribution

S1, S2 = np.sqrt(0.02), np.sqrt(0.08)  # std (ddof=1) of (-0.1, 0.1) and of (0.8, 1.2)


def write(path, text):
    path.write_text(text)
    return path


@pytest.fixture
def calibration(tmp_path):
    """Levels (mean measure, force): (0, 0 N) x2, (1, 1 N) x2, (2, 4 N) x1 -- the hand-computed PCHIP case."""
    return write(
        tmp_path / "cal.csv",
        "# single bead pressed at known loads\narea,force\n-0.1,0\n0.1,0\n0.8,1\n1.2,1\n2.0,4\n",
    )


def marks(tmp_path, name, rows, header="area,x,y"):
    return write(tmp_path / name, header + "\n" + "\n".join(rows) + "\n")


def test_pchip_conversion_against_hand_values(tmp_path, calibration):
    # PCHIP through (0,0), (1,1), (2,4): end slopes 0 and 4, inner slope 1.5 (weighted harmonic mean),
    # so F(0.5) = 0.5*1 - 0.125*1.5 = 0.3125 and F(1.5) = 0.5 + 0.125*1.5 + 0.5*4 - 0.125*4 = 2.1875.
    path = marks(tmp_path, "m.csv", ["0.5,0.01,0.02", "1.5,0.03,0.04", "1.0,0,0", "2.0,0,0", "0.0,0,0"])
    ds = gs.load(path, calibration=calibration)
    np.testing.assert_allclose(ds["normal_force"], [0.3125, 2.1875, 1.0, 4.0, 0.0], rtol=1e-12, atol=1e-15)
    np.testing.assert_array_equal(ds["mark_measure"], [0.5, 1.5, 1.0, 2.0, 0.0])
    assert ds.attrs["mark_column"] == "area" and ds.attrs["calibration_levels"] == 3
    np.testing.assert_array_equal(ds.attrs["calibration_repeats"], [2, 2, 1])
    np.testing.assert_allclose(ds["contact_x"][:2], [0.01, 0.03])
    assert "force_column" not in ds.attrs


def test_linear_calibration_is_reproduced_and_units_apply(tmp_path):
    cal = write(tmp_path / "lin.csv", "1,2\n2,4\n3,6\n")  # no header: measure, force in kN
    path = marks(tmp_path, "m.csv", ["1.5", "2.25"], header="darkness")
    ds = gs.load(path, calibration=cal, units="kN", mark_units="1")
    np.testing.assert_allclose(ds["normal_force"], [3000.0, 4500.0])
    assert "normal_force_uncertainty" not in ds
    assert ds.attrs["calibration_uncertainty"].startswith("unknown")


def test_repeated_points_are_averaged_and_give_the_uncertainty(tmp_path, calibration):
    path = marks(tmp_path, "m.csv", ["0.5,0,0", "1.5,0,0"])
    ds = gs.load(path, calibration=calibration)
    np.testing.assert_allclose(ds.attrs["calibration_measure"], [0.0, 1.0, 2.0], atol=1e-15)
    np.testing.assert_allclose(ds.attrs["calibration_measure_std"], [S1, S2, -1.0])
    # the two repeated levels pool with each other: s = sqrt((S1^2 + S2^2) / 2) at both, held beyond
    pooled = np.sqrt((S1**2 + S2**2) / 2)
    np.testing.assert_allclose(ds.attrs["calibration_measure_std_pooled"], [pooled, pooled, -1.0])
    # sigma_F = |dF/dm| s(m), from the Hermite basis dF/dm(0.5) = 1.125 and
    # dF/dm(1.5) = -1.5*1 - 0.25*1.5 + 1.5*4 - 0.25*4 = 3.125
    np.testing.assert_allclose(ds["normal_force_uncertainty"], [1.125 * pooled, 3.125 * pooled], rtol=1e-12)
    assert ds["normal_force_uncertainty"].attrs["units"] == "N"
    np.testing.assert_allclose(
        ds["normal_force_calibration_error"], [1.125 * pooled / np.sqrt(2), 3.125 * pooled / np.sqrt(2)], rtol=1e-12
    )


def test_uncertainty_pools_neighbours_and_interpolates(tmp_path):
    from granstat_csv.calibration import read_calibration

    # levels at m = 0, 1, 2, 3 (forces 0..3 N, a straight line: dF/dm = 1); stds a, b, c, d with n = 2
    a, b, c, d = 0.1, 0.2, 0.3, 0.4
    rows = [f"{m - s / np.sqrt(2):.17g},{m}\n{m + s / np.sqrt(2):.17g},{m}" for m, s in zip(range(4), (a, b, c, d))]
    cal = read_calibration(write(tmp_path / "cal.csv", "area,force\n" + "\n".join(rows) + "\n"))
    np.testing.assert_allclose(cal.measure_std, [a, b, c, d], rtol=1e-9)
    want = np.sqrt([(a**2 + b**2) / 2, (a**2 + b**2 + c**2) / 3, (b**2 + c**2 + d**2) / 3, (c**2 + d**2) / 2])
    np.testing.assert_allclose(cal.pooled_std, want, rtol=1e-9)
    np.testing.assert_allclose(cal.force_uncertainty([0.0, 1.5, 3.0]), [want[0], (want[1] + want[2]) / 2, want[3]],
                               rtol=1e-9)
    np.testing.assert_allclose(cal.force_at([0.25, 2.5]), [0.25, 2.5], rtol=1e-9)


def test_non_monotone_calibration_names_file_and_line(tmp_path):
    cal = write(tmp_path / "bad_cal.csv", "area,force\n1.0,1\n3.0,2\n# comment\n2.0,3\n")
    path = marks(tmp_path, "m.csv", ["1.5"], header="area")
    with pytest.raises(gs.InputError, match="not monotone") as info:
        gs.load(path, calibration=cal)
    assert info.value.file == str(cal) and info.value.line == 5
    assert "bad_cal.csv:5" in str(info.value)
    flat = write(tmp_path / "flat.csv", "area,force\n1.0,1\n1.0,2\n")
    with pytest.raises(gs.InputError, match="not monotone") as info:
        gs.load(path, calibration=flat)
    assert info.value.line == 3


def test_decreasing_calibration_is_monotone_too(tmp_path):
    cal = write(tmp_path / "brightness.csv", "brightness,force\n0.9,0\n0.5,1\n0.1,2\n")
    path = marks(tmp_path, "m.csv", ["0.7", "0.3"], header="brightness")
    ds = gs.load(path, calibration=cal, mark_column="brightness")
    np.testing.assert_allclose(ds["normal_force"], [0.5, 1.5])  # collinear points: PCHIP is the line


@pytest.mark.parametrize(
    "body, line, message",
    [
        ("area,force\n1,1\nx,2\n", 3, "not a number"),
        ("area,force\n1,1\n2,-1\n", 3, "negative"),
        ("area,force\n1,1\n2\n", 3, "at least 2 fields"),
        ("area,force\n1,1\n2,1\n", None, "at least 2 distinct forces"),
    ],
)
def test_bad_calibration_rows(tmp_path, body, line, message):
    cal = write(tmp_path / "cal.csv", body)
    path = marks(tmp_path, "m.csv", ["1.5"], header="area")
    with pytest.raises(gs.InputError, match=message) as info:
        gs.load(path, calibration=cal)
    assert info.value.file == str(cal) and info.value.line == line


def test_outside_range_is_an_error_naming_file_line_column(tmp_path, calibration):
    path = marks(tmp_path, "m.csv", ["0.5,0,0", "# a note", "2.5,0,0"])
    with pytest.raises(gs.InputError, match=r"outside the calibrated range \[0, 2\]") as info:
        gs.load(path, calibration=calibration)
    assert (info.value.file, info.value.line, info.value.column) == (str(path), 4, "area")
    assert "never extrapolated" in str(info.value)


def test_clip_counts_and_clips(tmp_path, calibration):
    path = marks(tmp_path, "m.csv", ["-0.5,0,0", "0.5,0,0", "2.5,0,0", "3.0,0,0"])
    ds = gs.load(path, calibration=calibration, outside_calibration="clip")
    np.testing.assert_allclose(ds["normal_force"], [0.0, 0.3125, 4.0, 4.0], atol=1e-15)
    assert (ds.attrs["clipped_marks"], ds.attrs["clipped_below"], ds.attrs["clipped_above"]) == (3, 1, 2)
    assert ds.attrs["clipped_lines"] == "2,4,5"
    np.testing.assert_array_equal(ds["mark_measure"], [0.0, 0.5, 2.0, 2.0])  # the clipped measures


def test_clip_with_nothing_outside_counts_zero(tmp_path, calibration):
    ds = gs.load(marks(tmp_path, "m.csv", ["0.5,0,0"]), calibration=calibration, outside_calibration="clip")
    assert ds.attrs["clipped_marks"] == 0 and ds.attrs["clipped_lines"] == ""


@pytest.mark.parametrize(
    "options, message",
    [
        ({"outside_calibration": "extrapolate"}, "outside_calibration"),
        ({"mark_column": "area"}, "needs a calibration"),
        ({"calibration": "missing.csv"}, "calibration file does not exist"),
        ({"calibration": "CAL", "force_column": "area"}, "not both"),
        ({"calibration": "CAL", "mark_column": "nope"}, "no column 'nope'"),
        ({"metadata": "missing.toml"}, "metadata file does not exist"),
        ({"metadata_columns": "material"}, "KEY=COLUMN"),
        ({"metadata_columns": "history=x"}, "reserved"),
    ],
)
def test_bad_mark_options(tmp_path, calibration, options, message):
    path = marks(tmp_path, "m.csv", ["0.5,0,0"])
    options = {k: (str(calibration) if v == "CAL" else v) for k, v in options.items()}
    with pytest.raises(gs.InputError, match=message):
        gs.load(path, **options)


def test_choosing_the_measure_and_refusing_a_mismatch(tmp_path, calibration):
    path = marks(tmp_path, "m.csv", ["0.5,0.9", "1.5,0.1"], header="area,darkness")
    ds = gs.load(path, calibration=calibration)  # picks 'area', the calibration's measure column
    np.testing.assert_allclose(ds["normal_force"], [0.3125, 2.1875])
    with pytest.raises(gs.InputError, match="is a darkness but the calibration"):
        gs.load(path, calibration=calibration, mark_column="darkness")
    dark = write(tmp_path / "dark_cal.csv", "darkness,force\n0,0\n1,1\n")
    ds = gs.load(path, calibration=dark, mark_column="darkness")
    np.testing.assert_allclose(ds["normal_force"], [0.9, 0.1])
    unnamed = write(tmp_path / "unnamed.csv", "0,0\n2,4\n")
    with pytest.raises(gs.InputError, match="pass mark_column"):
        gs.load(path, calibration=unnamed)


def test_runs_from_a_column_and_from_files(tmp_path, calibration):
    a = marks(tmp_path, "run_b.csv", ["0.5,0,0", "1.0,0,0"])
    b = marks(tmp_path, "run_a.csv", ["1.5,0,0"])
    ds = gs.load([a, b], calibration=calibration)  # list order is kept
    assert ds["contact_count"].values.tolist() == [2, 1]
    assert ds.attrs["runs"] == "run_b,run_a"
    assert json.loads(ds.attrs["input_files"]) == [str(a), str(b)]
    np.testing.assert_array_equal(ds.attrs["snapshot_file_index"], [0, 1])
    assert json.loads(ds.attrs["source_options"])["path"] == [str(a), str(b)]
    np.testing.assert_allclose(ds.granstat.normalized_forces(0), [0.3125, 1.0] / np.mean([0.3125, 1.0]))
    ds = gs.load(tmp_path / "run_*.csv", source="csv", calibration=calibration)  # glob: sorted by name
    assert ds.attrs["runs"] == "run_a,run_b" and ds["contact_count"].values.tolist() == [1, 2]
    both = marks(tmp_path, "two.csv", ["r1,0.5", "r2,1.0", "r1,1.5"], header="run,area")
    solo = marks(tmp_path, "solo.csv", ["x,1.0"], header="run,area")
    ds = gs.load([both, solo], calibration=calibration, run_column="run")
    assert ds.attrs["runs"] == "two/r1,two/r2,solo/x" and ds["contact_count"].values.tolist() == [2, 1, 1]
    with pytest.raises(gs.InputError, match="no column 'run'"):  # every file needs the run column
        gs.load([both, b], calibration=calibration, run_column="run")
    with pytest.raises(gs.InputError, match="no file matches"):
        gs.load(tmp_path / "nothing_*.csv", source="csv")
    with pytest.raises(gs.InputError, match="given twice"):
        gs.load([a, a], calibration=calibration)


def test_multiple_force_files_skipped_lines_name_the_file(tmp_path):
    a = write(tmp_path / "a.csv", "F\n1\nx\n2\n")
    b = write(tmp_path / "b.csv", "F\n3\n-1\n")
    ds = gs.load([a, b], on_bad_row="skip")
    assert ds.attrs["skipped_lines"] == "a.csv:3,b.csv:3" and ds.attrs["skipped_rows"] == 2
    assert ds.attrs["force_column"] == "F" and ds["contact_count"].values.tolist() == [2, 1]


def test_sidecar_metadata_toml_and_json(tmp_path, calibration):
    a = marks(tmp_path, "steel1.csv", ["0.5,0,0", "1.5,0,0"])
    b = marks(tmp_path, "steel2.csv", ["1.0,0,0"])
    write(tmp_path / "steel1.csv.meta.toml",
          'material = "steel"\nbead_diameter = "4.76 mm"\napplied_load = "0.8 kN"\ncontainer = "steel cylinder"\n'
          'operator = "A. B."\n')
    write(tmp_path / "steel2.csv.meta.json",
          json.dumps({"material": "steel", "bead_diameter": 0.00476, "applied_load": 700, "container": "steel cylinder"}))
    ds = gs.load([a, b], calibration=calibration)
    np.testing.assert_allclose(ds["applied_load"], [800.0, 700.0])
    np.testing.assert_allclose(ds["bead_diameter"], [0.00476, 0.00476])
    assert ds["bead_diameter"].attrs["units"] == "m"
    assert ds.attrs["material"] == "steel" and ds.attrs["container"] == "steel cylinder"
    assert ds.attrs["bead_diameter"] == pytest.approx(0.00476)
    assert json.loads(ds.attrs["operator_per_snapshot"]) == ["A. B.", None]
    assert len(json.loads(ds.attrs["metadata_files"])) == 2
    out = tmp_path / "marks.nc"
    gs.save(ds, out)
    back = gs.load_dataset(out)
    assert back.attrs["material"] == "steel"
    np.testing.assert_array_equal(back["normal_force_uncertainty"], ds["normal_force_uncertainty"])


@pytest.mark.parametrize("suffix, text", [(".meta.toml", 'material = "glass"\n'), (".meta.json", '{"material": "glass"}')])
def test_a_sidecar_saved_with_a_byte_order_mark_reads(tmp_path, suffix, text):
    """The csv source reads tables with the mark (spreadsheets save one); JSON refused it ("Unexpected UTF-8 BOM")."""
    table = write(tmp_path / "run.csv", "F\n1\n2\n")
    (tmp_path / ("run.csv" + suffix)).write_bytes(b"\xef\xbb\xbf" + text.encode())
    assert gs.load(table).attrs["material"] == "glass"


def test_metadata_option_per_run_tables_and_conflicts(tmp_path, calibration):
    path = marks(tmp_path, "runs.csv", ["r1,0.5", "r2,1.0", "r3,1.5"], header="run,area")
    meta = write(tmp_path / "exp.toml",
                 'material = "polypropylene"\napplied_load = 800\n[runs.r2]\napplied_load = 750\n'
                 '[runs.r3]\nmaterial = "steel"\n')
    ds = gs.load(path, calibration=calibration, run_column="run", metadata=meta)
    np.testing.assert_allclose(ds["applied_load"], [800.0, 750.0, 800.0])
    assert "material" not in ds.attrs
    assert json.loads(ds.attrs["material_per_snapshot"]) == ["polypropylene", "polypropylene", "steel"]
    write(tmp_path / "runs.csv.meta.toml", "applied_load = 900\n")  # the sidecar disagrees with metadata=
    with pytest.raises(gs.InputError, match="must agree"):
        gs.load(path, calibration=calibration, run_column="run", metadata=meta)
    write(tmp_path / "runs.csv.meta.toml", "[runs.r9]\napplied_load = 900\n")
    with pytest.raises(gs.InputError, match="run 'r9'.*no such run") as info:
        gs.load(path, calibration=calibration, run_column="run")
    assert info.value.file == str(tmp_path / "runs.csv.meta.toml")
    (tmp_path / "runs.csv.meta.toml").unlink()
    write(tmp_path / "exp.toml", "[runs.r7]\napplied_load = 900\n")  # metadata= names a run no table has
    with pytest.raises(gs.InputError, match=r"run 'r7', but no table has such a run \(runs: r1, r2, r3\)") as info:
        gs.load(path, calibration=calibration, run_column="run", metadata=meta)
    assert info.value.file == str(meta)


@pytest.mark.parametrize(
    "text, message",
    [
        ("bead_diameter = 4.76\n", "larger than 0.5 m"),
        ('bead_diameter = "4.76 furlongs"\n', "unknown units"),
        ("applied_load = -1\n", "negative"),
        ("material = 3\n", "must be a string"),
        ('source = "mine"\n', "reserved"),
        ("applied_load = \n", "not valid TOML"),
    ],
)
def test_bad_sidecar_values(tmp_path, text, message):
    path = write(tmp_path / "f.csv", "F\n1\n2\n")
    write(tmp_path / "f.csv.meta.toml", text)
    with pytest.raises(gs.InputError, match=message) as info:
        gs.load(path)
    assert info.value.file == str(tmp_path / "f.csv.meta.toml")


def test_metadata_columns(tmp_path):
    path = write(tmp_path / "f.csv",
                 "run,F,Mat,bead_diameter_mm,applied_load\na,1,glass,3.17,800\na,2,glass,3.17,800\nb,3,glass,3.17,500\n")
    ds = gs.load(path, run_column="run", metadata_columns="material=Mat")
    assert ds.attrs["material"] == "glass" and ds.attrs["bead_diameter"] == pytest.approx(0.00317)
    np.testing.assert_allclose(ds["applied_load"], [800.0, 500.0])
    np.testing.assert_allclose(ds["normal_force"], [1, 2, 3])
    path.write_text("run,F,material\na,1,glass\na,2,steel\n")
    with pytest.raises(gs.InputError, match="varies within run") as info:
        gs.load(path, run_column="run")
    assert (info.value.line, info.value.column) == (3, "material")
    write(tmp_path / "f.csv.meta.toml", 'material = "steel"\n')
    path.write_text("F,material\n1,glass\n")
    with pytest.raises(gs.InputError, match="must agree") as info:
        gs.load(path)
    assert info.value.line == 2


def _two_runs():
    return gs.from_snapshots(
        [{"normal_force": [1.0, 1.0, 2.0]}, {"normal_force": [1.0, 3.0]}, {"normal_force": [5.0, 5.0]}],
        source="test",
    )


def test_pooled_distribution_hand_computed():
    # run 0: f = (0.75, 0.75, 1.5); run 1: f = (0.5, 1.5); bins [0, 1), [1, 2]
    pooled = pooled_force_distribution(_two_runs(), snapshots=[0, 1], bins=[0.0, 1.0, 2.0], spacing="linear")
    np.testing.assert_allclose(pooled["run_density"], [[2 / 3, 1 / 3], [1 / 2, 1 / 2]])
    np.testing.assert_allclose(pooled["density"], [7 / 12, 5 / 12])
    np.testing.assert_allclose(pooled["density_std"], [(1 / 6) / np.sqrt(2)] * 2)
    np.testing.assert_allclose(pooled["density_error"], [1 / 12, 1 / 12])
    np.testing.assert_array_equal(pooled["count"], [3, 2])
    np.testing.assert_array_equal(pooled["run_count"], [[2, 1], [1, 1]])
    assert pooled["n_forces"].values.tolist() == [3, 2] and pooled.attrs["n_runs"] == 2
    np.testing.assert_allclose((pooled["density"] * pooled["width"]).sum(), 1.0)


def test_pooled_distribution_common_log_bins_and_single_run():
    ds = _two_runs()
    pooled = pooled_force_distribution(ds, bins=4)  # all three runs; run 2 is f = (1, 1)
    assert float(pooled["bin_left"][0]) == 0.5 and float(pooled["bin_right"][-1]) == 1.5
    assert pooled["run_count"].sum("bin").values.tolist() == [3, 2, 2]  # no value of any run left out
    one = pooled_force_distribution(ds, snapshots=1, bins=2)
    assert np.isnan(one["density_error"]).all() and one.attrs["n_runs"] == 1
    single = gs.force_distribution(ds.granstat.normalized_forces(1), bins=2)
    np.testing.assert_allclose(one["density"], single["density"])
    with pytest.raises(gs.InputError, match="twice"):
        pooled_force_distribution(ds, snapshots=[0, 0])
    with pytest.raises(gs.InputError, match="out of range"):
        pooled_force_distribution(ds, snapshots=[5])


def test_pooled_distribution_excludes_walls():
    ds = gs.from_snapshots(
        [{"normal_force": [1.0, 3.0, 100.0], "particle_i": [1, 2, -1], "particle_j": [2, 3, 3]},
         {"normal_force": [2.0, 2.0], "particle_i": [1, 2], "particle_j": [2, 3]}],
        source="test",
    )
    pooled = pooled_force_distribution(ds, bins=[0.0, 1.0, 2.0], spacing="linear", exclude_walls=True)
    np.testing.assert_array_equal(pooled["run_count"], [[1, 1], [0, 2]])


def test_cli_converts_a_glob_of_mark_files(tmp_path, calibration):
    from granstat.cli import main

    marks(tmp_path, "m1.csv", ["0.5,0,0"])
    marks(tmp_path, "m2.csv", ["1.5,0,0", "2.5,0,0"])
    out = tmp_path / "o.nc"
    code = main(["convert", str(tmp_path / "m*.csv"), "--source", "csv", "--option", f"calibration={calibration}",
                 "--option", "outside_calibration=clip", "-o", str(out)])
    assert code == 0
    ds = gs.load_dataset(out)
    assert ds.sizes["snapshot"] == 2 and ds.attrs["clipped_lines"] == "m2.csv:3"


DATA = gs.data.carbon_paper()


def test_shipped_synthetic_example_recovers_its_true_forces():
    ds = gs.load(str(DATA / "marks_run*.csv"), source="csv", calibration=DATA / "calibration_area.csv",
                 mark_units="mm2")
    assert ds.sizes["snapshot"] == 3 and ds.attrs["runs"] == "marks_run1,marks_run2,marks_run3"
    assert ds.attrs["synthetic"] == 1 and ds.attrs["material"] == "steel"
    assert ds.attrs["bead_diameter"] == pytest.approx(0.01)
    np.testing.assert_allclose(ds["applied_load"], 800.0)
    truth = gs.load(DATA / "true_forces.csv", run_column="run")
    np.testing.assert_array_equal(ds["contact_count"], truth["contact_count"])
    error = ds["normal_force"].values - truth["normal_force"].values
    # mark model: 6 % area scatter and F ~ A^(3/2), so about 9 % force scatter a mark
    assert 0.04 < np.median(np.abs(error) / truth["normal_force"].values) < 0.12
    # the reported uncertainty (one mark + curve) has roughly the right size
    pull = error / np.hypot(ds["normal_force_uncertainty"].values, ds["normal_force_calibration_error"].values)
    assert 0.45 < np.mean(np.abs(pull) < 1) < 0.85 and 0.75 < np.mean(np.abs(pull) < 2) < 0.99
    pooled = pooled_force_distribution(ds, bins=10)
    assert pooled.attrs["n_runs"] == 3 and int(pooled["count"].sum()) == ds.sizes["contact"]
    # darkness saturates and is blind to weak marks: only readable with clipping, which is counted
    with pytest.raises(gs.InputError, match="outside the calibrated range"):
        gs.load(str(DATA / "marks_run*.csv"), source="csv", calibration=DATA / "calibration_darkness.csv",
                mark_column="darkness")
    dark = gs.load(str(DATA / "marks_run*.csv"), source="csv", calibration=DATA / "calibration_darkness.csv",
                   mark_column="darkness", outside_calibration="clip")
    assert dark.attrs["clipped_marks"] == dark.attrs["clipped_below"] > 0


@settings(max_examples=25, deadline=None)
@given(
    steps=st.lists(st.floats(0.01, 10.0), min_size=2, max_size=8),
    force_steps=st.lists(st.floats(0.01, 10.0), min_size=8, max_size=8),
    decreasing=st.booleans(),
    probes=st.lists(st.floats(0.0, 1.0), min_size=1, max_size=10),
)
def test_calibration_property_exact_at_points_and_monotone(steps, force_steps, decreasing, probes):
    import tempfile

    from granstat_csv.calibration import read_calibration

    measure = np.cumsum([0.0, *steps])
    force = np.cumsum([0.0, *force_steps[: len(steps)]])
    if decreasing:
        measure = measure[::-1].copy()
    with tempfile.TemporaryDirectory() as folder:
        path = pathlib.Path(folder) / "cal.csv"
        path.write_text("m,F\n" + "".join(f"{m!r},{f!r}\n" for m, f in zip(measure.tolist(), force.tolist())))
        cal = read_calibration(path)
    np.testing.assert_allclose(cal.force_at(measure), force, rtol=1e-9, atol=1e-12)
    low, high = cal.measure_range
    inside = np.sort(low + (high - low) * np.asarray(probes))
    converted = cal.force_at(inside)
    assert np.all(np.isfinite(converted)) and np.all(converted >= -1e-12) and np.all(converted <= force.max() + 1e-9)
    step = np.diff(converted)
    assert np.all(step >= -1e-9) if not decreasing else np.all(step <= 1e-9)
    assert np.isnan(cal.force_at([low - 1.0, high + 1.0])).all()  # never extrapolated
