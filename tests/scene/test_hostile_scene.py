"""A scene never overwrites its own inputs, and never trusts a cached output whose content changed."""

from __future__ import annotations

import json
import os
import textwrap
import warnings

import numpy as np
import pytest

from granstat.errors import GranstatWarning, InputError
from granstat.scene import read_scene, run_scene
from granstat.scene._plan import plan


def write_csv(path, n=150, seed=1):
    rng = np.random.default_rng(seed)
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text("F\n" + "\n".join(f"{x:.6f}" for x in rng.gamma(2.0, 0.5, n)) + "\n")
    return path


def write_scene(folder, body):
    path = folder / "scene.toml"
    path.write_text(textwrap.dedent(body))
    return path


# every output a scene writes, against every place its input may be
OVERWRITES = [
    ("gof.csv", ".", ""),                         # the goodness-of-fit table
    ("fits/scene.csv", ".", ""),                  # the fit step's table
    ("data/scene.nc", ".", ""),                   # the source step's dataset (a file source reading a .nc)
    ("dataset.nc", ".", ""),                      # the combined dataset
    ("out/gof.csv", "out", ""),                   # with an output folder below the input's
    ("figures/scene.png", ".", 'figures = "png"'),  # a figure
    (".granstat/objects/fit-scene.npz", ".", ""),  # the cache itself
]


@pytest.mark.parametrize("input_path, out_dir, extra", OVERWRITES)
def test_a_scene_whose_outputs_include_its_input_is_refused_before_computing(tmp_path, input_path, out_dir, extra):
    data = write_csv(tmp_path / input_path)  # CSV text under any name: the csv source is told to read it
    before = data.read_bytes()
    scene = write_scene(tmp_path, f"""
        [source]
        name = "csv"
        path = "{input_path}"
        [fit]
        models = ["exponential"]
        [output]
        dir = "{out_dir}"
        table = ["csv"]
        {extra}
        """)
    with pytest.raises(InputError, match="refusing to overwrite an input") as caught:
        run_scene(scene, scheduler="serial", out=lambda text: None)
    assert str(scene) in str(caught.value) and os.path.basename(input_path) in str(caught.value)
    assert data.read_bytes() == before
    assert not (tmp_path / out_dir / ".granstat" / "steps").exists()


def test_a_post_step_writing_over_its_script_or_the_source_is_refused(tmp_path):
    data = write_csv(tmp_path / "forces.csv")
    script = tmp_path / "post.py"
    script.write_text("print('hi')\n")
    for target in ("post.py", "forces.csv", "scene.toml"):
        scene = write_scene(tmp_path, f"""
            [source]
            name = "csv"
            path = "forces.csv"
            [output]
            dir = "out"
            [[post]]
            script = "post.py"
            outputs = ["{target}"]
            """)
        with pytest.raises(InputError, match="refusing to overwrite an input"):
            plan(read_scene(scene))
    assert data.exists() and script.read_text() == "print('hi')\n"


def _scene(tmp_path, models='["exponential"]'):
    write_csv(tmp_path / "forces.csv")
    return write_scene(tmp_path, f"""
        [source]
        name = "csv"
        path = "forces.csv"
        [fit]
        models = {models}
        [output]
        dir = "out"
        """)


def _damage_in_place(path):
    """Change bytes inside the file, keeping its size and modification time."""
    info = os.stat(path)
    data = bytearray(path.read_bytes())
    middle = len(data) // 2
    data[middle:middle + 16] = bytes(255 - b for b in data[middle:middle + 16])
    path.write_bytes(bytes(data))
    os.utime(path, ns=(info.st_atime_ns, info.st_mtime_ns))
    assert os.stat(path).st_size == info.st_size and os.stat(path).st_mtime_ns == info.st_mtime_ns


@pytest.mark.parametrize("which", ["data/scene.nc", "fits/scene.csv", "fits/scene.nc", "dataset.nc"])
def test_an_output_damaged_in_place_is_recomputed_not_trusted(tmp_path, which):
    scene = _scene(tmp_path)
    run_scene(scene, scheduler="serial", out=lambda text: None)
    out = tmp_path / "out"
    manifests = [json.loads(p.read_text()) for p in (out / ".granstat" / "steps").glob("*.json")]
    assert manifests and all("sha256" in info for m in manifests for info in m["outputs"].values())
    good = (out / which).read_bytes()
    _damage_in_place(out / which)
    lines = []
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        summary = run_scene(scene, scheduler="serial", out=lines.append)
    assert any(which in str(w.message) and issubclass(w.category, GranstatWarning) for w in caught)
    assert summary.computed, lines
    restored = (out / which).read_bytes()
    if which.endswith(".csv"):
        assert restored == good
    assert restored != bytes(_flip(good))  # the damage is gone
    assert run_scene(scene, scheduler="serial", out=lambda text: None).up_to_date


def _flip(data):
    data = bytearray(data)
    middle = len(data) // 2
    data[middle:middle + 16] = bytes(255 - b for b in data[middle:middle + 16])
    return data


def test_a_manifest_without_content_hashes_is_not_trusted(tmp_path):
    scene = _scene(tmp_path)
    run_scene(scene, scheduler="serial", out=lambda text: None)
    steps = tmp_path / "out" / ".granstat" / "steps"
    for path in steps.glob("*.json"):
        manifest = json.loads(path.read_text())
        for info in manifest["outputs"].values():
            info.pop("sha256")
        path.write_text(json.dumps(manifest))
    assert len(run_scene(scene, scheduler="serial", out=lambda text: None).computed) >= 1


# -- a pooled sweep's members are not mixed -------------------------------------------------------------


def _pack(n_particles, seed):
    """A dataset of one snapshot whose ids run 1..n_particles (a chain with extra contacts), no particle_id."""
    rng = np.random.default_rng(seed)
    pairs = [(p, p + 1) for p in range(1, n_particles)] + [(p, p + 2) for p in range(1, n_particles - 1, 2)]
    pairs += [(1, -1), (n_particles, -2)]
    i, j = np.array(pairs).T
    return {"normal_force": rng.gamma(2.0, 0.5, i.size), "particle_i": i, "particle_j": j}


def _dataset(snapshots):
    import granstat as gs

    return gs.dataset.from_snapshots(snapshots, source="test", source_options={}, attrs={"spatial_axes": "x z"})


@pytest.mark.parametrize("statistic", ["summary", "coordination"])
def test_each_snapshot_of_a_pooled_dataset_counts_only_its_own_particles(statistic):
    import granstat as gs

    small, large = _pack(30, 1), _pack(40, 2)
    pooled = _dataset([small, large])
    small, large = _dataset([small]), _dataset([large])
    fn = getattr(gs.network, statistic)
    alone = [fn(small, zmin=2), fn(large, zmin=2)]
    together = fn(pooled, zmin=2)
    for k in range(2):
        for name in ("particle_count", "z_mean", "rattler_fraction"):
            assert float(together[name][k]) == pytest.approx(float(alone[k][name][0])), (name, k)
    assert int(together["particle_count"][0]) == 30


# -- the scene's own steps: post output, a cache in the way ---------------------------------------------


def test_a_post_script_printing_bytes_that_are_not_utf8_does_not_crash_the_run(tmp_path):
    write_csv(tmp_path / "forces.csv")
    (tmp_path / "post.py").write_bytes(b"import sys\nsys.stdout.buffer.write(b'caf\\xe9 \\xff\\xfe\\n')\n"
                                       b"sys.stderr.buffer.write(b'\\xe9t\\xe9\\n')\nopen('done.txt', 'w').write('x')\n")
    scene = write_scene(tmp_path, """
        [source]
        name = "csv"
        path = "forces.csv"
        [output]
        dir = "out"
        [[post]]
        script = "post.py"
        outputs = ["done.txt"]
        """)
    summary = run_scene(scene, scheduler="serial", out=lambda text: None)
    assert "post/post" in summary.computed
    log = (tmp_path / "out" / ".granstat" / "post" / "post.log").read_text(encoding="utf-8")
    assert "caf\ufffd" in log


def _cli(argv):
    from granstat.cli import main

    return main(argv)


@pytest.mark.parametrize("in_the_way", [".granstat", ".granstat/steps", "data"])
def test_a_file_in_the_way_of_the_cache_is_one_line_with_exit_1(tmp_path, capsys, in_the_way):
    scene = _scene(tmp_path)
    blocker = tmp_path / "out" / in_the_way
    blocker.parent.mkdir(parents=True, exist_ok=True)
    blocker.write_text("not a folder")
    assert _cli(["run", str(scene), "--scheduler", "serial"]) == 1
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("granstat run: error:") and "Traceback" not in err[0], err
    assert "a file is in the way" in err[0] or "Not a directory" in err[0] or "File exists" in err[0]
    assert blocker.read_text() == "not a folder"
    with pytest.raises(OSError) as caught:  # from Python: an OutputError, never a bare OSError
        run_scene(scene, scheduler="serial", out=lambda text: None)
    from granstat.errors import OutputError

    assert isinstance(caught.value, OutputError)


def test_a_read_only_output_folder_is_one_line_with_exit_1(tmp_path):
    import shutil
    import subprocess
    import sys

    prefix = []
    if os.geteuid() == 0:
        setpriv = shutil.which("setpriv")
        if setpriv is None or subprocess.run([setpriv, "--inh-caps=-all", "--bounding-set=-all", "true"],
                                             capture_output=True).returncode != 0:
            pytest.skip("running as root without a way to drop CAP_DAC_OVERRIDE")
        prefix = [setpriv, "--inh-caps=-all", "--bounding-set=-all"]
    scene = _scene(tmp_path)
    out = tmp_path / "out"
    out.mkdir()
    for folder in (out, tmp_path):
        folder.chmod(0o555)
    try:
        result = subprocess.run([*prefix, sys.executable, "-m", "granstat.cli", "run", str(scene), "--scheduler",
                                 "serial"], capture_output=True, text=True, timeout=300)
    finally:
        for folder in (out, tmp_path):
            folder.chmod(0o755)
    assert result.returncode == 1, result.stderr
    lines = result.stderr.strip().splitlines()
    assert len(lines) == 1 and "Permission denied" in lines[0] and "Traceback" not in result.stderr
