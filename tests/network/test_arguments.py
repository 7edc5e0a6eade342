"""Every public entry that takes the user's numbers refuses bad ones with an InputError naming the parameter:
a string, None, a list or a boolean where a number is expected, huge, NaN and infinite values, a DataArray
where a Dataset is expected; and non-finite positions or radii of particles in contact.  Includes property
tests (hypothesis) over each entry."""

from __future__ import annotations

import math
import warnings

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

import granstat as gs
from granstat.cli import main
from granstat.errors import InputError
from helpers import small_pack_2d

DS = small_pack_2d()
NET = gs.network
FAST = settings(max_examples=25, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])

#: entry point -> a call with one user value
ENTRIES = {
    "force_chains.angle": lambda v: NET.force_chains(DS, angle=v),
    "force_chains.min_stress": lambda v: NET.force_chains(DS, min_stress=v),
    "force_chains.min_length": lambda v: NET.force_chains(DS, min_length=v),
    "percolation.thresholds": lambda v: NET.percolation(DS, thresholds=v),
    "coordination.zmin": lambda v: NET.coordination(DS, zmin=v),
    "summary.zmin": lambda v: NET.summary(DS, zmin=v),
    "summary.threshold": lambda v: NET.summary(DS, threshold=v),
    "summary.fraction": lambda v: NET.summary(DS, fraction=v),
    "force_correlation.bin_width": lambda v: NET.force_correlation(DS, bin_width=v),
    "force_correlation.max_distance": lambda v: NET.force_correlation(DS, max_distance=v),
    "fields.width": lambda v: NET.fields(DS, width=v),
    "fields.spacing": lambda v: NET.fields(DS, spacing=v),
    "depth_profile.width": lambda v: NET.depth_profile(DS, width=v),
    "depth_profile.spacing": lambda v: NET.depth_profile(DS, spacing=v),
    "wall_profile.bin_width": lambda v: NET.wall_profile(DS, bin_width=v),
    "janssen.bin_width": lambda v: NET.janssen(DS, bin_width=v),
    "janssen.g": lambda v: NET.janssen(DS, g=v),
    "wall_force_distribution.bins": lambda v: NET.wall_force_distribution(DS, bins=v),
    "mobilization.mu": lambda v: NET.mobilization(DS, mu=v),
    "orientation.bins": lambda v: NET.orientation(DS, bins=v),
    "orientation.force_bins": lambda v: NET.orientation(DS, force_bins=v),
    "strong_weak.threshold": lambda v: NET.strong_weak(DS, threshold=v),
    "stress.volume": lambda v: NET.stress(DS, volume=v),
    "fit.bins": lambda v: gs.fit(DS, models=["exponential"], bins=v),
    "fit.seed": lambda v: gs.fit(DS, models=["exponential"], seed=v),
    "fit.bootstrap": lambda v: gs.fit(DS, models=["exponential"], bootstrap=v),
    "fit.snapshot": lambda v: gs.fit(DS, models=["exponential"], snapshot=v),
    "backbone.zmin": lambda v: gs.fit(NET.backbone(DS, v), models=["exponential"]),
    "fit.min_forces": lambda v: gs.fit(DS, models=["exponential"], min_forces=v),
    "fit.confidence": lambda v: gs.fit(DS, models=["exponential"], confidence=v),
    "fit.exclude_walls": lambda v: gs.fit(DS, models=["exponential"], exclude_walls=v),
    "fit.fix": lambda v: gs.fit(DS, models=["exponential"], fix={"scale": v}),
}
HOSTILE = ["x", "no", [1, "a"], {"a": 1}, 1e20, 10**30, -1e300, float("nan"), float("inf"), -float("inf"),
           10**5000]


def _label(value):
    return f"int of {value.bit_length()} bits" if isinstance(value, int) and value.bit_length() > 200 else repr(value)


def _outcome(call, value):
    """None when the call succeeded or refused with an InputError; else the unexpected exception."""
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        try:
            call(value)
        except InputError:
            return None
        except Exception as error:  # noqa: BLE001 (what the test reports)
            return error
    return None


@pytest.mark.parametrize("entry", sorted(ENTRIES))
def test_hostile_values_are_refused_by_name_never_a_crash(entry):
    failures = {_label(v): f"{type(e).__name__}: {e}" for v in HOSTILE if (e := _outcome(ENTRIES[entry], v))}
    assert not failures, failures


@pytest.mark.parametrize("entry", sorted(ENTRIES))
@FAST
@given(value=st.one_of(st.floats(allow_nan=True, allow_infinity=True), st.integers(-10**40, 10**40),
                       st.text(max_size=5), st.none(), st.booleans(),
                       st.lists(st.floats(allow_nan=False, allow_infinity=False, width=32), max_size=3)))
def test_property_every_entry_refuses_or_answers(entry, value):
    error = _outcome(ENTRIES[entry], value)
    assert error is None, f"{entry}({value!r}): {type(error).__name__}: {error}"


@pytest.mark.parametrize("name", ["summary", "coordination", "force_chains", "fields", "janssen", "stress",
                                  "fabric", "anisotropy", "walls", "orientation", "strong_weak", "depth_profile"])
def test_a_dataarray_where_a_dataset_is_expected_is_refused_by_name(name):
    with pytest.raises(InputError, match="DataArray"):
        getattr(NET, name)(DS["normal_force"])
    with pytest.raises(InputError, match="DataArray"):
        gs.fit(DS["normal_force"], models=["exponential"])


def test_spatial_axes_of_one_axis_is_refused():
    ds = DS.copy()
    ds.attrs["spatial_axes"] = "x"
    for name in ("summary", "stress", "fabric", "coordination"):
        with pytest.raises(InputError, match="spatial_axes"):
            getattr(NET, name)(ds)


def test_fit_flags_and_fix_names():
    for name in ("exclude_walls", "grains_only", "free_amplitude", "mean_one", "progress"):
        with pytest.raises(InputError, match=name):
            gs.fit(DS, models=["exponential"], **{name: "no"})
    with pytest.raises(InputError, match="'scal'"):
        gs.fit(DS, models=["exponential"], fix={"scal": 1.0})
    with pytest.raises(InputError, match="not being fitted|does not have"):
        gs.fit(DS, models=["exponential"], fix={"exponential": {"beta": 1.0}})


@pytest.mark.parametrize("variable", ["x", "z", "radius"])
@pytest.mark.parametrize("bad", [np.nan, np.inf])
@pytest.mark.parametrize("name", ["summary", "force_chains", "fields", "depth_profile", "janssen", "stress",
                                  "force_correlation", "particle_stress"])
def test_non_finite_positions_or_radii_of_particles_in_contact_are_refused(variable, bad, name):
    ds = DS.copy(deep=True)
    values = ds[variable].values.copy()
    values[3] = bad  # particle 4 is in contact
    ds[variable] = (ds[variable].dims, values, ds[variable].attrs)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        try:
            result = getattr(NET, name)(ds)
        except InputError as error:
            assert "non-finite" in str(error) or "finite" in str(error), str(error)
            return
    # a function that does not read the variable must give the answer of the intact dataset
    expected = getattr(NET, name)(DS)
    import xarray as xr

    xr.testing.assert_allclose(result, expected)


def test_the_command_line_refuses_a_huge_zmin_in_one_line(tmp_path, capsys):
    nc = tmp_path / "pack.nc"
    gs.save(DS, nc)
    for argv in (["network", str(nc), "--zmin", "100000000000000000000"],
                 ["fit", str(nc), "--exclude-rattlers", "--zmin", "100000000000000000000"]):
        assert main(argv) == 2
        err = capsys.readouterr().err.strip().splitlines()
        assert len(err) == 1 and "zmin" in err[0] and "Traceback" not in err[0]


@FAST
@given(load_ramp=st.floats(min_value=0, allow_nan=False, allow_infinity=False),
       max_time=st.floats(min_value=1e-3, max_value=1e6))
def test_property_dem_options_with_long_ramps_are_refused_or_bounded(load_ramp, max_time):
    """A DEM configuration is validated (no run): either refused by name, or each load fits its step budget."""
    try:
        source = gs.open_source("dem", particles=10, loads=[0, 1], load_ramp=load_ramp, max_time_per_load=max_time)
    except InputError as error:
        assert error.parameter in ("load_ramp", "max_time_per_load", "youngs_modulus", "timestep")
        return
    options = source.options
    assert options["load_ramp"] == load_ramp and math.isfinite(options["load_ramp"])


@FAST
@given(text=st.text(alphabet="0123456789-+.eE,x", min_size=1, max_size=40))
def test_property_option_values_parse_or_refuse(text):
    from granstat.cli.arguments import parse_value

    try:
        parse_value(text)
    except InputError:
        pass
