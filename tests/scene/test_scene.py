"""Scene files: validation with key and line, caching, dependent reruns, resume, sweeps on dask."""

from __future__ import annotations

import json
import os
import textwrap

import numpy as np
import pytest
import xarray as xr

import granstat as gs
from granstat.cli import main
from granstat.scene import read_scene, run_scene
from granstat.scene._toml import key_lines
from helpers import ChainSource, PowerCut, TESTS


class PlainSource(ChainSource):
    """The same packs, read in one piece (no iter_steps protocol)."""

    name = "plain"
    steps_option = None


CHAIN = "helpers:ChainSource"  # the fake resumable source the tests share (tests/helpers.py)
PLAIN = f"{__name__}:PlainSource"


def write(path, text):
    path.write_text(textwrap.dedent(text).lstrip())
    return path


def log_lines(path):
    return path.read_text().splitlines() if path.exists() else []


def computed(summary, prefix=""):
    return sorted(s for s in summary.computed if s.startswith(prefix))


def same_bits(a, b):
    """Every variable of two datasets equal bit for bit (values, dtypes, dims, attrs but timestamps)."""
    assert set(a.variables) == set(b.variables)
    for name in a.variables:
        va, vb = a[name].variable, b[name].variable
        assert va.dims == vb.dims and va.dtype == vb.dtype, name
        if va.dtype.kind in "OSU":
            assert list(va.values.ravel()) == list(vb.values.ravel()), name
        else:
            assert va.values.tobytes() == vb.values.tobytes(), name
        assert xr.core.utils.dict_equiv(va.attrs, vb.attrs), name
    strip = ("created", "history", "source_options")
    assert {k: v for k, v in a.attrs.items() if k not in strip} == {k: v for k, v in b.attrs.items() if k not in strip}


# -- the TOML line map ------------------------------------------------------------------------------


def test_key_lines_follow_tables_arrays_and_multiline_values():
    text = textwrap.dedent('''
        # comment
        title = "x"
        [source]
        name = "dem"
        loads = [
          0, 490,   # a comment with = sign
          2000,
        ]
        "quoted key" = 1
        dotted.key = 2
        notes = """
        fake = 3
        """
        [[source.case]]
        material = "steel"
        [[source.case]]
        material = 'elastomer'
        [fit]
        models = ["q", "mueth"]
        ''')
    lines = key_lines(text)
    assert lines[("title",)] == 3
    assert lines[("source",)] == 4
    assert lines[("source", "loads")] == 6
    assert lines[("source", "quoted key")] == 10
    assert lines[("source", "dotted", "key")] == 11
    assert ("source", "fake") not in lines and ("fake",) not in lines
    assert lines[("source", "case", 0, "material")] == 16
    assert lines[("source", "case", 1, "material")] == 18
    assert lines[("fit", "models")] == 20


# -- validation up front ------------------------------------------------------------------------------


@pytest.fixture
def csv_runs(tmp_path):
    paths = []
    for seed in (1, 2, 3):
        rng = np.random.default_rng(seed)
        path = tmp_path / f"run{seed}.csv"
        path.write_text("F\n" + "\n".join(f"{x:.6f}" for x in rng.gamma(2.0, 0.5, 150)) + "\n")
        paths.append(path)
    return paths


BAD_SCENES = [
    # (scene text, line, words the message must hold)
    ('[source]\nname = "csv"\npath = "run1.csv"\n[outputs]\ndir = "x"\n', 4, ["outputs", "unknown table"]),
    ('[source]\nname = "csv"\npath = "run1.csv"\nforce_colum = "F"\n', 4, ["source.force_colum", "force_column"]),
    ('[source]\nname = "csv"\npath = "missing.csv"\n', 3, ["source.path", "no such file"]),
    ('[source]\nname = "csvv"\n', 2, ["source.name", "unknown source", "csv"]),
    ('[source]\npath = "run1.csv"\n', 1, ["missing key 'name'"]),
    ('[source]\nname = "csv"\npath = "run1.csv"\nunits = "furlong"\n', 4, ["source.units", "furlong"]),
    (f'[source]\nname = "{CHAIN}"\nseed = [1, 2]\ncontacts = [10, 20, 30]\n[sweep]\nmode = "zip"\n', 4,
     ["zip", "contacts has 3", "seed has 2"]),
    (f'[source]\nname = "{CHAIN}"\nseed = [1, -2]\n', 3, ["source.seed", "non-negative"]),
    (f'[source]\nname = "{CHAIN}"\n\n[[source.case]]\nseed = 1\n[[source.case]]\nseed = -4\n', 7,
     ["source.case[1].seed", "non-negative"]),
    ('[source]\nname = "csv"\npath = "run1.csv"\n[fit]\nmethod = "chi-by-eye"\n', 5, ["fit.method", "mle", "binned"]),
    ('[source]\nname = "csv"\npath = "run1.csv"\n[fit]\nmodel = "q"\n', 5, ["fit.model", "unknown key", "models"]),
    ('[source]\nname = "csv"\npath = "run1.csv"\n[output]\nfigures = true\n', 5, ["output.figures", "[fit]"]),
    ('[source]\nname = "csv"\npath = "run1.csv"\n[fit]\n[output]\nfigures = "jpg"\n', 6, ["output.figures", "pdf"]),
    ('[source]\nname = "csv"\npath = "run1.csv"\n[fit]\n[output.figures]\nformat = "tiff"\n', 6,
     ["output.figures.format", "png, pdf, svg"]),
    ('[source]\nname = "csv"\npath = "run1.csv"\n[fit]\n[output.figures]\nformat = "pdf"\nstyle = "glossy"\n', 7,
     ["output.figures.style", "unknown style 'glossy'", "paper"]),
    ('[source]\nname = "csv"\npath = "run1.csv"\n[fit]\n[output.figures]\nstyle = "none.mplstyle"\n', 6,
     ["output.figures.style", "no such style file"]),
    ('[source]\nname = "csv"\npath = "run1.csv"\n[fit]\n[output.figures]\ncolour = "red"\n', 6,
     ["output.figures.colour", "unknown key", "format, style"]),
    ('[source]\nname = "csv"\npath = "run1.csv"\n[fit]\n[output]\nfigures = { format = "pdf", style = 3 }\n', 6,
     ["output.figures.style", "style name"]),
    ('[source]\nname = "csv"\npath = "run1.csv"\n[run]\nworkers = 0\n', 5, ["run.workers", "at least 1"]),
    ('[source]\nname = "csv"\npath = "run1.csv"\n[run]\nprocesses = "yes"\n', 5, ["run.processes", "true or false"]),
    ('[source]\nname = "csv"\npath = "run1.csv"\n[sweep]\nscheduler = "local"\n[run]\nscheduler = "local"\n', 5,
     ["sweep.scheduler", "both"]),
    ('[source]\nname = "csv"\npath = "run1.csv"\nunits = "N\n', 4, ["not valid TOML"]),
]


@pytest.mark.parametrize("text, line, words", BAD_SCENES)
def test_bad_scene_names_key_and_line(tmp_path, csv_runs, text, line, words):
    path = tmp_path / "scene.toml"
    path.write_text(text)
    with pytest.raises(gs.InputError) as info:
        read_scene(path)
    error = info.value
    assert error.file == str(path)
    assert error.line == line, str(error)
    for word in words:
        assert word in str(error), (word, str(error))
    assert str(error).startswith(f"{path}:{line}:")


def test_a_scene_saved_with_a_byte_order_mark_reads_and_keeps_its_lines(tmp_path, csv_runs):
    """tomllib alone reads the mark some Windows editors save as an 'Invalid statement' at line 1."""
    text = '[source]\nname = "csv"\npath = "run1.csv"\n[fit]\nmethod = "chi-by-eye"\n'
    path = tmp_path / "scene.toml"
    path.write_bytes(b"\xef\xbb\xbf" + text.encode())
    with pytest.raises(gs.InputError, match=r"scene.toml:5: .*fit.method") as info:
        read_scene(path)  # past the mark, to the scene's own error on its own line
    assert "not valid TOML" not in str(info.value)
    path.write_bytes(b"\xef\xbb\xbf" + text.replace("chi-by-eye", "mle").encode())
    assert read_scene(path).fit.method == "mle"


def test_unknown_model_is_refused_with_its_line(tmp_path, csv_runs):
    path = write(tmp_path / "scene.toml", '''
        [source]
        name = "csv"
        path = "run1.csv"

        [fit]
        method = "mle"
        models = ["gaussian", "no-such-model"]
        ''')
    with pytest.raises(gs.InputError, match="no-such-model") as info:
        read_scene(path)
    assert info.value.line == 7


def test_cli_bad_scene_exits_2_with_line(tmp_path, csv_runs, capsys):
    path = write(tmp_path / "scene.toml", '[source]\nname = "csv"\npath = "run1.csv"\ndelimiter = 3\n')
    assert main(["run", str(path)]) == 2
    err = capsys.readouterr().err
    assert f"{path}:4:" in err and "delimiter" in err and "Traceback" not in err
    assert not (tmp_path / "results").exists()


def test_sweep_members_labels_and_coordinates(tmp_path):
    path = write(tmp_path / "scene.toml", f'''
        [source]
        name = "{CHAIN}"
        seed = [1, 2]
        loads = [0, 1, 2]

        [[source.case]]
        label = "soft"
        contacts = 50

        [[source.case]]
        label = "hard"
        contacts = 80
        loads = [[0, 3], [0, 4]]
        ''')
    scene = read_scene(path)
    labels = [m.label for m in scene.members]
    assert labels == ["soft_seed-1", "soft_seed-2", "hard_seed-1_loads-0-3", "hard_seed-1_loads-0-4",
                      "hard_seed-2_loads-0-3", "hard_seed-2_loads-0-4"]
    hard = [m for m in scene.members if m.coords["case"] == "hard"]
    assert sorted((m.options["seed"], tuple(m.options["loads"])) for m in hard) == [
        (1, (0, 3)), (1, (0, 4)), (2, (0, 3)), (2, (0, 4))]
    assert all(m.options["loads"] == [0, 1, 2] for m in scene.members if m.coords["case"] == "soft")
    assert len({m.label for m in scene.members}) == len(scene.members) == 6
    assert scene.swept[:2] == ["case", "contacts"] and "seed" in scene.swept


# -- caching and dependent reruns --------------------------------------------------------------------


def test_second_run_does_nothing_and_says_up_to_date(tmp_path, csv_runs, capsys):
    path = write(tmp_path / "scene.toml", '''
        [source]
        name = "csv"
        path = ["run1.csv", "run2.csv", "run3.csv"]

        [run]
        scheduler = "serial"
        ''')
    assert main(["run", str(path)]) == 0
    first = capsys.readouterr().out
    assert first.count("computed  ") == 4 and "done: 4 step(s) computed, 0 skipped" in first
    results = tmp_path / "results"
    ds = gs.load_dataset(results / "dataset.nc")
    assert list(ds["path"].values) == ["run1.csv", "run2.csv", "run3.csv"]
    assert ds.sizes["snapshot"] == 3 and ds.sizes["contact"] == 450
    stamps = {p: p.stat().st_mtime_ns for p in results.rglob("*") if p.is_file()}

    lazy = gs.scene.open_results(path)  # dask-backed, read on demand
    assert lazy["normal_force"].chunks is not None
    assert lazy["normal_force"].values.tobytes() == ds["normal_force"].values.tobytes()
    lazy.close()

    assert main(["run", str(path)]) == 0
    second = capsys.readouterr().out
    assert "up to date" in second and "computed" not in second
    assert second.count("skipped   ") == 4
    assert {p: p.stat().st_mtime_ns for p in results.rglob("*") if p.is_file()} == stamps

    # an input file edited: its member and the combined dataset rerun, nothing else
    csv_runs[1].write_text("F\n1.0\n2.0\n3.0\n")
    summary = run_scene(path, out=lambda text: None)
    assert sorted(summary.computed) == ["dataset", "source/run2"]
    # an output deleted: exactly that step reruns
    os.unlink(results / "data" / "run3.nc")
    summary = run_scene(path, out=lambda text: None)
    assert summary.computed == ["source/run3"]


def chain_scene(tmp_path, *, loads_a="[0, 1, 2]", seeds="[1, 2]", source=CHAIN, extra=""):
    log = tmp_path / "calls.log"
    marker = tmp_path / "power-cut"
    text = f'''
        [source]
        name = "{source}"
        seed = {seeds}
        contacts = 200
        log = "{log}"
        fail_at = 2
        fail_marker = "{marker}"

        [[source.case]]
        label = "a"
        loads = {loads_a}

        [[source.case]]
        label = "b"
        loads = [0, 5]

        [run]
        scheduler = "serial"
        {extra}
        '''
    return write(tmp_path / "scene.toml", text), log, marker


def test_editing_one_load_reruns_exactly_its_dependent_steps(tmp_path):
    path, log, _ = chain_scene(tmp_path)
    first = run_scene(path, out=lambda text: None)
    assert len(first.computed) == 2 * 3 + 2 * 2 + 4 + 1 and not first.skipped
    assert len(log_lines(log)) == 10
    log.unlink()

    path, log, _ = chain_scene(tmp_path, loads_a="[0, 1, 2.5]")  # the last load of case a edited
    second = run_scene(path, out=lambda text: None)
    assert sorted(second.computed) == [
        "dataset", "source/a_seed-1", "source/a_seed-1/step-2", "source/a_seed-2", "source/a_seed-2/step-2"]
    assert sorted(log_lines(log)) == ["seed=1 step=2", "seed=2 step=2"]
    ds = gs.load_dataset(tmp_path / "results" / "dataset.nc")
    a1 = gs.scene.select(ds, member="a_seed-1")
    assert list(a1["applied_load"].values) == [0.0, 1.0, 2.5]
    gs.validate(a1)
    assert a1.granstat.normal_forces(2).tobytes() == gs.load_dataset(
        tmp_path / "results" / "data" / "a_seed-1.nc").granstat.normal_forces(2).tobytes()
    both = gs.scene.select(ds, case="a", member_snapshot=[0, 2])
    assert both.sizes["snapshot"] == 4 and list(both["seed"].values) == [1, 1, 2, 2]
    assert set(ds["case"].values) == {"a", "b"} and sorted(set(ds["seed"].values.tolist())) == [1, 2]

    path, log, _ = chain_scene(tmp_path, loads_a="[0, 1, 2.5]", seeds="[1, 2, 3]")  # a seed added
    third = run_scene(path, out=lambda text: None)
    assert sorted(third.computed) == ["dataset"] + sorted(
        [f"source/a_seed-3/step-{k}" for k in range(3)] + ["source/a_seed-3", "source/b_seed-3",
                                                         "source/b_seed-3/step-0", "source/b_seed-3/step-1"])


def test_edit_reruns_whole_member_for_a_source_without_steps(tmp_path):
    path, log, _ = chain_scene(tmp_path, source=PLAIN)
    first = run_scene(path, out=lambda text: None)
    assert sorted(first.computed) == ["dataset", "source/a_seed-1", "source/a_seed-2", "source/b_seed-1",
                                      "source/b_seed-2"]
    path, log, _ = chain_scene(tmp_path, source=PLAIN, loads_a="[0, 1, 2.5]")
    second = run_scene(path, out=lambda text: None)
    assert sorted(second.computed) == ["dataset", "source/a_seed-1", "source/a_seed-2"]


# -- interruption and resume -------------------------------------------------------------------------


def test_interrupted_run_resumes_from_its_last_finished_snapshot(tmp_path):
    reference_dir = tmp_path / "reference"
    reference_dir.mkdir()
    ref_path, _, _ = chain_scene(reference_dir)
    run_scene(ref_path, out=lambda text: None)

    work = tmp_path / "work"
    work.mkdir()
    path, log, marker = chain_scene(work)
    marker.write_text("")
    with pytest.raises(PowerCut):
        run_scene(path, out=lambda text: None)
    assert log_lines(log)[-1] == "seed=1 step=2"  # died in the third load of the first member
    manifests = sorted(p.name for p in (work / "results" / ".granstat" / "steps").iterdir())
    assert manifests == ["source__a_seed-1__step-0.json", "source__a_seed-1__step-1.json"]
    assert not list((work / "results").rglob("*.tmp*"))

    marker.unlink()
    log.unlink()
    resumed = run_scene(path, out=lambda text: None)
    assert "source/a_seed-1/step-0" in resumed.skipped and "source/a_seed-1/step-1" in resumed.skipped
    assert log_lines(log)[0] == "seed=1 step=2"  # picked up where it stopped, nothing redone
    assert len(log_lines(log)) == 10 - 2
    ours = gs.load_dataset(work / "results" / "dataset.nc")
    reference = gs.load_dataset(reference_dir / "results" / "dataset.nc")
    same_bits(ours, reference)
    # and the assembled member equals the source read in one piece
    whole = ChainSource(seed=1, contacts=200, loads=[0, 1, 2]).read()
    member = gs.load_dataset(work / "results" / "data" / "a_seed-1.nc")
    for name in ("normal_force", "particle_i", "applied_load", "contact_count", "timestep"):
        assert member[name].values.tobytes() == whole[name].values.tobytes()


# -- sweeps on dask.distributed ----------------------------------------------------------------------


@pytest.mark.slow  # a two-worker dask cluster; CI runs it (deselect with -m "not slow")
def test_sweep_on_two_worker_local_cluster_equals_serial_bit_for_bit(tmp_path):
    distributed = pytest.importorskip("distributed")
    serial_dir, dask_dir, thread_dir = (tmp_path / n for n in ("serial", "dask", "threads"))
    for folder in (serial_dir, dask_dir, thread_dir):
        folder.mkdir()
        chain_scene(folder, seeds="[1, 2, 3]")
    serial = run_scene(serial_dir / "scene.toml", scheduler="serial", out=lambda text: None)
    assert serial.scheduler == "serial"

    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                                  dashboard_address=None) as cluster:
        printed = []
        summary = run_scene(dask_dir / "scene.toml", scheduler=cluster.scheduler_address, out=printed.append)
        assert summary.scheduler.startswith("dask scheduler tcp://")
        with distributed.Client(cluster) as client:  # the work really ran on both worker processes
            assert len(client.scheduler_info()["workers"]) == 2
            pids = client.run(os.getpid)
            assert os.getpid() not in pids.values() and len(set(pids.values())) == 2
        # a step failing on a worker: the error comes back as itself, the finished steps are kept
        crash_dir = tmp_path / "crash"
        crash_dir.mkdir()
        crash_path, _, marker = chain_scene(crash_dir, seeds="[1]")
        marker.write_text("")
        with pytest.raises(PowerCut, match="power cut at step 2"):
            run_scene(crash_path, scheduler=cluster.scheduler_address, out=lambda text: None)
        kept = {p.name for p in (crash_dir / "results" / ".granstat" / "steps").iterdir()}
        assert {"source__a_seed-1__step-0.json", "source__a_seed-1__step-1.json"} <= kept
        assert "source__a_seed-1__step-2.json" not in kept and "dataset.json" not in kept
    assert sorted(summary.computed) == sorted(serial.computed)
    assert any(line.startswith("running on dask scheduler") for line in printed)

    # the default for a sweep with work to do is a LocalCluster; threads keep this test quick
    write(thread_dir / "scene.toml", (thread_dir / "scene.toml").read_text().replace(
        'scheduler = "serial"', 'scheduler = "local"\nworkers = 2\nprocesses = false'))
    threaded = run_scene(thread_dir / "scene.toml", out=lambda text: None)
    assert threaded.scheduler == "LocalCluster, 2 worker threads"

    reference = gs.load_dataset(serial_dir / "results" / "dataset.nc")
    for folder in (dask_dir, thread_dir):
        same_bits(gs.load_dataset(folder / "results" / "dataset.nc"), reference)
        for member in reference["member"].values:
            same_bits(gs.load_dataset(folder / "results" / "data" / f"{member}.nc"),
                      gs.load_dataset(serial_dir / "results" / "data" / f"{member}.nc"))
    assert reference.sizes["snapshot"] == 3 * 3 + 3 * 2
    assert sorted(json.loads(reference.attrs["members"])) == sorted(
        f"{c}_seed-{s}" for c in "ab" for s in (1, 2, 3))


def test_default_scheduler_is_local_cluster_for_a_sweep_and_serial_otherwise(tmp_path, csv_runs):
    sweep = write(tmp_path / "sweep.toml", '[source]\nname = "csv"\npath = ["run1.csv", "run2.csv"]\n')
    single = write(tmp_path / "single.toml", '[source]\nname = "csv"\npath = "run1.csv"\n[output]\ndir = "one"\n')
    assert run_scene(sweep, dry_run=True, out=lambda text: None).scheduler == "local"
    assert run_scene(single, dry_run=True, out=lambda text: None).scheduler == "serial"
    assert not (tmp_path / "results").exists()


def test_fit_table_and_figures_rerun_only_what_their_options_touch(tmp_path):
    def scene(models, dpi):
        return write(tmp_path / "scene.toml", f'''
            [source]
            name = "{CHAIN}"
            seed = 1
            loads = [0, 1]

            [fit]
            models = {models}
            method = "mle"

            [output]
            figures = "png"
            dpi = {dpi}
            ''')

    first = run_scene(scene('["gaussian", "exponential"]', 60), out=lambda text: None)
    assert sorted(first.computed) == ["dataset", "figure/scene", "fit/scene", "source/scene", "source/scene/step-0",
                                      "source/scene/step-1", "table"]
    results = tmp_path / "results"
    table = __import__("pandas").read_csv(results / "gof.csv")
    assert list(table.columns[:2]) == ["member", "snapshot"]
    assert len(table) == 2 * 2 and set(table["model"]) == {"gaussian", "exponential"}
    assert (results / "figures" / "scene.png").stat().st_size > 1000
    import xarray as xr
    with xr.open_dataset(results / "gof.nc") as gof:
        assert gof.sizes["row"] == len(table) and list(gof["member"].values[:1]) == ["scene"]
    report = gs.fit(gs.load_dataset(results / "data" / "scene.nc"), models=["gaussian", "exponential"], method="mle")
    assert np.allclose(table["aic"].to_numpy(), report.table["aic"].to_numpy(), rtol=0, atol=0)

    assert run_scene(scene('["gaussian", "exponential"]', 70), out=lambda text: None).computed == ["figure/scene"]
    assert sorted(run_scene(scene('["gaussian"]', 70), out=lambda text: None).computed) == [
        "figure/scene", "fit/scene", "table"]
    assert set(__import__("pandas").read_csv(results / "gof.csv")["model"]) == {"gaussian"}
    assert run_scene(scene('["gaussian"]', 70), out=lambda text: None).up_to_date


def test_figures_take_a_format_and_a_style(tmp_path):
    def scene(figures):
        return write(tmp_path / "scene.toml", f'''
            [source]
            name = "{CHAIN}"
            seed = 1
            loads = [0, 1]

            [fit]
            models = ["exponential"]

            [output]
            dpi = 60
            figures = {figures}
            ''')

    style = tmp_path / "house.mplstyle"
    style.write_text("axes.labelsize: 11\n")
    first = run_scene(scene('{ format = "pdf", style = "paper" }'), out=lambda text: None)
    assert "figure/scene" in first.computed
    pdf = (tmp_path / "results" / "figures" / "scene.pdf").read_bytes()
    assert pdf.startswith(b"%PDF") and b"/FontFile2" in pdf  # the paper style's TrueType fonts
    assert run_scene(scene('{ format = "pdf", style = "talk" }'), out=lambda text: None).computed == ["figure/scene"]
    assert run_scene(scene('{ format = "pdf", style = "house.mplstyle" }'),
                     out=lambda text: None).computed == ["figure/scene"]
    assert run_scene(scene('{ format = "pdf", style = "house.mplstyle" }'), out=lambda text: None).up_to_date
    style.write_text("axes.labelsize: 12\n")  # the style file's contents enter the hash
    assert run_scene(scene('{ format = "pdf", style = "house.mplstyle" }'),
                     out=lambda text: None).computed == ["figure/scene"]
    svg = run_scene(scene('{ format = "svg" }'), out=lambda text: None)
    assert svg.computed == ["figure/scene"]
    assert (tmp_path / "results" / "figures" / "scene.svg").read_text().lstrip().startswith("<?xml")


def test_pooled_fit_gathers_the_seeds_of_each_case(tmp_path):
    extra = '''
        [fit]
        models = ["gaussian"]
        pool = ["seed"]

        [output]
        figures = false
        '''
    path, _, _ = chain_scene(tmp_path, extra=extra)
    summary = run_scene(path, out=lambda text: None)
    assert {"pool/a", "pool/b", "fit/pooled/a", "fit/pooled/b", "table/pooled"} <= set(summary.computed)
    results = tmp_path / "results"
    pooled = gs.load_dataset(results / "pooled" / "a.nc")
    members = [gs.load_dataset(results / "data" / f"a_seed-{s}.nc") for s in (1, 2)]
    assert pooled.sizes["snapshot"] == 3 and pooled.attrs["pool_normalize"] == "member"
    for k in range(3):
        # the paper's way: each member normalized by its own mean before pooling
        expected = np.concatenate([m.granstat.normalized_forces(k) for m in members])
        np.testing.assert_allclose(pooled.granstat.normalized_forces(k), expected, rtol=1e-13)
        raw = np.concatenate([m.granstat.normal_forces(k) for m in members])
        assert pooled.granstat.normal_forces(k).mean() == pytest.approx(raw.mean(), rel=1e-13)
        assert not np.allclose(pooled.granstat.normalized_forces(k), raw / raw.mean(), rtol=1e-6)
    assert list(pooled["applied_load"].values) == [0.0, 1.0, 2.0]
    table = __import__("pandas").read_csv(results / "gof_pooled.csv")
    assert list(table["member"]) == ["a"] * 3 + ["b"] * 2 and "seed" not in table.columns

    (tmp_path / "raw").mkdir()
    raw_path = write(tmp_path / "raw" / "scene.toml", path.read_text().replace(
        'pool = ["seed"]', 'pool = ["seed"]\npool_normalize = "pooled"'))
    run_scene(raw_path, out=lambda text: None)
    raw_pooled = gs.load_dataset(tmp_path / "raw" / "results" / "pooled" / "a.nc")
    for k in range(3):
        expected = np.concatenate([m.granstat.normal_forces(k) for m in members])
        assert raw_pooled.granstat.normal_forces(k).tobytes() == expected.tobytes()
    for key, value, message in (("pool_normalize", '"seed"', "must be one of member, pooled"),
                                ("mean_one", '"yes"', "must be true or false")):
        bad = write(tmp_path / "bad.toml", path.read_text().replace('pool = ["seed"]', f'pool = ["seed"]\n{key} = {value}'))
        with pytest.raises(gs.InputError, match=message):
            read_scene(bad)

    bad = write(tmp_path / "bad.toml", path.read_text().replace('pool = ["seed"]', 'pool = ["contacts"]'))
    with pytest.raises(gs.InputError, match="can only pool over a swept option; swept here: seed") as info:
        read_scene(bad)
    assert info.value.line == bad.read_text().splitlines().index('pool = ["contacts"]') + 1


def test_cli_dry_run_force_and_bad_workers(tmp_path, csv_runs, capsys):
    path = write(tmp_path / "scene.toml", '[source]\nname = "csv"\npath = "run1.csv"\n')
    assert main(["run", str(path), "--dry-run"]) == 0
    out = capsys.readouterr().out
    assert "would run source/scene" in out and "would run dataset" in out and not (tmp_path / "results").exists()
    assert main(["run", str(path), "--scheduler", "serial"]) == 0
    capsys.readouterr()
    assert main(["run", str(path), "--force"]) == 0
    assert capsys.readouterr().out.count("computed  ") == 2
    assert main(["run", str(path), "--workers", "0"]) == 2
    assert "workers must be a whole number >= 1" in capsys.readouterr().err


EXAMPLES = os.path.join(TESTS, os.pardir, "docs", "examples", "scenes")


@pytest.mark.parametrize("name", ["steel_small.toml", "paper.toml"])
def test_example_scenes_validate(name):
    if "dem" not in gs.sources.available():
        pytest.skip("the dem source is not installed")
    scene = read_scene(os.path.join(EXAMPLES, name))
    assert scene.source_name == "dem" and scene.fit is not None
    if name == "paper.toml":
        assert len(scene.members) == 24 and scene.fit.pool == ("seed",)
        loads = {m.coords["case"]: m.options["loads"] for m in scene.members}
        assert loads == {"steel": [0, 490, 2000], "steel-soft": [0, 490, 2000], "elastomer": [0, 0.5, 3]}
        assert {m.coords["youngs_modulus"] for m in scene.members if m.coords["case"] == "steel-soft"} == {2e9}


def test_tiny_dem_scene_with_fits(tmp_path):
    if "dem" not in gs.sources.available():
        pytest.skip("the dem source is not installed")
    path = write(tmp_path / "dem.toml", '''
        [source]
        name = "dem"
        material = "steel"
        loads = [0]
        particles = 40
        width_diameters = 8
        seed = [2, 3]

        [fit]
        models = ["gaussian", "exponential"]

        [run]
        scheduler = "serial"

        [output]
        figures = false
        ''')
    first = run_scene(path, out=lambda text: None)
    # the dem source yields its loads one by one (iter_steps): each member is a chain of load steps
    assert sorted(first.computed) == ["dataset", "fit/seed-2", "fit/seed-3", "source/seed-2", "source/seed-2/step-0",
                                      "source/seed-3", "source/seed-3/step-0", "table"]
    ds = gs.load_dataset(tmp_path / "results" / "dataset.nc")
    assert list(ds["seed"].values) == [2, 3] and ds.attrs["material"] == "steel"
    assert ((ds["particle_i"].values < 0) | (ds["particle_j"].values < 0)).any()  # wall contacts came through
    for k, seed in enumerate((2, 3)):
        alone = gs.load_dataset(tmp_path / "results" / "data" / f"seed-{seed}.nc")
        assert ds.granstat.normal_forces(k).tobytes() == alone.granstat.normal_forces(0).tobytes()
    assert run_scene(path, out=lambda text: None).up_to_date


def test_a_moved_project_keeps_its_cache(tmp_path, csv_runs):
    project = tmp_path / "project"
    project.mkdir()
    for path in csv_runs:
        os.replace(path, project / path.name)
    write(project / "scene.toml", '[source]\nname = "csv"\npath = ["run1.csv", "run2.csv"]\n[run]\nscheduler = "serial"\n')
    assert len(run_scene(project / "scene.toml", out=lambda text: None).computed) == 3
    moved = tmp_path / "moved"
    os.replace(project, moved)
    again = run_scene(moved / "scene.toml", out=lambda text: None)
    assert again.up_to_date and len(again.skipped) == 3


def test_one_run_at_a_time_per_output_folder(tmp_path, csv_runs):
    path = write(tmp_path / "scene.toml", '[source]\nname = "csv"\npath = "run1.csv"\n')
    lock = tmp_path / "results" / ".granstat" / "lock"
    lock.parent.mkdir(parents=True)
    import socket
    lock.write_text(f"{socket.gethostname()} {os.getppid()}")  # a live process holds it
    with pytest.raises(gs.InputError, match="another granstat run"):
        run_scene(path, out=lambda text: None)
    lock.write_text(f"{socket.gethostname()} 999999999")  # a dead one left it behind
    assert len(run_scene(path, out=lambda text: None).computed) == 2
    assert not lock.exists()


def test_force_network_figures(tmp_path):
    if "dem" not in gs.sources.available():
        pytest.skip("the dem source is not installed")
    path = write(tmp_path / "net.toml", '''
        [source]
        name = "dem"
        loads = [0, 100]
        particles = 40
        width_diameters = 8
        seed = 4

        [run]
        scheduler = "serial"

        [output]
        networks = true
        ''')
    first = run_scene(path, out=lambda text: None)
    assert [s for s in first.computed if s.startswith("network/")] == ["network/" + first.computed[0].split("/")[1]]
    figures = list((tmp_path / "results" / "figures" / "network").glob("*.png"))
    assert len(figures) == 1 and figures[0].stat().st_size > 1000
    assert run_scene(path, out=lambda text: None).up_to_date
    bad = write(tmp_path / "bad.toml", '[source]\nname = "dem"\n[output]\nnetworks = "yes"\n')
    with pytest.raises(gs.InputError, match="output.networks"):
        run_scene(bad, out=lambda text: None)


def test_fit_mean_one_key(tmp_path):
    extra = '''
        [fit]
        models = ["gaussian", "q"]
        mean_one = true

        [output]
        figures = false
        '''
    path, _, _ = chain_scene(tmp_path, extra=extra)
    run_scene(path, out=lambda text: None)
    table = __import__("pandas").read_csv(tmp_path / "results" / "gof.csv")
    assert table["mean_one"].all() and table["success"].all()
    np.testing.assert_allclose(table["mean"], 1.0, rtol=1e-9)
    assert set(table.loc[table["model"] == "gaussian", "nvarys"]) == {0}
    bad = write(tmp_path / "bad.toml", path.read_text().replace("mean_one = true", "[fit.options]\nmean_one = true"))
    with pytest.raises(gs.InputError, match="give mean_one as"):
        read_scene(bad)
