"""The scene reader's output, pinned: every example scene and a set of sweep shapes parse to the stored specs.

``tests/data/scene_specs.json`` holds, for each scene file under
``docs/examples/scenes`` and each scene text below, the :class:`Scene` that
:func:`granstat.scene.read_scene` made of it (members with their labels,
options and coordinates, the swept names, the fit, network, run and output
specs), written once by the reader before its sweep expansion moved into
:mod:`granstat.scene._members`.  A change in how sweeps, cases or members
expand, or in a default, shows here as a difference naming the scene.

To rewrite the file after an intended change of the specs, run
``GRANSTAT_WRITE_SCENE_SPECS=1 pytest tests/scene/test_spec.py`` and review
the diff of the JSON file.
"""

from __future__ import annotations

import dataclasses
import json
import os

import pytest

import granstat as gs
from granstat.scene import read_scene
from helpers import TESTS

HERE = TESTS
ROOT = os.path.dirname(HERE)
EXAMPLES = os.path.join(ROOT, "docs", "examples", "scenes")
STORED = os.path.join(HERE, "data", "scene_specs.json")
WRITE = os.environ.get("GRANSTAT_WRITE_SCENE_SPECS") == "1"

#: Scene texts covering the sweep shapes: cases, product and zip sweeps, list options, labels.
TEXTS = {
    "cases_and_seeds": '''
        [source]
        name = "dem"
        particles = 40
        seed = [1, 2]
        [[source.case]]
        label = "hard"
        material = "steel"
        loads = [0, 490]
        [[source.case]]
        material = "elastomer"
        loads = [0, 0.5]
        [fit]
        models = ["gaussian", "q"]
        pool = ["seed"]
        [output]
        figures = { format = "svg" }
        ''',
    "unlabelled_cases_varying_keys": '''
        [source]
        name = "dem"
        material = "steel"
        loads = [0]
        [[source.case]]
        particles = 40
        [[source.case]]
        particles = 60
        [[source.case]]
        particles = 60
        friction = 0.3
        ''',
    "zip_sweep": '''
        [source]
        name = "dem"
        material = "steel"
        loads = [0]
        [sweep]
        mode = "zip"
        seed = [1, 2, 3]
        particles = [40, 50, 60]
        scheduler = "serial"
        ''',
    "product_sweep_of_lists": '''
        [scene]
        name = "loads sweep"
        [source]
        name = "dem"
        material = "steel"
        particles = 40
        loads = [[0, 490], [0, 2000]]
        friction = [0.3, 0.5]
        [fit]
        method = "binned"
        models = "gaussian, q"
        mean_one = true
        [network]
        zmin = 2
        chains = true
        fields = { kernel = "gaussian", width = 3 }
        [output]
        dir = "out"
        table = "csv"
        dpi = 100
        networks = true
        ''',
    "one_member": '''
        [source]
        name = "dem"
        material = "elastomer"
        loads = [0, 3]
        seed = 5
        [run]
        workers = 2
        threads_per_worker = 2
        processes = false
        ''',
    "csv_paths": '''
        [source]
        name = "csv"
        path = ["a.csv", "b.csv"]
        units = ["N", "kN"]
        [fit]
        models = "all"
        ''',
}


def spec(scene, base: str) -> dict:
    """A JSON-able picture of a Scene, with ``base`` written as ``<base>``."""

    def portable(value):
        if isinstance(value, str) and value.startswith(base):
            return "<base>" + value[len(base):].replace(os.sep, "/")
        if isinstance(value, (list, tuple)):
            return [portable(v) for v in value]
        if isinstance(value, dict):
            return {k: portable(v) for k, v in value.items()}
        return value

    return portable({
        "file": scene.file,
        "name": scene.name,
        "description": scene.description,
        "source_name": scene.source_name,
        "source_class": f"{scene.source_class.__module__}:{scene.source_class.__qualname__}",
        "members": [dataclasses.asdict(m) for m in scene.members],
        "member_value_types": [{k: type(v).__name__ for k, v in m.options.items()} for m in scene.members],
        "swept": list(scene.swept),
        "varying_case_keys": list(scene.varying_case_keys),
        "fit": None if scene.fit is None else dataclasses.asdict(scene.fit),
        "network": None if scene.network is None else dataclasses.asdict(scene.network),
        "output": dataclasses.asdict(scene.output),
        "run": dataclasses.asdict(scene.run),
        "lines": sorted([list(map(str, k)), v] for k, v in scene.lines.lines.items()),
    })


def _examples():
    return sorted(name for name in os.listdir(EXAMPLES) if name.endswith(".toml"))


def _stored() -> dict:
    with open(STORED, encoding="utf-8") as handle:
        return json.load(handle)


@pytest.fixture(scope="module")
def results():
    found = {}
    yield found
    if WRITE:
        with open(STORED, "w", encoding="utf-8") as handle:
            json.dump(found, handle, indent=1, sort_keys=True)
            handle.write("\n")


def _check(results, key, value):
    value = json.loads(json.dumps(value))  # tuples become lists, as in the stored file
    results[key] = value
    if not WRITE:
        stored = _stored()
        assert key in stored, f"no stored spec for {key}: write them (see the module docstring)"
        assert value == stored[key], f"the scene {key} no longer parses to its stored spec"


def test_every_example_scene_is_pinned():
    if WRITE:
        pytest.skip("writing the stored specs")
    assert {f"example:{name}" for name in _examples()} <= set(_stored())


@pytest.mark.parametrize("name", _examples())
def test_example_scene_parses_to_its_stored_spec(results, name):
    if "dem" not in gs.sources.available():
        pytest.skip("the dem source is not installed")
    scene = read_scene(os.path.join(EXAMPLES, name))
    _check(results, f"example:{name}", spec(scene, ROOT))


@pytest.mark.parametrize("key", sorted(TEXTS))
def test_scene_text_parses_to_its_stored_spec(results, key, tmp_path):
    if "dem" not in gs.sources.available():
        pytest.skip("the dem source is not installed")
    import textwrap

    for name in ("a.csv", "b.csv"):
        (tmp_path / name).write_text("force\n1.0\n2.0\n")
    scene = read_scene(text=textwrap.dedent(TEXTS[key]), base_dir=str(tmp_path))
    _check(results, f"text:{key}", spec(scene, str(tmp_path)))


def test_identical_sweep_members_are_refused_with_their_line(tmp_path):
    (tmp_path / "scene.toml").write_text('[source]\nname = "dem"\nparticles = 40\nseed = [1, 2, 1]\n')
    with pytest.raises(gs.InputError, match="twice") as info:
        read_scene(tmp_path / "scene.toml")
    assert info.value.line == 4 and info.value.parameter == "seed"
    (tmp_path / "float.toml").write_text('[source]\nname = "dem"\nparticles = 40\nseed = [1, 1.0]\n')
    with pytest.raises(gs.InputError, match="twice"):
        read_scene(tmp_path / "float.toml")
    (tmp_path / "zip.toml").write_text('[source]\nname = "dem"\nparticles = 40\nseed = [1, 1]\n'
                                       'material = ["steel", "elastomer"]\n[sweep]\nmode = "zip"\n')
    assert len(read_scene(tmp_path / "zip.toml").members) == 2  # zipped: the members differ
