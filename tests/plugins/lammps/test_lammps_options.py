"""One preset resolution for every reader: a preset fills in the options not given, a given option wins.

The eager ``lammps`` source and the raw-row view ``open_dask`` resolve presets
with the same function (:func:`granstat_lammps.options.column_recipe`); before
it, ``open_dask`` let a preset replace a ``property_local`` the user gave,
and the source could not tell a typed ``"patom1 patom2"`` from its default.
"""

from __future__ import annotations

import json

import numpy as np
import pytest

import granstat as gs
from granstat_lammps import columns as lcolumns
from granstat_lammps.options import DEFAULT_PROPERTY_LOCAL, PresetDefault, column_recipe

dask = pytest.importorskip("dask")
from granstat_lammps.lazy import open_dask  # noqa: E402

#: (index, id a, id b, force) rows: ids a < b in every row, so a swap of the id columns shows
ROWS = [(1, 1, 2, 0.004), (2, 2, 5, 0.002), (3, 3, 4, 0.007)]
PRESET = "lammps-gran-history"  # pair/local dist force fx fy fz p1 .. p10: 15 columns


def dump_local(folder, prop_columns: int = 2):
    """A dump local file of compute property/local (``prop_columns`` columns) + the preset's pair/local."""
    folder.mkdir(exist_ok=True)
    prop = " ".join(f"c_prop[{k}]" for k in range(1, prop_columns + 1))
    pl = " ".join(f"c_pl[{k}]" for k in range(1, 16))
    lines = ["ITEM: TIMESTEP", "100", "ITEM: NUMBER OF ENTRIES", str(len(ROWS)), "ITEM: BOX BOUNDS ff ff pp",
             "0 0.04", "0 0.07", "-0.001 0.001", f"ITEM: ENTRIES index {prop} {pl}"]
    for index, a, b, force in ROWS:
        types = " 1 1" if prop_columns == 4 else ""
        lines.append(f"{index} {a} {b}{types} 0.0015 {force} {force} 0 0" + " 0" * 10)
    path = folder / "dump.local"
    path.write_text("\n".join(lines) + "\n")
    return str(path)


FIRST = np.array([a for _, a, _, _ in ROWS])
SECOND = np.array([b for _, _, b, _ in ROWS])


def ids_eager(path, **options):
    ds = gs.load(path, source="lammps", **options)
    return ds.particle_i.values, ds.particle_j.values, json.loads(ds.attrs["source_options"])


def ids_raw(path, **options):
    ds = open_dask(path, **options)
    return ds.particle_i.values.astype(np.int64), ds.particle_j.values.astype(np.int64)


def test_a_given_property_local_wins_over_the_preset_in_both_readers(tmp_path):
    path = dump_local(tmp_path)
    i, j, options = ids_eager(path, preset=PRESET, property_local="patom2 patom1")
    np.testing.assert_array_equal(i, SECOND)
    np.testing.assert_array_equal(j, FIRST)
    assert options["property_local"] == "patom2 patom1"
    i_raw, j_raw = ids_raw(path, preset=PRESET, property_local="patom2 patom1")
    np.testing.assert_array_equal(i_raw, SECOND)
    np.testing.assert_array_equal(j_raw, FIRST)
    # and without the option the preset's (the default order) holds in both
    i, _, options = ids_eager(path, preset=PRESET)
    np.testing.assert_array_equal(i, FIRST)
    assert options["property_local"] == "patom1 patom2"
    np.testing.assert_array_equal(ids_raw(path, preset=PRESET)[0], FIRST)


def test_the_default_words_typed_by_the_user_win_over_a_preset_that_says_otherwise(tmp_path, monkeypatch):
    recipe = dict(lcolumns.PRESETS[PRESET], property_local="patom1 patom2 ptype1 ptype2")
    monkeypatch.setitem(lcolumns.PRESETS, "history-with-types", recipe)
    two = dump_local(tmp_path / "two")
    four = dump_local(tmp_path / "four", prop_columns=4)
    # the preset's four keywords where property_local is not given ...
    np.testing.assert_array_equal(ids_eager(four, preset="history-with-types")[0], FIRST)
    np.testing.assert_array_equal(ids_raw(four, preset="history-with-types")[0], FIRST)
    # ... and the user's two, although they are the words of the default
    i, _, options = ids_eager(two, preset="history-with-types", property_local="patom1 patom2")
    np.testing.assert_array_equal(i, FIRST)
    assert options["property_local"] == "patom1 patom2"
    np.testing.assert_array_equal(ids_raw(two, preset="history-with-types", property_local="patom1 patom2")[0],
                                  FIRST)
    with pytest.raises(gs.InputError, match="property_local"):  # the preset's four do not fit this file
        gs.load(two, source="lammps", preset="history-with-types")


def test_property_local_none_stays_none_under_a_preset():
    recipe = column_recipe(preset="lammps-minimal", property_local=None)
    assert recipe.property_local is None and recipe.property_local_words is None
    assert recipe.pair_local_words == ["force", "p4"]
    given = column_recipe(preset="lammps-minimal", pair_local="dist force", pair_style="gran/hooke")
    assert given.pair_local == "dist force" and given.pair_style == "gran/hooke"


def test_the_default_is_a_plain_string_once_resolved():
    recipe = column_recipe()
    assert recipe.property_local == DEFAULT_PROPERTY_LOCAL
    assert type(recipe.property_local) is str and not isinstance(recipe.property_local, PresetDefault)
    assert recipe.pair_style == "granular"
    with pytest.raises(gs.InputError, match="unknown preset") as info:
        column_recipe(preset="nope")
    assert info.value.parameter == "preset"
    with pytest.raises(gs.InputError, match="not both"):
        column_recipe(pair_local="force", pair_gran_local="pos id force")


def test_open_dask_takes_the_column_options_of_the_one_list_and_refuses_the_canonical_ones(tmp_path):
    import inspect

    from granstat_lammps.options import reader_config
    from granstat_lammps.source import LammpsSource

    path = dump_local(tmp_path)
    source_options = set(inspect.signature(LammpsSource.__init__).parameters) - {"self", "path", "chunks", "workers"}
    assert source_options == set(inspect.signature(reader_config).parameters) - {"path"}
    for name, value in (("units", "si"), ("tensile", "drop"), ("atoms", path), ("walls", {"1": "bottom"})):
        with pytest.raises(gs.InputError, match=f"{name} does not apply") as info:
            open_dask(path, preset=PRESET, **{name: value})
        assert info.value.parameter == name
    with pytest.raises(gs.InputError, match="truncated"):
        open_dask(path, preset=PRESET, truncated="ignore")
