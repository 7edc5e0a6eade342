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


def test_simulate_arguments_come_from_the_sources_option_help(tmp_path, capsys):
    from granstat.cli import build_parser

    class Toy(gs.ForceSource):
        name = "toy"
        requires_path = False
        option_help = {"grains": "number of grains", "sizes": "grain sizes in m, comma separated",
                       "label": "a name", "dry": "no fluid"}

        def __init__(self, path=None, *, grains: int = 3, sizes: list[float] | None = None, label="a",
                     dry: bool = True, hidden: float = 1.0):
            super().__init__(path, grains=grains, sizes=sizes, label=label, dry=dry, hidden=hidden)

    assert Toy.option_types() == {"grains": int, "sizes": list[float], "label": str, "dry": bool,
                                  "hidden": float}
    parser = build_parser(simulator=Toy)
    args = parser.parse_args(["simulate", "--grains", "7", "--sizes", "0.001,0.002", "--dry", "false",
                              "-o", str(tmp_path / "t.nc")])
    assert (args.grains, args.sizes, args.dry, args.label) == (7, [0.001, 0.002], False, None)
    assert args.simulator_options == ("grains", "sizes", "label", "dry")
    with pytest.raises(SystemExit):
        parser.parse_args(["simulate", "--hidden", "2", "-o", "t.nc"])  # not declared: only --option
    capsys.readouterr()
    with pytest.raises(SystemExit):
        parser.parse_args(["simulate", "--help"])
    help_text = capsys.readouterr().out
    assert "--grains GRAINS" in help_text and "grain sizes in m, comma separated" in help_text
    assert "--hidden" not in help_text

    with pytest.raises(TypeError, match="option_help names missing"):
        class Bad(gs.ForceSource):
            option_help = {"grains": "number of grains", "missing": "?"}

            def __init__(self, path=None, *, grains: int = 3):
                super().__init__(path, grains=grains)


def test_simulate_help_lists_the_dem_options():
    dem = gs.sources.get_source("dem")
    result = run(["simulate", "--help"])
    assert result.returncode == 0
    text = " ".join(result.stdout.split())
    for name, help_text in dem.option_help.items():
        assert f"--{name.replace('_', '-')}" in text and " ".join(help_text.split()) in text, name
    assert {"material", "loads", "particles", "seed", "friction", "youngs_modulus", "relaxation"} <= set(dem.option_help)


def test_simulate_of_an_unknown_source_exits_2(tmp_path):
    result = run(["simulate", "--source", "nope", "--material", "steel", "-o", str(tmp_path / "o.nc")])
    assert result.returncode == 2 and "unknown source 'nope'" in result.stderr
    assert "Traceback" not in result.stderr and not (tmp_path / "o.nc").exists()
