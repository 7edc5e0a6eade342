"""CSV, sidecar, calibration and scene readers: reading errors are one-line InputErrors naming the file."""

from __future__ import annotations

import gzip
import os
import shutil
import subprocess
import sys

import numpy as np
import pytest

import granstat as gs
from granstat.cli import main
from granstat.scene import read_scene


def forces_text(n=50, header="F"):
    values = np.random.default_rng(1).gamma(2.0, 0.5, n)
    return f"id,{header}\n" + "\n".join(f"{k},{x:.6f}" for k, x in enumerate(values)) + "\n", values


def test_a_unit_in_the_header_is_used(tmp_path):
    text, values = forces_text(header="force (kN)")
    (tmp_path / "f.csv").write_text(text)
    ds = gs.load(tmp_path / "f.csv")
    np.testing.assert_allclose(ds["normal_force"].values, np.round(values, 6) * 1e3)
    assert ds.attrs["force_units_in_file"] == "kN"
    (tmp_path / "g.csv").write_text(text.replace("(kN)", "[mN]"))
    np.testing.assert_allclose(gs.load(tmp_path / "g.csv")["normal_force"].values, np.round(values, 6) * 1e-3)


def test_units_option_against_the_header_warns_that_the_option_wins(tmp_path):
    text, values = forces_text(header="force (kN)")
    (tmp_path / "f.csv").write_text(text)
    with pytest.warns(gs.GranstatWarning, match=r"header says kN .* units='N' was given: the option wins"):
        ds = gs.load(tmp_path / "f.csv", units="N")
    np.testing.assert_allclose(ds["normal_force"].values, np.round(values, 6))


def test_the_unit_warning_names_the_line_that_reads(tmp_path):
    text, _ = forces_text(header="force (kN)")
    (tmp_path / "f.csv").write_text(text)
    source = gs.open_source("csv", tmp_path / "f.csv", units="N")
    with pytest.warns(gs.GranstatWarning, match="the option wins") as record:
        source.read()
    assert record[0].filename == __file__


@pytest.mark.parametrize("value", ["1.5", "nan", "inf", "-inf"])
def test_an_id_that_is_not_a_whole_number_is_refused_with_its_line(tmp_path, value):
    (tmp_path / "ids.csv").write_text(f"F,particle_i,particle_j\n1,1,2\n2,{value},3\n3,4,5\n")
    with pytest.raises(gs.InputError, match="is not a whole number") as info:
        gs.load(tmp_path / "ids.csv")
    assert info.value.line == 3 and info.value.column == "particle_i"
    ds = gs.load(tmp_path / "ids.csv", on_bad_row="skip")
    assert ds.attrs["skipped_lines"] == "3"
    np.testing.assert_array_equal(ds["particle_i"].values, [1, 4])


def test_an_unknown_unit_in_the_header_is_refused(tmp_path):
    text, _ = forces_text(header="force (dyn)")
    (tmp_path / "f.csv").write_text(text)
    with pytest.raises(gs.InputError, match="'dyn'") as info:
        gs.load(tmp_path / "f.csv")
    assert info.value.line == 1 and info.value.parameter == "units"


def test_an_empty_run_label_is_refused_with_its_line(tmp_path):
    (tmp_path / "r.csv").write_text("run,F\na,1\na,2\n,3\nb,4\n")
    with pytest.raises(gs.InputError, match="empty run label") as info:
        gs.load(tmp_path / "r.csv", run_column="run")
    assert info.value.line == 4 and info.value.column == "run"


@pytest.mark.parametrize("delimiter", ["", ",,", "ab"])
def test_a_delimiter_must_be_one_character(tmp_path, delimiter):
    (tmp_path / "f.csv").write_text("F\n1\n")
    with pytest.raises(gs.InputError) as info:
        gs.load(tmp_path / "f.csv", delimiter=delimiter)
    assert info.value.parameter == "delimiter"


def test_utf16_with_its_bom_is_read(tmp_path):
    text, values = forces_text()
    (tmp_path / "f.csv").write_text(text, encoding="utf-16")
    np.testing.assert_allclose(gs.load(tmp_path / "f.csv")["normal_force"].values, np.round(values, 6))


def broken_inputs(tmp_path):
    text, _ = forces_text(2000)
    good_gz = gzip.compress(text.encode())
    cases = {
        "latin1.csv": ("F;caf\xe9\n1;2\n".encode("latin-1"), "not UTF-8"),
        "plain.csv.gz": (text.encode(), "not a gzip file"),
        "cut.csv.gz": (good_gz[: len(good_gz) // 2], "ends early"),
        "long.csv": (("F,G\n1," + "x" * 200_000 + "\n").encode(), "malformed table line"),
    }
    paths = {}
    for name, (data, words) in cases.items():
        (tmp_path / name).write_bytes(data)
        paths[name] = (tmp_path / name, words)
    folder = tmp_path / "folder.csv"
    folder.mkdir()
    paths["folder.csv"] = (folder, "folder")
    return paths


def test_reading_errors_name_the_file(tmp_path):
    for name, (path, words) in broken_inputs(tmp_path).items():
        with pytest.raises(gs.InputError) as info:
            gs.load(path, source="csv", delimiter="," if name == "long.csv" else None)
        assert info.value.file == str(path), name
        assert words in str(info.value), (name, str(info.value))
        assert "\n" not in str(info.value)


def test_reading_errors_on_the_command_line_are_one_line(tmp_path, capsys):
    for name, (path, words) in broken_inputs(tmp_path).items():
        assert main(["describe", str(path), "--source", "csv"]) == 2, name
        err = capsys.readouterr().err.strip().splitlines()
        assert len(err) == 1 and str(path) in err[0] and words in err[0], (name, err)


def test_a_netcdf_file_given_to_the_csv_source(tmp_path):
    text, _ = forces_text()
    (tmp_path / "f.csv").write_text(text)
    gs.save(gs.load(tmp_path / "f.csv"), tmp_path / "f.nc")
    with pytest.raises(gs.InputError) as info:
        gs.load(tmp_path / "f.nc", source="csv")
    assert info.value.file == str(tmp_path / "f.nc")


def test_calibration_and_sidecar_reading_errors_name_their_file(tmp_path):
    (tmp_path / "marks.csv").write_text("area\n1.0\n2.0\n")
    calibration = tmp_path / "cal.csv"
    calibration.write_bytes("area,force\n1,0.5\n2,caf\xe9\n".encode("latin-1"))
    with pytest.raises(gs.InputError, match="not UTF-8") as info:
        gs.load(tmp_path / "marks.csv", calibration=calibration)
    assert info.value.file == str(calibration)
    (tmp_path / "f.csv").write_text("F\n1\n2\n")
    sidecar = tmp_path / "meta.toml"
    sidecar.mkdir()  # a folder where the metadata file should be
    with pytest.raises(gs.InputError, match="folder") as info:
        gs.load(tmp_path / "f.csv", metadata=sidecar)
    assert info.value.file == str(sidecar)
    sidecar.rmdir()
    sidecar.write_bytes('material = "caf\xe9"\n'.encode("latin-1"))
    with pytest.raises(gs.InputError, match="UTF-8") as info:
        gs.load(tmp_path / "f.csv", metadata=sidecar)
    assert info.value.file == str(sidecar)


def test_scene_reading_errors_name_the_scene(tmp_path):
    scene = tmp_path / "scene.toml"
    scene.write_bytes('[source]\nname = "caf\xe9"\n'.encode("latin-1"))
    with pytest.raises(gs.InputError, match="not UTF-8") as info:
        read_scene(scene)
    assert info.value.file == str(scene)
    folder = tmp_path / "folder.toml"
    folder.mkdir()
    with pytest.raises(gs.InputError, match="folder") as info:
        read_scene(folder)


def test_an_unreadable_file_is_one_line_even_as_root(tmp_path):
    setpriv = shutil.which("setpriv")
    prefix = []
    if os.geteuid() == 0:
        if setpriv is None or subprocess.run([setpriv, "--inh-caps=-all", "--bounding-set=-all", "true"]).returncode:
            pytest.skip("running as root and cannot drop CAP_DAC_OVERRIDE (no working setpriv)")
        prefix = [setpriv, "--inh-caps=-all", "--bounding-set=-all"]
    text, _ = forces_text()
    path = tmp_path / "secret.csv"
    path.write_text(text)
    path.chmod(0o000)
    try:
        result = subprocess.run([*prefix, sys.executable, "-m", "granstat.cli", "describe", str(path)],
                                capture_output=True, text=True, timeout=300)
    finally:
        path.chmod(0o644)
    lines = result.stderr.strip().splitlines()
    assert result.returncode == 2 and len(lines) == 1, result.stderr
    assert "permission denied" in lines[0] and str(path) in lines[0]


def test_warnings_do_not_add_lines_to_a_refusal(tmp_path, capsys):
    path = tmp_path / "f.csv"
    path.write_text("id,force (kN)\n1,2.0\n2,oops\n")  # a warning (units) comes before the refusal (line 3)
    assert main(["describe", str(path), "--option", "units=N"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "f.csv:3" in err[0]
    path.write_text("id,force (kN)\n1,2.0\n2,3.0\n")
    result = subprocess.run([sys.executable, "-m", "granstat.cli", "describe", str(path), "--option", "units=N"],
                            capture_output=True, text=True, timeout=300)
    err = result.stderr.strip().splitlines()
    assert result.returncode == 0 and len(err) == 1, result.stderr
    assert err[0].startswith("granstat describe: warning:") and "option wins" in err[0]
