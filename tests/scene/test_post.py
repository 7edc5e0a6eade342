"""A scene's [[post]] scripts: run after the other steps, cached like them, failures reported and kept apart."""

from __future__ import annotations

import os
import textwrap

import numpy as np
import pytest

import granstat as gs
from granstat.cli import main
from granstat.scene import PostStepFailed, read_scene, run_scene
from helpers import TESTS

#: A tiny post script: lists the scene's data files and the mean force of each into its output file,
#: and logs every run of itself (one line) next to the scene, so the tests can count its runs.
SUMMARIZE = '''
import pathlib
import sys

output, target = pathlib.Path(sys.argv[1]), pathlib.Path(sys.argv[2])
with open(pathlib.Path(__file__).with_suffix(".runs"), "a") as log:
    log.write(" ".join(sys.argv[1:]) + "\\n")
if "--fail" in sys.argv:
    print("summarize: the data look wrong", file=sys.stderr)
    sys.exit(3)
if "--forget" in sys.argv:
    sys.exit(0)
lines = []
for path in sorted((output / "data").glob("*.nc")):
    lines.append(path.name)
target.write_text("\\n".join(lines) + "\\n")
print("wrote", target)
'''


def write(path, text):
    path.write_text(textwrap.dedent(text).lstrip())
    return path


def runs(tmp_path, name="summarize"):
    path = tmp_path / f"{name}.runs"
    return path.read_text().splitlines() if path.exists() else []


@pytest.fixture
def post_scene(tmp_path):
    """A csv scene of two runs (a sweep over the input file) and one post script writing ``summary.txt``."""
    for seed in (1, 2):
        rng = np.random.default_rng(seed)
        (tmp_path / f"run{seed}.csv").write_text("F\n" + "\n".join(f"{x:.6f}" for x in rng.gamma(2.0, 0.5, 60)) + "\n")
    (tmp_path / "summarize.py").write_text(SUMMARIZE)
    return write(tmp_path / "scene.toml", '''
        [source]
        name = "csv"
        path = ["run1.csv", "run2.csv"]

        [output]
        dir = "results"

        [[post]]
        script = "summarize.py"
        args = ["{output}", "{scene_dir}/summary.txt"]
        outputs = ["summary.txt"]
        ''')


def test_post_script_runs_after_the_steps_with_its_arguments(post_scene, tmp_path):
    summary = run_scene(post_scene, scheduler="serial", out=lambda text: None)
    assert summary.computed[-1] == "post/summarize"
    assert sorted(summary.computed[:-1]) == ["dataset", "source/run1", "source/run2"]
    assert (tmp_path / "summary.txt").read_text().split() == ["run1.nc", "run2.nc"]
    (line,) = runs(tmp_path)
    assert line == f"{tmp_path / 'results'} {tmp_path}/summary.txt"  # placeholders: absolute paths
    log = (tmp_path / "results" / ".granstat" / "post" / "summarize.log").read_text()
    assert "wrote" in log and "exit status 0" in log


def test_post_step_is_skipped_when_nothing_changed_and_reruns_when_its_inputs_do(post_scene, tmp_path):
    lines = []
    run_scene(post_scene, scheduler="serial", out=lines.append)
    again = run_scene(post_scene, scheduler="serial", out=lines.append)
    assert again.up_to_date and "skipped   post/summarize  (up to date)" in lines
    assert len(runs(tmp_path)) == 1
    # the script edited: that step only
    script = tmp_path / "summarize.py"
    script.write_text(script.read_text() + "# a comment changes the hash\n")
    assert run_scene(post_scene, scheduler="serial", out=lines.append).computed == ["post/summarize"]
    # its output modified by hand: that step only
    (tmp_path / "summary.txt").write_text("edited\n")
    assert run_scene(post_scene, scheduler="serial", out=lines.append).computed == ["post/summarize"]
    assert "run1.nc" in (tmp_path / "summary.txt").read_text()
    # a scene output computed again (deleted, so with the same hash): the post step follows it
    os.unlink(tmp_path / "results" / "data" / "run2.nc")
    assert run_scene(post_scene, scheduler="serial", out=lines.append).computed == ["source/run2", "post/summarize"]
    # the input data changed: its source, the dataset and the post step
    with open(tmp_path / "run1.csv", "a") as handle:
        handle.write("2.5\n")
    assert sorted(run_scene(post_scene, scheduler="serial", out=lines.append).computed) == [
        "dataset", "post/summarize", "source/run1"]
    assert len(runs(tmp_path)) == 5
    assert run_scene(post_scene, scheduler="serial", out=lines.append).up_to_date


def test_dry_run_lists_the_post_step(post_scene, tmp_path):
    lines = []
    run_scene(post_scene, dry_run=True, out=lines.append)
    assert "would run post/summarize" in lines and not runs(tmp_path)


def test_failed_post_step_is_reported_with_stderr_and_keeps_the_rest(post_scene, tmp_path):
    write(post_scene, post_scene.read_text() + textwrap.dedent('''
        [[post]]
        name = "broken"
        script = "summarize.py"
        args = ["{output}", "{scene_dir}/other.txt", "--fail"]
        outputs = ["other.txt"]

        [[post]]
        name = "forgetful"
        script = "summarize.py"
        args = ["{output}", "{scene_dir}/third.txt", "--forget"]
        outputs = ["third.txt"]
        '''))
    lines = []
    with pytest.raises(PostStepFailed) as info:
        run_scene(post_scene, scheduler="serial", out=lines.append)
    error = info.value
    assert set(error.failures) == {"post/broken", "post/forgetful"}
    assert error.file == str(post_scene) and error.line == 15  # the script key of the first failed [[post]]
    text = "\n".join(lines)
    assert "FAILED    post/broken" in text and "exited with status 3" in text
    assert "summarize: the data look wrong" in text  # the script's stderr
    assert "FAILED    post/forgetful" in text and "did not write" in text and "third.txt" in text
    assert "2 failed" in text
    # every other result is there, the post step after the failed one ran too
    summary = error.summary
    assert "post/summarize" in summary.computed and set(summary.failed) == set(error.failures)
    assert (tmp_path / "summary.txt").exists() and (tmp_path / "results" / "dataset.nc").exists()
    assert "summarize: the data look wrong" in (tmp_path / "results" / ".granstat" / "post" / "broken.log").read_text()
    # the failed steps run again next time, and only they
    with pytest.raises(PostStepFailed):
        run_scene(post_scene, scheduler="serial", out=lines.append)
    assert [line.split()[1] for line in runs(tmp_path)] == [f"{tmp_path}/{name}.txt" for name in
                                                            ("summary", "other", "third", "other", "third")]


def test_cli_reports_a_failed_post_step_on_one_line_and_exits_2(post_scene, tmp_path, capsys):
    text = post_scene.read_text().replace('"{scene_dir}/summary.txt"]', '"{scene_dir}/summary.txt", "--fail"]')
    post_scene.write_text(text)
    assert main(["run", str(post_scene), "--scheduler", "serial"]) == 2
    captured = capsys.readouterr()
    assert "summarize: the data look wrong" in captured.out
    (line,) = captured.err.strip().splitlines()
    assert f"{post_scene}:9:" in line and "post/summarize" in line and "Traceback" not in captured.err
    assert (tmp_path / "results" / "data" / "run1.nc").exists()


BAD_POST = [
    # ([[post]] lines after the scene's first 5, line of the error, words)
    ('[[post]]\nscript = "summarize.py"\noutput = ["x"]\n', 8, ["post[0].output", "unknown key", "outputs"]),
    ('[[post]]\nargs = ["{output}"]\n', 6, ["post[0].script", "missing key 'script'"]),
    ('[[post]]\nscript = "nowhere.py"\n', 7, ["post[0].script", "no such script"]),
    ('[[post]]\nscript = "summarize.py"\nargs = ["{results}"]\n', 8, ["post[0].args", "{results}", "{output}"]),
    ('[[post]]\nscript = "summarize.py"\nargs = "{output}"\n', 8, ["post[0].args", "list of non-empty strings"]),
    ('[[post]]\nscript = "summarize.py"\nargs = ["{output"]\n', 8, ["post[0].args", "literal braces"]),
    ('[[post]]\nscript = "summarize.py"\ninputs = ["missing.py"]\n', 8, ["post[0].inputs", "no such input file"]),
    ('[[post]]\nscript = "summarize.py"\n[[post]]\nscript = "summarize.py"\n', 8,
     ["post[1]", "second post step named 'summarize'"]),
    ('[[post]]\nscript = "summarize.py"\nname = "a/b"\n', 8, ["post[0].name", "without '/'"]),
    ('[post]\nscript = "summarize.py"\n', 6, ["post", "array of tables"]),
]


@pytest.mark.parametrize("text, line, words", BAD_POST)
def test_bad_post_tables_name_key_and_line(tmp_path, text, line, words):
    (tmp_path / "run1.csv").write_text("F\n1\n2\n")
    (tmp_path / "summarize.py").write_text(SUMMARIZE)
    path = tmp_path / "scene.toml"
    path.write_text('[source]\nname = "csv"\npath = "run1.csv"\n[output]\ndir = "results"\n' + text)
    with pytest.raises(gs.InputError) as info:
        read_scene(path)
    assert info.value.line == line and str(info.value).startswith(f"{path}:{line}:"), str(info.value)
    for word in words:
        assert word in str(info.value), (word, str(info.value))


def test_the_paper_scene_regenerates_the_paper_documents():
    if "dem" not in gs.sources.available():
        pytest.skip("the dem source is not installed")
    root = os.path.normpath(os.path.join(TESTS, os.pardir))
    scene = read_scene(os.path.join(root, "docs", "examples", "scenes", "paper.toml"))
    scripts = {spec.name: os.path.relpath(spec.script, root) for spec in scene.post}
    assert scripts == {"figures": "tools/paper_figures.py", "selection": "tools/paper_selection.py",
                       "rattlers": "tools/paper_rattlers.py", "chains": "tools/paper_chains.py"}
    outputs = {os.path.relpath(p, root) for spec in scene.post for p in spec.outputs}
    for name in ("paper_tables", "paper_selection", "paper_rattlers", "paper_chains", "fitting_selection"):
        assert f"docs/{name}.md" in outputs
    assert {f"docs/_static/paper_fig{n}.png" for n in ("1", "2_steel", "2_steel_soft", "3_elastomer", "4")} <= outputs
    for spec in scene.post:  # each script writes where the scene says it does
        assert all(arg.startswith("{output}") or arg.startswith("{scene_dir}") or arg.startswith("--")
                   for arg in spec.args), spec
        for arg in spec.args:
            if arg.startswith("{scene_dir}"):  # a file it writes, or the folder of some
                written = os.path.normpath(arg.format(output="", scene_dir=os.path.dirname(scene.file)))
                assert written in spec.outputs or any(os.path.dirname(p) == written for p in spec.outputs), arg
    for page in ("paper.md", "fitting.md"):  # the pages include what the scene regenerates
        text = open(os.path.join(root, "docs", page), encoding="utf-8").read()
        includes = {line.split()[-1] for line in text.splitlines() if line.startswith("```{include}")}
        assert includes <= {os.path.basename(p) for p in outputs}, (page, includes)
    assert "fitting_selection.md" in open(os.path.join(root, "docs", "fitting.md"), encoding="utf-8").read()
