"""Frames read in parallel (``workers=``) give the serial read's dataset and the serial read's errors.

The fixtures are the real LAMMPS and LIGGGHTS runs of tests/data (their
in.* scripts are next to them), written out uncompressed (a compressed file
is read serially) and, for more frames than the runs wrote, the frames of a
run repeated at later timesteps.
"""

from __future__ import annotations

import gzip
import json
import os
import re
import threading
import warnings

import numpy as np
import pytest

import granstat as gs
from granstat.errors import GranstatWarning
from granstat_lammps import parallel
from granstat_lammps.source import LammpsSource
from helpers import TESTS

LAMMPS = TESTS / "data" / "lammps"
CASES = {
    "granular": (LAMMPS / "contacts.granular.dump.gz",
                 dict(pair_local="dist force fx fy fz p1 p2 p3 p4 p5 p6 p7 p8 p9 p10 p11 p12")),
    "hooke": (LAMMPS / "contacts.hooke.dump.gz", dict(preset="lammps-gran-history")),
    "liggghts": (TESTS / "data" / "liggghts" / "contacts.dump.gz", dict(pair_gran_local="force id delta pos")),
}
GRANULAR = CASES["granular"][1]
#: attributes that say when and where the dataset was made, not what it holds
TIMING_ATTRS = {"created", "history"}


def plain(tmp_path, source, name="contacts.dump", repeat=1, transform=None):
    """The gzipped fixture uncompressed into tmp_path; ``repeat`` copies of its frames at later timesteps."""
    text = gzip.decompress(source.read_bytes()).decode()
    frames = re.split(r"(?=ITEM: TIMESTEP\n)", text)[1:]
    out = []
    for copy in range(repeat):
        for frame in frames:
            head, step, rest = frame.split("\n", 2)
            out.append(f"{head}\n{int(step) + copy * 10**7}\n{rest}")
    text = "".join(out)
    if transform is not None:
        text = transform(text)
    path = tmp_path / name
    path.write_text(text)
    return str(path)


def assert_same(serial, other):
    assert list(serial.variables) == list(other.variables)
    for name in serial.variables:
        a, b = serial[name], other[name]
        assert a.dims == b.dims and a.dtype == b.dtype, name
        assert np.array_equal(a.values, b.values, equal_nan=a.dtype.kind == "f"), name
        assert json.dumps(a.attrs, sort_keys=True, default=str) == json.dumps(b.attrs, sort_keys=True, default=str)
    keys = set(serial.attrs) - TIMING_ATTRS
    assert keys == set(other.attrs) - TIMING_ATTRS
    for key in keys:
        assert str(serial.attrs[key]) == str(other.attrs[key]), key


@pytest.fixture
def no_fallback(monkeypatch):
    """Fail where the parallel reader would read serially again (it must not on clean input)."""
    def refuse(*args, **kwargs):
        raise AssertionError("the parallel read fell back to the serial one")
    monkeypatch.setattr(parallel, "read_eager", refuse)


@pytest.mark.parametrize("name", list(CASES))
@pytest.mark.parametrize("workers", [2, 3])
def test_parallel_read_is_the_serial_read(tmp_path, name, workers, monkeypatch):
    source, options = CASES[name]
    path = plain(tmp_path, source, repeat=2)  # 6 frames
    serial = gs.load(path, source="lammps", workers=1, **options)
    assert len(parallel.frame_ranges([path], workers)) == workers
    monkeypatch.setattr(parallel, "read_eager", lambda *a, **k: pytest.fail("fell back to the serial read"))
    threads = []
    read_ranges = parallel._read_ranges

    def recorded(config, ranges, *shared):
        threads.append(threading.current_thread().name)
        return read_ranges(config, ranges, *shared)

    monkeypatch.setattr(parallel, "_read_ranges", recorded)
    assert_same(serial, gs.load(path, source="lammps", workers=workers, **options))
    assert len(threads) == workers and sum(name.startswith("granstat-lammps") for name in threads) == workers - 1


def test_a_series_is_cut_into_its_files(tmp_path, no_fallback):
    piston = TESTS / "data" / "lammps_piston"
    for step in (0, 490):
        plain(tmp_path, piston / f"contacts.{step}.dump.gz", name=f"contacts.{step}.dump")
    pattern = str(tmp_path / "contacts.*.dump")
    assert [r[0] for r in parallel.frame_ranges(sorted(map(str, tmp_path.iterdir())), 2)] == \
        [str(tmp_path / "contacts.0.dump"), str(tmp_path / "contacts.490.dump")]
    options = dict(pair_local="force fx fy fz p1 p2 p3 p4 p5 p6 p7 p8 p9 p10 p11 p12",
                   property_local="patom1 patom2 ptype1 ptype2", roles={"piston": [2]})  # the types: merged
    serial = gs.load(pattern, source="lammps", workers=1, **options)
    assert "particle_type" in serial
    assert_same(serial, gs.load(pattern, source="lammps", workers=2, **options))


def test_cuts_start_at_the_units_and_time_items_before_a_timestep(tmp_path, no_fallback):
    def with_units(text):
        parts = re.split(r"(?=ITEM: TIMESTEP\n)", text)
        return "".join(f"ITEM: UNITS\nsi\nITEM: TIME\n{0.5 * k}\n{p}" for k, p in enumerate(parts) if p)

    path = plain(tmp_path, CASES["granular"][0], repeat=3, transform=with_units)
    data = open(path, "rb").read()
    ranges = parallel.frame_ranges([path], 4)
    assert len(ranges) == 4 and ranges[0][1] == 0 and ranges[-1][2] == len(data)
    for (_, _, stop), (_, start, _) in zip(ranges, ranges[1:]):
        assert stop == start and data[start:].startswith(b"ITEM: UNITS\nsi\nITEM: TIME\n")
    serial = gs.load(path, source="lammps", workers=1, **GRANULAR)
    assert serial.time.size == 9
    assert_same(serial, gs.load(path, source="lammps", workers=4, **GRANULAR))


def _last_frame_cut(text):
    return text[: text.rindex("\n", 0, len(text) - 2000) + 1]


def _bad_row(field):
    def transform(text):  # a row of the fifth frame (a later worker's range) loses a field or gets a word
        start = [m.start() for m in re.finditer("ITEM: ENTRIES", text)][4]
        row_start = text.index("\n", text.index("\n", start) + 1) + 1
        row_end = text.index("\n", row_start)
        words = text[row_start:row_end].split()
        words = words[:-1] if field == "missing" else words[:3] + ["0.1x"] + words[4:]
        return text[:row_start] + " ".join(words) + text[row_end:]
    return transform


def _timesteps_back(text):  # the fifth frame's timestep below the fourth's, right at a cut of two workers
    steps = re.findall(r"ITEM: TIMESTEP\n(\d+)\n", text)
    return text.replace(f"ITEM: TIMESTEP\n{steps[4]}\n", f"ITEM: TIMESTEP\n{int(steps[3]) - 1}\n")


@pytest.mark.parametrize("transform, match", [
    (_last_frame_cut, "truncated file"),
    (_bad_row("missing"), "fields, the header names 20"),
    (_bad_row("word"), "is not a number"),
    (_timesteps_back, "timesteps go backwards"),
])
def test_errors_in_a_worker_are_the_serial_errors(tmp_path, transform, match):
    path = plain(tmp_path, CASES["granular"][0], repeat=2, transform=transform)
    with pytest.raises(gs.InputError, match=match) as serial:
        gs.load(path, source="lammps", workers=1, **GRANULAR)
    with pytest.raises(gs.InputError, match=match) as other:
        gs.load(path, source="lammps", workers=2, **GRANULAR)
    assert str(other.value) == str(serial.value)
    assert "\n" not in str(other.value) and f"{path}:" in str(other.value)
    for key in ("file", "line", "column", "timestep", "parameter"):
        assert getattr(other.value, key) == getattr(serial.value, key), key
    if "number" in match:
        assert other.value.column == 4


def test_a_dropped_truncated_frame_warns_as_the_serial_read_does(tmp_path):
    path = plain(tmp_path, CASES["granular"][0], repeat=2, transform=_last_frame_cut)
    with pytest.warns(GranstatWarning, match="is truncated") as serial_warnings:
        serial = gs.load(path, source="lammps", workers=1, truncated="drop", **GRANULAR)
    with pytest.warns(GranstatWarning, match="is truncated") as other_warnings:
        other = gs.load(path, source="lammps", workers=2, truncated="drop", **GRANULAR)
    assert [str(w.message) for w in serial_warnings] == [str(w.message) for w in other_warnings]
    assert serial.sizes["snapshot"] == 5
    assert_same(serial, other)


def test_workers_option_is_checked_and_not_provenance(tmp_path):
    path = plain(tmp_path, CASES["granular"][0])
    for bad in (0, -1, 1.5, "two", True):
        with pytest.raises(gs.InputError, match="workers") as info:
            LammpsSource(path, workers=bad, **GRANULAR)
        assert info.value.parameter == "workers"
    assert LammpsSource(path, workers="2", **GRANULAR).workers == 2  # as --option workers=2 gives it
    ds = gs.load(path, source="lammps", workers=2, **GRANULAR)
    assert "workers" not in json.loads(ds.attrs["source_options"])


def test_default_is_serial_for_small_compressed_or_joined_reads(tmp_path, monkeypatch):
    path = plain(tmp_path, CASES["granular"][0])
    config = LammpsSource(path, **GRANULAR).config
    assert parallel.default_workers(config) == 1  # a few hundred kB
    monkeypatch.setattr(parallel, "PARALLEL_BYTES", 1000)
    monkeypatch.setattr(parallel, "_cpus", lambda: 2)
    assert parallel.default_workers(config) == 2
    compressed = LammpsSource(str(CASES["granular"][0]), **GRANULAR).config
    joined = LammpsSource(path, atoms=str(LAMMPS / "atoms.granular.dump.gz"), **GRANULAR).config
    assert not parallel.parallel_possible(compressed) and parallel.default_workers(compressed) == 1
    assert not parallel.parallel_possible(joined) and parallel.default_workers(joined) == 1


def test_lazy_and_joined_reads_take_workers_and_read_serially(tmp_path):
    path = plain(tmp_path, CASES["granular"][0])
    atoms = str(LAMMPS / "atoms.granular.dump.gz")
    eager = gs.load(path, source="lammps", atoms=atoms, workers=1, **GRANULAR)
    assert_same(eager, gs.load(path, source="lammps", atoms=atoms, workers=2, **GRANULAR))
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", GranstatWarning)
        lazy = gs.load(path, source="lammps", chunks="snapshot", workers=2, **GRANULAR).compute()
    serial = gs.load(path, source="lammps", **GRANULAR)
    for name in serial.data_vars:
        assert np.array_equal(serial[name].values, lazy[name].values, equal_nan=serial[name].dtype.kind == "f")
    assert os.path.getsize(path) < parallel.PARALLEL_BYTES


def test_a_read_from_another_thread_is_serial(tmp_path, monkeypatch):
    path = plain(tmp_path, CASES["granular"][0], repeat=2)
    serial = gs.load(path, source="lammps", workers=1, **GRANULAR)
    monkeypatch.setattr(parallel, "_read_ranges", lambda *a: pytest.fail("read in parallel from a thread"))
    out = {}
    thread = threading.Thread(target=lambda: out.update(ds=gs.load(path, source="lammps", workers=2, **GRANULAR)))
    thread.start()
    thread.join()
    assert_same(serial, out["ds"])


def _counted_rows(text):
    """In the second and the fifth frame (two ranges): a tensile row, a zero-force row and a repeated pair."""
    lines = text.split("\n")
    headers = [k for k, line in enumerate(lines) if line.startswith("ITEM: ENTRIES")]
    for frame in (1, 4):
        first = headers[frame] + 1
        rows = [lines[first + k].split() for k in range(4)]
        rows[0][4] = "-" + rows[0][4].lstrip("-")  # force < 0: tensile
        rows[1][4] = rows[1][11] = "0"  # no normal, no tangential force: a neighbour pair, dropped
        rows[3][1], rows[3][2] = rows[2][2], rows[2][1]  # the pair of the row before, the other way round
        for k in range(4):
            lines[first + k] = " ".join(rows[k]) + " "
    return "\n".join(lines)


def test_counts_and_the_tensile_warning_are_summed_over_the_ranges(tmp_path, monkeypatch):
    path = plain(tmp_path, CASES["granular"][0], repeat=2, transform=_counted_rows)
    with pytest.warns(GranstatWarning, match="2 contact") as serial_warnings:
        serial = gs.load(path, source="lammps", workers=1, **GRANULAR)
    monkeypatch.setattr(parallel, "read_eager", lambda *a, **k: pytest.fail("fell back to the serial read"))
    with pytest.warns(GranstatWarning, match="2 contact") as other_warnings:
        other = gs.load(path, source="lammps", workers=2, **GRANULAR)
    assert [str(w.message) for w in serial_warnings] == [str(w.message) for w in other_warnings]
    assert (serial.attrs["lammps_tensile_contacts"], serial.attrs["lammps_zero_force_rows_dropped"],
            serial.attrs["lammps_duplicate_pairs_dropped"]) == (2, 2, 2)
    assert_same(serial, other)


@pytest.mark.parametrize("room", [1.0, 0.0, "first"])
@pytest.mark.parametrize("workers", [2, 3])
def test_shared_columns_moved_in_place_or_copied(tmp_path, room, workers, monkeypatch, no_fallback):
    """The ranges write into one set of whole-file columns and are moved down in place; a range whose contacts
    outgrow its room (``room`` 0: a frame's rows of room; "first": the first range only) takes columns of its
    own and is copied: the serial read's dataset either way."""
    from granstat_lammps import columnar

    source, options = CASES["granular"]
    path = plain(tmp_path, source, repeat=3)
    serial = gs.load(path, source="lammps", workers=1, **options)
    claim = columnar.SharedColumns.claim

    def claimed(self, slot, n_float, rows_per_byte, rows):
        scale = room if not isinstance(room, str) else (0.0 if slot == 0 else 1.0)
        return claim(self, slot, n_float, rows_per_byte * scale, rows)

    moves = []
    move = columnar._move
    monkeypatch.setattr(columnar.SharedColumns, "claim", claimed)
    monkeypatch.setattr(columnar, "_move", lambda *a: (moves.append(a[1:]), move(*a)))
    assert_same(serial, gs.load(path, source="lammps", workers=workers, **options))
    if room == 1.0:
        assert len(moves) == 2 * (workers - 1)  # fout and iout of each range after the first
        assert all(dst <= src for dst, src, _ in moves)
    elif room == 0.0:
        assert not moves
