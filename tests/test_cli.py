import json
import os
import subprocess
import sys

import pytest

import granstat as gs
from granstat.cli import main, parse_options


def run(args):
    return subprocess.run([sys.executable, "-m", "granstat.cli", *args], capture_output=True, text=True)


def test_sources_lists_csv(capsys):
    assert main(["sources"]) == 0
    out = capsys.readouterr().out
    assert "csv" in out and "Tables of measured contact forces" in out


def test_convert_and_describe(experimental_csv, tmp_path, capsys):
    out_path = tmp_path / "forces.nc"
    code = main(["convert", str(experimental_csv), "--option", "units=kN", "--option", "run_column=run", "-o", str(out_path)])
    assert code == 0 and out_path.exists()
    ds = gs.load_dataset(out_path)
    assert ds.sizes["snapshot"] == 2
    capsys.readouterr()
    assert main(["describe", str(out_path), "--format", "json"]) == 0
    summary = json.loads(capsys.readouterr().out)
    assert summary["contacts"] == 80 and summary["source"] == "csv"
    assert summary["source_options"]["units"] == "kN"
    assert main(["describe", str(out_path)]) == 0
    text = capsys.readouterr().out
    assert "mean_force" in text and "snapshots:   2" in text


def test_bad_row_exits_2_with_line_and_no_output(tmp_path):
    bad = tmp_path / "bad.csv"
    bad.write_text("F\n1.0\n2.0\noops\n")
    out_path = tmp_path / "out.nc"
    result = run(["convert", str(bad), "-o", str(out_path)])
    assert result.returncode == 2
    assert "bad.csv:4" in result.stderr and "Traceback" not in result.stderr
    errors = [line for line in result.stderr.splitlines() if line.startswith("granstat convert: error:")]
    assert errors == [result.stderr.strip().splitlines()[-1]]
    assert not out_path.exists()


def test_unknown_option_and_source_exit_2(experimental_csv, tmp_path):
    result = run(["convert", str(experimental_csv), "--option", "nonsense=1", "-o", str(tmp_path / "o.nc")])
    assert result.returncode == 2 and "no option 'nonsense'" in result.stderr
    result = run(["describe", str(experimental_csv), "--source", "nope"])
    assert result.returncode == 2 and "unknown source 'nope'" in result.stderr
    result = run(["convert", str(experimental_csv), "--option", "novalue", "-o", str(tmp_path / "o.nc")])
    assert result.returncode == 2 and "KEY=VALUE" in result.stderr


@pytest.mark.parametrize("command", ["sources", "convert", "describe"])
def test_help(command):
    result = run([command, "--help"])
    assert result.returncode == 0 and "usage: granstat" in result.stdout


def test_parse_options():
    assert parse_options(["loads=0,490,2000", "material=steel", "seed=1", "flag=true", "x=[1, 2]"]) == {
        "loads": [0, 490, 2000], "material": "steel", "seed": 1, "flag": True, "x": [1, 2]}


def test_console_script_installed():
    from shutil import which

    exe = which("granstat") or os.path.join(os.path.dirname(sys.executable), "granstat")
    result = subprocess.run([exe, "--version"], capture_output=True, text=True)
    assert result.returncode == 0 and result.stdout.startswith("granstat ")
