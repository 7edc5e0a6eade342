"""Nothing in a scene's results folder is ever unpickled: a planted pickle runs no code."""

from __future__ import annotations

import json
import os
import pickle
import textwrap

import numpy as np
import pytest

import granstat as gs
from granstat.scene import run_scene
from granstat.scene._state import load_state, save_state
from granstat.scene._store import content_hash
from helpers import ChainSource


class Planted:
    """A pickle that, when loaded, writes its marker file: the attack."""

    def __init__(self, marker):
        self.marker = str(marker)

    def __reduce__(self):
        return (_touch, (self.marker,))


def _touch(path):
    with open(path, "w") as handle:
        handle.write("code ran")
    return {}


def scene(tmp_path, *, loads="[0, 1, 2]", dpi=60):
    path = tmp_path / "scene.toml"
    path.write_text(textwrap.dedent(f'''
        [source]
        name = "helpers:ChainSource"
        loads = {loads}

        [fit]
        models = ["gaussian"]

        [run]
        scheduler = "serial"

        [output]
        figures = "png"
        dpi = {dpi}
        ''').lstrip())
    return path


def plant(path, marker):
    """Replace ``path`` by a malicious pickle of the same size and modification time (a fresh-looking file)."""
    stat = os.stat(path)
    payload = pickle.dumps(Planted(marker))
    assert len(payload) <= stat.st_size
    with open(path, "wb") as handle:
        handle.write(payload + b"\0" * (stat.st_size - len(payload)))
    os.utime(path, ns=(stat.st_atime_ns, stat.st_mtime_ns))


def test_load_state_never_unpickles(tmp_path):
    marker = tmp_path / "marker"
    evil = tmp_path / "state.npz"
    evil.write_bytes(pickle.dumps(Planted(marker)))
    with pytest.raises(gs.InputError) as info:
        load_state(str(evil))
    assert info.value.file == str(evil) and not marker.exists()


def test_states_round_trip_exactly(tmp_path):
    rng = np.random.default_rng(3)
    rng.random(5)
    state = {"a": np.arange(6.0).reshape(2, 3), "f": 0.1 + 0.2, "n": 7, "b": True, "none": None, "s": "x",
             "np": np.float64(1.5), "rng": rng.bit_generator.state, "list": [np.zeros(2), np.ones(2)], "empty": []}
    save_state(str(tmp_path / "s.npz"), state)
    back = load_state(str(tmp_path / "s.npz"))
    assert back["rng"] == state["rng"] and back["f"] == state["f"] and type(back["n"]) is int
    assert back["a"].tobytes() == state["a"].tobytes() and back["none"] is None and back["b"] is True
    assert isinstance(back["np"], np.float64) and [v.tolist() for v in back["list"]] == [[0, 0], [1, 1]]
    assert back["empty"] == [] and back["s"] == "x"
    with pytest.raises(TypeError, match="without pickling"):
        save_state(str(tmp_path / "t.npz"), {"object": object()})
    assert not os.path.exists(tmp_path / "t.npz")


def test_a_planted_report_runs_no_code_and_the_figure_is_still_drawn(tmp_path):
    path = scene(tmp_path)
    run_scene(path, out=lambda text: None)
    results = tmp_path / "results"
    assert not list(results.rglob("*.pickle"))
    stored = sorted(p.relative_to(results).as_posix() for p in (results / ".granstat").rglob("*.npz"))
    assert stored == [".granstat/objects/fit-scene.npz", ".granstat/state/scene/step-0.npz",
                      ".granstat/state/scene/step-1.npz", ".granstat/state/scene/step-2.npz"]
    marker = tmp_path / "marker"
    plant(results / ".granstat" / "objects" / "fit-scene.npz", marker)
    with pytest.warns(gs.GranstatWarning, match="content hash differs"):
        second = run_scene(scene(tmp_path, dpi=70), out=lambda text: None)
    # the planted file is caught by its content hash: the fit is computed again, the planted bytes never loaded
    assert second.computed == ["fit/scene", "figure/scene"]
    assert not marker.exists()
    assert (results / "figures" / "scene.png").read_bytes().startswith(b"\x89PNG")


def test_a_planted_state_runs_no_code_and_the_step_names_the_file(tmp_path):
    path = scene(tmp_path)
    run_scene(path, out=lambda text: None)
    results = tmp_path / "results"
    marker = tmp_path / "marker"
    state = results / ".granstat" / "state" / "scene" / "step-1.npz"
    plant(state, marker)
    with pytest.warns(gs.GranstatWarning, match="content hash differs"):  # the last load edited: step 2 resumes
        edited = run_scene(scene(tmp_path, loads="[0, 1, 3]"), out=lambda text: None)  # from step 1's state
    assert "source/scene/step-1" in edited.computed  # the planted state is caught by its content hash
    assert not marker.exists()
    plant(state, marker)  # behind the cache's back, manifest and all: load_state still refuses it
    manifest = results / ".granstat" / "steps" / "source__scene__step-1.json"
    record = json.loads(manifest.read_text())
    record["outputs"][".granstat/state/scene/step-1.npz"]["sha256"] = content_hash(str(state))
    manifest.write_text(json.dumps(record))
    with pytest.raises(gs.InputError) as info:
        run_scene(scene(tmp_path, loads="[0, 1, 4]"), out=lambda text: None)
    assert info.value.file == str(state) and "--force" in str(info.value)
    assert not marker.exists()
    forced = run_scene(scene(tmp_path, loads="[0, 1, 3]"), force=True, out=lambda text: None)
    assert "source/scene/step-2" in forced.computed and not marker.exists()
    ds = gs.load_dataset(results / "dataset.nc")
    whole = ChainSource(loads=[0, 1, 3]).read()
    assert ds["normal_force"].values.tobytes() == whole["normal_force"].values.tobytes()
    assert json.loads(ds.attrs["members"]) == ["scene"]
