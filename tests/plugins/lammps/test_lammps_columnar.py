"""The whole-file columns (``granstat_lammps.columnar``) give the per-snapshot reader's dataset and errors.

``read_eager(..., columnar=False)`` is the reference: one ``contact_snapshot``
per frame joined by ``granstat.dataset.from_snapshots``.  The columnar read
must give the same dataset, variable for variable (values, dtypes, attributes,
order), on the real LAMMPS and LIGGGHTS fixtures (multi-frame), and on frames
that make it hand over to ``contact_snapshot`` (a NaN, a bad id, duplicates,
tensile rows, frames without a box), with the same errors.
"""

from __future__ import annotations

import dataclasses
import re
import warnings

import numpy as np
import pytest

import granstat as gs
from granstat.errors import InputError
from granstat_lammps import columnar, reader
from granstat_lammps.source import LammpsSource
from helpers import TESTS
from test_lammps_parallel import CASES, assert_same, plain

LAMMPS = TESTS / "data" / "lammps"
HEADER = "index c_prop[1] c_prop[2] " + " ".join(f"c_pl[{k}]" for k in range(1, 18))
GRANULAR = dict(preset="lammps-granular")


def _both(path, **options):
    source = LammpsSource(str(path), **options)
    with warnings.catch_warnings(record=True) as w_old:
        warnings.simplefilter("always")
        old = reader.read_eager(source.config, source="lammps", source_options=source.options, columnar=False)
    with warnings.catch_warnings(record=True) as w_new:
        warnings.simplefilter("always")
        new = reader.read_eager(source.config, source="lammps", source_options=source.options)
    assert [str(w.message) for w in w_old] == [str(w.message) for w in w_new]
    assert_same(old, new)
    return old, new


def _errors(path, **options):
    source = LammpsSource(str(path), **options)
    with pytest.raises(InputError) as old:
        reader.read_eager(source.config, source="lammps", source_options=source.options, columnar=False)
    with pytest.raises(InputError) as new:
        reader.read_eager(source.config, source="lammps", source_options=source.options)
    assert str(old.value) == str(new.value)
    return str(new.value)


def _rows(rng, n, *, ids=None):
    ids = rng.integers(1, 5000, size=(n, 2)) if ids is None else ids
    ids[ids[:, 0] == ids[:, 1], 1] += 1
    values = rng.normal(scale=1e-3, size=(n, 17))
    values[:, 1] = np.abs(values[:, 1]) + 1e-4  # force > 0
    values[:, 8] = np.abs(values[:, 8])  # p4 >= 0
    return ids, values


def _write(path, frames, *, box=True, time=None):
    """frames: list of (ids, values) or of raw row text."""
    out = []
    for k, frame in enumerate(frames):
        if time is not None and time[k] is not None:
            out.append(f"ITEM: TIME\n{time[k]}\n")
        if isinstance(frame, str):
            rows = frame
            n = rows.count("\n")
        else:
            ids, values = frame
            n = len(ids)
            rows = "".join(f"{r + 1} {ids[r, 0]} {ids[r, 1]} " + " ".join(f"{v:g}" for v in values[r]) + "\n"
                           for r in range(n))
        out.append(f"ITEM: TIMESTEP\n{100 * k}\nITEM: NUMBER OF ENTRIES\n{n}\n")
        if box is True or (isinstance(box, list) and box[k]):
            out.append("ITEM: BOX BOUNDS pp ff pp\n0 0.4\n0 0.7\n-0.001 0.001\n")
        out.append(f"ITEM: ENTRIES {HEADER}\n{rows}")
    path.write_text("".join(out))
    return str(path)


@pytest.mark.parametrize("name", list(CASES))
def test_fixtures_columns_are_the_snapshots(tmp_path, name):
    source, options = CASES[name]
    path = plain(tmp_path, source, repeat=3)
    old, new = _both(path, **options)
    assert new.sizes["snapshot"] >= 3


def test_columns_are_taken_on_the_granular_fixture(tmp_path, monkeypatch):
    """The fixture's layout is the columns' (not silently the per-snapshot read)."""
    path = plain(tmp_path, CASES["granular"][0], repeat=2)
    monkeypatch.setattr(reader, "build_dataset", lambda *a, **k: pytest.fail("read per snapshot"))
    gs.load(path, source="lammps", workers=1, **CASES["granular"][1])


@pytest.mark.parametrize("fixture, options", [
    (LAMMPS / "contacts.granular.dump.gz", dict(pair_local="dist force fx fy fz p1 p2 p3 p4 p5 p6 p7 p8 p9 p10 "
                                                           "p11 p12", atoms=str(LAMMPS / "atoms.granular.dump.gz"))),
    (LAMMPS / "contacts.granular.dump.gz", dict(pair_local="dist force fx fy fz p1 p2 p3 p4 p5 p6 p7 p8 p9 p10 "
                                                           "p11 p12", units="cgs")),
    (LAMMPS / "contacts.granular.dump.gz", dict(pair_local="dist force fx fy fz p1 p2 p3 p4 p5 p6 p7 p8 p9 p10 "
                                                           "p11 p12", tensile="drop")),
    (TESTS / "data" / "lammps_piston" / "contacts.0.dump.gz",
     dict(pair_local="force fx fy fz p1 p2 p3 p4 p5 p6 p7 p8 p9 p10 p11 p12",
          property_local="patom1 patom2 ptype1 ptype2", roles={"piston": [2]})),
])
def test_other_layouts_and_options(fixture, options):
    _both(fixture, **options)


def test_many_frames_with_zero_tensile_and_repeated_rows(tmp_path):
    rng = np.random.default_rng(3)
    frames = []
    for k in range(40):
        ids, values = _rows(rng, 50 + 13 * k)
        values[::7, 1] = 0.0  # zero force, tangential not: kept
        values[::11, 1] = 0.0
        values[::11, 8] = 0.0  # zero force and tangential: dropped
        values[::5, 1] *= -1  # tensile
        if k % 3 == 0:
            ids[5] = ids[2][::-1]  # a repeated pair, either order
            ids[9] = ids[2]
        frames.append((ids, values))
    path = _write(tmp_path / "many.dump", frames)
    for tensile in ("clip", "drop"):
        old, new = _both(path, tensile=tensile, **GRANULAR)
        assert new.attrs["lammps_duplicate_pairs_dropped"] > 0 and new.attrs["lammps_tensile_contacts"] > 0
        assert new.attrs["lammps_zero_force_rows_dropped"] > 0
    assert "tensile" in _errors(path, tensile="raise", **GRANULAR)


def test_a_nan_frame_and_a_bad_frame_are_read_per_snapshot(tmp_path):
    rng = np.random.default_rng(4)
    frames = [_rows(rng, 30) for _ in range(5)]
    frames[2][1][4, 11] = np.nan  # p7: mapped (rolling torque), a NaN: an error
    path = _write(tmp_path / "nan.dump", frames)
    assert "non-finite" in _errors(path, **GRANULAR)
    frames = [_rows(rng, 30) for _ in range(5)]
    text = open(_write(tmp_path / "x.dump", frames)).read()
    text = re.sub(r"\n3 (\d+) ", r"\n3 nan ", text, count=1)  # an id that is NaN
    (tmp_path / "bad_id.dump").write_text(text)
    assert "particle_i" in _errors(tmp_path / "bad_id.dump", **GRANULAR)
    frames = [_rows(rng, 30) for _ in range(5)]
    frames[3][0][7] = [12, 12]  # an atom in contact with itself
    assert "itself" in _errors(_write(tmp_path / "itself.dump", frames), **GRANULAR)


def test_a_nan_in_the_index_column_is_the_same_error(tmp_path):
    rng = np.random.default_rng(5)
    frames = [_rows(rng, 30) for _ in range(4)]
    text = open(_write(tmp_path / "x.dump", frames)).read()
    lines = text.split("\n")
    k = next(i for i, line in enumerate(lines) if line.startswith("4 ") and "ITEM" not in line)
    words = lines[k].split()
    words[0] = "nan"  # the index column
    lines[k] = " ".join(words)
    (tmp_path / "nan_index.dump").write_text("\n".join(lines))
    assert "index" in _errors(tmp_path / "nan_index.dump", **GRANULAR)


def test_frames_with_and_without_a_box_or_a_time(tmp_path):
    rng = np.random.default_rng(6)
    frames = [_rows(rng, 20 + k) for k in range(6)]
    _both(_write(tmp_path / "box.dump", frames, box=[True, True, False, True, False, True]), **GRANULAR)
    _both(_write(tmp_path / "nobox.dump", frames, box=False), **GRANULAR)
    _both(_write(tmp_path / "time.dump", frames, time=[0.5 * k for k in range(6)]), **GRANULAR)
    _both(_write(tmp_path / "sometime.dump", frames, time=[None, 0.5, None, 1.5, 2.0, None]), **GRANULAR)


def test_empty_frames_and_2d_and_3d_boxes(tmp_path):
    rng = np.random.default_rng(7)
    frames = [_rows(rng, 20) for _ in range(4)]
    frames[0][1][:, 16] = 0.0  # p12: branch z, all zero: a 2D frame (an area)
    frames.insert(2, "")  # no rows
    _both(_write(tmp_path / "empty.dump", frames), **GRANULAR)


def test_a_header_change_goes_on_per_snapshot(tmp_path):
    rng = np.random.default_rng(8)
    first = _write(tmp_path / "a.dump", [_rows(rng, 10) for _ in range(3)])
    text = open(first).read()
    other = text.replace("ITEM: ENTRIES index c_prop[1] c_prop[2]", "ITEM: ENTRIES index c_prop[2] c_prop[1]")
    (tmp_path / "b.dump").write_text(text + re.sub(r"TIMESTEP\n(\d+)", lambda m: f"TIMESTEP\n{int(m[1]) + 1000}",
                                                    other))
    old, new = _both(tmp_path / "b.dump", **GRANULAR)
    assert new.sizes["snapshot"] == 6


def test_the_guess_of_the_length_grows(tmp_path):
    """Frames much larger than the first: the columns grow (copying what they hold) and stay the snapshots'."""
    rng = np.random.default_rng(9)
    frames = [_rows(rng, n) for n in (3, 5, 400, 2000, 7, 3000)]
    _both(_write(tmp_path / "grow.dump", frames), **GRANULAR)


def test_column_plan_refuses_what_is_not_row_by_row():
    assert columnar.column_plan({"particle_i": 0, "particle_j": 1, "normal_force": 2}) is not None
    assert columnar.column_plan({"particle_i": 0, "particle_j": 1}) is None  # no signed normal force
    assert columnar.column_plan({"particle_i": 0, "particle_j": 1, "normal_force": 2, "type_i": 3,
                                 "type_j": 4}) is None
    # the normal vector from the branch: not row by row here
    branch = {"branch_x": 5, "branch_y": 6, "branch_z": 7}
    tangential = {"tangential_force_x": 8, "tangential_force_y": 9, "tangential_force_z": 10}
    assert columnar.column_plan({"particle_i": 0, "particle_j": 1, "normal_force": 2, **branch,
                                 **tangential, "tangential_force": 11}) is None


def test_a_frame_the_kernel_declines_is_appended_from_its_snapshot(tmp_path, monkeypatch):
    """Ids so large that the per-snapshot pair key would wrap: that frame is contact_snapshot's, in the columns."""
    rng = np.random.default_rng(10)
    frames = [_rows(rng, 25) for _ in range(4)]
    frames[1] = _rows(rng, 25, ids=rng.integers(5_000_000_000, 6_000_000_000, size=(25, 2)))
    added = []
    add_snapshot = columnar.ContactColumns.add_snapshot
    monkeypatch.setattr(columnar.ContactColumns, "add_snapshot",
                        lambda self, snap, frame: added.append(frame.timestep) or add_snapshot(self, snap, frame))
    old, new = _both(_write(tmp_path / "big_ids.dump", frames), **GRANULAR)
    assert added == [100]
    assert new["particle_i"].values.max() > 4_000_000_000


@pytest.mark.parametrize("boxes", [[True] * 6, [True, True, True, False, False, False]])
def test_parallel_ranges_join_their_columns_or_their_snapshots(tmp_path, monkeypatch, boxes):
    """Two reader threads: the second range's columns appended to the first's, or (ranges of other kinds of
    frames) every range's frames as snapshots: the serial read's dataset either way."""
    from granstat_lammps import parallel

    rng = np.random.default_rng(11)
    path = _write(tmp_path / "halves.dump", [_rows(rng, 400) for _ in range(6)], box=boxes)
    serial = gs.load(path, source="lammps", workers=1, **GRANULAR)
    monkeypatch.setattr(parallel, "read_eager", lambda *a, **k: pytest.fail("fell back to the serial read"))
    assert_same(serial, gs.load(path, source="lammps", workers=2, **GRANULAR))


def _frames(path, monkeypatch, fast):
    from granstat_lammps import dump

    with monkeypatch.context() as patch:
        if not fast:
            patch.setattr(dump._Template, "of", classmethod(lambda cls, *a: None))
        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always")
            try:
                frames = [dataclasses.asdict(f) for f in dump.iter_frames(str(path), truncated="drop")]
            except InputError as error:
                return None, str(error)
        return frames, [str(w.message) for w in caught]


def _same_frames(a, b):
    assert (a[1], a[0] is None) == (b[1], b[0] is None)  # the same error, or the same warnings
    if a[0] is None:
        return
    assert len(a[0]) == len(b[0])
    for x, y in zip(a[0], b[0]):
        assert x.keys() == y.keys()
        for key in x:
            if isinstance(x[key], np.ndarray):
                assert x[key].dtype == y[key].dtype and np.array_equal(x[key], y[key], equal_nan=True), key
            else:
                assert x[key] == y[key], key


@pytest.mark.parametrize("edit", ["none", "box", "count", "timestep", "blank", "time", "truncated", "rows",
                                  "header", "triclinic"])
def test_repeated_headers_read_the_long_way_too(tmp_path, monkeypatch, edit):
    """The frames whose nine header lines repeat the last frame's are read by a short way: the same frames (every
    field) and the same errors as the long way, whatever changes from one frame to the next."""
    rng = np.random.default_rng(12)
    text = open(_write(tmp_path / "a.dump", [_rows(rng, 6) for _ in range(5)])).read()
    frames = re.split(r"(?=ITEM: TIMESTEP\n)", text)[1:]
    k = 3
    if edit == "box":
        frames[k] = frames[k].replace("0 0.4\n", "0 0.5\n")
    elif edit == "count":
        frames[k] = frames[k].replace("ENTRIES\n6\n", "ENTRIES\n5\n")
    elif edit == "timestep":
        frames[k] = frames[k].replace("TIMESTEP\n300\n", "TIMESTEP\n3x0\n")
    elif edit == "blank":
        frames[k] = "\n" + frames[k]
    elif edit == "time":
        frames[k] = "ITEM: TIME\n1.5\n" + frames[k]
    elif edit == "truncated":
        frames[-1] = frames[-1][: len(frames[-1]) // 2]
    elif edit == "rows":
        frames[k] = frames[k].replace("\n3 ", "\n3 x ", 1)
    elif edit == "header":
        frames[k] = frames[k].replace("ITEM: ENTRIES index", "ITEM: ENTRIES  index")
    elif edit == "triclinic":
        frames[k] = frames[k].replace("ITEM: BOX BOUNDS pp ff pp\n0 0.4\n0 0.7\n-0.001 0.001\n",
                                      "ITEM: BOX BOUNDS xy xz yz pp ff pp\n0 0.4 0\n0 0.7 0\n-0.001 0.001 0\n")
    path = tmp_path / "edited.dump"
    path.write_text("".join(frames))
    _same_frames(_frames(path, monkeypatch, False), _frames(path, monkeypatch, True))


@pytest.mark.parametrize("workers", [2, 3])
@pytest.mark.parametrize("declined", [0, 4, 5])
def test_parallel_ranges_with_a_declined_frame_in_shared_columns(tmp_path, monkeypatch, workers, declined):
    """A frame the kernel declines (ids so large that the per-snapshot pair key would wrap: read by
    contact_snapshot and appended) in the first or a later range of the shared whole-file columns: the serial
    read's dataset."""
    from granstat_lammps import parallel

    rng = np.random.default_rng(12)
    frames = [_rows(rng, 300) for _ in range(6)]
    frames[declined][0][3] = (4_000_000_000, 5_000_000_000)
    path = _write(tmp_path / "declined.dump", frames)
    serial = gs.load(path, source="lammps", workers=1, **GRANULAR)
    monkeypatch.setattr(parallel, "read_eager", lambda *a, **k: pytest.fail("fell back to the serial read"))
    appended = []
    add_snapshot = columnar.ContactColumns.add_snapshot
    monkeypatch.setattr(columnar.ContactColumns, "add_snapshot",
                        lambda self, snap, frame: (appended.append(self.base), add_snapshot(self, snap, frame)))
    assert_same(serial, gs.load(path, source="lammps", workers=workers, **GRANULAR))
    assert len(appended) == 1 and (appended[0] > 0) == (declined > 0)  # a later range: from its own start
