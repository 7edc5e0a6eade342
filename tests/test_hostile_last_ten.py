"""The first audit's last ten: each a one-line refusal (exit 2) that says what is wrong, never a traceback,
never a silently wrong number."""

from __future__ import annotations

import gzip

import numpy as np
import pytest

import granstat as gs
from granstat.cli import main
from helpers import TESTS

GRANULAR = str(TESTS / "data" / "lammps" / "contacts.granular.dump.gz")
GRANULAR_OPTIONS = dict(pair_local="dist force fx fy fz p1 p2 p3 p4 p5 p6 p7 p8 p9 p10 p11 p12")


def refused(capsys, argv, *words):
    assert main(argv) == 2
    err = capsys.readouterr().err
    lines = err.strip().splitlines()
    assert len(lines) == 1 and "Traceback" not in err, err
    assert len(lines[0]) < 600, lines[0]
    for word in words:
        assert word in lines[0], lines[0]
    return lines[0]


def forces_csv(path, values):
    path.write_text("F\n" + "\n".join(str(v) for v in values) + "\n")
    return path


@pytest.mark.parametrize("rows, options", [
    ("measure,force\n1e308,1\n1.7e308,1\n1,2\n2,3\n", []),      # the mean of a level overflows
    ("measure,force\n-1.7e308,1\n0,2\n1.7e308,3\n", []),        # the span between levels overflows
    ("measure,force\n1,1e306\n2,1.7e306\n", ["--option", "units=kN"]),  # forces past the largest float in N
])
def test_a_calibration_that_overflows_is_named(tmp_path, capsys, rows, options):
    calibration = tmp_path / "cal.csv"
    calibration.write_text(rows)
    marks = tmp_path / "marks.csv"
    marks.write_text("mark\n1\n2\n")
    refused(capsys, ["describe", str(marks), "--option", f"calibration={calibration}", *options], str(calibration))


@pytest.mark.parametrize("argv", [
    ["fit", "{csv}", "--bins", "9" * 5000],
    ["fit", "{csv}", "--seed", "9" * 5000],
    ["fit", "{csv}", "--option", "force_column=" + "9" * 5000],
    ["fit", "{csv}", "--option", "comment=" + "-" + "9" * 5000],
    ["network", "{csv}", "--zmin", "9" * 5000],
])
def test_a_5000_digit_number_is_a_one_line_refusal(tmp_path, capsys, argv):
    csv = forces_csv(tmp_path / "f.csv", np.random.default_rng(0).gamma(2, 0.5, 50))
    refused(capsys, [a.format(csv=csv) for a in argv])


@pytest.mark.parametrize("header, factor", [("force (kN)", 1e3), ("F [mN]", 1e-3), ("force (N)", 1.0),
                                            ("force(kN)", 1e3)])
def test_a_unit_in_a_single_column_header_is_read(tmp_path, header, factor):
    path = tmp_path / "f.csv"
    path.write_text(f"{header}\n1.5\n2\n3\n")
    np.testing.assert_allclose(gs.load(path)["normal_force"].values, np.array([1.5, 2, 3]) * factor)


def _nan_dump(tmp_path, column):
    lines = gzip.open(GRANULAR, "rt").read().splitlines()
    index = next(i for i, line in enumerate(lines) if line.startswith("ITEM: ENTRIES"))
    fields = lines[index + 1].split()
    fields[column] = "nan"
    lines[index + 1] = " ".join(fields)
    path = tmp_path / "nan.dump"
    path.write_text("\n".join(lines) + "\n")
    return path, index + 2


@pytest.mark.parametrize("column", range(3, 20))
def test_a_nan_anywhere_in_a_lammps_dump_is_refused_with_its_line(tmp_path, column):
    path, line = _nan_dump(tmp_path, column)
    with pytest.raises(gs.InputError, match="non-finite") as caught:
        gs.load(path, source="lammps", **GRANULAR_OPTIONS)
    assert caught.value.line == line and caught.value.file == str(path)


@pytest.mark.parametrize("values, why", [([1.0, 2.0, 3.0, 4.0], "only 4 forces"),
                                         ([1.0] * 50, "are equal")])
@pytest.mark.parametrize("command", ["fit", "plot"])
def test_a_fit_where_every_row_failed_exits_2_and_says_why(tmp_path, capsys, values, why, command):
    csv = forces_csv(tmp_path / "f.csv", values)
    out = tmp_path / ("out.csv" if command == "fit" else "out.png")
    refused(capsys, [command, str(csv), "-o", str(out)], "nothing could be fitted", why)
    assert not out.exists()


def test_an_id_too_large_for_int64_is_named(tmp_path, capsys):
    path = tmp_path / "ids.csv"
    path.write_text("i,j,F\n1,2,1.0\n99999999999999999999999,3,2.0\n2,3,1.5\n")
    refused(capsys, ["describe", str(path), "--option", "particle_i_column=i", "--option", "particle_j_column=j"],
            "does not fit in a 64-bit integer")


def test_a_kn_conversion_that_overflows_is_named(tmp_path, capsys):
    path = tmp_path / "f.csv"
    path.write_text("force (kN)\n1e306\n2\n3\n")
    refused(capsys, ["describe", str(path)], "overflow when converted from kN to N")


@pytest.mark.parametrize("content", [b'{"load": ' + b"9" * 5000 + b"}", b'{"load": 1\xff}', b"{load = 1}"])
def test_a_json_sidecar_is_never_called_toml(tmp_path, capsys, content):
    csv = forces_csv(tmp_path / "f.csv", np.random.default_rng(0).gamma(2, 0.5, 50))
    (tmp_path / "f.csv.meta.json").write_bytes(content)
    line = refused(capsys, ["describe", str(csv)], "f.csv.meta.json")
    assert "TOML" not in line


def test_an_option_on_a_granstat_netcdf_file_says_so(tmp_path, capsys):
    csv = forces_csv(tmp_path / "f.csv", np.random.default_rng(0).gamma(2, 0.5, 50))
    nc = tmp_path / "f.nc"
    gs.save(gs.load(csv), nc)
    line = refused(capsys, ["fit", str(nc), "--option", "units=kN"], "netCDF dataset", "units")
    assert "no source recognises" not in line
