"""The value rules of ``validate`` that take a short way on clean data say what the long way says."""

from __future__ import annotations

import numpy as np
import pytest

from granstat.dataset import snapshot_offsets
from granstat.dataset.validation import check_forces, check_ids, check_snapshot_index, check_vector
from granstat.errors import InputError


def _searchsorted_rule(values, offsets, start):
    expected = np.searchsorted(offsets, np.arange(start, start + values.size), side="right") - 1
    return np.array_equal(values, expected)


def _passes(check, *args):
    try:
        check(*args)
    except InputError:
        return False
    return True


@pytest.mark.parametrize("seed", range(20))
def test_snapshot_index_rule_is_the_searchsorted_one(seed):
    rng = np.random.default_rng(seed)
    counts = rng.integers(0, 6, size=rng.integers(0, 12))
    offsets = snapshot_offsets(counts)
    index = np.repeat(np.arange(counts.size), counts)
    total = index.size
    for start in range(0, total + 1):
        for stop in range(start, total + 1):
            block = index[start:stop].copy()
            assert _passes(check_snapshot_index, block, offsets, start) == _searchsorted_rule(block, offsets, start)
            if block.size:
                bad = block.copy()
                bad[rng.integers(0, bad.size)] += rng.choice([-1, 1])
                assert _passes(check_snapshot_index, bad, offsets, start) == \
                    _searchsorted_rule(bad, offsets, start)
    # unsorted offsets, and a block past the last contact: the searchsorted rule itself
    odd = np.array([0, 5, 3, 8])
    values = np.array([0, 0, 1, 1, 2])
    assert _passes(check_snapshot_index, values, odd, 1) == _searchsorted_rule(values, odd, 1)
    values = np.zeros(total + 3, dtype=np.int64)
    assert _passes(check_snapshot_index, values, offsets, 0) == _searchsorted_rule(values, offsets, 0)


@pytest.mark.parametrize("name", ["normal_force", "tangential_force"])
@pytest.mark.parametrize("bad", [None, np.nan, np.inf, -np.inf, -1.0, -0.0])
def test_forces_rule(name, bad):
    values = np.linspace(0.0, 2.0, 50)
    if bad is not None:
        values[17] = bad
    allowed = bad is None or (bad == 0) or (name == "tangential_force" and np.isnan(bad))
    assert _passes(check_forces, values, name) == allowed
    assert _passes(check_forces, np.zeros(0), name)


@pytest.mark.parametrize("bad", [None, np.nan, np.inf, -np.inf])
def test_vector_rule(bad):
    values = np.linspace(-2.0, 2.0, 50)
    if bad is not None:
        values[3] = bad
    assert _passes(check_vector, values, "force_x") == (bad is None or np.isnan(bad))
    assert _passes(check_vector, np.zeros(0), "force_x")


@pytest.mark.parametrize("i, j, ok", [
    ([1, 2, 3], [2, 3, 4], True),
    ([1, -1, 3], [2, 3, -2], True),   # walls on both sides, never in one contact
    ([1, -1, 3], [2, -2, 4], False),  # two walls in one contact
    ([1, -8, 3], [2, 3, 4], False),   # below the lowest wall id
    ([1, 2, 3], [2, 2, 4], False),    # a particle with itself
    ([], [], True),
])
def test_ids_rule(i, j, ok):
    assert _passes(check_ids, np.array(i, dtype=np.int64), np.array(j, dtype=np.int64)) == ok


def test_vector_rule_on_values_whose_sum_overflows():
    import warnings

    values = np.array([1e308, 1e308, -1e308])
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # the short way warns of nothing
        check_vector(values, "force_x")
        with pytest.raises(InputError):
            check_vector(np.array([np.inf, -np.inf]), "force_x")


def test_is_lazy_short_way_agrees_with_chunks(tmp_path):
    import dask.array as da
    import xarray as xr

    from granstat.dataset.validation import is_lazy

    in_memory = xr.Variable(("contact",), np.arange(4.0))
    dask_backed = xr.Variable(("contact",), da.arange(4.0, chunks=2))
    xr.Dataset({"a": in_memory}).to_netcdf(tmp_path / "a.nc")
    with xr.open_dataset(tmp_path / "a.nc", cache=False) as on_file:  # lazily indexed, not dask: values read on demand
        cases = [in_memory, dask_backed, xr.DataArray(in_memory), xr.DataArray(dask_backed), on_file["a"].variable,
                 on_file["a"], in_memory.astype(np.float32)]
        assert [is_lazy(v) for v in cases] == [v.chunks is not None for v in cases]
        assert [is_lazy(v) for v in cases][:4] == [False, True, False, True]
