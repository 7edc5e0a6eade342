"""Paths that are not files a reader can read, refused before anything is opened (``not_a_file``)."""

import os
import subprocess
import sys
import textwrap

import pytest

import granstat as gs
from granstat.sources.reading import not_a_file

SPECIAL = "is not a regular file (a device, a pipe or a socket)"


def test_a_file_a_folder_a_device_and_nothing(tmp_path):
    path = tmp_path / "contacts.txt"
    path.write_text("1 2 3\n")
    assert not_a_file(path) is None
    assert not_a_file(tmp_path) == "is a folder, not a file"
    assert not_a_file(tmp_path / "absent.txt") == "no such file"
    assert not_a_file(os.devnull) == SPECIAL


@pytest.mark.skipif(not hasattr(os, "mkfifo"), reason="named pipes are POSIX")
def test_a_named_pipe_is_refused_by_every_source_and_by_detection(tmp_path):
    """Opening a pipe that no one writes to holds the reader for ever (the yade, lammps, deme and csv readers and
    the detection did): each load runs in a child process with a time limit, so a hang fails the test."""
    pipe = tmp_path / "contacts.txt"
    os.mkfifo(pipe)
    good = tmp_path / "good-interactions.txt"
    good.write_text("# id1 id2 fn_x fn_y fn_z fs_x fs_y fs_z cp_x cp_y cp_z n_x n_y n_z penetrationDepth\n"
                    "0 1 0 0 1 0 0 0 0 0 0 0 0 1 1e-6\n")
    script = textwrap.dedent(f"""
        import granstat as gs
        cases = [dict(), *[dict(source=s) for s in ("yade", "lammps", "deme", "csv", "mercurydpm", "pegs2")]]
        for options in cases:
            try:
                gs.load({str(pipe)!r}, **options)
            except gs.InputError as error:
                print(error.file, error.parameter, str(error).split(": ", 1)[1][:52])
        try:
            gs.load({str(good)!r}, source="yade", bodies={str(pipe)!r})
        except gs.InputError as error:
            print(error.file, error.parameter, str(error).split(": ", 2)[2][:52])
    """)
    done = subprocess.run([sys.executable, "-c", script], capture_output=True, text=True, timeout=120)
    assert done.returncode == 0, done.stderr
    lines = done.stdout.strip().splitlines()
    assert lines == [f"{pipe} None {SPECIAL}"] * 7 + [f"{pipe} bodies {SPECIAL}"], done.stdout


@pytest.mark.parametrize("source", ["mercurydpm", "yade"])
def test_a_folder_is_named_as_a_folder(tmp_path, source):
    folder = tmp_path / "run.vtk" if source == "yade" else tmp_path / "run.fstat"
    folder.mkdir()
    with pytest.raises(gs.InputError, match="is a folder, not a file"):
        gs.load(str(folder), source=source)



def test_a_lazy_chunk_refused_when_computed_names_its_file():
    """A lazy reader's chunk (``contact_arrays``, what dask computes) is validated naming the file: the refusal
    came without it (found by the fuzzing tool's compute stage, seed 182, a LAMMPS dump read lazily)."""
    import numpy as np
    from granstat.sources.series import contact_arrays, snapshot_schema

    good = {"normal_force": np.array([1.0, 2.0]), "particle_i": np.array([1, 2]), "particle_j": np.array([2, 3])}
    template = gs.from_snapshots([snapshot_schema(good)], source="test", check=False)
    assert contact_arrays(good, template, source="test", file="run.dump")["normal_force"].tolist() == [1.0, 2.0]
    bad = {**good, "normal_force": np.array([1.0, np.nan])}
    with pytest.raises(gs.InputError, match=r"^run.dump: parameter 'normal_force': 'normal_force' has 1 non-finite"):
        contact_arrays(bad, template, source="test", file="run.dump")
