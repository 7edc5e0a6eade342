"""The lazy (dask) canonical dataset of the ``lammps`` source: ``chunks="snapshot"``.

It must be the eager dataset, value for value and attribute for attribute,
on the real LAMMPS and LIGGGHTS fixtures; it must be lazy (nothing parsed
again until computed, one chunk per snapshot); ``gs.save`` and ``granstat
convert`` must write it (checked block by block); broken input must still be
an InputError naming file, line and timestep, at opening or when computed.
"""

from __future__ import annotations

import json
import os
import time

import numpy as np
import pytest
import xarray as xr

import granstat as gs
from granstat.dataset import validate

dask = pytest.importorskip("dask")
import dask.array as da  # noqa: E402
from helpers import TESTS

HERE = TESTS
LAMMPS = os.path.join(HERE, "data", "lammps")
LIGGGHTS = os.path.join(HERE, "data", "liggghts")
pytestmark = pytest.mark.filterwarnings("ignore:.*tensile.*:granstat.errors.GranstatWarning")
CASES = {
    "lammps-granular": dict(path=os.path.join(LAMMPS, "contacts.granular.dump.gz"),
                            atoms=os.path.join(LAMMPS, "atoms.granular.dump.gz"), preset="lammps-granular"),
    "lammps-hooke": dict(path=os.path.join(LAMMPS, "contacts.hooke.dump.gz"),
                         atoms=os.path.join(LAMMPS, "atoms.hooke.dump.gz"), preset="lammps-gran-history"),
    "liggghts": dict(path=os.path.join(LIGGGHTS, "contacts.dump.gz"),
                     atoms=os.path.join(LIGGGHTS, "atoms.dump.gz"), pair_gran_local="pos id force delta"),
}
HEADER = "index c_prop[1] c_prop[2] c_pl[1] c_pl[2]"
COLUMNS = {"c_pl[1]": "dist", "c_pl[2]": "force"}


def frame_text(timestep, rows):
    lines = ["ITEM: TIMESTEP", str(timestep), "ITEM: NUMBER OF ENTRIES", str(len(rows)),
             "ITEM: BOX BOUNDS ff ff pp", "0 0.04", "0 0.07", "-0.001 0.001", f"ITEM: ENTRIES {HEADER} "]
    lines += [" ".join(map(str, r)) + " " for r in rows]
    return "\n".join(lines) + "\n"


def synthetic(tmp_path, n_frames=4):
    """A plain dump local file: zero-force rows and a duplicate pair (dropped), a tensile row (clipped)."""
    rng = np.random.default_rng(1)
    text = ""
    for t in range(n_frames):
        rows = [[k + 1, k + 1, k + 2, f"{rng.uniform(1e-3, 2e-3):.6f}", f"{rng.uniform(0, 1e-2):.6f}"]
                for k in range(6 + t)]
        rows[1][4] = "0"                     # a neighbour pair not in contact
        rows.append([len(rows) + 1, 2, 1, "0.0015", "0.004"])  # pair (1, 2) again, the other way round
        rows[3][4] = "-0.001"                # tensile
        text += frame_text(100 * t, rows)
    path = tmp_path / "dump.local"
    path.write_text(text)
    return str(path)


def assert_same(eager: xr.Dataset, lazy: xr.Dataset):
    assert list(eager.variables) == list(lazy.variables)
    assert dict(eager.sizes) == dict(lazy.sizes)
    for name in eager.variables:
        assert eager[name].dims == lazy[name].dims, name
        assert eager[name].dtype == lazy[name].dtype, name
        assert xr.core.utils.dict_equiv(eager[name].attrs, lazy[name].attrs), name
        np.testing.assert_array_equal(eager[name].values, lazy[name].values, err_msg=name)
    skip = ("created", "history", "source_options")
    assert {k: v for k, v in eager.attrs.items() if k not in skip} == \
           {k: v for k, v in lazy.attrs.items() if k not in skip}
    eager_options, lazy_options = json.loads(eager.attrs["source_options"]), json.loads(lazy.attrs["source_options"])
    assert lazy_options.pop("chunks") == "snapshot" and eager_options.pop("chunks") is None
    assert eager_options == lazy_options


@pytest.mark.parametrize("name", list(CASES))
def test_lazy_equals_eager_on_the_real_fixtures(name):
    options = dict(CASES[name])
    path = options.pop("path")
    eager = gs.load(path, source="lammps", **options)
    lazy = gs.load(path, source="lammps", chunks="snapshot", **options)
    counts = tuple(int(c) for c in eager.contact_count.values)
    for variable in ("normal_force", "tangential_force", "particle_i", "particle_j", "snapshot_index", "contact_x"):
        assert isinstance(lazy[variable].data, da.Array), variable
        assert lazy[variable].chunks == (counts,), variable  # one chunk per snapshot
    assert isinstance(lazy.x.data, da.Array) and lazy.x.chunks[0] == (1,) * len(counts)
    assert isinstance(lazy.contact_count.data, np.ndarray) and isinstance(lazy.applied_load.data, np.ndarray)
    assert_same(eager, lazy)
    assert_same(eager, lazy.compute())
    k = 1  # the accessor works on the lazy dataset too
    np.testing.assert_array_equal(lazy.granstat.normal_forces(k), eager.granstat.normal_forces(k))


def test_lazy_drops_and_counts_like_eager_and_saves_the_same_file(tmp_path):
    path = synthetic(tmp_path)
    with pytest.warns(gs.errors.GranstatWarning, match="tensile"):
        eager = gs.load(path, source="lammps", columns=COLUMNS)
    with pytest.warns(gs.errors.GranstatWarning, match="tensile"):
        lazy = gs.load(path, source="lammps", columns=COLUMNS, chunks="snapshot")
    assert eager.attrs["lammps_zero_force_rows_dropped"] == 4
    assert eager.attrs["lammps_duplicate_pairs_dropped"] == 4 and eager.attrs["lammps_tensile_contacts"] == 4
    assert_same(eager, lazy)
    gs.save(eager, tmp_path / "eager.nc")
    gs.save(lazy, tmp_path / "lazy.nc")
    assert_same(gs.load_dataset(tmp_path / "eager.nc"), gs.load_dataset(tmp_path / "lazy.nc"))


def test_convert_command_streams_a_lazy_source(tmp_path, capsys):
    from granstat.cli import main

    path = synthetic(tmp_path, n_frames=3)
    out = tmp_path / "pack.nc"
    with pytest.warns(gs.errors.GranstatWarning):
        status = main(["convert", path, "--source", "lammps", "--option", "columns=" + json.dumps(COLUMNS),
                       "--option", "chunks=snapshot", "-o", str(out)])
    assert status == 0 and "3 snapshots" in capsys.readouterr().out
    with pytest.warns(gs.errors.GranstatWarning):
        eager = gs.load(path, source="lammps", columns=COLUMNS)
    written = gs.load_dataset(out)
    for name in eager.variables:
        np.testing.assert_array_equal(written[name].values, eager[name].values, err_msg=name)


def test_broken_input_names_file_line_and_timestep_at_opening(tmp_path):
    path = synthetic(tmp_path, n_frames=3)
    lines = open(path).read().split("\n")
    second = [k for k, line in enumerate(lines) if line.strip() == "100"][0]  # the TIMESTEP value of frame 2
    bad_line = second + 8 + 3  # its third row (0-based list index)
    lines[bad_line] = lines[bad_line].replace(lines[bad_line].split()[4], "x.yz")
    open(path, "w").write("\n".join(lines))
    with pytest.raises(gs.InputError, match="'x.yz' is not a number") as info:
        gs.load(path, source="lammps", columns=COLUMNS, chunks="snapshot", tensile="drop")
    assert (info.value.file, info.value.line, info.value.timestep) == (path, bad_line + 1, 100)


def test_a_file_changed_after_opening_fails_when_computed_naming_file_line_timestep(tmp_path):
    path = synthetic(tmp_path, n_frames=3)
    lazy = gs.load(path, source="lammps", columns=COLUMNS, chunks="snapshot", tensile="drop")
    text = open(path).read()
    lines = text.split("\n")
    row = [k for k, line in enumerate(lines) if line.strip() == "200"][0] + 8 + 2
    token = lines[row].split()[3]
    lines[row] = lines[row].replace(token, "z" * len(token), 1)  # same length: offsets stay valid
    open(path, "w").write("\n".join(lines))
    assert lazy.normal_force[:3].values.size == 3  # snapshot 0 is still what it was: it reads
    with pytest.raises(gs.InputError, match="is not a number") as info:
        lazy.normal_force.values
    assert (info.value.file, info.value.line, info.value.timestep) == (path, row + 1, 200)
    open(path, "w").write(text.replace("ITEM: TIMESTEP\n200", "ITEM: TIMESTEP\n201"))
    with pytest.raises(gs.InputError, match="changed since it was indexed") as info:
        lazy.particle_i.values
    assert info.value.file == path and info.value.timestep == 200


def test_failed_lazy_save_leaves_no_file_behind(tmp_path):
    """A block that fails must not leave slower sibling blocks running: one of them would
    reopen the removed temporary file in netCDF4's mode "a", which creates it again."""
    path = synthetic(tmp_path, n_frames=3)
    eager = gs.load(path, source="lammps", columns=COLUMNS, tensile="drop")

    def slow_unless_first(block, block_info=None):
        if block_info[0]["array-location"][0][0] == 0:
            block = block.copy()
            block[0] = -1.0  # the first block fails its check at once
        else:
            time.sleep(0.2)  # the others are still being computed when it does
        return block

    bad = eager.chunk({"contact": 4})
    bad["normal_force"] = ("contact", bad.normal_force.data.map_blocks(slow_unless_first, dtype=np.float64),
                           eager.normal_force.attrs)
    with pytest.raises(gs.InputError, match="negative values \\(first at contact 0\\)"):
        gs.save(bad, tmp_path / "bad.nc")
    time.sleep(0.5)  # give any block still running the time to touch the file
    assert [p for p in os.listdir(tmp_path) if p.endswith((".tmp", ".nc"))] == []
    open_files = [os.readlink(f"/proc/self/fd/{fd}") for fd in os.listdir("/proc/self/fd")
                  if os.path.exists(f"/proc/self/fd/{fd}")]
    assert not [f for f in open_files if ".granstat-" in f]


def test_validate_does_not_compute_and_save_checks_every_block(tmp_path):
    path = synthetic(tmp_path, n_frames=3)
    eager = gs.load(path, source="lammps", columns=COLUMNS, tensile="drop")

    def explode():
        raise AssertionError("computed")

    n = eager.sizes["contact"]
    lazy = eager.copy()
    lazy["normal_force"] = ("contact", da.from_delayed(dask.delayed(explode)(), shape=(n,), dtype=np.float64),
                            eager.normal_force.attrs)
    validate(lazy)  # nothing computed
    bad = eager.chunk({"contact": 5})
    values = bad.normal_force.data.copy()
    bad["normal_force"] = ("contact", da.where(da.arange(n) == 7, -1.0, values), eager.normal_force.attrs)
    validate(bad)
    out = tmp_path / "bad.nc"
    with pytest.raises(gs.InputError, match="negative values \\(first at contact 7\\)"):
        gs.save(bad, out)
    assert not out.exists() and not [p for p in os.listdir(tmp_path) if p.endswith(".tmp")]
    walls = eager.chunk({"contact": 4})
    walls["particle_i"] = ("contact", da.where(da.arange(n) == 9, -1, walls.particle_i.data), eager.particle_i.attrs)
    walls["particle_j"] = ("contact", da.where(da.arange(n) == 9, -2, walls.particle_j.data), eager.particle_j.attrs)
    with pytest.raises(gs.InputError, match="between two walls"):
        gs.save(walls, out)
    shifted = eager.chunk({"contact": 3})
    shifted["snapshot_index"] = ("contact", da.roll(shifted.snapshot_index.data, 1), eager.snapshot_index.attrs)
    with pytest.raises(gs.InputError, match="snapshot_index"):
        gs.save(shifted, out)
    gs.save(eager.chunk({"contact": 4}), out)  # a good chunked dataset writes
    np.testing.assert_array_equal(gs.load_dataset(out).normal_force.values, eager.normal_force.values)


def test_chunks_option_is_checked(tmp_path):
    path = synthetic(tmp_path, n_frames=1)
    with pytest.raises(gs.InputError, match="chunks must be") as info:
        gs.load(path, source="lammps", columns=COLUMNS, chunks="frame")
    assert info.value.parameter == "chunks"


def test_opening_lazily_keeps_no_snapshot_in_memory(tmp_path):
    """Opening holds about one snapshot at a time, never the contacts of every snapshot (traced peak)."""
    import tracemalloc

    rng = np.random.default_rng(3)
    text = "".join(frame_text(t, [[k + 1, k + 1, k + 2, f"{v:.6g}", f"{f:.6g}"]
                                  for k, (v, f) in enumerate(rng.uniform(1e-3, 2e-3, (4000, 2)))])
                   for t in range(40))
    path = tmp_path / "big.local"
    path.write_text(text)
    eager = gs.load(str(path), source="lammps", columns=COLUMNS)
    tracemalloc.start()
    try:
        lazy = gs.load(str(path), source="lammps", columns=COLUMNS, chunks="snapshot")
        held, peak = tracemalloc.get_traced_memory()
    finally:
        tracemalloc.stop()
    assert eager.nbytes > 5e6  # 160 000 contacts
    assert peak < 0.4 * eager.nbytes and held < 0.3 * eager.nbytes, (held, peak, eager.nbytes)  # graph, counts
    np.testing.assert_array_equal(lazy.normal_force.values, eager.normal_force.values)


@pytest.mark.parametrize("chunks", [None, "snapshot"])
def test_warnings_name_the_line_of_the_caller_in_both_readers(tmp_path, chunks):
    """The tensile, units and truncated-frame warnings point at the user's gs.load line, eager or lazy."""
    path = synthetic(tmp_path)
    with open(path, "a") as handle:  # a last frame cut short, and a unit system the option overrides
        handle.write("ITEM: UNITS\ncgs\nITEM: TIMESTEP\n900\nITEM: NUMBER OF ENTRIES\n5\n")
    text = open(path).read().replace("ITEM: TIMESTEP\n0\n", "ITEM: UNITS\ncgs\nITEM: TIMESTEP\n0\n", 1)
    with open(path, "w") as handle:
        handle.write(text)
    with pytest.warns(gs.errors.GranstatWarning) as record:
        gs.load(path, source="lammps", columns=COLUMNS, chunks=chunks, truncated="drop", units="si")  # this line
    texts = sorted(str(w.message) for w in record)
    assert len(texts) == 3, texts
    for kind in ("ITEM: UNITS cgs", "negative (tensile)", "is truncated"):
        assert sum(kind in text for text in texts) == 1, (kind, texts)
    source_lines = open(__file__).read().splitlines()
    for w in record:
        assert w.filename == __file__, (str(w.message), w.filename)
        assert source_lines[w.lineno - 1].endswith("# this line"), (str(w.message), w.lineno)
