import json

import netCDF4
import numpy as np
import pytest
import xarray as xr

import granstat as gs
from granstat.dataset import from_snapshots, validate


def _dataset(counts, rng=None, particles=False):
    rng = rng or np.random.default_rng(0)
    snaps = []
    for k, n in enumerate(counts):
        snaps.append(
            {
                "normal_force": rng.exponential(2.0, n),
                "tangential_force": rng.exponential(0.5, n),
                "particle_i": rng.integers(-4, 20, n),
                "particle_j": rng.integers(20, 40, n),  # never particle_i: no contact of a particle with itself
                "applied_load": 100.0 * k,
                "timestep": 1000 * k,
            }
        )
    kwargs = {}
    if particles:
        kwargs["particles"] = {
            "particle_id": np.arange(20),
            "radius": np.full(20, 0.005),
            "mass": np.full(20, 0.004),
            "x": rng.random((len(counts), 20)),
            "z": rng.random((len(counts), 20)),
        }
    return from_snapshots(snaps, source="test", source_options={"seed": 1, "loads": [0, 1]}, **kwargs)


def test_layout_is_cf_contiguous_ragged():
    ds = _dataset([3, 0, 5])
    assert ds.sizes["snapshot"] == 3 and ds.sizes["contact"] == 8
    assert ds["contact_count"].attrs["sample_dimension"] == "contact"
    assert ds["snapshot_index"].attrs["instance_dimension"] == "snapshot"
    assert ds["snapshot_index"].values.tolist() == [0, 0, 0, 2, 2, 2, 2, 2]
    assert ds.attrs["Conventions"] == "CF-1.10"
    assert json.loads(ds.attrs["source_options"]) == {"loads": [0, 1], "seed": 1}
    for name, variable in ds.variables.items():
        assert "units" in variable.attrs and "long_name" in variable.attrs, name
    assert ds["normal_force"].attrs["units"] == "N"
    assert ds["particle_i"].dtype == np.int64


@pytest.mark.parametrize("counts", [[], [1], [0], [4, 0, 7, 1], [50] * 10])
def test_round_trip_is_identical(tmp_path, counts):
    ds = _dataset(counts, particles=bool(counts))
    path = tmp_path / "pack.nc"
    gs.save(ds, path)
    back = gs.load_dataset(path)
    xr.testing.assert_identical(back, ds)
    for name in ds.variables:
        assert back[name].dtype == ds[name].dtype
        assert np.array_equal(back[name].values, ds[name].values, equal_nan=True)
    plain = xr.open_dataset(path)
    assert np.array_equal(plain["normal_force"].values, ds["normal_force"].values)
    plain.close()
    with netCDF4.Dataset(path) as handle:
        assert handle.Conventions == "CF-1.10"
        assert handle.variables["contact_count"].sample_dimension == "contact"


def test_round_trip_keeps_nan_tangential(tmp_path):
    ds = from_snapshots(
        [{"normal_force": [1.0, 2.0], "tangential_force": [np.nan, 0.5]}], source="t"
    )
    gs.save(ds, tmp_path / "a.nc")
    back = gs.load_dataset(tmp_path / "a.nc")
    assert np.isnan(back["tangential_force"].values[0])
    xr.testing.assert_identical(back, ds)


def test_atomic_save_leaves_old_file_when_interrupted(tmp_path, monkeypatch):
    path = tmp_path / "pack.nc"
    gs.save(_dataset([2]), path)
    before = path.read_bytes()

    def explode(self, *args, **kwargs):
        open(args[0], "wb").write(b"half written")
        raise KeyboardInterrupt

    monkeypatch.setattr(xr.Dataset, "to_netcdf", explode)
    with pytest.raises(KeyboardInterrupt):
        gs.save(_dataset([5]), path)
    assert path.read_bytes() == before
    assert [p.name for p in tmp_path.iterdir()] == ["pack.nc"]


def test_open_refuses_missing_and_garbage(tmp_path):
    with pytest.raises(gs.InputError, match="no such file"):
        gs.load_dataset(tmp_path / "nope.nc")
    (tmp_path / "junk.nc").write_text("not netcdf")
    with pytest.raises(gs.InputError, match="junk.nc"):
        gs.load_dataset(tmp_path / "junk.nc")


def test_values_that_fail_the_files_own_checks_are_refused_naming_it(tmp_path):
    # a file written by another tool with HDF5's Fletcher-32 checksums, one byte of its forces changed: the
    # netCDF library raises a RuntimeError while reading the values, which had come out as that traceback
    ds = _dataset([3, 2])
    ds.to_netcdf(tmp_path / "a.nc", engine="netcdf4", encoding={"normal_force": {"fletcher32": True}})
    data = bytearray((tmp_path / "a.nc").read_bytes())
    at = bytes(data).find(ds["normal_force"].values.astype("<f8").tobytes())
    assert at > 0
    data[at + 3] ^= 0x10
    (tmp_path / "a.nc").write_bytes(bytes(data))
    with pytest.raises(gs.InputError, match=r"a.nc: not a readable netCDF file \(NetCDF: HDF error\)"):
        gs.load_dataset(tmp_path / "a.nc")


def _broken(mutate):
    ds = _dataset([3, 2]).copy(deep=True)
    mutate(ds)
    return ds


@pytest.mark.parametrize(
    "mutate, message",
    [
        (lambda ds: ds["normal_force"].values.__setitem__(0, -1.0), "negative"),
        (lambda ds: ds["normal_force"].values.__setitem__(1, np.inf), "non-finite"),
        (lambda ds: ds["normal_force"].values.__setitem__(1, np.nan), "non-finite"),
        (lambda ds: ds["tangential_force"].values.__setitem__(1, -2.0), "negative"),
        (lambda ds: ds["contact_count"].values.__setitem__(0, 4), "sums to"),
        (lambda ds: ds["contact_count"].values.__setitem__(slice(None), [2, 3]), "snapshot_index"),
        (lambda ds: ds["contact_count"].values.__setitem__(slice(None), [-1, 6]), "negative"),
        (lambda ds: ds["particle_i"].values.__setitem__(0, -9), "below -7"),
        (lambda ds: (ds["particle_i"].values.__setitem__(0, -1), ds["particle_j"].values.__setitem__(0, -2)), "two walls"),
        (lambda ds: (ds["particle_i"].values.__setitem__(2, 7), ds["particle_j"].values.__setitem__(2, 7)),
         "with itself"),
        (lambda ds: ds["normal_force"].attrs.pop("units"), "units"),
        (lambda ds: ds["contact_count"].attrs.pop("sample_dimension"), "sample_dimension"),
        (lambda ds: ds.attrs.pop("source"), "source"),
        (lambda ds: ds.attrs.__setitem__("source_options", "{not json"), "JSON"),
    ],
)
def test_validate_rules(mutate, message):
    with pytest.raises(gs.InputError, match=message):
        validate(_broken(mutate))


@pytest.mark.parametrize("value", [-0.005, 0.0, np.inf])
def test_validate_refuses_a_radius_that_is_not_positive(value):
    ds = _dataset([3, 2], particles=True)
    ds["radius"].values[4] = value
    with pytest.raises(gs.InputError, match="'radius' must be > 0"):
        validate(ds)
    ds["radius"].values[4] = np.nan  # unknown: allowed
    validate(ds)


def test_validate_dtypes_and_required():
    ds = _dataset([2])
    with pytest.raises(gs.InputError, match="integer"):
        validate(ds.assign(particle_i=ds["particle_i"].astype(float)))
    with pytest.raises(gs.InputError, match="missing required variable 'normal_force'"):
        validate(ds.drop_vars("normal_force"))
    with pytest.raises(gs.InputError, match="xarray.Dataset"):
        validate("nope")


@pytest.mark.parametrize("name, values, dims, message", [
    ("x", lambda ds: np.full(ds["x"].shape, "a"), None, "'x' must hold numbers, has dtype <U1"),
    ("particle_id", lambda ds: np.array(["p"] * ds.sizes["particle"]), None, "'particle_id' must hold integers"),
    ("timestep", lambda ds: ds["timestep"].values + 0.5, None, "'timestep' must hold integers"),
    ("overlap", lambda ds: np.zeros((ds.sizes["snapshot"], 2)), ("snapshot", "two"), "'overlap' must have dims"),
    ("radius", lambda ds: np.full(ds.sizes["snapshot"], 0.005), ("snapshot",), "'radius' must have dims"),
])
def test_validate_refuses_schema_variables_of_another_kind_or_shape(name, values, dims, message):
    """Found by changing the variables of a saved dataset: positions written as strings reached the network's
    arithmetic (a ValueError), string particle ids the validation's own np.diff (a UFuncTypeError)."""
    ds = _dataset([3, 2], particles=True)
    attrs = dict(ds[name].attrs) if name in ds else {"units": "m", "long_name": name}
    ds[name] = (dims or ds[name].dims, values(ds), attrs)
    with pytest.raises(gs.InputError, match=message):
        validate(ds)


def test_from_snapshots_errors():
    with pytest.raises(gs.InputError, match="has 2 values but normal_force has 3"):
        from_snapshots([{"normal_force": [1, 2, 3], "particle_i": [1, 2]}], source="t")
    with pytest.raises(gs.InputError, match="unknown variable 'colour'"):
        from_snapshots([{"normal_force": [1.0], "colour": "red"}], source="t")
    with pytest.raises(gs.InputError, match="whole numbers"):
        from_snapshots([{"normal_force": [1.0], "particle_i": [1.5], "particle_j": [2]}], source="t")
    ds = from_snapshots(
        [{"normal_force": [1.0], "stiffness": ([5.0], {"units": "N m-1", "long_name": "contact stiffness"})}],
        source="t",
    )
    assert ds["stiffness"].attrs["units"] == "N m-1"


def test_accessor():
    ds = _dataset([3, 0, 5])
    acc = ds.granstat
    assert acc.n_snapshots == 3
    np.testing.assert_array_equal(acc.normal_forces(2), ds["normal_force"].values[3:])
    f = acc.normalized_forces(0)
    assert f.mean() == pytest.approx(1.0)
    walls = acc.wall_mask(2)
    f_bulk = acc.normalized_forces(2, exclude_walls=True)
    assert f_bulk.size == (~walls).sum()
    forces = acc.normal_forces(2)[~walls]
    np.testing.assert_allclose(f_bulk, forces / forces.mean())
    with pytest.raises(gs.InputError, match="no contacts"):
        acc.normalized_forces(1)
    with pytest.raises(gs.InputError, match="out of range"):
        acc.snapshot(3)
    one = acc.snapshot(2)
    validate(one)
    assert one.sizes["contact"] == 5 and float(one["applied_load"][0]) == 200.0
    assert acc.snapshot(-1).sizes["contact"] == 5
    summary = acc.describe()
    assert summary["snapshots"] == 3 and summary["contacts"] == 8
    assert summary["per_snapshot"][1]["contacts"] == 0
    assert summary["source_options"]["seed"] == 1


def test_normalized_forces_zero_mean():
    ds = from_snapshots([{"normal_force": [0.0, 0.0]}], source="t")
    with pytest.raises(gs.InputError, match="mean normal force"):
        ds.granstat.normalized_forces(0)


def test_load_dataset_is_eager_and_closes_the_file(tmp_path):
    ds = _dataset([3, 2], particles=True)
    path = tmp_path / "pack.nc"
    gs.save(ds, path)
    back = gs.load_dataset(path)
    assert back.encoding == {}
    path.unlink()  # every value is in memory already
    xr.testing.assert_identical(back, ds)
    gs.save(back, path)


def test_open_dataset_is_lazy_and_backed_by_the_file(tmp_path):
    ds = _dataset([3, 2], particles=True)
    path = tmp_path / "pack.nc"
    gs.save(ds, path)
    lazy = gs.open_dataset(path)
    try:
        assert lazy.encoding["source"] == str(path)
        assert not lazy["normal_force"].variable._in_memory  # read when used, not at open
        xr.testing.assert_identical(lazy.load(), ds)
        with pytest.raises(gs.InputError, match="input file"):
            gs.save(lazy, path)  # the output would replace the file the dataset reads from
    finally:
        lazy.close()
    chunked = gs.open_dataset(path, chunks={"contact": 2})
    try:
        assert chunked["normal_force"].chunks == ((2, 2, 1),)
        gs.save(chunked, tmp_path / "copy.nc")
    finally:
        chunked.close()
    xr.testing.assert_identical(gs.load_dataset(tmp_path / "copy.nc"), ds)


def test_open_dataset_checks_the_structure_now_and_the_values_on_save(tmp_path):
    ds = _dataset([3, 2])
    bad = ds.copy(deep=True)
    bad["normal_force"].values[1] = -1.0
    path = tmp_path / "bad.nc"
    bad.to_netcdf(path)
    with pytest.raises(gs.InputError, match="negative"):
        gs.load_dataset(path)
    lazy = gs.open_dataset(path)  # the values are not read yet
    try:
        with pytest.raises(gs.InputError, match="negative"):
            gs.save(lazy, tmp_path / "out.nc")
    finally:
        lazy.close()
    assert not (tmp_path / "out.nc").exists()
    del ds.attrs["source"]
    ds.to_netcdf(tmp_path / "no_source.nc")
    with pytest.raises(gs.InputError, match="no_source.nc.*'source'"):
        gs.open_dataset(tmp_path / "no_source.nc")
    with pytest.raises(gs.InputError, match="no such file"):
        gs.open_dataset(tmp_path / "nope.nc")


def test_open_is_not_a_name_of_granstat():
    assert not hasattr(gs, "open")
    assert "open" not in gs.__all__ and {"load_dataset", "open_dataset"} <= set(gs.__all__)
    namespace = {}
    exec("from granstat import *", namespace)
    assert "open" not in namespace


def test_dataset_modules_keep_their_public_names():
    import granstat.dataset as dataset

    for name in dataset.__all__:
        assert getattr(dataset, name) is not None, name
    assert dataset.validate is validate and dataset.from_snapshots is from_snapshots


def test_the_accessor_hands_off_to_the_plain_snapshot_functions():
    import granstat.dataset as dataset

    ds = _dataset([3, 0, 2])
    for k in (0, 2, -1):
        assert ds.granstat.contact_slice(k) == dataset.contact_slice(ds, k)
        np.testing.assert_array_equal(ds.granstat.normalized_forces(k), dataset.normalized_forces(ds, k))
        xr.testing.assert_identical(ds.granstat.snapshot(k), dataset.select_snapshot(ds, k))
    assert json.dumps(ds.granstat.describe(), default=str) == json.dumps(dataset.describe(ds), default=str)
    keep = np.array([True, False, True])
    forces = dataset.normal_forces(ds, 0)
    np.testing.assert_allclose(dataset.normalized_forces(ds, 0, mask=keep), forces[keep] / forces[keep].mean())
    with pytest.raises(gs.InputError, match="one boolean per contact") as info:
        dataset.normalized_forces(ds, 0, mask=keep[:2])
    assert info.value.parameter == "mask"
    assert not hasattr(ds.granstat, "rattlers") and not hasattr(ds.granstat, "stress")  # network's, not the accessor's


def test_forces_whose_sum_overflows_keep_their_normalized_values():
    rng = np.random.default_rng(0)
    raw = rng.gamma(2.0, 0.5, 400)
    huge = raw * 1e306  # the sum overflows float64; every force is finite
    ds = gs.from_snapshots([{"normal_force": huge}, {"normal_force": raw}], source="test")
    with np.errstate(over="raise"):
        f_huge = ds.granstat.normalized_forces(0)
    np.testing.assert_allclose(f_huge, ds.granstat.normalized_forces(1), rtol=1e-12)
    assert np.isfinite(ds.granstat.describe()["per_snapshot"][0]["mean_force"])
    report = gs.fit(ds, models="gaussian")
    assert report.table["success"].all()
    a, b = (report.result("gaussian", k).params for k in (0, 1))
    assert a == pytest.approx(b, rel=1e-9)


@pytest.mark.parametrize("counts", [[3, 0, 5], [4], [0, 0]])
def test_from_ragged_is_from_snapshots_of_the_same_contacts(counts):
    rng = np.random.default_rng(3)
    total = sum(counts)
    columns = {"normal_force": rng.exponential(2.0, total), "tangential_force": rng.exponential(0.5, total),
               "particle_i": rng.integers(1, 20, total), "particle_j": rng.integers(20, 40, total),
               "branch_x": rng.normal(size=total), "branch_y": rng.normal(size=total), "branch_z": np.zeros(total),
               "fit_disagreement": (rng.normal(size=total), {"units": "N", "long_name": "an extra"})}
    scalars = {"timestep": np.arange(len(counts)) * 1000, "applied_load": np.arange(len(counts)) * 1.5,
               "box_lower": np.zeros((len(counts), 3)),
               "box_upper": np.ones((len(counts), 3)) + np.arange(len(counts))[:, None],
               "box_periodic": np.tile([True, False, True], (len(counts), 1))}
    particles = {"particle_id": np.arange(1, 40), "radius": np.full(39, 0.005), "x": rng.random((len(counts), 39))}
    bounds = np.concatenate([[0], np.cumsum(counts)])
    snapshots = [{**{name: (v[0][a:b], v[1]) if isinstance(v, tuple) else v[a:b] for name, v in columns.items()},
                  **{name: v[k] for name, v in scalars.items()}}
                 for k, (a, b) in enumerate(zip(bounds[:-1], bounds[1:]))]
    expected = from_snapshots(snapshots, particles=particles, source="test", source_options={"a": 1}, attrs={"b": 2})
    got = gs.dataset.from_ragged(columns, counts, scalars=scalars, particles=particles, source="test",
                                 source_options={"a": 1}, attrs={"b": 2})
    assert list(got.variables) == list(expected.variables)
    for name in expected.variables:
        assert got[name].dtype == expected[name].dtype and str(got[name].attrs) == str(expected[name].attrs), name
        np.testing.assert_array_equal(got[name].values, expected[name].values)
    assert got.attrs.keys() == expected.attrs.keys()
    with pytest.raises(gs.InputError, match="has 2 values"):
        gs.dataset.from_ragged({"normal_force": np.ones(2)}, [3], source="test")
    with pytest.raises(gs.InputError, match="one value per snapshot"):
        gs.dataset.from_ragged({"normal_force": np.ones(3)}, [3], scalars={"timestep": [1, 2]}, source="test")



def test_from_snapshots_without_copies_keeps_one_snapshots_contiguous_arrays():
    rng = np.random.default_rng(4)
    block = rng.exponential(size=(6, 3))
    snapshot = {"normal_force": rng.exponential(size=6), "tangential_force": block[:, 0],  # a strided view
                "particle_i": np.arange(1, 7), "particle_j": np.arange(7, 13), "timestep": 5}
    kept = from_snapshots([snapshot], source="t", copy=False)
    copied = from_snapshots([snapshot], source="t")
    for name in copied.variables:
        assert kept[name].dtype == copied[name].dtype
        np.testing.assert_array_equal(kept[name].values, copied[name].values)
    assert np.shares_memory(kept["normal_force"].values, snapshot["normal_force"])
    assert not np.shares_memory(copied["normal_force"].values, snapshot["normal_force"])
    assert kept["tangential_force"].values.flags.c_contiguous
