"""Units read from a file are converted to SI or refused: never a number computed across units."""

from __future__ import annotations

import netCDF4
import numpy as np
import pytest

import granstat as gs
from granstat.cli import main
from granstat.dataset.units import si_factor, to_si
from granstat.errors import InputError
from helpers import small_pack_2d


def _rewrite(path, changes):
    """Change units (and scale values to match) in a netCDF file, as another tool would have written it."""
    with netCDF4.Dataset(path, "a") as handle:
        for name, (unit, scale) in changes.items():
            var = handle[name]
            var[:] = var[:] * scale
            var.units = unit


@pytest.fixture
def saved(tmp_path):
    ds = small_pack_2d()
    path = tmp_path / "pack.nc"
    try:
        gs.save(ds, path)
    except InputError as error:
        pytest.skip(f"the fixture pack is not accepted: {error}")
    return ds, path


CASES = {
    "forces in kN": {"normal_force": ("kN", 1e-3)},
    "forces in mN": {"normal_force": ("mN", 1e3)},
    "positions in mm": {"x": ("mm", 1e3), "y": ("mm", 1e3), "z": ("mm", 1e3), "radius": ("mm", 1e3),
                        "branch_x": ("mm", 1e3), "branch_y": ("mm", 1e3), "branch_z": ("mm", 1e3)},
    "mass in g, box in cm^3": {"mass": ("g", 1e3), "box_volume": ("cm^3", 1e6)},
    "everything": {"normal_force": ("kN", 1e-3), "x": ("cm", 1e2), "y": ("cm", 1e2), "z": ("cm", 1e2),
                   "radius": ("um", 1e6), "branch_x": ("mm", 1e3), "branch_y": ("mm", 1e3),
                   "branch_z": ("mm", 1e3), "mass": ("mg", 1e6), "box_volume": ("mm^3", 1e9)},
}


@pytest.mark.parametrize("case", sorted(CASES))
def test_a_file_in_other_units_gives_the_same_si_numbers(saved, case):
    ds, path = saved
    _rewrite(path, CASES[case])
    loaded = gs.load_dataset(path)
    for name, (unit, _) in CASES[case].items():
        assert loaded[name].attrs["units"] in ("N", "m", "kg", "m^3", "m^2")
        assert loaded[name].attrs["units_converted_from"] == unit
        np.testing.assert_allclose(loaded[name].values, ds[name].values, rtol=1e-12)
    expected = gs.network.summary(ds).to_dataframe()
    got = gs.network.summary(loaded).to_dataframe()
    assert list(expected.columns) == list(got.columns)
    np.testing.assert_allclose(got.to_numpy(dtype=float), expected.to_numpy(dtype=float), rtol=1e-9, atol=1e-12,
                               equal_nan=True)
    lazy = gs.open_dataset(path)
    np.testing.assert_allclose(lazy["normal_force"].values, ds["normal_force"].values, rtol=1e-12)
    lazy.close()


def test_the_network_command_prints_si_numbers_for_a_file_in_kn_and_mm(saved, capsys):
    ds, path = saved
    assert main(["network", str(path), "--format", "json"]) == 0
    before = capsys.readouterr().out
    _rewrite(path, CASES["everything"])
    assert main(["network", str(path), "--format", "json"]) == 0
    after = capsys.readouterr().out
    import json

    a, b = json.loads(before)["snapshots"][0], json.loads(after)["snapshots"][0]
    for key, value in a.items():
        if isinstance(value, float):
            assert b[key] == pytest.approx(value, rel=1e-9, abs=1e-12, nan_ok=True), key


@pytest.mark.parametrize("name, unit", [("normal_force", "kgf?"), ("x", "furlong"), ("mass", "stone"),
                                        ("box_volume", "litre-ish"), ("radius", "N")])
def test_an_unknown_unit_is_refused_naming_variable_unit_and_file(saved, name, unit):
    _, path = saved
    _rewrite(path, {name: (unit, 1.0)})
    for reader in (gs.load_dataset, gs.open_dataset, gs.load):
        with pytest.raises(InputError) as caught:
            reader(path)
        text = str(caught.value)
        assert name in text and unit in text and str(path) in text


def test_a_conversion_that_overflows_is_named_as_such(saved):
    _, path = saved
    with netCDF4.Dataset(path, "a") as handle:
        handle["normal_force"][0] = 1e306
        handle["normal_force"].units = "kN"
    with pytest.raises(InputError, match="overflow when converted from kN"):
        gs.load_dataset(path)


def test_si_factor_table():
    assert si_factor("kN", "N") == 1e3 and si_factor("mm", "m") == 1e-3
    assert si_factor("mm^3", "m^3") == pytest.approx(1e-9) and si_factor("cm2", "m^2") == pytest.approx(1e-4)
    assert si_factor("furlong", "m") is None and si_factor("mm^2", "m^3") is None
    ds = small_pack_2d()
    assert to_si(ds) is ds
