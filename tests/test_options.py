"""A bad option is bad input: refused up front (Python, command line, scene), never a FAILED row."""

from __future__ import annotations

import os

import numpy as np
import pytest

import granstat as gs
from granstat.cli import main
from granstat.scene import read_scene


@pytest.fixture
def forces():
    return np.random.default_rng(0).gamma(2.0, 0.5, 300)


@pytest.mark.parametrize("bins", [0, -5, 2e9, 2.5, "30", True, None, [1.0, 0.5, 2.0], [0.1], [0.1, np.nan],
                                  [[0.1, 0.2]]])
def test_fit_refuses_bad_bins_before_any_fit(forces, bins, monkeypatch):
    from granstat.fitting import api

    monkeypatch.setattr(api, "_fit_one", lambda *a, **k: pytest.fail("a fit ran with bad bins"))
    with pytest.raises(gs.InputError) as info:
        gs.fit(forces, models="gaussian", bins=bins)
    assert info.value.parameter == "bins"


def test_decreasing_edges_name_the_edge(forces):
    with pytest.raises(gs.InputError, match="edge 2"):
        gs.fit(forces, models="gaussian", bins=[0.1, 0.5, 0.4, 2.0])


def test_good_bins_still_fit(forces):
    report = gs.fit(forces, models="gaussian", bins=np.geomspace(0.01, 10, 12))
    assert bool(report.table["success"].iloc[0])
    assert gs.fit(forces, models="gaussian", bins=12.0).attrs["bins"] == 12


@pytest.mark.parametrize("value", ["0", "-5"])
def test_cli_bins_refused_before_reading(tmp_path, capsys, value):
    missing = tmp_path / "never-read.csv"  # the option is checked first: the file is never opened
    out = tmp_path / "t.csv"
    assert main(["fit", str(missing), f"--bins={value}", "-o", str(out)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "bins" in err[0] and "never-read" not in err[0]
    assert not out.exists()


def test_plot_refuses_bad_dpi_and_bins(forces):
    report = gs.fit(forces, models="gaussian")
    for dpi in (0, 100000, "high", True):
        with pytest.raises(gs.InputError) as info:
            report.plot(dpi=dpi)
        assert info.value.parameter == "dpi"
    with pytest.raises(gs.InputError):
        report.plot(bins=0)


@pytest.mark.parametrize("dpi", ["1", "5", "9.9"])
def test_a_resolution_too_low_for_any_font_is_refused_in_one_line(tmp_path, dpi, capsys):
    """Below 6-8 dpi matplotlib's FreeType refused the fonts ("invalid ppem value"): a traceback, exit 1
    (found by tools/fuzz_cli.py, seed 41: granstat plot --dpi 1)."""
    (tmp_path / "run.csv").write_text("F\n" + "\n".join(str(v) for v in np.linspace(0.1, 3, 40)) + "\n")
    assert main(["plot", str(tmp_path / "run.csv"), "--dpi", dpi, "-q", "-o", str(tmp_path / "f.png")]) == 2
    err = capsys.readouterr().err
    assert "dpi must be between 10 and 2000" in err and err.count("\n") == 1
    assert not (tmp_path / "f.png").exists()
    assert main(["plot", str(tmp_path / "run.csv"), "--dpi", "10", "-q", "-o", str(tmp_path / "f.png")]) == 0


def write(path, text):
    path.write_text(text)
    return path


@pytest.mark.parametrize("extra, line, words", [
    ('[fit]\nmodels = "gaussian"\n[fit.options]\nbins = "thirty"\n', 7, ["bins"]),
    ('[fit]\nmodels = "gaussian"\n[fit.options]\nbins = [1.0, 0.5]\n', 7, ["increasing"]),
    ('[fit]\nmodels = "gaussian"\n[fit.options]\nbootstrap = -1\n', 7, ["bootstrap"]),
    ('[fit]\nmodels = "gaussian"\n[output]\ndpi = 100000\n', 7, ["dpi", "between"]),
])
def test_scene_options_are_refused_with_their_line(tmp_path, extra, line, words):
    (tmp_path / "run.csv").write_text("F\n1\n2\n3\n")
    path = write(tmp_path / "scene.toml", '[source]\nname = "csv"\npath = "run.csv"\n' + extra)
    with pytest.raises(gs.InputError) as info:
        read_scene(path)
    assert info.value.file == str(path) and info.value.line == line, str(info.value)
    for word in words:
        assert word in str(info.value)


def test_scene_output_dir_that_is_a_file_is_refused(tmp_path):
    (tmp_path / "run.csv").write_text("F\n1\n2\n3\n")
    (tmp_path / "results").write_text("not a folder")
    path = write(tmp_path / "scene.toml", '[source]\nname = "csv"\npath = "run.csv"\n[output]\ndir = "results"\n')
    with pytest.raises(gs.InputError, match="is a file") as info:
        read_scene(path)
    assert info.value.line == 5


def test_an_unreachable_scheduler_names_the_scene_line_and_leaves_no_folder(tmp_path):
    pytest.importorskip("distributed")
    from granstat.scene import run_scene

    (tmp_path / "run.csv").write_text("F\n1\n2\n3\n")
    path = write(tmp_path / "scene.toml", '[source]\nname = "csv"\npath = "run.csv"\n'
                 '[run]\nscheduler = "tcp://127.0.0.1:9"\n')  # port 9 (discard): nothing listens
    with pytest.raises(gs.InputError, match="cannot reach the dask scheduler") as info:
        run_scene(path, out=lambda text: None)
    assert info.value.file == str(path) and info.value.line == 5
    assert not (tmp_path / "results").exists()


@pytest.mark.parametrize("scheduler, words", [("inf", "missing port"), ("tcp://host", "missing port"),
                                               ("nope://host:1", "unknown scheme 'nope'"), (" ", "must be")])
def test_a_dry_run_refuses_a_scheduler_that_is_no_address(tmp_path, scheduler, words, capsys):
    """What the run refuses at once, its dry run refuses too (the dry run had said "would run")."""
    pytest.importorskip("distributed")
    (tmp_path / "run.csv").write_text("F\n1\n2\n3\n")
    write(tmp_path / "scene.toml", '[source]\nname = "csv"\npath = "run.csv"\n')
    for dry in (["--dry-run"], []):
        assert main(["run", str(tmp_path / "scene.toml"), "--scheduler", scheduler, *dry]) == 2
        err = capsys.readouterr().err
        assert err.startswith("granstat run: error: --scheduler: ") and words in err and err.count("\n") == 1
    assert not (tmp_path / "results").exists()


def test_a_dry_run_names_the_scene_line_of_a_bad_scheduler(tmp_path):
    pytest.importorskip("distributed")
    from granstat.scene import run_scene

    (tmp_path / "run.csv").write_text("F\n1\n2\n3\n")
    path = write(tmp_path / "scene.toml", '[source]\nname = "csv"\npath = "run.csv"\n'
                 '[run]\nscheduler = "10.0.0.5"\n')
    with pytest.raises(gs.InputError, match="run.scheduler: '10.0.0.5' is not a dask scheduler address") as info:
        run_scene(path, dry_run=True, out=lambda text: None)
    assert info.value.file == str(path) and info.value.line == 5


@pytest.mark.parametrize("scheduler", ["local", "tcp://127.0.0.1:9", "127.0.0.1:9", "inproc://here", "serial"])
def test_a_dry_run_takes_every_form_of_address_and_connects_to_none(tmp_path, scheduler):
    pytest.importorskip("distributed")
    from granstat.scene import run_scene

    (tmp_path / "run.csv").write_text("F\n1\n2\n3\n")
    path = write(tmp_path / "scene.toml", '[source]\nname = "csv"\npath = "run.csv"\n')
    lines = []
    summary = run_scene(path, scheduler=scheduler, dry_run=True, out=lines.append)
    assert summary.computed == [] and any(line.startswith("dry run:") for line in lines)
    assert not (tmp_path / "results").exists()


@pytest.mark.parametrize("name", [":Class", "module:", ".rel:Class"])
def test_a_plugin_source_path_without_a_module_is_refused(tmp_path, name):
    path = write(tmp_path / "scene.toml", f'[source]\nname = "{name}"\n')
    with pytest.raises(gs.InputError, match="package.module:Class") as info:
        read_scene(path)
    assert info.value.line == 2


@pytest.mark.parametrize("source, options", [
    ("lammps", {"pair_style": [0, 1]}), ("lammps", {"units": [0, 1]}), ("lammps", {"preset": [0, 1]}),
    ("lammps", {"atoms": 0}), ("lammps", {"atoms": [1e6, 1e6]}),
    ("csv", {"preset": [1, 2]}), ("csv", {"units": ["N"]}),
    ("yade", {"first_id": "abc"}), ("yade", {"first_id": float("nan")}), ("yade", {"first_id": [1]}),
])
def test_a_list_or_a_word_where_a_choice_or_a_number_goes_is_refused(tmp_path, source, options):
    """``--option units=0,1`` gives a list, which a lookup in a dict of choices turned into a TypeError
    ("unhashable type"), and ``first_id=abc`` a ValueError from int(): found by sweeping every reader option."""
    from helpers import ROOT

    data = os.path.join(ROOT, "tests", "data")
    if source == "lammps":
        path, extra = os.path.join(data, "lammps", "contacts.granular.dump.gz"), {"preset": "lammps-granular"}
        if "preset" in options:
            extra = {}
    elif source == "csv":
        (tmp_path / "f.csv").write_text("F\n1\n2\n")
        path, extra = str(tmp_path / "f.csv"), {}
    else:
        folder = os.path.join(data, "yade")
        path = os.path.join(folder, "yade_settled_s1-interactions.txt")
        extra = {"bodies": os.path.join(folder, "yade_settled_s1-bodies.txt")}
    with pytest.raises(gs.InputError) as info:
        gs.load(path, source=source, **{**extra, **options})
    assert info.value.parameter == next(iter(options))


@pytest.mark.parametrize("source, options", [
    ("deme", {"units": [0, 1]}), ("deme", {"walls": 0}), ("deme", {"walls": [1e6, 1e6]}),
    ("chrono", {"units": ["si"]}), ("chrono", {"radius": "abc"}), ("chrono", {"radius": [0, 1]}),
    ("pegs2", {"centers": 1e6}), ("pegs2", {"centers": [0, 1]}),
])
def test_a_number_or_a_list_where_a_word_a_mapping_or_a_file_goes_is_refused(tmp_path, source, options):
    """The same sweep: dict(0) and os.fspath(1e6) had been TypeErrors (walls=, centers=, units=)."""
    import sys

    from helpers import ROOT

    sys.path.insert(0, os.path.join(ROOT, "benchmarks"))
    from engines_read import make_chrono, make_deme, make_pegs2

    maker = {"deme": make_deme, "chrono": make_chrono, "pegs2": make_pegs2}[source]
    path, extra = maker(str(tmp_path), 0.01, np.random.default_rng(1))
    with pytest.raises(gs.InputError) as info:
        gs.load(path, **{**extra, **options})
    assert info.value.parameter == next(iter(options))
