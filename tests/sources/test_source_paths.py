"""ForceSource's paths: one file, or several for a source that reads several (``several_paths``), with throwaway sources."""

from __future__ import annotations

import json
import pathlib

import numpy as np
import pytest

import granstat as gs
from granstat.dataset import from_snapshots
from granstat.sources import ForceSource


class ListOfForces(ForceSource):
    """Throwaway source: a text file of forces, one a line; several files are one snapshot each."""

    name = "list-of-forces"
    file_extensions = (".forces",)
    several_paths = True

    def __init__(self, path=None, *, scale: float = 1.0):
        super().__init__(path, scale=scale)

    def _read(self):
        snapshots = [{"normal_force": np.loadtxt(p, ndmin=1) * self.options["scale"]} for p in self.paths]
        return from_snapshots(snapshots, source=self.name, source_options=self.options)


class OneFile(ListOfForces):
    name = "one-file"
    several_paths = False


@pytest.fixture
def files(tmp_path):
    paths = []
    for k, text in enumerate(("1.0\n2.0\n", "3.0\n4.0\n5.0\n")):
        path = tmp_path / f"run{k}.forces"
        path.write_text(text)
        paths.append(path)
    return paths


def test_one_path_is_kept_as_path_and_paths(files):
    source = ListOfForces(files[0])
    assert source.path == str(files[0]) and source.paths == (str(files[0]),)
    ds = source.read()
    assert json.loads(ds.attrs["source_options"])["path"] == str(files[0])
    assert repr(source) == f"ListOfForces({str(files[0])!r}, scale=1.0)"


def test_several_paths_are_read_in_order_and_recorded_as_a_list(files):
    source = gs.open_source(ListOfForces, [files[1], str(files[0])], scale=2.0)
    assert source.path == str(files[1]) and source.paths == (str(files[1]), str(files[0]))
    ds = source.read()
    assert ds.sizes["snapshot"] == 2
    np.testing.assert_array_equal(ds["contact_count"].values, [3, 2])
    np.testing.assert_array_equal(ds["normal_force"].values, [6.0, 8.0, 10.0, 2.0, 4.0])
    recorded = json.loads(ds.attrs["source_options"])
    assert recorded == {"path": [str(files[1]), str(files[0])], "scale": 2.0}
    assert repr(source).startswith(f"ListOfForces([{str(files[1])!r}, {str(files[0])!r}], ")


def test_a_list_of_one_is_recorded_as_a_list(files):
    ds = ListOfForces([files[0]]).read()
    assert json.loads(ds.attrs["source_options"])["path"] == [str(files[0])]


def test_a_source_of_one_file_refuses_a_list(files):
    with pytest.raises(gs.InputError, match="reads one file at a time; got a list of 2") as error:
        OneFile(files)
    assert error.value.parameter == "path"
    assert OneFile(files[0]).read().sizes["snapshot"] == 1


@pytest.mark.parametrize("path, words", [([], "an empty list of files"), ([3.5], "a path must be a string or path-like"),
                                         (("a.forces", None), "a path must be a string or path-like")])
def test_bad_lists_are_refused_naming_the_path(path, words):
    with pytest.raises(gs.InputError, match=words) as error:
        ListOfForces(path)
    assert error.value.parameter == "path"


def test_guess_can_open_takes_a_list_where_the_source_reads_several(files):
    assert ListOfForces.guess_can_open(files) and ListOfForces.guess_can_open(tuple(files))
    assert not ListOfForces.guess_can_open([files[0], pathlib.Path("other.csv")])
    assert not ListOfForces.guess_can_open([])
    assert not OneFile.guess_can_open(files) and OneFile.guess_can_open(files[0])
